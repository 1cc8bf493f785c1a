"""Power-and-force-limiting (PFL) assessment of a transient contact after ISO/TS 15066:2016.

ISO/TS 15066:2016 "Robots and robotic devices -- Collaborative robots", clause 5.5.5 (power and
force limiting) and its Annex A, models a transient contact as the robot's effective mass m_R
hitting a body region of effective mass m_H through the region's effective spring constant k.
With the reduced mass

    mu = (1/m_H + 1/m_R)^-1                                     (Annex A, two-body model)

the kinetic energy of the relative motion, E = mu v_rel^2 / 2, is stored in the spring at the
force peak, E = F^2 / (2 k); so the force a speed produces, and the speed a force limit allows, are

    F(v_rel) = v_rel sqrt(mu k),     v_rel,max = F_max / sqrt(mu k).

The robot's effective mass for a whole arm is m_R = M/2 + m_L (M the total mass of the moving
parts, m_L the effective payload); for one revolute joint of inertia I about its axis hitting at
radius L it is I / L^2 (:func:`effective_mass_of_joint`), which is what the one-joint arm of
"Actuators for Improving Robotic Arm Safety While Maintaining Performance: A Comparison Study"
presents at its end effector.

A **covering** (foam of stiffness k_c, thickness d, incompressible below d_min) in series with the
body region gives the two-slope force-deflection law of that paper's eqs. (24)-(26): stiffness
k_s = k k_c / (k + k_c) until the foam bottoms out at the force F_b = k_c (d - d_min), then k.
The energy stored at a force F is then

    E(F) = F^2 / (2 k_s)                           F <= F_b
         = F_b^2 / (2 k_s) + (F^2 - F_b^2) / (2 k)  F >  F_b

and v_rel,max = sqrt(2 E(F_max) / mu): without a covering (or with d = d_min) it is the standard's
relation above. This is the same physics as the simulation's contact law, minus the controller: a
simulated MIF above ``force_at_speed`` means the actuator keeps pushing during the contact (an
energy input the two-body model has not got); below it, the arm's own compliance or friction takes
part of the energy.

The region values (:data:`BODY_REGIONS`) are the standard's Table A.2 (maximum permissible
quasi-static contact force) and Table A.3 (effective spring constant and effective mass of the
body model), transcribed into one table here; check them against your copy of the standard before
relying on them. The skull/forehead row agrees with the head values the arm-safety paper uses
(130 N limit, 150 kN/m, 4.4 kg; a test checks this). ISO/TS 15066 permits a transient-contact force
above the quasi-static value for some regions (Table A.2's notes); ``transient_factor`` (default 1,
the quasi-static value, as the arm-safety paper applies 130 N) is the caller's choice, never
applied silently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["BodyRegion", "BODY_REGIONS", "ISO_TS_15066", "Covering", "PFLAssessment",
           "body_region", "reduced_mass", "effective_robot_mass", "effective_mass_of_joint",
           "stored_energy", "force_from_energy", "max_permissible_speed", "assess_transient_contact"]

ISO_TS_15066 = ('ISO/TS 15066:2016, "Robots and robotic devices -- Collaborative robots", clause '
                '5.5.5 (power and force limiting) and Annex A (Tables A.2 and A.3, transfer of '
                'energy in transient contact)')


@dataclass(frozen=True)
class BodyRegion:
    """One body region of ISO/TS 15066 Annex A.

    ``max_force`` [N]: maximum permissible quasi-static contact force (Table A.2);
    ``spring_constant`` [N/m]: effective spring constant k (Table A.3, given there in N/mm);
    ``effective_mass`` [kg]: effective mass m_H of the body region (Table A.3).
    """

    name: str
    max_force: float
    spring_constant: float
    effective_mass: float


def _region(name, force, k_n_per_mm, mass):
    return BodyRegion(name, float(force), 1e3 * k_n_per_mm, float(mass))


#: ISO/TS 15066:2016 Annex A, Table A.2 (quasi-static force limit) and Table A.3 (k, m_H).
BODY_REGIONS = {r.name: r for r in (
    _region("skull_forehead", 130, 150, 4.4),
    _region("face", 65, 75, 4.4),
    _region("neck", 150, 50, 1.2),
    _region("back_shoulders", 210, 35, 40.0),
    _region("chest", 140, 25, 40.0),
    _region("abdomen", 110, 10, 40.0),
    _region("pelvis", 180, 25, 40.0),
    _region("upper_arm_elbow", 150, 30, 3.0),
    _region("lower_arm_wrist", 160, 40, 2.0),
    _region("hand_finger", 140, 75, 0.6),
    _region("thigh_knee", 220, 50, 75.0),
    _region("lower_leg", 130, 60, 75.0),
)}


def body_region(region: str | BodyRegion) -> BodyRegion:
    """A :class:`BodyRegion` from itself or its name (a key of :data:`BODY_REGIONS`)."""
    if isinstance(region, BodyRegion):
        return region
    if region not in BODY_REGIONS:
        raise ValueError(f"body region {region!r} is unknown: choose one of {sorted(BODY_REGIONS)} "
                         "or pass a BodyRegion")
    return BODY_REGIONS[region]


def _positive(name, value, allow_inf=False):
    v = float(value)
    if not (v > 0) or (math.isinf(v) and not allow_inf) or math.isnan(v):
        rng = "(0, inf]" if allow_inf else "(0, inf)"
        raise ValueError(f"{name} = {value!r} is not allowed: must be in {rng}")
    return v


def _nonnegative(name, value):
    v = float(value)
    if not (v >= 0) or math.isinf(v):
        raise ValueError(f"{name} = {value!r} is not allowed: must be in [0, inf)")
    return v


def reduced_mass(m_body: float, m_robot: float) -> float:
    """mu = (1/m_H + 1/m_R)^-1 [kg]; either mass may be ``inf`` (a constrained body: mu = m_R)."""
    a = _positive("m_body", m_body, allow_inf=True)
    b = _positive("m_robot", m_robot, allow_inf=True)
    if math.isinf(a) and math.isinf(b):
        raise ValueError("m_body and m_robot are both infinite: the reduced mass is undefined")
    return 1.0 / (1.0 / a + 1.0 / b)


def effective_robot_mass(moving_mass: float, payload: float = 0.0) -> float:
    """ISO/TS 15066 Annex A effective robot mass m_R = M/2 + m_L [kg]."""
    payload = _nonnegative("payload", payload)
    return 0.5 * _positive("moving_mass", moving_mass) + payload


def effective_mass_of_joint(inertia: float, radius: float) -> float:
    """The mass a revolute joint of inertia ``inertia`` [kg m^2] presents at ``radius`` [m]."""
    return _positive("inertia", inertia) / _positive("radius", radius) ** 2


@dataclass(frozen=True)
class Covering:
    """A compliant covering in series with the body region (arm-safety paper eqs. 24-26).

    ``stiffness`` k_c [N/m], ``thickness`` d [m], ``min_thickness`` d_min [m] (fully compressed).
    """

    stiffness: float
    thickness: float
    min_thickness: float = 0.0

    def __post_init__(self):
        _positive("Covering.stiffness", self.stiffness)
        _positive("Covering.thickness", self.thickness)
        if not (0 <= self.min_thickness <= self.thickness):
            raise ValueError(f"Covering.min_thickness = {self.min_thickness!r} is not allowed: "
                             f"must be in [0, thickness = {self.thickness}]")

    def bottoming_force(self) -> float:
        """F_b = k_c (d - d_min) [N]: the contact force at which the covering is fully compressed."""
        return self.stiffness * (self.thickness - self.min_thickness)


def _series(k, covering):
    return k if covering is None else k * covering.stiffness / (k + covering.stiffness)


def stored_energy(force: float, k_body: float, covering: Covering | None = None) -> float:
    """Energy [J] stored in body region (+ covering) when the contact force is ``force`` [N]."""
    f = _nonnegative("force", force)
    k = _positive("k_body", k_body)
    if covering is None:
        return f * f / (2 * k)
    ks, fb = _series(k, covering), covering.bottoming_force()
    if f <= fb:
        return f * f / (2 * ks)
    return fb * fb / (2 * ks) + (f * f - fb * fb) / (2 * k)


def force_from_energy(energy: float, k_body: float, covering: Covering | None = None) -> float:
    """Inverse of :func:`stored_energy`: the peak force [N] when ``energy`` [J] is stored."""
    e = _nonnegative("energy", energy)
    k = _positive("k_body", k_body)
    if covering is None:
        return math.sqrt(2 * k * e)
    ks, fb = _series(k, covering), covering.bottoming_force()
    eb = fb * fb / (2 * ks)
    if e <= eb:
        return math.sqrt(2 * ks * e)
    return math.sqrt(fb * fb + 2 * k * (e - eb))


def max_permissible_speed(max_force: float, mu: float, k_body: float,
                          covering: Covering | None = None) -> float:
    """v_rel,max = sqrt(2 E(F_max) / mu) [m/s]; = F_max / sqrt(mu k) without a covering."""
    return math.sqrt(2 * stored_energy(max_force, k_body, covering) / _positive("mu", mu))


@dataclass(frozen=True)
class PFLAssessment:
    """Result of :func:`assess_transient_contact` (forces in N, energies in J, speeds in m/s)."""

    region: str
    permissible_force: float
    reduced_mass: float
    effective_stiffness: float
    permissible_energy: float
    max_speed: float
    speed: float | None = None
    transferred_energy: float | None = None
    force_at_speed: float | None = None
    impact_force: float | None = None
    passes: bool | None = None
    margin: float | None = None

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def assess_transient_contact(region: str | BodyRegion, robot_mass: float, *,
                             speed: float | None = None, impact_force: float | None = None,
                             covering: Covering | None = None,
                             constrained: bool = False, transient_factor: float = 1.0
                             ) -> PFLAssessment:
    """Assess a transient contact of a robot with a body region (ISO/TS 15066 Annex A).

    Parameters
    ----------
    region : str or BodyRegion
        A key of :data:`BODY_REGIONS` (``"skull_forehead"``, ``"face"``, ...) or a region.
    robot_mass : float
        The robot's effective mass m_R [kg] (:func:`effective_robot_mass`,
        :func:`effective_mass_of_joint`).
    speed : float, optional
        The relative speed at contact [m/s]: gives the transferred energy mu v^2 / 2 and the
        two-body model's peak force at that speed.
    impact_force : float, optional
        A measured or simulated maximum impact force [N] to check against the limit; if given it
        decides ``passes`` (otherwise the model force at ``speed`` does).
    covering : Covering, optional
    constrained : bool
        The body region cannot move (clamped against a fixed surface): m_H = inf, mu = m_R.
    transient_factor : float
        Multiplier on the quasi-static force limit (>= 1) where the standard allows a higher
        transient value; the default 1 applies the quasi-static limit.

    Returns
    -------
    PFLAssessment
        ``margin`` = permissible_force / (checked force) (> 1 passes).
    """
    r = body_region(region)
    if not (float(transient_factor) >= 1.0) or math.isinf(float(transient_factor)):
        raise ValueError(f"transient_factor = {transient_factor!r} is not allowed: must be in "
                         "[1, inf)")
    m_r = _positive("robot_mass", robot_mass)
    mu = reduced_mass(math.inf if constrained else r.effective_mass, m_r)
    f_max = r.max_force * float(transient_factor)
    e_max = stored_energy(f_max, r.spring_constant, covering)
    v_max = math.sqrt(2 * e_max / mu)
    out = dict(region=r.name, permissible_force=f_max, reduced_mass=mu,
               effective_stiffness=_series(r.spring_constant, covering),
               permissible_energy=e_max, max_speed=v_max)
    checked = None
    if speed is not None:
        v = _nonnegative("speed", speed)
        e = 0.5 * mu * v * v
        out.update(speed=v, transferred_energy=e,
                   force_at_speed=force_from_energy(e, r.spring_constant, covering))
        checked = out["force_at_speed"]
    if impact_force is not None:
        fi = _nonnegative("impact_force", impact_force)
        out["impact_force"] = fi
        checked = fi
    if checked is not None:
        out["passes"] = checked <= f_max
        out["margin"] = math.inf if checked == 0 else f_max / checked
    return PFLAssessment(**out)
