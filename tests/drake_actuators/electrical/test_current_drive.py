import numpy as np
import pytest
from pydrake.symbolic import Expression, Variable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Integrator

from diagrams.cases.penzlin_2019 import ASSUMPTIONS, PENZLIN_2019_DRIVE
from drake_actuators.electrical.current_drive import CurrentControlledDrive, CurrentDriveParams
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)

P = PENZLIN_2019_DRIVE
OUTPUTS = ["current", "torque", "voltage", "electrical_power", "loss_power", "stored_energy"]
BANDWIDTH_HZ = ASSUMPTIONS["current_loop_bandwidth_hz"]["value"]    # assumed: 2 kHz
TAU = 1.0 / (2.0 * np.pi * BANDWIDTH_HZ)  # 79.6 us


def _sim(command, w, t_final, x0=(0.0, 0.0), params=P, max_step=2e-6, accuracy=1e-9):
    """Simulate the drive alone (inputs fixed); return (drive, simulator, context)."""
    d = CurrentControlledDrive(params)
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    ctx.SetContinuousState(np.asarray(x0, float))
    fix_inputs(d, ctx, {"current_command": command, "angular_velocity": w})
    integ = sim.get_mutable_integrator()
    integ.set_target_accuracy(accuracy)
    integ.set_maximum_step_size(max_step)
    integ.request_initial_step_size_target(min(max_step, 1e-7))
    sim.Initialize()
    if t_final > 0:
        sim.AdvanceTo(t_final)
    return d, sim, ctx


def test_table3_constants_and_design():
    assert (P.torque_constant, P.speed_constant, P.resistance, P.inductance) == \
        (0.136, 7.35, 0.29, 0.369e-3)
    assert P.current_limit == 8.0 and P.supply_voltage == ASSUMPTIONS["supply_voltage_v"]["value"] == 48.0
    # pole-zero cancellation: ki/kp = R/L, kp = 2 pi f_bw L
    assert P.kp == pytest.approx(2 * np.pi * 2000.0 * 0.369e-3, rel=1e-14)  # 4.637 V/A
    assert P.ki / P.kp == pytest.approx(0.29 / 0.369e-3, rel=1e-14)         # 785.9 1/s
    assert P.ki == pytest.approx(3644.247, rel=1e-6)
    assert P.closed_loop_time_constant == pytest.approx(TAU, rel=1e-14)
    assert P.closed_loop_bandwidth_hz == pytest.approx(2000.0, rel=1e-14)
    assert P.electrical_time_constant == pytest.approx(1.2724e-3, rel=1e-4)
    # Table 3 consistency: back-EMF constant 1/C_omega equals C_tau to 0.04 %
    assert P.back_emf_constant == pytest.approx(0.136054, rel=1e-5)
    assert abs(P.back_emf_constant - P.torque_constant) / P.torque_constant < 5e-4


def test_ports_and_sizes():
    d = CurrentControlledDrive(P)
    assert [d.get_input_port(k).get_name() for k in range(d.num_input_ports())] == \
        ["current_command", "angular_velocity"]
    assert [d.get_output_port(k).get_name() for k in range(d.num_output_ports())] == OUTPUTS
    assert all(d.get_output_port(k).size() == 1 for k in range(d.num_output_ports()))
    assert d.CreateDefaultContext().num_continuous_states() == 2


def test_outputs_and_derivatives_closed_form():
    d = CurrentControlledDrive(P)
    i, z, cmd, w = 2.0, 1e-3, 5.0, 60.0
    ctx = fix_inputs(d, d.CreateDefaultContext(), {"current_command": cmd, "angular_velocity": w})
    ctx.SetContinuousState([i, z])
    v = P.kp * (cmd - i) + P.ki * z  # 13.9 + 3.64 V, unsaturated
    assert abs(v) < P.supply_voltage
    y = {n: d.GetOutputPort(n).Eval(ctx)[0] for n in OUTPUTS}
    assert y["current"] == i
    assert y["torque"] == pytest.approx(0.136 * i, rel=1e-14)
    assert y["voltage"] == pytest.approx(v, rel=1e-14)
    assert y["electrical_power"] == pytest.approx(v * i, rel=1e-14)
    assert y["loss_power"] == pytest.approx(0.29 * i * i, rel=1e-14)
    assert y["stored_energy"] == pytest.approx(0.5 * 0.369e-3 * i * i, rel=1e-14)
    xd = d.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose(xd, [(v - 0.29 * i - w / 7.35) / 0.369e-3, cmd - i], rtol=1e-14)


def test_step_response_first_order():
    # 5 A step from rest, w = 0: i(t) = 5 (1 - exp(-t/tau)) exactly (pole-zero cancellation)
    d = CurrentControlledDrive(P)
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    fix_inputs(d, ctx, {"current_command": 5.0, "angular_velocity": 0.0})
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    sim.get_mutable_integrator().set_maximum_step_size(2e-6)
    sim.get_mutable_integrator().request_initial_step_size_target(1e-7)
    for t in [0.5 * TAU, TAU, 2 * TAU, 5 * TAU]:
        sim.AdvanceTo(t)
        i = ctx.get_continuous_state_vector().GetAtIndex(0)
        assert i == pytest.approx(5.0 * (1 - np.exp(-t / TAU)), rel=1e-5), t
        if t == TAU:
            assert i / 5.0 == pytest.approx(0.632, abs=1e-3)
    # the initial voltage kp * 5 A = 23.2 V stayed below the 48 V supply (linear response)
    assert P.kp * 5.0 < P.supply_voltage


def test_command_clamped_at_current_limit():
    d = CurrentControlledDrive(P)
    ctx = fix_inputs(d, d.CreateDefaultContext(), {"current_command": 20.0, "angular_velocity": 0.0})
    assert d.GetOutputPort("voltage").Eval(ctx)[0] == pytest.approx(P.kp * 8.0, rel=1e-14)
    fix_inputs(d, ctx, {"current_command": -20.0})
    assert d.GetOutputPort("voltage").Eval(ctx)[0] == pytest.approx(-P.kp * 8.0, rel=1e-14)
    # a 20 A step settles at the 8 A limit, along the same first-order curve
    _, _, ctx = _sim(20.0, 0.0, TAU)
    assert ctx.get_continuous_state_vector().GetAtIndex(0) == \
        pytest.approx(8.0 * (1 - np.exp(-1.0)), rel=1e-5)
    _, _, ctx = _sim(20.0, 0.0, 20 * TAU)
    i, z = ctx.get_continuous_state_vector().CopyToVector()
    assert i == pytest.approx(8.0, rel=1e-6)
    assert P.ki * z == pytest.approx(0.29 * 8.0, rel=1e-5)  # v = R i at steady state
    d2 = CurrentControlledDrive(P)
    c2 = fix_inputs(d2, d2.CreateDefaultContext(), {"current_command": 20.0, "angular_velocity": 0})
    c2.SetContinuousState([i, z])
    assert d2.GetOutputPort("torque").Eval(c2)[0] == pytest.approx(0.136 * 8.0, rel=1e-6)


def test_steady_state_with_back_emf_integral_action():
    # w = 100 rad/s: back-EMF 13.6 V, a constant disturbance rejected with L/R = 1.27 ms
    cmd, w = 5.0, 100.0
    d, _, ctx = _sim(cmd, w, 0.03, max_step=2e-5)
    i, z = ctx.get_continuous_state_vector().CopyToVector()
    i_ss, z_ss, v_ss = d.steady_state(cmd, w)
    assert v_ss == pytest.approx(0.29 * 5.0 + 100.0 / 7.35, rel=1e-14)  # 15.06 V
    assert i == pytest.approx(cmd, abs=1e-6)
    assert z == pytest.approx(z_ss, rel=1e-6)
    assert d.GetOutputPort("voltage").Eval(ctx)[0] == pytest.approx(v_ss, rel=1e-6)
    with pytest.raises(ValueError, match="exceeds the supply"):
        d.steady_state(8.0, 400.0)


def test_voltage_saturation_and_anti_windup():
    # w = 400 rad/s: back-EMF 54.4 V > 48 V supply. The drive cannot deliver +8 A; v saturates at
    # +48 V and the current settles at (48 - 54.42)/R = -22.1 A (regeneration).
    w = 400.0
    d, sim, ctx = _sim(8.0, w, 0.025, max_step=2e-5)  # 20 L/R
    i, z1 = ctx.get_continuous_state_vector().CopyToVector()
    i_sat = (48.0 - w / 7.35) / 0.29
    assert i == pytest.approx(i_sat, rel=1e-6)
    assert d.GetOutputPort("voltage").Eval(ctx)[0] == 48.0
    sim.AdvanceTo(0.05)
    i2, z2 = ctx.get_continuous_state_vector().CopyToVector()
    # integral frozen (without anti-windup it would grow by (8 - i_sat) * 0.025 = 0.75 A s)
    assert z2 == z1
    assert 0 < P.ki * z2 <= P.supply_voltage * (1 + 1e-9)
    # recovery: with w -> 0 the loop is linear at once and reaches 8 A within a few tau
    fix_inputs(d, ctx, {"angular_velocity": 0.0})
    sim.Initialize()
    # (a wound-up integral of 0.75 A s would demand ki z = 2700 V, hold v at +48 V and drive the
    # current far above 8 A, toward V_s/R = 166 A, while it unwinds). The frozen integral is off its R i_ref equilibrium by
    # < V_s / ki, which decays with L/R: within 2.5 % after 30 tau, exact after 20 L/R.
    sim.AdvanceTo(0.05 + 30 * TAU)
    assert ctx.get_continuous_state_vector().GetAtIndex(0) == pytest.approx(8.0, rel=0.025)
    sim.AdvanceTo(0.075)
    i3, z3 = ctx.get_continuous_state_vector().CopyToVector()
    assert i3 == pytest.approx(8.0, rel=1e-5)
    assert P.ki * z3 == pytest.approx(0.29 * 8.0, rel=1e-4)


def test_energy_balance():
    # integral(v i) = delta(L i^2/2) + integral(R i^2) + integral(w/C_omega i), including a
    # saturated phase (command 8 A at w = 380 rad/s saturates, then the back-EMF is removed)
    for w, t_final in [(150.0, 0.004), (380.0, 0.004)]:
        b = DiagramBuilder()
        d = b.AddSystem(CurrentControlledDrive(P))
        cmd = b.AddSystem(ConstantVectorSource([8.0]))
        ws = b.AddSystem(ConstantVectorSource([w]))
        b.Connect(cmd.get_output_port(), d.GetInputPort("current_command"))
        b.Connect(ws.get_output_port(), d.GetInputPort("angular_velocity"))
        ints = {}
        for n in ["electrical_power", "loss_power", "current"]:
            ints[n] = b.AddSystem(Integrator(1))
            b.Connect(d.GetOutputPort(n), ints[n].get_input_port())
        dia = b.Build()
        sim = Simulator(dia)
        sim.get_mutable_integrator().set_target_accuracy(1e-10)
        sim.get_mutable_integrator().set_maximum_step_size(2e-6)
        sim.get_mutable_integrator().request_initial_step_size_target(1e-7)
        sim.AdvanceTo(t_final)
        root = sim.get_context()
        dctx = d.GetMyContextFromRoot(root)
        val = {n: ig.get_output_port().Eval(ig.GetMyContextFromRoot(root))[0]
               for n, ig in ints.items()}
        e_stored = d.GetOutputPort("stored_energy").Eval(dctx)[0]
        e_emf = w / 7.35 * val["current"]
        assert val["electrical_power"] == pytest.approx(e_stored + val["loss_power"] + e_emf,
                                                        rel=1e-6, abs=1e-9)
        if w == 380.0:  # the saturated case was exercised
            assert d.GetOutputPort("voltage").Eval(dctx)[0] == 48.0


def test_scalar_conversion():
    inputs = {"current_command": 6.0, "angular_velocity": 80.0}
    ad, sym = check_scalar_conversion(CurrentControlledDrive(P), inputs, x=[2.0, 1e-3])
    check_scalar_conversion(CurrentControlledDrive(P), inputs, x=[-10.0, 1e-2])  # saturated
    # symbolic: the voltage is an Expression in the symbolic input, equal to the float law
    u = Variable("u")
    ctx = sym.CreateDefaultContext()
    ctx.SetContinuousState([2.0, 1e-3])
    sym.GetInputPort("current_command").FixValue(ctx, [Expression(u)])
    sym.GetInputPort("angular_velocity").FixValue(ctx, [Expression(80.0)])
    v = sym.GetOutputPort("voltage").Eval(ctx)[0]
    assert u in v.GetVariables()
    for uval in [3.0, 20.0, -20.0]:
        ref = np.clip(P.kp * (np.clip(uval, -8, 8) - 2.0) + P.ki * 1e-3, -48, 48)
        assert v.Evaluate({u: uval}) == pytest.approx(ref, rel=1e-13)


def test_feedthrough():
    d = CurrentControlledDrive(P)
    check_feedthrough(d, {
        ("current_command", "voltage"): True,
        ("current_command", "electrical_power"): True,
        ("current_command", "current"): False,
        ("current_command", "torque"): False,
        ("current_command", "loss_power"): False,
        ("current_command", "stored_energy"): False,
        ("angular_velocity", "voltage"): False,
        ("angular_velocity", "current"): False,
    })


@pytest.mark.parametrize("x, inputs", [
    ([2.0, 1e-3], {"current_command": 6.0, "angular_velocity": 80.0}),   # linear region
    ([-10.0, 1e-2], {"current_command": 6.0, "angular_velocity": 380.0}),  # voltage saturated
    ([1.0, 1e-3], {"current_command": 12.0, "angular_velocity": 0.0}),   # command clamped
])
def test_linearization_fd(x, inputs):
    d = CurrentControlledDrive(P)
    for u in ["current_command", "angular_velocity"]:
        for y in ["current", "voltage", "electrical_power"]:
            check_linearization_fd(d, inputs, x, u, y)
    lin = check_linearization_fd(d, inputs, x, "current_command", "voltage")
    if x[0] == 2.0:  # linear region: A = [[-(kp + R)/L, ki/L], [-1, 0]], B = [kp/L, 1], D = kp
        np.testing.assert_allclose(lin.A(), [[-(P.kp + 0.29) / 0.369e-3, P.ki / 0.369e-3],
                                             [-1.0, 0.0]], rtol=1e-12)
        np.testing.assert_allclose(lin.B().ravel(), [P.kp / 0.369e-3, 1.0], rtol=1e-12)
        assert lin.D()[0, 0] == pytest.approx(P.kp, rel=1e-12)
    else:  # saturated or clamped: the command has no effect on v
        assert lin.D()[0, 0] == 0.0


@pytest.mark.parametrize("field, value", [
    ("torque_constant", 0.0), ("speed_constant", -7.35), ("resistance", 0.0),
    ("inductance", -1e-3), ("current_limit", 0.0), ("supply_voltage", -48.0),
    ("kp", 0.0), ("ki", -1.0), ("kp", float("nan")),
])
def test_param_errors(field, value):
    kw = dict(torque_constant=0.136, speed_constant=7.35, resistance=0.29, inductance=0.369e-3,
              current_limit=8.0, supply_voltage=48.0, kp=4.6, ki=3600.0)
    kw[field] = value
    with pytest.raises(ValueError, match=field):
        CurrentDriveParams(**kw)


def test_designed_errors_and_other_bandwidth():
    base = dict(torque_constant=0.136, speed_constant=7.35, resistance=0.29, inductance=0.369e-3,
                current_limit=8.0, supply_voltage=48.0)
    for bw in [0.0, -1.0, float("inf"), float("nan"), "2k"]:
        with pytest.raises(ValueError, match="bandwidth_hz"):
            CurrentDriveParams.designed(**base, bandwidth_hz=bw)
    with pytest.raises(ValueError, match="inductance"):
        CurrentDriveParams.designed(**{**base, "inductance": 0.0}, bandwidth_hz=1000.0)
    with pytest.raises(ValueError, match="current_limit"):
        CurrentDriveParams.designed(**{**base, "current_limit": -8.0}, bandwidth_hz=1000.0)
    p = CurrentDriveParams.designed(**base, bandwidth_hz=1000.0)
    assert p.closed_loop_bandwidth_hz == pytest.approx(1000.0, rel=1e-14)
    assert p.ki / p.kp == pytest.approx(0.29 / 0.369e-3, rel=1e-14)
    with pytest.raises(TypeError):
        CurrentControlledDrive("not params")
