"""Claims of Penzlin et al., "Design and Analysis of a Clutched Parallel Elastic Actuator" (2019):
a few representative rows (step, spring fit, the first two ILC iterations)."""

import numpy as np
import pytest

from analysis.reproduce import penzlin_2019 as mod
from analysis.reproduce.registry import REGISTRY, evaluate

CLAIMS = {c.id: c for c in REGISTRY if c.paper == mod.PAPER}


@pytest.fixture(scope="module")
def ws():
    return mod.Workspace(cycles=2, parallel=False)


def test_claims_are_registered():
    assert {"fig12_settling_time", "fig12_current_limit", "eq13_spring_rate",
            "fig13_equal_tracking", "fig14_peak_power_rigid", "fig15_energy_spring"} <= set(CLAIMS)
    assert [CLAIMS[f"table5_rmse_iteration_{j}"].published for j in range(1, 8)] == \
        [6.48, 2.49, 1.65, 1.01, 0.53, 0.38, 0.26]


def test_step_rows(ws):
    row = evaluate(CLAIMS["fig12_current_limit"], ws)
    assert row.verdict == "reproduced"
    assert row.outcome.value <= 8.0 * 1.01
    st = evaluate(CLAIMS["fig12_settling_time"], ws)
    assert 0.2 < st.outcome.value < 0.9
    assert st.outcome.details["peak_current"] == pytest.approx(row.outcome.value)


def test_spring_fit_rows(ws):
    k = evaluate(CLAIMS["eq13_spring_rate"], ws)
    # pendulum torque along the Table 4 reference: K ~ 2 N m/rad, a poor fit (R^2 ~ 0.02)
    assert k.outcome.value == pytest.approx(2.06, abs=0.05)
    assert k.outcome.details["r2"] < 0.05
    assert k.verdict == "differs - explained"
    d = ws.torque_demand()
    assert d["rms_out_spring"] > 1.5 * d["rms_out_rigid"]
    assert d["f_natural_rigid"] == pytest.approx(np.sqrt(19.62 / 2.125) / (2 * np.pi), rel=1e-3)


def test_first_ilc_iterations(ws, monkeypatch):
    r1 = evaluate(CLAIMS["table5_rmse_iteration_1"], ws)
    ws.gait("rigid")
    # iteration 2 misses Table 5 on the documented L, so its row also reads the run with L
    # scaled (PROTOCOL["ilc_trial_scale"]); that second gait run is not what this test checks:
    # hand the row the documented run for it (the scaled rows are checked by the report)
    documented = ws.gait
    monkeypatch.setattr(ws, "gait", lambda config, learning_scale=1.0: documented(config))
    # nor the 2-cycle runs with other learning functions its text quotes (four runs)
    monkeypatch.setattr(ws, "first_learning_steps", lambda: [((0.0, 1.0), 2.79)])
    r2 = evaluate(CLAIMS["table5_rmse_iteration_2"], ws)
    assert 3.0 < r1.outcome.value < 10.0
    assert r2.outcome.value < 0.6 * r1.outcome.value        # the ILC learns from cycle 1
    assert "engaged" not in ws._gaits          # serial workspace: only what was asked
    assert evaluate(CLAIMS["table5_rmse_iteration_7"], ws).verdict == "not reproduced"  # not run


def test_spring_rows_are_explained_only_where_the_spring_cannot_help(ws):
    """The spring adds gear-output load on this bench (torque demand, no simulation): a
    reduction row is explained when our reduction stays under the tolerance, never when the
    spring does reduce the metric by more."""
    assert mod._spring_adds_load(ws)

    class _Fixed:
        def __init__(self, rigid, engaged):
            self.cycles, self._v = 7, dict(rigid=rigid, engaged=engaged)

        def eval_cycle(self, config):
            return {"peak_current": self._v[config]}

        def torque_demand(self):
            return ws.torque_demand()
    compute = mod._reduction("peak_current", None, 25.7)
    assert compute(_Fixed(6.2, 8.0)).explained            # the spring raises the peak
    assert compute(_Fixed(6.2, 6.1)).explained            # 1.6 % < 10 %: no real reduction
    assert not compute(_Fixed(6.2, 4.6)).explained        # 26 %: the spring helps, no excuse


def test_table5_row_is_explained_by_the_scaled_learning_function_only_where_it_fits():
    """A Table 5 row off on the documented L reads the run with L scaled: explained where that
    run's iteration is within the tolerance, with both sequences in the text."""
    documented = [6.27, 2.81, 1.43, 0.73, 0.42, 0.33, 0.26]
    scaled = [6.27, 3.38, 1.62, 0.91, 0.56, 0.36, 0.26]

    class _Ws:
        cycles, parallel, _gaits = 7, False, {}

        def gait(self, config, learning_scale=1.0):
            seq = documented if learning_scale == 1.0 else scaled
            return {"cycles": [{"rmse_deg": v} for v in seq]}

        def first_learning_steps(self):
            return [((0.6, 0.6), 2.94), ((0.0, 1.0), 2.79)]
    for j, explained in ((3, True), (2, False)):
        o = mod._rmse(j)(_Ws())
        assert o.value == documented[j - 1] and o.explained is explained
        assert f"{scaled[j - 1]:.3f} deg" in o.explanation
        assert ("accounts for the difference" in o.explanation) is explained
    # iteration 2: the other learning functions' first steps, and the floor they share
    text = mod._rmse(2)(_Ws()).explanation
    assert "(0.6, 0.6): 2.94, (0, 1): 2.79" in text
    assert "none below 2.79 deg, 12 % above the paper's 2.49" in text
    assert mod._rmse(7)(_Ws()).explanation.count("scaled") == 0      # within on the documented L


def test_run_gait_refuses_two_learning_functions():
    with pytest.raises(ValueError, match="learning = .* and learning_scale = 0.7 given together"):
        mod.run_gait("rigid", 1, learning_scale=0.7, learning=(0.0, 1.0))


def test_settling_read_to_one_encoder_count(ws):
    """The step creeps in without overshoot: within one 0.11 deg count of the set point (and
    half a count) it is about 0.6 s, the paper's value; the row keeps the 2 % band."""
    st = evaluate(CLAIMS["fig12_settling_time"], ws)
    d = st.outcome.details
    assert st.outcome.value == pytest.approx(d["settling_time"])
    assert d["settling_time"] < d["one_count_time"] < d["half_count_time"]
    assert d["one_count_time"] == pytest.approx(0.6, rel=0.10)
    assert d["half_count_time"] == pytest.approx(0.6, rel=0.10)
    assert st.verdict == "differs - explained"


def test_rigid_peak_current_is_read_per_learned_cycle():
    """Explained only when a learned cycle gives both the paper's peak current and its RMS
    power within the tolerance and the paper's value is inside the per-cycle range."""
    def ws_of(peaks, rms):
        class _Ws:
            def gait(self, config, learning_scale=1.0):
                return {"cycles": [{"peak_current": p, "electrical_power": {"rms": r}}
                                   for p, r in zip(peaks, rms)]}
        return _Ws()
    text, ok = mod._current_by_cycle(ws_of([8.7, 7.5, 7.7, 7.6, 6.8, 6.5, 6.2],
                                           [20.6, 31.2, 30.9, 29.5, 27.6, 26.8, 25.2]), 7.0)
    assert ok and "cycles 4, 5, 6 give both" in text
    _, ok = mod._current_by_cycle(ws_of([8.7, 7.5, 6.2], [20.6, 31.2, 25.2]), 7.0)
    assert not ok                                  # cycle 2's current fits, not its RMS power
    _, ok = mod._current_by_cycle(ws_of([8.7, 6.0, 5.9], [20.6, 26.9, 26.9]), 7.0)
    assert not ok                                  # 7.0 A outside the learned cycles' range


def test_joint_readings_of_the_unstated_values(monkeypatch):
    """Every reading (L scale x learned cycle x energy x settling band) against every claim it
    moves, from fixed per-cycle numbers (no simulation): what each claim needs alone, which
    claims pull against each other, and that the spring rows have no value under L scaled."""
    from analysis.reproduce.registry import Outcome

    def cycles(rmse, cur, peak, rms, en, net):
        return [dict(rmse_deg=a, peak_current=b, electrical_power=dict(
            peak=c, rms=d, energy=e, net_energy=f)) for a, b, c, d, e, f in
            zip(rmse, cur, peak, rms, en, net)]
    runs = {("rigid", 1.0): cycles([6.27, 2.81, 1.43], [8.7, 7.5, 6.2], [50, 72, 66],
                                   [20, 31, 26], [22, 35, 26.6], [13, 19, 14.9]),
            ("rigid", 0.7): cycles([6.27, 3.38, 1.62], [8.7, 6.7, 7.2], [50, 65, 68],
                                   [20, 27, 29], [22, 30, 29], [13, 17, 15]),
            ("engaged", 1.0): cycles([6.32, 2.85, 1.45], [8.7, 5.6, 8.0], [57, 73.5, 98.8],
                                     [21, 29, 26.6], [23, 34, 26.5], [12.8, 20.8, 14.8])}

    class _Ws:
        cycles = 3

        def gait(self, config, learning_scale=1.0):
            return {"cycles": runs[(config, learning_scale)]}
    monkeypatch.setattr(mod, "_settle", lambda ws: Outcome(0.42, details=dict(
        settling_time=0.42, one_count_time=0.55)))
    ws = _Ws()
    d = mod.joint_readings(ws)
    assert len(d["rows"]) == 2 * 2 * 2 * 2 and len(d["targets"]) == 16
    doc = d["documented"]
    assert doc.name == "L x 1, cycle 3, positive energy, 2 % band"
    # documented: iteration 1 (6.27 / 6.48) and the rigid RMS power (26 / 26.9) only
    assert [k for k, v in doc.within.items() if v] == ["table5_rmse_iteration_1",
                                                       "fig14_rms_power_rigid"]
    # the reduction is compared as spring / rigid with the equivalent tolerance: cycle 2 gives
    # 1 - 5.6 / 7.5 = 25.3 % of the paper's 25.7 %, inside 10 %
    r2 = next(r for r in d["rows"] if r.name == "L x 1, cycle 2, positive energy, 2 % band")
    assert r2.outputs["fig15_reduction_peak_current"] == pytest.approx(5.6 / 7.5)
    assert r2.within["fig15_reduction_peak_current"] and r2.within["fig13_peak_current_spring"]
    assert mod._reading_cell("fig15_reduction_peak_current", r2) == "25.3 ok"
    # under L scaled the spring rows and the reductions have no value
    scaled = next(r for r in d["rows"] if r.values["L"] == 0.7)
    assert len(scaled.within) == 8 and "fig15_energy_spring" not in scaled.outputs
    # what each claim needs alone
    n = d["needs"]
    assert n["fig12_settling_time"] == [(("band", "one count"),)]
    assert n["table5_rmse_iteration_3"] == [(("L", 0.7),)]           # 1.62 / 1.65
    assert n["table5_rmse_iteration_2"] == []                          # 2.81, 3.38 / 2.49
    assert n["fig15_energy_spring"] == [(("L", 1.0), ("cycle", 3), ("energy", "net"))]
    assert n["fig15_reduction_peak_current"] == [(("L", 1.0), ("cycle", 2))]
    assert mod._needs_text("fig14_rms_power_rigid", n["fig14_rms_power_rigid"], d["rows"]) == \
        "L x 1: cycle 3; L x 0.7: cycles 2, 3"
    # the rigid RMS power needs cycle 3 under the documented L, the spring's peak current and
    # the reduction cycle 2: a pull; Table 5's iteration 3 needs L x 0.7, where the spring rows
    # have no value: apart, not a pull
    pairs = {(tuple(a), tuple(b)) for a, b in d["pulls"]}
    assert any("fig14_rms_power_rigid" in a and "fig15_reduction_peak_current" in b
               or "fig14_rms_power_rigid" in b and "fig15_reduction_peak_current" in a
               for a, b in pairs)
    assert any("table5_rmse_iteration_3" in a + b and "fig15_energy_spring" in a + b
               for a, b in map(lambda p: (tuple(p[0]), tuple(p[1])), d["apart"]))
    assert not d["any_all"]
    text, js = mod._readings_section(ws)
    assert text.startswith("### Joint readings of the unstated values")
    assert "No reading reproduces all 16" in text and "| 2/16 |" in text
    assert js["never"] == [k for k in n if not n[k]]
