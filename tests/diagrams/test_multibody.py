"""Actuators on MultibodyPlant joints (diagrams.multibody): the SEA of Calanca et al., "Introducing
Series Elastic Links for Affordable Torque-Controlled Robots", IEEE Robotics and Automation Letters
(2019), with its LeafSystem link vs the same actuator on the joint of
``models/sea_link.sdf`` (J_RLFS = 10.6e-3 kg m^2, Table I); several joints, gear ratios, errors.

Numbers these tests found: open-loop 3 Hz motor-torque sine and PD force control (continuous and
sampled at 3 kHz) give link-angle trajectories equal to ~1e-14 rad (of 0.3-0.6 rad); the
frequency responses torque_reference / motor_torque -> link_angle agree to ~1e-12 relative.
"""

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import UniversalJoint, SpatialInertia, UnitInertia
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, PassThrough

from analysis.linearization import linearize
from simulation.simulator import simulate, vector_input_names, vector_output_names
from diagrams.multibody import (SEA_LINK_SDF, JointDrive, add_joint_actuators,
                                build_sea_on_multibody, connect_actuator_to_joint, load_plant)
from diagrams.cases import arm_safety as case
from diagrams.cases.calanca_sel import ASSUMPTIONS, CALANCA_SEA, CALANCA_SEL, sea_on_multibody
from diagrams.sel import build_sel
from drake_actuators.mechanical.rotary import TorsionalSpringDamper, TorsionalSpringDamperParams
from drake_actuators.mechanical.spring_damper import SpringDamper, SpringDamperParams
import os

FAR = ASSUMPTIONS["free_surface_angle"]["value"]
FIRST = {"force": "torque_reference", "impedance": "equilibrium_angle", "open_loop": "motor_torque"}
TWO_LINK = os.path.join(os.path.dirname(SEA_LINK_SDF), "two_link_arm.urdf")


def _leaf_inputs(controller, u):
    return {FIRST[controller]: u, "surface_angle": FAR, "perturbation_torque": 0.0}


# ------------------------------------------------------------------------------- the model

def test_sea_link_model_has_table_i_inertia_and_no_gravity_torque():
    b = DiagramBuilder()
    plant, _ = load_plant(b, SEA_LINK_SDF)
    assert plant.num_positions() == 1 and plant.num_actuators() == 1
    assert plant.time_step() == 0.0
    ctx = plant.CreateDefaultContext()
    for q in (0.0, 0.7, -2.0):
        plant.SetPositions(ctx, [q])
        np.testing.assert_allclose(plant.CalcMassMatrix(ctx), [[10.6e-3]], rtol=1e-12)
        np.testing.assert_allclose(plant.CalcGravityGeneralizedForces(ctx), [0.0], atol=1e-15)
    np.testing.assert_allclose(CALANCA_SEA.sea_link.inertia, 10.6e-3, rtol=1e-15)


def test_multibody_link_option_ports_and_errors():
    d = build_sel(CALANCA_SEA, "force", "continuous", link="multibody")
    assert vector_input_names(d) == ["link_angle", "link_angular_velocity", "torque_reference"]
    assert vector_output_names(d) == ["link_torque", "link_torque_rate", "motor_torque",
                                      "motor_angle", "motor_angular_velocity",
                                      "link_torque_on_load", "stored_energy", "loss_power"]
    ctx = d.CreateDefaultContext()
    assert ctx.num_continuous_states() == 3       # motor 2 + PID integral
    # the spring's torque on the link: k (theta - q), +q
    ctx.SetContinuousState([0.1, 0.0, 0.0])
    d.GetInputPort("link_angle").FixValue(ctx, [0.04])
    d.GetInputPort("link_angular_velocity").FixValue(ctx, [0.0])
    d.GetInputPort("torque_reference").FixValue(ctx, [0.0])
    np.testing.assert_allclose(d.GetOutputPort("link_torque_on_load").Eval(ctx), [78.0 * 0.06],
                               rtol=1e-14)
    with pytest.raises(ValueError, match=r"link = 'multibody' needs params.config = 'sea'"):
        build_sel(CALANCA_SEL, link="multibody")
    with pytest.raises(ValueError, match=r"link = 'plant'.*'internal', 'multibody'"):
        build_sel(CALANCA_SEA, link="plant")
    with pytest.raises(ValueError, match=r"feedforward.*open_loop"):
        build_sel(CALANCA_SEA, "open_loop", link="multibody", feedforward=True)


# ------------------------------------------------------------------------------- equality

def _sine(t):
    return 0.5 * np.sin(2 * np.pi * 3.0 * t)


@pytest.mark.parametrize("controller,form", [("open_loop", "continuous"), ("force", "continuous"),
                                             ("force", "sampled"), ("impedance", "continuous")])
def test_leaf_link_and_multibody_joint_simulate_the_same(controller, form):
    leaf = build_sel(CALANCA_SEA, controller, form)
    mb = build_sea_on_multibody(CALANCA_SEA, controller, form, model=SEA_LINK_SDF)
    u = (lambda t: 0.3 * np.sin(2 * np.pi * 2.0 * t)) if controller == "impedance" else _sine
    kw = dict(log=["link_angle", "link_torque", "motor_angle"], log_period=1e-3,
              integrator="runge_kutta5", accuracy=1e-10, max_step=1e-3)
    r1 = simulate(leaf, 0.4, inputs=_leaf_inputs(controller, u), **kw)
    r2 = simulate(mb, 0.4, inputs={FIRST[controller]: u}, **kw)
    np.testing.assert_array_equal(r1.time, r2.time)
    assert np.max(np.abs(r1["link_angle"])) > 0.05          # the link really moves
    for n in ("link_angle", "motor_angle"):
        np.testing.assert_allclose(r2[n], r1[n], rtol=0, atol=1e-8)
    np.testing.assert_allclose(r2["link_torque"], r1["link_torque"], rtol=0, atol=1e-6)


@pytest.mark.parametrize("controller", ["open_loop", "force", "impedance"])
def test_leaf_link_and_multibody_joint_linearize_the_same(controller):
    leaf = build_sel(CALANCA_SEA, controller, "continuous")
    mb = build_sea_on_multibody(CALANCA_SEA, controller, "continuous", model=SEA_LINK_SDF)
    outs = ["link_angle", "link_torque"]
    s1 = linearize(leaf, FIRST[controller], outs, at={"inputs": {"surface_angle": FAR}})
    s2 = linearize(mb, FIRST[controller], outs)
    w = 2 * np.pi * np.array([0.1, 1.0, 5.0, 20.0, 100.0])
    g1 = np.array([s1(1j * x) for x in w])
    g2 = np.array([s2(1j * x) for x in w])
    np.testing.assert_allclose(g2, g1, rtol=1e-8)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(s2.A)),
                               np.sort_complex(np.linalg.eigvals(s1.A)), rtol=1e-8, atol=1e-8)
    # the open-loop SEA: poles 0, 0 (free link) and +-j sqrt(k (1/J_m + 1/J_L)) (d_m small)
    if controller == "open_loop":
        J_m, J_l, k = CALANCA_SEA.motor.inertia, 10.6e-3, 78.0
        wn = np.sqrt(k * (1 / J_m + 1 / J_l))
        assert abs(np.max(np.abs(np.linalg.eigvals(s2.A).imag)) / wn - 1) < 1e-3


def test_plant_and_combined_diagram_convert_to_autodiff_and_symbolic():
    mb = sea_on_multibody("force", "continuous")        # the case's set-up
    ad = mb.ToAutoDiffXd()
    assert ad.num_input_ports() == mb.num_input_ports()
    assert mb.ToSymbolic() is not None
    b = DiagramBuilder()
    plant, _ = load_plant(b, SEA_LINK_SDF)
    assert plant.ToAutoDiffXd() is not None


# ------------------------------------------------------------------------------- several joints

def _two_link_with_springs(k=(30.0, 4000.0), r=(1.0, 0.05), elbow_linear=True):
    """Torsional spring (ground -> shoulder, gear r1) and a translational spring on a moment arm
    r2 (ground -> elbow): joint stiffness diag(r1^2 k1, r2^2 k2)."""
    b = DiagramBuilder()
    plant, _ = load_plant(b, TWO_LINK, gravity=[0, 0, 0])
    s1 = b.AddNamedSystem("shoulder_spring",
                          TorsionalSpringDamper(TorsionalSpringDamperParams(stiffness=k[0])))
    zero = b.AddNamedSystem("ground", ConstantVectorSource([0.0]))
    for p in ("angle_a", "angular_velocity_a"):
        b.Connect(zero.get_output_port(), s1.GetInputPort(p))
    drives = {"shoulder": JointDrive(s1, "torque_b", "angle_b", "angular_velocity_b", r[0])}
    if elbow_linear:
        s2 = b.AddNamedSystem("elbow_spring", SpringDamper(SpringDamperParams(stiffness=k[1])))
        for p in ("position_a", "velocity_a"):
            b.Connect(zero.get_output_port(), s2.GetInputPort(p))
        drives["elbow"] = (s2, "force_b", "position_b", "velocity_b", r[1])
    res = add_joint_actuators(b, plant, drives)
    b.ExportOutput(res.angle_outputs["shoulder"], "shoulder_angle")
    if elbow_linear:
        b.ExportOutput(res.angle_outputs["elbow"], "elbow_position")
    b.ExportOutput(plant.get_state_output_port(), "state")
    return b.Build(), plant, res


def test_two_joints_gear_ratios_and_generalized_force_fallback():
    k, r = (30.0, 4000.0), (1.0, 0.05)
    d, plant, res = _two_link_with_springs(k, r)
    assert res.uses_actuation_port and res.uses_generalized_force_port   # elbow has no actuator
    sys = linearize(d, None, "state")
    M = plant.CalcMassMatrix(plant.CreateDefaultContext())
    K = np.diag([r[0] ** 2 * k[0], r[1] ** 2 * k[1]])
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    lam = np.linalg.eigvals(sys.A)
    np.testing.assert_allclose(np.sort(lam.imag[lam.imag > 0]), np.sqrt(w2), rtol=1e-10)
    np.testing.assert_allclose(lam.real, 0.0, atol=1e-10)
    # position mapping: the elbow spring sees r2 q2
    res_sim = simulate(d, 0.5, initial_state={"plant": [0.0, 0.2, 0.0, 0.0]},
                       log=["elbow_position", "state"], integrator="runge_kutta5", accuracy=1e-10)
    np.testing.assert_allclose(res_sim["elbow_position"], r[1] * res_sim["state"][:, 1],
                               rtol=1e-14, atol=1e-15)
    assert np.max(np.abs(res_sim["state"][:, 0])) > 1e-3     # the coupled shoulder moves too


# ------------------------------------------------------------------------------- errors

def _one_joint_builder():
    b = DiagramBuilder()
    plant, _ = load_plant(b, SEA_LINK_SDF)
    sea = b.AddNamedSystem("sea", build_sel(CALANCA_SEA, "force", "continuous",
                                            link="multibody"))
    return b, plant, sea


def test_error_unknown_joint_lists_available():
    b, plant, sea = _one_joint_builder()
    with pytest.raises(ValueError, match=r"no joint named 'elbow'.*available joints: "
                                         r"\['link_joint'\]"):
        connect_actuator_to_joint(b, plant, "elbow", sea)


def test_error_unknown_port_lists_ports():
    b, plant, sea = _one_joint_builder()
    with pytest.raises(ValueError, match=r"no output port 'torque'.*'link_torque_on_load'"):
        connect_actuator_to_joint(b, plant, "link_joint", sea, torque_output="torque")
    with pytest.raises(ValueError, match=r"no input port 'angle'.*'link_angle'"):
        connect_actuator_to_joint(b, plant, "link_joint", sea, angle_input="angle")


def test_error_mismatched_port_size():
    b = DiagramBuilder()
    plant, _ = load_plant(b, SEA_LINK_SDF)
    wide = b.AddNamedSystem("wide", PassThrough(2))
    with pytest.raises(ValueError, match=r"output port 'y' has size 2.*'link_joint' is 1-DOF.*size 1"):
        connect_actuator_to_joint(b, plant, "link_joint", wide, torque_output="y",
                                  angle_input="u", velocity_input="u")


def test_error_joint_not_one_dof_and_bad_gear():
    plant = MultibodyPlant(0.0)
    body = plant.AddRigidBody("ball", SpatialInertia(1.0, np.zeros(3), UnitInertia(1, 1, 1)))
    plant.AddJoint(UniversalJoint("wrist", plant.world_frame(), body.body_frame()))
    plant.Finalize()
    b = DiagramBuilder()
    b.AddSystem(plant)
    sea = b.AddNamedSystem("sea", build_sel(CALANCA_SEA, "force", "continuous",
                                            link="multibody"))
    with pytest.raises(ValueError, match=r"joint 'wrist'.*2 positions.*1-DOF"):
        connect_actuator_to_joint(b, plant, "wrist", sea)
    b2, plant2, sea2 = _one_joint_builder()
    with pytest.raises(ValueError, match=r"gear_ratio.*= 0.*non-zero"):
        connect_actuator_to_joint(b2, plant2, "link_joint", sea2, gear_ratio=0.0)


def test_joint_without_actuator_equals_joint_with_actuator():
    """The same SEA through the generalized-force input (an SDFormat joint with effort 0 has no
    JointActuator) gives the same response as through the actuation input."""
    sdf = open(SEA_LINK_SDF).read().replace("<effort>-1</effort>", "<effort>0</effort>")
    b = DiagramBuilder()
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(sdf, "sdf")
    plant.Finalize()
    assert plant.num_actuators() == 0
    b.AddNamedSystem("plant", plant)
    sea = b.AddNamedSystem("sea", build_sel(CALANCA_SEA, "open_loop", "continuous",
                                            link="multibody"))
    res = connect_actuator_to_joint(b, plant, "link_joint", sea)
    assert res.uses_generalized_force_port and not res.uses_actuation_port
    b.ExportInput(sea.GetInputPort("motor_torque"), "motor_torque")
    b.ExportOutput(res.angle_outputs["link_joint"], "link_angle")
    d = b.Build()
    kw = dict(inputs={"motor_torque": _sine}, log=["link_angle"], log_period=1e-3,
              integrator="runge_kutta5", accuracy=1e-10, max_step=1e-3)
    r1 = simulate(sea_on_multibody("open_loop"), 0.3, **kw)
    r2 = simulate(d, 0.3, **kw)
    np.testing.assert_allclose(r2["link_angle"], r1["link_angle"], rtol=0, atol=1e-10)


# ------------------------------------------------------------------------------- ESEA, Acrobot

from pydrake.common import FindResourceOrThrow  # noqa: E402

from analysis.linearization import find_equilibrium  # noqa: E402
from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA  # noqa: E402
from diagrams.esea import build_esea  # noqa: E402
from drake_actuators.mechanical.mass import Mass  # noqa: E402

ACROBOT = FindResourceOrThrow("drake/examples/acrobot/Acrobot.urdf")
ESEA_EXTERNAL = LEAL_JUNIOR_2016_ESEA.replace(arm=None, load_mode="external")
ELBOW_ARM = 0.05        # [m/rad] moment arm of the ESEA on the Acrobot elbow


def _esea_external_on_mass():
    """The ESEA in load mode "external" closed by the Section 2 arm as a LeafSystem Mass."""
    b = DiagramBuilder()
    esea = b.AddNamedSystem("esea", build_esea(ESEA_EXTERNAL, "continuous"))
    arm = b.AddNamedSystem("arm", Mass(LEAL_JUNIOR_2016_ESEA.arm))
    b.Connect(esea.GetOutputPort("load_force"), arm.GetInputPort("force"))
    b.Connect(arm.GetOutputPort("position"), esea.GetInputPort("load_position"))
    b.Connect(arm.GetOutputPort("velocity"), esea.GetInputPort("load_velocity"))
    b.ExportInput(esea.GetInputPort("force_reference"), "force_reference")
    for n in ("force", "motor_angle", "nut_position", "arm_position", "arm_velocity"):
        b.ExportOutput(esea.GetOutputPort(n), n)
    return b.Build()


def test_esea_external_mode_ports():
    d = build_esea(ESEA_EXTERNAL, "continuous")
    assert vector_input_names(d) == ["force_reference", "load_position", "load_velocity"]
    names = vector_output_names(d)
    assert names[-1] == "load_force"
    assert names[:-1] == vector_output_names(build_esea(LEAL_JUNIOR_2016_ESEA))
    ctx = d.CreateDefaultContext()
    d.GetInputPort("force_reference").FixValue(ctx, [0.0])
    d.GetInputPort("load_position").FixValue(ctx, [-1e-3])
    d.GetInputPort("load_velocity").FixValue(ctx, [0.01])
    k, c = ESEA_EXTERNAL.spring.stiffness, ESEA_EXTERNAL.spring.damping
    # nut at 0: the spring pushes the load by k (0 - x_b) + c (0 - v_b), +x
    np.testing.assert_allclose(d.GetOutputPort("load_force").Eval(ctx), [k * 1e-3 - c * 0.01],
                               rtol=1e-14)
    np.testing.assert_array_equal(d.GetOutputPort("force").Eval(ctx),
                                  d.GetOutputPort("load_force").Eval(ctx))
    np.testing.assert_array_equal(d.GetOutputPort("arm_position").Eval(ctx), [-1e-3])


def test_esea_external_mode_with_mass_equals_interface_mode():
    ref = build_esea(LEAL_JUNIOR_2016_ESEA, "continuous")        # load_mode "interface"
    ext = _esea_external_on_mass()
    logs = ["force", "motor_angle", "nut_position", "arm_position"]
    kw = dict(inputs={"force_reference": 20.0}, log=logs, log_period=1e-4,
              integrator="runge_kutta5", accuracy=1e-10, max_step=1e-4)
    r1, r2 = simulate(ref, 0.03, **kw), simulate(ext, 0.03, **kw)
    assert abs(r1["force"][-1] - 20.0) < 2.0                   # it really tracks the step
    for n in logs:
        scale = np.max(np.abs(r1[n]))
        assert scale > 0
        np.testing.assert_allclose(r2[n], r1[n], rtol=0, atol=1e-8 * scale)
    s1 = linearize(ref, "force_reference", ["force", "arm_position"])
    s2 = linearize(ext, "force_reference", ["force", "arm_position"])
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(s2.A)),
                               np.sort_complex(np.linalg.eigvals(s1.A)), rtol=1e-9)
    w = 2 * np.pi * np.array([1.0, 10.0, 40.0, 200.0, 1e3])
    np.testing.assert_allclose([s2(1j * x) for x in w], [s1(1j * x) for x in w], rtol=1e-9)


def _acrobot_with_sea_and_esea(form="continuous"):
    """Drake's Acrobot: the SEA of diagrams.sel on the shoulder (no JointActuator: generalized
    force input), the ESEA on the elbow (its JointActuator) through a moment arm r."""
    b = DiagramBuilder()
    plant, _ = load_plant(b, ACROBOT)
    sea = b.AddNamedSystem("shoulder_sea", build_sel(CALANCA_SEA, "force", form,
                                                     link="multibody"))
    esea = b.AddNamedSystem("elbow_esea", build_esea(ESEA_EXTERNAL, "continuous"))
    res = add_joint_actuators(b, plant, {
        "shoulder": JointDrive(sea),
        "elbow": JointDrive(esea, "load_force", "load_position", "load_velocity", ELBOW_ARM)})
    b.ExportInput(sea.GetInputPort("torque_reference"), "shoulder_torque_reference")
    b.ExportInput(esea.GetInputPort("force_reference"), "elbow_force_reference")
    b.ExportOutput(res.angle_outputs["shoulder"], "shoulder_angle")
    b.ExportOutput(res.angle_outputs["elbow"], "elbow_position")
    b.ExportOutput(sea.GetOutputPort("link_torque"), "shoulder_torque")
    b.ExportOutput(esea.GetOutputPort("force"), "elbow_force")
    b.ExportOutput(plant.get_state_output_port(), "state")
    return b.Build(), plant, res


def test_acrobot_model_joints():
    b = DiagramBuilder()
    plant, _ = load_plant(b, ACROBOT)
    assert [plant.get_joint(j).name() for j in plant.GetJointIndices()] == [
        "base_weld", "shoulder", "elbow"]
    assert [plant.get_joint_actuator(a).joint().name()
            for a in plant.GetJointActuatorIndices()] == ["elbow"]
    ctx = plant.CreateDefaultContext()        # q = 0: hanging down, no gravity torque
    np.testing.assert_allclose(plant.CalcGravityGeneralizedForces(ctx), [0.0, 0.0], atol=1e-12)


def test_acrobot_with_sea_and_esea_simulates_and_linearizes():
    d, plant, res = _acrobot_with_sea_and_esea()
    assert res.uses_actuation_port and res.uses_generalized_force_port
    x_eq = find_equilibrium(d)                 # the hanging rest, all inputs 0
    np.testing.assert_allclose(x_eq, 0.0, atol=1e-12)
    sys = linearize(d, ["shoulder_torque_reference", "elbow_force_reference"],
                    ["shoulder_angle", "elbow_force"])
    lam = np.linalg.eigvals(sys.A)
    assert sys.nstates == 4 + 3 + 3 + 2        # plant, SEA motor + PD, ESEA motor + PID
    assert np.max(lam.real) <= 1e-9 * np.max(np.abs(lam))
    # the one pole at 0 is the SEA PD controller's state (no integral action), decoupled
    assert np.sum(np.abs(lam) < 1e-9) == 1
    assert np.sum(lam.real < -1e-3) == len(lam) - 1
    r = simulate(d, 0.2, inputs={"shoulder_torque_reference": 0.5, "elbow_force_reference": 5.0},
                 log=["state", "elbow_position", "elbow_force"], log_period=1e-3)
    assert np.all(np.isfinite(r["state"]))
    np.testing.assert_allclose(r["elbow_position"], ELBOW_ARM * r["state"][:, 1], rtol=1e-14,
                               atol=1e-15)
    assert np.max(np.abs(r["state"][:, 1])) > 1e-3          # the elbow moves
    assert abs(r["elbow_force"][-1] - 5.0) < 1.0            # and the ESEA tracks its force


# --- a 1-D contact model on a plant body: the arm-safety arm hitting a constrained head ------------

def _arm_on_head(torque, x_head, covering=None):
    from pydrake.systems.primitives import ConstantVectorSource
    from drake_actuators.human.head import ConstrainedHead
    from diagrams.multibody import SAFETY_ARM_URDF, add_point_contact, load_plant
    b = DiagramBuilder()
    plant, _ = load_plant(b, SAFETY_ARM_URDF)
    head = ConstrainedHead(case.HEAD.replace(position=x_head), covering)
    add_point_contact(b, plant, "end_effector", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], head)
    src = b.AddSystem(ConstantVectorSource([torque]))
    b.Connect(src.get_output_port(), plant.get_actuation_input_port())
    b.ExportOutput(plant.get_state_output_port(), "state")
    b.ExportOutput(head.GetOutputPort("force"), "force")
    return b.Build(), plant


def test_safety_arm_urdf_has_the_papers_inertia():
    from diagrams.multibody import SAFETY_ARM_URDF, load_plant
    b = DiagramBuilder()
    plant, _ = load_plant(b, SAFETY_ARM_URDF)
    ctx = plant.CreateDefaultContext()
    M = plant.CalcMassMatrix(ctx)
    assert M.shape == (1, 1)
    assert M[0, 0] == pytest.approx(4.75 + 3.0 * 0.85 ** 2, rel=1e-9)   # eq. (7): 6.9175 kg m^2


def test_head_on_a_plant_end_effector_matches_the_exact_ode():
    """The plant's end effector at L cos(theta) hits the head; the torque is -L sin(theta) F."""
    from scipy.integrate import solve_ivp
    L, I, K = 0.85, 4.75 + 3.0 * 0.85 ** 2, 150e3
    th0, tau = 1.2, 3.0
    x_head = L * np.cos(th0) - 0.01          # 1 cm away, the arm turns into it (x decreases)
    d, plant = _arm_on_head(tau, x_head)
    sim_ctx = d.CreateDefaultContext()
    pc = plant.GetMyContextFromRoot(sim_ctx)
    plant.SetPositions(pc, [th0])
    from pydrake.systems.analysis import Simulator
    sim = Simulator(d, sim_ctx)
    sim.get_mutable_integrator().set_target_accuracy(1e-9)
    ts = np.linspace(0.0, 0.5, 51)
    xs, fs = [], []
    for t in ts:
        sim.AdvanceTo(t)
        xs.append(d.GetOutputPort("state").Eval(sim_ctx).copy())
        fs.append(d.GetOutputPort("force").Eval(sim_ctx)[0])

    def rhs(t, y):
        th, w = y
        f = K * max(x_head - L * np.cos(th), 0.0)
        return [w, (tau - L * np.sin(th) * f) / I]
    ref = solve_ivp(rhs, (0, 0.5), [th0, 0.0], t_eval=ts, rtol=1e-11, atol=1e-12, max_step=1e-3)
    np.testing.assert_allclose(np.array(xs)[:, 0], ref.y[0], atol=2e-7)
    f_ref = K * np.maximum(x_head - L * np.cos(ref.y[0]), 0.0)
    assert max(fs) > 50.0                   # it did hit the head (peak ~95 N)
    np.testing.assert_allclose(fs, f_ref, atol=2e-3 * max(f_ref))


def test_head_on_a_plant_linearizes_at_a_pressing_equilibrium():
    """Pressing with a constant torque: stiffness about the joint L^2 sin^2 K + L cos K pen."""
    from analysis.linearization import linearize
    from pydrake.systems.framework import DiagramBuilder as DB
    L, I, K, tau = 0.85, 4.75 + 3.0 * 0.85 ** 2, 150e3, 20.0
    th_c = 1.2
    x_head = L * np.cos(th_c)
    # equilibrium: tau = L sin(th) K (x_head - L cos th); one Newton solve
    th = th_c
    for _ in range(50):
        g = L * np.sin(th) * K * (x_head - L * np.cos(th)) - tau
        dg = L * np.cos(th) * K * (x_head - L * np.cos(th)) + L * np.sin(th) * K * L * np.sin(th)
        th -= g / dg
    from drake_actuators.human.head import ConstrainedHead
    from diagrams.multibody import SAFETY_ARM_URDF, add_point_contact, load_plant
    b = DB()
    plant, _ = load_plant(b, SAFETY_ARM_URDF)
    head = ConstrainedHead(case.HEAD.replace(position=x_head))
    add_point_contact(b, plant, "end_effector", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], head)
    b.ExportInput(plant.get_actuation_input_port(), "torque")
    b.ExportOutput(plant.get_state_output_port(), "state")
    d = b.Build()
    lin = linearize(d, "torque", "state", at={"inputs": {"torque": tau}, "state": [th, 0.0]})
    k_joint = dg
    # (the URDF's 1e-9 kg m^2 payload point inertia is the 1.4e-10 relative difference)
    np.testing.assert_allclose(lin.A, [[0.0, 1.0], [-k_joint / I, 0.0]], rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(lin.B, [[0.0], [1.0 / I]], rtol=1e-8)


def test_point_contact_errors():
    from drake_actuators.human.head import ConstrainedHead
    from diagrams.multibody import SAFETY_ARM_URDF, PointContactAdapter, add_point_contact, load_plant
    b = DiagramBuilder()
    plant, _ = load_plant(b, SAFETY_ARM_URDF)
    with pytest.raises(ValueError, match="body 'hand' is not in the plant"):
        add_point_contact(b, plant, "hand", [0, 0, 0], [1, 0, 0], ConstrainedHead(case.HEAD))
    with pytest.raises(ValueError, match="direction_W"):
        PointContactAdapter(plant.GetBodyByName("links").index(), [0, 0, 0], [0, 0, 0])


def test_leaf_and_multibody_arm_with_head_linearize_alike():
    """Issue 8: joint 1 + constrained head as LeafSystems (ArmJoint, ConstrainedHead, exact
    ContactLever) and as a MultibodyPlant with the head on its end effector: same linearization."""
    from analysis.linearization import linearize
    from drake_actuators.human.head import ConstrainedHead
    from drake_actuators.mechanical.arm_joint import ArmJoint, ContactLever
    from diagrams.multibody import SAFETY_ARM_URDF, add_point_contact, load_plant
    L, th, tau = 0.85, 1.2, 20.0
    x_head = L * np.cos(th) + 1e-4          # pressing 0.1 mm: a static point with tau balancing
    lins = []
    for kind in ("leaf", "multibody"):
        b = DiagramBuilder()
        head = b.AddSystem(ConstrainedHead(case.HEAD.replace(position=x_head)))
        if kind == "leaf":
            j = b.AddSystem(ArmJoint(case.JOINT1.replace(initial_angle=th)))
            lev = b.AddSystem(ContactLever(L))
            b.Connect(j.GetOutputPort("end_effector_position"), head.GetInputPort("position"))
            b.Connect(head.GetOutputPort("force"), lev.GetInputPort("force"))
            b.Connect(j.GetOutputPort("angle"), lev.GetInputPort("angle"))
            b.Connect(lev.GetOutputPort("torque"), j.GetInputPort("contact_torque"))
            b.ExportInput(j.GetInputPort("actuator_torque"), "torque")
            b.ExportOutput(j.GetOutputPort("state"), "state")
        else:
            plant, _ = load_plant(b, SAFETY_ARM_URDF)
            add_point_contact(b, plant, "end_effector", [0, 0, 0], [1, 0, 0], head)
            b.ExportInput(plant.get_actuation_input_port(), "torque")
            b.ExportOutput(plant.get_state_output_port(), "state")
        d = b.Build()
        lins.append(linearize(d, "torque", "state", at={"inputs": {"torque": tau},
                                                        "state": [th, 0.0]},
                              equilibrium="taylor"))
    leaf, mb = lins
    # (the URDF's 1e-9 kg m^2 payload point inertia is a 1.4e-10 relative difference)
    np.testing.assert_allclose(mb.A, leaf.A, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(mb.B, leaf.B, rtol=1e-8)
    np.testing.assert_allclose(mb.C, leaf.C, atol=1e-12)
