import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Integrator

from drake_actuators.mechanical import harmonic_drive as hd
from diagrams.cases.penzlin_2019 import PENZLIN_2019_HARMONIC_DRIVE as P
from drake_actuators.mechanical.harmonic_drive import GearedDrive, HarmonicDriveParams
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)

W_MAX = 4.4 * 50.0           # no-load output speed (Table 2) times r_g [rad/s]
TAU_MAX = 2 * P.rated_torque  # [N m]
UNIT = dataclasses.replace(P, k0=1.0, k1=0.0, k2=0.0, a0=1.0, a1=0.0, a2=0.0, a3=0.0,
                           motor_damping=0.0)
J_LOAD = 0.8


def _residual(p, T, w, tau):
    f = hd.efficiency(p, w, tau)
    return tau - T * f if T * w >= 0 else T - tau * f


def test_table3_constants():
    assert (P.ratio, P.rated_torque, P.rotor_inertia, P.gearbox_inertia) == (50.0, 25.0, 5.3e-4, 1.93e-5)
    assert (P.k0, P.k1, P.k2, P.k3) == (1.019, -0.00765, -0.849, 1.758)
    assert (P.a0, P.a1, P.a2, P.a3) == (0.8776, -0.0008136, 1.933e-6, -2.289e-9)
    assert P.motor_damping == 1.5e-5


def test_efficiency_map_within_unit_interval_and_clamp_inactive():
    W = np.linspace(-W_MAX, W_MAX, 121)
    TAU = np.linspace(-TAU_MAX, TAU_MAX, 121)
    raw = np.array([[hd.torque_efficiency(P, t) * hd.speed_efficiency(P, w) for t in TAU] for w in W])
    f = np.array([[hd.efficiency(P, w, t) for t in TAU] for w in W])
    assert np.all(f > 0) and np.all(f <= 1)
    np.testing.assert_array_equal(f, raw)  # the clamp never acts on the operating map
    assert f.min() == pytest.approx((P.k0 + P.k2) * hd.speed_efficiency(P, W_MAX), rel=1e-12)
    assert 0.130 < f.min() < 0.131 and 0.882 < f.max() < 0.883
    # closed-form spot values: K(0) = k0 + k2, eta(0) = a0, symmetric in both signs
    assert hd.torque_efficiency(P, 0.0) == pytest.approx(0.170)
    assert hd.speed_efficiency(P, -100.0) == hd.speed_efficiency(P, 100.0)
    assert hd.speed_efficiency(P, 100.0) == pytest.approx(0.8776 - 0.08136 + 0.01933 - 0.002289)
    # eta is monotone decreasing in |w| on the map
    assert np.all(np.diff([hd.speed_efficiency(P, w) for w in np.linspace(0, W_MAX, 50)]) < 0)


def test_contraction_bound_of_the_fixed_point():
    V = np.linspace(0, 4, 4001)
    e = 10 ** (-P.k3 * V)
    K = P.k0 + P.k1 * V + P.k2 * e
    dK = P.k1 - P.k2 * P.k3 * np.log(10) * e
    L = V * np.abs(dK) / K
    assert L.max() < 0.52
    assert np.max(K) == pytest.approx(1.0056, abs=1e-4)


@pytest.mark.parametrize("n_iter", [5, hd.NEWTON_ITERATIONS])
def test_implicit_solve_residual_over_the_map(n_iter):
    worst = 0.0
    for w in np.linspace(-W_MAX, W_MAX, 31):
        for T in np.concatenate([np.linspace(-3 * TAU_MAX, 3 * TAU_MAX, 61), [1e-9, -1e-9]]):
            tau = hd.solve_output_torque(P, T, w, n_iter=n_iter)
            worst = max(worst, abs(_residual(P, T, w, tau)) / (1 + abs(T)))
            assert abs(tau) <= abs(T) / hd.EFFICIENCY_FLOOR
            # power never grows through the gear: |tau w_l| <= |T w_l| forward, >= backward
            if T * w > 0:
                assert abs(tau) <= abs(T)
            elif T * w < 0:
                assert abs(tau) >= abs(T)
    assert worst < 1e-12
    assert hd.solve_output_torque(P, 0.0, 10.0) == 0.0


def test_implicit_solve_autodiff_matches_implicit_function_theorem():
    from pydrake.autodiffutils import AutoDiffXd
    T, w = 12.0, 80.0
    tau = hd.solve_output_torque(P, AutoDiffXd(T, [1.0]), w)
    h = 1e-6
    fd = (hd.solve_output_torque(P, T + h, w) - hd.solve_output_torque(P, T - h, w)) / (2 * h)
    assert tau.derivatives()[0] == pytest.approx(fd, rel=1e-7)


def _drive_ctx(sys, w, tau_m, tau_l, angle=0.0):
    ctx = sys.CreateDefaultContext()
    ctx.SetContinuousState([angle, w])
    fix_inputs(sys, ctx, {"motor_torque": tau_m, "load_torque": tau_l})
    return ctx


@pytest.mark.parametrize("w,tau_m", [(2.0, 0.4), (-3.0, -0.3), (2.0, -0.1), (0.0, 0.3)])
def test_constant_speed_output_torque_is_static_solution(w, tau_m):
    sys = GearedDrive(P, load_inertia=J_LOAD)
    wm = P.ratio * w
    T = P.ratio * (tau_m - P.motor_damping * wm)
    tau_static = hd.solve_output_torque(P, T, wm)
    ctx = _drive_ctx(sys, w, tau_m, -tau_static)  # load torque that holds the speed constant
    assert sys.EvalTimeDerivatives(ctx).CopyToVector()[1] == pytest.approx(0.0, abs=1e-12)
    assert sys.GetOutputPort("output_torque").Eval(ctx)[0] == pytest.approx(tau_static, rel=1e-12)
    assert sys.GetOutputPort("efficiency").Eval(ctx)[0] == pytest.approx(
        hd.efficiency(P, wm, tau_static), rel=1e-12)


def test_unit_efficiency_is_a_rigid_body_with_total_inertia():
    sys = GearedDrive(UNIT, load_inertia=J_LOAD)
    J_tot = J_LOAD + UNIT.gearbox_inertia + UNIT.ratio ** 2 * UNIT.rotor_inertia
    assert sys.total_inertia == J_tot
    for w, tau_m, tau_l in [(1.0, 0.3, -4.0), (-2.0, 0.3, -40.0), (0.5, -0.2, 3.0)]:
        ctx = _drive_ctx(sys, w, tau_m, tau_l)
        a = sys.EvalTimeDerivatives(ctx).CopyToVector()[1]
        assert a == pytest.approx((UNIT.ratio * tau_m + tau_l) / J_tot, rel=1e-13)
        assert sys.GetOutputPort("loss_power").Eval(ctx)[0] == pytest.approx(0.0, abs=1e-12)
        # output torque accelerates the load side: (J_load + J_g) a = tau_out + tau_l
        tau = sys.GetOutputPort("output_torque").Eval(ctx)[0]
        assert (J_LOAD + UNIT.gearbox_inertia) * a == pytest.approx(tau + tau_l, rel=1e-12)


def test_acceleration_consistent_with_eqs_1_5_7():
    sys = GearedDrive(P, load_inertia=J_LOAD)
    for w, tau_m, tau_l in [(1.5, 0.4, -5.0), (-1.0, 0.2, -30.0), (2.0, 0.05, 8.0)]:
        ctx = _drive_ctx(sys, w, tau_m, tau_l)
        a = sys.EvalTimeDerivatives(ctx).CopyToVector()[1]
        tau = sys.GetOutputPort("output_torque").Eval(ctx)[0]
        wm = P.ratio * w
        T = P.ratio * (tau_m - P.motor_damping * wm - P.rotor_inertia * P.ratio * a)  # (1) x r_g
        f = hd.efficiency(P, wm, tau)
        assert sys.GetOutputPort("efficiency").Eval(ctx)[0] == pytest.approx(f, rel=1e-12)
        if T * wm >= 0:
            assert tau == pytest.approx(T * f, rel=1e-12)            # (5), motor drives
        else:
            assert T == pytest.approx(tau * f, rel=1e-12)            # load drives
        assert (J_LOAD + P.gearbox_inertia) * a == pytest.approx(tau + tau_l, rel=1e-12)  # (7)


def test_back_driving_positive_loss():
    sys = GearedDrive(P, load_inertia=J_LOAD)
    ctx = _drive_ctx(sys, -2.0, 0.2, -30.0)  # load drives backwards against the motor
    r = sys.solve(ctx)
    assert r["T"] * r["wm"] < 0
    gear_loss = (r["T"] - r["tau_out"]) * r["w"]
    assert gear_loss > 0
    assert sys.GetOutputPort("loss_power").Eval(ctx)[0] == pytest.approx(
        gear_loss + P.motor_damping * r["wm"] ** 2)
    assert sys.GetOutputPort("mechanical_power_in").Eval(ctx)[0] == pytest.approx(0.2 * 50 * -2.0)


def _simulate(tau_m, tau_l, t_final):
    b = DiagramBuilder()
    drive = b.AddSystem(GearedDrive(P, load_inertia=J_LOAD))
    src_m = b.AddSystem(ConstantVectorSource([tau_m]))
    src_l = b.AddSystem(ConstantVectorSource([tau_l]))
    integ = b.AddSystem(Integrator(1))
    b.Connect(src_m.get_output_port(), drive.GetInputPort("motor_torque"))
    b.Connect(src_l.get_output_port(), drive.GetInputPort("load_torque"))
    b.Connect(drive.GetOutputPort("loss_power"), integ.get_input_port())
    dg = b.Build()
    sim = Simulator(dg)
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    ctx = sim.get_mutable_context()
    dctx = drive.GetMyContextFromRoot(ctx)
    e0 = drive.GetOutputPort("stored_energy").Eval(dctx)[0]
    sim.AdvanceTo(t_final)
    angle, w = dctx.get_continuous_state_vector().CopyToVector()
    e1 = drive.GetOutputPort("stored_energy").Eval(dctx)[0]
    loss = integ.GetMyContextFromRoot(ctx).get_continuous_state_vector()[0]
    return angle, w, e1 - e0, loss, drive, dctx


@pytest.mark.parametrize("tau_m,tau_l", [(0.5, -10.0), (0.1, -20.0)])
def test_energy_balance(tau_m, tau_l):
    angle, w, dE, loss, drive, dctx = _simulate(tau_m, tau_l, 0.5)
    work_motor = tau_m * P.ratio * angle    # integral of C i w_m, constant motor torque
    work_load = tau_l * angle               # integral of tau_L w_l, constant load torque
    assert abs(dE) > 1e-3 and loss > 0
    assert work_motor + work_load == pytest.approx(dE + loss, rel=1e-4)
    if tau_l < -15:   # the second case ends back-driven (moving backwards, motor pushing forward)
        assert w < 0
        r = drive.solve(dctx)
        assert r["T"] * r["wm"] < 0


def test_ports_and_feedthrough():
    sys = GearedDrive(P)
    assert [sys.get_input_port(i).get_name() for i in range(2)] == ["motor_torque", "load_torque"]
    assert [sys.get_output_port(i).get_name() for i in range(sys.num_output_ports())] == [
        "angle", "angular_velocity", "motor_angular_velocity", "output_torque", "efficiency",
        "mechanical_power_in", "loss_power", "stored_energy"]
    check_feedthrough(sys, {("motor_torque", "angle"): False, ("load_torque", "angular_velocity"): False,
                            ("motor_torque", "motor_angular_velocity"): False,
                            ("load_torque", "stored_energy"): False,
                            ("motor_torque", "output_torque"): True,
                            ("load_torque", "output_torque"): True,
                            ("motor_torque", "mechanical_power_in"): True,
                            ("load_torque", "mechanical_power_in"): False})


def test_scalar_conversion_and_linearization():
    sys = GearedDrive(P, load_inertia=J_LOAD)
    inputs = {"motor_torque": 0.3, "load_torque": -6.0}
    x = [0.1, 1.7]
    ad, sym = check_scalar_conversion(sys, inputs, x=x)
    assert ad.load_inertia == J_LOAD and sym.params == P
    check_linearization_fd(sys, inputs, x, "motor_torque", "output_torque", rtol=1e-5)
    check_linearization_fd(sys, inputs, x, "load_torque", "efficiency", rtol=1e-5)
    # back-driven point too
    check_linearization_fd(sys, {"motor_torque": 0.2, "load_torque": -30.0}, [0.0, -2.0],
                           "motor_torque", "loss_power", rtol=1e-5)


def test_symbolic_evaluation_matches_float():
    """On constant Expressions the symbolic form is the closed Newton expression and gives the
    float law; on variables it is the opaque structure (module docstring, "Expression form"):
    the acceleration depends on exactly the speed and the two torques."""
    from pydrake.symbolic import Expression, Variable
    sys = GearedDrive(P, load_inertia=J_LOAD).ToSymbolic()
    f = GearedDrive(P, load_inertia=J_LOAD)
    ctx = sys.CreateDefaultContext()
    sys.GetInputPort("motor_torque").FixValue(ctx, [Expression(0.3)])
    sys.GetInputPort("load_torque").FixValue(ctx, [Expression(-6.0)])
    for w in [1.7, -0.5]:
        ctx.SetContinuousState([Expression(0.0), Expression(w)])
        a_sym = sys.EvalTimeDerivatives(ctx).CopyToVector()[1]
        a = f.EvalTimeDerivatives(_drive_ctx(f, w, 0.3, -6.0)).CopyToVector()[1]
        assert a_sym.Evaluate() == pytest.approx(a, rel=1e-12)
    v, tm, tl = Variable("w"), Variable("tm"), Variable("tl")
    ctx.SetContinuousState([Expression(0.0), Expression(v)])
    sys.GetInputPort("motor_torque").FixValue(ctx, [Expression(tm)])
    sys.GetInputPort("load_torque").FixValue(ctx, [Expression(tl)])
    a_sym = sys.EvalTimeDerivatives(ctx).CopyToVector()[1]
    assert {x.get_name() for x in a_sym.GetVariables()} == {"w", "tm", "tl"}


@pytest.mark.parametrize("field,value", [("ratio", 0.0), ("rated_torque", -1.0), ("k1", np.nan),
                                         ("a3", np.inf), ("rotor_inertia", -1e-6),
                                         ("gearbox_inertia", -1.0), ("motor_damping", -1e-5)])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(P, **{field: value})


def test_bad_constructor_arguments():
    with pytest.raises(ValueError, match="load_inertia"):
        GearedDrive(P, load_inertia=-0.1)
    with pytest.raises(ValueError, match="total inertia"):
        GearedDrive(dataclasses.replace(P, rotor_inertia=0.0, gearbox_inertia=0.0))
    bare = HarmonicDriveParams(ratio=50.0, rated_torque=25.0, k0=1.0, k1=0.0, k2=0.0, k3=0.0,
                               a0=1.0, a1=0.0, a2=0.0, a3=0.0)
    assert (bare.gearbox_inertia, bare.rotor_inertia, bare.motor_damping) == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="total inertia"):
        GearedDrive(bare)
    assert GearedDrive(bare, load_inertia=2.0).total_inertia == 2.0
    with pytest.raises(TypeError, match="HarmonicDriveParams"):
        GearedDrive(1.0)


def test_float_fast_path_equals_the_generic_solve():
    """The float fast path of the implicit eq. (5) solve gives the AutoDiffXd values exactly."""
    from pydrake.autodiffutils import AutoDiffXd
    from drake_actuators.mechanical import harmonic_drive as hd
    p = P
    for B in np.linspace(-80.0, 80.0, 17):
        for w in np.linspace(-200.0, 200.0, 9):
            fa, ta, f_a = hd._solve_branches(p, float(B), float(w), 0.8, 1.325, 6)
            fb, tb, f_b = hd._solve_branches(p, AutoDiffXd(B, [1.0]), AutoDiffXd(w, [0.0]),
                                             0.8, 1.325, 6)
            assert bool(fa) == bool(fb)
            assert float(ta) == pytest.approx(tb.value(), rel=1e-14, abs=1e-14)
            assert float(f_a) == pytest.approx(f_b.value(), rel=1e-14)
