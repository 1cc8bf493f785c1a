"""PneumaticArmActuator in a minimal harness of its own (joint inertia + quintic reference)."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from diagrams.arm_pneumatic import PneumaticArmActuator
from diagrams.arm_safety import arm_context
from diagrams.cases.arm_safety import ARM_SAFETY, HPEA_PARAMS, PA_PARAMS
from diagrams.cases.arm_safety import PNEUMATIC_ASSUMPTIONS as ASSUMPTIONS
from drake_actuators.pneumatic.actuator import PRESSURE_STATE_UNIT

L1 = 0.85
I_R = 4.75 + 3.0 * L1 ** 2          # eq. 7
KNOTS = [0.0, 0.5, 1.0, 1.5, 2.0]   # Sec. 6.1
POS = [1.257, 0.785, 0.393, 0.785, 1.471]
VEL = [0.0, -1.8 / L1, 0.0, 1.8 / L1, 0.25 / L1]


def _quintic_segments():
    segs = []
    for i in range(len(KNOTS) - 1):
        h = KNOTS[i + 1] - KNOTS[i]
        A = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                      [1, h, h ** 2, h ** 3, h ** 4, h ** 5],
                      [0, 1, 2 * h, 3 * h ** 2, 4 * h ** 3, 5 * h ** 4],
                      [0, 0, 2, 6 * h, 12 * h ** 2, 20 * h ** 3]])
        segs.append(np.linalg.solve(A, [POS[i], VEL[i], 0, POS[i + 1], VEL[i + 1], 0]))
    return segs


SEGS = _quintic_segments()


def reference(t):
    """[theta_d, dtheta_d, ddtheta_d, dddtheta_d] (constant velocity after 2 s)."""
    if t >= KNOTS[-1]:
        return np.array([POS[-1] + VEL[-1] * (t - 2.0), VEL[-1], 0.0, 0.0])
    i = min(int(t / 0.5), 3)
    c, s = SEGS[i], t - KNOTS[i]
    p = np.polynomial.polynomial
    d = [c, p.polyder(c, 1), p.polyder(c, 2), p.polyder(c, 3)]
    return np.array([p.polyval(s, di) for di in d])


class Reference(LeafSystem):
    def __init__(self):
        super().__init__()
        self.DeclareVectorOutputPort("desired", 4, lambda c, o: o.SetFromVector(
            reference(c.get_time())), prerequisites_of_calc={self.time_ticket()})


class Inertia(LeafSystem):
    """I_r1 theta_ddot = torque (eq. 1 without contact)."""

    def __init__(self, inertia, theta0):
        super().__init__()
        self.inertia = inertia
        self.DeclareContinuousState(BasicVector([theta0, 0.0]), 1, 1, 0)
        self.DeclareVectorInputPort("torque", 1)
        st = {self.all_state_ticket()}
        self.DeclareVectorOutputPort("angle", 1, lambda c, o: o.SetAtIndex(
            0, c.get_continuous_state_vector()[0]), prerequisites_of_calc=st)
        self.DeclareVectorOutputPort("angular_velocity", 1, lambda c, o: o.SetAtIndex(
            0, c.get_continuous_state_vector()[1]), prerequisites_of_calc=st)

    def DoCalcTimeDerivatives(self, context, derivatives):
        x = context.get_continuous_state_vector()
        derivatives.get_mutable_vector().SetFromVector(
            [x[1], self.get_input_port(0).Eval(context)[0] / self.inertia])


def _harness(hybrid, seed=0, reaction=None):
    b = DiagramBuilder()
    act = PneumaticArmActuator(hybrid=hybrid, params=HPEA_PARAMS if hybrid else PA_PARAMS)
    ports = act.add_to(b, arm_context(ARM_SAFETY, seed=seed))
    joint = b.AddSystem(Inertia(I_R + ports.inertia, POS[0]))
    ref = b.AddSystem(Reference())
    b.Connect(ports.torque, joint.get_input_port(0))
    b.Connect(joint.GetOutputPort("angle"), ports.angle)
    b.Connect(joint.GetOutputPort("angular_velocity"), ports.angular_velocity)
    b.Connect(joint.GetOutputPort("angle"), ports.measured_angle)     # ideal encoder here
    b.Connect(ref.GetOutputPort("desired"), ports.desired)
    if reaction is not None:
        b.Connect(b.AddSystem(ConstantVectorSource([float(reaction)])).get_output_port(),
                  ports.reaction)
    logs = {}
    for name, port in [("angle", joint.GetOutputPort("angle")),
                       ("desired", ref.GetOutputPort("desired"))] + list(ports.outputs.items()):
        logs[name] = b.AddSystem(VectorLogSink(port.size(), publish_period=1e-3))
        b.Connect(port, logs[name].get_input_port())
    d = b.Build()
    return d, ports, logs


def _simulate(hybrid, t_final, seed=0, reaction=None):
    d, ports, logs = _harness(hybrid, seed, reaction)
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-4)
    sim.AdvanceTo(t_final)
    ctx = sim.get_context()
    out = {k: v.FindLog(ctx).data() for k, v in logs.items()}
    out["t"] = logs["angle"].FindLog(ctx).sample_times()
    return out, ports


def test_reference_matches_the_section_6_1_knots():
    for t, p, v in zip(KNOTS, POS, VEL):
        r = reference(t - 1e-12) if t > 0 else reference(t)
        assert r[0] == pytest.approx(p, abs=1e-9) and r[1] == pytest.approx(v, abs=1e-8)
        assert r[2] == pytest.approx(0.0, abs=1e-7)


def test_interface_and_parameters():
    pa = PneumaticArmActuator(hybrid=False, params=PA_PARAMS)
    hpea = PneumaticArmActuator(hybrid=True, params=HPEA_PARAMS)
    assert arm_context(ARM_SAFETY).link_inertia == I_R and ARM_SAFETY.initial_angle == POS[0]
    assert (pa.name, hpea.name) == ("pa", "hpea")
    assert pa.params is PA_PARAMS and hpea.params is HPEA_PARAMS
    assert HPEA_PARAMS.actuator.motor_torque_limit == 11.6
    a = PA_PARAMS.actuator
    assert (a.piston_area, a.pinion_radius, a.coulomb_friction, a.static_friction,
            a.viscous_friction) == (0.0044, 0.0315, 104.0, 144.0, 355.0)
    assert a.valve.area_gain == 2e-6 and a.valve.supply_pressure == 6e5
    assert "dead_volume" in ASSUMPTIONS and "temperature" in ASSUMPTIONS
    with pytest.raises(ValueError, match="motor_torque_limit"):
        PneumaticArmActuator(hybrid=True, params=PA_PARAMS)
    d, ports, _ = _harness(True)
    assert ports.inertia == 0.0
    assert ports.load_torque.get_name() == "load_torque"
    assert ports.load_torque.get_system().get_name() == "hpea_actuator"
    assert {"pressure", "valve_command", "motor_torque", "friction_torque",
            "estimated_friction_torque"} <= set(ports.outputs)
    names = {d.GetSystems()[i].get_name() for i in range(len(d.GetSystems()))}
    assert {"hpea_actuator", "hpea_pressure_sensor", "hpea_controller"} <= names
    # at rest at t = 0: equal mid pressures, zero torque (eqs. 67-68)
    ctx = d.CreateDefaultContext()
    assert ports.torque.Eval(ports.torque.get_system().GetMyContextFromRoot(ctx))[0] == 0.0


@pytest.fixture(scope="module")
def runs():
    return {"pa": _simulate(False, 2.0)[0], "hpea": _simulate(True, 2.0)[0]}


@pytest.mark.parametrize("name", ["pa", "hpea"])
def test_tracking_over_the_demanding_two_seconds(runs, name):
    r = runs[name]
    e = r["desired"][0] - r["angle"][0]
    rmse = np.sqrt(np.mean(e ** 2))
    # Sec. 6.3.1 publishes PA 15.2 mrad (errors up to 40) and HPEA 2.2 mrad (below 5.5); this
    # harness has an ideal encoder; bounds fixed at the published values
    assert rmse < {"pa": 15.2e-3, "hpea": 2.2e-3}[name]
    assert np.abs(e).max() < {"pa": 40e-3, "hpea": 5.5e-3}[name]
    # physical bounds: pressures within [P_atm, P_s], valve and motor saturations
    P = r["pressure"]
    assert P.min() > 1.01325e5 * 0.99 and P.max() < 6e5 * 1.001
    assert np.abs(r["valve_command"]).max() <= 10.0
    if name == "hpea":
        assert np.abs(r["motor_torque"]).max() <= 11.6
    # tau_P1 = r_p A_g (P_1 - P_2), eqs. 11-12, on the logged signals
    np.testing.assert_allclose(r["pneumatic_torque"][0], 0.0315 * 0.0044 * (P[0] - P[1]),
                               rtol=1e-12, atol=1e-9)


def test_hpea_tracks_better_than_pa(runs):
    rm = {k: np.sqrt(np.mean((r["desired"][0] - r["angle"][0]) ** 2)) for k, r in runs.items()}
    assert rm["hpea"] < 0.5 * rm["pa"]


def test_noise_seeded_reproducible():
    a, _ = _simulate(False, 0.05, seed=5)
    b, _ = _simulate(False, 0.05, seed=5)
    c, _ = _simulate(False, 0.05, seed=6)
    np.testing.assert_array_equal(a["measured_pressure"], b["measured_pressure"])
    assert not np.array_equal(a["measured_pressure"], c["measured_pressure"])
    rel = a["measured_pressure"][:, 1:] / a["pressure"][:, 1:] - 1
    assert np.abs(rel).max() <= 1e-3 + 1e-12


@pytest.mark.parametrize("reaction", [1, 2])
def test_tao_and_wta_drive_the_chambers_to_the_rails(reaction):
    r, _ = _simulate(True, 0.4, reaction=reaction)
    P = r["pressure"][:, -1]
    assert P[0] == pytest.approx(1.01325e5, rel=0.02)                       # CG 1 vented
    assert P[1] == pytest.approx(1.01325e5 if reaction == 1 else 6e5, rel=0.02)
    assert r["motor_torque"][0, -1] == (0.0 if reaction == 1 else -11.6)


def test_plug_in_converts_and_differentiates():
    """The actuator + sensor + controller subsystem converts to AutoDiffXd and Expression; the
    AutoDiffXd torque sensitivity to the joint velocity is the seal damping r_p^2 C_vf (eq. 21)."""
    from pydrake.autodiffutils import AutoDiffXd
    b = DiagramBuilder()
    act = PneumaticArmActuator(hybrid=True, params=HPEA_PARAMS)
    ports = act.add_to(b, arm_context(ARM_SAFETY))
    for name in ["angle", "angular_velocity", "measured_angle", "desired", "reaction",
                 "load_torque"]:
        b.ExportInput(getattr(ports, name), name)
    b.ExportOutput(ports.torque, "torque")
    d = b.Build()
    assert d.ToSymbolic() is not None
    ad = d.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    for name, val in [("angle", [1.0]), ("measured_angle", [1.0]),
                      ("desired", [1.0, 0.8, 0.0, 0.0]), ("reaction", [0.0]),
                      ("load_torque", [0.0])]:
        ad.GetInputPort(name).FixValue(ctx, np.array([AutoDiffXd(v, np.zeros(1)) for v in val]))
    ad.GetInputPort("angular_velocity").FixValue(ctx, np.array([AutoDiffXd(0.8, np.ones(1))]))
    tau = ad.GetOutputPort("torque").Eval(ctx)[0]
    assert tau.derivatives()[0] == pytest.approx(-355.0 * 0.0315 ** 2, rel=1e-12)
    assert tau.value() == pytest.approx(-0.0315 * (104.0 + 355.0 * 0.0315 * 0.8), rel=1e-12)


def test_withdraw_past_the_end_of_the_stroke_keeps_the_dead_volume():
    """WTA from the start drives the PA past theta = 0 (the CG-1 end of the stroke) at ~0.53 s.
    There the pistons rest on their end caps: CG 1 keeps its dead volume, vented to exactly P_atm,
    CG 2 fills to P_s, and RK3 keeps normal steps (1,651 to 0.7 s with the pressures held in bar,
    5,258 in Pa; 173,898 when CG 1 fell to the 1e-7 m^3 floor, its pressure eigenvalue
    -3.3e6 1/s)."""
    assert PA_PARAMS.actuator.stroke == HPEA_PARAMS.actuator.stroke == 0.075
    d, ports, logs = _harness(False, reaction=2)
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-4)
    sim.AdvanceTo(0.7)
    ctx = sim.get_context()
    th = logs["angle"].FindLog(ctx).data()[0]
    P = logs["pressure"].FindLog(ctx).data()
    assert th[-1] < -0.8                                   # well past the end of the stroke
    past = (th < -0.2)
    assert past.sum() > 50
    # vented, V_1 = V_01: at P_atm to the integrator's accuracy, 1e-4 in the state's unit
    # (the pressures are held in bar: 10 Pa)
    np.testing.assert_allclose(P[0, past], 1.01325e5, rtol=0, atol=1e-4 * PRESSURE_STATE_UNIT)
    assert P[1, -1] == pytest.approx(6e5, rel=1e-6)       # filled to the supply
    assert sim.get_integrator().get_num_steps_taken() < 10_000
