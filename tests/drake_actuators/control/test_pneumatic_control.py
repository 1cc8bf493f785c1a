import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from drake_actuators.control.pneumatic_control import (PneumaticControllerParams,
                                                       PneumaticPositionController,
                                                       natural_frequency, pneumatic_gains)
from drake_actuators.pneumatic.actuator import PneumaticRotaryActuator
from diagrams.cases import arm_safety as case
from drake_actuators.pneumatic.valve import flow_function
from tests.conformity import check_feedthrough, check_scalar_conversion, fix_inputs
from tests.drake_actuators.pneumatic._rotary import ACTUATOR as ACT, AG, RP, V01, V02

I_R = 4.75 + 3 * 0.85 ** 2
GAINS = pneumatic_gains(I_R, 3.0, 0.7)
MID = 0.5 * (1.01325e5 + 6e5)
RT = 287.0 * 293.15


def _params(**kw):
    base = dict(actuator=ACT, gains=GAINS, inertia_estimate=I_R, hybrid=True,
                initial_angle=1.257, friction_estimate_factor=0.75, sample_period=1e-3,
                velocity_cutoff_hz=50.0, pressure_rate_feedforward=True)
    base.update(kw)
    return PneumaticControllerParams(**base)


def test_gains_closed_forms_eqs_58_to_63_and_74_to_76():
    wp = 2 * np.pi * 3.0 / (0.7 + np.sqrt(1 + 0.49))
    assert natural_frequency(3.0, 0.7) == pytest.approx(wp, rel=1e-15)
    assert wp == pytest.approx(9.8141, abs=1e-4)
    assert GAINS.position_p == pytest.approx(I_R * wp ** 2, rel=1e-14)
    assert GAINS.position_d == pytest.approx(2 * I_R * 0.7 * wp, rel=1e-14)
    assert GAINS.motor_p == pytest.approx(I_R * 25 * wp ** 2, rel=1e-14)
    assert GAINS.motor_d == pytest.approx(2 * I_R * 0.7 * 5 * wp, rel=1e-14)
    assert GAINS.pressure_p == pytest.approx(2 * 0.7 * 5 * wp, rel=1e-14)
    assert GAINS.pressure_i == pytest.approx(25 * wp ** 2, rel=1e-14)
    assert GAINS.position_p == pytest.approx(666.3, abs=0.05)
    with pytest.raises(ValueError, match="inertia"):
        pneumatic_gains(0.0, 3.0, 0.7)


def _update(c, x, inputs):
    ctx = c.CreateDefaultContext()
    ctx.SetDiscreteState(np.asarray(x, float))
    fix_inputs(c, ctx, inputs)
    return c.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector().CopyToVector()


def test_one_sample_closed_form():
    prm = _params()
    c = PneumaticPositionController(prm)
    x = np.zeros(12)
    x[0], x[1], x[2], x[3], x[4] = 1.0, 0.5, 2.0, 3.0, -2.0
    th, P1, P2 = 1.0006, 3.8e5, 3.2e5
    ref = [1.001, 0.7, 1.5, -4.0]
    y = _update(c, x, {"measured_angle": th, "pressure": [P1, P2], "desired": ref,
                       "reaction": 0.0})
    a, T = prm.filter_coefficient, 1e-3
    assert a == pytest.approx(np.exp(-2 * np.pi * 50 * 1e-3))
    w = a * 0.5 + (1 - a) * (th - 1.0) / T
    acc = a * 2.0 + (1 - a) * (w - 0.5) / T
    g = GAINS
    tf = RP * (0.75 * 104 + 0.75 * 355 * RP * w)                       # slipping, w > 0
    tau = I_R * 1.5 + tf + g.position_p * (1.001 - th) + g.position_d * (0.7 - w)
    dP = tau / (AG * RP)
    P1d, P2d = MID + dP / 2, MID - dP / 2
    rate = (I_R * -4.0 + g.position_p * (0.7 - w) + g.position_d * (1.5 - acc)) / (2 * AG * RP)
    I1, I2 = 3.0 + T * (P1d - P1), -2.0 + T * (P2d - P2)
    V1, V2 = V01 + AG * RP * th, V02 - AG * RP * th
    V1d, V2d = AG * RP * w, -AG * RP * w
    u = []
    for P, e, I, V, Vd, r in ((P1, P1d - P1, I1, V1, V1d, rate),
                              (P2, P2d - P2, I2, V2, V2d, -rate)):
        Pt = r + g.pressure_p * e + g.pressure_i * I
        m = (1.4 * P * Vd + Pt * V) / (1.4 * RT)
        mu = flow_function(6e5, P, case.VALVE) if m > 0 else \
            flow_function(P, 1.01325e5, case.VALVE)
        u.append(np.clip(m / (mu * 2e-6), -10, 10))
    tm = np.clip(g.motor_p * (1.001 - th) + g.motor_d * (0.7 - w), -11.6, 11.6)
    np.testing.assert_allclose(y, [th, w, acc, I1, I2, u[0], u[1], tm, P1d, P2d, tau, tf],
                               rtol=1e-12)
    assert max(abs(u[0]), abs(u[1])) < 10.0           # the valve inverse itself, not the clamp
    # HPEA motor, unsaturated: eq. (57)
    y2 = _update(c, x, {"measured_angle": th, "pressure": [P1, P2],
                        "desired": [th + 2e-4, w, 0.0, 0.0], "reaction": 0.0})
    assert y2[7] == pytest.approx(g.motor_p * 2e-4, rel=1e-9)
    assert abs(y2[7]) < 11.6
    # the PA has no motor torque
    y_pa = _update(PneumaticPositionController(_params(hybrid=False)), x,
                   {"measured_angle": th, "pressure": [P1, P2], "desired": ref, "reaction": 0.0})
    assert y_pa[7] == 0.0
    np.testing.assert_allclose(y_pa[[0, 1, 2, 8, 9, 10]], y[[0, 1, 2, 8, 9, 10]], rtol=1e-14)


def test_saturations_and_reactions_tao_wta():
    c = PneumaticPositionController(_params())
    x = np.zeros(12)
    x[0] = 1.0
    base = {"measured_angle": 1.0, "pressure": [MID, MID], "desired": [1.2, 0, 0, 0]}
    y = _update(c, x, {**base, "reaction": 0.0})
    assert y[5] == 10.0 and y[6] == -10.0 and y[7] == 11.6        # big error: all saturated
    y = _update(c, x, {**base, "desired": [0.8, 0, 0, 0], "reaction": 0.0})
    assert y[5] == -10.0 and y[6] == 10.0 and y[7] == -11.6
    y = _update(c, x, {**base, "reaction": 1.0})                   # TAO: vent both, motor off
    assert (y[5], y[6], y[7]) == (-10.0, -10.0, 0.0)
    assert (y[3], y[4]) == (0.0, 0.0)                              # integrators frozen
    y = _update(c, x, {**base, "reaction": 2.0})                   # WTA: withdraw
    assert (y[5], y[6], y[7]) == (-10.0, 10.0, -11.6)
    y = _update(PneumaticPositionController(_params(hybrid=False)), x, {**base, "reaction": 2.0})
    assert (y[5], y[6], y[7]) == (-10.0, 10.0, 0.0)
    # unconnected reaction input = normal operation
    ctx = c.CreateDefaultContext()
    ctx.SetDiscreteState(x)
    fix_inputs(c, ctx, base)
    y0 = c.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector().CopyToVector()
    np.testing.assert_array_equal(y0, _update(c, x, {**base, "reaction": 0.0}))


def test_mu_floor_keeps_the_valve_direction_at_supply_pressure():
    c = PneumaticPositionController(_params(hybrid=False))
    x = np.zeros(12)
    x[0] = 1.0
    y = _update(c, x, {"measured_angle": 1.0, "pressure": [6.01e5, MID],
                       "desired": [1.2, 0, 0, 0], "reaction": 0.0})
    assert y[5] == 10.0             # CG 1 above the supply reading: still "fill", saturated


def test_pressure_loop_error_dynamics_under_a_perfect_model():
    """Locked shaft, exact pressures, no friction estimate: (s^2 + K'_p s + K_i) E_p = 0
    (eq. 73)."""
    prm = _params(hybrid=False, friction_estimate_factor=0.0, initial_angle=1.0)
    b = DiagramBuilder()
    act = b.AddSystem(PneumaticRotaryActuator(ACT))
    ctl = b.AddSystem(PneumaticPositionController(prm))
    delta = 2e4 * AG * RP / GAINS.position_p           # dP_d = 2e4 Pa  ->  e0 = 1e4 Pa per CG
    ang = b.AddSystem(ConstantVectorSource([1.0]))
    vel = b.AddSystem(ConstantVectorSource([0.0]))
    ref = b.AddSystem(ConstantVectorSource([1.0 + delta, 0.0, 0.0, 0.0]))
    b.Connect(ang.get_output_port(), act.GetInputPort("angle"))
    b.Connect(ang.get_output_port(), ctl.GetInputPort("measured_angle"))
    b.Connect(vel.get_output_port(), act.GetInputPort("angular_velocity"))
    b.Connect(ref.get_output_port(), ctl.GetInputPort("desired"))
    b.Connect(act.GetOutputPort("pressure"), ctl.GetInputPort("pressure"))
    b.Connect(ctl.GetOutputPort("voltage"), act.GetInputPort("voltage"))
    log = b.AddSystem(VectorLogSink(2, publish_period=1e-3))
    b.Connect(act.GetOutputPort("pressure"), log.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-8)
    sim.AdvanceTo(0.3)
    lg = log.FindLog(sim.get_context())
    t, P = lg.sample_times(), lg.data()
    e0 = 1e4
    e1 = (MID + e0) - P[0]
    e2 = (MID - e0) - P[1]
    # continuous closed form: z'' + Kp z' + Ki z = 0, z(0) = 0, z'(0) = e0, e = z'
    Kp, Ki = GAINS.pressure_p, GAINS.pressure_i
    wn, z = np.sqrt(Ki), Kp / (2 * np.sqrt(Ki))
    wd = wn * np.sqrt(1 - z ** 2)
    e_ct = e0 * np.exp(-z * wn * t) * (np.cos(wd * t) - z / np.sqrt(1 - z ** 2) * np.sin(wd * t))
    # exact sampled recursion of the same perfect-model loop (rectangle-rule integral, ZOH)
    Ts = 1e-3
    e_dt, ek, Ik = [], e0, 0.0
    for _ in range(len(t)):
        e_dt.append(ek)
        Ik += Ts * ek
        ek = ek - Ts * (Kp * ek + Ki * Ik)
    e_dt = np.array(e_dt)
    np.testing.assert_allclose(e1, e_dt, atol=0.01 * e0)
    np.testing.assert_allclose(-e2, e_dt, atol=0.01 * e0)
    np.testing.assert_allclose(e1, e_ct, atol=0.05 * e0)
    assert abs(e1[-1]) < 1e-3 * e0


def test_conversion_and_no_feedthrough():
    c = PneumaticPositionController(_params())
    inputs = {"measured_angle": 1.0, "pressure": [3.8e5, 3.2e5], "desired": [1.001, 0.7, 1.5, -4.0],
              "reaction": 0.0}
    x = np.zeros(12)
    x[0], x[1] = 0.9995, 0.4
    check_scalar_conversion(c, inputs, x=x)
    ad = c.ToAutoDiffXd()
    sym = c.ToSymbolic()
    assert ad.params == c.params and sym.params == c.params
    expected = {(u, y): False for u in ["measured_angle", "pressure", "desired", "reaction"]
                for y in ["voltage", "motor_torque", "desired_pressure", "desired_torque"]}
    check_feedthrough(c, expected)
    ports = [c.get_output_port(i).get_name() for i in range(c.num_output_ports())]
    assert ports == ["voltage", "motor_torque", "desired_pressure", "desired_torque",
                     "estimated_friction_torque", "estimated_angular_velocity"]


@pytest.mark.parametrize("field,value", [("inertia_estimate", 0.0), ("sample_period", -1e-3),
                                         ("velocity_cutoff_hz", 0.0),
                                         ("friction_estimate_factor", -0.1),
                                         ("min_flow_fraction", 0.0)])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(_params(), **{field: value})
