"""Penzlin, Fincan, Li, Ji, Leonhardt, Ngo, "Design and Analysis of a Clutched Parallel Elastic
Actuator", Actuators (2019), DOI 10.3390/act8040067: the case.

Every number the paper states or we assume for it, and every named set-up built from them:

* the component presets of Table 3 / Sec. 4: :data:`PENZLIN_2019_HARMONIC_DRIVE` (eqs. (1)-(5)),
  :data:`PENZLIN_2019_DRIVE` (EC90 flat on the ESCON 50/8), :data:`PENZLIN_2019_PE` (the clutched
  parallel spring), :data:`PENZLIN_2019_PENDULUM` and the load constants
  :data:`PENZLIN_2019_LOAD_INERTIA`, :data:`PENZLIN_2019_LOAD_MASS`, :data:`PENZLIN_2019_LOAD_ARM`;
* the hip reference of Table 4 (:data:`PENZLIN_2019_HIP_FOURIER`) and its exactly periodic form the
  runs use (:data:`GAIT_TABLE`, :data:`T_GAIT`);
* :data:`ASSUMPTIONS`: every value the paper leaves out, what we use and why;
* the diagram preset :data:`PENZLIN_2019_CPEA` (with its learning controller
  :data:`PENZLIN_2019_ILC`) for :func:`diagrams.cpea.build_cpea`;
* :data:`STATED`: the values the report compares with (Table 5, Figs. 12-15, eq. (13));
* :data:`PROTOCOL`: the protocol choices the paper leaves open, and the set-ups of the runs:
  :func:`step_diagram` (Fig. 12), :func:`gait_params`, :func:`gait_diagram`,
  :func:`gait_reference` and :func:`gait_initial_state` (Table 5, Figs. 13-15).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from diagrams.cpea import CPEAParams, build_cpea, design_cascade_gains
from drake_actuators.control.ilc import ILCParams
from drake_actuators.control.reference import (FourierReference, fourier_angle,
                                               fourier_derivatives, gait_period,
                                               harmonic_fourier_table)
from drake_actuators.electrical.current_drive import CurrentDriveParams
from drake_actuators.mechanical.clutched_spring import ClutchedSpringParams, EndStopParams
from drake_actuators.mechanical.harmonic_drive import HarmonicDriveParams
from drake_actuators.mechanical.pendulum import PendulumParams

__all__ = ["ASSUMPTIONS", "PENZLIN_2019_HARMONIC_DRIVE", "PENZLIN_2019_DRIVE", "PENZLIN_2019_PE",
           "PENZLIN_2019_PENDULUM", "PENZLIN_2019_HIP_FOURIER", "PENZLIN_2019_LOAD_INERTIA",
           "PENZLIN_2019_LOAD_MASS", "PENZLIN_2019_LOAD_ARM", "GAIT_TABLE", "T_GAIT",
           "PENZLIN_2019_ILC", "PENZLIN_2019_CPEA", "STATED", "TABLE5", "PROTOCOL",
           "step_diagram", "gait_params", "gait_diagram", "gait_reference", "gait_initial_state"]

#: Every value the paper leaves out, what we use and why (the one place for them).
ASSUMPTIONS = {
    # the two assumed values PENZLIN_2019_DRIVE is designed with
    "current_loop_bandwidth_hz": dict(value=2.0e3, reason=(
        "not in the paper; PI on the ESCON 50/8 at 53.6 kHz, pole-zero cancellation "
        "(PENZLIN_2019_DRIVE); such a loop typically reaches 1-3 kHz, a decade or more below its "
        "sampling rate, so the drive's continuous form holds")),
    "supply_voltage_v": dict(value=48.0,
                             reason="not in the paper; ESCON 50/8 is a 10-50 V drive"),
    "speed_crossover_hz": dict(value=10.0, reason=(
        "not in the paper; the speed is estimated from an encoder with a 0.11 deg resolution "
        "(Sec. 5), which at 10 kHz needs ms-scale filtering, so the speed loop is kept two "
        "decades below the 2 kHz current loop")),
    "speed_pi_zero_ratio": dict(value=4.0, reason=(
        "not in the paper; PI zero a factor 4 below the crossover (symmetric-optimum style: "
        "76 deg of PI phase left at the crossover)")),
    "position_ratio": dict(value=5.0, reason=(
        "not in the paper; usual cascade separation: the P position loop crosses over 5x below "
        "the speed loop (2 Hz)")),
    "design_efficiency_point": dict(value="w_m = 0, tau_out = tau_N", reason=(
        "the speed-loop plant gain uses f0 = f(0, tau_N) = 0.874 (Table 3 coefficients), the "
        "efficiency at rated torque; f at 0 torque is 0.15")),
    "sample_period_s": dict(value=1e-4, reason="10 kHz on the MicroLabBox (Sec. 3.2)"),
    "clutch_update_period_s": dict(value=1e-2, reason=(
        "the clutch is not switched during an experiment; a 100 Hz clutch update costs fewer "
        "simulation events than 10 kHz and gives the same trajectories")),
    "end_stops_rad": dict(value=(np.radians(-40.0), np.radians(80.0)), reason=(
        "120 deg swivel range of the exoskeleton version (Sec. 2.2), placed around the 20 deg "
        "mean of the hip reference (Table 4 spans -8.5..57.6 deg)")),
    "end_stop_stiffness": dict(value=1.0e4, reason="stiff stop [N m/rad], not in the paper"),
    "end_stop_damping": dict(value=50.0, reason="[N m s/rad], not in the paper"),
    "ilc": dict(value=dict(l0=0.5, l1=0.5, gamma=0.0, sample_period="T_gait/N ~ 1 ms"), reason=(
        "the paper gives the form of L(q) = l0 + l1 q and of the forgetting factor but no "
        "values; l0 + l1 = 1 inverts the cascade's unit DC gain, gamma = 0 (the paper's Q "
        "filter is neglected too); learning at ~1 kHz (the learned input is smooth)")),
    "motor_damping_unit": dict(value="N m s/rad", reason=(
        "Table 3 prints 'Nm/rad'; eq. (1) multiplies d by the motor speed")),
}


# ---------------------------------------------------------------------------- Table 3, Sec. 4

# Table 3. The table gives the motor damping constant d = 1.5e-5 in "Nm/rad", but eq. (1)
# multiplies it by the motor speed, so its unit is N m s/rad (ASSUMPTIONS["motor_damping_unit"]).
# J_g = 1.93e-5 kg m^2 is applied on the output side as in the paper.
PENZLIN_2019_HARMONIC_DRIVE = HarmonicDriveParams(
    ratio=50.0, rated_torque=25.0,
    k0=1.019, k1=-0.00765, k2=-0.849, k3=1.758,
    a0=0.8776, a1=-0.0008136, a2=1.933e-6, a3=-2.289e-9,
    gearbox_inertia=1.93e-5, rotor_inertia=5.300e-4, motor_damping=1.5e-5)

# Table 3: C_tau = 0.136 N m/A, C_omega = 7.35 rad/(V s), R_m = 0.29 Ohm, L_m = 0.369e-3 H (EC90
# flat); Section 4: over-current limited to 8 A (twice nominal) in the step experiment. Assumed
# (ASSUMPTIONS): supply 48 V, current-loop bandwidth 2 kHz -> kp = 4.637 V/A, ki = 3644 V/(A s).
PENZLIN_2019_DRIVE = CurrentDriveParams.designed(
    torque_constant=0.136,
    speed_constant=7.35,
    resistance=0.29,
    inductance=0.369e-3,
    current_limit=8.0,
    supply_voltage=ASSUMPTIONS["supply_voltage_v"]["value"],
    bandwidth_hz=ASSUMPTIONS["current_loop_bandwidth_hz"]["value"],
)

#: Table 3: K_PE = 30 N m/rad, phi_eq = 0.35 rad (fixed-equilibrium mode); the clutch updated at
#: the 10 kHz controller rate (Sec. 3.2).
PENZLIN_2019_PE = ClutchedSpringParams(stiffness=30.0, update_period=1e-4,
                                       fixed_equilibrium=0.35, initial_equilibrium=0.35)

PENZLIN_2019_LOAD_INERTIA = 0.8
"""J_Load [kg m^2], Table 3 of Penzlin et al. 2019 (= m l^2 with m = 5 kg, l = 0.4 m)."""
PENZLIN_2019_LOAD_MASS = 5.0
"""m [kg], pendulum (dumbbell disc) mass, Table 3 / Section 4 of Penzlin et al. 2019."""
PENZLIN_2019_LOAD_ARM = 0.4
"""l [m], pendulum lever arm, Section 4 of Penzlin et al. 2019."""

#: Table 3 / Sec. 4: m = 5 kg, l = 0.4 m, g = 9.81, J_Load = 0.8 kg m^2 (= m l^2, a point mass).
PENZLIN_2019_PENDULUM = PendulumParams(mass=PENZLIN_2019_LOAD_MASS, length=PENZLIN_2019_LOAD_ARM,
                                       g=9.81)

# ---------------------------------------------------------------------------------- Table 4

PENZLIN_2019_HIP_FOURIER = FourierReference.from_degrees(
    frequencies_hz=(0.0, 0.47, 0.95, 1.42, 1.90, 2.37, 2.85),
    magnitudes_deg=(19.77, 24.47, 14.84, 5.53, 0.33, 1.16, 0.80),
    phases_deg=(0.0, -39.16, -88.16, 88.64, 61.51, 90.33, 29.73),
)
"""Hip reference of Penzlin et al., "Design and Analysis of a Clutched Parallel Elastic Actuator",
Actuators (2019), Table 4 (for eq. (12)), read as follows:

* row "Frequency f_i" in Hz; column i = 0 is printed as "shift" and read as ``f_0 = 0`` (the
  constant offset term of the sum from ``i = 0``);
* row "Magnitude m_i" in degrees of hip angle (converted to rad here), m_0 = 19.77 deg offset;
* row "Phase shift dphi_i" in degrees (converted to rad), added inside the cosine as printed.

The frequencies are the rounded harmonics ``n f_1`` (n = 1..6) of a gait frequency between
0.4742 and 0.4750 Hz (intersection of ``f_i / n`` +- the 0.005 Hz rounding); as printed they are
not exact multiples of 0.47 Hz, so this table is only approximately periodic over 1/f_1 = 2.128 s.
:func:`harmonic_fourier_table` gives the exactly periodic version (f_1 = 0.47451 Hz, T = 2.1074 s).
With this literal reading the angle spans -7.8 to 57.6 deg over [0, 1/0.47 s] (harmonic
version: -8.5 to 57.6 deg, mean 19.77 deg) and the angular velocity -2.8 to 2.5 rad/s.
"""

#: The hip reference the runs use: Table 4 made exactly periodic
#: (:func:`~drake_actuators.control.reference.harmonic_fourier_table`, T = 2.107 s).
GAIT_TABLE = harmonic_fourier_table(PENZLIN_2019_HIP_FOURIER)
#: Its gait period [s].
T_GAIT = gait_period(GAIT_TABLE)

# ---------------------------------------------------------------------------- the CPEA preset


def _ilc_params() -> ILCParams:
    """The serial ILC of Fig. 7 on the gait period, learning at ~1 kHz (ASSUMPTIONS["ilc"])."""
    a = ASSUMPTIONS["ilc"]["value"]
    n = int(round(T_GAIT / 1e-3))
    return ILCParams(samples_per_cycle=n, sample_period=T_GAIT / n, l0=a["l0"], l1=a["l1"],
                     gamma=a["gamma"])


#: The learning controller of :data:`PENZLIN_2019_CPEA` (ASSUMPTIONS["ilc"] on :data:`T_GAIT`).
PENZLIN_2019_ILC = _ilc_params()


def _cpea_params() -> CPEAParams:
    lo, hi = ASSUMPTIONS["end_stops_rad"]["value"]
    return CPEAParams(
        drive=PENZLIN_2019_DRIVE,
        gear=PENZLIN_2019_HARMONIC_DRIVE,
        spring=dataclasses.replace(PENZLIN_2019_PE, initially_engaged=True,
                                   update_period=ASSUMPTIONS["clutch_update_period_s"]["value"]),
        pendulum=PENZLIN_2019_PENDULUM,
        end_stops=EndStopParams(lower=lo, upper=hi,
                                stiffness=ASSUMPTIONS["end_stop_stiffness"]["value"],
                                damping=ASSUMPTIONS["end_stop_damping"]["value"]),
        gains=design_cascade_gains(
            PENZLIN_2019_HARMONIC_DRIVE, PENZLIN_2019_DRIVE,
            PENZLIN_2019_PENDULUM.effective_inertia,
            speed_crossover_hz=ASSUMPTIONS["speed_crossover_hz"]["value"],
            zero_ratio=ASSUMPTIONS["speed_pi_zero_ratio"]["value"],
            position_ratio=ASSUMPTIONS["position_ratio"]["value"]),
        sample_period=ASSUMPTIONS["sample_period_s"]["value"],
        ilc=PENZLIN_2019_ILC)


#: Table 3 + Sec. 4 with :data:`ASSUMPTIONS`; gains from
#: :func:`~diagrams.cpea.design_cascade_gains`, the ILC :data:`PENZLIN_2019_ILC`.
PENZLIN_2019_CPEA = _cpea_params()

# ---------------------------------------------------------------------------- stated values

#: Table 5: the ILC RMSE [deg] of iterations 1..7.
TABLE5 = (6.48, 2.49, 1.65, 1.01, 0.53, 0.38, 0.26)

#: The values the paper states that the report compares with (or quotes).
STATED = dict(
    fig12_settling_time=0.6,         # s, Fig. 12 / Sec. 5: the 20 deg step reaches the set point
    # A, Fig. 12 / Sec. 5: the peak current, at the 8 A limit (the drive's, Sec. 4)
    fig12_current_limit=PENZLIN_2019_DRIVE.current_limit,
    table5_rmse=TABLE5,              # deg, Table 5
    fig13_equal_tracking=1.0,        # -, Fig. 13 / Sec. 5: the same RMSE with and without spring
    # Figs. 13-15 / Sec. 5, per configuration: peak current [A], peak and RMS electrical power
    # [W], energy per gait cycle [Ws]
    fig13_15=dict(rigid=dict(cur=7.0, peak=94.7, rms=26.9, en=18.4),
                  engaged=dict(cur=5.2, peak=71.1, rms=19.1, en=14.9)),
    # Fig. 15: reduction by the spring [%]
    fig15_reduction=dict(peak_current=25.7, peak=24.0, rms=29.0, energy=19.0),
    # N m/rad, eq. (13) / Fig. 8: the fit gave the spring chosen, K_PE of Table 3
    eq13_spring_rate=PENZLIN_2019_PE.stiffness,
    eq13_equilibrium=20.0,           # deg, eq. (13) / Fig. 8
    # R^2 of the paper's eq. (13) fit on its (unpublished) motion-lab hip torques: stated, not a
    # claim (the data are not available to fit)
    eq13_r2=0.606,
    # Sec. 5: "the angle discretization during the experiment was 0.11 deg" (one encoder count)
    angle_resolution_deg=0.11,
)

# ---------------------------------------------------------------------------- set-ups

#: Protocol choices the paper leaves open (fixed before computing; none tuned).
PROTOCOL = dict(
    step_deg=20.0,               # Fig. 12: 20 deg step from rest hanging (0 deg), no spring
    step_t_final=1.0,            # s
    settle_band=0.02,            # "reached the set point": inside +-2 % of the step for good
    cycles=7,                    # Table 5: 7 ILC iterations = 7 gait cycles
    evaluation_cycle=7,          # Figs. 13-15 compared on the last (learned) cycle
    energy="positive part of the electrical power (no recuperation into the supply)",
    start="on the reference at t = 0 (its angle and speed), speed integral and ILC input 0",
    log_period=1e-3,             # s
    integrator=("runge_kutta2, fixed 1e-4 s step (the 10 kHz controller sample); vs runge_kutta3 "
                "at accuracy 1e-8 on a 20 deg step: angle within 1.3e-5 rad, current 0.07 A, "
                "electrical power 1.1 W (transients), at 1/40 of the cost"),
    reference_input="cubic Hermite of eq. (12) at 0.5 ms (C++ TrajectorySource, error < 1e-9 rad)",
    end_stops="left out of the gait runs for speed; the run checks the angle stays inside them",
    # Table 5 needs the unstated learning function L(q): the rows are also computed with the
    # documented L scaled by the one of these scales whose iterations came closest to Table 5
    # (7-cycle rigid runs, RMSE per cycle [deg]: 0.5: 6.27 4.11 2.44 1.51 0.98 0.66 0.46;
    # 0.7: 6.27 3.38 1.62 0.91 0.56 0.36 0.26; 0.8: 6.27 3.10 1.42 0.80 0.47 0.32 0.25;
    # 1: 6.27 2.81 1.43 0.73 0.42 0.33 0.26; Table 5: 6.48 2.49 1.65 1.01 0.53 0.38 0.26)
    ilc_scales_tried=(0.5, 0.7, 0.8, 1.0),
    # iteration 2 with other learning functions (l0, l1) of L(q) = l0 + l1 q (2-cycle rigid
    # runs, Workspace.first_learning_steps; the first update u_1 = L e_0 does not see gamma):
    # the documented (0.5, 0.5) scaled by 1.2, each term alone, and l1 alone raised
    ilc_first_step_variants=((0.6, 0.6), (0.0, 1.0), (1.0, 0.0), (0.0, 1.3)),
    ilc_trial_scale=0.7,
)


def step_diagram():
    """Fig. 12's set-up: the rigid CPEA (spring removed) under the sampled cascade; the step is
    ``PROTOCOL["step_deg"]`` from rest hanging (0 deg) for ``PROTOCOL["step_t_final"]``."""
    return build_cpea("rigid", "sampled", params=PENZLIN_2019_CPEA)


def gait_params(learning_scale: float = 1.0, learning=None) -> CPEAParams:
    """:data:`PENZLIN_2019_CPEA` with the learning function L(q) of ASSUMPTIONS["ilc"] scaled by
    ``learning_scale`` (1: the documented L), or replaced by L(q) = l0 + l1 q with ``learning =
    (l0, l1)`` (then ``learning_scale`` must be 1)."""
    if learning is not None and learning_scale != 1.0:
        raise ValueError(f"gait_params: learning = {learning!r} and learning_scale = "
                         f"{learning_scale!r} given together; give one")
    if learning_scale == 1.0 and learning is None:
        return PENZLIN_2019_CPEA
    ilc = PENZLIN_2019_ILC
    l0, l1 = ((learning_scale * ilc.l0, learning_scale * ilc.l1) if learning is None
              else (float(learning[0]), float(learning[1])))
    return PENZLIN_2019_CPEA.replace(ilc=dataclasses.replace(ilc, l0=l0, l1=l1))


def gait_diagram(config: str, learning_scale: float = 1.0, learning=None):
    """The set-up of Table 5 and Figs. 13-15: the CPEA of ``config`` ("rigid"/"engaged") under the
    ILC and the sampled cascade, without the end stops (PROTOCOL["end_stops"]), with the learning
    function of :func:`gait_params`."""
    return build_cpea(config, "ilc", end_stops=False,
                      params=gait_params(learning_scale, learning))


def gait_reference(t_end: float):
    """The gait runs' ``angle_reference``: eq. (12) on :data:`GAIT_TABLE` as a cubic Hermite at
    0.5 ms knots up to ``t_end`` (PROTOCOL["reference_input"])."""
    from pydrake.trajectories import PiecewisePolynomial
    tk = np.arange(0.0, t_end + 2e-3, 5e-4)
    return PiecewisePolynomial.CubicHermite(tk, fourier_angle(tk, GAIT_TABLE)[None, :],
                                            fourier_derivatives(tk, GAIT_TABLE, 1)[None, :])


def gait_initial_state() -> dict:
    """The gait runs start on the reference at t = 0 (its angle and speed; PROTOCOL["start"])."""
    return {"geared_drive": [fourier_angle(0.0, GAIT_TABLE),
                             fourier_derivatives(0.0, GAIT_TABLE, 1)]}
