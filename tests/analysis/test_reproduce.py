"""The reproduction registry, report and CLI, and the Leal Junior et al. (2016) claim rows."""

import json
import math

import numpy as np
import pytest

from analysis.reproduce.registry import Claim, Outcome, claims_for, evaluate


def _claim(**kw):
    base = dict(id="x", paper="leal_junior_2016", where="Table 1", quantity="q", published=10.0,
                unit="Hz", compute=lambda ws: Outcome(10.5))
    base.update(kw)
    return Claim(**base)


def test_verdict_rules():
    assert evaluate(_claim(), None).verdict == "reproduced"
    far = _claim(compute=lambda ws: Outcome(20.0, explanation="because", explained=False))
    assert evaluate(far, None).verdict == "not reproduced"
    expl = _claim(compute=lambda ws: Outcome(20.0, explanation="K is 2x", explained=True))
    assert evaluate(expl, None).verdict == "differs - explained"
    nan = _claim(compute=lambda ws: Outcome(float("nan")))
    assert evaluate(nan, None).verdict == "not reproduced"
    assert _claim(check="greater", published=5.0).within(6.0)
    assert not _claim(check="less", published=5.0).within(6.0)


def test_a_failing_computation_is_reported_not_raised():
    def boom(ws):
        raise RuntimeError("no model")
    row = evaluate(_claim(compute=boom), None)
    assert row.verdict == "not reproduced" and "no model" in row.error


def test_bad_claims_are_rejected():
    with pytest.raises(ValueError, match="paper"):
        _claim(paper="nobody_2020")
    with pytest.raises(ValueError, match="check"):
        _claim(check="about")
    with pytest.raises(ValueError, match="unknown paper"):
        claims_for("nobody_2020")


def test_every_issue_claim_is_registered():
    ids = {c.id for c in claims_for("leal_junior_2016")}
    for key in ("esea_s2", "hsea_s3", "esea_s4", "hsea_s4"):
        for q in ("bandwidth", "phase", "resonance", "overshoot", "settling"):
            assert f"{key}_{q}" in ids
    for extra in ("esea_s4_impedance_hf", "hsea_s4_impedance_hf", "esea_s4_impedance_peaks",
                  "impedance_hsea_lower", "hsea_power_density", "esea_power_density",
                  "hsea_dynamic_range", "esea_dynamic_range", "esea_tuning_kp", "esea_tuning_ki",
                  "esea_tuning_kd", "hsea_tuning_kp", "hsea_tuning_ki", "hsea_tuning_kd"):
        assert extra in ids
    for c in claims_for("leal_junior_2016"):
        assert c.how, f"{c.id} does not say how it is computed"


#: the tests that read the ``report`` fixture (tests/analysis/conftest.py) share one xdist
#: worker (scripts/test.sh runs ``--dist loadgroup``): the Leal Junior report is computed once
LEAL_REPORT = pytest.mark.xdist_group("leal_junior_2016_report")


@LEAL_REPORT
def test_report_files(report):
    out, rows = report
    md = (out / "report.md").read_text()
    data = json.loads((out / "report.json").read_text())
    assert len(data["rows"]) == len(rows) == len(claims_for("leal_junior_2016"))
    for rid in rows:
        assert f"| {rid} |" in md
    for name in data["extra"]["leal_junior_2016"]["figures"]:
        assert (out / name).stat().st_size > 10_000
    assert "How the ambiguous Table 1 readings" in md
    # the readings against the section's claims: the documented ESEA reproduces the resonance
    # (> 200 Hz) only; the Sec. 4 spring reading K = K_H reproduces three, none all five
    assert "| spring K = K_H = 3.336e6 N/m | yes | 249 | 131 ok | 777 ok | 69.6 | 0.036 ok | 3/5 |" in md
    assert ("the interpretation reproduces 1 of 5; 'spring K = K_H = 3.336e6 N/m' reproduces "
            "the most, 3; no reading of these values reproduces all of them") in md


@LEAL_REPORT
def test_every_difference_carries_a_note(report):
    _, rows = report
    for r in rows.values():
        assert r.verdict in ("reproduced", "differs - explained", "not reproduced")
        if r.verdict != "reproduced":
            assert r.error or r.outcome.explanation, r.claim.id


@LEAL_REPORT
def test_published_numbers_we_reproduce(report):
    """Rows whose published values follow from complete parameters (tolerances as registered)."""
    _, rows = report
    # (P_s - P_t) A * 0.5 m/s / 1.5 kg: 100 bar gauge on 4.91e-4 m^2 is 4910 N.
    assert rows["hsea_power_density"].outcome.value == pytest.approx(4910 * 0.5 / 1.5, rel=1e-3)
    assert rows["hsea_power_density"].verdict == "reproduced"
    assert rows["esea_dynamic_range"].outcome.value == pytest.approx(150.0, rel=1e-9)
    # The arm mode sqrt((K + K_L)/M) of Table 1 is the > 200 Hz resonance.
    f_arm = math.sqrt((3.27e4 + 3.303e6) / 1.261) / (2 * math.pi)
    assert rows["esea_s2_resonance"].outcome.value == pytest.approx(f_arm, rel=0.01)
    # The paper's tuning method on our plant: Kp within 10 % of Table 2, crossover at ~40 Hz.
    assert rows["esea_tuning_kp"].verdict == "reproduced"
    assert rows["esea_tuning_kp"].outcome.details["crossover_hz"] == pytest.approx(42.7, rel=0.02)
    # The spring sets the high-frequency impedance: 20 log10(3.336e6) = 130.46 dB.
    assert rows["esea_s4_impedance_hf"].outcome.value == pytest.approx(130.46, abs=0.1)


@LEAL_REPORT
def test_hsea_runs_the_papers_method_and_every_row_has_a_number(report):
    """Table 4's gains are unstable on the Table 3 plant for every useful valve flow gain; the
    Sec. 3 and Sec. 4 set-ups run the paper's own tuning method and every HSEA row has a value."""
    _, rows = report
    hsea = {k: r for k, r in rows.items() if "hsea" in k}
    assert len(hsea) == 18
    for k, r in hsea.items():
        assert r.outcome.value is not None and np.isfinite(r.outcome.value), k
        assert r.verdict in ("reproduced", "differs - explained"), (k, r.verdict)
    assert "retuned by the paper's method" in rows["hsea_s3_bandwidth"].outcome.explanation
    assert rows["hsea_s3_bandwidth"].outcome.value == pytest.approx(69.76, rel=0.01)
    assert rows["hsea_s3_settling"].verdict == "reproduced"
    assert rows["hsea_s3_settling"].outcome.value == pytest.approx(0.0209, rel=0.05)
    assert rows["hsea_s3_overshoot"].outcome.value == pytest.approx(13.8, rel=0.03)
    # Sec. 4: the 0.02 s specification is not admissible on that plant; 0.022 s is
    assert "first that has is 0.022 s" in rows["hsea_s4_bandwidth"].outcome.explanation
    assert rows["hsea_s4_resonance"].outcome.value == pytest.approx(906.4, rel=0.01)
    assert rows["hsea_s4_impedance_peaks"].outcome.value == 2.0
    assert rows["impedance_hsea_lower"].outcome.value < 0
    # the tuned kp scales as 1/K_Q: Table 4's kp is its output for K_Q ~ 1.0e-10 m^3/s/V
    assert rows["hsea_tuning_kp"].outcome.value == pytest.approx(2.289e-4, rel=1e-3)
    assert rows["hsea_tuning_kp"].outcome.details["kq_for_published"] == pytest.approx(
        1.02e-10, rel=0.01)


@LEAL_REPORT
def test_hsea_flow_gain_inference(report_and_workspace):
    """With the Table 4 gains no valve flow gain meets any Sec. 3.3 claim: the loop is stable
    only below 7.15e-11 m^3/s/V, where the bandwidth is at most 10.5 Hz (the inference the
    report's HSEA rows and valve flow gain table were written from)."""
    from analysis.reproduce.leal_junior_2016_readings import hsea_flow_gain_inference
    inf = hsea_flow_gain_inference(report_and_workspace[2])
    assert inf["kq_stable_max"] == pytest.approx(7.15e-11, rel=0.01)
    assert max(m["bandwidth_hz"] for _, m in inf["grid"]) == pytest.approx(10.5, rel=0.02)
    assert all(v is None for v, _ in inf["needed"].values())
    assert not any(inf["fit"].within.values())
    assert "bandwidth_hz" in inf["fit"].pulls["kq"]["up"]
    assert "phase_lag_deg" in inf["fit"].pulls["kq"]["down"]
    kq = inf["kq_for_gain"]
    assert kq["kp"] == pytest.approx(1.02e-10, rel=0.01)
    assert kq["ki"] / kq["kp"] == pytest.approx(4.26, rel=0.01)


def test_cli(tmp_path, capsys):
    from analysis.cli import main
    assert main(["list"]) == 0
    assert "esea_s2_bandwidth" in capsys.readouterr().out
    with pytest.raises(SystemExit) as e:
        main(["reproduce", "nobody_2020", "--out", str(tmp_path)])
    assert e.value.code == 2


@pytest.fixture(scope="module")
def calanca(tmp_path_factory):
    from analysis.reproduce.report import run
    out = tmp_path_factory.mktemp("calanca")
    rows = run("calanca_sel", str(out), progress=False)
    return out, {r.claim.id: r for r in rows}


def test_calanca_rows(calanca):
    out, rows = calanca
    assert len(rows) == len(claims_for("calanca_sel"))
    # eq. (6) for the Sec. IV tube: 3 E I / L with I = pi (R^4 - r^4)/4.
    I = math.pi * (0.010 ** 4 - 0.0095 ** 4) / 4
    assert rows["sel_stiffness_identified"].outcome.value == pytest.approx(3 * 3e9 * I / 0.35, rel=1e-9)
    assert rows["sel_stiffness_identified"].verdict == "differs - explained"
    # eq. (10) as printed: static error 1/(P + 1) = 20 % for P = 4.
    assert rows["exp1_sel_static_error"].outcome.value == pytest.approx(20.0, abs=0.3)
    assert rows["exp1_sel_static_error"].outcome.details["feedforward_error"] < 1e-3
    # Experiment 3: masked motor inertia (J_m + J_DT)/(P + 1), and + J_RLFS for the SEA.
    assert rows["exp3_sel_inertia_linear"].outcome.value == pytest.approx(20.86e-3 / 5, rel=0.02)
    assert rows["exp3_sea_inertia_linear"].outcome.value == pytest.approx(20.86e-3 / 5 + 10.6e-3,
                                                                          rel=0.02)
    # Experiment 1: the set-ups differ in the series stiffness alone (each at the other's gives
    # the other's rise); Table I's k_eq > k makes the SEL faster, the paper's 10 ms lies between
    # the rises at eq. (6)'s and Table I's link stiffness; the SEA's 9 ms stays unexplained.
    sel, sea = rows["exp1_sel_rise_time"], rows["exp1_sea_rise_time"]
    assert sel.outcome.details["swapped_stiffness_rise"]["sel"] == pytest.approx(sea.outcome.value, abs=2e-4)
    assert sea.outcome.details["swapped_stiffness_rise"]["sea"] == pytest.approx(sel.outcome.value, abs=2e-4)
    assert sel.outcome.value < sea.outcome.value
    need = sel.outcome.details["stiffness_needed"]
    assert sel.outcome.details["eq6_stiffness"] < need["sel"] < 102.0 and need["sel"] < need["sea"] < 78.0
    assert sel.outcome.details["eq6_rise"] > 0.010 > sel.outcome.value
    assert sel.verdict == "differs - explained" and sea.verdict == "not reproduced"
    # Proposition 2: the SEL's impact torque is lower.
    assert rows["exp2_peak_ratio"].outcome.value < 1.0
    # Proposition 3 with a one-sample delay: the exact bound is below d_m/(kT).
    assert rows["appendix_prop3_delay1"].outcome.value == pytest.approx(2 / 3, rel=0.02)
    for name in json.loads((out / "report.json").read_text())["extra"]["calanca_sel"]["figures"]:
        assert (out / name).stat().st_size > 10_000


def test_calanca_joint_readings(calanca):
    """Experiment 1 read jointly: the documented reading is the report's rows, the shared
    unstated values (delay, d_m) keep the SEL the faster, each rise is reproduced by its own
    series stiffness, and the SEL's needs a k_eq that Table I's identified 102 does not allow."""
    from analysis.reproduce import calanca_sel as mod
    out, rows = calanca
    d = mod.joint_readings(mod.Workspace())
    by = {r.name: r for r in d["rows"]}
    doc = d["rows"][0]
    assert doc.name == "documented set"
    for c in ("sel", "sea"):
        assert doc.outputs[f"exp1_{c}_rise_time"] == pytest.approx(
            rows[f"exp1_{c}_rise_time"].outcome.value, abs=1e-4)
    both = by["both stiffnesses the rises need"]
    assert both.within["exp1_sel_rise_time"] and both.within["exp1_sea_rise_time"]
    assert not both.within["sel_stiffness_identified"]       # k_eq 49.8 against 102
    assert both.values["k_eq"] == pytest.approx(d["stiffness_needed"]["sel"])
    shared = [r for r in d["rows"] if r.values["k_eq"] == doc.values["k_eq"]
              and r.values["k"] == doc.values["k"]]
    assert len(shared) == 6
    assert all(r.outputs["exp1_sel_rise_time"] < r.outputs["exp1_sea_rise_time"] for r in shared)
    assert not any(r.within["exp1_sel_rise_time"] for r in shared)
    assert max(r.n_within for r in d["rows"]) < len(d["targets"])   # no one set gives all
    md = (out / "report.md").read_text()
    assert "### Joint readings of the unstated values (Experiment 1)" in md
    assert "no k_eq gives the rise and the identified stiffness together" in md


def test_power_density_and_dynamic_range_like_with_like():
    """ESEA power density by the paper's own definition (stated force x stated continuous speed
    / mass), the model's peak-speed figure beside it; the HSEA dynamic range notes that the
    paper's stated 4.9 kN and 3 N give 1633, not its 1500."""
    from analysis.reproduce.registry import claims_for, evaluate
    from diagrams.cases import leal_junior_2016 as leal
    rows = {c.id: c for c in claims_for("leal_junior_2016")}
    pd = evaluate(rows["esea_power_density"], None)
    assert pd.outcome.value == pytest.approx(450 * 0.134 / 3.7, rel=1e-12)
    assert pd.verdict == "reproduced"
    assert pd.outcome.details["pd_model_speed"] > pd.outcome.value     # the peak, not continuous
    dr = evaluate(rows["hsea_dynamic_range"], None)
    assert "give 1633, not its 1500" in dr.outcome.explanation
    assert leal.STATED["hsea_max_force"] == 4.9e3
