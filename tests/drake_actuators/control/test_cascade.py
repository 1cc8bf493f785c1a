import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_actuators.control.cascade import CascadeController, CascadeGains, continuous_cascade
from tests.conformity import check_feedthrough, fix_inputs

G = CascadeGains(kp_position=12.0, kp_speed=0.4, ki_speed=6.0)
R, I_MAX, TS = 50.0, 8.0, 1e-4


def _stepped(system, inputs, n=1):
    """The context after ``n`` periodic updates (t = 0, TS, ..., (n-1) TS)."""
    sim = Simulator(system)
    c = sim.get_mutable_context()
    fix_inputs(system, c, inputs)
    sim.AdvanceTo((n - 1) * TS + TS / 2)
    return c


def test_output_is_the_clamped_pi_of_the_speed_error_and_the_integral_advances():
    s = CascadeController(G, R, I_MAX, TS)
    phi_cmd, phi, w_m = 0.01, 0.0, 2.0
    e_w = R * G.kp_position * (phi_cmd - phi) - w_m          # 6 - 2 = 4 rad/s
    c = s.CreateDefaultContext()
    fix_inputs(s, c, {"angle_command": phi_cmd, "angle": phi, "motor_angular_velocity": w_m})
    assert s.GetOutputPort("current_command").Eval(c)[0] == 0.0   # held state before t = 0
    c = _stepped(s, {"angle_command": phi_cmd, "angle": phi, "motor_angular_velocity": w_m}, 2)
    z1 = TS * e_w                                            # after the update at t = 0
    np.testing.assert_allclose(c.get_discrete_state_vector().CopyToVector(),
                               [2 * TS * e_w, G.kp_speed * e_w + G.ki_speed * z1], rtol=1e-14)
    assert s.GetOutputPort("current_command").Eval(c)[0] == pytest.approx(1.6 + 6.0 * 4e-4,
                                                                           rel=1e-14)


def test_clamp_and_conditional_integration():
    s = CascadeController(G, R, I_MAX, TS)
    # e_w = 50 * 12 * 1 = 600 rad/s: u = 240 A > 8 A, the integral freezes at 0
    c = _stepped(s, {"angle_command": 1.0, "angle": 0.0, "motor_angular_velocity": 0.0}, 3)
    np.testing.assert_array_equal(c.get_discrete_state_vector().CopyToVector(), [0.0, I_MAX])
    c = _stepped(s, {"angle_command": -1.0, "angle": 0.0, "motor_angular_velocity": 0.0}, 3)
    np.testing.assert_array_equal(c.get_discrete_state_vector().CopyToVector(), [0.0, -I_MAX])


def test_no_feedthrough_scalar_conversion_and_checks():
    s = CascadeController(G, R, I_MAX, TS)
    check_feedthrough(s, {(u, "current_command"): False for u in
                          ("angle_command", "angle", "motor_angular_velocity")})
    for conv in (s.ToAutoDiffXd(), s.ToSymbolic()):
        c = conv.CreateDefaultContext()
        for n, v in (("angle_command", 0.01), ("angle", 0.0), ("motor_angular_velocity", 2.0)):
            conv.GetInputPort(n).FixValue(c, [v])
        upd = conv.EvalUniquePeriodicDiscreteUpdate(c).value()
        got = [float(e.value()) if hasattr(e, "value") else float(e.Evaluate()) for e in upd]
        np.testing.assert_allclose(got, [TS * 4.0, 0.4 * 4.0], rtol=1e-14)
    with pytest.raises(TypeError, match="CascadeGains"):
        CascadeController(gains=(12.0, 0.4, 6.0), ratio=R, current_limit=I_MAX, period=TS)
    with pytest.raises(ValueError, match="period"):
        CascadeController(G, R, I_MAX, 0.0)
    with pytest.raises(ValueError, match="ki_speed"):
        CascadeGains(1.0, 1.0, -1.0)


def test_continuous_form_is_the_unclamped_law():
    lin = continuous_cascade(G, R)
    c = R * G.kp_position
    np.testing.assert_array_equal(lin.B(), [[c, -c, -1.0]])
    np.testing.assert_array_equal(lin.C(), [[G.ki_speed]])
    np.testing.assert_array_equal(lin.D(), [[G.kp_speed * c, -G.kp_speed * c, -G.kp_speed]])
    np.testing.assert_array_equal(lin.A(), [[0.0]])
