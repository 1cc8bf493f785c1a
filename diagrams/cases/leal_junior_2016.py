"""The case of Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design, Analysis and
Comparison", in *Recent Advances in Robotic Systems* (2016), DOI 10.5772/63573.

Every number the paper states or we assume for it, in one place:

* the parameters of Table 1 (ESEA), Tables 2 and 4 (gains) and Table 3 (HSEA), as component
  parameter sets (:data:`LEAL_JUNIOR_2016_ESEA_MOTOR`, :data:`LEAL_JUNIOR_2016_HSEA_CYLINDER`, ...)
  and scalars;
* :data:`ESEA_ASSUMPTIONS` and :data:`HSEA_ASSUMPTIONS`: the values the paper leaves out or
  states ambiguously, what we use and why; an entry whose printed value can be read more than one
  way holds the one adopted reading (``value``) and the others beside it as data
  (``alternatives``: name -> ``dict(value=..., note=...)``);
* :data:`STATED`: the design data of Sections 2.1, 3.1 and 4.2 (forces, speeds, masses);
  :data:`PUBLISHED`: the results the paper states (Sections 2.3, 3.3 and 4.2: bandwidths, lags,
  resonances, steps, impedance, power density, dynamic range, the tuned gains), each with where
  it is stated and how (``relation``: ``"approx"``, or ``"greater"`` / ``"less"`` for "above" /
  "below");
* the tuning specification (:data:`TUNING_SPEC`, :data:`REFERENCE_WORK_SPEC`);
* the presets of the builders (:data:`LEAL_JUNIOR_2016_ESEA`, ``..._SEC4``, the HSEA ones) and
  the named set-ups the reproduction report, the benchmark, the design studies and the notebooks
  build (:data:`SETUPS`, :data:`STEP_INTEGRATOR`, the alternatives of
  :func:`esea_alternative_setups` and :func:`hsea_alternative_setups`, :func:`build`).

The computations on these set-ups that several callers share (linearizations, tunings, steps)
are cached by :class:`analysis.workspaces.leal_junior_2016.Workspace`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from diagrams.esea import ESEAParams, build_esea
from diagrams.hsea import VALVE_COMMAND_RANGE, HSEAParams, build_hsea
from diagrams.sea_common import SAMPLE_PERIOD
from drake_actuators.control.pid import PidGains
from drake_actuators.electrical.dc_motor import DCMotorParams
from drake_actuators.hydraulic.cylinder import HydraulicCylinderParams
from drake_actuators.hydraulic.servo_valve import ATMOSPHERIC_PRESSURE, ServoValveParams
from drake_actuators.mechanical.mass import MassParams
from drake_actuators.mechanical.spring_damper import SpringDamperParams
from drake_actuators.mechanical.transmission import RotaryToLinearParams

__all__ = [
    "PAPER", "ESEA_ASSUMPTIONS", "HSEA_ASSUMPTIONS", "ASSUMPTIONS", "STATED", "PUBLISHED",
    "TUNING_SPEC", "REFERENCE_WORK_SPEC",
    "LEAL_JUNIOR_2016_ESEA_MOTOR", "LEAL_JUNIOR_2016_ESEA_TRANSMISSION",
    "LEAL_JUNIOR_2016_ESEA_LOAD", "LEAL_JUNIOR_2016_ESEA_GAINS", "LEAL_JUNIOR_2016_ESEA",
    "LEAL_JUNIOR_2016_ESEA_SEC4",
    "LEAL_JUNIOR_2016_HSEA_AREA", "LEAL_JUNIOR_2016_HSEA_BULK_MODULUS",
    "LEAL_JUNIOR_2016_HSEA_FLUID_VOLUME", "LEAL_JUNIOR_2016_HSEA_VALVE_TIME_CONSTANT",
    "LEAL_JUNIOR_2016_HSEA_SUPPLY_PRESSURE", "LEAL_JUNIOR_2016_HSEA_TABLE_3",
    "hsea_valve_params", "hsea_cylinder_params", "LEAL_JUNIOR_2016_HSEA_CYLINDER",
    "LEAL_JUNIOR_2016_HSEA_GAINS", "LEAL_JUNIOR_2016_HSEA_TUNED_GAINS", "LEAL_JUNIOR_2016_HSEA",
    "LEAL_JUNIOR_2016_HSEA_TUNED", "LEAL_JUNIOR_2016_HSEA_SEC4",
    "SETUPS", "STEP_INTEGRATOR", "KQ_FACTORS", "SETTLING_FALLBACK", "build",
    "esea_alternative_setups", "hsea_alternative_setups", "hsea_max_force"]

#: The paper key (the reproduction report's key for this paper).
PAPER = "leal_junior_2016"


# ================================================================================ ESEA (Sec. 2)
#: The values the paper leaves out or states ambiguously for the ESEA, and what we use.
ESEA_ASSUMPTIONS = {
    "gear_ratio": dict(value=1.0, table="0.001", reason=(
        "Table 1's n = 0.001 with p = 3 mm read literally gives n p/2pi = 4.8e-7 m/rad: the stated "
        "13.4 cm/s would need 2.8e5 rad/s of a motor with a 327 rad/s no-load speed. n p = 3 mm/rev "
        "(n = 1) gives 15.6 cm/s no-load, consistent with 13.4 cm/s continuous."),
        alternatives=dict(literal=dict(value=0.001, note=(
            "Table 1 as printed: n p/2pi = 4.8e-7 m/rad, ~0.16 mm/s at the nut at the 48 V "
            "no-load speed (~327 rad/s), far below the 13.4 cm/s of Sec. 2.1 (which needs "
            "n ~ 0.86); the report's ESEA alternatives table runs it")))),
    "motor_viscous_friction_unit": dict(value="N m s/rad", table="N s/m", reason=(
        "C_T multiplies the motor angular velocity in eq. (2).")),
    "series_spring_section2": dict(value=3.27e4, reason=(
        "Table 1 lists 'Spring stiffness K = 3.27e4 N/m' and 'Arm and load stiffness K_H = "
        "3.336e6 N/m'; K is the series spring; Section 4 uses 3.336e6 for both actuators."),
        alternatives=dict(k_h=dict(value=3.336e6, note=(
            "K = K_H, the 'arm and load stiffness' of Table 1 (Section 4's spring), in the "
            "report's ESEA alternatives table")))),
    "spring_damping_section4": dict(value=0.8, reason=(
        "Section 4 changes only the stiffness; Table 1's spring damping C = 0.8 N s/m is kept.")),
    "derivative_filter_frequency_hz": dict(value=10e3, reason=(
        "eq. (8) is an ideal PID; a first-order filter at 10 kHz (>> the 40-200 Hz band "
        "studied) makes it proper for a state-space model.")),
    "sample_period_s": dict(value=SAMPLE_PERIOD, reason=(
        "the paper's model is continuous; the sampled form runs at 10 kHz, fast enough that it "
        "does not move the 40 Hz band (the phase lag of a 10 kHz ZOH at 40 Hz is 0.7 deg).")),
    "supply_voltage_v": dict(value=48.0, reason="'The operating voltage of the ESEA is 48 V' (2.1.4)."),
}

#: Table 1 ("Parameters value of the entire ESEA system"): La = 8.2e-4 H, Ra = 1.03 Ohm,
#: JT = 9.51e-5 kg m^2 (total inertia at the motor shaft, eq. (3)), CT = 4.594e-5, Kb = 1.469e-1
#: V s/rad, KT = 1.470e-1 N m/A. The table gives CT in "N s/m", but CT multiplies the motor
#: angular velocity in eq. (2) (J_T theta_m'' + C_T theta_m' = k_t i_a), so it is a rotary
#: coefficient: N m s/rad (``ESEA_ASSUMPTIONS["motor_viscous_friction_unit"]``).
LEAL_JUNIOR_2016_ESEA_MOTOR = DCMotorParams(
    armature_inductance=8.2e-4,
    armature_resistance=1.03,
    back_emf_constant=1.469e-1,
    torque_constant=1.470e-1,
    rotor_inertia=9.51e-5,
    viscous_friction=4.594e-5,
)

#: Table 1's gearbox + ball screw in the adopted reading: n = 1 (``ESEA_ASSUMPTIONS
#: ["gear_ratio"]``; the literal 0.001 is its alternative), pitch p = 0.003 m (Section 2.1: 10 mm
#: diameter, 3 mm pitch rolled steel screw). Efficiency is not given; 1 (lossless), as in the
#: paper's linear model.
LEAL_JUNIOR_2016_ESEA_TRANSMISSION = RotaryToLinearParams(
    gear_ratio=ESEA_ASSUMPTIONS["gear_ratio"]["value"], lead=0.003)

#: Table 1: movable arm sub-assembly mass M = 1.261 kg, load stiffness KL = 3.303e6 N/m (printed
#: "3.303 +06"), load damping CL = 8.08 N s/m (eq. (6)).
LEAL_JUNIOR_2016_ESEA_LOAD = MassParams(mass=1.261, ground_stiffness=3.303e6, ground_damping=8.08)

#: Table 2 (pole placement with 60 deg phase margin, 10 % overshoot, 0.02 s settling).
LEAL_JUNIOR_2016_ESEA_GAINS = PidGains(kp=2.915, ki=4.129, kd=0.007,
                                       derivative_filter_frequency=ESEA_ASSUMPTIONS[
                                           "derivative_filter_frequency_hz"]["value"])

#: Section 2.3 set-up: Table 1 with the interpretations in :data:`ESEA_ASSUMPTIONS`, Table 2 gains.
LEAL_JUNIOR_2016_ESEA = ESEAParams(
    motor=LEAL_JUNIOR_2016_ESEA_MOTOR,
    transmission=LEAL_JUNIOR_2016_ESEA_TRANSMISSION,
    spring=SpringDamperParams(stiffness=ESEA_ASSUMPTIONS["series_spring_section2"]["value"],
                              damping=0.8),
    arm=LEAL_JUNIOR_2016_ESEA_LOAD,
    gains=LEAL_JUNIOR_2016_ESEA_GAINS,
    supply_voltage=ESEA_ASSUMPTIONS["supply_voltage_v"]["value"],
    load_mode="interface",
)

#: Section 4 comparison: spring 3.336e3 kN/m, load stiffness and damping left out (output locked
#: for bandwidth and steps, Fig. 23; imposed motion for impedance, Fig. 24).
LEAL_JUNIOR_2016_ESEA_SEC4 = LEAL_JUNIOR_2016_ESEA.replace(
    spring=SpringDamperParams(stiffness=3.336e6,
                              damping=ESEA_ASSUMPTIONS["spring_damping_section4"]["value"]),
    arm=None, load_mode="fixed")


# ================================================================================ HSEA (Sec. 3)
#: Table 3 (HSEA parameters): area A [m^2] (a 25 mm bore: pi 0.0125^2 = 4.909e-4).
LEAL_JUNIOR_2016_HSEA_AREA = 4.91e-4
#: Table 3: bulk modulus beta [Pa].
LEAL_JUNIOR_2016_HSEA_BULK_MODULUS = 1.23e9
#: Table 3: fluid volume V_t [m^3] (total of both chambers, eq. (18)).
LEAL_JUNIOR_2016_HSEA_FLUID_VOLUME = 2.60e-5
#: Table 3: servo valve time constant tau [s] (pilot stage, eq. (17)).
LEAL_JUNIOR_2016_HSEA_VALVE_TIME_CONSTANT = 0.0015
#: Supply pressure [Pa] absolute. The paper (Section 3.1) states "100 bar of working pressure";
#: assumed: that is gauge pressure above an atmospheric tank, Ps = 100e5 + 1e5 Pa absolute.
LEAL_JUNIOR_2016_HSEA_SUPPLY_PRESSURE = 100e5 + 1e5

#: The other entries of Table 3 as printed (the valve gains of eq. (17), the series element, the
#: masses, the load interface, the leakage as printed: see :data:`HSEA_ASSUMPTIONS` for how each
#: enters the model).
LEAL_JUNIOR_2016_HSEA_TABLE_3 = dict(
    inner_loop_gain=8.40e2,          # 1/s, K_p of eq. (17)
    valve_pressure_gain=4.00e6,      # K_C of eq. (17), "m3 s/m"
    valve_flow_gain=6.24e-5,         # K_v of eq. (17), "m3 s/m"
    leakage_coefficient=2e-6,        # "2E-06 (m3 s/kPa)"
    series_stiffness=7.5e7,          # N/m, K_1
    series_damping=18.4,             # N s/m, C_1
    mass=1.5,                        # kg, M
    load_stiffness=3.30e9,           # N/m, K_L ("3.30E+09")
    load_damping=8.08,               # N s/m, C_L
)

#: The values the paper leaves out or states ambiguously for the HSEA, and what we use.
HSEA_ASSUMPTIONS = {
    "valve_flow_gain_m3_per_s_per_v": dict(value=LEAL_JUNIOR_2016_HSEA_AREA * 0.5 / 10.0, reason=(
        "eq. (17)'s overall gain K_vp K_p K_C K_v: K_vp (pilot flow gain) is not in Table 3. The "
        "valve is sized so that a full +-10 V command moves the 4.91e-4 m^2 piston at the 0.5 m/s "
        "maximum speed of Sec. 3.1.1: 2.455e-5 m^3/s/V (K_vp = 1.17e-10 in the table's units). "
        "Inferred from the paper's own Sec. 3.3 claims with the Table 4 gains (analysis.calibrate "
        "on the linearized loop, report table 'valve flow gain'): the Table 4 loop is stable only "
        "for K_Q < 7.15e-11 m^3/s/V, where its bandwidth is at most 10.5 Hz; no K_Q gives the "
        "100 Hz, the 45 deg, the 1100 Hz (the 1.41 kHz piston mode does not depend on K_Q), the "
        "11 % or the 0.02 s alone, and the joint fit (K_Q = 6.7e-11) leaves log residuals "
        "bandwidth -2.31, lag -0.44, resonance +0.25, settling +1.51 (bandwidth and resonance "
        "pull K_Q up, lag and settling down). The paper's tuning method on this plant gives gains "
        "proportional to 1/K_Q: Table 4's kp is its output for K_Q = 1.02e-10, ki for 4.35e-10, "
        "kd for 6.37e-11 m^3/s/V -- no single value. Such a valve (~1e-10 m^3/s/V, 4.2e-6 x this "
        "one) would pass 1.0e-9 m^3/s at 10 V: 2.1 um/s of piston speed against the stated 0.5 "
        "m/s, and through the 2e-12 m^3/(s Pa) leakage at most 510 Pa, 0.25 N, against the "
        "stated 4.9 kN. So the rated-flow valve is kept (saturation and stroke stay physical) "
        "and the loop runs the gains of the paper's own method on this plant "
        "(LEAL_JUNIOR_2016_HSEA_TUNED_GAINS; they scale as 1/K_Q, so the closed loop does not "
        "depend on this value).")),
    "valve_command_range_v": dict(value=VALVE_COMMAND_RANGE,
                                  reason="standard +-10 V servo-valve input"),
    "supply_pressure_pa": dict(value=LEAL_JUNIOR_2016_HSEA_SUPPLY_PRESSURE, reason=(
        "'100 bar of working pressure' (Sec. 3.1.2), gauge, over a 1 bar tank")),
    "tank_pressure_pa": dict(value=ATMOSPHERIC_PRESSURE, reason="return line at atmospheric pressure"),
    "leakage_coefficient_m3_per_s_pa": dict(value=2e-12, table="2E-06 (m3 s/kPa)", reason=(
        "read as 2e-6 m^3/(s kPa) = 2e-9 m^3/(s Pa) the leakage at 100 bar would be 0.02 m^3/s, "
        "80x the valve's rated flow, and the actuator could not exceed (2.455e-4/2e-9) Pa x A = "
        "60 N against the stated 4.9 kN; read per MPa (2e-12 m^3/(s Pa)) the leakage at 100 bar "
        "is 8 % of rated flow."),
        alternatives=dict(
            per_kpa=dict(value=2e-9, note=(
                "the printed unit taken as m^3/(s kPa): 2e-6 m^3/(s kPa) = 2e-9 m^3/(s Pa); the "
                "leakage pole 4 beta Cl / Vt is then 3.8e5 rad/s and even this is large for a "
                "piston seal (typical 1e-13..1e-11); the report's HSEA alternatives table runs "
                "it")),
            per_pa=dict(value=2e-6, note=(
                "the printed number taken in m^3/(s Pa), 1000x the per-kPa reading")),
            literal_eq18=dict(value=2e-6 / (4 * LEAL_JUNIOR_2016_HSEA_BULK_MODULUS), note=(
                "if the printed eq. (18) 4 beta / (V s + Cl) was evaluated literally: "
                "ours = 2e-6 / (4 beta) = 4.07e-16 m^3/(s Pa), a leakage pole of 0.077 rad/s")))),
    "piston_side_mass_kg": dict(value=1.5, reason=(
        "Table 3 lists one mass, M = 1.5 kg. eq. (19)'s action sub-assembly mass m is taken "
        "equal: with K_1 = 7.5e7 N/m it puts the series resonance at sqrt(K_1/m)/2pi = 1125 Hz, "
        "the paper's 1100 Hz (Sec. 3.3).")),
    "arm_mass_kg": dict(value=1.5, reason="Table 3's M (movable arm, eq. (20))."),
    "load_stiffness_n_per_m": dict(value=3.30e9, table="3.30E+09", reason=(
        "Table 3's value; Sec. 4.2.2 says Sections 2-3 used 'a load stiffness of 3E+06 N/m' "
        "(the report shows the 3.3e6 alternative)."),
        alternatives=dict(sec4_text=dict(value=3.3e6, note=(
            "Sec. 4.2.2: 'a load stiffness of 3E+06 N/m' in Sections 2-3")))),
    "derivative_filter_frequency_hz": dict(value=10e3, reason=(
        "eq. (8) is an ideal PID; first-order derivative filter at 10 kHz")),
    "sample_period_s": dict(value=SAMPLE_PERIOD,
                            reason="10 kHz sampled form (the paper's model is continuous)"),
    "stroke_m": dict(value=0.9 * LEAL_JUNIOR_2016_HSEA_FLUID_VOLUME / LEAL_JUNIOR_2016_HSEA_AREA,
                     reason=(
        "Table 3's V_t = 2.6e-5 m^3 over A = 4.91e-4 m^2 leaves 53 mm of travel at which a chamber "
        "would vanish, not the 100 mm range of Sec. 3.1.2; the model keeps V_t (it sets the "
        "hydraulic stiffness) and limits the stroke to 90 % of 53 mm.")),
}

#: The assumptions of both diagrams, by diagram (the report's assumptions table).
ASSUMPTIONS = {"esea": ESEA_ASSUMPTIONS, "hsea": HSEA_ASSUMPTIONS}


def hsea_valve_params(flow_gain: float | None = None) -> ServoValveParams:
    """The Table 3 servo valve with the small-signal flow gain ``flow_gain`` [m^3/s/V] (default
    ``HSEA_ASSUMPTIONS["valve_flow_gain_m3_per_s_per_v"]``)."""
    a = HSEA_ASSUMPTIONS
    return ServoValveParams.from_linear_gain(
        flow_gain=a["valve_flow_gain_m3_per_s_per_v"]["value"] if flow_gain is None else flow_gain,
        time_constant=LEAL_JUNIOR_2016_HSEA_VALVE_TIME_CONSTANT,
        supply_pressure=a["supply_pressure_pa"]["value"],
        tank_pressure=a["tank_pressure_pa"]["value"],
        command_gain=1.0 / a["valve_command_range_v"]["value"])


def hsea_cylinder_params(leakage: float | None = None) -> HydraulicCylinderParams:
    """The Table 3 cylinder (load-pressure model of eq. (18)) centred at (P_s + P_t)/2, as a
    symmetric cylinder (V_a0 = V_b0 = Vt/2), with the leakage ``leakage`` [m^3/(s Pa)] (default
    the adopted reading ``HSEA_ASSUMPTIONS["leakage_coefficient_m3_per_s_pa"]``) and the stroke
    ``HSEA_ASSUMPTIONS["stroke_m"]`` (90 % of Vt/A, the default of ``from_load_pressure_model``)."""
    a = HSEA_ASSUMPTIONS
    p0 = 0.5 * (a["supply_pressure_pa"]["value"] + a["tank_pressure_pa"]["value"])
    return HydraulicCylinderParams.from_load_pressure_model(
        area=LEAL_JUNIOR_2016_HSEA_AREA, bulk_modulus=LEAL_JUNIOR_2016_HSEA_BULK_MODULUS,
        total_volume=LEAL_JUNIOR_2016_HSEA_FLUID_VOLUME,
        total_leakage_coefficient=a["leakage_coefficient_m3_per_s_pa"]["value"]
        if leakage is None else leakage,
        initial_pressure=p0)


#: The Table 3 cylinder with the adopted readings (:func:`hsea_cylinder_params`).
LEAL_JUNIOR_2016_HSEA_CYLINDER = hsea_cylinder_params()

#: Table 4 (pole placement with 60 deg phase margin, 10 % overshoot, 0.02 s settling).
LEAL_JUNIOR_2016_HSEA_GAINS = PidGains(kp=54.9946, ki=4412.1219, kd=0.0575,
                                       derivative_filter_frequency=HSEA_ASSUMPTIONS[
                                           "derivative_filter_frequency_hz"]["value"])

#: The paper's own method (Sec. 2.3: pole placement at 10 % / 0.02 s with a 60 deg phase margin,
#: lowest admissible crossover, 49.8 Hz) applied to the Table 3 plant of :data:`LEAL_JUNIOR_2016_HSEA`
#: with the valve of :data:`HSEA_ASSUMPTIONS` (V/N). Table 4's gains are unstable on this plant
#: (see ``HSEA_ASSUMPTIONS['valve_flow_gain_m3_per_s_per_v']``); these are what the reproduction
#: report's Sec. 3 set-up computes and runs (tests check they are its output).
LEAL_JUNIOR_2016_HSEA_TUNED_GAINS = PidGains(kp=2.28879e-4, ki=7.80885e-2, kd=1.49222e-7,
                                             derivative_filter_frequency=HSEA_ASSUMPTIONS[
                                                 "derivative_filter_frequency_hz"]["value"])

_T3 = LEAL_JUNIOR_2016_HSEA_TABLE_3

#: Section 3.3 set-up: Table 3 with :data:`HSEA_ASSUMPTIONS`, Table 4 gains.
LEAL_JUNIOR_2016_HSEA = HSEAParams(
    valve=hsea_valve_params(),
    cylinder=LEAL_JUNIOR_2016_HSEA_CYLINDER,
    piston=MassParams(mass=HSEA_ASSUMPTIONS["piston_side_mass_kg"]["value"]),
    spring=SpringDamperParams(stiffness=_T3["series_stiffness"], damping=_T3["series_damping"]),
    arm=MassParams(mass=HSEA_ASSUMPTIONS["arm_mass_kg"]["value"],
                   ground_stiffness=HSEA_ASSUMPTIONS["load_stiffness_n_per_m"]["value"],
                   ground_damping=_T3["load_damping"]),
    gains=LEAL_JUNIOR_2016_HSEA_GAINS,
)

#: Section 3.3 set-up with :data:`LEAL_JUNIOR_2016_HSEA_TUNED_GAINS` (a stable loop).
LEAL_JUNIOR_2016_HSEA_TUNED = LEAL_JUNIOR_2016_HSEA.replace(gains=LEAL_JUNIOR_2016_HSEA_TUNED_GAINS)

#: Section 4 comparison: spring 3.336e3 kN/m, load left out (output locked / imposed motion).
LEAL_JUNIOR_2016_HSEA_SEC4 = LEAL_JUNIOR_2016_HSEA.replace(
    spring=SpringDamperParams(stiffness=3.336e6, damping=_T3["series_damping"]), arm=None,
    load_mode="fixed")


def hsea_max_force() -> float:
    """(P_s - P_t) A [N]: the HSEA's largest force from the model's supply and area."""
    a = HSEA_ASSUMPTIONS
    return (a["supply_pressure_pa"]["value"] - a["tank_pressure_pa"]["value"]) \
        * LEAL_JUNIOR_2016_HSEA_AREA


# ================================================================================ stated numbers
#: Stated design data used by the Section 4.2.4-4.2.5 rows (not model outputs).
STATED = dict(
    esea_max_force=450.0,         # N, "450 N maximum load capacity" (2.1.4)
    esea_continuous_speed=0.134,  # m/s, "13.4 cm/s continuous speed" (2.1.4)
    esea_mass=3.7,                # kg (2.1.4)
    hsea_speed=0.5,               # m/s, maximum speed (3.1.1, 4.2.4)
    hsea_mass=1.5,                # kg, estimated weight (3.1.2)
    min_force=3.0,                # N, minimum resolvable force (4.2.5)
    hsea_max_force=4.9e3,         # N, "The output force of the HSEA is 4.9kN" (4.2.4)
)

#: Tuning specification of Sections 2.3 and 3.3: 10 % overshoot, 0.02 s settling, 60 deg.
TUNING_SPEC = dict(overshoot=10.0, settling_time=0.02, phase_margin_deg=60.0)

#: The Sec. 4 HSEA time response (12 %, 0.07 s, Sec. 4.2.2) is word for word the reference
#: work's HSEA (Leal Junior et al. 2015) that Sec. 2.3 quotes; the method with that
#: specification on the Sec. 4 plant is shown beside our Sec. 4 set-up.
REFERENCE_WORK_SPEC = dict(overshoot=12.0, settling_time=0.07,
                           phase_margin_deg=TUNING_SPEC["phase_margin_deg"])

#: Sec. 2.3 (Fig. 16) and Sec. 4.2.2 (Fig. 26) state the ESEA step in the same sentence.
ESEA_STEP_SENTENCES = (
    "The electric SEA shows an 8% overshoot and it settling time is 0.03 s which is very fast.",
    "ESEA shows an 8% overshoot and settling time of 0.03 s which is very fast.")


def _published_results():
    """The results the paper states: claim id -> dict(where, quantity, value, unit, relation)."""
    out = {}

    def put(id, where, quantity, value, unit, relation="approx"):
        out[id] = dict(where=where, quantity=quantity, value=value, unit=unit, relation=relation)

    for key, sec, fig, who, vals in (
            ("esea_s2", "Sec. 2.3", ("Fig. 15", "Fig. 16"), "ESEA",
             dict(bw=(40.0, "approx"), ph=(90.0, "greater"), res=(200.0, "greater"), os=8.0,
                  ts=0.03)),
            ("hsea_s3", "Sec. 3.3", ("Fig. 21", "Fig. 22"), "HSEA",
             dict(bw=(100.0, "approx"), ph=(45.0, "approx"), res=(1100.0, "approx"), os=11.0,
                  ts=0.02)),
            ("esea_s4", "Sec. 4.2.1-4.2.2", ("Fig. 25", "Fig. 26"), "ESEA (common spring)",
             dict(bw=(40.0, "approx"), ph=(90.0, "approx"), res=(100.0, "greater"), os=8.0,
                  ts=0.03)),
            ("hsea_s4", "Sec. 4.2.1-4.2.2", ("Fig. 25", "Fig. 26"), "HSEA (common spring)",
             dict(bw=(30.0, "approx"), ph=(55.0, "approx"), res=(100.0, "greater"), os=12.0,
                  ts=0.07))):
        put(f"{key}_bandwidth", f"{sec}, {fig[0]}", f"{who} closed-loop force bandwidth",
            vals["bw"][0], "Hz", vals["bw"][1])
        put(f"{key}_phase", f"{sec}, {fig[0]}", f"{who} phase lag at the bandwidth",
            vals["ph"][0], "deg", vals["ph"][1])
        put(f"{key}_resonance", f"{sec}, {fig[0]}", f"{who} resonance frequency",
            vals["res"][0], "Hz", vals["res"][1])
        put(f"{key}_overshoot", f"{sec}, {fig[1]}", f"{who} 1 N step overshoot", vals["os"], "%")
        put(f"{key}_settling", f"{sec}, {fig[1]}", f"{who} 1 N step settling time (2 %)",
            vals["ts"], "s")
    z = "Sec. 4.2.3, Fig. 27"
    put("esea_s4_impedance_hf", z, "ESEA |Z| high-frequency limit (spring)", 130.46, "dB re 1 N/m")
    put("hsea_s4_impedance_hf", z, "HSEA |Z| high-frequency limit (spring)", 130.46, "dB re 1 N/m")
    put("esea_s4_impedance_peaks", z, "ESEA number of |Z| peaks", 2.0, "-")
    put("hsea_s4_impedance_peaks", z, "HSEA number of |Z| peaks", 2.0, "-")
    put("impedance_hsea_lower", z, "HSEA impedance below ESEA (1-100 Hz)", 0.0, "dB", "less")
    put("hsea_power_density", "Sec. 4.2.4", "HSEA power density", 1600.0, "W/kg")
    put("esea_power_density", "Sec. 4.2.4", "ESEA power density", 16.0, "W/kg")
    put("hsea_dynamic_range", "Sec. 4.2.5", "HSEA dynamic range", 1500.0, "-")
    put("esea_dynamic_range", "Sec. 4.2.5", "ESEA dynamic range", 150.0, "-")
    for key, tab, g in (("esea_s2", "Table 2", LEAL_JUNIOR_2016_ESEA_GAINS),
                        ("hsea_s3", "Table 4", LEAL_JUNIOR_2016_HSEA_GAINS)):
        who, sec = key[:4].upper(), "Sec. 2.3" if key == "esea_s2" else "Sec. 3.3"
        for name, unit in (("kp", "V/N"), ("ki", "V/(N s)"), ("kd", "V s/N")):
            put(f"{key[:4]}_tuning_{name}", f"{sec}, {tab}", f"{who} tuned K{name[1]}",
                getattr(g, name), unit)
    return out


#: The results the paper states (the published values of the report's claims), by claim id:
#: ``dict(where, quantity, value, unit, relation)``; ``relation`` "greater" / "less" where the
#: paper says "above" / "below" (e.g. the ESEA's lag "greater than 90 deg" at its bandwidth).
PUBLISHED = _published_results()


# ================================================================================ set-ups
#: The named set-ups: key -> (diagram kind, parameters with the published gains, retune with the
#: paper's method?). ``esea_s2`` / ``hsea_s3``: Sections 2.3 and 3.3, Tables 1 and 3 with the load
#: interface; ``esea_s4`` / ``hsea_s4``: Section 4, the common spring, output locked (Fig. 23).
SETUPS = {
    "esea_s2": ("esea", LEAL_JUNIOR_2016_ESEA, False),
    "hsea_s3": ("hsea", LEAL_JUNIOR_2016_HSEA, True),
    "esea_s4": ("esea", LEAL_JUNIOR_2016_ESEA_SEC4, True),
    "hsea_s4": ("hsea", LEAL_JUNIOR_2016_HSEA_SEC4, True),
}

#: Integration scheme of the sampled 1 N step (Figs. 16, 20, 26), per actuator, at simulate()'s
#: accuracy 1e-6. The HSEA's error control is held by its 10 kHz servo-valve lag and ~900 Hz oil
#: column, re-excited at every 10 kHz controller sample: runge_kutta3 needs 62,710 (Sec. 3) and
#: 200,732 (Sec. 4) steps, runge_kutta5 8,077 and 11,089 at the same accuracy (3.4x and 12x less
#: CPU; overshoot, rise and settling agree to 3e-8 relative, settling and rise identical at the
#: 20 us log). The ESEA's steps are set by max_step (1e-4 s), not by accuracy: runge_kutta5's
#: 7 evaluations per step would cost it 2x, so it keeps runge_kutta3.
STEP_INTEGRATOR = {"esea": "runge_kutta3", "hsea": "runge_kutta5"}

#: Valve flow-gain factors tried for the HSEA (K_vp is missing from Table 3).
KQ_FACTORS = (1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6)

#: Settling times [s] tried, in order, when the specification's 0.02 s has no admissible
#: solution on a set-up's plant (the overshoot and the phase margin are kept).
SETTLING_FALLBACK = tuple(np.round(0.02 * 1.1 ** np.arange(1, 25), 5))


def build(kind: str, params, **kw):
    """The diagram of a set-up: :func:`~diagrams.esea.build_esea` (``kind="esea"``) or
    :func:`~diagrams.hsea.build_hsea` of ``params``, with the builder's keyword arguments."""
    return (build_esea if kind == "esea" else build_hsea)(params, **kw)


def esea_alternative_setups() -> list:
    """The ambiguous Table 1 values, each as a variant of the Section 2 set-up: [(name, params)]."""
    base = LEAL_JUNIOR_2016_ESEA
    a = ESEA_ASSUMPTIONS
    return [("as interpreted (n = 1, K = 3.27e4 N/m, Table 2 gains)", base),
            ("gear ratio n = 0.001 literally", base.replace(
                transmission=RotaryToLinearParams(
                    gear_ratio=a["gear_ratio"]["alternatives"]["literal"]["value"],
                    lead=base.transmission.lead))),
            ("spring K = K_H = 3.336e6 N/m", base.replace(
                spring=SpringDamperParams(
                    stiffness=a["series_spring_section2"]["alternatives"]["k_h"]["value"],
                    damping=base.spring.damping))),
            ("ideal derivative (filter at 1 MHz)", base.replace(
                gains=dataclasses.replace(base.gains, derivative_filter_frequency=1e6))),
            ("gains per kN: Kp, Ki, Kd / 1000", base.replace(
                gains=PidGains(base.gains.kp / 1e3, base.gains.ki / 1e3, base.gains.kd / 1e3,
                               base.gains.derivative_filter_frequency))),
            ("Section 4 spring, output locked, Table 2 gains (not retuned)",
             LEAL_JUNIOR_2016_ESEA_SEC4)]


def hsea_alternative_setups(base: HSEAParams) -> list:
    """The missing/ambiguous Table 3 values, each as a variant of ``base`` (the Sec. 3 set-up
    with the gains it runs): [(name, params)]."""
    a = HSEA_ASSUMPTIONS
    return [("as interpreted (K_Q = 2.455e-5 m^3/s/V, C_l = 2e-12, K_L = 3.3e9), retuned", base),
            ("leakage C_l = 2e-9 m^3/(s Pa) (per kPa)", base.replace(
                cylinder=hsea_cylinder_params(
                    a["leakage_coefficient_m3_per_s_pa"]["alternatives"]["per_kpa"]["value"]))),
            ("load stiffness K_L = 3.3e6 N/m (Sec. 4.2.2 text)", base.replace(
                arm=MassParams(mass=a["arm_mass_kg"]["value"],
                               ground_stiffness=a["load_stiffness_n_per_m"]["alternatives"][
                                   "sec4_text"]["value"],
                               ground_damping=_T3["load_damping"]))),
            ("derivative filter at 1 kHz", base.replace(
                gains=dataclasses.replace(base.gains, derivative_filter_frequency=1e3))),
            ("PI only (Kd = 0)", base.replace(gains=dataclasses.replace(base.gains, kd=0.0))),
            ("Table 4 gains (not retuned)", LEAL_JUNIOR_2016_HSEA)]
