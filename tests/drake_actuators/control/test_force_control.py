"""PD force control (eq. 10) and impedance control (eq. 11) of Calanca et al.."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (ConstantVectorSource, Demultiplexer, LinearSystem,
                                        Linearize, TrajectorySource)
from pydrake.trajectories import PiecewisePolynomial

from analysis.stability import sampled_closed_loop_matrix
from diagrams.cases.calanca_sel import (ASSUMPTIONS, CALANCA_CONTROL_PERIOD,
                                        CALANCA_IMPEDANCE_INNER_GAINS, CALANCA_IMPEDANCE_STIFFNESS,
                                        CALANCA_SEL_GAINS, READINGS)
from drake_actuators.control.force_control import (GravityTorque, GravityTorqueParams,
                                                   ImpedanceParams, PDForceGains,
                                                   make_impedance_controller,
                                                   make_pd_force_controller)
from tests.conformity import check_feedthrough, check_scalar_conversion

J_M, K_SEL = 20.6e-3, 102.0          # Table I
GAINS = CALANCA_SEL_GAINS             # P = 4, D = 8 ms (the adopted reading of Table I's D = 8)
#: Table I's D = 8 read in seconds (an alternative reading, unusable: see the case's READINGS)
GAINS_D_SECONDS = PDForceGains(CALANCA_SEL_GAINS.p, READINGS["D"]["alternatives"]["seconds"])


def _law(g, ref, tau, rate, ff=False):
    return (ref if ff else 0.0) - g.p * (tau - ref) - g.d * rate


def _eval(diagram, **inputs):
    ctx = diagram.CreateDefaultContext()
    for name, v in inputs.items():
        diagram.GetInputPort(name).FixValue(ctx, [v])
    return diagram.GetOutputPort("motor_torque").Eval(ctx)[0]


# ----------------------------------------------------------------------------- constants, params

def test_published_constants():
    assert (GAINS_D_SECONDS.p, GAINS_D_SECONDS.d) == (4.0, 8.0)
    assert (GAINS.p, GAINS.d) == (4.0, 8.0e-3)
    assert (CALANCA_IMPEDANCE_INNER_GAINS.p, CALANCA_IMPEDANCE_INNER_GAINS.d) == (2.0, 0.0)
    assert CALANCA_IMPEDANCE_STIFFNESS == 2.0
    assert CALANCA_CONTROL_PERIOD == pytest.approx(1 / 3000)


@pytest.mark.parametrize("kw, field", [(dict(p=-1.0, d=0.0), "p"), (dict(p=1.0, d=-1e-3), "d"),
                                       (dict(p=np.nan, d=0.0), "p"), (dict(p=1.0, d=np.inf), "d")])
def test_gains_validation(kw, field):
    with pytest.raises(ValueError, match=f"PDForceGains.{field}"):
        PDForceGains(**kw)


def test_builder_errors():
    with pytest.raises(ValueError, match="form"):
        make_pd_force_controller(GAINS, form="digital")
    with pytest.raises(ValueError, match="period"):
        make_pd_force_controller(GAINS, form="sampled")
    with pytest.raises(ValueError, match="period"):
        make_pd_force_controller(GAINS, form="sampled", period=-1e-3)
    with pytest.raises(ValueError, match="delay_steps"):
        make_pd_force_controller(GAINS, delay_steps=1)
    with pytest.raises(ValueError, match="delay_steps"):
        make_pd_force_controller(GAINS, form="sampled", period=1e-3, delay_steps=-1)
    with pytest.raises(ValueError, match="output_limits"):
        make_pd_force_controller(GAINS, output_limits=(1.0, -1.0))
    with pytest.raises(TypeError):
        make_pd_force_controller((4.0, 8e-3))
    with pytest.raises(ValueError, match="k_des"):
        make_impedance_controller(-1.0, CALANCA_IMPEDANCE_INNER_GAINS)
    with pytest.raises(ValueError, match="stiffness_for_q_estimate"):
        make_impedance_controller(2.0, CALANCA_IMPEDANCE_INNER_GAINS, stiffness_for_q_estimate=0.0)
    with pytest.raises(ValueError, match="mgl"):
        ImpedanceParams(k_des=1.0, mgl=np.nan)
    with pytest.raises(ValueError, match="mgl"):
        GravityTorqueParams(mgl=np.inf)


# ----------------------------------------------------------------------------- continuous form

def test_ports_and_feedthrough():
    c = make_pd_force_controller(GAINS)
    assert [c.get_input_port(i).get_name() for i in range(c.num_input_ports())] == \
        ["torque_reference", "torque_measured", "torque_rate_measured"]
    assert [c.get_output_port(i).get_name() for i in range(c.num_output_ports())] == ["motor_torque"]
    names = ["torque_reference", "torque_measured", "torque_rate_measured"]
    check_feedthrough(c, {(u, "motor_torque"): True for u in names})
    s = make_pd_force_controller(GAINS, form="sampled", period=1e-3, delay_steps=2)
    check_feedthrough(s, {(u, "motor_torque"): False for u in names})


@pytest.mark.parametrize("ff", [False, True])
@pytest.mark.parametrize("ref, tau, rate", [(1.0, 0.3, 10.0), (-2.0, 0.5, -40.0), (0.0, 0.0, 0.0)])
def test_continuous_output_equals_law(ref, tau, rate, ff):
    for g in (GAINS, GAINS_D_SECONDS, PDForceGains(0.0, 0.0)):
        c = make_pd_force_controller(g, feedforward=ff)
        got = _eval(c, torque_reference=ref, torque_measured=tau, torque_rate_measured=rate)
        assert got == pytest.approx(_law(g, ref, tau, rate, ff), rel=1e-14, abs=1e-14)


def test_saturation_continuous():
    c = make_pd_force_controller(GAINS, output_limits=(-1.0, None))
    assert _eval(c, torque_reference=-5.0, torque_measured=0.0, torque_rate_measured=0.0) == -1.0
    assert _eval(c, torque_reference=5.0, torque_measured=0.0, torque_rate_measured=0.0) == 20.0


def test_derivative_on_measurement_only():
    """A reference step changes tau_m by exactly P dref (no D kick), a rate change by -D drate."""
    g = PDForceGains(4.0, 50.0)               # a big D makes any kick obvious
    c = make_pd_force_controller(g)
    base = _eval(c, torque_reference=0.0, torque_measured=0.2, torque_rate_measured=1.0)
    step = _eval(c, torque_reference=1.0, torque_measured=0.2, torque_rate_measured=1.0)
    assert step - base == pytest.approx(4.0, rel=1e-14)
    rate = _eval(c, torque_reference=0.0, torque_measured=0.2, torque_rate_measured=2.0)
    assert rate - base == pytest.approx(-50.0, rel=1e-14)
    # in time: a reference step in the sampled loop gives a constant P dref from the first sample
    s = make_pd_force_controller(g, form="sampled", period=1e-3)
    ctx = s.CreateDefaultContext()
    s.GetInputPort("torque_reference").FixValue(ctx, [1.0])
    s.GetInputPort("torque_measured").FixValue(ctx, [0.0])
    s.GetInputPort("torque_rate_measured").FixValue(ctx, [0.0])
    sim = Simulator(s, ctx)
    vals = []
    for n in range(5):
        sim.AdvanceTo((n + 0.5) * 1e-3)
        vals.append(s.GetOutputPort("motor_torque").Eval(sim.get_context())[0])
    np.testing.assert_allclose(vals, 4.0, rtol=1e-14)


def test_scalar_conversion_continuous():
    inputs = dict(torque_reference=1.0, torque_measured=0.3, torque_rate_measured=10.0)
    for ff in (False, True):
        c = make_pd_force_controller(GAINS, feedforward=ff, output_limits=(-50.0, 50.0))
        ad, sym = check_scalar_conversion(c, inputs)
        assert ad is not None and sym is not None
    imp = make_impedance_controller(2.0, GAINS, gravity=0.7)
    check_scalar_conversion(imp, dict(equilibrium_angle=0.2, link_angle=0.5, torque_measured=0.1,
                                      torque_rate_measured=3.0))
    gt = GravityTorque(GravityTorqueParams(0.7))
    check_scalar_conversion(gt, dict(angle=0.4))


def _sel_plant(d_m=0.0):
    """Locked SEL, eqs. (1)-(2) with q = 0: J theta'' + d theta' = tau_m - k theta; outputs [tau_s, tau_s']."""
    A = np.array([[0.0, 1.0], [-K_SEL / J_M, -d_m / J_M]])
    B = np.array([[0.0], [1.0 / J_M]])
    C = K_SEL * np.eye(2)
    return LinearSystem(A, B, C, np.zeros((2, 1)))


def _closed_loop(ctrl, d_m=0.0):
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", _sel_plant(d_m))
    c = b.AddSystem(ctrl)
    demux = b.AddSystem(Demultiplexer(2, 1))
    b.Connect(plant.get_output_port(), demux.get_input_port())
    b.Connect(demux.get_output_port(0), c.GetInputPort("torque_measured"))
    b.Connect(demux.get_output_port(1), c.GetInputPort("torque_rate_measured"))
    b.Connect(c.GetOutputPort("motor_torque"), plant.get_input_port())
    b.ExportInput(c.GetInputPort("torque_reference"), "torque_reference")
    b.ExportOutput(plant.get_output_port(), "torque")
    return b.Build(), plant


@pytest.mark.parametrize("g", [GAINS_D_SECONDS, GAINS])
def test_locked_sel_poles(g):
    """Linearized closed loop = J s^2 + D k s + (P + 1) k, plus the PidController's unobservable
    integral state at 0 (ki = 0). D = 8 s: poles -0.625 and -3.96e4 (1.6 s time constant);
    D = 8 ms: -19.8 +- 156j (25 Hz, zeta = 0.126)."""
    cl, _ = _closed_loop(make_pd_force_controller(g))
    ctx = cl.CreateDefaultContext()
    cl.GetInputPort("torque_reference").FixValue(ctx, [0.0])
    lin = Linearize(cl, ctx)
    eig = np.sort_complex(np.linalg.eigvals(lin.A()))
    want = np.sort_complex(np.r_[0.0, np.roots([J_M, g.d * K_SEL, (g.p + 1) * K_SEL])])
    np.testing.assert_allclose(eig, want, rtol=1e-9, atol=1e-9)
    if g.d == 8.0:
        np.testing.assert_allclose(np.sort(want.real)[:2], [-3.9611e4, -0.62501], rtol=1e-4)
    else:
        np.testing.assert_allclose(want, np.sort_complex([-19.8058 + 156.0930j, -19.8058 - 156.0930j,
                                                          0]), rtol=1e-5)


@pytest.mark.parametrize("ff, gain", [(False, 4.0 / 5.0), (True, 1.0)])
def test_static_gain(ff, gain):
    """Against the locked link, tau_s/tau_ref = P/(P+1) for eq. (10) (0.8), 1 with feedforward."""
    cl, plant = _closed_loop(make_pd_force_controller(GAINS, feedforward=ff))
    ctx = cl.CreateDefaultContext()
    cl.GetInputPort("torque_reference").FixValue(ctx, [1.0])
    sim = Simulator(cl, ctx)
    sim.get_mutable_integrator().set_target_accuracy(1e-9)
    sim.AdvanceTo(1.0)                       # 20 time constants of 1/19.8 s
    tau = cl.GetOutputPort("torque").Eval(sim.get_context())[0]
    assert tau == pytest.approx(gain, rel=1e-6)


# ----------------------------------------------------------------------------- sampled form

def _ramp_diagram(period, delay_steps, slope=3.0, offset=0.5):
    """Sampled controller fed with tau_s = offset + slope t, tau_s' = 0, tau_ref = 0."""
    b = DiagramBuilder()
    c = b.AddSystem(make_pd_force_controller(GAINS, form="sampled", period=period,
                                             delay_steps=delay_steps))
    ramp = b.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        [0.0, 10.0], np.array([[offset, offset + 10.0 * slope]]))))
    zero = b.AddSystem(ConstantVectorSource([0.0]))
    b.Connect(ramp.get_output_port(), c.GetInputPort("torque_measured"))
    b.Connect(zero.get_output_port(), c.GetInputPort("torque_rate_measured"))
    b.Connect(zero.get_output_port(), c.GetInputPort("torque_reference"))
    b.ExportOutput(c.GetOutputPort("motor_torque"), "motor_torque")
    return b.Build()


@pytest.mark.parametrize("delay_steps", [0, 1, 3])
def test_sampled_hold_and_delay(delay_steps):
    """tau_m on [nT, (n+1)T) = -P tau_s((n - N) T) (0 for n < N): held over a period, shifted by N;
    the first sample is taken at t = 0 (the offset is seen on [NT, (N+1)T))."""
    T, slope, offset = 1e-3, 3.0, 0.5
    d = _ramp_diagram(T, delay_steps, slope, offset)
    sim = Simulator(d)
    for n in range(8):
        want = -GAINS.p * (offset + slope * (n - delay_steps) * T) if n >= delay_steps else 0.0
        for frac in (0.01, 0.5, 0.99):       # constant over the interval
            sim.AdvanceTo((n + frac) * T)
            got = d.GetOutputPort("motor_torque").Eval(sim.get_context())[0]
            assert got == pytest.approx(want, abs=1e-12), (n, frac)


def test_sampled_saturation_and_feedforward():
    s = make_pd_force_controller(GAINS, form="sampled", period=1e-3, feedforward=True,
                                 output_limits=(None, 3.0))
    ctx = s.CreateDefaultContext()
    for name, v in dict(torque_reference=0.5, torque_measured=0.25, torque_rate_measured=-10.0).items():
        s.GetInputPort(name).FixValue(ctx, [v])
    sim = Simulator(s, ctx)
    sim.AdvanceTo(0.5e-3)
    want = 0.5 - 4.0 * (0.25 - 0.5) + 8e-3 * 10.0    # 1.58 < 3
    assert s.GetOutputPort("motor_torque").Eval(sim.get_context())[0] == pytest.approx(want, rel=1e-14)
    s.GetInputPort("torque_reference").FixValue(sim.get_mutable_context(), [5.0])
    sim.AdvanceTo(1.5e-3)
    assert s.GetOutputPort("motor_torque").Eval(sim.get_context())[0] == 3.0


def test_sampled_drake_loop_matches_exact_discrete_model():
    """Drake's sampled controller (3 kHz, 1 sample of delay) on the locked SEL reproduces the exact
    ZOH sampled-data model of :func:`analysis.stability.sampled_closed_loop_matrix` (PD on tau_e)."""
    T, d_m, N = CALANCA_CONTROL_PERIOD, ASSUMPTIONS["motor_viscous_damping"]["value"], 1
    ctrl = make_pd_force_controller(GAINS, form="sampled", period=T, delay_steps=N)
    cl, plant = _closed_loop(ctrl, d_m)
    ctx = cl.CreateDefaultContext()
    cl.GetInputPort("torque_reference").FixValue(ctx, [0.0])
    theta0 = 0.01
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    pctx.SetContinuousState([theta0, 0.0])
    sim = Simulator(cl, ctx)
    sim.get_mutable_integrator().set_target_accuracy(1e-12)
    M = sampled_closed_loop_matrix(GAINS.p, T, np.inf, J_M, d_m, k=K_SEL, delay_steps=N,
                                   control="PD_on_tau_e", D=GAINS.d)
    X = np.array([theta0, 0.0, 0.0, 0.0])
    for n in range(1, 40):
        X = M @ X
        sim.AdvanceTo(n * T)
        x = plant.GetMyContextFromRoot(sim.get_context()).get_continuous_state_vector().CopyToVector()
        np.testing.assert_allclose(x, X[:2], rtol=1e-6, atol=1e-9 * (1 + abs(X[1])))


# ----------------------------------------------------------------------------- impedance

def test_impedance_ports():
    imp = make_impedance_controller(2.0, CALANCA_IMPEDANCE_INNER_GAINS)
    assert [imp.get_input_port(i).get_name() for i in range(4)] == \
        ["equilibrium_angle", "link_angle", "torque_measured", "torque_rate_measured"]
    est = make_impedance_controller(2.0, CALANCA_IMPEDANCE_INNER_GAINS, stiffness_for_q_estimate=K_SEL)
    assert est.get_input_port(1).get_name() == "motor_angle"
    assert imp.get_output_port(0).get_name() == "motor_torque"


@pytest.mark.parametrize("mgl", [None, 0.7])
def test_impedance_static_value(mgl):
    g = PDForceGains(2.0, 5e-3)
    q_ref, q, tau, rate = 0.3, 0.55, 0.2, -4.0
    tau_ref = -2.0 * (q - q_ref) + (0.0 if mgl is None else mgl * np.sin(q))
    want = _law(g, tau_ref, tau, rate)
    imp = make_impedance_controller(2.0, g, gravity=mgl)
    got = _eval(imp, equilibrium_angle=q_ref, link_angle=q, torque_measured=tau,
                torque_rate_measured=rate)
    assert got == pytest.approx(want, rel=1e-14)
    # with q estimated from the motor angle: theta = q + tau_s / k
    est = make_impedance_controller(2.0, g, stiffness_for_q_estimate=K_SEL, gravity=mgl)
    got = _eval(est, equilibrium_angle=q_ref, motor_angle=q + tau / K_SEL, torque_measured=tau,
                torque_rate_measured=rate)
    assert got == pytest.approx(want, rel=1e-12)


def test_impedance_sampled_holds():
    imp = make_impedance_controller(2.0, CALANCA_IMPEDANCE_INNER_GAINS, form="sampled",
                                    period=1e-3, delay_steps=1)
    ctx = imp.CreateDefaultContext()
    for name, v in dict(equilibrium_angle=0.0, link_angle=0.5, torque_measured=0.0,
                        torque_rate_measured=0.0).items():
        imp.GetInputPort(name).FixValue(ctx, [v])
    sim = Simulator(imp, ctx)
    sim.AdvanceTo(0.5e-3)
    assert imp.GetOutputPort("motor_torque").Eval(sim.get_context())[0] == 0.0     # delayed
    sim.AdvanceTo(1.5e-3)
    assert imp.GetOutputPort("motor_torque").Eval(sim.get_context())[0] == \
        pytest.approx(2.0 * (-2.0 * 0.5), rel=1e-14)


def test_gravity_torque():
    gt = GravityTorque(GravityTorqueParams(mgl=1.3))
    ctx = gt.CreateDefaultContext()
    gt.get_input_port().FixValue(ctx, [np.pi / 6])
    assert gt.get_output_port().Eval(ctx)[0] == pytest.approx(0.65, rel=1e-14)
    with pytest.raises(TypeError):
        GravityTorque(1.3)
