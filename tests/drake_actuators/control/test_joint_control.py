import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from diagrams.cases.arm_safety import TRAJECTORY
from drake_actuators.control.joint_control import (CEAController,
                                                   CEAControllerParams, CollisionDetector,
                                                   cea_gains, lowpass_alpha, natural_frequency,
                                                   quintic_reference, sea_gains)


def test_trajectory_via_points_and_sec61_extremes():
    L = 0.85
    for t, q, v in zip((0, 0.5, 1, 1.5, 2), (1.257, 0.785, 0.393, 0.785, 1.471),
                       (0, -1.8 / L, 0, 1.8 / L, 0.25 / L)):
        r = quintic_reference(t, TRAJECTORY)
        assert r[0] == pytest.approx(q, abs=1e-12) and r[1] == pytest.approx(v, abs=1e-12)
        assert r[2] == pytest.approx(0.0, abs=1e-9)
    assert quintic_reference(2.6, TRAJECTORY)[:3] == pytest.approx([1.471 + 0.6 * 0.25 / L,
                                                                     0.25 / L, 0.0])
    tt = np.linspace(0, 2, 4001)
    R = np.array([quintic_reference(t, TRAJECTORY, order=4) for t in tt])
    # "minimum and maximum desired EE linear velocities were -1.8 m/s and 1.8 m/s"
    assert L * R[:, 1].min() == pytest.approx(-1.8, abs=1e-6)
    assert L * R[:, 1].max() == pytest.approx(1.8, abs=1e-6)
    # derivatives are consistent (finite differences of the position)
    h = tt[1] - tt[0]
    away = np.min(np.abs(tt[:, None] - np.array([0, 0.5, 1, 1.5, 2])[None, :]), axis=1) > 0.01
    for k in range(4):      # the jerk (and the snap) jump at the knots: compare away from them
        fd = np.gradient(R[:, k], h)
        assert np.max(np.abs(fd[away] - R[away, k + 1])) < 1e-5 * (1 + np.abs(R[:, k + 1]).max())
    assert TRAJECTORY.times[-1] == 2.0


def test_cea_gains_eq35_37():
    wn = 2 * np.pi * 3 / (0.7 + np.sqrt(1 + 0.49))
    g = cea_gains(3.0, 0.7)
    assert g.wn == pytest.approx(wn) and g.kp == pytest.approx(wn ** 2)
    assert g.kd == pytest.approx(2 * 0.7 * wn)
    assert g.wn * (0.7 + np.sqrt(1.49)) == pytest.approx(2 * np.pi * 3.0, rel=1e-14)
    assert g.kp == pytest.approx(96.3170715726, rel=1e-9)


def test_sea_gains_eq48_53_from_error_equations():
    I, J, R, K = 6.9175, 1e-3, 100.0, 20e3
    g = sea_gains(I, J, R, K, 3.0, 0.7, 0.7)
    wo = natural_frequency(3.0, 0.7)
    assert g.wn_in == pytest.approx(5 * wo)
    assert g.k_dp == pytest.approx(I * wo ** 2) and g.k_dd == pytest.approx(2 * I * 0.7 * wo)
    # eq. (45): J R^2 s^2 + K Ktd R s + K Ktp R + K must equal J R^2 (s^2 + 2 z w s + w^2)
    wi = g.wn_in
    assert K * g.k_tau_d * R / (J * R ** 2) == pytest.approx(2 * 0.7 * wi)
    assert (K * g.k_tau_p * R + K) / (J * R ** 2) == pytest.approx(wi ** 2)


def _cea_step(theta_meas, desired, prev, p):
    b = DiagramBuilder()
    c = b.AddSystem(CEAController(p, initial_angle=prev))
    for name, v in (("measured_angle", [theta_meas]), ("desired", desired), ("reaction", [0.0])):
        s = b.AddSystem(ConstantVectorSource(v))
        b.Connect(s.get_output_port(), c.GetInputPort(name))
    d = b.Build()
    sim = Simulator(d)
    sim.AdvanceTo(0.0)
    cc = c.GetMyContextFromRoot(sim.get_context())
    return [c.GetOutputPort("motor_torque").Eval(cc)[0], None,
            c.GetOutputPort("velocity_estimate").Eval(cc)[0]]


def test_cea_controller_eq30_first_sample():
    p = CEAControllerParams(inertia=16.9, gear_ratio=100.0, coulomb=0.0, viscous=0.0,
                            torque_limit=100.0, stick_velocity=1e-3, bandwidth_hz=3.0, zeta=0.7,
                            sample_period=1e-3, velocity_cutoff_hz=50.0)
    g = cea_gains(3.0, 0.7)
    x = _cea_step(1.0, [1.01, 0.2, 3.0, 0.0], 1.0, p)
    tau = 16.9 / 100 * (3.0 + g.kp * 0.01 + g.kd * 0.2)
    assert x[0] == pytest.approx(tau)
    # with a velocity: backward difference through the low-pass filter
    x = _cea_step(1.001, [1.0, 0.0, 0.0, 0.0], 1.0, p)
    v = lowpass_alpha(50.0, 1e-3) * 1.0
    assert x[2] == pytest.approx(v)
    assert x[0] == pytest.approx(16.9 / 100 * (g.kp * -0.001 + g.kd * -v))


def test_perfect_model_error_dynamics():
    """Continuous plant I theta'' = R tau_M with the computed-torque law: the error obeys
    e'' + Kd e' + Kp e = 0 (eq. 34), i.e. decays like the closed form from e(0)."""
    g = cea_gains(3.0, 0.7)
    I, e0 = 16.9, 0.01
    dt, n = 1e-5, 100000
    th, w = 0.0, 0.0
    errs = []
    for k in range(n):
        tau = I * (g.kp * (e0 - th) + g.kd * (0.0 - w))    # reference e0 held: a step
        w += dt * tau / I
        th += dt * w
        errs.append(e0 - th)
    t = dt * np.arange(1, n + 1)
    z, wn = 0.7, g.wn
    wd = wn * np.sqrt(1 - z * z)
    exact = e0 * np.exp(-z * wn * t) * (np.cos(wd * t) + z / np.sqrt(1 - z * z) * np.sin(wd * t))
    assert np.max(np.abs(np.array(errs) - exact)) < 1e-3 * e0


def test_collision_detector_latches_and_delays():
    b = DiagramBuilder()
    det = b.AddSystem(CollisionDetector(drd=0.005, sample_period=1e-3, code=2))
    src = b.AddSystem(ConstantVectorSource([10.0]))
    b.Connect(src.get_output_port(), det.get_input_port(0))
    sim = Simulator(b.Build())
    ctx = det.GetMyContextFromRoot(sim.get_mutable_context())
    sim.AdvanceTo(0.0045)
    assert det.GetOutputPort("contact_time").Eval(ctx)[0] == 0.0
    assert det.GetOutputPort("reaction").Eval(ctx)[0] == 0.0
    sim.AdvanceTo(0.0051)
    assert det.GetOutputPort("reaction").Eval(ctx)[0] == 2.0
    with pytest.raises(ValueError, match="drd"):
        CollisionDetector(drd=-1.0, sample_period=1e-3)
