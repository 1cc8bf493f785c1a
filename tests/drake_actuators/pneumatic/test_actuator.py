import dataclasses

import numpy as np
import pytest

from drake_actuators.pneumatic.actuator import PRESSURE_STATE_UNIT, PneumaticRotaryActuator
from diagrams.cases import arm_safety as case
from drake_actuators.pneumatic.valve import valve_mass_flow
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)
from tests.drake_actuators.pneumatic._rotary import ACTUATOR as P, AG, RP, V01, V02

X = [4.1e5, 2.6e5]                 # [Pa]
U = PRESSURE_STATE_UNIT             # the state is the pressures in this unit (bar)
XS = [v / U for v in X]
INPUTS = {"voltage": [3.0, -2.0], "angle": 1.0, "angular_velocity": 0.8, "motor_torque": 5.0,
          "load_torque": 0.0}
RT = 287.0 * 293.15


def _ctx(s, inputs=INPUTS, x=X):
    """A context at pressures ``x`` [Pa]."""
    ctx = s.CreateDefaultContext()
    ctx.SetContinuousState(np.asarray(x, float) / U)
    return fix_inputs(s, ctx, inputs)


def test_ports():
    s = PneumaticRotaryActuator(P)
    assert [s.get_input_port(i).get_name() for i in range(5)] == \
        ["voltage", "angle", "angular_velocity", "motor_torque", "load_torque"]
    assert [s.get_output_port(i).get_name() for i in range(s.num_output_ports())] == \
        ["torque", "pressure", "mass_flow", "pneumatic_torque", "actuator_torque",
         "friction_torque", "volume", "pneumatic_power", "friction_loss_power"]


def test_default_state_is_the_rest_equilibrium_of_eqs_67_68():
    s = PneumaticRotaryActuator(P)
    x0 = s.CreateDefaultContext().get_continuous_state_vector().CopyToVector()
    np.testing.assert_allclose(x0 * U, [0.5 * (1.01325e5 + 6e5)] * 2, rtol=1e-15)
    assert U == 1e5
    assert P.max_pneumatic_torque == pytest.approx(RP * AG * (6e5 - 1.01325e5))


def test_torques_while_slipping_closed_form():
    s = PneumaticRotaryActuator(P)
    ctx = _ctx(s)
    tp = RP * AG * (X[0] - X[1])                                   # eqs. 11-12
    ta = tp + 5.0                                                  # eq. 10
    tf = RP * (104.0 + 355.0 * RP * 0.8)                           # eq. 21 (viscous on the rack)
    assert s.GetOutputPort("pneumatic_torque").Eval(ctx)[0] == pytest.approx(tp, rel=1e-14)
    assert s.GetOutputPort("actuator_torque").Eval(ctx)[0] == pytest.approx(ta, rel=1e-14)
    assert s.GetOutputPort("friction_torque").Eval(ctx)[0] == pytest.approx(tf, rel=1e-14)
    assert s.GetOutputPort("torque").Eval(ctx)[0] == pytest.approx(ta - tf, rel=1e-14)
    assert s.GetOutputPort("pneumatic_power").Eval(ctx)[0] == pytest.approx(tp * 0.8)
    assert s.GetOutputPort("friction_loss_power").Eval(ctx)[0] == pytest.approx(tf * 0.8)
    np.testing.assert_allclose(s.GetOutputPort("volume").Eval(ctx),
                               [V01 + AG * RP * 1.0, V02 - AG * RP * 1.0], rtol=1e-14)


def test_stiction_holds_then_breaks_away():
    s = PneumaticRotaryActuator(P)
    # at rest, |F_drive| = |A_g dP + tau_M / r_p| < F_s: friction cancels the actuator torque
    x = [3.5e5 + 5e3, 3.5e5 - 5e3]            # F_p = 44 N
    ctx = _ctx(s, {**INPUTS, "angular_velocity": 0.0, "motor_torque": 1.0}, x)
    ta = RP * AG * 1e4 + 1.0
    assert abs(ta / RP) < 144.0
    assert s.GetOutputPort("friction_torque").Eval(ctx)[0] == pytest.approx(ta, rel=1e-14)
    assert s.GetOutputPort("torque").Eval(ctx)[0] == pytest.approx(0.0, abs=1e-12)
    # beyond the static level the net torque is tau_A1 - r_p F_s
    x = [3.5e5 + 2e4, 3.5e5 - 2e4]            # F_p = 176 N > 144 N
    ctx = _ctx(s, {**INPUTS, "angular_velocity": 0.0, "motor_torque": 0.0}, x)
    assert s.GetOutputPort("torque").Eval(ctx)[0] == pytest.approx(RP * (AG * 4e4 - 144.0))
    # a load (e.g. a head pressing on the arm) is held too: the joint's net torque
    # tau_A1 - tau_F1 + tau_load is zero while |tau_A1 + tau_load| < r_p F_s
    ctx = _ctx(s, {**INPUTS, "angular_velocity": 0.0, "motor_torque": 0.0, "load_torque": -3.0},
               [3.5e5 + 5e3, 3.5e5 - 5e3])
    ta = RP * AG * 1e4
    assert s.GetOutputPort("friction_torque").Eval(ctx)[0] == pytest.approx(ta - 3.0, rel=1e-14)
    assert s.GetOutputPort("torque").Eval(ctx)[0] - 3.0 == pytest.approx(0.0, abs=1e-12)
    # ... but not while slipping: the load does not enter the slip friction
    ctx = _ctx(s, {**INPUTS, "load_torque": -3.0})
    assert s.GetOutputPort("friction_torque").Eval(ctx)[0] == pytest.approx(
        RP * (104.0 + 355.0 * RP * 0.8), rel=1e-14)


def test_motor_torque_clamped_and_zero_when_unconnected():
    s = PneumaticRotaryActuator(P)
    ctx = _ctx(s, {**INPUTS, "motor_torque": 50.0})
    tp = RP * AG * (X[0] - X[1])
    assert s.GetOutputPort("actuator_torque").Eval(ctx)[0] == pytest.approx(tp + 11.6)
    ctx = s.CreateDefaultContext()
    ctx.SetContinuousState(XS)
    fix_inputs(s, ctx, {k: v for k, v in INPUTS.items()
                        if k not in ("motor_torque", "load_torque")})
    assert s.GetOutputPort("actuator_torque").Eval(ctx)[0] == pytest.approx(tp, rel=1e-14)
    check_scalar_conversion(s, {k: v for k, v in INPUTS.items()
                                if k not in ("motor_torque", "load_torque")}, x=XS)


def test_pressure_derivatives_eqs_14_to_20():
    s = PneumaticRotaryActuator(P)
    ctx = _ctx(s)
    xd = s.EvalTimeDerivatives(ctx).CopyToVector() * U
    m1 = valve_mass_flow(3.0, X[0], case.VALVE)
    m2 = valve_mass_flow(-2.0, X[1], case.VALVE)
    V1, V2 = V01 + AG * RP * 1.0, V02 - AG * RP * 1.0
    V1d, V2d = AG * RP * 0.8, -AG * RP * 0.8
    np.testing.assert_allclose(xd, [(1.4 * RT * m1 - 1.4 * X[0] * V1d) / V1,
                                    (1.4 * RT * m2 - 1.4 * X[1] * V2d) / V2], rtol=1e-13)
    np.testing.assert_allclose(s.GetOutputPort("mass_flow").Eval(ctx), [m1, m2], rtol=1e-14)
    assert m1 > 0 > m2


def test_closed_valves_at_rest_are_an_equilibrium():
    s = PneumaticRotaryActuator(P)
    ctx = _ctx(s, {"voltage": [0.0, 0.0], "angle": 1.2, "angular_velocity": 0.0,
                   "motor_torque": 0.0}, [3.5e5, 3.5e5])
    np.testing.assert_array_equal(s.EvalTimeDerivatives(ctx).CopyToVector(), [0.0, 0.0])
    assert s.GetOutputPort("torque").Eval(ctx)[0] == 0.0


def test_conversion_feedthrough_linearization():
    s = PneumaticRotaryActuator(P)
    check_scalar_conversion(s, INPUTS, x=XS)
    check_scalar_conversion(s, {**INPUTS, "angular_velocity": 0.0}, x=XS)
    check_feedthrough(s, {("voltage", "torque"): False, ("angle", "torque"): False,
                          ("angular_velocity", "torque"): True, ("motor_torque", "torque"): True,
                          ("load_torque", "torque"): True, ("load_torque", "pressure"): False,
                          ("voltage", "pressure"): False, ("angular_velocity", "pressure"): False,
                          ("voltage", "mass_flow"): True, ("angle", "volume"): True})
    lin = check_linearization_fd(s, INPUTS, XS, "angular_velocity", "torque")
    assert lin.D()[0, 0] == pytest.approx(-355.0 * RP ** 2, rel=1e-9)
    check_linearization_fd(s, INPUTS, XS, "voltage", "mass_flow")
    lin = check_linearization_fd(s, INPUTS, XS, "angle", "pressure")
    assert lin.C()[0, 0] == U and lin.C()[0, 1] == 0.0        # [Pa] per state unit


@pytest.mark.parametrize("field,value", [("piston_area", 0.0), ("pinion_radius", -1.0),
                                         ("static_friction", 50.0), ("stick_velocity", 0.0),
                                         ("initial_pressures", (1.0,)),
                                         ("motor_torque_limit", -1.0)])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(P, **{field: value})


# ---------------------------------------------------------------- end of stroke
STROKE = 0.075
PS = dataclasses.replace(P, stroke=STROKE)     # the arm PA's stroke (SMC CQ2A40TN-75DMZ)
KRT = 1.4 * RT


def test_volumes_follow_eq_15_on_the_stroke_and_stop_at_its_ends():
    th_end = STROKE / RP
    for th, w in [(0.3, 1.5), (1.0, -0.8), (th_end - 1e-9, 2.0)]:
        assert PS.volumes(th, w) == P.volumes(th, w)          # eq. (15) unchanged inside
    (V1, V1d), (V2, V2d) = PS.volumes(-0.4, -5.0)                # past the CG-1 end
    assert (V1, V1d, V2d) == (V01, 0.0, 0.0) and V2 == pytest.approx(V02, rel=1e-15)
    (V1, V1d), (V2, V2d) = PS.volumes(th_end + 0.3, 4.0)        # past the CG-2 end
    assert V2 == pytest.approx(V02 - AG * STROKE, rel=1e-12) and (V1d, V2d) == (0.0, 0.0)
    assert V1 == pytest.approx(V01 + AG * STROKE, rel=1e-12)
    # without a stroke the CG-1 volume falls to the numerical floor there
    assert P.volumes(-0.4, -5.0)[0] == (P.minimum_volume, 0.0)
    # the system's volume output and derivatives use the same law
    s = PneumaticRotaryActuator(PS)
    ctx = _ctx(s, {**INPUTS, "angle": -0.4, "angular_velocity": -5.0})
    np.testing.assert_allclose(s.GetOutputPort("volume").Eval(ctx), [V01, V02], rtol=1e-15)
    m1 = valve_mass_flow(3.0, X[0], case.VALVE)
    assert s.EvalTimeDerivatives(ctx)[0] * U == pytest.approx(KRT * m1 / V01, rel=1e-13)


def test_vented_chamber_eigenvalue_at_the_end_of_stroke():
    """d(P_1_dot)/dP_1 of a fully vented CG 1 at P_1 = P_atm past the end of the stroke: with the
    stroke it is -k R T A_v dmu/dP / V_01; without, V_01 becomes the 1e-7 m^3 floor (200x
    stiffer: the explicit-RK3 step limit 2.51/|lambda| drops from 150 us to 0.76 us)."""
    from pydrake.autodiffutils import AutoDiffXd
    v = case.VALVE
    pa = v.atmospheric_pressure
    # slope of eq. (17) at P_u = P_d = P_atm with the signed root x / (x^2 + w^2)^(1/4) (slope
    # 1/sqrt(w) at x = 0): mu ~ C2 Cf P_atm / sqrt(T) x / sqrt(w), x ~ (k-1)/k dP/P_atm
    dmu = v.subsonic_coefficient * v.discharge_coefficient / np.sqrt(v.temperature) \
        * (0.4 / 1.4) / np.sqrt(v.regularisation)
    area = v.max_voltage * v.area_gain
    lams = {}
    for name, prm in (("stroke", PS), ("no_stroke", P)):
        x = [AutoDiffXd(pa, np.ones(1)), AutoDiffXd(6e5, np.zeros(1))]
        (r1, _), _ = prm.pressure_rates(x, [-10.0, 10.0], -0.4, -5.0)
        assert r1.value() == pytest.approx(0.0, abs=1e-6)
        lams[name] = r1.derivatives()[0]
    assert lams["stroke"] == pytest.approx(-KRT * area * dmu / V01, rel=1e-6)
    assert lams["no_stroke"] == pytest.approx(-KRT * area * dmu / P.minimum_volume, rel=1e-6)
    assert lams["stroke"] == pytest.approx(-1.65e4, rel=0.01)
    assert lams["no_stroke"] == pytest.approx(-3.30e6, rel=0.01)


@pytest.mark.parametrize("value", [0.0, -0.01, float("nan"), 0.1])
def test_bad_stroke_is_a_value_error(value):
    # 0.1 m: CG 2's end-of-stroke volume V_02 - A_g stroke would be negative
    with pytest.raises(ValueError, match="stroke"):
        dataclasses.replace(P, stroke=value)


@pytest.mark.parametrize("params,seed,angles,speed", [(P, 1, (-0.2, 2.6), 3.0),
                                                     (PS, 2, (-0.5, 2.9), 6.0)],
                         ids=["no_stroke", "stroke"])
def test_float_fast_path_matches_the_generic_equations(params, seed, angles, speed):
    s = PneumaticRotaryActuator(params)
    rng = np.random.default_rng(seed)
    for _ in range(200):
        x = rng.uniform(0.9e5, 6.2e5, 2)
        u = rng.uniform(-12, 12, 2)
        th, w = rng.uniform(*angles), rng.uniform(-speed, speed)
        ctx = _ctx(s, {"voltage": u, "angle": th, "angular_velocity": w, "motor_torque": 0.0}, x)
        fast = s.EvalTimeDerivatives(ctx).CopyToVector() * U
        generic, _ = params.pressure_rates(x, u, th, w)
        np.testing.assert_allclose(fast, generic, rtol=1e-12, atol=1e-6)


def test_scalar_conversion_with_a_stroke():
    s = PneumaticRotaryActuator(PS)
    check_scalar_conversion(s, {**INPUTS, "angle": -0.3}, x=XS)
    check_scalar_conversion(s, {**INPUTS, "angle": 2.6}, x=XS)
