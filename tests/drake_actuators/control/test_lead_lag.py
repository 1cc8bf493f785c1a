"""PREHydrA force (C_F) and motion (C_theta + FF) controllers, continuous and sampled, and the
skewed-sine reference."""

import control
import numpy as np
import pytest

from analysis.linearization import linearize
from simulation.simulator import simulate
from drake_actuators.control.lead_lag import (ForceControllerGains,
                                              GravityFeedforward, MotionControllerGains,
                                              force_controller_tf, gravity_feedforward,
                                              make_force_controller, make_motion_controller,
                                              motion_controller_tf, skewed_sine,
                                              skewed_sine_peak_velocity, skewed_sine_velocity)
from diagrams.cases.prehydra import (PREHYDRA_FINAL_ANGLE, PREHYDRA_FORCE_GAINS,
                                     PREHYDRA_INITIAL_ANGLE, PREHYDRA_KNEE, PREHYDRA_MOTION_GAINS,
                                     PREHYDRA_PENDULUM)
from drake_actuators.mechanical.linkage import moment_arm
from tests.conformity import check_feedthrough, check_scalar_conversion

FG, MG, PEND = PREHYDRA_FORCE_GAINS, PREHYDRA_MOTION_GAINS, PREHYDRA_PENDULUM
ANGLES = (PREHYDRA_INITIAL_ANGLE, PREHYDRA_FINAL_ANGLE)


def test_force_controller_is_the_papers_form():
    C = force_controller_tf(FG)
    np.testing.assert_allclose(np.sort(np.real(C.zeros())), [-100.5, -100.5], rtol=1e-6)
    np.testing.assert_allclose(np.sort(np.real(C.poles())), [-1005.0, -1.89], rtol=1e-9)
    assert abs(complex(C(1e7j))) == pytest.approx(1.77e-2, rel=1e-4)        # k_F at high f
    assert abs(complex(C(0))) == pytest.approx(1.77e-2 * 100.5 ** 2 / (1.89 * 1005.0))


def test_motion_controller_is_the_papers_form():
    C = motion_controller_tf(MG)
    assert abs(complex(C(0))) == pytest.approx(1.35e4 * 10.0 / 100.5)
    np.testing.assert_allclose(np.sort(np.real(C.poles())), [-100.5, -63.0], rtol=1e-9)
    np.testing.assert_allclose(np.real(C.zeros()), [-10.0], rtol=1e-9)
    with pytest.raises(ValueError, match="gain"):
        MG.replace(gain=-1.0)
    with pytest.raises(ValueError, match="integrator_pole"):
        FG.replace(integrator_pole=0.0)
    # the paper's gains are the case's, not the classes' defaults
    with pytest.raises(TypeError):
        ForceControllerGains()
    with pytest.raises(TypeError):
        MotionControllerGains()


def test_continuous_form_realises_the_transfer_function():
    d = make_force_controller(FG, form="continuous")
    G = linearize(d, "reference", "control")
    C = force_controller_tf(FG)
    for f in (0.1, 3.0, 30.0, 300.0):
        s = 2j * np.pi * f
        assert complex(G(s)) == pytest.approx(complex(C(s)), rel=1e-9)
    Gm = linearize(make_motion_controller(MG, PEND, PREHYDRA_KNEE, feedforward=False), "angle", "force_reference")
    assert complex(Gm(2j * np.pi * 5)) == pytest.approx(-complex(motion_controller_tf(MG)(2j * np.pi * 5)),
                                                         rel=1e-9)


def test_sampled_form_is_the_tustin_controller_behind_a_hold():
    T = 1e-3
    d = make_force_controller(FG, form="sampled", period=T)
    r = simulate(d, 0.02, inputs={"reference": 10.0, "measurement": 0.0}, log=["control"],
                 log_period=T / 4, max_step=T / 4)
    Cd = control.c2d(force_controller_tf(FG), T, method="tustin")
    k = np.arange(20)
    _, yd = control.step_response(Cd, T * k)
    yd = 10.0 * np.ravel(yd)
    # on [kT, (k+1)T) the held output is y_k
    for kk in range(1, 19):
        i = np.searchsorted(r.time, kk * T + T / 2)
        assert r["control"][i] == pytest.approx(yd[kk], rel=1e-9)


def test_gravity_feedforward():
    for th in (-0.7, -0.28, 0.0, 0.17):
        want = 4 * 9.81 * 0.4 * np.sin(th) / moment_arm(PREHYDRA_KNEE, th)
        assert gravity_feedforward(th, PEND, PREHYDRA_KNEE) == pytest.approx(want, abs=1e-12)
    g = GravityFeedforward(PEND, PREHYDRA_KNEE)
    check_scalar_conversion(g, {"angle_reference": -0.3})
    check_feedthrough(g, {("angle_reference", "force"): True})
    d = make_motion_controller(MG, PEND, PREHYDRA_KNEE, form="continuous")
    ctx = d.CreateDefaultContext()
    d.GetInputPort("angle_reference").FixValue(ctx, [-0.3])
    d.GetInputPort("angle").FixValue(ctx, [-0.3])
    assert d.GetOutputPort("force_reference").Eval(ctx)[0] == pytest.approx(gravity_feedforward(-0.3, PEND, PREHYDRA_KNEE))


def test_skewed_sine_reference():
    ts = 0.35
    assert skewed_sine(0.0, ts, *ANGLES) == pytest.approx(-0.7565)
    assert skewed_sine(ts, ts, *ANGLES) == pytest.approx(0.175)
    assert skewed_sine(2.0, ts, *ANGLES) == pytest.approx(0.175)
    t = np.linspace(0.01, ts - 0.01, 50)
    h = 1e-7
    np.testing.assert_allclose(skewed_sine_velocity(t, ts, *ANGLES),
                               (skewed_sine(t + h, ts, *ANGLES) - skewed_sine(t - h, ts, *ANGLES)) / (2 * h), rtol=1e-5)
    assert skewed_sine_velocity(ts / 2, ts, *ANGLES) == pytest.approx(
        skewed_sine_peak_velocity(ts, *ANGLES))
    # Sec. VI-B: 5.36 rad/s at 0.35 s with theta_0 = -0.765 rad
    assert skewed_sine_peak_velocity(0.35, -0.765, 0.175) == pytest.approx(5.36, rel=0.005)
