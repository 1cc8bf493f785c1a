"""The case of "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A
Comparison Study": every number the paper states or we assume for it, and its named set-ups.

The study: joint 1 of a UR5 with a 3 kg payload (Sec. 6.1 item 1) driven by a conventional
electric actuator (CEA), a series elastic actuator (SEA), a pneumatic actuator (PA) or a hybrid
pneumatic-electric actuator (HPEA), tracking the quintic trajectory of Sec. 6.1 and hitting a
human head (constrained or not) with or without a 1 cm foam covering. The diagram is
:func:`diagrams.arm_safety.build_arm_collision` (CEA/SEA plug-ins there, PA/HPEA in
:mod:`diagrams.arm_pneumatic`); the runner ``analysis.arm_collision.simulate_arm_collision``.

Stated values (Sec. 6.1/6.2), one definition each:

* :data:`JOINT1` -- item 1: L_1 = 0.85 m, I_1 = 4.75 kg m^2, m_payload = 3 kg, theta_1(0);
* :data:`JOINT1_MOTOR` -- item 2: R_g1 = 100, tau_C1 = 0.165 N m, C_v1 = 0.0040 N m s/rad,
  tau_max1 = 1.5 N m, K_s1 = 20 kN m/rad (J_1 and the stick band assumed);
* :data:`VALVE` -- item 3 (Enfield LS-V05s), the PA/HPEA of :data:`PA_PARAMS` / :data:`HPEA_PARAMS`;
* the controllers' tuning of item 4 (:data:`BANDWIDTH_HZ`, :data:`DAMPING_RATIO`,
  :data:`SAMPLE_PERIOD`) and the 25 % low friction estimates of Sec. 6.2
  (:data:`FRICTION_ESTIMATE_FACTOR`);
* :data:`HEAD`, :data:`COVERING` -- items 5-7; :data:`ENCODER`, :data:`PRESSURE_SENSOR` -- Sec. 6.2;
* :data:`VIA_TIMES`, :data:`VIA_ANGLES`, :data:`VIA_SPEEDS`, :data:`CONTACT_SPEED` -- the Sec. 6.1
  trajectory (:data:`TRAJECTORY`).

Assumed values: :data:`ASSUMPTIONS` (the joint, controllers, head placement and detection) and
:data:`PNEUMATIC_ASSUMPTIONS` (the PA/HPEA), each with its reason. All of it together:
:data:`ARM_SAFETY` (the :class:`~diagrams.arm_safety.ArmSafetyParams` of the paper).

Set-ups: :data:`RUN` (the integration of every collision run, shared with the benchmark and the
design studies), :data:`PROTOCOL` (the report's protocol choices: windows, sweep grids, DRDs),
:func:`fig15_run` (one Figs. 15-16 point: the keyword arguments of ``simulate_arm_collision``),
:func:`pneumatic_actuator` (the PA/HPEA with the readings of its unstated values),
:func:`reading_params` (the joint readings of the motor values), :func:`sensitivity_variants`
(each assumed value scaled).
"""

from __future__ import annotations

import dataclasses

from diagrams.arm_pneumatic import PneumaticArmActuator, PneumaticArmParams
from diagrams.arm_safety import ArmSafetyParams, reference_spec
from drake_actuators.human.head import CoveringParams, HeadParams
from drake_actuators.mechanical.arm_joint import ArmJointParams, GearedMotorParams
from drake_actuators.pneumatic.actuator import PneumaticActuatorParams
from drake_actuators.pneumatic.valve import (AIR_GAS_CONSTANT, ASSUMED_AIR_TEMPERATURE,
                                             ProportionalValveParams)
from drake_actuators.sensors.encoder import EncoderParams
from drake_actuators.sensors.pressure import PressureSensorParams

__all__ = ["ASSUMPTIONS", "PNEUMATIC_ASSUMPTIONS", "JOINT1", "JOINT1_MOTOR", "HEAD", "COVERING",
           "ENCODER", "VALVE", "PRESSURE_SENSOR", "VIA_TIMES", "VIA_ANGLES", "VIA_SPEEDS",
           "CONTACT_SPEED", "INITIAL_ANGLE", "BANDWIDTH_HZ", "DAMPING_RATIO", "SAMPLE_PERIOD",
           "FRICTION_ESTIMATE_FACTOR", "ASSUMED_DEAD_VOLUME", "ASSUMED_STROKE",
           "ASSUMED_STICK_VELOCITY", "PA_PARAMS", "HPEA_PARAMS", "ARM_SAFETY", "TRAJECTORY",
           "ACTUATORS", "RUN", "PROTOCOL", "PEAK_EE_SPEED", "DRD", "DRD_SHORT", "DRD_LONG",
           "PA_WTA5_FINE", "fig15_run", "pneumatic_actuator", "reading_params",
           "sensitivity_variants"]


# --------------------------------------------------------------------------- assumed values
#: Values the paper leaves out: value, unit, reason. (Referenced by the reproduction report.)
ASSUMPTIONS = {
    "motor_inertia": dict(value=1.0e-4, unit="kg m^2", reason=(
        "J_1 (CEA eq. 4, SEA eq. 9) is not given. 1e-4 kg m^2 is the rotor inertia of a "
        "~200-400 W servo motor of the size driving a UR5 base joint, and it keeps the Sec. 6.1 "
        "trajectory within tau_max1 = 1.5 N m for the CEA (peak need 1.41 N m incl. friction; "
        "J_1 = 1e-3 would need 2.09 N m). Conflict in the paper: with it, eq. (48) gives a "
        "negative K_tau_p1 = -0.0088 for the SEA (K_tau_p1 >= 0 needs J_1 >= K_s1/(R_g1^2 "
        "w_in^2) = 8.3e-4 kg m^2), see the sensitivity table.")),
    "velocity_cutoff_hz": dict(value=50.0, unit="Hz", reason=(
        "cutoff of the first-order low-pass after backward differencing (Secs. 5.1-5.2); not "
        "given. 50 Hz is ~17x the 3 Hz bandwidth (little phase lag at the loop's crossover) and "
        "attenuates the 0.079 rad/s velocity quantum of the 1 kHz difference of 80,000-count "
        "encoder readings.")),
    "contact_time": dict(value=2.05, unit="s", reason=(
        "the head is placed 'such that the collision happened after 2 s'; first contact on the "
        "reference trajectory at 2.05 s, 12.5 mm after the 2 s EE position.")),
    "plant_stick_velocity": dict(value=1e-3, unit="rad/s (motor)", reason=(
        "Karnopp stick band of eq. (5) for the continuous integrator (1e-5 rad/s at the joint).")),
    "controller_stick_velocity": dict(value=1e-3, unit="rad/s (motor)", reason=(
        "band in which eq. (31) treats the estimated motor velocity as zero.")),
    "sea_motor_encoder": dict(value="ideal", unit="-", reason=(
        "the SEA's torque tau_A1 (eq. 39) needs the spring deflection; the motor angle is taken "
        "as measured exactly (the paper quantizes only the joint encoder).")),
    "sea_friction_driving_torque": dict(value="tau_M1 - tau_A1/R_g1", unit="-", reason=(
        "eq. (5) names tau_M1; for the elastically loaded SEA motor the stuck test uses the net "
        "non-friction torque.")),
    "detection": dict(value="first 1 kHz sample touching the covering surface", unit="-",
                      reason=(
        "the paper gives only the delay DRD from first contact to reaction; contact is the "
        "covering's surface (Sec. 6.3.2, zero-stiffness case: proximity sensing).")),
}

#: Dead volume of each chamber group [m^3] (ports, cushions, tubing of both cylinders):
#: *assumed* 2e-5 m^3 (20 cm^3), about 6 % of the group's swept volume A_g * stroke.
ASSUMED_DEAD_VOLUME = 2e-5
#: Rack stroke [m]: the 75 mm stroke of the SMC CQ2A40TN-75DMZ cylinders named in Section 6.1
#: (the "-75" of the part number); theta = 0 is taken at the CG-1 end of the stroke, so the
#: stroke spans theta in [0, 0.075 / r_p] = [0, 2.38] rad, which contains the trajectory
#: (0.39 ... 1.8 rad). Beyond it the pistons rest on their end caps (the chamber volumes stay at
#: the dead volume, :class:`~drake_actuators.pneumatic.actuator.PneumaticRotaryActuator`'s "End of
#: stroke"): a withdraw reaction (WTA) drives the arm past theta = 0 about 0.6 s after the impact.
ASSUMED_STROKE = 0.075
#: Half-width of the seal-friction stick band on the rack [m/s]: *assumed* 1e-4 m/s
#: (3.2 mrad/s at the joint), small against the trajectory's 0.067 m/s rack speed at the
#: collision and large against one integration step's velocity change.
ASSUMED_STICK_VELOCITY = 1e-4

#: Sec. 6.1 item 3: the valve (Enfield LS-V05s): A_vgain = 2e-6 m^2/V, C1 = 0.0404, C2 = 0.156,
#: Cf = 0.539, u_valvemax = 10 V, P_s = 6 bar. *Assumed*: P_s = 6 bar is taken as the absolute
#: pressure used in eqs. (17)-(19) and (67)-(68) (6e5 Pa; read as gauge it would be 7.01e5 Pa
#: absolute); T = 293.15 K (the valve's generic default, ASSUMED_AIR_TEMPERATURE).
VALVE = ProportionalValveParams(area_gain=2e-6, sonic_coefficient=0.0404,
                                subsonic_coefficient=0.156, discharge_coefficient=0.539,
                                supply_pressure=6e5, max_voltage=10.0)
#: Sec. 6.2: the two chamber-group pressure sensors, 0.1 % uniform noise, a new sample every
#: 1 ms (the controllers' rate).
PRESSURE_SENSOR = PressureSensorParams(size=2, relative_noise=1e-3, sample_period=1e-3)


def _A(value, unit, reason):
    return dict(value=value, unit=unit, reason=reason)


#: Values the paper leaves out for the PA and HPEA (value, unit, reason), in the format of
#: :data:`ASSUMPTIONS`. The velocity filter's cutoff is the joint controllers' (50 Hz): it cuts
#: the 80,000 counts/rev quantization noise (+-0.079 rad/s per 1 ms difference) to about
#: 0.03 rad/s rms while adding 3.2 ms of lag, 9 deg of phase at the HPEA motor loop's
#: w_m = 49 rad/s.
PNEUMATIC_ASSUMPTIONS = {
    "temperature": _A(ASSUMED_AIR_TEMPERATURE, "K", "not given; 20 degC room/supply air, used "
                      "in the orifice flow (1/sqrt(T)) and the chamber law (R T)"),
    "supply_pressure_absolute": _A(VALVE.supply_pressure, "Pa", "Section 6.1 gives "
                                   "P_s = 6 bar; taken as the absolute pressure of eqs. 17-19 and "
                                   "67-68 (as gauge it would be 7.01e5 Pa abs, +20 % torque)"),
    "atmospheric_pressure": _A(VALVE.atmospheric_pressure, "Pa", "standard atmosphere"),
    "gas_constant": _A(AIR_GAS_CONSTANT, "J/(kg K)", "the paper's 'universal gas constant' R is "
                       "air's specific gas constant: its C1, C2 match R = 287 to 0.1 %"),
    "dead_volume": _A(ASSUMED_DEAD_VOLUME, "m^3", "V_01 (and V_02 - A_g stroke) not given; "
                      "ports, cushions and tubing of two 40 mm cylinders"),
    "stroke": _A(ASSUMED_STROKE, "m", "from the cylinder part number CQ2A40TN-75DMZ; theta = 0 at "
                 "the CG-1 end, so V_01 = dead volume, V_02 = dead volume + A_g stroke; beyond "
                 "the stroke each chamber keeps its dead volume (piston on its end cap; no "
                 "end-stop force on the shaft)"),
    "stick_velocity": _A(ASSUMED_STICK_VELOCITY, "m/s", "Karnopp band for the v = 0 cases of eq. "
                         "21 (a continuous integrator never lands on v = 0)"),
    "viscous_friction_on_rack": _A(355.0, "N s/m", "eq. 21 prints C_vf theta_dot; read as "
                                   "r_p C_vf (r_p theta_dot) (linear units of C_vf; otherwise the "
                                   "friction would be 10x the actuator's torque)"),
    "hpea_stuck_friction": _A(None, "", "the stuck case of eq. 21 balances tau_P1 + tau_M,HPEA "
                              "(eq. 21 names F_p, written for the PA)"),
    "velocity_cutoff": _A(ASSUMPTIONS["velocity_cutoff_hz"]["value"], "Hz", "first-order low "
                          "pass after the backward difference of the encoder angle; not given"),
    "pressure_rate_feedforward": _A(True, "", "eq. 64's first term read as dP_jd/dt (eq. 71), "
                                    "computed analytically like the SEA's eq. 41"),
    "mu_d": _A("current", "", "mu_dj of eq. 66 = eq. 17 at the sensed chamber pressure for the "
               "direction of the desired flow (exact valve inverse, as eq. 72 assumes), floored "
               "at 1e-3 of the choked value"),
    "noise_reading": _A(PRESSURE_SENSOR.relative_noise, "-", "0.1 % of the reading, "
                        "uniform in [-0.1 %, +0.1 %], a new sample every controller period"),
    "valve_regularisation": _A(VALVE.regularisation, "-", "signed root of eq. 17 at "
                               "equal pressures (about 200 Pa); flow exactly 0 there"),
    "anti_windup": _A(False, "", "no anti-windup on the pressure integrals (the paper states "
                      "none); integrals frozen only during TAO/WTA"),
}


# --------------------------------------------------------------------------- stated values
#: Sec. 6.1 trajectory: via-point times [s], joint angles [rad] and EE speeds [m/s] (at all but
#: the last via point, whose speed is :data:`CONTACT_SPEED`); zero accelerations there.
VIA_TIMES = (0.0, 0.5, 1.0, 1.5, 2.0)
VIA_ANGLES = (1.257, 0.785, 0.393, 0.785, 1.471)
VIA_SPEEDS = (0.0, -1.8, 0.0, 1.8)
#: The EE speed [m/s] after 2 s, when the arm meets the head.
CONTACT_SPEED = 0.25
#: theta_1(0) [rad]: the trajectory's start, at rest.
INITIAL_ANGLE = VIA_ANGLES[0]

#: Sec. 6.1 item 1: UR5 joint 1 with a 3 kg payload (L_1 = 0.85 m, I_1 = 4.75 kg m^2).
JOINT1 = ArmJointParams(link_inertia=4.75, payload_mass=3.0, length=0.85,
                        initial_angle=INITIAL_ANGLE)
#: Sec. 6.1 item 2: the CEA/SEA motor and transmission, with the assumed J_1 and stick band
#: (:data:`ASSUMPTIONS`).
JOINT1_MOTOR = GearedMotorParams(gear_ratio=100.0,
                                 motor_inertia=ASSUMPTIONS["motor_inertia"]["value"],
                                 coulomb=0.165, viscous=0.0040, torque_limit=1.5,
                                 stick_velocity=ASSUMPTIONS["plant_stick_velocity"]["value"],
                                 spring_stiffness=20e3)
#: Sec. 6.1 item 5: the head and neck (ISO/TS 15066 head: m_head = 4.4 kg, K_head = 150 kN/m,
#: K_neck = 5 kN/m, C_neck = 130 kN s/m as printed); the position is set by the diagram.
HEAD = HeadParams(stiffness=150e3, mass=4.4, neck_stiffness=5e3, neck_damping=130e3)
#: Sec. 6.1 items 6-7: the 1 cm, 15 kN/m covering of Figs. 13-14 (2.5 mm fully compressed).
COVERING = CoveringParams(stiffness=15e3, thickness=0.01, min_thickness=0.0025)
#: Sec. 6.2: Quantum Devices QR-12, 80,000 counts/rev.
ENCODER = EncoderParams(counts_per_revolution=80_000)
#: Sec. 6.1 item 4: the systematic tuning's bandwidth [Hz], damping ratio and sample period [s].
BANDWIDTH_HZ, DAMPING_RATIO, SAMPLE_PERIOD = 3.0, 0.7, 1e-3
#: Sec. 6.2: the controllers' friction estimates are 25 % low.
FRICTION_ESTIMATE_FACTOR = 0.75

_AG, _RP = 0.0044, 0.0315
#: The PA of Section 6.1 item 3: A_g = 0.0044 m^2 (two SMC CQ2A40TN-75DMZ cylinders),
#: r_p = 0.0315 m, F_c = 104 N, F_s = 144 N, C_vf = 355 N s/m, the LS-V05s valve
#: (:data:`VALVE`); no motor. Volumes: assumed, see :data:`PNEUMATIC_ASSUMPTIONS`.
PA_PARAMS = PneumaticArmParams(
    actuator=PneumaticActuatorParams(
        valve=VALVE, piston_area=_AG, pinion_radius=_RP,
        volume_1_at_zero=ASSUMED_DEAD_VOLUME,
        volume_2_at_zero=ASSUMED_DEAD_VOLUME + _AG * ASSUMED_STROKE,
        coulomb_friction=104.0, static_friction=144.0,
        viscous_friction=PNEUMATIC_ASSUMPTIONS["viscous_friction_on_rack"]["value"],  # on the rack
        stick_velocity=ASSUMED_STICK_VELOCITY, motor_torque_limit=0.0, stroke=ASSUMED_STROKE),
    sensor=PRESSURE_SENSOR,
    velocity_cutoff_hz=PNEUMATIC_ASSUMPTIONS["velocity_cutoff"]["value"],
    pressure_rate_feedforward=PNEUMATIC_ASSUMPTIONS["pressure_rate_feedforward"]["value"])
#: The HPEA: the PA plus the MTI T0852J0001 brushless direct-drive motor,
#: tau_M,HPEA,max = 11.6 N m (Section 6.1 item 3).
HPEA_PARAMS = dataclasses.replace(
    PA_PARAMS, actuator=dataclasses.replace(PA_PARAMS.actuator, motor_torque_limit=11.6))

#: The values of Sec. 6.1/6.2 of the paper (+ the assumed ones): the collision set-up.
ARM_SAFETY = ArmSafetyParams(
    length=JOINT1.length, link_inertia=JOINT1.link_inertia, payload_mass=JOINT1.payload_mass,
    motor=JOINT1_MOTOR, bandwidth_hz=BANDWIDTH_HZ, zeta=DAMPING_RATIO,
    sample_period=SAMPLE_PERIOD, friction_factor=FRICTION_ESTIMATE_FACTOR,
    velocity_cutoff_hz=ASSUMPTIONS["velocity_cutoff_hz"]["value"],
    controller_stick_velocity=ASSUMPTIONS["controller_stick_velocity"]["value"],
    head=HEAD, covering=COVERING, encoder=ENCODER,
    contact_time=ASSUMPTIONS["contact_time"]["value"], initial_angle=JOINT1.initial_angle,
    contact_speed=CONTACT_SPEED, via_times=VIA_TIMES, via_angles=VIA_ANGLES,
    via_speeds=VIA_SPEEDS, pa=PA_PARAMS, hpea=HPEA_PARAMS)
#: The Sec. 6.1 reference of :data:`ARM_SAFETY` (L_1 = 0.85 m).
TRAJECTORY = reference_spec(ARM_SAFETY)


# --------------------------------------------------------------------------- set-ups
#: The four actuators of the comparison (the plug-in names of ``make_actuator``).
ACTUATORS = ("cea", "sea", "pa", "hpea")

#: Integration of every collision run, shared by the report, the benchmark and the design
#: studies: simulated time [s] (the figures show 0-3 s, impact after 2 s), error-controlled RK3
#: at accuracy 1e-4 (``benchmarks/arm_collision.py``: 1e-3 is within 0.05 % on the MIF).
RUN = dict(t_final=3.0, integrator="rk3", accuracy=1e-4)

#: Protocol choices the paper leaves open (assumed, fixed before computing).
PROTOCOL = dict(
    t_final=RUN["t_final"],      # s: the figures show 0-3 s (impact after 2 s)
    t_final_limit_cycle=6.0,     # s: SEA + covering, constrained ("not shown" limit cycle)
    rmse_window=2.0,             # s: Sec. 6.3.1 "only the first 2 s"
    # the runs' integration, shared with the benchmark (:data:`RUN`)
    integrator=RUN["integrator"], accuracy=RUN["accuracy"],
    sensitivity_factors=(0.5, 2.0),    # each assumed numeric value x0.5 and x2
    # Figs. 15-16 sweeps (constrained head, 1 cm covering of varying stiffness); reduced
    # resolution by default, the full one with the report's Workspace(full=True)
    sweep_stiffness=(0.0, 2.5e3, 7.5e3, 15e3, 25e3, 50e3),       # N/m
    sweep_stiffness_full=(0.0, 1e3, 2.5e3, 5e3, 7.5e3, 10e3, 12.5e3, 15e3, 17.5e3, 20e3,
                          25e3, 30e3, 40e3, 50e3, 75e3, 100e3),
    sweep_actuators=ACTUATORS,   # PA/HPEA WTA runs: ~17k RK3 steps, ~10 s CPU each since their
                                 # chambers stop at the end of the stroke (430k steps before)
    drd_fig15=0.025,                           # s
    drd_fig16=(0.005, 0.025, 0.05),            # s (+ 0.1 with full=True)
    little_reduction_ratio=0.8,   # "little or no reduction" (Fig. 16, DRD >= 50 ms): >= this
    zero_force=1.0,               # N: "reduced to zero" (Fig. 16, CEA, 5 ms, zero stiffness)
    near_zero_divisor=10.0,       # "near zero" (Fig. 16, 5 ms): below the head limit / this
    # the PA/HPEA readings of the tracking rows: bounds [Hz] of the velocity-filter cutoff
    # searched for the value a published RMSE needs (the assumed one is 50 Hz)
    pneumatic_cutoff_bounds=(4.0, 50.0),
    # a finer grid [N/m] for the CEA's WTA optimum at other J_1 (CEA points take ~0.15 s)
    sweep_stiffness_fine_cea=(5e3, 6.25e3, 7.5e3, 8.75e3, 10e3, 11.25e3, 12.5e3, 13.75e3, 15e3,
                              17.5e3, 20e3, 25e3, 30e3),
    cea_wta_inertia_bounds=(1e-4, 6.5e-4),     # kg m^2: documented J_1 .. the 474 N's
)

#: The largest end-effector speed [m/s] of the Sec. 6.1 trajectory (-1.8, then 1.8 m/s), at
#: which the friction rows evaluate the friction left uncompensated.
PEAK_EE_SPEED = max(abs(v) for v in VIA_SPEEDS)
#: The DRDs [s] the rows name: Fig. 15's, and Fig. 16's shortest and longest.
DRD = PROTOCOL["drd_fig15"]
DRD_SHORT, DRD_LONG = PROTOCOL["drd_fig16"][0], PROTOCOL["drd_fig16"][-1]
#: Finer stiffnesses [N/m] for the PA's 5 ms WTA optimum (its report-grid optimum is 7.5 kN/m).
PA_WTA5_FINE = (0.0, 1e3, 2e3, 3e3, 3.5e3, 4e3, 4.5e3, 5e3, 6e3, 7e3)


def fig15_run(point: dict, params: ArmSafetyParams = ARM_SAFETY) -> dict:
    """One Figs. 15-16 point as the keyword arguments of
    ``analysis.arm_collision.simulate_arm_collision``: constrained head, the paper's covering at
    ``point["stiffness"]`` [N/m], ``point["actuator"]``, ``point["reaction"]`` after
    ``point["drd"]`` [s] (0 or None: :data:`DRD`), :data:`PROTOCOL`'s time and integration,
    logging what the MIF needs."""
    cov = dataclasses.replace(params.covering, stiffness=float(point["stiffness"]))
    return dict(actuator=point["actuator"], head="constrained", covering=cov, params=params,
                reaction=point["reaction"], drd=float(point["drd"] or DRD),
                t_final=PROTOCOL["t_final"], integrator=PROTOCOL["integrator"],
                accuracy=PROTOCOL["accuracy"], log=("contact_force", "angle", "desired"))


def pneumatic_actuator(actuator: str, cutoff_hz: float | None = None,
                       viscous: str = "rack", supply_pressure: float | None = None):
    """The PA/HPEA plug-in with the velocity-filter cutoff ``cutoff_hz`` [Hz] (None: the
    assumed one), eq. (21)'s viscous term read on the ``"rack"`` (documented: tau = r_p C_vf
    r_p theta_dot, 0.35 N m s/rad) or at the ``"joint"`` (tau = r_p C_vf theta_dot, 11.2 N m s/rad:
    a rack coefficient C_vf / r_p), and the supply pressure [Pa, absolute] (None: the documented
    reading of 6 bar)."""
    hyb = actuator == "hpea"
    base = HPEA_PARAMS if hyb else PA_PARAMS
    a = base.actuator
    if viscous == "joint":
        a = dataclasses.replace(a, viscous_friction=a.viscous_friction / a.pinion_radius)
    elif viscous != "rack":
        raise ValueError(f"viscous = {viscous!r} is not allowed: must be 'rack' or 'joint'")
    if supply_pressure is not None:
        a = dataclasses.replace(a, valve=dataclasses.replace(a.valve,
                                                             supply_pressure=supply_pressure))
    prm = dataclasses.replace(base, actuator=a, velocity_cutoff_hz=float(
        cutoff_hz or base.velocity_cutoff_hz))
    return PneumaticArmActuator(hybrid=hyb, params=prm)


def reading_params(friction_side: str, motor_inertia: float) -> ArmSafetyParams:
    """ARM_SAFETY with the joint-1 friction of Sec. 6.1 item 2 read on the ``"motor"`` side (eq. 5
    as printed: tau_C1, C_v1 act on theta_M1) or the ``"joint"`` side (the same numbers acting
    on theta_1, i.e. tau_C1 / R_g1 and C_v1 / R_g1^2 on the motor), and the given J_1."""
    base = ARM_SAFETY
    m = base.motor.replace(motor_inertia=motor_inertia)
    if friction_side == "joint":
        m = m.replace(coulomb=m.coulomb / m.gear_ratio, viscous=m.viscous / m.gear_ratio ** 2)
    elif friction_side != "motor":
        raise ValueError(f"friction_side = {friction_side!r} is not allowed: must be 'motor' or "
                         "'joint'")
    return base.replace(motor=m)


def sensitivity_variants(base: ArmSafetyParams = ARM_SAFETY) -> dict:
    """``{assumed value: factor -> ArmSafetyParams}``: ``base`` with that assumed numeric value
    (:data:`ASSUMPTIONS`) scaled by the factor (the contact time's delay after 2 s)."""
    return {
        "motor_inertia": lambda f: base.replace(motor=dataclasses.replace(
            base.motor, motor_inertia=base.motor.motor_inertia * f)),
        "velocity_cutoff_hz": lambda f: base.replace(
            velocity_cutoff_hz=base.velocity_cutoff_hz * f),
        "contact_time": lambda f: base.replace(contact_time=2.0 + (base.contact_time - 2.0) * f),
        "plant_stick_velocity": lambda f: base.replace(motor=dataclasses.replace(
            base.motor, stick_velocity=base.motor.stick_velocity * f)),
    }
