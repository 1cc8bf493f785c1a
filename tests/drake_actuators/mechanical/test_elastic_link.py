import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (ConstantVectorSource, Demultiplexer, LogVectorOutput, Sine,
                                        TrajectorySource)
from pydrake.trajectories import PiecewisePolynomial

from drake_actuators.mechanical.contact import ContactParams
from diagrams.cases.calanca_sel import CALANCA_SEL_TABLE_I, CALANCA_SEL_TUBE
from drake_actuators.mechanical.elastic_link import (HollowTubeLinkParams, SeriesElasticLink,
                                                     SeriesElasticLinkParams)
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)

K, DL, H, C = 102.0, 0.01, 1.0e4, 1.0
CONTACT = ContactParams(stiffness=H, damping=C)
P = SeriesElasticLinkParams(stiffness=K, link_damping=DL, contact=CONTACT)
P_FREE = SeriesElasticLinkParams(stiffness=K, link_damping=DL)
IN = ["angle", "angular_velocity", "surface_angle", "perturbation_torque"]
OUT = ["link_torque", "environment_torque", "tip_angle", "tip_angular_velocity", "in_contact",
       "stored_energy", "loss_power"]
QW = 0.1


def _eval(params, q, th, w, qw=QW, tp=0.0):
    s = SeriesElasticLink(params)
    ctx = fix_inputs(s, s.CreateDefaultContext(), {"angle": th, "angular_velocity": w,
                                                   "surface_angle": qw, "perturbation_torque": tp})
    ctx.SetContinuousState([q])
    y = {n: s.GetOutputPort(n).Eval(ctx)[0] for n in OUT}
    y["qdot"] = s.EvalTimeDerivatives(ctx).CopyToVector()[0]
    return y


# ------------------------------------------------------------------- beam model, Table I
def test_hollow_tube_eq6_closed_form():
    t = CALANCA_SEL_TUBE
    R, r = 0.010, 0.0095
    I = np.pi * (R ** 4 - r ** 4) / 4
    assert t.area_moment_of_inertia == pytest.approx(I, rel=1e-14)
    assert t.area_moment_of_inertia == pytest.approx(np.pi * (0.020 ** 4 - 0.019 ** 4) / 64, rel=1e-12)
    assert t.equivalent_torsional_stiffness == pytest.approx(3 * 3e9 * I / 0.35, rel=1e-14)
    # the numbers the module docstring reports (the paper says "in the range of 100", Table I 102)
    assert t.equivalent_torsional_stiffness == pytest.approx(37.46, abs=0.01)
    as_radii = HollowTubeLinkParams(outer_diameter=0.040, inner_diameter=0.038, length=0.35,
                                    youngs_modulus=3e9)
    assert as_radii.equivalent_torsional_stiffness == pytest.approx(599.4, abs=0.1)
    assert t.mass == pytest.approx(1380 * np.pi * (R ** 2 - r ** 2) * 0.35, rel=1e-14)
    assert t.link_inertia == pytest.approx(t.mass * 0.35 ** 2 / 3, rel=1e-14)
    assert t.link_inertia == pytest.approx(6.04e-4, rel=1e-3)


def test_eq5_consistent_with_eq6():
    """dx = -L^3 F/(3EI); with dx = L (theta - q) and tau_e = L F: tau_e = k_eq (theta - q)."""
    t = HollowTubeLinkParams(outer_diameter=0.02, inner_diameter=0.0, length=0.5, youngs_modulus=2e9)
    F = 3.0
    dx = t.tip_deflection(F)
    assert dx == pytest.approx(-0.5 ** 3 * F / (3 * 2e9 * np.pi * 0.01 ** 4 / 4), rel=1e-14)
    dtheta = -dx / t.length          # theta - q, with the paper's sign (the force bends back)
    assert t.length * F / dtheta == pytest.approx(t.equivalent_torsional_stiffness, rel=1e-14)
    assert -t.length ** 2 * F / dx == pytest.approx(t.equivalent_torsional_stiffness, rel=1e-14)
    assert t.tip_deflection(np.array([1.0, 2.0])) == pytest.approx([dx / 3, 2 * dx / 3], rel=1e-14)


def test_density_needed_for_inertia():
    t = HollowTubeLinkParams(outer_diameter=0.02, inner_diameter=0.019, length=0.35,
                             youngs_modulus=3e9)
    with pytest.raises(ValueError, match="density"):
        t.link_inertia
    with pytest.raises(ValueError, match="density"):
        t.mass


@pytest.mark.parametrize("field,value", [("outer_diameter", 0.0), ("inner_diameter", 0.02),
                                         ("inner_diameter", 0.03), ("inner_diameter", -0.001),
                                         ("length", -1.0), ("youngs_modulus", 0.0),
                                         ("density", 0.0), ("density", float("nan"))])
def test_tube_bad_parameters_name_the_field(field, value):
    kwargs = dict(outer_diameter=0.02, inner_diameter=0.019, length=0.35, youngs_modulus=3e9,
                  density=1380.0)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        HollowTubeLinkParams(**kwargs)


def test_table_I():
    T = CALANCA_SEL_TABLE_I
    expected = dict(J_m=20.6e-3, J_DT=0.26e-3, J_RL=4.4e-3, J_RLFS=10.6e-3, J_PL=0.295e-3,
                    k_eq=102.0, k_sea=78.0, P=4.0, D=8.0)
    assert {k: T[k] for k in T.keys()} == expected
    assert T.k_eq == 102.0
    with pytest.raises(KeyError):
        T["k_SEL"]
    # Experiment 3: the masked inertia (J_m + J_DT)/(P + 1), printed 4.16e-3
    assert (T.J_m + T.J_DT) / (T.P + 1) == pytest.approx(4.16e-3, rel=3e-3)


# ------------------------------------------------------------------------ SeriesElasticLink
def test_ports_in_order():
    s = SeriesElasticLink(P)
    assert [s.get_input_port(i).get_name() for i in range(s.num_input_ports())] == IN
    assert [s.get_output_port(i).get_name() for i in range(s.num_output_ports())] == OUT
    assert s.CreateDefaultContext().num_continuous_states() == 1
    with pytest.raises(TypeError, match="link_damping"):   # no default: the value is the user's
        SeriesElasticLinkParams(stiffness=102.0)


def test_free_branch_closed_form():
    q, th, w, tp = 0.05, 0.08, 0.7, 0.3
    y = _eval(P, q, th, w, tp=tp)                  # q < q_w: free
    qd = w + (K * (th - q) + tp) / DL
    assert y["qdot"] == pytest.approx(qd, rel=1e-14)
    assert y["tip_angular_velocity"] == pytest.approx(qd, rel=1e-14)
    assert y["tip_angle"] == q
    assert y["link_torque"] == pytest.approx(-tp, rel=1e-10)     # Prop. 1, instantaneously
    assert y["environment_torque"] == 0.0 and y["in_contact"] == 0.0
    assert y["stored_energy"] == pytest.approx(0.5 * K * (th - q) ** 2, rel=1e-14)
    assert y["loss_power"] == pytest.approx(DL * (w - qd) ** 2, rel=1e-14)
    # power balance tau_s w + tau_p q' = dE/dt + loss
    dE = K * (th - q) * (w - qd)
    assert y["link_torque"] * w + tp * qd == pytest.approx(dE + y["loss_power"], rel=1e-9)


def test_contact_branch_closed_form():
    q, th, w, tp = 0.101, 0.2, 0.4, -0.5
    y = _eval(P, q, th, w, tp=tp)
    pen = q - QW
    qd = (K * (th - q) + DL * w + tp - H * pen) / (DL + C)
    f = H * pen + C * qd
    assert f > 0
    assert y["qdot"] == pytest.approx(qd, rel=1e-13)
    assert y["environment_torque"] == pytest.approx(f, rel=1e-13)
    assert y["in_contact"] == 1.0
    tau_s = K * (th - q) + DL * (w - qd)
    assert y["link_torque"] == pytest.approx(tau_s, rel=1e-13)
    assert y["link_torque"] == pytest.approx(f - tp, rel=1e-12)  # massless balance
    assert y["stored_energy"] == pytest.approx(0.5 * K * (th - q) ** 2 + 0.5 * H * pen ** 2,
                                               rel=1e-14)
    assert y["loss_power"] == pytest.approx(DL * (w - qd) ** 2 + C * qd ** 2, rel=1e-13)
    dE = K * (th - q) * (w - qd) + H * pen * qd
    assert tau_s * w + tp * qd == pytest.approx(dE + y["loss_power"], rel=1e-10)


def test_released_branch_when_contact_would_pull():
    """Penetrated, but the link pulls back hard: the contact branch would give f < 0 -> free."""
    q, th, w = 0.1001, 0.0, -2.0
    y = _eval(P, q, th, w)
    pen = q - QW
    qd_con = (K * (th - q) + DL * w - H * pen) / (DL + C)
    assert H * pen + C * qd_con < 0
    qd = w + K * (th - q) / DL
    assert H * pen + C * qd < 0                  # the free branch is consistent
    assert y["qdot"] == pytest.approx(qd, rel=1e-14)
    assert y["environment_torque"] == 0.0 and y["in_contact"] == 0.0
    assert y["loss_power"] == pytest.approx(DL * (w - qd) ** 2 - H * pen * qd, rel=1e-13)
    dE = K * (th - q) * (w - qd) + H * pen * qd
    assert y["link_torque"] * w == pytest.approx(dE + y["loss_power"], rel=1e-10)


def test_surface_ignored_without_contact():
    a = _eval(P_FREE, 0.5, 0.6, 0.1, qw=0.0, tp=0.2)
    b = _eval(P_FREE, 0.5, 0.6, 0.1, qw=10.0, tp=0.2)
    assert a == b and a["environment_torque"] == 0.0


def _simulate(params, theta, q0, t_final, qw=QW, tp=0.0, log_period=1e-5, max_step=1e-5):
    """theta = ("ramp", theta0, w) or ("sine", amplitude, omega)."""
    b = DiagramBuilder()
    link = b.AddSystem(SeriesElasticLink(params))
    if theta[0] == "ramp":
        _, th0, w = theta
        traj = PiecewisePolynomial.FirstOrderHold([0.0, t_final + 1.0],
                                                  np.array([[th0, th0 + w * (t_final + 1.0)]]))
        src = b.AddSystem(TrajectorySource(traj, output_derivative_order=1))
        demux = b.AddSystem(Demultiplexer(2))
        b.Connect(src.get_output_port(), demux.get_input_port())
        th_port, w_port = demux.get_output_port(0), demux.get_output_port(1)
    else:
        _, A, om = theta
        src = b.AddSystem(Sine(A, om, 0.0, 1))
        th_port, w_port = src.get_output_port(0), src.get_output_port(1)
    b.Connect(th_port, link.GetInputPort("angle"))
    b.Connect(w_port, link.GetInputPort("angular_velocity"))
    b.Connect(b.AddSystem(ConstantVectorSource([qw])).get_output_port(),
              link.GetInputPort("surface_angle"))
    b.Connect(b.AddSystem(ConstantVectorSource([tp])).get_output_port(),
              link.GetInputPort("perturbation_torque"))
    logs = {n: LogVectorOutput(link.GetOutputPort(n), b, publish_period=log_period) for n in OUT}
    logs["theta"] = LogVectorOutput(th_port, b, publish_period=log_period)
    logs["w"] = LogVectorOutput(w_port, b, publish_period=log_period)
    d = b.Build()
    sim = Simulator(d)
    ctx = link.GetMyContextFromRoot(sim.get_mutable_context())
    ctx.SetContinuousState([q0])
    integ = sim.get_mutable_integrator()
    integ.set_target_accuracy(1e-9)
    integ.request_initial_step_size_target(min(max_step, 1e-6))
    integ.set_maximum_step_size(max_step)
    sim.AdvanceTo(t_final)
    out = {n: lg.FindLog(sim.get_context()) for n, lg in logs.items()}
    t = out["theta"].sample_times()
    return t, {n: lg.data()[0] for n, lg in out.items()}


def test_free_tip_follows_theta_zero_perturbation():
    th, q0 = 0.3, 0.0
    t, y = _simulate(P_FREE, ("ramp", th, 0.0), q0, 2e-3)
    tc = DL / K                                                  # 0.098 ms
    np.testing.assert_allclose(y["tip_angle"], th - (th - q0) * np.exp(-t / tc), atol=1e-6)
    assert y["tip_angle"][-1] == pytest.approx(th, abs=1e-7)
    np.testing.assert_allclose(y["link_torque"], 0.0, atol=1e-10)  # tau_s = -tau_p = 0 throughout


def test_free_constant_perturbation_deflection_measures_it():
    """Prop. 1: with the motor moving at w, steady k (theta - q) = -tau_p and q' = w."""
    tp, w = 0.8, 1.5
    t, y = _simulate(P_FREE, ("ramp", 0.0, w), 0.0, 3e-3, tp=tp)
    np.testing.assert_allclose(y["link_torque"], -tp, rtol=1e-9)
    deflection_torque = K * (y["theta"] - y["tip_angle"])
    assert deflection_torque[-1] == pytest.approx(-tp, rel=1e-5)
    assert y["tip_angular_velocity"][-1] == pytest.approx(w, rel=1e-5)


def test_static_contact_springs_in_series():
    th = 0.2
    t, y = _simulate(P, ("ramp", th, 0.0), 0.0, 5e-3)       # starts free, hits the surface, settles
    q_ss = (K * th + H * QW) / (K + H)
    tau_ss = K * H / (K + H) * (th - QW)
    assert y["tip_angle"][-1] == pytest.approx(q_ss, rel=1e-7)
    assert y["link_torque"][-1] == pytest.approx(tau_ss, rel=1e-6)
    assert y["environment_torque"][-1] == pytest.approx(tau_ss, rel=1e-6)
    assert y["in_contact"][-1] == 1.0
    # Prop. 1 at every instant with no perturbation: strain-gauge reading == force sensor
    np.testing.assert_allclose(y["link_torque"], y["environment_torque"], rtol=1e-9, atol=1e-9)


def test_impact_at_constant_speed_is_finite_and_continuous():
    """theta = q_w + w (t - t0) into a surface at q_w: no impulse; after first touch at t0,

    (d_l + c) x' + (k + h) x = k w s + d_l w,  x = q - q_w, s = t - t0, x(0) = 0
    => x = a w s + b (1 - exp(-s/tau)),  a = k/(k+h),  b = w (d_l - (d_l + c) a)/(k+h),
       tau = (d_l + c)/(k+h);  f_c = h x + c x'.
    """
    w, t0 = 0.5, 1e-3
    th0 = QW - w * t0
    t, y = _simulate(P, ("ramp", th0, w), th0, t0 + 2e-3, log_period=2e-6, max_step=2e-6)
    s = t - t0
    a, tau = K / (K + H), (DL + C) / (K + H)
    b = w * (DL - (DL + C) * a) / (K + H)
    inc = s > 4e-6
    decay = np.exp(-np.maximum(s, 0.0) / tau)
    x = a * w * s + b * (1 - decay)
    xd = a * w + b / tau * decay
    f = H * x + C * xd
    np.testing.assert_allclose(y["environment_torque"][inc], f[inc], rtol=2e-3, atol=1e-5)
    assert np.all(y["environment_torque"][s < -4e-6] == 0.0)
    # finite: bounded by the springs-in-series torque plus the damper terms, never impulsive
    bound = K * H / (K + H) * np.maximum(y["theta"] - QW, 0) + w * max(DL, C)
    assert np.all(y["environment_torque"] <= bound + 1e-9)
    # the only jump is the damper's at first touch, c d_l w/(d_l + c) = 5 mN m; otherwise smooth
    df = np.abs(np.diff(y["environment_torque"]))
    jump = C * DL * w / (DL + C)
    assert df.max() <= jump * 1.05 + 1e-6
    ramp_rate = K * H / (K + H) * w * 2e-6 * 1.5                  # per-sample change on the ramp
    assert np.sort(df)[-2] <= ramp_rate + 1e-6
    # and the tip followed theta exactly up to the touch (e(0) = 0 stays 0 in the free branch)
    pre = s < -1e-5
    np.testing.assert_allclose(y["tip_angle"][pre], y["theta"][pre], atol=1e-9)


def test_energy_balance_over_run_with_contact_and_perturbation():
    """Power into the link, tau_s w (the motor's) + tau_p q' (the hand's), equals the rate of
    change of stored_energy plus loss_power; checked integrated over a sinusoidal motor motion
    that makes and breaks contact with a fixed surface."""
    params = SeriesElasticLinkParams(stiffness=K, link_damping=0.05,
                                     contact=ContactParams(stiffness=2.0e3, damping=0.5))
    tp = 0.3
    t, y = _simulate(params, ("sine", 0.2, 2 * np.pi * 10.0), 0.0, 0.1, qw=0.1, tp=tp,
                     log_period=5e-6, max_step=5e-6)
    assert y["in_contact"].max() == 1.0 and y["in_contact"].min() == 0.0
    p_in = y["link_torque"] * y["w"] + tp * y["tip_angular_velocity"]
    w_in = np.trapezoid(p_in, t)
    e_loss = np.trapezoid(y["loss_power"], t)
    dE = y["stored_energy"][-1] - y["stored_energy"][0]
    scale = np.trapezoid(np.abs(p_in), t)
    assert e_loss > 0.05 * scale
    assert w_in == pytest.approx(dE + e_loss, abs=1e-4 * scale)


def test_conversion_feedthrough_linearization():
    contact_pt = {"angle": 0.2, "angular_velocity": 0.4, "surface_angle": QW,
                  "perturbation_torque": -0.5}
    free_pt = {"angle": 0.05, "angular_velocity": 0.4, "surface_angle": QW,
               "perturbation_torque": 0.3}
    s = SeriesElasticLink(P)
    for pt, x in [(contact_pt, [0.101]), (free_pt, [0.04])]:
        ad, sym = check_scalar_conversion(s, pt, x)
        assert ad.params == P and sym.params == P
        for u in IN:
            for out in ["link_torque", "tip_angular_velocity", "environment_torque", "stored_energy",
                        "loss_power"]:
                check_linearization_fd(s, pt, x, u, out)
    check_feedthrough(s, {("angle", "link_torque"): True,
                          ("angular_velocity", "link_torque"): True,
                          ("perturbation_torque", "link_torque"): True,
                          ("surface_angle", "environment_torque"): True,
                          ("angle", "tip_angular_velocity"): True})
    check_feedthrough(s, {(u, "tip_angle"): False for u in IN})
    # linearized contact dynamics: xdot = -(k + h)/(d_l + c) x + ...
    lin = check_linearization_fd(s, contact_pt, [0.101], "angle", "link_torque")
    assert lin.A()[0, 0] == pytest.approx(-(K + H) / (DL + C), rel=1e-12)
    lin = check_linearization_fd(s, free_pt, [0.04], "angle", "tip_angular_velocity")
    assert lin.A()[0, 0] == pytest.approx(-K / DL, rel=1e-12)
    assert lin.D()[0, 0] == pytest.approx(K / DL, rel=1e-12)
    check_scalar_conversion(SeriesElasticLink(P_FREE), free_pt, [0.04])


def test_wrong_params_type():
    with pytest.raises(TypeError, match="SeriesElasticLinkParams"):
        SeriesElasticLink(CONTACT)
    with pytest.raises(TypeError, match="contact"):
        SeriesElasticLinkParams(stiffness=1.0, link_damping=0.01, contact=(1e4, 1.0))


@pytest.mark.parametrize("field,value", [("stiffness", 0.0), ("stiffness", -1.0),
                                         ("link_damping", 0.0), ("link_damping", -0.01),
                                         ("stiffness", float("nan"))])
def test_bad_parameters_name_the_field(field, value):
    kwargs = dict(stiffness=1.0, link_damping=0.01)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        SeriesElasticLinkParams(**kwargs)
