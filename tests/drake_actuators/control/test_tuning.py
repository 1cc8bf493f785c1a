import control
import numpy as np
import pytest

from drake_actuators.control.pid import PidGains, pid_transfer_function
from drake_actuators.control.tuning import (damping_ratio_from_overshoot, dominant_poles,
                                            pole_placement_curves,
                                            tune_pid_pole_placement_phase_margin)

G_INT = control.tf([1.0], [1.0, 10.0, 0.0])          # 1/(s (s + 10))
G_2ND = control.tf([1.0], [1.0, 3.0, 2.0])           # 1/((s + 1)(s + 2))
# a fourth-order plant with a lightly damped resonance (motor pole + spring/load mode), SEA-like
G_4TH = control.tf([4.0e4], np.polymul([1.0, 30.0], [1.0, 8.0, 1.6e3])) * control.tf([1.0], [1.0, 0.0])


def _char_roots(G, gains):
    C = pid_transfer_function(gains)
    char = np.polyadd(np.polymul(G.den[0][0], C.den[0][0]), np.polymul(G.num[0][0], C.num[0][0]))
    return np.roots(char)


def _check_specs(G, r, pm_deg, f_d=None):
    p1 = complex(r.alpha, r.beta)
    gains = PidGains(r.kp, r.ki, r.kd, f_d)
    roots = _char_roots(G, gains)
    assert np.min(np.abs(roots - p1)) / abs(p1) < 1e-6
    assert np.min(np.abs(roots - np.conj(p1))) / abs(p1) < 1e-6
    assert np.all(roots.real < 0)
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(G * pid_transfer_function(gains))
    assert pm == pytest.approx(pm_deg, abs=0.1)
    assert wgc == pytest.approx(r.crossover_frequency, rel=1e-6)
    assert r.achieved_phase_margin == pytest.approx(pm_deg, abs=1e-6)
    assert min(r.kp, r.ki, r.kd) >= 0


def test_dominant_poles_closed_form():
    alpha, beta = dominant_poles(10.0, 0.02)          # the paper's ESEA specification
    zeta = damping_ratio_from_overshoot(10.0)
    assert zeta == pytest.approx(0.591155, abs=1e-6)
    assert alpha == pytest.approx(-200.0, rel=1e-14)
    assert beta == pytest.approx(200.0 * np.sqrt(1 - zeta ** 2) / zeta, rel=1e-14)
    # a standard second-order system with these poles overshoots by exactly 10 %
    wn2 = alpha ** 2 + beta ** 2
    info = control.step_info(control.tf([wn2], [1.0, -2 * alpha, wn2]), T=np.linspace(0, 0.06, 60001))
    assert info["Overshoot"] == pytest.approx(10.0, rel=1e-4)
    assert np.exp(-np.pi * zeta / np.sqrt(1 - zeta ** 2)) == pytest.approx(0.10, rel=1e-12)


def test_integrating_plant_places_pole_and_margin():
    r = tune_pid_pole_placement_phase_margin(G_INT, 10.0, 1.0, 60.0)
    _check_specs(G_INT, r, 60.0)
    # reference values of this solve (regression): w_g = 9.648 rad/s
    assert (r.kp, r.ki, r.kd) == pytest.approx((130.0982, 482.5318, 8.539226), rel=1e-5)
    # the other intersection of f1 and f2 needs negative gains and is reported, not chosen
    assert len(r.candidates) == 2 and not r.candidates[0].positive


def test_paper_eqs_13_to_16_closed_forms():
    """kp, kd as eqs. (13)-(14) and the positivity bound max(Ki,1, Ki,2) of eqs. (15)-(16)."""
    r = tune_pid_pole_placement_phase_margin(G_INT, 10.0, 1.0, 60.0)
    a, b = r.alpha, r.beta
    p1 = complex(a, b)
    W = -p1 / complex(G_INT(p1))                     # p1 C(p1) = -p1/G(p1)
    m2 = a ** 2 + b ** 2
    ki1 = W.real - a / b * W.imag                              # eq. (15): kd = 0
    ki2 = W.real - (a ** 2 - b ** 2) / (2 * a * b) * W.imag   # eq. (16): kp = 0
    kp = -2 * a / m2 * (r.ki - ki2)                            # eq. (13)
    kd = (r.ki - ki1) / m2                                     # eq. (14)
    assert r.kp == pytest.approx(kp, rel=1e-10)
    assert r.kd == pytest.approx(kd, rel=1e-10)
    assert r.ki_lower_bound == pytest.approx(max(ki1, ki2), rel=1e-12)
    assert r.ki >= r.ki_lower_bound
    # taking ki = max(Ki,1, Ki,2) literally would zero a gain and lose the phase margin
    ki = max(ki1, ki2)
    g = PidGains(-2 * a / m2 * (ki - ki2), ki, (ki - ki1) / m2, None)
    assert min(g.kp, g.kd) == pytest.approx(0.0, abs=1e-9)
    assert control.stability_margins(G_INT * pid_transfer_function(g))[1] < 57.0


def test_second_order_plant_two_solutions_lowest_crossover_chosen():
    r = tune_pid_pole_placement_phase_margin(G_2ND, 10.0, 1.0, 60.0)
    _check_specs(G_2ND, r, 60.0)
    valid = [c for c in r.candidates if c.valid]
    assert len(valid) == 2
    assert r.crossover_frequency == min(c.crossover_frequency for c in valid)
    for c in valid:   # both solve eqs. (9)-(10)
        C = pid_transfer_function(PidGains(c.kp, c.ki, c.kd, None))
        wg = c.crossover_frequency
        assert complex(G_2ND(1j * wg) * C(1j * wg)) == pytest.approx(-np.exp(1j * np.pi / 3), abs=1e-9)


def test_curves_f1_f2_intersect_at_the_solution():
    r = tune_pid_pole_placement_phase_margin(G_2ND, 10.0, 1.0, 60.0)
    f1, f2 = pole_placement_curves(G_2ND, r.alpha, r.beta, 60.0, [r.crossover_frequency])
    assert f1[0] == pytest.approx(r.ki, rel=1e-8)
    assert f2[0] == pytest.approx(r.ki, rel=1e-8)


def test_state_space_plant_gives_same_gains():
    r_tf = tune_pid_pole_placement_phase_margin(G_2ND, 10.0, 1.0, 60.0)
    r_ss = tune_pid_pole_placement_phase_margin(control.ss(G_2ND), 10.0, 1.0, 60.0)
    assert (r_ss.kp, r_ss.ki, r_ss.kd) == pytest.approx((r_tf.kp, r_tf.ki, r_tf.kd), rel=1e-8)


def test_fourth_order_resonant_plant():
    r = tune_pid_pole_placement_phase_margin(G_4TH, 10.0, 2.0, 60.0)
    _check_specs(G_4TH, r, 60.0)
    # a faster specification is infeasible for this plant: every solution is rejected, and the
    # error lists why (negative gains, unstable closed loop, a worse crossover near the resonance)
    with pytest.raises(ValueError, match="stable positive-gain PID.*negative gain"):
        tune_pid_pole_placement_phase_margin(G_4TH, 10.0, 0.5, 60.0)


def test_derivative_filter_in_the_solve():
    f_d = 20.0                                       # 126 rad/s: 19 |p1|, a visible effect
    r = tune_pid_pole_placement_phase_margin(G_2ND, 10.0, 1.0, 60.0, derivative_filter_frequency=f_d)
    _check_specs(G_2ND, r, 60.0, f_d)
    assert r.gains().derivative_filter_frequency == f_d
    ideal = tune_pid_pole_placement_phase_margin(G_2ND, 10.0, 1.0, 60.0)
    assert r.kd != pytest.approx(ideal.kd, rel=1e-3)


def test_callable_plant_with_transport_delay():
    tau = 0.02

    def G(s):
        return np.exp(-tau * s) / ((s + 1.0) * (s + 2.0))
    r = tune_pid_pole_placement_phase_margin(G, 10.0, 1.0, 45.0)
    assert r.closed_loop_poles is None
    C = lambda s: r.kp + r.ki / s + r.kd * s
    p1 = complex(r.alpha, r.beta)
    assert abs(1 + G(p1) * C(p1)) < 1e-9
    wg = r.crossover_frequency
    assert G(1j * wg) * C(1j * wg) == pytest.approx(-np.exp(1j * np.deg2rad(45.0)), abs=1e-9)
    assert r.achieved_phase_margin == pytest.approx(45.0, abs=1e-6)


def test_infeasible_specification_says_why():
    with pytest.raises(ValueError, match="phase margin 50.0 deg cannot be met.*do not intersect"):
        tune_pid_pole_placement_phase_margin(G_2ND, 5.0, 0.5, 50.0)


def test_narrow_scan_range_misses_the_solution():
    with pytest.raises(ValueError, match="widen w_bounds"):
        tune_pid_pole_placement_phase_margin(G_INT, 10.0, 1.0, 60.0, w_bounds=(100.0, 1000.0))


@pytest.mark.parametrize("kw,name", [(dict(overshoot=0.0), "overshoot"), (dict(overshoot=100.0), "overshoot"),
                                     (dict(settling_time=-1.0), "settling_time"),
                                     (dict(phase_margin_deg=0.0), "phase_margin_deg"),
                                     (dict(derivative_filter_frequency=0.0), "derivative_filter_frequency")])
def test_bad_specification(kw, name):
    args = dict(overshoot=10.0, settling_time=1.0, phase_margin_deg=60.0)
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        tune_pid_pole_placement_phase_margin(G_INT, **args)


def test_mimo_or_discrete_plant_refused():
    with pytest.raises(ValueError, match="SISO"):
        tune_pid_pole_placement_phase_margin(control.ss(-np.eye(2), np.eye(2), np.eye(2), 0), 10, 1, 60)
    with pytest.raises(ValueError, match="continuous"):
        tune_pid_pole_placement_phase_margin(control.c2d(G_2ND, 0.1), 10, 1, 60)
