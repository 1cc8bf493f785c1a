"""PREHydrA claims (representative rows) and figures."""

import math
import os

import numpy as np
import pytest

from analysis.reproduce import prehydra as m
from analysis.reproduce import registry
from diagrams.cases import prehydra as case

CLAIMS = {c.id: c for c in registry.REGISTRY if c.paper == m.PAPER}


@pytest.fixture(scope="module")
def ws():
    return m.Workspace()


def test_the_issue_claims_are_registered():
    for key in ("fig8_antiresonance", "fig8_resonance_60mm", "fig8_resonance_185mm",
                "fig10_fixed_load_band", "force_crossover", "force_phase_margin",
                "motion_crossover", "motion_phase_margin", "fig14_mae_5p5hz",
                "fig14_mae_grows_with_frequency", "fig16_overshoot_0p35s",
                "fig16_min_pressure_0p35s", "fig3_return_force", "fig16_step_for_0892"):
        assert f"prehydra_{key}" in CLAIMS
    for ts in ("3", "2", "1", "0.5", "0.35"):
        assert f"prehydra_fig16_ref_velocity_{ts}s" in CLAIMS
        assert f"prehydra_fig16_actuator_velocity_{ts}s" in CLAIMS
    assert all(c.how for c in CLAIMS.values())
    # the published values are the case's stated numbers, one definition each
    assert {c.id: c.published for c in CLAIMS.values()} == case.STATED


def test_antiresonance_is_the_gravity_pendulum_and_differs_explained(ws):
    row = registry.evaluate(CLAIMS["prehydra_fig8_antiresonance"], ws)
    want = np.sqrt(4 * 9.81 * 0.4 * np.cos(16 * np.pi / 180) / 0.48) / (2 * np.pi)
    assert row.outcome.value == pytest.approx(want, rel=1e-4)
    assert row.verdict == "differs - explained"
    assert registry.evaluate(CLAIMS["prehydra_fig8_antiresonance_spread"], ws).verdict == "reproduced"


def test_resonance_at_60mm_is_the_spring_pendulum_mode(ws):
    # 3.32 Hz: inside the paper's "between 3 and 10 Hz" (Sec. V), below the spring-only
    # estimate sqrt((m g l cos + k r^2)/J) = 3.44 Hz because the fluid column is in series
    row = registry.evaluate(CLAIMS["prehydra_fig8_resonance_60mm"], ws)
    assert row.outcome.value == pytest.approx(3.32, abs=0.02)
    assert row.outcome.details["spring_only_estimate"] == pytest.approx(3.437, abs=0.002)
    assert row.verdict == "reproduced"


@pytest.mark.parametrize("cid", ["prehydra_fig8_resonance_185mm",
                                 "prehydra_motion_crossover", "prehydra_motion_phase_margin",
                                 "prehydra_fig16_ref_velocity_0.35s",
                                 "prehydra_fig16_actuator_velocity_0.35s",
                                 "prehydra_fig16_step_for_0892", "prehydra_fig3_return_force",
                                 "prehydra_weight_on_actuator"])
def test_reproduced_rows(ws, cid):
    row = registry.evaluate(CLAIMS[cid], ws)
    assert row.verdict == "reproduced", (row.outcome and row.outcome.explanation, row.error)


def test_force_loop_rows_carry_a_quantified_explanation(ws):
    for cid in ("prehydra_force_crossover", "prehydra_force_phase_margin"):
        row = registry.evaluate(CLAIMS[cid], ws)
        assert row.error == "" and math.isfinite(row.outcome.value)
        assert row.verdict in ("reproduced", "differs - explained")
    fc, pm = ws.force_loop(m._design_arm())
    assert 10.0 < fc < 150.0 and 0.0 < pm < 120.0       # a stable crossover above the notch


def test_fast_swing_row_runs_and_the_column_never_pulls(ws):
    row = registry.evaluate(CLAIMS["prehydra_fig16_min_pressure_0p35s"], ws)
    assert row.error == ""
    run = ws.motion_run(0.35)
    assert run["min_pressure"] >= 2.3e3 - 1e-6
    assert 0.6 < run["max_output_velocity"] < 1.4        # paper: 0.8 m/s measured


def test_figures(ws, tmp_path, monkeypatch):
    monkeypatch.setattr(m, "FAST", True)
    monkeypatch.setitem(m.PROTOCOL, "excitation_frequencies", (5.5,))
    monkeypatch.setitem(m.PROTOCOL, "fast_step_times", (0.35,))
    out = m.write_figures_and_tables(ws, str(tmp_path))
    for name in out["json"]["figures"]:
        assert os.path.getsize(tmp_path / name) > 5000
    assert "intro" in out and out["sections"]


def test_fixed_load_band_depends_on_the_criterion(ws):
    """Fig. 10 states no criterion: 3 dB (the row's) gives 13.3 Hz, a factor 2 (6 dB) the
    paper's about 10 Hz; the row says so and is explained."""
    row = registry.evaluate(CLAIMS["prehydra_fig10_fixed_load_band"], ws)
    by_db = row.outcome.details["edge_by_db"]
    assert by_db[3.0] == pytest.approx(row.outcome.value)
    assert by_db[3.0] > by_db[6.0] > by_db[10.0]
    assert by_db[6.0] == pytest.approx(10.0, rel=0.10)
    assert row.verdict == "differs - explained"


def test_pressure_dip_is_the_piston_force_balance(ws):
    """The dip moves by 1/A per N of return pretension; the paper's < 0.5 bar needs a
    pretension a few N below the assumed 80 N."""
    row = registry.evaluate(CLAIMS["prehydra_fig16_min_pressure_0p35s"], ws)
    d = row.outcome.details
    area = case.PREHYDRA.hydraulics.area_b
    assert d["bar_per_newton"] == pytest.approx(1e-5 / area, rel=0.02)
    assert d["min_pressure_at_pretension_tried"] < 0.5 < row.outcome.value
    assert 70.0 < d["pretension_needed"] < 80.0
    assert row.verdict == "differs - explained"
    over = registry.evaluate(CLAIMS["prehydra_fig16_overshoot_0p35s"], ws)
    assert over.outcome.details["paper_swing_overshoot_deg"] == pytest.approx(16.1, abs=0.1)
    assert 5.0 < over.outcome.value < over.outcome.details["paper_swing_overshoot_deg"]
    # the pretension tried is one more unstated value of the same run (one spelling)
    tried = ws.motion_run(case.FASTEST_STEP, (("return_pretension", case.PRETENSION_TRIED),))
    assert tried["min_pressure"] / 1e5 == d["min_pressure_at_pretension_tried"]


_DOC = {n: u["documented"] for n, u in case.UNSTATED.items()}


@pytest.mark.parametrize("cid", ["prehydra_fig3_return_force", "prehydra_fig8_antiresonance",
                                 "prehydra_fig8_resonance_60mm", "prehydra_fig10_fixed_load_band",
                                 "prehydra_force_crossover", "prehydra_force_phase_margin",
                                 "prehydra_motion_phase_margin",
                                 "prehydra_fig16_min_pressure_0p35s"])
def test_joint_reading_of_the_documented_set_is_the_row(ws, cid):
    # the joint readings compute each row by the row's own computation: the documented set gives
    # the main rows' values
    got = m.reading_output(ws, cid, _DOC)
    assert got == pytest.approx(registry.evaluate(CLAIMS[cid], ws).outcome.value, rel=1e-9)


def test_joint_readings_move_the_force_loop_and_pull_against_the_resonance(ws):
    from analysis.calibrate import Target, value_needed
    c = CLAIMS["prehydra_force_crossover"]
    t = Target(c.id, c.published, tolerance=c.tolerance)
    # a slower drive velocity loop alone gives the paper's 30 Hz crossover (26.4 Hz), below the
    # 3 x 30 Hz of the cascade rule the documented 100 Hz follows
    fv, seen = value_needed(lambda v: {t.id: m.reading_output(ws, t.id, v)}, t,
                            "velocity_bandwidth", case.unstated_bounds("velocity_bandwidth"),
                            base=_DOC, rtol=0.02, max_evals=8)
    assert 24.0 < fv < 29.0 < case.CASCADE_FACTOR * c.published
    at = dict(_DOC, velocity_bandwidth=fv)
    assert m.reading_output(ws, t.id, at) == pytest.approx(c.published, rel=0.02)
    assert 55.0 < m.reading_output(ws, "prehydra_force_phase_margin", at) < 92.0
    # the crossover row names that trade (the same value, computed by the row)
    assert f"drive velocity loop at f_v = {fv:.3g} Hz" in m._crossover_by_drive(ws)
    # a softer column (0.136 GPa) gives it too, but puts the 60 mm resonance below 3 Hz
    soft = dict(_DOC, fluid_bulk_modulus=0.136e9)
    assert m.reading_output(ws, t.id, soft) == pytest.approx(c.published, rel=0.05)
    assert m.reading_output(ws, "prehydra_fig8_resonance_60mm", soft) < 3.0 < \
        m.reading_output(ws, "prehydra_fig8_resonance_60mm", _DOC)
    # no unstated value moves the anti-resonance (the stated m, l, J set it)
    assert m.reading_output(ws, "prehydra_fig8_antiresonance", soft) == pytest.approx(
        m.reading_output(ws, "prehydra_fig8_antiresonance", _DOC), rel=1e-6)
    with pytest.raises(ValueError, match="unknown unstated value"):
        case.variant(case.PREHYDRA, (("seal_mass", 1.0),))


def test_joint_reading_pretension_lowers_the_dip(ws):
    # the pretension the min-pressure row computes (73.7 N) puts the simulated dip on the bound
    need = registry.evaluate(CLAIMS["prehydra_fig16_min_pressure_0p35s"], ws).outcome.details[
        "pretension_needed"]
    lo, hi = case.unstated_bounds("return_pretension")
    assert lo == pytest.approx(57.2) and lo < need < _DOC["return_pretension"] < hi
    p = m.reading_output(ws, "prehydra_fig16_min_pressure_0p35s", dict(_DOC, return_pretension=need))
    assert p == pytest.approx(0.5, abs=0.01)
