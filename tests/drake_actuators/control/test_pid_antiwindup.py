"""Saturated PID with anti-windup (add_pid(..., anti_windup=...)): windup with and without it,
against closed forms."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import Linearize

from drake_actuators.control.linear import from_linear_system
from drake_actuators.control.pid import (PidGains, SaturatedPid, default_tracking_time,
                                         make_pid_diagram)

GAINS = PidGains(kp=2.915, ki=4.129, kd=0.007, derivative_filter_frequency=200.0)
PI = PidGains(kp=1.0, ki=4.0, kd=0.0)          # windup test loop: kp e0 = 1, ki e0 = 4 /s
HI = 2.0                                       # output limit: u = 1 + 4 t reaches it at t = 0.25 s


def _run(d, times, error_of_t, sample=lambda d, c: d.GetOutputPort("control").Eval(c)[0]):
    """Outputs at ``times`` with the error e(t) = reference - 0 piecewise constant, changed at
    the switching instants of ``error_of_t`` = [(t_start, e), ...]."""
    ctx = d.CreateDefaultContext()
    d.GetInputPort("measurement").FixValue(ctx, [0.0])
    switches = list(error_of_t)
    d.GetInputPort("reference").FixValue(ctx, [switches.pop(0)[1]])
    sim = Simulator(d, ctx)
    sim.get_mutable_integrator().set_target_accuracy(1e-12)   # continuous forms: converged
    out = []
    for t in times:
        while switches and switches[0][0] <= t:
            ts, e = switches.pop(0)
            sim.AdvanceTo(ts)
            d.GetInputPort("reference").FixValue(sim.get_mutable_context(), [e])
        sim.AdvanceTo(t)
        out.append(sample(d, sim.get_context()))
    return np.array(out)


def _integral(d):
    leaf = d.GetSubsystemByName("pid_aw")
    return lambda dd, c: leaf.GetOutputPort("integral").Eval(leaf.GetMyContextFromRoot(c))[0]


@pytest.mark.parametrize("aw", ["clamping", "back_calculation"])
@pytest.mark.parametrize("form", ["continuous", "sampled"])
def test_inside_the_limits_it_is_the_plain_pid(aw, form):
    kw = dict(form=form, period=1e-3 if form == "sampled" else None, output_limits=(-1e3, 1e3))
    times = (np.arange(40) + 0.5) * 1e-3
    steps = [(0.0, 1.0), (0.02, -0.5)]
    plain = _run(make_pid_diagram(GAINS, **kw), times, steps)
    aw_u = _run(make_pid_diagram(GAINS, anti_windup=aw, **kw), times, steps)
    np.testing.assert_allclose(aw_u, plain, rtol=1e-9, atol=1e-9)
    assert np.max(np.abs(plain)) > 1.0                      # a real signal, not zeros
    if form == "continuous":                                 # and it linearizes to C(s)
        d = make_pid_diagram(GAINS, anti_windup=aw, **kw)
        ctx = d.CreateDefaultContext()
        for n in ("reference", "measurement"):
            d.GetInputPort(n).FixValue(ctx, [0.0])
        C = from_linear_system(Linearize(d, ctx, input_port_index=d.GetInputPort(
            "reference").get_index(), output_port_index=d.GetOutputPort("control").get_index()))
        wd = GAINS.derivative_filter_pole
        for w in (0.3, 30.0, 3000.0):
            s = 1j * w
            assert complex(C(s)) == pytest.approx(
                GAINS.kp + GAINS.ki / s + GAINS.kd * s / (s / wd + 1), rel=1e-9)


def test_continuous_windup_with_and_without_anti_windup_closed_form():
    """e = 1 for 1 s (u = 1 + x_i saturates at 2 from t = 0.25 s), then e = -1.

    Without anti-windup x_i(1) = 4 and the output stays on its limit until
    -1 + 4 - 4 (t - 1) < 2, i.e. 0.25 s after the reversal; with clamping x_i stops at
    HI - kp e = 1 and the output leaves at once; with back-calculation (T_t = 0.1 s)
    x_i -> 1 + ki e T_t = 1.4 as 1.4 - 0.4 exp(-(t - 0.25)/T_t)."""
    times = np.array([0.2, 0.5, 0.999, 1.1, 1.2, 1.3, 1.4])
    steps = [(0.0, 1.0), (1.0, -1.0)]
    kw = dict(form="continuous", output_limits=(-HI, HI))
    u = _run(make_pid_diagram(PI, **kw), times, steps)
    np.testing.assert_allclose(u[:5], [1.8, 2.0, 2.0, 2.0, 2.0], rtol=1e-6)
    np.testing.assert_allclose(u[5:], [-1 + 4 - 4 * 0.3, -1 + 4 - 4 * 0.4], rtol=1e-6)

    d = make_pid_diagram(PI, anti_windup="clamping", **kw)
    u = _run(d, times, steps)
    xi = _run(d, times, steps, _integral(d))
    np.testing.assert_allclose(xi[:3], [0.8, 1.0, 1.0], rtol=1e-6)
    np.testing.assert_allclose(u, [1.8, 2.0, 2.0, -0.4, -0.8, -1.2, -1.6], rtol=1e-6)

    Tt = 0.1
    d = make_pid_diagram(PI, anti_windup="back_calculation", tracking_time=Tt, **kw)
    xi = _run(d, times, steps, _integral(d))
    x1 = 1.4 - 0.4 * np.exp(-(1.0 - 0.25) / Tt)
    np.testing.assert_allclose(xi[:3], [0.8, 1.4 - 0.4 * np.exp(-0.25 / Tt),
                                        1.4 - 0.4 * np.exp(-0.749 / Tt)], rtol=1e-5)
    # after the reversal -1 + x_i < 2: unsaturated, x_i' = ki e = -4
    np.testing.assert_allclose(xi[3:], x1 - 4 * (times[3:] - 1.0), rtol=1e-5)


def test_sampled_windup_closed_form():
    """Sampled at T = 0.01 s: x_i[k] = 0.04 k. e = 1 until t = 1.5 s, then e = -1.

    Without anti-windup x_i[150] = 6 and u = min(2, -1 + 6 - 0.04 j) stays at 2 for 0.75 s;
    clamping freezes x_i at the first sample with u > 2 (x_i = 1.04, u = 2.04 at k = 26);
    back-calculation (T_t = 0.05 s) follows x[k+1] - x* = (1 - T/T_t) (x[k] - x*),
    x* = HI - kp + ki T_t = 1.2, from the first saturated sample."""
    T = 0.01
    kw = dict(form="sampled", period=T, output_limits=(-HI, HI))
    steps = [(0.0, 1.0), (1.5, -1.0)]
    times = (np.arange(300) + 0.5) * T
    u = _run(make_pid_diagram(PI, **kw), times, steps)
    after = times > 1.5
    j = np.arange(np.sum(after))                           # samples after the reversal
    np.testing.assert_allclose(u[after], np.clip(-1 + 6 - 0.04 * j, -HI, HI), rtol=1e-12,
                               atol=1e-12)
    assert np.sum(u[after] > HI - 1e-6) in (75, 76)        # 0.75 s of windup (u = 2 at j = 75)

    d = make_pid_diagram(PI, anti_windup="clamping", **kw)
    u = _run(d, times, steps)
    xi = _run(d, times[:150], steps, _integral(d))     # read at (k + 1/2) T: x_i[k + 1]
    np.testing.assert_allclose(xi[:26], 0.04 * np.arange(1, 27), rtol=1e-12)
    np.testing.assert_allclose(xi[25:], 1.04, rtol=1e-12)
    assert np.sum(u[after] >= HI) == 0                     # leaves the limit at the reversal
    assert u[after][0] == pytest.approx(-1 + 1.04, rel=1e-12)

    Tt = 0.05
    d = make_pid_diagram(PI, anti_windup="back_calculation", tracking_time=Tt, **kw)
    xi = _run(d, times[:150], steps, _integral(d))
    k0 = 26                                                # first sample with u = 1 + x_i > 2
    k = np.arange(1, 151)                                  # xi[i] = x_i[i + 1]
    want = np.where(k <= k0, 0.04 * k, 1.2 + (1 - T / Tt) ** (k - k0) * (0.04 * k0 - 1.2))
    np.testing.assert_allclose(xi, want, rtol=1e-12)
    assert xi[-1] == pytest.approx(1.2, rel=1e-9)


def test_esea_windup_at_the_48_v_supply():
    """The sampled ESEA (Section 4 spring, output locked, Table 2 gains) asked for twice its
    stall force K_t 48 V / (R r) for 0.2 s, then for 0 N.

    Without anti-windup (the paper's controller) the integral has wound up to
    x_i = ki int(r - F) dt ~ 1.2e4 V, and after the release the force is held where the PID's
    output equals the stall voltage of that force, -kp F + x_i = R r F / K_t: the integral
    unwinds only through ki F, with the time constant (kp + R r / K_t) / ki = 0.71 s. With
    clamping the force is back at 0 within a few ms."""
    from analysis import simulate
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA_SEC4 as P4
    from diagrams.esea import build_esea
    m, r, g = P4.motor, P4.transmission.ratio, P4.gains
    f_stall = m.torque_constant * P4.supply_voltage / (m.armature_resistance * r)
    ref = lambda t: 2 * f_stall if t < 0.2 else 0.0
    runs = {}
    for aw in (None, "clamping"):
        d = build_esea(P4, controller="sampled", anti_windup=aw)
        runs[aw] = simulate(d, 0.4, inputs={"force_reference": ref}, log=["force", "voltage"],
                            log_period=1e-4, max_step=1e-4, compiled=True)
    t = runs[None].time
    for res in runs.values():                 # saturated at +48 V, stalled, before the release
        k = np.searchsorted(t, 0.19)
        assert res["voltage"][k] == pytest.approx(48.0, abs=1e-9)
        assert res["force"][k] == pytest.approx(f_stall, rel=2e-3)
    # without anti-windup: the integral of the error, then the quasi-static hold
    f = runs[None]["force"]
    e = np.array([ref(x) for x in t]) - f
    xi = g.ki * np.concatenate([[0.0], np.cumsum(0.5 * (e[1:] + e[:-1]) * np.diff(t))])
    k2 = np.searchsorted(t, 0.2)
    # F <= F_stall, so F_stall <= e <= 2 F_stall while the reference is 2 F_stall
    assert g.ki * 0.2 * f_stall * (1 - 2e-3) <= xi[k2] <= g.ki * 0.2 * 2 * f_stall
    assert xi[k2] > 200 * P4.supply_voltage                # wound far past the 48 V it can act
    hold = 1.0 / (g.kp + m.armature_resistance * r / m.torque_constant)
    for tq in (0.3, 0.35, 0.4):
        k = min(np.searchsorted(t, tq), t.size - 1)
        assert f[k] == pytest.approx(xi[k] * hold, rel=0.01)
        assert f[k] > 0.2 * f_stall                      # still kilonewtons after the release
    tau = (g.kp + m.armature_resistance * r / m.torque_constant) / g.ki
    k3, k4 = np.searchsorted(t, 0.3), min(np.searchsorted(t, 0.4), t.size - 1)
    assert f[k4] / f[k3] == pytest.approx(np.exp(-(t[k4] - t[k3]) / tau), rel=0.01)
    # clamping: no windup, the force follows the 0 N reference
    fc = runs["clamping"]["force"]
    after = t > 0.25
    assert np.max(np.abs(fc[after])) < 1e-3 * f_stall


def test_default_tracking_time_and_errors():
    assert default_tracking_time(GAINS) == pytest.approx(
        np.sqrt(GAINS.kp / GAINS.ki * GAINS.kd / GAINS.kp), rel=1e-15)
    assert default_tracking_time(PI) == pytest.approx(0.25, rel=1e-15)   # T_i = kp / ki
    with pytest.raises(ValueError, match="needs a tracking_time"):
        default_tracking_time(PidGains(0.0, 1.0, 0.0))
    with pytest.raises(ValueError, match=r"needs output_limits"):
        make_pid_diagram(PI, anti_windup="clamping")
    with pytest.raises(ValueError, match=r"anti_windup = 'reset' is not allowed"):
        make_pid_diagram(PI, output_limits=(-1, 1), anti_windup="reset")
    with pytest.raises(ValueError, match=r"tracking_time = -1.*finite and > 0"):
        make_pid_diagram(PI, output_limits=(-1, 1), anti_windup="back_calculation",
                         tracking_time=-1.0)
    with pytest.raises(ValueError, match=r"T/T_t < 2"):
        make_pid_diagram(PI, form="sampled", period=0.1, output_limits=(-1, 1),
                         anti_windup="back_calculation", tracking_time=0.04)
    with pytest.raises(ValueError, match=r"only used with anti_windup='back_calculation'"):
        make_pid_diagram(PI, output_limits=(-1, 1), anti_windup="clamping", tracking_time=0.1)
    with pytest.raises(ValueError, match=r"method='split'"):
        make_pid_diagram(PI, form="sampled", period=0.01, output_limits=(-1, 1),
                         anti_windup="clamping", method="tustin")
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA
    from diagrams.esea import build_esea
    with pytest.raises(ValueError, match=r"needs controller = 'sampled'.*\+-48"):
        build_esea(LEAL_JUNIOR_2016_ESEA, anti_windup="clamping")
    # the leaf converts to AutoDiffXd and Expression (linearization, the compiled path)
    leaf = SaturatedPid(PI, (-1.0, 1.0), "clamping", None, 0.01)
    assert leaf.ToAutoDiffXd() is not None and leaf.ToSymbolic() is not None
