"""The computations on the PREHydrA case's set-ups (:mod:`diagrams.cases.prehydra`) that the
reproduction report, the benchmark and notebook 02 share, cached: the linearized plant and force
loop, the loops' crossovers, the motion step and the force-tracking runs."""

from __future__ import annotations

import functools

import control
import numpy as np

from analysis import frequency as fr
from analysis.linearization import linearize
from simulation.simulator import simulate
from diagrams.cases.prehydra import (PREHYDRA_FORCE_GAINS, PREHYDRA_MOTION_GAINS, PROTOCOL,
                                     closed_force_setup, motion_setup, plant_setup,
                                     tracking_setup)
from drake_actuators.control.lead_lag import force_controller_tf, motion_controller_tf

__all__ = ["Workspace"]


def _call(fn, setup):
    """``fn(diagram, ...)`` with a set-up's arguments (the diagram positional)."""
    kw = dict(setup)
    return fn(kw.pop("diagram"), **kw)


class Workspace:
    """The cache of the PREHydrA set-ups' computations that the report, the benchmark and the
    notebook share (each computed once per Workspace)."""

    def __init__(self, out_dir=None, full=False):
        self.out_dir, self.full = out_dir, full

    # ---------------------------------------------------------------- linear models
    @functools.lru_cache(maxsize=None)
    def plant(self, r0, load="pendulum", values=None):
        """u_v -> F_out at theta = -16 deg with a constant arm r0 (Fig. 8 / Fig. 10); ``values``
        replaces unstated values (:func:`variant`; None: the documented set)."""
        return _call(linearize, dict(plant_setup(r0, load, values), tol=1e-3))

    @functools.lru_cache(maxsize=None)
    def closed_force(self, r0, output="pendulum_angle", load="pendulum", values=None):
        return _call(linearize, dict(closed_force_setup(r0, output, load, values), tol=1e-3))

    def impedance(self, r0):
        """theta_p -> F_out [N/rad] with the force loop closed (Fig. 15 model)."""
        G = self.closed_force(r0, "force", "imposed")
        return control.minreal(control.tf("s") * control.tf(G), verbose=False)

    def crossover(self, L, lo, hi):
        """(first crossover of ``|L| = 1`` in ``lo``-``hi`` Hz [Hz], phase margin there [deg])."""
        f = np.logspace(np.log10(lo), np.log10(hi), 6000)
        m = np.abs(fr.frequency_response(L, f).complex)
        idx = np.nonzero(np.diff(np.sign(m - 1.0)))[0]
        if idx.size == 0:
            raise ValueError(f"|L| does not cross 1 between {lo} and {hi} Hz")
        k = idx[0]
        fc = float(np.sqrt(f[k] * f[k + 1]))
        ph_deg = fr.phase_at(L, fc, f_start=1e-3)
        pm = 180.0 + ph_deg
        pm = (pm + 180.0) % 360.0 - 180.0
        return fc, float(pm)

    @functools.lru_cache(maxsize=None)
    def force_loop(self, r0, values=None):
        L = force_controller_tf(PREHYDRA_FORCE_GAINS) * (
            self.plant(r0) if values is None else self.plant(r0, values=values))
        return self.crossover(L, *PROTOCOL["crossover_search_hz"])

    @functools.lru_cache(maxsize=None)
    def motion_loop(self, r0, values=None):
        L = motion_controller_tf(PREHYDRA_MOTION_GAINS) * (
            self.closed_force(r0) if values is None else self.closed_force(r0, values=values))
        return self.crossover(L, *PROTOCOL["motion_crossover_search_hz"])

    # ---------------------------------------------------------------- simulations
    @functools.lru_cache(maxsize=None)
    def motion_run(self, t_step, values=None):
        """The motion-controlled step of ``t_step`` [s] (:func:`motion_setup`); ``values``
        replaces unstated values (:func:`variant`), e.g. ``(("return_pretension", 70.0),)``."""
        s = motion_setup(t_step, values)
        r = _call(simulate, s["run"])
        q, q_rest, pre = r["pendulum_angle"], s["q_rest"], PROTOCOL["motion_pre"]
        return dict(result=r, q_rest=q_rest,
                    overshoot_deg=float(np.degrees(q.max() - PROTOCOL["theta_f"])),
                    swing_deg=float(np.degrees(q.max() - q_rest)),
                    min_pressure=float(r["output_pressure"].min()),
                    max_output_velocity=float(r["output_velocity"].max()),
                    max_input_velocity=float(r["input_velocity"].max()),
                    cavity=float(r["cavity_volume"].max()),
                    t_min_pressure=float(r.time[int(np.argmin(r["output_pressure"]))]) - pre)

    @functools.lru_cache(maxsize=None)
    def tracking_run(self, f_hz, range_pp=None, force_ref=0.0, values=None):
        """The force-tracking run of :func:`tracking_setup` and its mean absolute force error
        over the last two periods (``mae`` [N], ``mae_torque`` [N m])."""
        s = tracking_setup(f_hz, range_pp, force_ref, values)
        r = _call(simulate, s)
        T = s["t_final"]
        k = r.time >= T - 2.0 / f_hz
        err = force_ref - r["force"][k]
        mae = float(np.mean(np.abs(err)))
        mae_torque = float(np.mean(np.abs(err * r["moment_arm"][k])))
        return dict(result=r, mae=mae, mae_torque=mae_torque)

    def simulated_impedance(self, f_hz):
        """(pi/2) MAE / amplitude [N/rad] of the zero-force tracking run at ``f_hz`` (Fig. 15)."""
        return self.tracking_run(f_hz)["mae"] * np.pi / 2 / (0.5 * PROTOCOL["excitation_range"])
