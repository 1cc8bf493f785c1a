"""Figures: labelled axes with units, log frequency axes, legends for overlays, PNG output."""

import control
import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from matplotlib.figure import Figure  # noqa: E402

from analysis.frequency import frequency_response, output_impedance  # noqa: E402
from analysis.plots import bode_plot, impedance_plot, step_plot  # noqa: E402

F = np.logspace(-1, 3, 300)


def _labels(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _save(fig, tmp_path, name):
    path = tmp_path / name
    fig.savefig(path, dpi=60)
    assert path.stat().st_size > 5000
    with open(path, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"


def test_bode_plot_overlays_and_published_markers(tmp_path):
    g1 = frequency_response(control.tf([400], [1, 8, 400]), F)
    g2 = frequency_response(control.tf([400], [1, 30, 400]), F)
    pub = [{"label": "paper, Fig. 7", "f_hz": [1.0, 3.2], "mag_db": [0.1, 3.5]},
           {"label": "paper phase", "f_hz": 3.2, "phase_deg": -90.0}]
    fig = bode_plot([("z = 0.2", g1), ("z = 0.75", g2)], title="Force loop", published=pub,
                    mag_label="|F/F_ref|")
    assert isinstance(fig, Figure)
    ax_m, ax_p = fig.axes
    assert ax_m.get_ylabel() == "|F/F_ref| [dB]" and ax_p.get_ylabel() == "Phase [deg]"
    assert ax_p.get_xlabel() == "Frequency [Hz]"
    assert ax_m.get_xscale() == "log" and ax_p.get_xscale() == "log"
    assert _labels(ax_m) == ["z = 0.2", "z = 0.75", "paper, Fig. 7"]
    assert _labels(ax_p) == ["z = 0.2", "z = 0.75", "paper phase"]
    # the published markers are drawn at the given coordinates
    line = [l for l in ax_m.get_lines() if l.get_label() == "paper, Fig. 7"][0]
    np.testing.assert_allclose(line.get_xdata(), [1.0, 3.2])
    np.testing.assert_allclose(line.get_ydata(), [0.1, 3.5])
    assert fig.get_suptitle() == "Force loop"
    _save(fig, tmp_path, "bode.png")
    with pytest.raises(ValueError, match="mag_db"):
        bode_plot([("a", g1)], published=[{"label": "bad", "f_hz": 1.0}])


def test_step_plot_with_published_overshoot_and_settling(tmp_path):
    t = np.linspace(0, 1, 500)
    y = 1 - np.exp(-5 * t) * np.cos(20 * t)
    pub = [{"label": "paper", "overshoot": 20.0, "final_value": 1.0, "peak_time": 0.15,
            "settling_time": 0.8}, {"label": "paper samples", "t": [0.2, 0.4], "y": [1.1, 0.95]}]
    fig = step_plot([("simulated", t, y)], title="Step", published=pub, ylabel="Force", unit="N")
    (ax,) = fig.axes
    assert ax.get_xlabel() == "Time [s]" and ax.get_ylabel() == "Force [N]"
    labels = _labels(ax)
    assert labels[0] == "simulated"
    assert "paper: overshoot 20 %" in labels and "paper: settling time 0.8 s" in labels
    assert "paper: peak time 0.15 s" in labels and "paper samples" in labels
    hline = [l for l in ax.get_lines() if l.get_label() == "paper: overshoot 20 %"][0]
    np.testing.assert_allclose(hline.get_ydata(), [1.2, 1.2])
    _save(fig, tmp_path, "step.png")


def test_impedance_plot_units(tmp_path):
    k, m = 5000.0, 2.0
    G = control.tf([k * m, 0], [m, 0, k])          # F/V of a mass on a spring
    Z = frequency_response(output_impedance(G), F)
    fig = impedance_plot([("SEA, motor free", Z)], published=[
        {"label": "spring k", "f_hz": [500.0, 1000.0], "mag_db": [20 * np.log10(k)] * 2}])
    (ax,) = fig.axes
    assert ax.get_ylabel() == "Impedance |Z| [dB re 1 N/m]"
    assert ax.get_xlabel() == "Frequency [Hz]" and ax.get_xscale() == "log"
    assert _labels(ax) == ["SEA, motor free", "spring k"]
    fig2 = impedance_plot([("rotary", Z)], unit="N m/rad", phase=True)
    assert fig2.axes[0].get_ylabel() == "Impedance |Z| [dB re 1 N m/rad]"
    assert fig2.axes[1].get_ylabel() == "Phase [deg]"
    _save(fig, tmp_path, "impedance.png")
