"""The benchmark's subjects: :class:`Subject` (one actuator on the common test, see
:mod:`analysis.benchmark`), the registry :data:`SUBJECTS` and the kinds of loop a frequency column
measures (:data:`COLUMN_KINDS`, :data:`KIND_NAMES`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

__all__ = ["Subject", "SUBJECTS", "register_subject", "COLUMN_KINDS", "KIND_NAMES"]

#: The kind of loop each frequency column measures (a subject's ``why_not`` is keyed by these).
COLUMN_KINDS = {
    "bandwidth_hz": "torque_loop", "phase_at_bandwidth_deg": "torque_loop",
    "phase_margin_deg": "torque_loop", "resonance_hz": "torque_loop",
    "current_loop_bandwidth_hz": "current_loop", "current_loop_phase_margin_deg": "current_loop",
    "z_1hz": "zero_force", "z_10hz": "zero_force", "apparent_inertia": "zero_force",
    "z_1hz_joint": "zero_force", "z_10hz_joint": "zero_force",
    "apparent_inertia_joint": "zero_force", "position_bandwidth_hz": "position_loop",
    "z_1hz_position_control": "position_impedance",
    "z_10hz_position_control": "position_impedance",
    "apparent_inertia_position_control": "position_impedance",
}

#: What each kind of loop is, for the notes.
KIND_NAMES = {"torque_loop": "torque/force loop", "current_loop": "drive current loop",
              "zero_force": "zero-force impedance", "position_loop": "position loop",
              "position_impedance": "holding-position impedance"}


@dataclass(frozen=True)
class Subject:
    """One actuator on the common test (see the module docstring).

    Attributes
    ----------
    key, label : str
    source : str
        Where the model comes from (paper title, or "library").
    domain : {"linear", "rotary"}
        Native output: force [N] / position [m], or torque [N m] / angle [rad].
    force_loop, impedance, loop_gain : callables returning python-control LTI systems (or None)
    current_loop, current_loop_gain : callables or None
        A drive's closed current loop (output locked) and its loop gain, for a subject whose
        torque mode is open loop (``current_loop_bandwidth_hz``, never ``bandwidth_hz``).
    why_not : dict
        ``{kind: (word, reason)}`` for the kinds of :data:`COLUMN_KINDS` the subject has no
        (usable) loop of: the word goes in the table's cells (``"no loop"`` is shown as
        ``none``), the reason in its notes.
    zero_force_band : (float, float)
        [Hz] band of the apparent-inertia fit (where ``|Z|`` is inertia-dominated).
    moment_arm : float or None
        r [m/rad] of a linear actuator's joint (joint-equivalent values).
    mass, peak_force, peak_speed, force_resolution : float or None
        Stated data [kg, N or N m, m/s or rad/s, N or N m] for power density and dynamic range.
    position_loop : callable or None
        The closed position loop (reference angle -> angle), python-control, for subjects whose
        own controller is a position controller (the CPEA cascade): ``position_bandwidth_hz``.
    task : callable or None
        ``task(reference, t_final) -> dict(time, force, power, power_kind[, loss_power,
        stored_energy])``: the subject's nonlinear diagram simulated on the shared torque task
        (:data:`analysis.benchmark.task.TASK`) with the force reference ``reference(t)`` [native units], output locked as
        in ``force_loop`` (:func:`analysis.benchmark.task.task_metrics`).
    task_amplitude : float or None
        Peak of the task's force reference above ``task_offset`` [N or N m].
    task_offset : float
        Constant force the task starts from (a load held against gravity) [N or N m].
    task_basis : str
        Where ``task_amplitude`` comes from (stated data).
    task_linear : bool
        Also drive ``force_loop`` (whose input is the force reference) with the task: the linear
        prediction ``task_rmse_linear_pct``.
    task_skip : str
        Why the task is not simulated (``task`` None), when it is not.
    arm_actuator : str or None
        Name of its arm-collision plug-in (``diagrams.arm_safety.make_actuator``: "cea", "sea",
        "pa", "hpea") for the collision, tracking and ISO/TS 15066 metrics (:func:`analysis.benchmark.arm.arm_metrics`).
    notes : str
    """

    key: str
    label: str
    source: str
    domain: str
    force_loop: Callable | None
    impedance: Callable | None = None
    loop_gain: Callable | None = None
    zero_force_band: tuple = (0.5, 2.0)
    moment_arm: float | None = None
    mass: float | None = None
    peak_force: float | None = None
    peak_speed: float | None = None
    force_resolution: float | None = None
    arm_actuator: str | None = None
    position_loop: Callable | None = None
    task: Callable | None = None
    task_amplitude: float | None = None
    task_offset: float = 0.0
    task_basis: str = ""
    task_linear: bool = False
    task_skip: str = ""
    notes: str = ""
    current_loop: Callable | None = None
    current_loop_gain: Callable | None = None
    why_not: dict = field(default_factory=dict)

    def __post_init__(self):
        bad = [k for k in self.why_not if k not in KIND_NAMES]
        if bad:
            raise ValueError(f"Subject {self.key!r}: why_not keys {bad} must be among "
                             f"{sorted(KIND_NAMES)}")
        if self.domain not in ("linear", "rotary"):
            raise ValueError(f"Subject {self.key!r}: domain = {self.domain!r} must be 'linear' or "
                             "'rotary'")
        if self.moment_arm is not None and not (self.moment_arm > 0 and math.isfinite(self.moment_arm)):
            raise ValueError(f"Subject {self.key!r}: moment_arm = {self.moment_arm!r} [m/rad] must "
                             "be > 0")
        lo, hi = self.zero_force_band
        if not (0 < lo < hi):
            raise ValueError(f"Subject {self.key!r}: zero_force_band = {self.zero_force_band!r} "
                             "must be 0 < f_lo < f_hi [Hz]")


#: The registered subjects by key (the library's are registered by
#: :func:`analysis.benchmark.subjects.builtin_subjects`).
SUBJECTS: dict = {}


def register_subject(subject: Subject) -> Subject:
    """Add ``subject`` to :data:`SUBJECTS` (a key registered twice is an error)."""
    if subject.key in SUBJECTS:
        raise ValueError(f"benchmark subject {subject.key!r} registered twice")
    SUBJECTS[subject.key] = subject
    return subject
