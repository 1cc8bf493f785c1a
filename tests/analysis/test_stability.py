"""The Appendix of Calanca et al., "Introducing Series Elastic Links for Affordable
Torque-Controlled Robots" (eqs. 13-20, Proposition 3), checked against the exact sampled loop.

Findings asserted here (J_m = 20.6e-3, k = 102, T = 1/3000, assumed d_m = 0.05):

* eq. (18) is exactly the forward-Euler (FE) stability of (16) -- for the *corrected* FE
  polynomial (constant term ``1 - alpha + T^2 h (P+1)/J``), not the printed (17);
* the exact sampled loop with one sample of delay has the gain bound P* = 0.981 for h -> inf, i.e.
  P* / (d_m/(k T)) = 0.667 = 1/(N + 1/2) (N = 0: ratio 2.00; N = 2: 0.40): eq. (20) is right in
  scaling but, with one sample of delay, 1.5x optimistic;
* for the rigid robot, stiffer h destabilizes (P = 4: critical h ~ 25 N m/rad = d_m/(1.5 P T)).
"""

import control
import numpy as np
import pytest
import scipy.linalg

from analysis.stability import (continuous_closed_loop_poles, electromagnetic_condition,
                                forward_euler_polynomial, forward_euler_roots, is_stable_sampled,
                                jury_stable, max_stable_gain, proposition3_bound,
                                sampled_closed_loop_eigenvalues, sampled_closed_loop_matrix,
                                series_compliance_condition, series_stiffness, stability_grid,
                                whitney_condition)
from diagrams.cases import calanca_sel as calanca

J, D_M, K, T = (calanca.CALANCA_SEL_TABLE_I.J_m,
                calanca.ASSUMPTIONS["motor_viscous_damping"]["value"],
                calanca.CALANCA_SEL_TABLE_I.k_eq, calanca.CALANCA_CONTROL_PERIOD)
RNG = np.random.default_rng(20190101)


# ----------------------------------------------------------------------------- paper's conditions

def test_conditions_closed_forms():
    assert whitney_condition(1.0, 0.1, 5.0) and not whitney_condition(1.0, 0.1, 10.0)
    assert not whitney_condition(0.0, 0.1, 5.0)
    assert electromagnetic_condition(4.0, T, 29.0, D_M)         # 5 T 29 = 0.0483 < 0.05
    assert not electromagnetic_condition(4.0, T, 31.0, D_M)
    assert series_compliance_condition(1.4, T, np.inf, K, D_M)   # 1.4 < 1.47
    assert not series_compliance_condition(1.5, T, np.inf, K, D_M)
    assert series_compliance_condition(2.9, T, K, K, D_M)        # h = k doubles the bound
    assert proposition3_bound(T, K, D_M) == pytest.approx(0.05 * 3000 / 102, rel=1e-14)
    np.testing.assert_array_equal(whitney_condition([0.5, 2.0], 1.0, 1.0), [True, False])
    assert series_stiffness(K, np.inf) == K
    assert series_stiffness(K, K) == pytest.approx(K / 2)
    assert series_stiffness(None, 7.0) == 7.0


def test_series_compliance_is_18_with_series_stiffness_minus_one():
    """(18) with h -> k h/(k + h) is (P+1) k T < d_m (1 + k/h); printed (19) has P instead of P+1."""
    for _ in range(200):
        P, h = RNG.uniform(0, 3), 10 ** RNG.uniform(0, 5)
        assert electromagnetic_condition(P, T, series_stiffness(K, h), D_M) == \
            series_compliance_condition(P + 1.0, T, h, K, D_M)


# ----------------------------------------------------------------------------- forward Euler

def test_forward_euler_roots_match_numpy_and_the_substitution():
    for _ in range(200):
        P, Tv, h = RNG.uniform(0, 10), 10 ** RNG.uniform(-5, -1), 10 ** RNG.uniform(0, 5)
        d = 10 ** RNG.uniform(-3, 0)
        z = forward_euler_roots(P, Tv, h, J, d)
        np.testing.assert_allclose(np.sort_complex(z),
                                   np.sort_complex(np.roots(forward_euler_polynomial(P, Tv, h, J, d))),
                                   rtol=1e-9, atol=1e-12)
        s = (z - 1) / Tv                      # forward Euler: s -> (z - 1)/T in (16)
        res = J * s ** 2 + d * s + h * (P + 1)
        assert np.all(np.abs(res) <= 1e-8 * (J * np.abs(s) ** 2 + d * np.abs(s) + h * (P + 1)))


def test_printed_17_differs_by_a_factor_d_m():
    """Printed a0 - derived a0 = (d_m - 1) T^2 h (P+1)/J: equal only when d_m = 1 [N m s/rad]."""
    P, h = 4.0, 50.0
    der = forward_euler_polynomial(P, T, h, J, D_M, "derived")
    pap = forward_euler_polynomial(P, T, h, J, D_M, "paper")
    assert pap[2] - der[2] == pytest.approx((D_M - 1) * T ** 2 * h * (P + 1) / J, rel=1e-10)
    np.testing.assert_allclose(forward_euler_polynomial(P, T, h, J, 1.0, "paper"),
                               forward_euler_polynomial(P, T, h, J, 1.0, "derived"), rtol=1e-14)
    with pytest.raises(ValueError, match="form"):
        forward_euler_polynomial(P, T, h, J, D_M, "tustin")


def test_jury_equals_root_moduli():
    for _ in range(2000):
        a1, a0 = RNG.uniform(-3, 3), RNG.uniform(-2, 2)
        r = np.roots([1.0, a1, a0])
        assert jury_stable(a1, a0) == bool(np.max(np.abs(r)) < 1)


def test_18_is_exactly_forward_euler_stability():
    """When alpha = d_m T/J_m < 2, corrected-FE Jury <=> (18); the printed (17) <=> (P+1) T h < 1."""
    n = 0
    for _ in range(2000):
        P, Tv, h = RNG.uniform(0, 10), 10 ** RNG.uniform(-5, -2), 10 ** RNG.uniform(0, 5)
        d = 10 ** RNG.uniform(-3, 0)
        assert d * Tv / J < 2
        _, a1, a0 = forward_euler_polynomial(P, Tv, h, J, d)
        fe = jury_stable(a1, a0)
        n += fe
        assert fe == electromagnetic_condition(P, Tv, h, d)
        _, a1, a0 = forward_euler_polynomial(P, Tv, h, J, d, "paper")
        assert jury_stable(a1, a0) == bool((P + 1) * Tv * h < 1)
    assert 200 < n < 1800                     # both outcomes sampled


# ----------------------------------------------------------------------------- exact sampled loop

def test_zoh_discretization_is_exact():
    """The plant discretization equals expm of the augmented matrix (ZOH), checked independently."""
    he = series_stiffness(K, 300.0)
    A = np.array([[0, 1], [-he / J, -D_M / J]])
    B = np.array([[0], [1 / J]])
    E = scipy.linalg.expm(np.block([[A, B], [np.zeros((1, 3))]]) * T)
    P = 0.7
    M = sampled_closed_loop_matrix(P, T, 300.0, J, D_M, k=K, delay_steps=0)
    np.testing.assert_allclose(M, E[:2, :2] - E[:2, 2:] @ np.array([[P * he, 0.0]]), rtol=1e-9,
                               atol=1e-12)
    M1 = sampled_closed_loop_matrix(P, T, 300.0, J, D_M, k=K, delay_steps=1)
    assert M1.shape == (3, 3)
    np.testing.assert_allclose(M1[:2, 2], -E[:2, 2] * P, rtol=1e-12)
    np.testing.assert_allclose(M1[2], [he, 0, 0], rtol=1e-14)


def test_delay_chain_structure():
    M = sampled_closed_loop_matrix(1.0, T, 50.0, J, D_M, delay_steps=3, control="PD_on_tau_e", D=1e-3)
    assert M.shape == (8, 8)
    np.testing.assert_array_equal(M[4:6, 2:4], np.eye(2))
    np.testing.assert_array_equal(M[6:8, 4:6], np.eye(2))
    assert np.all(M[:2, 2:6] == 0)            # only the oldest sample acts


@pytest.mark.parametrize("delay_steps", [0, 1])
def test_small_T_agrees_with_continuous_rigid(delay_steps):
    """Rigid robot, T = 1 us: the exact sampled loop is stable exactly when (16) is (P > -1),
    and (no delay) its eigenvalues are exp(lambda T) of the continuous poles to O(T^2)."""
    Ts = 1e-6
    for P in (0.0, 0.5, 4.0, 10.0):
        for h in (10.0, 100.0, 1000.0):
            lam = continuous_closed_loop_poles(P, h, J, D_M)
            assert np.all(lam.real < 0)
            assert is_stable_sampled(P, Ts, h, J, D_M, delay_steps=delay_steps)
            if delay_steps == 0:
                z = sampled_closed_loop_eigenvalues(P, Ts, h, J, D_M, delay_steps=0)
                np.testing.assert_allclose(np.sort_complex(z), np.sort_complex(np.exp(lam * Ts)),
                                           atol=5 * (np.max(np.abs(lam)) * Ts) ** 2)
    # P < -1: continuous and sampled both unstable (positive feedback beats the environment)
    assert np.any(continuous_closed_loop_poles(-1.5, 100.0, J, D_M).real > 0)
    assert not is_stable_sampled(-1.5, Ts, 100.0, J, D_M, delay_steps=delay_steps)


def test_stiffer_environment_destabilizes_rigid_robot():
    """Whitney's qualitative result in the exact loop (P = 4, 3 kHz, one sample of delay): stable
    for soft h, unstable for stiff h, with one boundary h* ~ d_m/(1.5 P T) = 25 N m/rad ((18): 30)."""
    P = 4.0
    hs = np.logspace(0, 6, 121)
    st = np.array([is_stable_sampled(P, T, h, J, D_M) for h in hs])
    assert st[0] and not st[-1]
    first_bad = np.argmax(~st)
    assert np.all(st[:first_bad]) and not np.any(st[first_bad:])    # one boundary
    lo, hi = hs[first_bad - 1], hs[first_bad]
    for _ in range(60):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if is_stable_sampled(P, T, mid, J, D_M) else (lo, mid)
    assert lo == pytest.approx(D_M / (1.5 * P * T), rel=0.03)
    assert D_M / ((P + 1) * T) == pytest.approx(30.0)               # what (18) predicts
    # and a larger gain or a longer delay lowers it
    assert not is_stable_sampled(8.0, T, 0.9 * lo, J, D_M)
    assert not is_stable_sampled(P, T, 0.9 * lo, J, D_M, delay_steps=2)


@pytest.mark.parametrize("N, ratio", [(0, 2.0), (1, 2.0 / 3.0), (2, 0.4)])
def test_proposition3_bound_vs_exact(N, ratio):
    """Series compliance k = 102, h = 1e9: bisection on P gives P*; P*/(d_m/(kT)) ~ 1/(N + 1/2).

    N = 1 (Whitney's one-sample delay): P* = 0.981 vs eq. (20) 1.471, ratio 0.667 -- eq. (20) is
    not sufficient (a gain between P* and the bound is unstable); N = 0: ratio 2.00 (conservative).
    """
    bound = proposition3_bound(T, K, D_M)
    Ps = max_stable_gain(T, 1e9, J, D_M, k=K, delay_steps=N)
    assert Ps / bound == pytest.approx(ratio, rel=0.01)
    if N == 1:
        assert Ps == pytest.approx(0.981, abs=1e-3)
        assert not is_stable_sampled(0.5 * (Ps + bound), T, 1e9, J, D_M, k=K)
    # stable set is the interval [0, P*)
    Ps_grid = np.linspace(0, 2 * Ps, 80)           # avoids the boundary point itself
    st = np.array([is_stable_sampled(p, T, 1e9, J, D_M, k=K, delay_steps=N) for p in Ps_grid])
    np.testing.assert_array_equal(st, Ps_grid < Ps)
    # Proposition 3's claim holds for P < P*: stable for every environment, h -> inf the worst case
    for h in np.logspace(-2, 12, 57):
        assert is_stable_sampled(0.98 * Ps, T, h, J, D_M, k=K, delay_steps=N)
    P_h = [max_stable_gain(T, h, J, D_M, k=K, delay_steps=N) for h in (10.0, 100.0, 1e3, 1e9)]
    assert np.all(np.diff(P_h) < 0)


def test_h_inf_equals_h_large_and_derivative_gain():
    """h = inf is the locked link (h_e = k). With D = 8 ms the paper's P = 4 is stable at 3 kHz, with
    D = 0 or D = 8 s it is not (module docstring of drake_actuators.control.force_control)."""
    np.testing.assert_allclose(np.sort_complex(sampled_closed_loop_eigenvalues(0.5, T, np.inf, J, D_M, k=K)),
                               np.sort_complex(sampled_closed_loop_eigenvalues(0.5, T, 1e12, J, D_M, k=K)),
                               atol=1e-9)
    kw = dict(k=K, control="PD_on_tau_e")
    assert is_stable_sampled(4.0, T, np.inf, J, D_M, D=8e-3, **kw)
    assert not is_stable_sampled(4.0, T, np.inf, J, D_M, D=0.0, **kw)
    assert not is_stable_sampled(4.0, T, np.inf, J, D_M, D=8.0, **kw)
    assert not is_stable_sampled(4.0, T, np.inf, J, D_M, D=8.0, delay_steps=0, **kw)
    # the D term is added damping D k: the bound with D = 8 ms is ~ (d_m + D k)/(1.5 k T) within 10 %
    Ps = max_stable_gain(T, np.inf, J, D_M, D=8e-3, **kw)
    assert Ps == pytest.approx((D_M + 8e-3 * K) / (1.5 * K * T), rel=0.1)


def test_stability_grid_and_agreement():
    P = np.linspace(0.0, 5.0, 11)
    Ts = [1e-4, 1 / 3000, 1e-3]
    hs = np.logspace(1, 4, 7)
    g = stability_grid(P, Ts, hs, J, D_M)
    assert g["exact"].shape == (11, 3, 7)
    i, j, m = 6, 1, 2
    assert g["exact"][i, j, m] == is_stable_sampled(P[i], Ts[j], hs[m], J, D_M)
    np.testing.assert_array_equal(g["forward_euler"], g["electromagnetic"])   # (18) = FE exactly
    assert np.all(g["continuous"])                                            # P >= 0, d_m > 0
    ag = g["agreement"]
    assert set(ag) == {"continuous", "forward_euler", "forward_euler_paper", "electromagnetic",
                       "whitney"}
    assert ag["electromagnetic"] == ag["forward_euler"]
    assert 0.85 < ag["electromagnetic"] < 1.0          # right trend, not exact
    assert ag["electromagnetic"] > ag["forward_euler_paper"]
    gk = stability_grid(P, Ts, np.logspace(1, 9, 5), J, D_M, k=K)
    assert {"series_compliance", "proposition3"} <= set(gk["agreement"])
    np.testing.assert_allclose(gk["h_e"][0, 0], series_stiffness(K, np.logspace(1, 9, 5)))


def test_errors():
    with pytest.raises(ValueError, match="T"):
        sampled_closed_loop_eigenvalues(1.0, 0.0, 10.0, J, D_M)
    with pytest.raises(ValueError, match="h"):
        sampled_closed_loop_eigenvalues(1.0, T, np.inf, J, D_M)          # inf needs k
    with pytest.raises(ValueError, match="J_m"):
        sampled_closed_loop_eigenvalues(1.0, T, 10.0, -J, D_M)
    with pytest.raises(ValueError, match="d_m"):
        forward_euler_roots(1.0, T, 10.0, J, -1.0)
    with pytest.raises(ValueError, match="delay_steps"):
        is_stable_sampled(1.0, T, 10.0, J, D_M, delay_steps=1.5)
    with pytest.raises(ValueError, match="control"):
        is_stable_sampled(1.0, T, 10.0, J, D_M, control="PI")
    with pytest.raises(ValueError, match="PD_on_tau_e"):
        is_stable_sampled(1.0, T, 10.0, J, D_M, D=1e-3)
    with pytest.raises(ValueError, match="k"):
        proposition3_bound(T, 0.0, D_M)
    with pytest.raises(ValueError, match="P = 0"):
        max_stable_gain(T, 10.0, J, 0.0)                 # d_m = 0: marginal at P = 0
