"""Figures for the analyses (matplotlib; computation lives in :mod:`analysis.frequency` etc.).

Every function returns a ``matplotlib.figure.Figure`` built without pyplot (no global state, works
on the Agg backend and in notebooks). Frequency axes are in Hz on a log scale, every axis is
labelled with its quantity and unit, and every overlay (our curves and the paper's published
values, drawn as markers) is in a legend. :func:`sweep_plot` draws a metric of a parameter sweep
(:func:`analysis.sweep.sweep`) against one or two of its parameters (needs pandas).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from numpy.typing import ArrayLike

    from analysis.frequency import FrequencyData
    from analysis.sweep import SweepResult

__all__ = ["bode_plot", "step_plot", "impedance_plot", "sweep_plot", "fit_time_plot",
           "fit_bode_plot"]

_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def _new_figure(nrows, figsize, sharex=True):
    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(nrows, 1, sharex=sharex, squeeze=False)[:, 0]
    return fig, axes


def _published_points(entry, key):
    f = np.atleast_1d(np.asarray(entry["f_hz"], dtype=float))
    v = np.atleast_1d(np.asarray(entry[key], dtype=float))
    if f.shape != v.shape:
        raise ValueError(f"published entry {entry.get('label')!r}: f_hz and {key} differ in shape")
    return f, v


def _check_curves(curves, n):
    curves = list(curves)
    if not curves:
        raise ValueError("curves must contain at least one curve")
    for c in curves:
        if len(c) != n:
            raise ValueError(f"each curve must be a tuple of {n} items, got {len(c)}")
    return curves


def bode_plot(curves: Sequence[tuple[str, FrequencyData]], title: str | None = None,
              published: Sequence[dict] | None = None,
              mag_label: str = "Magnitude |G|", mag_unit: str = "dB", phase: bool = True,
              figsize: tuple[float, float] = (7.0, 5.5)) -> Figure:
    """Bode plot of one or more :class:`~analysis.frequency.FrequencyData`.

    Parameters
    ----------
    curves : list of (label, FrequencyData)
    title : str, optional
    published : list of dict, optional
        Published values drawn as markers: ``{'label': str, 'f_hz': float or array,
        'mag_db': ...}`` and/or ``'phase_deg': ...``; optional ``'marker'``, ``'color'``.
    mag_label, mag_unit : str
        Magnitude axis quantity and unit (e.g. ``"|F/F_ref|", "dB"``).
    phase : bool
        Draw the phase axis (default True).
    figsize : (float, float)
        Figure size [in].
    """
    curves = _check_curves(curves, 2)
    fig, axes = _new_figure(2 if phase else 1, figsize)
    ax_m = axes[0]
    ax_p = axes[1] if phase else None
    for label, fr in curves:
        line, = ax_m.semilogx(fr.f_hz, fr.mag_db, label=label)
        if ax_p is not None:
            ax_p.semilogx(fr.f_hz, fr.phase_deg, color=line.get_color(), label=label)
    for i, entry in enumerate(published or []):
        mk = entry.get("marker", _MARKERS[i % len(_MARKERS)])
        kw = dict(marker=mk, linestyle="none", color=entry.get("color", "k"),
                  markerfacecolor="none", markersize=8, label=entry.get("label", "published"))
        if "mag_db" in entry:
            ax_m.semilogx(*_published_points(entry, "mag_db"), **kw)
        if "phase_deg" in entry and ax_p is not None:
            ax_p.semilogx(*_published_points(entry, "phase_deg"), **kw)
        if "mag_db" not in entry and "phase_deg" not in entry:
            raise ValueError(f"published entry {entry.get('label')!r} needs 'mag_db' or 'phase_deg'")
    ax_m.set_ylabel(f"{mag_label} [{mag_unit}]")
    for ax in axes:
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize="small")
    if ax_p is not None:
        ax_p.set_ylabel("Phase [deg]")
    axes[-1].set_xlabel("Frequency [Hz]")
    if title:
        fig.suptitle(title)
    return fig


def step_plot(curves: Sequence[tuple[str, ArrayLike, ArrayLike]], title: str | None = None,
              published: Sequence[dict] | None = None, ylabel: str = "Output", unit: str = "-",
              figsize: tuple[float, float] = (7.0, 4.0)) -> Figure:
    """Time responses ``y(t)`` with optional published step-response markers.

    Parameters
    ----------
    curves : list of (label, t, y)
        ``t`` [s], ``y`` in ``unit``.
    published : list of dict, optional
        Each ``{'label': str, ...}`` with any of: ``'t'`` and ``'y'`` (points, drawn as
        markers); ``'overshoot'`` [%] with ``'final_value'`` (default 1) and optional
        ``'peak_time'`` [s] (a dotted line at the published peak level, a marker at the peak
        time); ``'settling_time'`` [s] (a vertical dashed line).
    title : str, optional
    ylabel, unit : str
        Quantity and unit of the y axis, e.g. ``"Force", "N"``.
    figsize : (float, float)
        Figure size [in].
    """
    curves = _check_curves(curves, 3)
    fig, (ax,) = _new_figure(1, figsize)
    for label, t, y in curves:
        ax.plot(np.asarray(t), np.asarray(y), label=label)
    for i, entry in enumerate(published or []):
        label = entry.get("label", "published")
        color = entry.get("color", "k")
        mk = entry.get("marker", _MARKERS[i % len(_MARKERS)])
        drawn = False
        if "t" in entry and "y" in entry:
            ax.plot(entry["t"], entry["y"], marker=mk, linestyle="none", color=color,
                    markerfacecolor="none", label=label)
            drawn = True
        if "overshoot" in entry:
            yf = float(entry.get("final_value", 1.0))
            level = yf * (1 + float(entry["overshoot"]) / 100.0)
            ax.axhline(level, color=color, linestyle=":",
                       label=f"{label}: overshoot {float(entry['overshoot']):.3g} %")
            if "peak_time" in entry:
                ax.plot([entry["peak_time"]], [level], marker=mk, color=color, linestyle="none",
                        label=f"{label}: peak time {float(entry['peak_time']):.3g} s")
            drawn = True
        if "settling_time" in entry:
            ax.axvline(float(entry["settling_time"]), color=color, linestyle="--",
                       label=f"{label}: settling time {float(entry['settling_time']):.3g} s")
            drawn = True
        if not drawn:
            raise ValueError(f"published entry {label!r} needs 't'/'y', 'overshoot' or "
                             "'settling_time'")
    ax.set_xlabel("Time [s]")
    ax.set_ylabel(f"{ylabel} [{unit}]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    if title:
        ax.set_title(title)
    return fig


def impedance_plot(curves: Sequence[tuple[str, FrequencyData]], title: str | None = None,
                   published: Sequence[dict] | None = None, unit: str = "N/m",
                   phase: bool = False, figsize: tuple[float, float] = (7.0, 4.5)) -> Figure:
    """Output impedance magnitude ``|Z|`` in dB re 1 ``unit`` against frequency [Hz].

    Parameters
    ----------
    curves : list of (label, FrequencyData)
        Frequency responses of impedances ``Z = F/X`` (see
        :func:`analysis.frequency.output_impedance`).
    published : list of dict, optional
        ``{'label', 'f_hz', 'mag_db'}`` markers (and ``'phase_deg'`` if ``phase``).
    unit : str
        Impedance unit: ``"N/m"`` (translational) or ``"N m/rad"`` (rotary).
    title : str, optional
    phase : bool
        Also draw the phase of Z.
    figsize : (float, float)
        Figure size [in].
    """
    return bode_plot(curves, title=title, published=published, mag_label="Impedance |Z|",
                     mag_unit=f"dB re 1 {unit}", phase=phase, figsize=figsize)


def _ordered_values(column):
    """The distinct values of a column: sorted if they are all numbers, else in order of first
    appearance."""
    values = list(dict.fromkeys(column.tolist()))
    if all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
           for v in values):
        values.sort()
    return values


def sweep_plot(data: SweepResult | pd.DataFrame, metric: str, x: str, by: str | None = None, *,
               kind: str = "lines", xlabel: str | None = None, ylabel: str | None = None,
               logx: bool = False, logy: bool = False, title: str | None = None,
               ax: Axes | None = None, figsize: tuple[float, float] = (6.5, 4.0)) -> Figure:
    """A metric of a parameter sweep against one swept parameter, or two.

    Parameters
    ----------
    data : analysis.sweep.SweepResult or pandas.DataFrame
        What :func:`analysis.sweep.sweep` returned, or its
        :meth:`~analysis.sweep.SweepResult.to_dataframe` (possibly filtered to fix other
        parameters). Needs pandas.
    metric : str
        The column to draw (a scalar metric; failed points are NaN and leave a gap).
    x : str
        The parameter on the horizontal axis.
    by : str, optional
        A second parameter. ``kind="lines"``: one line per value of ``by`` (in the legend).
        ``kind="heatmap"``: a grid of cells, ``x`` across and ``by`` up, coloured by the metric
        (the cells are equally wide whatever the spacing of the values; the ticks name them).
    kind : {"lines", "heatmap"}
    xlabel, ylabel : str, optional
        Axis labels with their units, e.g. ``"covering stiffness k [N/m]"``; default: the column
        names. For a heat map ``ylabel`` labels the ``by`` axis and the colour bar shows
        ``metric``.
    logx, logy : bool
        Logarithmic axes (lines only).
    title : str, optional
    ax : matplotlib.axes.Axes, optional
        Draw into this axes (of your figure) instead of a new figure.
    figsize : (float, float)
        Size of a new figure [in].

    Returns
    -------
    matplotlib.figure.Figure
        The figure: for lines, each ``Line2D`` holds the ``x`` values (numbers sorted ascending,
        other values in grid order) and the metric at each; for a heat map the ``QuadMesh`` holds
        the metric as an array of ``len(by values)`` rows by ``len(x values)`` columns.

    Raises
    ------
    ValueError
        A column is missing, ``kind`` is unknown, a heat map without ``by``, or several points
        share the same ``x`` (and ``by``) value -- another parameter varies too: the message names
        it; select one value of it first (``frame[frame["p"] == v]``) or pass it as ``by``.
    """
    frame = data if hasattr(data, "columns") else data.to_dataframe()
    if kind not in ("lines", "heatmap"):
        raise ValueError(f"sweep_plot: kind = {kind!r}: use 'lines' or 'heatmap'")
    if kind == "heatmap" and by is None:
        raise ValueError("sweep_plot: a heat map needs a second parameter, by=...")
    axes_cols = [x] if by is None else [x, by]
    missing = [c for c in (metric, *axes_cols) if c not in frame.columns]
    if missing:
        raise ValueError(f"sweep_plot: no column {missing} (columns: {list(frame.columns)})")
    if frame.duplicated(subset=axes_cols).any():
        params = frame.attrs.get("parameters", [])
        others = [p for p in params if p not in axes_cols
                  and frame[p].astype(str).nunique() > 1]
        why = (f"the parameter(s) {others} vary too" if others
               else "another column varies too")
        raise ValueError(f"sweep_plot: several points have the same {' and '.join(axes_cols)}: "
                         f"{why}; select one value first (frame[frame[name] == value]) or pass "
                         "it as by=")
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    xs = _ordered_values(frame[x])
    if kind == "lines":
        groups = [(None, frame)] if by is None else \
            [(v, frame[frame[by] == v]) for v in _ordered_values(frame[by])]
        for value, sub in groups:
            at = dict(zip(sub[x].tolist(), sub[metric].tolist()))
            px = [v for v in xs if v in at]
            ax.plot(px, np.array([at[v] for v in px], dtype=float), marker="o",
                    label=None if by is None else f"{value}")
        if by is not None:
            ax.legend(title=by, loc="best", fontsize="small")
        if logx:
            ax.set_xscale("log")
        if logy:
            ax.set_yscale("log")
        ax.set_ylabel(ylabel or metric)
        ax.grid(True, alpha=0.3)
    else:
        ys = _ordered_values(frame[by])
        grid = np.full((len(ys), len(xs)), np.nan)
        col = {v: i for i, v in enumerate(xs)}
        row = {v: i for i, v in enumerate(ys)}
        for vx, vy, m in zip(frame[x].tolist(), frame[by].tolist(), frame[metric].tolist()):
            grid[row[vy], col[vx]] = np.nan if m is None else float(m)
        mesh = ax.pcolormesh(np.ma.masked_invalid(grid), shading="flat")
        ax.set_xticks(np.arange(len(xs)) + 0.5, [f"{v:g}" if isinstance(v, float) else str(v)
                                                  for v in xs])
        ax.set_yticks(np.arange(len(ys)) + 0.5, [f"{v:g}" if isinstance(v, float) else str(v)
                                                  for v in ys])
        ax.set_ylabel(ylabel or by)
        fig.colorbar(mesh, ax=ax, label=metric)
    ax.set_xlabel(xlabel or x)
    if title:
        ax.set_title(title)
    return fig


# --- identification (analysis.identify): data against the fitted model ----------------------

def fit_time_plot(record, models: Sequence[tuple[str, dict]], title: str | None = None,
                  figsize: tuple[float, float] | None = None) -> Figure:
    """A time record's measured outputs against model responses, one axis per signal, and the
    residual of the first model beneath each.

    Parameters
    ----------
    record : analysis.identify.TimeRecord
    models : list of (label, {signal: (N, k) array})
        E.g. ``[("fitted", result.predict(record)), ("start", ...)]`` (the responses at the
        record's times).
    title : str, optional
    figsize : (float, float), optional
        Default 7 x 2.6 per signal [in].
    """
    from analysis.identify.records import port_unit
    models = _check_curves(models, 2)
    names = list(record.outputs)
    fig, axes = _new_figure(2 * len(names), figsize or (7.0, 2.6 * len(names)))
    for k, name in enumerate(names):
        ax, axr = axes[2 * k], axes[2 * k + 1]
        unit = record.units.get(name) or port_unit(name) or "-"
        m = record.mask[name]
        y = record.outputs[name]
        for j in range(y.shape[1]):
            tag = f"[{j}]" if y.shape[1] > 1 else ""
            ax.plot(record.time[m], y[m, j], ".", markersize=2.5, color="0.55",
                    label=f"measured{tag}")
            for i, (label, resp) in enumerate(models):
                ym = np.asarray(resp[name])[:, j]
                line, = ax.plot(record.time, ym, linestyle="-" if i == 0 else "--",
                                label=f"{label}{tag}")
                if i == 0:
                    axr.plot(record.time[m], (ym - y[:, j])[m], ".", markersize=2.5,
                             color=line.get_color(), label=f"{label} - measured{tag}")
        ax.set_ylabel(f"{name} [{unit}]")
        axr.set_ylabel(f"residual [{unit}]")
        for a in (ax, axr):
            a.grid(True, alpha=0.3)
            a.legend(loc="best", fontsize="x-small", ncol=2 if y.shape[1] > 1 else 1)
    axes[-1].set_xlabel("Time [s]")
    fig.suptitle(title or f"record {record.name!r}: measured and model")
    return fig


def fit_bode_plot(record, models: Sequence[tuple[str, ArrayLike]], title: str | None = None,
                  mag_label: str | None = None, mag_unit: str = "dB",
                  figsize: tuple[float, float] = (7.0, 5.5)) -> Figure:
    """A frequency record's measured response (markers) against model responses (lines).

    Parameters
    ----------
    record : analysis.identify.FrequencyRecord
    models : list of (label, complex array at ``record.f_hz`` or FrequencyData)
        E.g. ``[("fitted", result.predict(record))]``, or a model's response on a finer grid
        (:func:`analysis.frequency.frequency_response`).
    """
    from analysis.frequency import FrequencyData
    models = _check_curves(models, 2)
    curves = [(label, G if isinstance(G, FrequencyData) else
               FrequencyData.from_samples(record.f_hz, np.asarray(G, complex)))
              for label, G in models]
    data = FrequencyData.from_samples(record.f_hz[record.mask], record.response[record.mask])
    published = [{"label": "measured", "f_hz": data.f_hz, "mag_db": data.mag_db,
                  "phase_deg": data.phase_deg, "marker": "o", "color": "0.3"}]
    return bode_plot(curves, title=title or f"record {record.name!r}: measured and model",
                     published=published,
                     mag_label=mag_label or f"|{record.output}/{record.input}|",
                     mag_unit=mag_unit, figsize=figsize)
