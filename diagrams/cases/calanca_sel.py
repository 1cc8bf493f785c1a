"""Case: Calanca, Dimo, Vicario, Fiorini, Serpelloni, Legnani, "Introducing Series Elastic Links for
Affordable Torque-Controlled Robots", IEEE Robotics and Automation Letters.

Every number the paper states (Table I, the tube of Section IV, the gains and the control rate of
Sections IV-V) or that we assume for it (:data:`ASSUMPTIONS`), the one adopted reading of its
ambiguous gain D (:data:`READINGS`), the presets of :func:`diagrams.sel.build_sel`
(:data:`CALANCA_SEL`, :data:`CALANCA_SEA`) and the set-ups the report, the benchmark, the design
studies and the notebooks build (:data:`PROTOCOL`, :func:`preset`, :func:`variant`,
:func:`sea_on_multibody`). The builders are in :mod:`diagrams.sel` and :mod:`diagrams.multibody`;
the claims and their comparisons are the reproduction report's (its module of this paper key).

The tube of Section IV (:data:`CALANCA_SEL_TUBE`)
-------------------------------------------------
PVC, ``D = 20 mm``, ``d = 19 mm``, ``L = 350 mm``, E "about 3 GPa"; eq. (6) ``k_eq = 3 E I / L``
(:class:`~drake_actuators.mechanical.elastic_link.HollowTubeLinkParams`). Reported as computed,
not adjusted:

* with ``R = D/2 = 10 mm``, ``r = d/2 = 9.5 mm`` (radii): ``I = 1.457e-9 m^4`` and eq. (6) gives
  ``k_eq = 37.5 N m/rad`` -- 0.37 x the paper's "range of 100 Nm/rad" and the identified
  ``k_eq = 102 N m/rad`` of Table I (E would have to be 8.2 GPa to give 102);
* reading the printed diameters ``D, d`` as the radii ``R, r`` (``R = 20 mm``, ``r = 19 mm``):
  ``I = 2.331e-8 m^4`` and ``k_eq = 599 N m/rad`` (5.9 x 102).

Neither reading reproduces 102 N m/rad; the model takes ``k_eq`` from Table I. With the assumed
PVC density 1380 kg/m^3 the tube weighs 14.8 g and its inertia about the root, ``m L^2/3``, is
``6.04e-4 kg m^2`` -- 2.0 x the identified plastic-link inertia ``J_PL = 0.295e-3 kg m^2``.

The gain D of Table I (:data:`READINGS`)
----------------------------------------
Table I prints ``P = 4, D = 8`` without units. Eq. (10) needs ``D`` in seconds. Read as
``D = 8 s`` it is not a usable gain on the paper's hardware (J_m = 20.6e-3 kg m^2, k = 102 N m/rad,
locked link, ``J_m s^2 + D k s + (P + 1) k``):

* continuous closed loop: poles -0.625 and -3.96e4 rad/s (damping ratio 126): a dominant time
  constant of 1.6 s, i.e. a 10-90 % rise time of about 3.5 s;
* sampled at 3 kHz, even without delay, the derivative loop has the per-sample gain
  ``D k T / J_m = 13.2 > 2``: the exact sampled closed loop is unstable (eigenvalue near -12).

Read as ``D = 8 ms = 8e-3 s`` the same loop has poles -19.8 +- 156j rad/s (25 Hz, damping ratio
0.126), and the sampled 3 kHz loop is stable with 0 or 1 sample of delay; ``D k = 0.82 N m s/rad``
is then the dominant damping of the loop (the motor's own viscous friction is ~0.05 N m s/rad,
``ASSUMPTIONS["motor_viscous_damping"]``), which is what makes ``P = 4`` stable at 3 kHz at all
(Proposition 3 with ``d_m`` alone would allow ``P < 1.5``, see :mod:`analysis.stability`). A third
reading, ``D`` per sample of a backward difference (``D_s = 8 T = 2.7e-3 s``), is also
dimensionally possible; it gives damping ratio 0.04. The adopted reading is ``D = 8e-3 s``
(:data:`CALANCA_SEL_GAINS`, the presets' gains) -- chosen on units, closed-loop stability of the
sampled loop and damping, not on the paper's plots; the others are data in :data:`READINGS`.

The motor viscous damping d_m
-----------------------------
``d_m`` is not in Table I. ``ASSUMPTIONS["motor_viscous_damping"]`` = 0.05 N m s/rad is an
order-of-magnitude estimate for a current-driven geared DC motor (current control removes the
back-EMF damping): J_m = 20.6e-3 kg m^2 reflected from a rotor of ~2e-6 kg m^2 means a reduction
of ~100; a small DC motor's no-load friction (~1.5 mN m at ~800 rad/s, i.e. ~2e-6 N m s/rad at the
rotor) reflects to ~0.02 N m s/rad, plus the gearbox's speed-dependent losses: 0.02-0.1, take 0.05.

The plastic-link damping d_l
----------------------------
``ASSUMPTIONS["link_damping"]`` = 0.01 N m s/rad (the paper gives none; it mentions "the inherent
damping of plastic materials"). As a structural loss factor, d_l = eta k / omega: eta ~ 0.02
(rigid PVC, 0.01-0.05) at omega = 2 pi 32 Hz (the ~10 ms rise time of Experiment 1) with
k = 102 N m/rad gives 0.01. Its time constant d_l/k_eq = 0.098 ms is 3.4 x shorter than the
0.33 ms control period (3 kHz) and about that of the 1.5 kHz strain-gauge filter (0.11 ms), so the
controller cannot see it; it only makes the massless tip well posed.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields

import numpy as np

from diagrams.multibody import SEA_LINK_SDF, build_sea_on_multibody
from diagrams.sel import SELParams
from drake_actuators.control.force_control import PDForceGains
from drake_actuators.mechanical.contact import ContactParams
from drake_actuators.mechanical.elastic_link import HollowTubeLinkParams, SeriesElasticLinkParams
from drake_actuators.mechanical.rotary import RotaryInertiaParams, TorsionalSpringDamperParams

__all__ = ["PAPER", "CalancaTableI", "CALANCA_SEL_TABLE_I", "CALANCA_SEL_TUBE", "STATED",
           "CALANCA_CONTROL_PERIOD", "CALANCA_IMPEDANCE_STIFFNESS", "CALANCA_IMPEDANCE_INNER_GAINS",
           "ASSUMPTIONS", "READINGS", "CALANCA_SEL_GAINS", "CALANCA_SEL", "CALANCA_SEA", "PRESETS",
           "PROTOCOL", "preset", "variant", "sea_on_multibody"]

#: The paper key (the reproduction report's registry names the papers by it).
PAPER = "calanca_sel"


# --------------------------------------------------------------------------- stated
@dataclass(frozen=True)
class CalancaTableI:
    """Table I ("Parameters") of the paper; also readable as ``CALANCA_SEL_TABLE_I["k_eq"]``.

    Attributes
    ----------
    J_m : float
        Motor and drive-train inertia [kg m^2].
    J_DT : float
        Drive-train inertia [kg m^2].
    J_RL : float
        Rigid link (RL) inertia [kg m^2].
    J_RLFS : float
        RL with force-sensor support [kg m^2].
    J_PL : float
        Plastic link inertia [kg m^2].
    k_eq : float
        SEL stiffness [N m/rad].
    k_sea : float
        SEA stiffness k [N m/rad] (Table I "SEA stiffness").
    P : float
        Proportional gain of eq. (10) [-] (torque in, torque out).
    D : float
        Derivative gain of eq. (10) as printed (no unit): it multiplies d(tau_s)/dt, so it is in
        [s]; the adopted reading is in :data:`READINGS`.
    """

    J_m: float = 20.6e-3
    J_DT: float = 0.26e-3
    J_RL: float = 4.4e-3
    J_RLFS: float = 10.6e-3
    J_PL: float = 0.295e-3
    k_eq: float = 102.0
    k_sea: float = 78.0
    P: float = 4.0
    D: float = 8.0

    def __getitem__(self, key: str) -> float:
        if key not in self.keys():
            raise KeyError(f"CalancaTableI has no entry {key!r}; entries: {self.keys()}")
        return getattr(self, key)

    def keys(self):
        return [f.name for f in fields(self)]


#: Table I of the paper.
CALANCA_SEL_TABLE_I = CalancaTableI()

#: Section IV: PVC tube D = 20 mm, d = 19 mm, L = 350 mm, E "about 3 GPa". The density
#: 1380 kg/m^3 (rigid PVC) is **assumed** (the paper gives none). Eq. (6) gives
#: k_eq = 37.5 N m/rad for it (not the identified 102; see the module docstring).
CALANCA_SEL_TUBE = HollowTubeLinkParams(outer_diameter=0.020, inner_diameter=0.019, length=0.350,
                                        youngs_modulus=3.0e9, density=1380.0)

#: The paper's quantitative statements besides Table I (the report's published values; its
#: qualitative claims' thresholds are the report's own). Units: N m/rad, s, %, kg m^2.
STATED = dict(
    k_eq_range=100.0,                                   # Sec. IV: "in the range of 100 Nm/rad"
    exp1_rise_time={"sel": 0.010, "sea": 0.009},        # Sec. V-A, Fig. 5 [s]
    exp1_static_error={"sel": 3.5, "sea": 5.0},         # Sec. V-A, Fig. 5 [%]
    exp3_apparent_inertia_model={"sel": 4.16e-3, "sea": 14.8e-3},  # Sec. III eqs. (8)-(9), as printed
    exp3_apparent_inertia={"sel": 4.13e-3, "sea": 14.4e-3},        # Sec. V-C, Fig. 7, identified
)

#: Control period [s]: the 3 kHz PC/EtherCAT loop (Sec. IV).
CALANCA_CONTROL_PERIOD = 1.0 / 3000.0

#: k_des [N m/rad] of Experiment 2 (Sec. V-B).
CALANCA_IMPEDANCE_STIFFNESS = 2.0

#: Inner force loop of Experiment 2 (Sec. V-B): P = 2, D = 0.
CALANCA_IMPEDANCE_INNER_GAINS = PDForceGains(p=2.0, d=0.0)


# --------------------------------------------------------------------------- assumed
#: The values the paper leaves out, and what we use (one place).
ASSUMPTIONS = {
    "motor_viscous_damping": dict(value=0.05, reason=(
        "d_m of eq. (15) is not in Table I; 0.05 N m s/rad, a geared motor's viscous loss "
        "(J_m/d_m = 0.4 s mechanical time constant). It sets the Proposition 3 bound d_m/(k T).")),
    "link_damping": dict(value=0.01, reason=(
        "plastic-link internal damping d_l (the paper notes 'the inherent damping of plastic "
        "materials' but gives no value): d_l/k_eq = 0.1 ms, below the 0.33 ms control period; it "
        "makes the massless tip well posed")),
    "sea_spring_damping": dict(value=0.0, reason="Table I gives none; the SEA spring is ideal"),
    "surface_stiffness": dict(value=1.2e5, reason=(
        "the 'stiff environment' / 'metal surface' is not characterised: a 1e6 N/m contact at the "
        "0.35 m link tip, 1e6 x 0.35^2 = 1.2e5 N m/rad")),
    "surface_damping": dict(value=5.0, reason=(
        "contact damping ratio about 0.1 against the SEA link inertia: 2 x 0.1 x sqrt(1.2e5 x "
        "10.6e-3) = 7 N m s/rad, rounded to 5")),
    "control_period": dict(value=CALANCA_CONTROL_PERIOD,
                           reason="'The control process runs ... at 3 kHz'"),
    "delay_steps": dict(value=1, reason=(
        "one sample of computation/communication delay (EtherCAT at the control rate)")),
    "gravity": dict(value=0.0, reason="g(q) of eq. (11): the set-up is taken as horizontal"),
    "derivative_gain_unit": dict(value=1e-3, table="D = 8 (no unit)", reason=(
        "eq. (10) needs D in seconds; D = 8 s gives zeta = 126 and a 3.6 s rise on the locked "
        "SEL and is unstable when sampled at 3 kHz (D k T / J = 13 > 2); D = 8 ms gives a 25 Hz, "
        "zeta = 0.13 loop with an ~8 ms rise: D is read in ms (analysis and the other readings "
        "in diagrams.cases.calanca_sel: READINGS)")),
    "free_surface_angle": dict(value=10.0, reason="a surface at 10 rad is never reached: free link"),
}

_T = CALANCA_SEL_TABLE_I

#: One reading per printed number: Table I's unit-less D (see the module docstring).
READINGS = {
    "D": dict(
        printed="D = 8 (no unit)", unit="s",
        adopted=_T.D * ASSUMPTIONS["derivative_gain_unit"]["value"],
        alternatives={"seconds": _T.D, "per_sample": _T.D * CALANCA_CONTROL_PERIOD},
        reason=("read in ms: as seconds the locked loop has zeta = 126 and its 3 kHz sampled form "
                "is unstable (D k T / J = 13 > 2); per sample of a backward difference it has "
                "zeta = 0.04; in ms a 25 Hz, zeta = 0.13 loop (module docstring)")),
}

#: Table I's torque-loop gains with the adopted reading of D: P = 4, D = 8e-3 s.
CALANCA_SEL_GAINS = PDForceGains(_T.P, READINGS["D"]["adopted"])


# --------------------------------------------------------------------------- presets
_CONTACT = ContactParams(stiffness=ASSUMPTIONS["surface_stiffness"]["value"],
                         damping=ASSUMPTIONS["surface_damping"]["value"])

#: Table I, SEL configuration.
CALANCA_SEL = SELParams(
    config="sel",
    motor=RotaryInertiaParams(inertia=_T["J_m"] + _T["J_DT"],
                              viscous_damping=ASSUMPTIONS["motor_viscous_damping"]["value"]),
    link=SeriesElasticLinkParams(stiffness=_T["k_eq"],
                                 link_damping=ASSUMPTIONS["link_damping"]["value"],
                                 contact=_CONTACT),
    sea_spring=TorsionalSpringDamperParams(stiffness=_T["k_sea"],
                                           damping=ASSUMPTIONS["sea_spring_damping"]["value"]),
    sea_link=RotaryInertiaParams(inertia=_T["J_RLFS"]),
    gains=CALANCA_SEL_GAINS,
    impedance_stiffness=CALANCA_IMPEDANCE_STIFFNESS,
    impedance_inner_gains=CALANCA_IMPEDANCE_INNER_GAINS,
    control_period=ASSUMPTIONS["control_period"]["value"],
    delay_steps=ASSUMPTIONS["delay_steps"]["value"],
)

#: Table I, SEA configuration (rigid link with the force-sensor support, J_RLFS).
CALANCA_SEA = CALANCA_SEL.replace(config="sea")

#: The two set-ups by configuration.
PRESETS = {"sel": CALANCA_SEL, "sea": CALANCA_SEA}


# --------------------------------------------------------------------------- set-ups
#: Experiment protocols (the paper describes them qualitatively; assumed here, not tuned).
PROTOCOL = dict(
    exp1_step=1.0,            # N m torque reference step, link resting on the surface (angle 0)
    exp1_t_step=0.05,         # s
    exp1_t_final=0.8,         # s (settled: the contact loop is ~25 Hz, zeta ~0.13)
    exp1_rise_window=0.15,    # s after the step of the stiffness variants of the rise time
    # variants of the Experiment 1 step, each run by the report (Workspace.exp1_rise): samples
    # of delay and surface stiffnesses [N m/rad] instead of the assumed 1 and 1.2e5
    exp1_delays=(0, 2, 3),
    exp1_surfaces=(300.0, 1000.0, 3000.0),
    # the motor damping d_m's range read jointly (ASSUMPTIONS: 0.05 N m s/rad assumed): a
    # tenth to ten times it
    reading_motor_damping=(0.005, 0.5),
    exp2_surface=0.05,        # rad, surface position
    exp2_amplitude=0.25,      # rad, amplitude of the sinusoidal equilibrium angle q_ref
    exp2_frequency=0.5,       # Hz
    exp2_t_final=1.2,         # s (one impact and the release)
    exp3_amplitude=0.05,      # N m, smooth "manual" perturbation: sum of sines
    exp3_frequencies=(1.5, 2.7, 4.1),  # Hz
    exp3_t_final=2.0,         # s
    grid_P=(0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0),
    grid_T=(1.0 / 1000.0, 1.0 / 3000.0, 1.0 / 10000.0),
    grid_h=tuple(np.logspace(0, 6, 13)),
)


def preset(config: str) -> SELParams:
    """:data:`CALANCA_SEL` (``config="sel"``) or :data:`CALANCA_SEA` (any other)."""
    return CALANCA_SEL if config == "sel" else CALANCA_SEA


def variant(config: str, stiffness=None, delay_steps=None, surface_stiffness=None,
            link_inertia=None, motor_damping=None) -> SELParams:
    """The preset of ``config`` with one or more of Table I's / the assumptions' values changed:
    the series stiffness (k_eq of the SEL, k of the SEA) ``stiffness`` [N m/rad], the samples of
    delay ``delay_steps``, the surface's contact stiffness ``surface_stiffness`` [N m/rad], the
    SEA's rigid link inertia ``link_inertia`` [kg m^2], the motor-side viscous damping d_m
    ``motor_damping`` [N m s/rad] (None: unchanged)."""
    dc = dataclasses
    p = preset(config)
    if stiffness is not None:
        p = (p.replace(link=dc.replace(p.link, stiffness=float(stiffness))) if config == "sel"
             else p.replace(sea_spring=dc.replace(p.sea_spring, stiffness=float(stiffness))))
    if delay_steps is not None:
        p = p.replace(delay_steps=int(delay_steps))
    if surface_stiffness is not None:
        p = p.replace(link=dc.replace(p.link, contact=dc.replace(
            p.link.contact, stiffness=float(surface_stiffness))))
    if motor_damping is not None:
        p = p.replace(motor=dc.replace(p.motor, viscous_damping=float(motor_damping)))
    if link_inertia is not None:
        if config != "sea":
            raise ValueError(f"link_inertia is the SEA's rigid link; config = {config!r}")
        p = p.replace(sea_link=dc.replace(p.sea_link, inertia=float(link_inertia)))
    return p


def sea_on_multibody(controller: str = "force", form: str = "continuous",
                     feedforward: bool = False):
    """The SEA of :data:`CALANCA_SEA` on the joint of ``diagrams/models/sea_link.sdf`` (Table I's
    J_RLFS about a vertical axis): :func:`diagrams.multibody.build_sea_on_multibody` with this
    case's parameters and model."""
    return build_sea_on_multibody(CALANCA_SEA, controller, form, feedforward,
                                  model=SEA_LINK_SDF, joint_name="link_joint")
