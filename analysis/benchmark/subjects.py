"""The library's actuators as :class:`~analysis.benchmark.registry.Subject` s, registered by
:func:`builtin_subjects` (explicitly, once; importing this module registers nothing).

Common test per subject (see :mod:`analysis.benchmark`):

* electric and hydraulic SEA of Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator:
  Design, Analysis and Comparison" (DOI 10.5772/63573), Section 4 set-up (the 3.336e3 kN/m spring,
  output locked for the force loop, imposed output motion for the impedance), gains from the
  paper's own tuning method where it has a solution (as in the reproduction report);
* SEL and SEA joints of Calanca et al., "Introducing Series Elastic Links for Affordable
  Torque-Controlled Robots", continuous PD torque control of eq. (10): force loop pressed on the
  stiff surface (the contact case of Experiment 1), impedance ``tau_p / q`` of the free link felt by
  a hand (zero torque reference);
* the PREHydrA knee (fixed load at its design angle and arm);
* the CPEA of Penzlin et al., "Design and Analysis of a Clutched Parallel Elastic Actuator"
  (clutch engaged, free, spring removed): its torque mode is the motor drive's current loop,
  open loop through the harmonic drive (no joint torque sensor); force loop and task with the
  output locked (:func:`diagrams.cpea.build_cpea_locked`), impedance of the actuator alone with a
  zero current command, and its own cascade's position bandwidth with the pendulum;
* the four arm-safety actuators of "Actuators for Improving Robotic Arm Safety While Maintaining
  Performance: A Comparison Study" (CEA, SEA, PA, HPEA on joint 1): position-controlled joints
  with a 1 kHz sampled model-based controller, which Drake cannot linearize with the continuous
  plant. Their frequency metrics are *simulated* (:mod:`analysis.excitation`, stepped sines,
  :data:`analysis.benchmark.arm.ARM_EXCITATION`) on
  :func:`analysis.benchmark.arm.build_arm_joint_test` (the collision diagram's joint,
  actuator, controller and encoder without the head, with the reference and an external joint
  torque exported): position tracking (reference -> joint angle) and the impedance a person
  pushing the arm feels while the controller holds its position; plus the collision metrics.

Linear actuators get joint-equivalent values at the common moment arm
:data:`COMMON_MOMENT_ARM` (the 110 mm average arm of the PREHydrA knee design, "Design, Control and
Evaluation of the Electro-Hydrostatic Actuator, PREHydrA, for Gait Restoration Exoskeleton
Technology", Sec. IV-A): the common task is a knee-class joint driven at that arm.
"""

from __future__ import annotations

import functools

import control
import numpy as np

from analysis.benchmark.registry import SUBJECTS, Subject, register_subject
from analysis.benchmark.task import TASK
from analysis.cpea import loop_transfer_functions
from analysis.linearization import linearize
from analysis.workspaces.leal_junior_2016 import Workspace as LealWorkspace
from analysis.workspaces.prehydra import Workspace as PrehydraWorkspace
from simulation.simulator import simulate
from diagrams import cpea, sel
from diagrams.cases import calanca_sel as calanca
from diagrams.cases import penzlin_2019 as penzlin
from diagrams import prehydra as ph
from diagrams.cases import leal_junior_2016 as leal
from diagrams.cases import prehydra as prehydra_case
from diagrams.cases.prehydra import PREHYDRA_DESIGN_ANGLE, prehydra_design_arm
from drake_actuators.control.lead_lag import force_controller_tf
from drake_actuators.control.pid import pid_transfer_function

__all__ = ["builtin_subjects", "COMMON_MOMENT_ARM", "CALANCA_TASK_TORQUE", "PREHYDRA_TASK_FORCE",
           "HSEA_TASK_SKIP"]

#: [N m] task amplitude of the Calanca joints: the paper states no peak torque; its force-tracking
#: experiment (Experiment 1) steps the reference to 1 N m against the surface.
CALANCA_TASK_TORQUE = calanca.PROTOCOL["exp1_step"]

#: [N] the PREHydrA's stated actuator force range is -400 ... 1100 N (abstract); the task's
#: fraction of 1100 N.
PREHYDRA_TASK_FORCE = TASK["fraction"] * 1100.0

#: [m/rad] common moment arm of the linear actuators' joint-equivalent values (stated above).
COMMON_MOMENT_ARM = 0.110


def _invert_siso(sys):
    tf = control.tf(sys)
    return control.tf(tf.den[0][0], tf.num[0][0])


@functools.lru_cache(maxsize=None)
def _leal_ws():
    return LealWorkspace()


def _leal_loop_gain(key):
    ws = _leal_ws()
    _, p, _ = ws.setup(key)
    return control.series(pid_transfer_function(p.gains), ws.plant(key))


def _sim_task(d, reference, t_final, input_name, force, power, power_kind, extra_inputs=None,
              initial_state=None, max_step=1e-4, accuracy=1e-6, log_period=1e-3,
              compiled=True):
    inputs = {input_name: reference}
    inputs.update(extra_inputs or {})
    res = simulate(d, t_final, inputs=inputs, initial_state=initial_state,
                   log=[force] + list(power) + ["loss_power", "stored_energy"],
                   log_period=log_period, max_step=max_step, accuracy=accuracy,
                   divergence_limit=1e9, compiled=compiled)
    pw = res[power[0]] if len(power) == 1 else res[power[0]] * res[power[1]]
    return dict(time=res.time, force=res[force], power=pw, power_kind=power_kind,
                loss_power=res["loss_power"], stored_energy=res["stored_energy"])


def _leal_task(key, reference, t_final):
    kind, p, _ = _leal_ws().setup(key)
    d = leal.build(kind, p, controller="sampled")
    return _sim_task(d, reference, t_final, "force_reference", "force",
                     ["electrical_power" if kind == "esea" else "hydraulic_power"],
                     "electrical v i" if kind == "esea" else
                     "hydraulic p_a Q_a + p_b Q_b (into the chambers)")


def _esea_subjects():
    for key, label, mass, force, speed in (
            ("esea_s4", "Electric SEA (Leal Junior 2016, Sec. 4)", leal.STATED["esea_mass"],
             leal.STATED["esea_max_force"], leal.STATED["esea_continuous_speed"]),
            ("hsea_s4", "Hydraulic SEA (Leal Junior 2016, Sec. 4)", leal.STATED["hsea_mass"],
             leal.hsea_max_force(), leal.STATED["hsea_speed"])):
        register_subject(Subject(
            key=key, label=label, source="Leal Junior et al. 2016, DOI 10.5772/63573",
            domain="linear",
            force_loop=functools.partial(lambda k: _leal_ws().closed_loop(k), key),
            impedance=functools.partial(lambda k: _leal_ws().impedance(k), key),
            loop_gain=functools.partial(_leal_loop_gain, key),
            zero_force_band=(0.05, 0.2), moment_arm=COMMON_MOMENT_ARM, mass=mass,
            peak_force=force, peak_speed=speed,
            force_resolution=leal.STATED["min_force"],
            # TODO(issue 13): the nonlinear HSEA takes ~1e-7 s steps (666,203 RK3 steps for
            # 0.2 s of a 1 kN step at accuracy 1e-6, radau3 no better: 529,999), so its 2 s task
            # costs ~120 s CPU; find the non-smooth term (the valve's null/regularisation or the
            # chambers' vapour floor) and model it as what it is before it runs on the defaults
            task=functools.partial(_leal_task, key) if key != "hsea_s4" else None,
            task_skip=("" if key != "hsea_s4" else HSEA_TASK_SKIP),
            task_amplitude=TASK["fraction"] * force,
            task_linear=True,
            task_basis="half the stated peak force",
            notes=f"spring {leal.SETUPS[key][1].spring.stiffness:.4g} N/m"))


#: Why the Sec. 4 HSEA's nonlinear task run is not made (its linearized prediction is).
HSEA_TASK_SKIP = ("nonlinear run not made: the physical HSEA's valve and chambers force ~1e-7 s "
                  "integrator steps (666,203 steps for 0.2 s of a 1 kN step at accuracy 1e-6; "
                  "radau3: 529,999), ~120 s CPU for the 2 s task; the linearized loop's "
                  "prediction is given")


@functools.lru_cache(maxsize=None)
def _sel_force_loop(config):
    p = calanca.preset(config)
    d = sel.build_sel(p, "force", "continuous")
    # pressed on the surface at 1 N m: tau_s = P/(1+P) = 0.8 N m; the PD law's unused integrator
    # drifts, so a Taylor linearization at this static point (its A, B, C, D)
    tau = p.gains.p / (1.0 + p.gains.p)
    h = (p.link.contact if config == "sel" else p.link.contact).stiffness
    q0 = tau / h
    if config == "sel":
        x0 = np.array([q0 + tau / p.link.stiffness, 0.0, q0, 0.0])
    else:
        x0 = np.array([q0 + tau / p.sea_spring.stiffness, 0.0, q0, 0.0, 0.0])
    at = {"inputs": {"torque_reference": 1.0, "surface_angle": 0.0}, "state": x0}
    return linearize(d, "torque_reference", "link_torque", at=at, equilibrium="taylor")


@functools.lru_cache(maxsize=None)
def _sel_impedance(config):
    p = calanca.preset(config)
    d = sel.build_sel(p, "force", "continuous")
    Y = linearize(d, "perturbation_torque", "link_angle",
                  at={"inputs": {"torque_reference": 0.0, "surface_angle":
                                 calanca.ASSUMPTIONS["free_surface_angle"]["value"]}})
    return _invert_siso(Y)


def _sel_loop_gain(config):
    p = calanca.preset(config)
    d = sel.build_sel(p, "open_loop", "continuous")
    T = _sel_force_loop(config)
    x0 = T.operating_point["state"]
    at = {"inputs": {"motor_torque": 0.8, "surface_angle": 0.0}, "state": x0[:-1]}
    G = linearize(d, "motor_torque", ["link_torque", "link_torque_rate"], at=at,
                  equilibrium="taylor")
    return p.gains.p * G[0, 0] + p.gains.d * G[1, 0]


def _sel_task(config, reference, t_final):
    p = calanca.preset(config)
    d = sel.build_sel(p, "force", "continuous")
    res = simulate(d, t_final, inputs={"torque_reference": reference, "surface_angle": 0.0,
                                       "perturbation_torque": 0.0},
                   log=["link_torque", "motor_torque", "motor_angular_velocity"],
                   log_period=1e-3, max_step=1e-4, divergence_limit=1e9, compiled=True)
    return dict(time=res.time, force=res["link_torque"],
                power=res["motor_torque"] * res["motor_angular_velocity"],
                power_kind="motor mechanical tau_m w_m (no electrical model)")


def _sel_subjects():
    for config, label in (("sel", "Series elastic link (Calanca)"),
                          ("sea", "Rotary SEA, 78 N m/rad (Calanca)")):
        p = calanca.preset(config)
        register_subject(Subject(
            key=f"calanca_{config}", label=label,
            source=('Calanca et al., "Introducing Series Elastic Links for Affordable '
                    'Torque-Controlled Robots"'),
            domain="rotary", force_loop=functools.partial(_sel_force_loop, config),
            impedance=functools.partial(_sel_impedance, config),
            loop_gain=functools.partial(_sel_loop_gain, config), zero_force_band=(0.5, 2.0),
            task=functools.partial(_sel_task, config),
            task_amplitude=CALANCA_TASK_TORQUE, task_linear=True,
            task_basis=("the 1 N m torque step of the paper's Experiment 1 (no peak torque is "
                        "stated)"),
            notes=f"stiffness {p.stiffness:.4g} N m/rad; force loop on the stiff surface"))


@functools.lru_cache(maxsize=None)
def _prehydra_ws():
    return PrehydraWorkspace()


def _prehydra_r0():
    return prehydra_design_arm()


@functools.lru_cache(maxsize=None)
def _prehydra_force_loop():
    P, th, r0 = prehydra_case.PREHYDRA_LINEAR, PREHYDRA_DESIGN_ANGLE, _prehydra_r0()
    d = ph.build_prehydra(P, controller="force", load="fixed", moment_arm=r0, fixed_angle=th)
    f_hold = P.pendulum.gravity_gain * np.sin(th) / r0
    eq = ph.equilibrium_state(P, th, load="fixed", moment_arm=r0, force_offset=f_hold)
    return linearize(d, "force_reference", "force",
                     at={"state": ph.state_vector(d, eq), "inputs": {"force_reference": f_hold}},
                     tol=1e-3)


def _prehydra_impedance():
    # Fig. 15's theta_p -> F_out [N/rad], as F / X at the output with X = r0 theta_p
    return _prehydra_ws().impedance(_prehydra_r0()) / _prehydra_r0()


def _prehydra_loop_gain():
    return force_controller_tf(prehydra_case.PREHYDRA_FORCE_GAINS) * _prehydra_ws().plant(_prehydra_r0(), load="fixed")


def _prehydra_hold():
    return prehydra_case.PREHYDRA_LINEAR.pendulum.gravity_gain * np.sin(PREHYDRA_DESIGN_ANGLE) \
        / _prehydra_r0()


def _prehydra_task(reference, t_final):
    # the full model (Coulomb seal friction included: PREHYDRA, not PREHYDRA_LINEAR) with the
    # continuous form of the force controller (the one linearized for the force loop). At the
    # held force (517.8 N) the series spring rests on its housing stop (464 N = k s), where the
    # force loop has 15x its design plant stiffness and is unstable in the small: the force
    # buzzes there in a ~380 Hz limit cycle of ~19 N peak to peak. It is logged after every
    # integrator step (log_period=None: ~80 us steps in the hold), because a 1 ms log aliases
    # the buzz and the energy balance no longer closes. Accuracy 1e-4 (the hydraulic states in
    # MPa, see drake_actuators.hydraulic.hydrostatic)
    P, th, r0 = prehydra_case.PREHYDRA, PREHYDRA_DESIGN_ANGLE, _prehydra_r0()
    d = ph.build_prehydra(P, controller="force", form="continuous", load="fixed", moment_arm=r0,
                          fixed_angle=th)
    eq = ph.equilibrium_state(P, th, load="fixed", moment_arm=r0, force_offset=_prehydra_hold())
    return _sim_task(d, reference, t_final, "force_reference", "force", ["motor_power"],
                     "motor mechanical (servo drive output)",
                     initial_state=ph.state_vector(d, eq), max_step=1e-3, accuracy=1e-4,
                     log_period=None,
                     # the Python leaves: at the task's 518 N hold (past the series spring's
                     # stroke) the loop buzzes unstably at 380 Hz and the compiled path's
                     # round-off moves the energy per cycle by 0.2 % (RMSE by 0.007 %)
                     compiled=False)


def _prehydra_subject():
    register_subject(Subject(
        key="prehydra", label="PREHydrA electro-hydrostatic knee",
        source=('"Design, Control and Evaluation of the Electro-Hydrostatic Actuator, PREHydrA, '
                'for Gait Restoration Exoskeleton Technology"'),
        domain="linear", force_loop=_prehydra_force_loop, impedance=_prehydra_impedance,
        loop_gain=_prehydra_loop_gain, zero_force_band=(2.0, 5.0),
        moment_arm=_prehydra_r0(), task=_prehydra_task, task_amplitude=PREHYDRA_TASK_FORCE,
        task_offset=_prehydra_hold(), task_linear=True,
        task_basis="half the 1100 N top of the stated -400 ... 1100 N range, from the holding force",
        notes="fixed load at -16 deg, constant moment arm (its own design arm); impedance of "
              "Fig. 15 with the force loop closed; the task's 517.8 N hold is beyond the series "
              "spring's 464 N stroke (Sec. III-B), so the spring rests on its housing stop there"))


@functools.lru_cache(maxsize=None)
def _cpea_force_loop():
    P = penzlin.PENZLIN_2019_CPEA
    i0 = 0.5 * P.drive.current_limit
    d = cpea.build_cpea_locked(P)
    return linearize(d, "current_command", "joint_torque",
                     at={"inputs": {"current_command": i0},
                         "state": {"drive": [i0, P.drive.resistance * i0 / P.drive.ki]}})


def _cpea_loop_gain():
    dp = penzlin.PENZLIN_2019_CPEA.drive
    # PI current law on the R-L armature, rotor locked (no back-EMF): kp (s + ki/kp)/s / (L s + R)
    return control.tf([dp.kp, dp.ki], [1.0, 0.0]) * control.tf([1.0], [dp.inductance,
                                                                     dp.resistance])


@functools.lru_cache(maxsize=None)
def _cpea_impedance(config):
    P = penzlin.PENZLIN_2019_CPEA
    d = cpea.build_cpea(config, "open_loop", load="none", open_loop_form="continuous",
                        external_torque=True, params=P)
    Y = linearize(d, "external_torque", "angle",
                  at={"inputs": {"current_command": 0.0, "external_torque": 0.0},
                      "state": {"geared_drive": [P.spring.fixed_equilibrium, 0.0]}})
    return _invert_siso(Y)


def _cpea_position_loop(config):
    return loop_transfer_functions(config, params=penzlin.PENZLIN_2019_CPEA)["position_closed"]


_CPEA_TASK_RUNS: dict = {}


def _cpea_task(reference, t_final):
    P = penzlin.PENZLIN_2019_CPEA
    k = P.gear.ratio * P.drive.torque_constant
    # the three configurations run the same locked-output task: simulate it once per reference
    key = (float(t_final), np.round([reference(t) for t in np.arange(0.0, t_final, 1e-3)],
                                    12).tobytes())
    if key in _CPEA_TASK_RUNS:
        return _CPEA_TASK_RUNS[key]
    d = cpea.build_cpea_locked(P)
    res = simulate(d, t_final, inputs={"current_command": lambda t: reference(t) / k},
                   log=["joint_torque", "electrical_power", "copper_loss_power", "stored_energy"],
                   log_period=1e-3, max_step=1e-4)
    out = dict(time=res.time, force=res["joint_torque"], power=res["electrical_power"],
               power_kind="electrical v i", loss_power=res["copper_loss_power"],
               stored_energy=res["stored_energy"])
    _CPEA_TASK_RUNS[key] = out
    return out


def _cpea_subjects():
    P = penzlin.PENZLIN_2019_CPEA
    src = '"Design and Analysis of a Clutched Parallel Elastic Actuator", Actuators 2019'
    peak = P.drive.current_limit * P.drive.torque_constant * P.gear.ratio
    f0 = float(cpea.efficiency(P.gear, 0.0, 0.0))
    rho = P.gear.ratio ** 2 * P.gear.rotor_inertia
    for config, label in (("engaged", "CPEA, clutch engaged (30 N m/rad)"),
                          ("free", "CPEA, clutch free"), ("rigid", "CPEA, spring removed")):
        register_subject(Subject(
            key=f"cpea_{config}", label=label, source=src, domain="rotary",
            force_loop=None, current_loop=_cpea_force_loop, current_loop_gain=_cpea_loop_gain,
            why_not={"torque_loop": (
                "no loop", "no torque loop: no joint torque sensor; its torque mode is the "
                "drive's current loop, open loop through the harmonic drive (the current-loop "
                "column)")},
            impedance=functools.partial(_cpea_impedance, config), zero_force_band=(5.0, 20.0),
            position_loop=functools.partial(_cpea_position_loop, config),
            peak_force=peak, task=_cpea_task, task_amplitude=TASK["fraction"] * peak,
            task_basis="half of I_max C_tau r_g (8 A, the drive's limit)",
            notes=("torque mode: the drive's current loop, no joint torque sensor, output locked "
                   "(the clutch and spring carry a constant there: the three configurations "
                   "share the force loop and the task); impedance of the actuator alone with "
                   "zero current command at the spring's 0.35 rad. The harmonic drive's "
                   "efficiency switches with the direction of power flow; at rest the model "
                   f"takes the forward branch, so the apparent inertia is about J_g + r^2 J_m "
                   f"f0 (f0 = {f0:.3f}; plus 1 % from the current loop's integral acting on the "
                   f"back-EMF); a wearer back-driving the rotor feels J_g + r^2 J_m / f0 "
                   f"= {P.gear.gearbox_inertia + rho / f0:.3g} kg m^2 while accelerating it")))


def _arm_subjects():
    src = ('"Actuators for Improving Robotic Arm Safety While Maintaining Performance: A '
           'Comparison Study"')
    no_torque = ("no loop", "no torque loop: a position-controlled joint (1 kHz model-based "
                 "controller, no torque reference, no joint torque sensor)")
    no_zero_force = ("no loop", "no zero-torque mode: the controller always holds a position "
                     "(the holding-position impedance columns)")
    for name, label in (("cea", "CEA, UR5 joint 1 (arm safety)"), ("sea", "SEA, 20 kN m/rad "
                        "(arm safety)"), ("pa", "Pneumatic (arm safety)"),
                        ("hpea", "Hybrid pneumatic-electric (arm safety)")):
        register_subject(Subject(
            key=f"arm_{name}", label=label, source=src, domain="rotary", force_loop=None,
            arm_actuator=name,
            why_not={"torque_loop": no_torque, "current_loop": ("no loop", "no current loop "
                     "of its own in the model (the controller commands motor torque or valve "
                     "voltage)"), "zero_force": no_zero_force},
            task_skip=("position-controlled arm joint (model-based controller, no torque mode): "
                       "its tracking metric is the arm-safety quintic (tracking_rmse_mrad)"),
            notes=("1 kHz sampled model-based controller: frequency metrics simulated (stepped "
                   "sines, analysis.excitation) at the amplitudes of "
                   "analysis.benchmark.arm.ARM_EXCITATION")))


#: The registrations of :func:`builtin_subjects`, in the benchmark's row order.
_BUILTIN = (_esea_subjects, _sel_subjects, _prehydra_subject, _cpea_subjects, _arm_subjects)


_REGISTERED: set = set()


def builtin_subjects() -> dict:
    """Register the library's actuators in :data:`~analysis.benchmark.registry.SUBJECTS` (the
    first call; later calls find them there) and return that registry."""
    for make in _BUILTIN:
        if make not in _REGISTERED:
            make()
            _REGISTERED.add(make)
    return SUBJECTS
