"""The PREHydrA case: "Design, Control and Evaluation of the Electro-Hydrostatic Actuator, PREHydrA,
for Gait Restoration Exoskeleton Technology" -- every number the paper states or we assume for it,
and the set-ups the report, the benchmark and the notebook build.

* component presets (Table II, Secs. III-V): :data:`PREHYDRA_SERVO_DRIVE`,
  :data:`PREHYDRA_HYDROSTATIC` (the Clippard H9C-6D bore and stroke, :data:`CLIPPARD_H9C_6D_AREA`,
  :data:`CLIPPARD_H9C_6D_STROKE`), :data:`PREHYDRA_SEAL_FRICTION`, :data:`PREHYDRA_RETURN_ELEMENT`,
  :data:`PREHYDRA_SERIES_SPRING`, :data:`PREHYDRA_KNEE`, :data:`PREHYDRA_PENDULUM`, the gains
  :data:`PREHYDRA_FORCE_GAINS`, :data:`PREHYDRA_MOTION_GAINS`, the angles
  :data:`PREHYDRA_INITIAL_ANGLE`, :data:`PREHYDRA_FINAL_ANGLE`, :data:`KNEE_OFFSET`,
  :data:`PREHYDRA_DESIGN_ANGLE`;
* the whole set-up :data:`PREHYDRA` (and :data:`PREHYDRA_LINEAR` for linear analysis) of
  :func:`diagrams.prehydra.build_prehydra`, with :data:`ASSUMPTIONS` (every value the paper leaves
  out, with its reason);
* the stated numbers the report compares with (:data:`STATED`, by claim id, and the stated values
  that are no claim of their own), the protocol choices the paper leaves open
  (:data:`PROTOCOL`), the unstated values the joint readings vary (:data:`UNSTATED`);
* the set-ups: :func:`variant` (the set-up with other unstated values), :func:`plant_setup`,
  :func:`closed_force_setup`, :func:`motion_setup`, :func:`tracking_setup` (each the arguments
  of :func:`analysis.linearization.linearize` or :func:`simulation.simulator.simulate`). The cache of their
  computations that the report, the benchmark and the notebook share is
  :class:`analysis.workspaces.prehydra.Workspace` (computing needs :mod:`analysis`, a layer
  above the cases).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from diagrams.prehydra import (PREHydrAParams, build_prehydra, equilibrium_state, rest_angle,
                               state_vector)
from drake_actuators.control.lead_lag import (ForceControllerGains, MotionControllerGains,
                                              skewed_sine)
from drake_actuators.electrical.servo_drive import ServoDriveParams
from drake_actuators.hydraulic.hydrostatic import HydrostaticParams, SealFrictionParams
from drake_actuators.mechanical.linkage import KneeGeometryParams, moment_arm
from drake_actuators.mechanical.pendulum import PendulumParams
from drake_actuators.mechanical.return_spring import ReturnElementParams
from drake_actuators.mechanical.series_spring import LinearEndStopParams, SeriesSpringParams

PAPER = "prehydra"

# ------------------------------------------------------------------------ angles and geometry
#: 20 deg offset between pendulum and knee angle (Sec. IV-A) [rad].
KNEE_OFFSET = 20.0 * np.pi / 180.0
#: Pendulum rest angle on the retracted actuator, -0.7565 rad (-43.8 deg), Sec. VI-A.
PREHYDRA_INITIAL_ANGLE = -0.7565
#: Final angle of the motion experiments, 0.175 rad (10 deg), Sec. VI-B.
PREHYDRA_FINAL_ANGLE = 0.175
#: [rad] Sec. IV-B: the angle at which the force loop is linearized and designed (-16 deg).
PREHYDRA_DESIGN_ANGLE = -16 * np.pi / 180
#: Sec. V: "a pendulum with inertia (0.48 kg m^2) about the rotation axis ..., a mass of 4 kg and a
#: length of 0.4 m" (g = 9.81, Sec. IV-C).
PREHYDRA_PENDULUM = PendulumParams(mass=4.0, length=0.4, g=9.81, inertia=0.48)
#: Assumed configuration: d = 60 mm, h = 250 mm (rounded from
#: :func:`drake_actuators.mechanical.linkage.geometry_from_range` (0.060, 0.185, 65 deg) =
#: (0.2497, 0.060)): the 60-185 mm knee moment-arm range of Sec. II; zero extension at the rest
#: angle.
PREHYDRA_KNEE = KneeGeometryParams(h_knee=0.250, d_knee=0.060, offset=KNEE_OFFSET,
                                   reference_angle=PREHYDRA_INITIAL_ANGLE)


def prehydra_design_arm() -> float:
    """r(theta) [m] of the knee at :data:`PREHYDRA_DESIGN_ANGLE`."""
    return float(moment_arm(PREHYDRA_KNEE, PREHYDRA_DESIGN_ANGLE))


# ------------------------------------------------------------------------ component presets
#: Table II items 2, 5, 7, 9 (AKM22C 0.84 N m motor, 80:40 belt, 5 mm lead). Assumed (the paper
#: gives none of these): AKM22C-class rotor inertia 0.16 kg cm^2 and peak torque 2.7 N m (about
#: 3.2x continuous, the class datasheet), 8000 rpm speed limit; drivetrain 5.6e-5 kg m^2 at the motor
#: (80T MXL aluminium pulley ~1.5e-5, 40T pulley ~1e-6 x 4, 14 mm x 325 mm steel screw 9.6e-6 x 4
#: since it turns at twice the motor speed); 0.3 kg nut, rod and piston; a 100 Hz velocity loop
#: (a typical tuned servo-drive velocity bandwidth, 3x above the 30 Hz force loop of Sec. IV-B).
PREHYDRA_SERVO_DRIVE = ServoDriveParams(
    rotor_inertia=1.6e-5, drivetrain_inertia=5.6e-5, peak_torque=2.7,
    max_speed=8000.0 * 2.0 * np.pi / 60.0, belt_ratio=80.0 / 40.0, lead=0.005,
    piston_mass=0.3, velocity_bandwidth=100.0)

#: Assumed from the Clippard part code (Table II: H9C-6D, 9/16 in bore, 6 in stroke):
#: pi (14.29 mm / 2)^2 [m^2].
CLIPPARD_H9C_6D_AREA = np.pi * (9.0 / 16.0 * 0.0254 / 2.0) ** 2
#: 6 in [m] (the catalogue stroke of the H9C-6D).
CLIPPARD_H9C_6D_STROKE = 6.0 * 0.0254

#: Table II items 11-15 with assumed values the paper does not give: the H9C-6D bore and stroke
#: from the part code; 2 cm^3 dead volume per cylinder and fittings; a 4 mm bore hose; a 50 % glycol
#: coolant (rho 1070 kg/m^3, mu 4 mPa s at 20 C, beta_f 2.5 GPa); an effective hose-wall modulus
#: 0.5 GPa (about 2 % volume growth per 100 bar, a thermoplastic hose); a 2.3 kPa vapour floor;
#: the rigid-column limit (``fluid_inertia=False``: the hose's first fluid mode, near 177 Hz with
#: this bore, is left out; see ``ASSUMPTIONS['hose_fluid_inertia']``).
PREHYDRA_HYDROSTATIC = HydrostaticParams(
    area_a=CLIPPARD_H9C_6D_AREA, area_b=CLIPPARD_H9C_6D_AREA, stroke=CLIPPARD_H9C_6D_STROKE,
    dead_volume_a=2.0e-6, dead_volume_b=2.0e-6, hose_length=0.5, hose_diameter=4.0e-3,
    fluid_bulk_modulus=2.5e9, hose_bulk_modulus=0.5e9, fluid_density=1070.0,
    fluid_viscosity=4.0e-3, minimum_pressure=2.3e3, fluid_inertia=False)

#: Assumed per cylinder (the paper refers to its earlier characterisation without numbers): 10 N
#: Coulomb (O-ring seals of a 14 mm brass cylinder) and 50 N s/m viscous; a 10 mm/s tanh width
#: (the regularisation keeps the 0.25 kg output piston integrable at a 0.1 ms step).
PREHYDRA_SEAL_FRICTION = SealFrictionParams(coulomb_force=10.0, viscous_coefficient=50.0,
                                            velocity_width=0.01)

#: Table I, knee swing minimum actuator force, -337 N: the return force the element must supply [N].
KNEE_SWING_RETURN_FORCE_REQUIREMENT = 337.0
#: Sec. III-A and Table II: k_1 = 1 kN/m (the 0.5 kN/m T32890 cut in half), k_2 = 7.76 kN/m engaged
#: beyond 110 mm. Assumed: pretension 80 N, enough to retract against the pendulum's 57.2 N weight on
#: the actuator at -43.8 deg (Sec. VI-A) plus the break-away friction of both cylinders (2 x 10 N).
PREHYDRA_RETURN_ELEMENT = ReturnElementParams(full_stroke_stiffness=1.0e3, pretension=80.0,
                                              end_stroke_stiffness=7.76e3, engagement=0.110)

#: Sec. III-B: 58 kN/m, +-8 mm (464 N). Assumed: stops 100x stiffer (5.8 MN/m, a steel housing
#: shoulder), 200 N s/m stop damping, no spring damping.
PREHYDRA_SERIES_SPRING = SeriesSpringParams(stiffness=58.0e3, stroke=0.008, stop_stiffness=5.8e6,
                                            stop_damping=200.0)

#: Sec. IV-B: k_F = 1.77e-2 m/Ns, p_i = 1.89 rad/s (0.3 Hz), z_i = z_d = 100.5 rad/s (16 Hz),
#: p_d = 1005 rad/s (160 Hz).
PREHYDRA_FORCE_GAINS = ForceControllerGains(gain=1.77e-2, integrator_pole=1.89,
                                            integrator_zero=100.5, derivative_zero=100.5,
                                            derivative_pole=1005.0)
#: Sec. IV-C: k_theta = 1.35e4 N/rad, z_d = 10 rad/s, p_d = 100.5 rad/s, p_f = 63 rad/s (P_f = p_f,
#: unit DC gain of the filter: ``ASSUMPTIONS['filter_gain']``).
PREHYDRA_MOTION_GAINS = MotionControllerGains(gain=1.35e4, derivative_zero=10.0,
                                              derivative_pole=100.5, filter_pole=63.0)

#: Sec. II: the knee moment arm ranges over 60-185 mm (average 110 mm).
MOMENT_ARM_RANGE = (0.060, 0.185)

#: Everything the paper does not give, with the reason for the value (one place).
ASSUMPTIONS = {
    "velocity_loop": dict(value="PI, zero at w_c/4, 100 Hz crossover", reason=(
        "the S20260 drive's internal velocity loop (Sec. IV) is not described; a PI loop with a "
        "100 Hz crossover is a typical tuned servo-drive velocity bandwidth and 3x the 30 Hz force "
        "loop, as the paper's cascade rule of thumb asks")),
    "motor": dict(value="J 0.16 kg cm^2, 2.7 N m peak, 8000 rpm", reason=(
        "AKM22C class datasheet values (Table II gives 0.84 N m continuous, 290 W)")),
    "drivetrain_inertia_kg_m2": dict(value=PREHYDRA_SERVO_DRIVE.drivetrain_inertia, reason=(
        "80T and 40T MXL pulleys and a 14 mm x 325 mm steel screw turning at twice the motor speed, "
        "reflected to the motor; with the rotor: 28.7 kg at the input piston")),
    "cylinder_bore_stroke": dict(value="9/16 in bore (1.60 cm^2), 6 in stroke", reason=(
        "read from the Clippard H9C-6D part code (Table II); 1100 N needs 69 bar")),
    "hose_bore_m": dict(value=PREHYDRA_HYDROSTATIC.hose_diameter, reason=(
        "Parker 550H, 0.5 m (Table II); bore not given, 4 mm assumed: fluid inertia 1.1 kg at the "
        "piston")),
    "bulk_moduli_pa": dict(value=(PREHYDRA_HYDROSTATIC.fluid_bulk_modulus,
                                  PREHYDRA_HYDROSTATIC.hose_bulk_modulus), reason=(
        "50 % glycol coolant 2.5 GPa; thermoplastic hose wall 0.5 GPa effective (about 2 % volume "
        "growth per 100 bar); column stiffness about 1e6 N/m, 17x the series spring")),
    "hose_fluid_inertia": dict(value=False, reason=(
        "the 0.5 m x 4 mm hose's fluid reflects 1.1 kg to the pistons; lumped with laminar "
        "friction only it forms a 177 Hz line mode with damping ratio 0.03, which the paper's C_F "
        "(160 Hz derivative pole) destabilises in our model. The real line is damped by unsteady "
        "friction, port losses and seal stick-slip that a one-mode laminar model lacks, and the "
        "paper's 30 Hz loop does not see it: the rigid-column limit (one volume) is used; "
        "HydrostaticParams(fluid_inertia=True) keeps the mode")),
    "dead_volume_m3": dict(value=PREHYDRA_HYDROSTATIC.dead_volume_a, reason=(
        "2 cm^3 per cylinder with its fittings and bleed screw")),
    "vapour_pressure_pa": dict(value=PREHYDRA_HYDROSTATIC.minimum_pressure, reason=(
        "water-glycol at 20 C; the paper's 'pressure drop to almost below 0 bar' (absolute)")),
    "seal_friction": dict(value="10 N Coulomb + 50 N s/m per cylinder", reason=(
        "characterised in the authors' earlier work without published numbers; the Coulomb part is "
        "left out of linear analysis (PREHYDRA_LINEAR)")),
    "output_piston_mass_kg": dict(value=0.25, reason=(
        "brass piston and rod of the output cylinder plus the series element's input shaft")),
    "return_pretension_n": dict(value=PREHYDRA_RETURN_ELEMENT.pretension, reason=(
        "retracts against the pendulum's 57.2 N (Sec. VI-A) plus 2 x 10 N seal break-away")),
    "series_spring_stops": dict(value="5.8 MN/m, 200 N s/m", reason=(
        "steel housing shoulders, 100x the spring")),
    "cylinder_end_stops": dict(value="0 and 152.4 mm, 1e7 N/m, 2000 N s/m", reason=(
        "the output cylinder's travel ends: at 0 the return element holds the pendulum at rest")),
    "knee_geometry_m": dict(value=(PREHYDRA_KNEE.h_knee, PREHYDRA_KNEE.d_knee), reason=(
        "h, d not printed; r(theta_knee = 0) = d = 60 mm and r(65 deg) = 185 mm give Sec. II's range "
        "(and -59.1 N of pendulum weight at -43.8 deg against the measured -57.2 N)")),
    "sample_period_s": dict(value=1e-3, reason=(
        "the Simulink Real-Time rate is not given; 1 kHz (ZOH lag 5.4 deg at 30 Hz)")),
    "controller_discretization": dict(value="tustin", reason="C_F, C_theta given in s"),
    "filter_gain": dict(value="P_f = p_f", reason="unit DC gain of the 10 Hz filter of C_theta"),
    "pendulum_gravity": dict(value=True, reason=(
        "Sec. IV-A says gravity is neglected in the transfer functions, but the anti-resonance "
        "'caused by the pendulum eigenfrequency' independent of the moment arm (Fig. 8) needs the "
        "gravity stiffness m g l cos(theta); the linearization keeps it (gravity=False drops it)")),
}



#: The set-up of Sec. V with the values of :data:`ASSUMPTIONS`.
PREHYDRA = PREHydrAParams(
    drive=PREHYDRA_SERVO_DRIVE, hydraulics=PREHYDRA_HYDROSTATIC,
    seal_friction=PREHYDRA_SEAL_FRICTION,
    output_piston_mass=ASSUMPTIONS["output_piston_mass_kg"]["value"],
    return_element=PREHYDRA_RETURN_ELEMENT, series_spring=PREHYDRA_SERIES_SPRING,
    end_stops=LinearEndStopParams(lower=0.0, upper=PREHYDRA_HYDROSTATIC.stroke, stiffness=1e7,
                                  damping=2000.0),
    knee=PREHYDRA_KNEE, pendulum=PREHYDRA_PENDULUM, force_gains=PREHYDRA_FORCE_GAINS,
    motion_gains=PREHYDRA_MOTION_GAINS, sample_period=ASSUMPTIONS["sample_period_s"]["value"],
    gravity=ASSUMPTIONS["pendulum_gravity"]["value"])
#: The same for linear analysis: Coulomb seal friction removed (its regularised slope at v = 0
#: would act as a 1e4 N s/m damper), viscous seal friction kept.
PREHYDRA_LINEAR = PREHYDRA.replace(seal_friction=dataclasses.replace(PREHYDRA_SEAL_FRICTION,
                                                                     coulomb_force=0.0))

# ------------------------------------------------------------------------ stated numbers
#: The published values the report's rows compare with, by claim id (one definition each).
STATED = {
    "prehydra_weight_on_actuator": -57.2,        # N, Sec. VI-A (pendulum at -43.8 deg)
    "prehydra_rotational_stiffness": 700.0,      # N m/rad, Sec. III-B (at 110 mm)
    "prehydra_fig3_return_force": KNEE_SWING_RETURN_FORCE_REQUIREMENT,   # N, Table I / Fig. 3
    "prehydra_fig8_antiresonance": 0.8,          # Hz, Fig. 8, Sec. IV-A
    "prehydra_fig8_antiresonance_spread": 0.10,  # -, Fig. 8 ('not much' influenced)
    "prehydra_fig8_resonance_60mm": 3.0,         # Hz, Sec. V: 'between 3 and 10 Hz'
    "prehydra_fig8_resonance_185mm": 10.0,       # Hz
    "prehydra_fig10_fixed_load_band": 10.0,      # Hz, Fig. 10 ('up to about 10 Hz')
    "prehydra_force_crossover": 30.0,            # Hz, Sec. IV-B
    "prehydra_force_phase_margin": 50.0,         # deg, Sec. IV-B
    "prehydra_motion_crossover": 5.0,            # Hz, Sec. IV-C
    "prehydra_motion_phase_margin": 30.0,        # deg, Sec. IV-C
    "prehydra_fig14_mae_5p5hz": 61.0,            # N, Fig. 14, Sec. VI-A
    "prehydra_fig14_mae_grows_with_frequency": 1.0,          # -, Fig. 14 (grows)
    "prehydra_fig15_simulated_inside_model_band": 1.0,       # -, Fig. 15
    "prehydra_fig16_step_for_0892": 0.29,        # s, Sec. VI-B
    "prehydra_fig16_overshoot_0p35s": 5.0,       # deg, Sec. VII 'a few degrees'
    "prehydra_fig16_min_pressure_0p35s": 0.5,    # bar, Sec. VI-B 'almost below 0 bar'
}
#: Sec. VI-B: the peak reference velocities [rad/s] and actuator velocities [m/s] by step time [s].
STATED_REFERENCE_VELOCITIES = {3.0: 0.63, 2.0: 0.94, 1.0: 1.88, 0.5: 3.75, 0.35: 5.36}
STATED_ACTUATOR_VELOCITIES = {3.0: 0.087, 2.0: 0.13, 1.0: 0.26, 0.5: 0.52, 0.35: 0.74}
STATED.update({f"prehydra_fig16_ref_velocity_{ts:g}s": v
               for ts, v in STATED_REFERENCE_VELOCITIES.items()})
STATED.update({f"prehydra_fig16_actuator_velocity_{ts:g}s": v
               for ts, v in STATED_ACTUATOR_VELOCITIES.items()})

#: Stated numbers the rows compare with that are not claims of their own.
KNEE_STROKE = 0.142                  # m, Table I: the knee stroke the return element spans
REQUIRED_ACTUATOR_VELOCITY = 0.892   # m/s, Sec. VI-B: the actuator speed the gait needs
#: Sec. VI-B / abstract: the 0.35 s experiment's measured "full swing (70 deg)" (with its
#: measured 0.8 m/s).
PAPER_FULL_SWING_DEG = 70.0
MEASURED_ACTUATOR_VELOCITY = 0.8
#: The cascade rule of thumb the documented velocity loop follows (ASSUMPTIONS['velocity_loop']):
#: the drive's velocity loop at least this many times the force loop's crossover.
CASCADE_FACTOR = 3.0
#: Constant force references of the 0 Hz experiments (Fig. 14) [N].
CONSTANT_FORCES = (-50.0, -40.0, -25.0, 0.0)

# ------------------------------------------------------------------------ protocols
#: Protocol choices the paper leaves open (fixed before computing; not tuned).
PROTOCOL = dict(
    design_angle=PREHYDRA_DESIGN_ANGLE,      # Sec. IV-B: linearization angle (shared)
    moment_arms=(0.060, 0.085, 0.110, 0.135, 0.160, 0.185),   # Sec. II range, m
    crossover_search_hz=(5.0, 200.0),        # the force loop's design crossover (above the
                                             # 0.9 Hz notch, below the piston mode)
    motion_crossover_search_hz=(1.0, 30.0),
    step_times=tuple(STATED_REFERENCE_VELOCITIES),   # Sec. VI-B: 3, 2, 1, 0.5, 0.35 s
    fast_step_times=(0.5, 0.35),             # figures with DRAKE_ACTUATORS_FAST
    theta_0_paper=-0.765, theta_f=PREHYDRA_FINAL_ANGLE,     # Sec. VI-B (the reference formula)
    motion_pre=0.1, motion_post=0.5,         # s of rest before / after the step
    # Fig. 14: the excitation is manual; we impose a sinusoid of this peak-to-peak range about
    # theta = 0 (the paper keeps it "as close to the pendulum zero angle as possible")
    excitation_range=0.2,                    # rad peak-to-peak
    excitation_frequencies=(1.0, 3.0, 5.5),  # Hz
    excitation_periods=3,                    # periods simulated; MAE over the last 2
    integrator="runge_kutta2", step=1e-4,    # fixed step (the column/stop modes are stiff)
)
#: Sec. II's average moment arm (110 mm), one of PROTOCOL's constant arms.
AVERAGE_ARM = PROTOCOL["moment_arms"][2]
#: The fastest step of Sec. VI-B (Fig. 16), whose overshoot and pressure dip the paper states.
FASTEST_STEP = PROTOCOL["step_times"][-1]
#: A return-element pretension tried for the pressure dip [N] (against the assumed 80 N).
PRETENSION_TRIED = 70.0

# ------------------------------------------------------------------------ unstated values
#: The unstated values the joint readings vary, each with its documented value (the
#: :data:`ASSUMPTIONS` entry it comes from), unit, print scale and physical bounds
#: (the pretension's lower bound is the published pendulum weight: :func:`unstated_bounds`).
UNSTATED = dict(
    fluid_bulk_modulus=dict(
        assumption="bulk_moduli_pa", unit="GPa", scale=1e-9, symbol="beta_f",
        documented=PREHYDRA.hydraulics.fluid_bulk_modulus, bounds=(0.1e9, 3.0e9), reason=(
            "effective modulus of the coolant: 3.0 GPa is a 50 % glycol without air, 0.1 GPa one "
            "with a few per cent of entrained air at a few bar (a hand-bled closed circuit)")),
    velocity_bandwidth=dict(
        assumption="velocity_loop", unit="Hz", scale=1.0, symbol="f_v",
        documented=PREHYDRA.drive.velocity_bandwidth, bounds=(20.0, 120.0), reason=(
            "crossover of the drive's velocity loop: from a loose 20 Hz tuning to 120 Hz; "
            "above it our C_F loop's gain stays near 1 up to the piston mode (no crossover "
            "in the search band)")),
    return_pretension=dict(
        assumption="return_pretension_n", unit="N", scale=1.0, symbol="F_0",
        documented=PREHYDRA.return_element.pretension, bounds=None, reason=(
            "the element must hold the pendulum at rest on the retracted cylinder: not below the "
            "published pendulum weight on the actuator (Sec. VI-A); at most 1.5x the documented "
            "value")),
)
#: Values only the nonlinear runs see: a constant force does not enter the linearization.
NONLINEAR_ONLY = ("return_pretension",)


def unstated_bounds(name: str) -> tuple:
    """Physical bounds of the unstated value ``name`` of :data:`UNSTATED`."""
    u = UNSTATED[name]
    if u["bounds"] is not None:
        return u["bounds"]
    return (abs(STATED["prehydra_weight_on_actuator"]), 1.5 * u["documented"])


def variant(P: PREHydrAParams, values) -> PREHydrAParams:
    """``P`` with the unstated values of ``values`` (``((name, value), ...)`` with names of
    :data:`UNSTATED`; None or empty: ``P`` itself)."""
    for name, v in (values or ()):
        if name == "fluid_bulk_modulus":
            P = P.replace(hydraulics=dataclasses.replace(P.hydraulics, fluid_bulk_modulus=float(v)))
        elif name == "velocity_bandwidth":
            P = P.replace(drive=dataclasses.replace(P.drive, velocity_bandwidth=float(v)))
        elif name == "return_pretension":
            P = P.replace(return_element=dataclasses.replace(P.return_element,
                                                             pretension=float(v)))
        else:
            raise ValueError(f"variant(): unknown unstated value {name!r}: must be one of "
                             f"{sorted(UNSTATED)}")
    return P


def constant_force_angles(forces=CONSTANT_FORCES) -> dict:
    """Equilibrium pendulum angles [rad] of the constant-force experiments (Fig. 14, 0 Hz):
    ``m g l sin(theta) = F r(theta)``."""
    import scipy.optimize
    p = PREHYDRA_PENDULUM
    return {F: float(scipy.optimize.brentq(
        lambda q: p.gravity_gain * np.sin(q) - F * moment_arm(PREHYDRA_KNEE, q), -0.75, 0.5))
        for F in forces}


# ------------------------------------------------------------------------ set-ups
def plant_setup(r0: float, load: str = "pendulum", values=None) -> dict:
    """u_v -> F_out at the design angle with a constant arm ``r0`` [m] (Fig. 8 / Fig. 10; ``load``
    "pendulum" or "fixed"), on :data:`PREHYDRA_LINEAR` with ``values`` (:func:`variant`): the
    arguments of :func:`analysis.linearization.linearize` (``diagram``, ``input``, ``output``, ``at``)."""
    P = variant(PREHYDRA_LINEAR, values)
    th = PROTOCOL["design_angle"]
    d = build_prehydra(P, controller="open_loop", load=load, moment_arm=r0, fixed_angle=th)
    f_hold = P.pendulum.gravity_gain * np.sin(th) / r0
    eq = equilibrium_state(P, th, load=load, moment_arm=r0,
                           force_offset=f_hold if load == "fixed" else 0.0)
    return dict(diagram=d, input="velocity_command", output="force",
                at={"state": state_vector(d, eq)})


def closed_force_setup(r0: float, output: str = "pendulum_angle", load: str = "pendulum",
                       values=None) -> dict:
    """The force loop closed at the design angle, constant arm ``r0``: F_ref -> ``output`` (load
    "pendulum", Fig. 9) or the imposed pendulum velocity -> ``output`` (load "imposed", Fig. 15);
    the arguments of :func:`analysis.linearization.linearize`."""
    P = variant(PREHYDRA_LINEAR, values)
    th = PROTOCOL["design_angle"]
    d = build_prehydra(P, controller="force", load=load, moment_arm=r0)
    eq = equilibrium_state(P, th, load=load, moment_arm=r0)
    inp = "force_reference" if load == "pendulum" else "pendulum_angular_velocity"
    return dict(diagram=d, input=inp, output=output,
                at={"state": state_vector(d, eq), "inputs": {"force_reference": eq["force"]}})


def motion_setup(t_step: float, values=None) -> dict:
    """The motion-controlled step of ``t_step`` [s] from rest on the retracted cylinder to
    theta_f (Sec. VI-B, Fig. 16) on :data:`PREHYDRA` with ``values`` (:func:`variant`): the
    arguments of :func:`simulation.simulator.simulate` and ``q_rest``, the rest angle [rad]."""
    P = variant(PREHYDRA, values)
    d = build_prehydra(P, controller="motion", form="sampled")
    q_rest = rest_angle(P)
    eq = equilibrium_state(P, q_rest)
    pre, post = PROTOCOL["motion_pre"], PROTOCOL["motion_post"]
    ref = lambda t: np.array([skewed_sine(t - pre, t_step, theta_0=q_rest,
                                          theta_f=PROTOCOL["theta_f"])])
    run = dict(diagram=d, t_final=pre + t_step + post, inputs={"angle_reference": ref},
               initial_state={k: eq[k] for k in ("drive", "hydraulics", "output_piston",
                                                 "pendulum")},
               log=["pendulum_angle", "force", "output_pressure", "output_velocity",
                    "input_velocity", "cavity_volume", "cavitation_time", "force_reference"],
               integrator=PROTOCOL["integrator"], max_step=PROTOCOL["step"],
               log_period=1e-3, compiled=True)
    return dict(run=run, q_rest=q_rest)


def tracking_setup(f_hz: float, range_pp: float | None = None, force_ref: float = 0.0,
                   values=None) -> dict:
    """Force tracking of ``force_ref`` [N] while the pendulum is moved by an imposed sinusoid of
    ``range_pp`` [rad] peak-to-peak (None: :data:`PROTOCOL`'s) about 0 at ``f_hz`` (Fig. 14): the
    arguments of :func:`simulation.simulator.simulate`."""
    P = variant(PREHYDRA, values)
    a = 0.5 * (PROTOCOL["excitation_range"] if range_pp is None else range_pp)
    d = build_prehydra(P, controller="force", form="sampled", load="imposed", initial_angle=0.0)
    eq = equilibrium_state(P, 0.0, load="imposed", force_offset=force_ref)
    w = 2 * np.pi * f_hz
    T = PROTOCOL["excitation_periods"] / f_hz
    return dict(diagram=d, t_final=T,
                inputs={"force_reference": force_ref,
                        "pendulum_angular_velocity": lambda t: np.array([a * w * np.cos(w * t)])},
                initial_state={k: eq[k] for k in ("drive", "hydraulics", "output_piston",
                                                  "imposed_angle")},
                log=["force", "pendulum_angle", "moment_arm", "output_pressure"],
                integrator=PROTOCOL["integrator"], max_step=PROTOCOL["step"], log_period=2e-4,
                compiled=True)
