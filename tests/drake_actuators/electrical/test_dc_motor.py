import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA_MOTOR
from drake_actuators.electrical import DCMotor, DCMotorParams
from tests.conformity import (check_feedthrough, constant_inputs, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)

P = LEAL_JUNIOR_2016_ESEA_MOTOR
INPUTS = {"voltage": 12.0, "load_torque": -0.05}
X = [0.3, 40.0, 2.5]  # angle [rad], angular velocity [rad/s], current [A]
OUTPUTS = ["angle", "angular_velocity", "current", "torque", "electrical_power",
           "stored_energy", "loss_power"]


def _simulate(voltage, load_torque, t_final, log_period=None, params=P):
    b = DiagramBuilder()
    m = constant_inputs(b, b.AddSystem(DCMotor(params)),
                        {"voltage": voltage, "load_torque": load_torque})
    logs = {}
    if log_period is not None:
        for name in ["angular_velocity", "current", "electrical_power", "stored_energy", "loss_power"]:
            logs[name] = LogVectorOutput(m.GetOutputPort(name), b, publish_period=log_period)
    d = b.Build()
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    sim.get_mutable_integrator().set_maximum_step_size(1e-4)
    sim.AdvanceTo(t_final)
    mctx = m.GetMyContextFromRoot(sim.get_context())
    res = {k: lg.FindLog(sim.get_context()) for k, lg in logs.items()}
    return m, mctx, res


def test_table1_constants():
    assert P.armature_inductance == 8.2e-4
    assert P.armature_resistance == 1.03
    assert P.rotor_inertia == 9.51e-5
    assert P.viscous_friction == 4.594e-5
    assert P.back_emf_constant == 0.1469
    assert P.torque_constant == 0.1470


def test_ports_and_sizes():
    m = DCMotor(P)
    assert [m.get_input_port(i).get_name() for i in range(m.num_input_ports())] == \
        ["voltage", "load_torque"]
    assert [m.get_output_port(i).get_name() for i in range(m.num_output_ports())] == OUTPUTS
    for i in range(m.num_output_ports()):
        assert m.get_output_port(i).size() == 1
    ctx = m.CreateDefaultContext()
    assert ctx.num_continuous_states() == 3


def test_outputs_and_derivatives_closed_form():
    m = DCMotor(P)
    ctx = fix_inputs(m, m.CreateDefaultContext(), INPUTS)
    ctx.SetContinuousState(X)
    th, w, i = X
    V, tl = INPUTS["voltage"], INPUTS["load_torque"]
    y = {n: m.GetOutputPort(n).Eval(ctx)[0] for n in OUTPUTS}
    assert y["angle"] == th and y["angular_velocity"] == w and y["current"] == i
    assert y["torque"] == pytest.approx(P.torque_constant * i, rel=1e-14)
    assert y["electrical_power"] == pytest.approx(V * i, rel=1e-14)
    assert y["stored_energy"] == pytest.approx(
        0.5 * P.rotor_inertia * w ** 2 + 0.5 * P.armature_inductance * i ** 2, rel=1e-14)
    assert y["loss_power"] == pytest.approx(
        P.armature_resistance * i ** 2 + P.viscous_friction * w ** 2, rel=1e-14)
    xd = m.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose(xd, [
        w,
        (P.torque_constant * i + tl - P.viscous_friction * w) / P.rotor_inertia,
        (V - P.armature_resistance * i - P.back_emf_constant * w) / P.armature_inductance,
    ], rtol=1e-14)
    # power balance at an arbitrary instant: V i + tau_load w = dE/dt + losses + (Kb - Kt) i w
    # (Table 1 has Kt != Kb by 0.07 %, a small non-conservative conversion term)
    dE = P.rotor_inertia * w * xd[1] + P.armature_inductance * i * xd[2]
    mismatch = (P.back_emf_constant - P.torque_constant) * i * w
    assert y["electrical_power"] + tl * w == pytest.approx(dE + y["loss_power"] + mismatch, rel=1e-12)


def test_feedthrough():
    m = DCMotor(P)
    expected = {(u, y): False for u in ["voltage", "load_torque"] for y in OUTPUTS}
    expected[("voltage", "electrical_power")] = True
    check_feedthrough(m, expected)


def test_scalar_conversion():
    m = DCMotor(P)
    ad, sym = check_scalar_conversion(m, INPUTS, X)
    assert ad.params == P and sym.params == P


@pytest.mark.parametrize("u,y", [("voltage", "current"), ("voltage", "electrical_power"),
                                 ("load_torque", "angular_velocity"), ("voltage", "loss_power")])
def test_linearization_matches_fd(u, y):
    m = DCMotor(P)
    lin = check_linearization_fd(m, INPUTS, X, u, y)
    A = np.array([[0, 1, 0],
                  [0, -P.viscous_friction / P.rotor_inertia, P.torque_constant / P.rotor_inertia],
                  [0, -P.back_emf_constant / P.armature_inductance,
                   -P.armature_resistance / P.armature_inductance]])
    np.testing.assert_allclose(lin.A(), A, rtol=1e-12, atol=1e-12)


def test_no_load_speed_closed_form_simulated():
    V = 48.0
    m, ctx, _ = _simulate(V, 0.0, 0.15)  # ~30 mechanical time constants (tau_m ~ 4.5 ms)
    den = P.torque_constant * P.back_emf_constant + P.armature_resistance * P.viscous_friction
    w0, i0 = P.torque_constant * V / den, P.viscous_friction * V / den
    assert m.steady_state(V) == pytest.approx((w0, i0), rel=1e-14)
    w_sim = m.GetOutputPort("angular_velocity").Eval(ctx)[0]
    i_sim = m.GetOutputPort("current").Eval(ctx)[0]
    assert w_sim == pytest.approx(w0, rel=1e-6)
    assert i_sim == pytest.approx(i0, rel=1e-4, abs=1e-6)
    # the speed is close to V / Kb because C_T is tiny
    assert w0 == pytest.approx(V / P.back_emf_constant, rel=3e-3)


def test_stall_current_closed_form_simulated():
    V = 24.0
    tl_stall = -P.torque_constant * V / P.armature_resistance
    m, ctx, _ = _simulate(V, tl_stall, 0.15)
    w_ss, i_ss = m.steady_state(V, tl_stall)
    assert w_ss == pytest.approx(0.0, abs=1e-10)
    assert i_ss == pytest.approx(V / P.armature_resistance, rel=1e-13)
    assert m.GetOutputPort("angular_velocity").Eval(ctx)[0] == pytest.approx(0.0, abs=1e-5)
    assert m.GetOutputPort("current").Eval(ctx)[0] == pytest.approx(V / P.armature_resistance, rel=1e-6)
    assert m.GetOutputPort("torque").Eval(ctx)[0] == pytest.approx(-tl_stall, rel=1e-6)


def test_steady_state_is_an_equilibrium():
    m = DCMotor(P)
    V, tl = 30.0, 0.4
    w, i = m.steady_state(V, tl)
    ctx = fix_inputs(m, m.CreateDefaultContext(), {"voltage": V, "load_torque": tl})
    ctx.SetContinuousState([0.0, w, i])
    xd = m.EvalTimeDerivatives(ctx).CopyToVector()
    assert xd[1] == pytest.approx(0.0, abs=1e-9 * abs(P.torque_constant * i / P.rotor_inertia))
    assert xd[2] == pytest.approx(0.0, abs=1e-9 * V / P.armature_inductance)


# Table 1 values with Kt = Kb, so that the electromechanical conversion is lossless
P_CONSERVATIVE = DCMotorParams(
    armature_inductance=P.armature_inductance, armature_resistance=P.armature_resistance,
    back_emf_constant=P.torque_constant, torque_constant=P.torque_constant,
    rotor_inertia=P.rotor_inertia, viscous_friction=P.viscous_friction)


def test_energy_balance_over_simulated_run():
    V, tl = 24.0, -0.3  # constant voltage, opposing load torque
    dt = 2e-6
    m, ctx, log = _simulate(V, tl, 0.03, log_period=dt, params=P_CONSERVATIVE)
    t = log["electrical_power"].sample_times()
    sig = {k: v.data()[0] for k, v in log.items()}
    assert t[-1] == pytest.approx(0.03) and np.all(np.diff(t) > 0)
    e_in = np.trapezoid(sig["electrical_power"], t)
    e_loss = np.trapezoid(sig["loss_power"], t)
    w_load = np.trapezoid(tl * sig["angular_velocity"], t)  # work done ON the rotor by the load
    dE = sig["stored_energy"][-1] - sig["stored_energy"][0]
    assert sig["stored_energy"][0] == 0.0
    # all terms are significant
    assert dE > 1e-3 * e_in and e_loss > 0.1 * e_in and -w_load > 0.1 * e_in
    assert e_in + w_load == pytest.approx(dE + e_loss, rel=1e-5)  # measured ~6e-8


@pytest.mark.parametrize("field,value", [
    ("armature_inductance", 0.0), ("armature_resistance", -1.0), ("back_emf_constant", 0.0),
    ("torque_constant", float("nan")), ("rotor_inertia", -1e-5), ("viscous_friction", -1e-6),
    ("viscous_friction", float("inf"))])
def test_bad_parameters_name_the_field(field, value):
    kwargs = dict(armature_inductance=1e-3, armature_resistance=1.0, back_emf_constant=0.1,
                  torque_constant=0.1, rotor_inertia=1e-4, viscous_friction=0.0)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        DCMotorParams(**kwargs)


def test_rejects_wrong_params_type():
    with pytest.raises(TypeError):
        DCMotor({"armature_resistance": 1.0})
