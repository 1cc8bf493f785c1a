"""The arm joints in the benchmark: collision, tracking and ISO/TS 15066 metrics, and their
simulated frequency response.

The four arm-safety actuators ("Actuators for Improving Robotic Arm Safety While Maintaining
Performance: A Comparison Study": CEA, SEA, PA, HPEA on joint 1) are position-controlled joints
with a 1 kHz sampled model-based controller, which Drake cannot linearize with the continuous
plant:

* :func:`arm_metrics` -- the maximum impact force on the head in the :data:`ARM_CASES`, the
  tracking RMSE and the ISO/TS 15066 two-body model's force for the arm's effective mass
  (definitions: :data:`ARM_METRIC_DEFINITIONS`), the runs through :func:`analysis.sweep.sweep`;
* :func:`arm_frequency_metrics` -- *simulated* frequency metrics (stepped sines,
  :mod:`analysis.excitation`, protocol :data:`ARM_EXCITATION`) on :func:`build_arm_joint_test`:
  position tracking (reference -> joint angle) and the impedance a person pushing the arm feels
  while the controller holds its position; :func:`merge_arm_frequency` puts them in the
  benchmark's rows;
* :func:`iso_speed_check` -- ISO/TS 15066's permissible speed against the speed at which the
  simulated MIF meets the 130 N limit.

Every collision run integrates as the report's (:func:`analysis.protocols.arm_run_options`).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, PassThrough

from analysis import iso15066 as iso
from analysis.arm_collision import ISO_HEAD_LIMIT, arm_effective_mass, simulate_arm_collision
from analysis.benchmark.linear import INERTIA_SLOPE_TOLERANCE
from analysis.excitation import (ExcitationResponse, sampled_bandwidth,
                                 simulated_frequency_response)
from analysis.protocols import arm_run_options
from analysis.sweep import sweep
from diagrams.arm_safety import arm_context, make_actuator
from diagrams.cases.arm_safety import ARM_SAFETY
from drake_actuators.mechanical.arm_joint import ArmJoint, ArmJointParams
from drake_actuators.sensors.encoder import QuantizingEncoder

__all__ = ["ARM_CASES", "ARM_METRIC_DEFINITIONS", "case_key", "arm_point", "arm_metrics",
           "ARM_EXCITATION", "build_arm_joint_test", "arm_excitation", "arm_frequency_point",
           "MIN_COHERENCE", "arm_frequency_metrics", "merge_arm_frequency", "iso_point",
           "iso_speed_check"]

#: The collision cases of the arm-safety metrics: (head, covering) at 0.25 m/s (Sec. 6.1).
ARM_CASES = (("constrained", False), ("constrained", True), ("unconstrained", False),
             ("unconstrained", True))

ARM_METRIC_DEFINITIONS = {
    "mif_<head>[_covered]": ("maximum impact force [N] on the constrained / unconstrained head at "
                             "0.25 m/s, without / with the 1 cm 15 kN/m covering (arm-safety "
                             "study, no reaction)"),
    "under_limit_<case>": "MIF below the 130 N skull/forehead limit (ISO/TS 15066 Table A.2)",
    "tracking_rmse_mrad": "RMSE of joint 1 against the quintic reference over the first 2 s",
    "iso_force_<case>": ("the ISO/TS 15066 two-body model's peak force at 0.25 m/s for the arm's "
                         "effective mass I_r1/L_1^2 (analysis.iso15066)"),
    "iso_ratio_<case>": "simulated MIF / ISO model force (> 1: the controller pushes on)",
    "z_1hz_position_control, apparent_inertia_position_control": (
        "the holding-position impedance of the benchmark table (simulated, analysis.excitation): "
        "what a person pushing the arm feels with the controller on"),
    "joint_inertia": "I_r1 = m_R L_1^2 [kg m^2], the joint's inertia with the actuator's (eq. 7)",
}


def case_key(head, covered):
    """The key of an arm case in the metric names (``constrained``, ``unconstrained_covered``)."""
    return f"{head}{'_covered' if covered else ''}"


def arm_point(point: dict) -> dict:
    """One collision run (top level: picklable for :func:`analysis.sweep.sweep`)."""
    cov = ARM_SAFETY.covering if point["covered"] else None
    r = simulate_arm_collision(point["actuator"], head=point["head"], covering=cov,
                               log=("angle", "desired", "contact_force"), **arm_run_options())
    return dict(mif=float(r.mif), rmse=float(r.rmse))


def arm_metrics(subjects, out_path: str, executor=None, cases=ARM_CASES,
                progress: bool = False) -> dict:
    """Collision, tracking and ISO/TS 15066 metrics of the subjects with an arm plug-in.

    The runs go through :func:`analysis.sweep.sweep` (parallel, resumable, ``out_path``).
    Returns ``{subject key: {metric: value}}``.
    """
    subs = [s for s in subjects if s.arm_actuator is not None]
    grid = [dict(actuator=s.arm_actuator, head=h, covered=c) for s in subs for h, c in cases]
    res = sweep(arm_point, grid, out_path, executor=executor, progress=progress)
    p = ARM_SAFETY
    cov = iso.Covering(p.covering.stiffness, p.covering.thickness, p.covering.min_thickness)
    out = {}
    for s in subs:
        m_r = arm_effective_mass(s.arm_actuator)
        row = dict(effective_mass_kg=m_r)
        for g, r in zip(grid, res):
            if g["actuator"] != s.arm_actuator or r is None:
                continue
            k = case_key(g["head"], g["covered"])
            a = iso.assess_transient_contact("skull_forehead", m_r, speed=0.25,
                                             covering=cov if g["covered"] else None,
                                             constrained=g["head"] == "constrained")
            row[f"mif_{k}"] = r["mif"]
            row[f"under_limit_{k}"] = bool(r["mif"] < ISO_HEAD_LIMIT)
            row[f"iso_force_{k}"] = a.force_at_speed
            row[f"iso_ratio_{k}"] = r["mif"] / a.force_at_speed
            row["tracking_rmse_mrad"] = 1e3 * r["rmse"]
        out[s.key] = row
    return out


def arm_frequency_point(point: dict) -> dict:
    """One simulated frequency test of an arm joint (top level: picklable for
    :func:`analysis.sweep.sweep`): ``{"actuator", "kind": "tracking" | "impedance",
    "protocol": {overrides of ARM_EXCITATION}}`` -> ``ExcitationResponse.to_dict()``."""
    return arm_excitation(point["actuator"], point["kind"],
                          protocol=point.get("protocol") or None).to_dict()


#: The arm joints' simulated frequency test (:func:`arm_excitation`), stated once.
#: ``tracking``: the reference ``desired`` = theta_0 + A sin(w t) with its exact derivatives (as
#: the 1 kHz controller receives a trajectory), A = 20 mrad (17 mm at the 0.85 m end effector:
#: small against the task's 0.8 rad stroke, 250 encoder counts), from rest at theta_0 = 1.257
#: rad; joint angle / reference angle. ``impedance``: the controller holds theta_0 while an
#: external torque of 40 N m amplitude acts on the joint (47 N at the end effector, a firm push
#: by a hand); ``|tau_ext / theta|`` [N m/rad], the apparent inertia a fit of ``|Z|`` = m w^2 over
#: ``inertia_band`` where ``|Z|`` rises as w^2 there. The controllers' closed loop settles with
#: 1/(zeta w_bw) = 76 ms (3 Hz, zeta 0.7): ``settle_time`` 0.4 s is discarded (e^-5), then
#: ``periods`` whole periods are fitted. The frequencies run one after another in one
#: simulation, as a stepped-sine analyser dwells on each (``runs="one"``: the compiled diagram
#: is built once, 2-3x cheaper than a run per frequency; each segment settles from the previous
#: one's motion, which a joint in stick-slip remembers: the CEA's ``|Z(10 Hz)|`` is 8.4e4 N m/rad
#: this way (gamma^2 0.19) and 4.5e4 (gamma^2 0.97) from rest -- a low gamma^2 says the number
#: is not a property of the joint alone). Integration as in the collision runs (RK3, the arm
#: protocol's accuracy, max step 2 ms, compiled).
ARM_EXCITATION = dict(tracking_amplitude=0.02, tracking_f_hz=(1.0, 2.0, 4.0, 8.0),
                      impedance_amplitude=40.0, impedance_f_hz=(1.0, 10.0, 20.0),
                      inertia_band=(10.0, 20.0), periods=2, settle_periods=0, settle_time=0.4,
                      runs="one")


def build_arm_joint_test(actuator, params=None):
    """Joint 1 of the arm-safety study with ``actuator`` and its 1 kHz controller, for frequency
    tests: the wiring of :func:`diagrams.arm_safety.build_arm_collision` (leaf joint, encoder,
    the actuator's plug-in ports) without the head, the collision detector and the quintic
    reference (reaction fixed at 0, "none").

    Exported inputs: ``desired`` (4) [theta_d, dtheta_d, ddtheta_d, dddtheta_d] (rad, rad/s,
    rad/s^2, rad/s^3), ``external_torque`` [N m] on the joint, +theta (also the actuator's
    ``load_torque`` where it has one, as the head's contact torque is in the collision diagram).
    Outputs: ``angle``, ``angular_velocity``, ``measured_angle``, ``actuator_torque`` and the
    actuator's own outputs.
    """
    p = ARM_SAFETY if params is None else params
    act = make_actuator(actuator, p)
    b = DiagramBuilder()
    ports = act.add_to(b, arm_context(p))
    joint = b.AddNamedSystem("joint", ArmJoint(ArmJointParams(
        link_inertia=p.link_inertia, payload_mass=p.payload_mass, length=p.length,
        actuator_inertia=ports.inertia, initial_angle=p.initial_angle)))
    b.Connect(ports.torque, joint.GetInputPort("actuator_torque"))
    ext = b.AddNamedSystem("external_torque", PassThrough(1))
    b.ExportInput(ext.get_input_port(), "external_torque")
    b.Connect(ext.get_output_port(), joint.GetInputPort("contact_torque"))
    if ports.load_torque is not None:
        b.Connect(ext.get_output_port(), ports.load_torque)
    des = b.AddNamedSystem("desired", PassThrough(4))
    b.ExportInput(des.get_input_port(), "desired")
    b.Connect(des.get_output_port(), ports.desired)
    none = b.AddNamedSystem("no_reaction", ConstantVectorSource([0.0]))
    b.Connect(none.get_output_port(), ports.reaction)
    enc = b.AddNamedSystem("encoder", QuantizingEncoder(p.encoder))
    b.Connect(joint.GetOutputPort("angle"), enc.GetInputPort("angle"))
    b.Connect(enc.GetOutputPort("measured_angle"), ports.measured_angle)
    if ports.angle is not None:
        b.Connect(joint.GetOutputPort("angle"), ports.angle)
    if ports.angular_velocity is not None:
        demux = b.AddNamedSystem("joint_state", Demultiplexer(2, 1))
        b.Connect(joint.GetOutputPort("state"), demux.get_input_port())
        b.Connect(demux.get_output_port(1), ports.angular_velocity)
    outs = {"angle": joint.GetOutputPort("angle"),
            "angular_velocity": joint.GetOutputPort("angular_velocity"),
            "measured_angle": enc.GetOutputPort("measured_angle"),
            "actuator_torque": ports.torque}
    for k, port in ports.outputs.items():
        outs.setdefault(k, port)
    for k, port in outs.items():
        b.ExportOutput(port, k)
    d = b.Build()
    d.set_name(f"arm_joint_test_{getattr(act, 'name', 'actuator')}")
    return d


def arm_excitation(actuator: str, kind: str, f_hz=None, protocol=None):
    """The simulated frequency response of an arm joint (:data:`ARM_EXCITATION`).

    ``kind`` ``"tracking"``: ``angle / desired`` (reference with its derivatives);
    ``"impedance"``: ``angle / external_torque`` with the reference held (invert it for ``|Z|``).
    Returns an :class:`analysis.excitation.ExcitationResponse`.
    """
    if kind not in ("tracking", "impedance"):
        raise ValueError(f"kind = {kind!r} is not allowed: must be 'tracking' or 'impedance'")
    x = dict(ARM_EXCITATION, **(protocol or {}))
    q0 = ARM_SAFETY.initial_angle
    at = {"inputs": {"desired": [q0, 0.0, 0.0, 0.0], "external_torque": 0.0}}
    opts = arm_run_options()
    # the collision runner's integration: its scheme (simulate() resolves the short name) and
    # accuracy, max step 2 T
    common = dict(periods=x["periods"], settle_periods=x["settle_periods"],
                  settle_time=x["settle_time"], integrator=opts["integrator"],
                  accuracy=opts["accuracy"],
                  max_step=2 * ARM_SAFETY.sample_period, compiled=True, runs=x["runs"])
    d = build_arm_joint_test(actuator)
    if kind == "tracking":
        return simulated_frequency_response(
            d, "desired", "angle", x["tracking_f_hz"] if f_hz is None else f_hz,
            x["tracking_amplitude"], at, derivatives=True, **common)
    return simulated_frequency_response(
        d, "external_torque", "angle", x["impedance_f_hz"] if f_hz is None else f_hz,
        x["impedance_amplitude"], at, **common)


#: A simulated point whose fit explains less of the output's variance than this (gamma^2) is not
#: a sinusoidal response to the excitation: a position loop does not track the reference there.
MIN_COHERENCE = 0.9


def _tracking_bandwidth(e):
    """(bandwidth [Hz] or None, missing mark or None) of a simulated tracking response ``e``:
    the -3 dB crossing re 0 dB (:func:`analysis.excitation.sampled_bandwidth`) among the points
    up to the first one with coherence below :data:`MIN_COHERENCE` (the joint no longer follows
    the reference as a sinusoid there); a bound ``< f``, a bracket ``f1-f2`` or ``> f`` when the
    measured points bracket no crossing."""
    f, coh, db = e.f_hz, e.coherence, e.mag_db
    bad = np.nonzero(coh < MIN_COHERENCE)[0]
    n = int(bad[0]) if bad.size else f.size
    amp = f"amplitude {1e3 * e.amplitude:g} mrad"
    if n == 0:
        return None, [f"< {f[0]:g}", f"at {f[0]:g} Hz the joint's motion is not a sinusoid at "
                      f"the reference's frequency (coherence {coh[0]:.2f}; {amp})"]
    sub = ExcitationResponse(f_hz=f[:n], response=e.response[:n], amplitude=e.amplitude,
                             input=e.input, output=e.output)
    try:
        bw = sampled_bandwidth(sub, reference=1.0)
    except ValueError:
        return None, [f"< {f[0]:g}", f"|theta/theta_d| is already {db[0]:.1f} dB at {f[0]:g} Hz "
                      f"({amp})"]
    if bw is not None:
        return bw, None
    if n < f.size:
        return None, [f"{f[n - 1]:g}-{f[n]:g}", (
            f"within 3 dB of 0 dB up to {f[n - 1]:g} Hz; at {f[n]:g} Hz the joint no longer "
            f"follows the reference as a sinusoid (coherence {coh[n]:.2f}, |theta/theta_d| "
            f"{db[n]:.1f} dB, phase {e.phase_deg[n]:.0f} deg; {amp})")]
    return None, [f"> {f[-1]:g}", f"within 3 dB of 0 dB up to {f[-1]:g} Hz ({amp})"]


def arm_frequency_metrics(subjects, out_path: str, executor=None, protocol=None,
                          progress: bool = False) -> dict:
    """Simulated frequency metrics of the subjects with an arm plug-in.

    Position tracking (``desired`` with its derivatives -> ``angle``) and the holding-position
    impedance (``external_torque`` -> ``angle``, inverted) of
    :func:`build_arm_joint_test`, by stepped sines (:func:`arm_excitation`, protocol
    :data:`ARM_EXCITATION` updated by ``protocol``); the runs go
    through :func:`analysis.sweep.sweep` (parallel, resumable, ``out_path``). Returns
    ``{subject key: {metric: value, "tracking": dict, "impedance": dict, "missing": {...}}}``
    (the two dicts: ``ExcitationResponse.to_dict()``).
    """
    x = dict(ARM_EXCITATION, **(protocol or {}))
    subs = [s for s in subjects if s.arm_actuator is not None]
    grid = [dict(actuator=s.arm_actuator, kind=k, protocol=dict(protocol or {}))
            for s in subs for k in ("tracking", "impedance")]
    res = sweep(arm_frequency_point, grid, out_path, executor=executor, progress=progress)
    out = {}
    for s in subs:
        row = dict(missing={}, notes=[])
        for g, r in zip(grid, res):
            if g["actuator"] != s.arm_actuator or r is None:
                continue
            row[g["kind"]] = r
            e = ExcitationResponse.from_dict(r)
            if g["kind"] == "tracking":
                row["tracking_amplitude"] = e.amplitude
                bw, mark = _tracking_bandwidth(e)
                row["position_bandwidth_hz"] = bw
                if mark:
                    row["missing"]["position_loop"] = mark
                low = [f"{f:g} Hz ({c:.2f})" for f, c in zip(e.f_hz, e.coherence)
                       if c < MIN_COHERENCE]
                if low:
                    row["notes"].append(
                        f"position tracking: coherence below {MIN_COHERENCE:g} at "
                        + ", ".join(low) + ": the joint's motion there is not a sinusoid at the "
                        "reference's frequency (friction, saturation or a limit cycle): the "
                        "table gives its fundamental")
            else:
                row["impedance_amplitude"] = e.amplitude
                low = [f"{f:g} Hz ({c:.2f})" for f, c in zip(e.f_hz, e.coherence)
                       if c < MIN_COHERENCE]
                if low:
                    row["notes"].append(
                        f"holding-position impedance: coherence below {MIN_COHERENCE:g} at "
                        + ", ".join(low)
                        + ": the joint's motion there is not a sinusoid at the push's frequency "
                        "(stick-slip friction at this amplitude): |Z| is its fundamental's")
                z = 1.0 / e.mag
                zf = dict(zip(np.round(e.f_hz, 9), z))
                row["z_1hz_position_control"] = zf.get(1.0)
                row["z_10hz_position_control"] = zf.get(10.0)
                cf = dict(zip(np.round(e.f_hz, 9), e.coherence))
                row["coherence"] = {k: float(cf[f]) for k, f in (
                    ("z_1hz_position_control", 1.0), ("z_10hz_position_control", 10.0))
                    if f in cf}
                lo, hi = x["inertia_band"]
                band = (e.f_hz >= lo - 1e-9) & (e.f_hz <= hi + 1e-9)
                if band.sum() >= 2:
                    fb, zb = e.f_hz[band], z[band]
                    slope = math.log10(zb[-1] / zb[0]) / math.log10(fb[-1] / fb[0])
                    row["impedance_slope_in_band"] = slope
                    if abs(slope - 2.0) <= INERTIA_SLOPE_TOLERANCE:
                        w2 = (2 * np.pi * fb) ** 2
                        row["apparent_inertia_position_control"] = float(
                            np.sum(zb * w2) / np.sum(w2 * w2))
                    else:
                        row["notes"].append(
                            f"holding-position |Z| is not inertia-dominated in {lo:g}-{hi:g} Hz "
                            f"(log-slope {slope:.2f}, an inertia is 2): no apparent inertia")
        out[s.key] = row
    return out


def merge_arm_frequency(rows, arm_frequency) -> list:
    """Rows of :func:`run_benchmark` with :func:`arm_frequency_metrics`' values filled in (the
    arm subjects' position-loop and holding-position columns, their marks and notes)."""
    for r in rows:
        a = arm_frequency.get(r["key"])
        if not a:
            continue
        for k in ("position_bandwidth_hz", "z_1hz_position_control", "z_10hz_position_control",
                  "apparent_inertia_position_control", "tracking_amplitude",
                  "impedance_amplitude", "coherence"):
            if k in a:
                r[k] = a[k]
        missing = r.setdefault("missing", {})
        for kind in ("position_loop", "position_impedance"):
            if missing.get(kind, [None])[0] == "not run":
                del missing[kind]
        missing.update(a.get("missing", {}))
        r.setdefault("notes", []).extend(a.get("notes", []))
    return rows


def iso_point(point: dict) -> float:
    """MIF [N] of one collision at ``point["speed"]`` m/s (top level: picklable)."""
    p = ARM_SAFETY.replace(contact_speed=float(point["speed"]))
    cov = p.covering if point["covered"] else None
    return float(simulate_arm_collision(point["actuator"], head=point["head"], covering=cov,
                                        params=p, log=("angle", "desired", "contact_force"),
                                        **arm_run_options()).mif)


def iso_speed_check(actuator: str, out_path: str, head: str = "constrained",
                    covered: bool = False, speeds=(0.05, 0.1, 0.15, 0.25), executor=None,
                    known: dict | None = None) -> dict:
    """ISO/TS 15066's permissible speed against the speed at which the simulated MIF meets it.

    Simulates the arm-collision diagram at each contact speed (through :func:`analysis.sweep.sweep`),
    finds the speed ``v_sim`` where the MIF crosses the skull/forehead limit (130 N) by linear
    interpolation, and compares it with the two-body model's ``v_iso`` for the arm's effective
    mass I_r1 / L_1^2 (constrained head: mu = m_R; free head: with the 4.4 kg head; the covering's
    two-slope law included). ``gap = v_sim / v_iso - 1``; ``model_ratio`` is the simulated MIF over
    the model's force at each speed: above 1 the actuator's controller keeps pushing during the
    impact (energy the two-body model has not got), below 1 the arm's compliance or friction takes
    part of the energy.
    """
    sp = [float(v) for v in speeds]
    if sorted(sp) != sp or len(sp) < 2 or sp[0] <= 0:
        raise ValueError(f"speeds = {speeds!r} must be >= 2 increasing values > 0 [m/s]")
    # ``known``: {speed: MIF} of runs already made with exactly these settings (the report's
    # arm metrics at the protocol's contact speed): not simulated again
    known = {float(v): m for v, m in (known or {}).items() if m is not None}
    grid = [dict(actuator=actuator, head=head, covered=bool(covered), speed=v) for v in sp
            if v not in known]
    done = dict(zip((g["speed"] for g in grid),
                    sweep(iso_point, grid, out_path, executor=executor, progress=False)))
    mifs = [known[v] if v in known else done[v] for v in sp]
    p = ARM_SAFETY
    m_r = arm_effective_mass(actuator)
    cov = (iso.Covering(p.covering.stiffness, p.covering.thickness, p.covering.min_thickness)
           if covered else None)
    model = [iso.assess_transient_contact("skull_forehead", m_r, speed=v, covering=cov,
                                          constrained=head == "constrained") for v in sp]
    v_iso = model[0].max_speed
    # a run whose arm never reaches the head (MIF 0: it lags the reference by more than the head
    # placement allows) says nothing about the force at that speed
    m = np.array([np.nan if (x is None or x <= 0) else x for x in mifs])
    v_sim = None
    above = np.nonzero(m >= ISO_HEAD_LIMIT)[0]
    note = ""
    if above.size and above[0] > 0 and np.isfinite(m[above[0] - 1]):
        i = above[0]
        v_sim = float(sp[i - 1] + (ISO_HEAD_LIMIT - m[i - 1]) * (sp[i] - sp[i - 1])
                      / (m[i] - m[i - 1]))
    elif not above.size and np.any(np.isfinite(m)):
        note = (f"the MIF stays under 130 N up to {sp[-1]:g} m/s: v_sim > {sp[-1]:g} m/s")
    else:
        note = ("no crossing of 130 N between two runs that hit the head (a run that never "
                "reaches the head has MIF 0 and is left out)")
    return dict(actuator=actuator, head=head, covered=bool(covered), speeds=sp, note=note,
                mif=[None if not np.isfinite(x) else float(x) for x in m],
                model_force=[a.force_at_speed for a in model],
                model_ratio=[None if not np.isfinite(x) else float(x / a.force_at_speed)
                             for x, a in zip(m, model)],
                effective_mass_kg=m_r, v_iso=v_iso, v_sim=v_sim,
                gap=None if v_sim is None else v_sim / v_iso - 1.0)
