"""Design exploration: spring-stiffness trade-offs of the series elastic designs.

A series spring trades force bandwidth (stiffer is faster) against output impedance (softer is
more transparent and safer). The papers pick one stiffness each and leave the curve to future
work; :func:`stiffness_tradeoff` draws it, through :func:`analysis.sweep.sweep` (parallel,
resumable), for

``"calanca_sea"`` / ``"calanca_sel"``
    the rotary SEA and SEL of Calanca et al., "Introducing Series Elastic Links for Affordable
    Torque-Controlled Robots" (Table I, PD torque law eq. 10 with the table's gains): force
    bandwidth with the link locked (SEA; :func:`analysis.closed_form.ideal_sea_locked`) or pressed
    on the stiff surface (SEL), ``|Z|`` at 10 Hz of the free link felt by a hand and the
    zero-force apparent inertia, from the closed forms of :mod:`analysis.closed_form`;
``"esea"``
    the electric SEA of Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design,
    Analysis and Comparison" (DOI 10.5772/63573), Section 4 plant with the spring replaced and
    the **same PID** (the gains the reproduction report uses for Section 4: the paper's tuning
    method on the 3.336e3 kN/m plant), metrics from the linearized diagrams (output locked;
    imposed motion for ``|Z|``), plus the loop's phase margin and crossover. (Retuning at each
    stiffness by the paper's method was tried: away from the chosen spring its lowest admissible
    candidate has kHz crossovers and 13 deg margins, not a design anyone would build.)

The chosen designs (:data:`CHOSEN_STIFFNESS`) are marked on the plots.

Two explorations need the arm-collision study ("Actuators for Improving Robotic Arm Safety While
Maintaining Performance: A Comparison Study", :func:`analysis.arm_collision.simulate_arm_collision`),
each point a simulation run through the sweep:

:func:`arm_sea_tradeoff`
    the arm SEA's spring K_s1 (the paper's 20 kN m/rad marked; the controller gains of eqs. 48-53
    follow K_s1 by the paper's systematic tuning): maximum impact force on the constrained head
    without and with the 1 cm covering, and the tracking RMSE -- safety against performance;
:func:`covering_tradeoff`
    covering stiffness x thickness for one actuator and reaction (none, or TAO/WTA after a
    detection delay): the MIF over the grid beside the ISO/TS 15066 two-body model's force for the
    same covering (:mod:`analysis.iso15066`), and :func:`covering_optimum`, the stiffness of least
    MIF at each thickness. The fully compressed thickness scales with the thickness at the paper's
    ratio (:data:`COVERING_MIN_RATIO`).
"""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np

from analysis import closed_form as cf
from analysis import iso15066 as iso
from analysis.arm_collision import ISO_HEAD_LIMIT, arm_effective_mass, simulate_arm_collision
from analysis.frequency import (apparent_inertia, bandwidth, margins, minimal_poles,
                                output_impedance)
from analysis.linearization import linearize
from analysis.protocols import arm_run_options
from analysis.sweep import sweep
from analysis.workspaces.leal_junior_2016 import Workspace as LealWorkspace
from diagrams import esea
from diagrams.cases import calanca_sel as calanca
from diagrams.cases.arm_safety import ARM_SAFETY
from drake_actuators.control.pid import pid_transfer_function
from drake_actuators.human.head import CoveringParams

__all__ = ["CHOSEN_STIFFNESS", "DESIGNS", "tradeoff_point", "stiffness_tradeoff",
           "plot_tradeoff", "impact_point", "arm_sea_tradeoff", "covering_tradeoff",
           "covering_optimum", "COVERING_MIN_RATIO", "plot_covering_tradeoff"]

#: d_min / d_foam of a covering of any thickness: the arm-safety paper's 2.5 mm of 10 mm (Sec. 6.1
#: item 6, :data:`diagrams.cases.arm_safety.COVERING`). Assumed: the paper gives one foam; a
#: thicker sheet of the same foam compresses to the same fraction.
COVERING_MIN_RATIO = ARM_SAFETY.covering.min_thickness / ARM_SAFETY.covering.thickness

#: The papers' chosen stiffnesses [N m/rad or N/m].
CHOSEN_STIFFNESS = {"calanca_sea": calanca.CALANCA_SEL_TABLE_I.k_sea,
                    "calanca_sel": calanca.CALANCA_SEL_TABLE_I.k_eq, "esea": 3.336e6}
DESIGNS = tuple(CHOSEN_STIFFNESS)


def _calanca_point(design, k):
    p = calanca.CALANCA_SEA if design == "calanca_sea" else calanca.CALANCA_SEL
    vals = cf.sel_parameter_values(p)
    vals[cf.SYMBOLS["k"]] = k
    if design == "calanca_sea":
        loop = cf.transfer_function(cf.ideal_sea_locked(), "tau_ref", "tau_s")
        y = cf.transfer_function(cf.ideal_sea(), "tau_p", "q")
    else:
        loop = cf.transfer_function(cf.ideal_sel(), "tau_ref", "tau_s")
        y = None   # a massless free SEL tip is not a load a hand can hold: no |Z|
    T = loop.evaluate(vals)
    stable = bool(np.all(np.real(control.poles(T)) < 0))
    out = dict(stable=stable, bandwidth_hz=None, z_10hz=None, apparent_inertia=None)
    if stable:
        out["bandwidth_hz"] = float(bandwidth(T, f_min=0.01, f_max=2e4, n=4000))
    if y is not None:
        Y = y.evaluate(vals)
        Z = control.tf(Y.den[0][0], Y.num[0][0])
        out["z_10hz"] = float(abs(complex(control.evalfr(Z, 2j * np.pi * 10.0))))
        out["apparent_inertia"] = float(apparent_inertia(Z, np.linspace(0.5, 2.0, 9)))
    return out


def _esea_point(k):
    _, base, _ = LealWorkspace().setup("esea_s4")       # Sec. 4 plant with the gains used there
    p = base.replace(spring=dataclasses.replace(base.spring, stiffness=k))
    plant = linearize(esea.build_esea(p, controller="open_loop"), "voltage", "force")
    T = linearize(esea.build_esea(p), "force_reference", "force")
    poles = minimal_poles(T)
    m = margins(control.series(pid_transfer_function(p.gains), plant))
    out = dict(stable=bool(np.all(poles.real < 0)), bandwidth_hz=None, z_10hz=None,
               phase_margin_deg=m.get("phase_margin_deg"), crossover_hz=m.get("gain_crossover_hz"))
    if out["stable"]:
        out["bandwidth_hz"] = float(bandwidth(T, f_min=0.01, f_max=2e4, n=4000))
        G = linearize(esea.build_esea(p, load_mode="imposed"), "load_velocity", "force",
                      at={"inputs": {"force_reference": 0.0, "load_velocity": 0.0}})
        Z = output_impedance(G, motion="position", force_sign=-1.0)
        out["z_10hz"] = float(abs(complex(control.evalfr(Z, 2j * np.pi * 10.0))))
    return out


def tradeoff_point(point: dict) -> dict:
    """One grid point ``{"design": ..., "stiffness": ...}`` (top level: picklable for sweeps)."""
    design, k = point["design"], float(point["stiffness"])
    if design not in DESIGNS:
        raise ValueError(f"design = {design!r} is not one of {DESIGNS}")
    if not (k > 0 and math.isfinite(k)):
        raise ValueError(f"stiffness = {point['stiffness']!r} must be > 0")
    return _esea_point(k) if design == "esea" else _calanca_point(design, k)


def stiffness_tradeoff(design: str, stiffnesses, out_path: str, executor=None,
                       progress: bool = True) -> list:
    """Metrics of ``design`` over ``stiffnesses`` through :func:`analysis.sweep.sweep`.

    Returns one dict per stiffness (``stiffness`` added) in the given order; a failed point is
    ``None`` (its error is in the sweep file).
    """
    if design not in DESIGNS:
        raise ValueError(f"design = {design!r} is not one of {DESIGNS}")
    grid = [dict(design=design, stiffness=float(k)) for k in stiffnesses]
    res = sweep(tradeoff_point, grid, out_path, executor=executor, progress=progress)
    return [None if r is None else dict(r, stiffness=g["stiffness"]) for g, r in zip(grid, res)]


def plot_tradeoff(results, design: str, ax=None):
    """Bandwidth and ``|Z(10 Hz)|`` against stiffness, the chosen design marked. Returns the
    figure."""
    import matplotlib.pyplot as plt  # pyplot (and its backend) only when a figure is drawn
    rows = [r for r in results if r is not None]
    k = np.array([r["stiffness"] for r in rows])
    bw = np.array([np.nan if r["bandwidth_hz"] is None else r["bandwidth_hz"] for r in rows])
    z = np.array([np.nan if r.get("z_10hz") is None else r["z_10hz"] for r in rows])
    fig, ax1 = plt.subplots(figsize=(6, 4)) if ax is None else (ax.figure, ax)
    ax1.loglog(k, bw, "o-", color="C0", label="force bandwidth")
    ax1.set_xlabel("series stiffness [N/m]" if design == "esea" else "series stiffness [N m/rad]")
    ax1.set_ylabel("bandwidth [Hz]", color="C0")
    ax1.axvline(CHOSEN_STIFFNESS[design], color="k", ls="--", lw=1, label="paper's design")
    if np.any(np.isfinite(z)):
        ax2 = ax1.twinx()
        ax2.loglog(k, z, "s-", color="C1", label="|Z| at 10 Hz")
        ax2.set_ylabel("|Z(10 Hz)| [N/m]" if design == "esea" else "|Z(10 Hz)| [N m/rad]",
                       color="C1")
    ax1.set_title(f"{design}: stiffness trade-off")
    ax1.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    return fig


def impact_point(point: dict) -> dict:
    """One arm-collision run (top level: picklable for sweeps): ``{"mif", "rmse"}``.

    ``point``: ``actuator`` ("cea", "sea", "pa", "hpea"), optional ``spring_stiffness`` (SEA
    K_s1 [N m/rad]), ``covering_stiffness`` [N/m] and ``covering_thickness`` [m] (no covering
    when absent), ``head`` ("constrained"), ``reaction`` ("none"/"tao"/"wta"), ``drd`` [s].
    """
    p = ARM_SAFETY
    if point.get("spring_stiffness") is not None:
        k = float(point["spring_stiffness"])
        if not (k > 0 and math.isfinite(k)):
            raise ValueError(f"spring_stiffness = {point['spring_stiffness']!r} must be > 0")
        p = p.replace(motor=dataclasses.replace(p.motor, spring_stiffness=k))
    cov = None
    if point.get("covering_thickness") is not None:
        d = float(point["covering_thickness"])
        cov = CoveringParams(stiffness=float(point["covering_stiffness"]), thickness=d,
                             min_thickness=COVERING_MIN_RATIO * d)
    r = simulate_arm_collision(point["actuator"], head=point.get("head", "constrained"),
                               covering=cov, reaction=point.get("reaction", "none"),
                               drd=float(point.get("drd", 0.025)), params=p,
                               log=("contact_force", "angle", "desired"), **arm_run_options())
    return dict(mif=float(r.mif), rmse=float(r.rmse))


#: The arm SEA's spring in the paper [N m/rad] (Sec. 6.1 item 2).
ARM_SEA_STIFFNESS = ARM_SAFETY.motor.spring_stiffness


def arm_sea_tradeoff(stiffnesses, out_path: str, executor=None, progress: bool = False) -> list:
    """MIF (constrained head, without / with the paper's covering) and tracking RMSE of the arm
    SEA over its spring stiffness K_s1 [N m/rad]; one dict per stiffness."""
    c = ARM_SAFETY.covering
    grid = []
    for k in stiffnesses:
        grid.append(dict(actuator="sea", spring_stiffness=float(k)))
        grid.append(dict(actuator="sea", spring_stiffness=float(k),
                         covering_stiffness=c.stiffness, covering_thickness=c.thickness))
    res = sweep(impact_point, grid, out_path, executor=executor, progress=progress)
    out = []
    for i, k in enumerate(stiffnesses):
        a, b = res[2 * i], res[2 * i + 1]
        out.append(dict(stiffness=float(k), mif=None if a is None else a["mif"],
                        mif_covered=None if b is None else b["mif"],
                        tracking_rmse_mrad=None if a is None else 1e3 * a["rmse"]))
    return out


def covering_tradeoff(actuator: str, thicknesses, stiffnesses, out_path: str,
                      reaction: str = "none", drd: float = 0.025, executor=None,
                      progress: bool = False) -> dict:
    """MIF over covering thickness x stiffness for one actuator and reaction (constrained head).

    Returns ``dict(thickness=[...], stiffness=[...], mif=2-D list [thickness][stiffness],
    iso_force=..., actuator, reaction, drd)``; ``iso_force`` is the ISO/TS 15066 two-body
    model's peak force at the arm's contact speed for the same covering (constrained head, the
    arm's effective mass I_r1 / L_1^2): what the standard's relation predicts without the
    controller.
    """
    m_r = arm_effective_mass(actuator)      # also checks the actuator name before any run
    ds, ks = [float(d) for d in thicknesses], [float(k) for k in stiffnesses]
    for d in ds:
        if not (d > 0 and math.isfinite(d)):
            raise ValueError(f"thickness {d!r} [m] must be > 0")
    for k in ks:
        if not (k >= 0 and math.isfinite(k)):
            raise ValueError(f"stiffness {k!r} [N/m] must be >= 0")
    grid = [dict(actuator=actuator, covering_thickness=d, covering_stiffness=k,
                 reaction=reaction, drd=float(drd)) for d in ds for k in ks]
    res = sweep(impact_point, grid, out_path, executor=executor, progress=progress)
    p = ARM_SAFETY
    mif = [[None if res[i * len(ks) + j] is None else res[i * len(ks) + j]["mif"]
            for j in range(len(ks))] for i in range(len(ds))]
    model = [[iso.assess_transient_contact(
        "skull_forehead", m_r, speed=p.contact_speed, constrained=True,
        covering=iso.Covering(k, d, COVERING_MIN_RATIO * d)).force_at_speed for k in ks]
        for d in ds]
    return dict(actuator=actuator, reaction=reaction, drd=float(drd), thickness=ds,
                stiffness=ks, mif=mif, iso_force=model, effective_mass_kg=m_r)


def covering_optimum(result: dict) -> list:
    """Per thickness: the swept stiffness of least simulated MIF, that MIF, and the ISO model's
    optimum on the same grid. A minimum at the grid's edge is flagged (``interior`` False)."""
    out = []
    ks = result["stiffness"]
    for d, row, mrow in zip(result["thickness"], result["mif"], result["iso_force"]):
        vals = np.array([np.nan if v is None else v for v in row])
        if not np.any(np.isfinite(vals)):
            out.append(dict(thickness=d, stiffness=None, mif=None, interior=None))
            continue
        j = int(np.nanargmin(vals))
        jm = int(np.argmin(mrow))
        out.append(dict(thickness=d, stiffness=ks[j], mif=float(vals[j]),
                        interior=0 < j < len(ks) - 1, iso_stiffness=ks[jm],
                        iso_force=float(mrow[jm])))
    return out


def plot_covering_tradeoff(results, ax=None):
    """MIF against covering stiffness, one line per thickness, for each result; the ISO model
    dashed. Returns the figure."""
    import matplotlib.pyplot as plt  # pyplot (and its backend) only when a figure is drawn
    results = list(results)
    if ax is None:
        nc = min(2, len(results))
        nr = -(-len(results) // nc)
        fig, axes = plt.subplots(nr, nc, figsize=(5.5 * nc, 4 * nr), squeeze=False)
        axes = axes.ravel()
    else:
        fig, axes = ax.figure, [ax]
    for a, r in zip(axes, results):
        ks = np.array(r["stiffness"]) / 1e3
        for i, d in enumerate(r["thickness"]):
            m = [np.nan if v is None else v for v in r["mif"][i]]
            a.plot(ks, m, "o-", color=f"C{i}", label=f"{1e3 * d:g} mm")
            a.plot(ks, r["iso_force"][i], "--", color=f"C{i}", lw=1)
        a.axhline(ISO_HEAD_LIMIT, color="k", lw=0.8, ls=":")  # ISO/TS 15066 forehead
        a.set_xlabel("covering stiffness [kN/m]")
        a.set_ylabel("MIF [N] (dashed: ISO two-body model)")
        title = r["actuator"].upper() + ("" if r["reaction"] == "none" else
                                         f", {r['reaction'].upper()} after {1e3 * r['drd']:g} ms")
        a.set_title(title)
        a.legend(fontsize=8, title="thickness")
    fig.tight_layout()
    return fig
