import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, LogVectorOutput

from diagrams.cases.penzlin_2019 import PENZLIN_2019_PE, PENZLIN_2019_PENDULUM
from drake_actuators.mechanical.clutched_spring import (ClutchedParallelSpring,
                                                        ClutchedSpringParams, EndStopParams,
                                                        EndStops)
from drake_actuators.mechanical.contact import ContactParams, contact_law
from drake_actuators.mechanical.pendulum import Pendulum
from tests.conformity import (check_feedthrough, check_linearization_fd, check_scalar_conversion,
                              fix_inputs)

K = 30.0
#: the required fields the tests do not vary: the 10 kHz update, phi_eq = 0.35 rad at t = 0
BASE = dict(stiffness=K, update_period=1e-4, initial_equilibrium=0.35)


def _sp(**kw):
    return ClutchedSpringParams(**{**BASE, **kw})
SP_OUT = ["torque", "engaged", "equilibrium_angle", "stored_energy", "released_energy"]


def _spring_ctx(params, q, cmd, x=None, w=0.0):
    s = ClutchedParallelSpring(params)
    ctx = s.CreateDefaultContext()
    if x is not None:
        ctx.SetDiscreteState(np.asarray(x, float))
    fix_inputs(s, ctx, {"angle": q, "angular_velocity": w, "clutch_command": cmd})
    return s, ctx


def _outputs(s, ctx):
    return {n: s.GetOutputPort(n).Eval(ctx)[0] for n in SP_OUT}


def _step(s, ctx):
    """Apply one periodic clutch update in place."""
    ctx.SetDiscreteState(s.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0).CopyToVector())


def test_ports_and_defaults():
    s = ClutchedParallelSpring(_sp())
    assert [s.get_input_port(i).get_name() for i in range(3)] == \
        ["angle", "angular_velocity", "clutch_command"]
    assert [s.get_output_port(i).get_name() for i in range(s.num_output_ports())] == SP_OUT
    ctx = s.CreateDefaultContext()
    assert ctx.num_continuous_states() == 0
    np.testing.assert_array_equal(ctx.get_discrete_state_vector().CopyToVector(), [0.0, 0.35, 0.0])
    assert PENZLIN_2019_PE.stiffness == 30.0 and PENZLIN_2019_PE.fixed_equilibrium == 0.35
    with pytest.raises(TypeError):      # the update period and phi_eq(0) have no default
        ClutchedSpringParams(K)
    s2 = ClutchedParallelSpring(_sp(initially_engaged=True,
                                                     initial_equilibrium=0.1))
    fix_inputs(s2, c2 := s2.CreateDefaultContext(),
               {"angle": 0.3, "angular_velocity": 0.0, "clutch_command": 1.0})
    assert s2.GetOutputPort("torque").Eval(c2)[0] == pytest.approx(K * (0.1 - 0.3), rel=1e-12)


def test_periodic_event_period():
    s = ClutchedParallelSpring(_sp(update_period=2.5e-3))
    attr = s.GetUniquePeriodicDiscreteUpdateAttribute()
    assert attr.period_sec() == 2.5e-3 and attr.offset_sec() == 0.0


def test_latch_at_current_angle_stores_zero_then_holds_law():
    s, ctx = _spring_ctx(_sp(), q=0.2, cmd=0.0)
    y = _outputs(s, ctx)
    assert y["torque"] == 0.0 and y["engaged"] == 0.0 and y["stored_energy"] == 0.0
    _step(s, ctx)                          # command release: nothing changes
    assert _outputs(s, ctx)["engaged"] == 0.0
    s.GetInputPort("clutch_command").FixValue(ctx, [1.0])
    _step(s, ctx)
    y = _outputs(s, ctx)
    assert y["engaged"] == 1.0 and y["equilibrium_angle"] == 0.2
    assert y["torque"] == 0.0 and y["stored_energy"] == 0.0 and y["released_energy"] == 0.0
    for q in [0.5, -0.1, 0.2 + 1e-3]:
        s.GetInputPort("angle").FixValue(ctx, [q])
        _step(s, ctx)                      # engaged and still commanded: latch does not move
        y = _outputs(s, ctx)
        assert y["equilibrium_angle"] == 0.2
        assert y["torque"] == pytest.approx(K * (0.2 - q), rel=1e-12)
        assert y["stored_energy"] == pytest.approx(0.5 * K * (0.2 - q) ** 2, rel=1e-12)
    # the sign convention: the spring pulls the load back toward phi_eq
    s.GetInputPort("angle").FixValue(ctx, [0.3])
    assert _outputs(s, ctx)["torque"] < 0


def test_fixed_equilibrium_mode():
    s, ctx = _spring_ctx(PENZLIN_2019_PE, q=-0.1, cmd=1.0)
    _step(s, ctx)
    y = _outputs(s, ctx)
    assert y["engaged"] == 1.0 and y["equilibrium_angle"] == 0.35
    assert y["torque"] == pytest.approx(30.0 * (0.35 + 0.1), rel=1e-12)
    assert y["stored_energy"] == pytest.approx(0.5 * 30.0 * 0.45 ** 2, rel=1e-12)
    # release and re-engage at another angle: the equilibrium is 0.35 again
    s.GetInputPort("clutch_command").FixValue(ctx, [0.0]); _step(s, ctx)
    s.GetInputPort("angle").FixValue(ctx, [0.7])
    s.GetInputPort("clutch_command").FixValue(ctx, [0.5]); _step(s, ctx)   # 0.5 engages
    y = _outputs(s, ctx)
    assert y["engaged"] == 1.0 and y["equilibrium_angle"] == 0.35
    assert y["torque"] == pytest.approx(30.0 * (0.35 - 0.7), rel=1e-12)


def test_release_moves_energy_to_released():
    s, ctx = _spring_ctx(_sp(), q=0.6, cmd=0.0, x=[1.0, 0.1, 0.25])
    y0 = _outputs(s, ctx)
    E = 0.5 * K * 0.5 ** 2
    assert y0["stored_energy"] == pytest.approx(E, rel=1e-12)
    _step(s, ctx)
    y1 = _outputs(s, ctx)
    assert y1["engaged"] == 0.0 and y1["torque"] == 0.0 and y1["stored_energy"] == 0.0
    assert y1["released_energy"] == pytest.approx(0.25 + E, rel=1e-12)
    assert y1["stored_energy"] + y1["released_energy"] == \
        pytest.approx(y0["stored_energy"] + y0["released_energy"], rel=1e-12)
    assert y1["equilibrium_angle"] == 0.1          # kept, unused
    # released and still released: nothing more is added, whatever the angle
    s.GetInputPort("angle").FixValue(ctx, [-1.0]); _step(s, ctx)
    assert _outputs(s, ctx)["released_energy"] == pytest.approx(0.25 + E, rel=1e-12)
    assert s.GetInputPort("clutch_command").Eval(ctx)[0] < 0.5


def _pendulum_spring_diagram(spring_params, pend_params=PENZLIN_2019_PENDULUM, stops=None):
    b = DiagramBuilder()
    p = b.AddNamedSystem("load", Pendulum(pend_params))
    s = b.AddNamedSystem("pe", ClutchedParallelSpring(spring_params))
    n_in = 2 if stops is None else 3
    add = b.AddSystem(Adder(n_in, 1))
    b.Connect(p.GetOutputPort("angle"), s.GetInputPort("angle"))
    b.Connect(p.GetOutputPort("angular_velocity"), s.GetInputPort("angular_velocity"))
    b.Connect(s.GetOutputPort("torque"), add.get_input_port(0))
    b.ExportInput(add.get_input_port(1), "drive_torque")
    if stops is not None:
        e = b.AddNamedSystem("stops", EndStops(stops))
        b.Connect(p.GetOutputPort("angle"), e.GetInputPort("angle"))
        b.Connect(p.GetOutputPort("angular_velocity"), e.GetInputPort("angular_velocity"))
        b.Connect(e.GetOutputPort("torque"), add.get_input_port(2))
    b.Connect(add.get_output_port(), p.GetInputPort("torque"))
    b.ExportInput(s.GetInputPort("clutch_command"), "clutch_command")
    log = LogVectorOutput(p.GetOutputPort("angle"), b, publish_period=1e-3)
    d = b.Build()
    return d, p, s, log


def _simulator(d, q0, w0=0.0, cmd=1.0, tau=0.0, accuracy=1e-9):
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    d.GetInputPort("clutch_command").FixValue(ctx, [cmd])
    d.GetInputPort("drive_torque").FixValue(ctx, [tau])
    p = d.GetSubsystemByName("load")
    p.GetMyMutableContextFromRoot(ctx).SetContinuousState([q0, w0])
    sim.get_mutable_integrator().set_target_accuracy(accuracy)
    sim.get_mutable_integrator().set_maximum_step_size(1e-3)
    sim.Initialize()
    return sim


def test_engaged_spring_with_pendulum_oscillates_at_closed_form():
    sp = _sp(update_period=1e-3, initially_engaged=True,
                              initial_equilibrium=0.0)
    d, p, s, log = _pendulum_spring_diagram(sp)
    sim = _simulator(d, q0=0.01)
    sim.AdvanceTo(3.0)
    data = log.FindLog(sim.get_context())
    t, q = data.sample_times(), data.data()[0]
    i = np.nonzero(np.diff(np.sign(q)) != 0)[0]
    tz = t[i] - q[i] * (t[i + 1] - t[i]) / (q[i + 1] - q[i])   # linear interpolation of crossings
    period = 2 * np.mean(np.diff(tz))
    Pp = PENZLIN_2019_PENDULUM
    omega = np.sqrt((K + Pp.mass * Pp.g * Pp.length) / Pp.effective_inertia)
    assert period == pytest.approx(2 * np.pi / omega, rel=2e-4)
    assert np.max(np.abs(q)) == pytest.approx(0.01, rel=1e-4)   # no energy gained or lost


def test_latch_release_energy_bookkeeping_in_simulation():
    """load energy + stored + released is conserved through an engage (at the current angle),
    a swing against the spring and a release."""
    d, p, s, _ = _pendulum_spring_diagram(_sp(update_period=1e-3))
    sim = _simulator(d, q0=0.3, w0=1.0, cmd=0.0)
    ctx = sim.get_mutable_context()
    pc, sc = p.GetMyContextFromRoot(ctx), s.GetMyContextFromRoot(ctx)

    def total():
        return (p.GetOutputPort("stored_energy").Eval(pc)[0]
                + s.GetOutputPort("stored_energy").Eval(sc)[0]
                + s.GetOutputPort("released_energy").Eval(sc)[0])

    E0 = total()
    sim.AdvanceTo(0.2005)
    assert s.GetOutputPort("engaged").Eval(sc)[0] == 0.0
    d.GetInputPort("clutch_command").FixValue(ctx, [1.0])
    q_before = p.GetOutputPort("angle").Eval(pc)[0]
    sim.AdvanceTo(0.2015)            # one update at t = 0.201 latches
    assert s.GetOutputPort("engaged").Eval(sc)[0] == 1.0
    assert s.GetOutputPort("equilibrium_angle").Eval(sc)[0] == pytest.approx(q_before, abs=5e-3)
    sim.AdvanceTo(0.5005)
    Es = s.GetOutputPort("stored_energy").Eval(sc)[0]
    assert Es > 0.01                 # the swing loaded the spring
    assert total() == pytest.approx(E0, rel=1e-6)
    d.GetInputPort("clutch_command").FixValue(ctx, [0.0])
    sim.AdvanceTo(0.5015)            # release at t = 0.501
    assert s.GetOutputPort("engaged").Eval(sc)[0] == 0.0
    assert s.GetOutputPort("torque").Eval(sc)[0] == 0.0
    assert s.GetOutputPort("released_energy").Eval(sc)[0] == pytest.approx(Es, rel=0.05)
    assert total() == pytest.approx(E0, rel=1e-6)
    sim.AdvanceTo(1.0)
    assert total() == pytest.approx(E0, rel=1e-6)


def test_autodiff_latch_carries_derivative_and_conversion():
    params = _sp()
    s = ClutchedParallelSpring(params)
    inputs = {"angle": 0.2, "angular_velocity": 0.3, "clutch_command": 1.0}
    for x in ([0.0, 0.35, 0.0], [1.0, 0.1, 0.5]):
        check_scalar_conversion(s, inputs, x=x)
    ad = s.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    ad.GetInputPort("angle").FixValue(ctx, [AutoDiffXd(0.2, [1.0])])
    ad.GetInputPort("angular_velocity").FixValue(ctx, [AutoDiffXd(0.0, [0.0])])
    ad.GetInputPort("clutch_command").FixValue(ctx, [AutoDiffXd(1.0, [0.0])])
    xd = ad.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0).CopyToVector()
    assert xd[0].value() == 1.0 and xd[1].value() == 0.2
    np.testing.assert_allclose(xd[1].derivatives(), [1.0])     # phi_eq = angle
    ctx.SetDiscreteState(xd)
    tau = ad.GetOutputPort("torque").Eval(ctx)[0]
    assert tau.value() == 0.0
    np.testing.assert_allclose(tau.derivatives(), [K - K])     # K (phi_eq(q) - q)
    sym = s.ToSymbolic()
    sctx = sym.CreateDefaultContext()
    fix_inputs(sym, sctx, inputs)
    xs = sym.EvalUniquePeriodicDiscreteUpdate(sctx).get_vector(0).CopyToVector()
    assert [x.Evaluate() for x in xs] == [1.0, 0.2, 0.0]


def test_feedthrough_and_linearization():
    s = ClutchedParallelSpring(_sp(initially_engaged=True))
    check_feedthrough(s, {("angle", "torque"): True, ("angle", "stored_energy"): True,
                          ("angle", "engaged"): False, ("angle", "equilibrium_angle"): False,
                          ("angle", "released_energy"): False,
                          ("angular_velocity", "torque"): False,
                          ("clutch_command", "torque"): False,
                          ("clutch_command", "engaged"): False})
    lin = check_linearization_fd(s, {"angle": 0.5, "angular_velocity": 0.0, "clutch_command": 1.0},
                                 [1.0, 0.35, 0.0], "angle", "torque")
    np.testing.assert_allclose(lin.D(), [[-K]], rtol=1e-12)


@pytest.mark.parametrize("kw,field", [
    (dict(stiffness=0.0), "stiffness"), (dict(stiffness=-1.0), "stiffness"),
    (dict(stiffness=K, update_period=0.0), "update_period"),
    (dict(stiffness=K, fixed_equilibrium=float("nan")), "fixed_equilibrium"),
    (dict(stiffness=K, initial_equilibrium=float("inf")), "initial_equilibrium"),
    (dict(stiffness=K, initially_engaged=2), "initially_engaged")])
def test_spring_param_errors(kw, field):
    with pytest.raises(ValueError, match=field):
        ClutchedSpringParams(**{**BASE, **kw})


def test_type_errors():
    with pytest.raises(TypeError):
        ClutchedParallelSpring(EndStopParams(-1.0, 1.0, 1e3))
    with pytest.raises(TypeError):
        EndStops(_sp())


# ---------------------------------------------------------------- end stops
H, C = 2e4, 40.0
STOPS = EndStopParams(lower=-np.pi / 3, upper=np.pi / 3, stiffness=H, damping=C)  # 120 deg range
ES_OUT = ["torque", "in_contact", "stored_energy", "loss_power"]


def _stops(q, w, params=STOPS):
    e = EndStops(params)
    ctx = fix_inputs(e, e.CreateDefaultContext(), {"angle": q, "angular_velocity": w})
    return {n: e.GetOutputPort(n).Eval(ctx)[0] for n in ES_OUT}


def test_end_stops_closed_form_and_power_balance():
    lo, up = STOPS.lower, STOPS.upper
    assert _stops(0.0, 3.0) == {n: 0.0 for n in ES_OUT}
    y = _stops(up + 1e-3, 0.5)                 # into the upper stop: pushed back (-)
    assert y["torque"] == pytest.approx(-(H * 1e-3 + C * 0.5), rel=1e-12)
    assert y["in_contact"] == 1.0
    assert y["stored_energy"] == pytest.approx(0.5 * H * 1e-6, rel=1e-12)
    y = _stops(lo - 1e-3, -0.5)                # into the lower stop: pushed forward (+)
    assert y["torque"] == pytest.approx(H * 1e-3 + C * 0.5, rel=1e-12)
    assert y["loss_power"] == pytest.approx(C * 0.25, rel=1e-12)
    law = contact_law(ContactParams(H, C), 1e-3, 0.5)
    assert y["torque"] == pytest.approx(law["force"], rel=1e-12)
    for q, w in [(up + 1e-3, 0.5), (up + 1e-3, -0.2), (lo - 1e-3, 0.3), (lo - 1e-4, 1.0),
                 (up + 1e-4, -1.0)]:
        y = _stops(q, w)
        pen_up, pen_lo = max(q - up, 0), max(lo - q, 0)
        dE = H * pen_up * w - H * pen_lo * w
        assert -y["torque"] * w == pytest.approx(dE + y["loss_power"], rel=1e-12, abs=1e-15)
        assert y["loss_power"] >= 0


def test_end_stop_holds_driven_pendulum():
    """A pendulum driven by a constant 40 N m into the upper stop stays within a small penetration
    and settles at the static deflection."""
    tau = 40.0
    h = 1e6
    stops = EndStopParams(lower=-0.5, upper=0.5, stiffness=h, damping=200.0)
    d, p, s, log = _pendulum_spring_diagram(_sp(update_period=1e-3),
                                            stops=stops)
    sim = _simulator(d, q0=0.0, cmd=0.0, tau=tau, accuracy=1e-6)
    sim.AdvanceTo(2.0)
    q = log.FindLog(sim.get_context()).data()[0]
    mgl = PENZLIN_2019_PENDULUM.gravity_gain
    # the work done up to the stop bounds the impact energy: h pen^2/2 <= tau (0.5 + pen)
    pen_max = np.max(q) - 0.5
    assert 0 < pen_max < np.sqrt(2 * tau * 0.51 / h) < 0.01
    assert np.min(q) >= -1e-12
    q_end = p.GetOutputPort("angle").Eval(p.GetMyContextFromRoot(sim.get_context()))[0]
    assert q_end - 0.5 == pytest.approx((tau - mgl * np.sin(0.5)) / h, rel=0.02)


def test_end_stops_conversion_feedthrough_errors():
    e = EndStops(STOPS)
    for q, w in [(STOPS.upper + 1e-3, 0.5), (STOPS.lower - 1e-3, -0.5), (0.0, 1.0)]:
        check_scalar_conversion(e, {"angle": q, "angular_velocity": w})
    expected = {(u, y): True for u in ["angle", "angular_velocity"] for y in ES_OUT}
    expected[("angular_velocity", "stored_energy")] = False     # h pen^2/2 needs only the angle
    check_feedthrough(e, expected)
    check_linearization_fd(e, {"angle": STOPS.upper + 1e-3, "angular_velocity": 0.5}, None,
                           "angle", "torque")
    with pytest.raises(ValueError, match="lower"):
        EndStopParams(lower=0.5, upper=0.5, stiffness=H)
    with pytest.raises(ValueError, match="lower"):
        EndStopParams(lower=1.0, upper=-1.0, stiffness=H)
    with pytest.raises(ValueError, match="stiffness"):
        EndStopParams(lower=-1.0, upper=1.0, stiffness=0.0)
    with pytest.raises(ValueError, match="damping"):
        EndStopParams(lower=-1.0, upper=1.0, stiffness=H, damping=-1.0)
