"""The cross-actuator benchmark: each metric against a closed form or an independent computation."""

import control
import numpy as np
import pytest

from analysis import benchmark as bm
from analysis import closed_form as cf
from analysis.benchmark.tables import _COLUMNS
from analysis.frequency import bandwidth, frequency_response
from diagrams.cases import calanca_sel as calanca

# the report-section test reads the task rows from conftest's session cache, which
# test_benchmark_task.py fills: keep both modules in one xdist worker
pytestmark = pytest.mark.xdist_group("benchmark_task")


@pytest.fixture(scope="module")
def benchmark_rows():
    return bm.run_benchmark()


@pytest.fixture(scope="module")
def rows(benchmark_rows):
    return {r["key"]: r for r in benchmark_rows}


def test_sel_bandwidth_equals_the_closed_form(rows):
    tf = cf.transfer_function(cf.ideal_sel(), "tau_ref", "tau_s").evaluate(
        cf.sel_parameter_values(calanca.CALANCA_SEL))
    assert rows["calanca_sel"]["bandwidth_hz"] == pytest.approx(bandwidth(tf), rel=1e-6)


def test_sea_impedance_equals_the_closed_form(rows):
    y = cf.transfer_function(cf.ideal_sea(), "tau_p", "q").evaluate(
        cf.sel_parameter_values(calanca.CALANCA_SEA))
    for f, key in ((1.0, "z_1hz"), (10.0, "z_10hz")):
        z = 1.0 / abs(complex(control.evalfr(y, 2j * np.pi * f)))
        assert rows["calanca_sea"][key] == pytest.approx(z, rel=1e-8)


def test_zero_force_inertia_is_the_masked_motor_plus_the_link(rows):
    # PD torque control masks the motor-side inertia by (P + 1) (Calanca, Experiment 3)
    p = calanca.CALANCA_SEA
    expect = p.sea_link.inertia + p.motor.inertia / (1.0 + p.gains.p)
    assert rows["calanca_sea"]["apparent_inertia"] == pytest.approx(expect, rel=0.02)
    assert rows["calanca_sel"]["apparent_inertia"] == pytest.approx(
        p.motor.inertia / (1.0 + p.gains.p), rel=0.05)


def test_esea_loop_gain_closes_to_the_force_loop(rows):
    s = bm.SUBJECTS["esea_s4"]
    L, T = s.loop_gain(), s.force_loop()
    f = np.logspace(-1, 3, 15)
    Lf = frequency_response(L, f)
    closed = (Lf.mag * np.exp(1j * np.deg2rad(Lf.phase_deg)))
    Tf = frequency_response(T, f)
    np.testing.assert_allclose(closed / (1 + closed),
                               Tf.mag * np.exp(1j * np.deg2rad(Tf.phase_deg)), rtol=1e-6)
    assert rows["esea_s4"]["phase_margin_deg"] == pytest.approx(60.0, abs=1.0)  # tuned for 60


def test_stated_data_metrics_and_joint_equivalents(rows):
    r = rows["esea_s4"]
    assert r["power_density_w_per_kg"] == pytest.approx(450.0 * 0.134 / 3.7)
    assert r["dynamic_range"] == pytest.approx(150.0)
    a = bm.SUBJECTS["esea_s4"].moment_arm
    assert r["z_10hz_joint"] == pytest.approx(a ** 2 * r["z_10hz"])
    assert rows["calanca_sea"]["power_density_w_per_kg"] is None   # no stated mass: n/a


def test_unstable_loops_get_no_frequency_metrics_and_say_why(rows):
    # the Sec. 4 HSEA runs the gains of the paper's own method (Leal Junior 2016 report):
    # stable, 90.7 Hz, 60 deg phase margin
    r = rows["hsea_s4"]
    assert r["stable"] is True and r["bandwidth_hz"] == pytest.approx(90.72, rel=0.01)
    assert r["phase_margin_deg"] == pytest.approx(60.0, abs=0.5)
    # the same plant with the paper's Table 4 gains is unstable: no frequency metrics
    import dataclasses
    from analysis.workspaces.leal_junior_2016 import linearize_setup
    from diagrams.cases import leal_junior_2016 as leal
    s = dataclasses.replace(bm.SUBJECTS["hsea_s4"], key="hsea_table4", why_not={},
                            force_loop=lambda: linearize_setup(
                                "hsea", leal.LEAL_JUNIOR_2016_HSEA_SEC4, "force_reference",
                                "force"),
                            impedance=None, loop_gain=None)
    u = bm.linear_metrics(s)
    assert u["stable"] is False and u["bandwidth_hz"] is None and u["max_real_pole"] > 0
    text = bm.write_table(list(rows.values()) + [u])
    assert "force loop unstable" in text and "n/a" in text


def test_tracking_bandwidth_words():
    # the -3 dB crossing among the points that still track as a sinusoid, else a bound
    from analysis.benchmark.arm import _tracking_bandwidth
    from analysis.benchmark.figures import _bound_of
    from analysis.excitation import ExcitationResponse
    f = np.array([1.0, 2.0, 4.0, 8.0])

    def resp(db, coh):
        return ExcitationResponse(f_hz=f, response=10 ** (np.asarray(db) / 20) + 0j,
                                  amplitude=0.02, input="desired", output="angle",
                                  coherence=np.asarray(coh, dtype=float))
    bw, mark = _tracking_bandwidth(resp([0, -1, -5, -9], [1, 1, 1, 1]))
    x = (-3 + 1) / (-5 + 1)
    assert bw == pytest.approx(2 * 2 ** x, rel=1e-12) and mark is None
    assert _tracking_bandwidth(resp([-3.5, 0, 0, 0], [1] * 4))[1][0] == "< 1"
    assert _tracking_bandwidth(resp([0, 0, -1, -9], [1, 1, 0.5, 0.1]))[1][0] == "2-4"
    assert _tracking_bandwidth(resp([0, 0, -1, -1], [1] * 4))[1][0] == "> 8"
    assert _tracking_bandwidth(resp([0, 0, 0, 0], [0.2, 1, 1, 1]))[1][0] == "< 1"
    assert _bound_of(["2-4", ""]) == (2.0, 4.0) and _bound_of(["< 1", ""]) == (None, 1.0)


def test_errors():
    with pytest.raises(ValueError, match="why_not"):
        bm.Subject("x", "x", "x", "rotary", force_loop=None, why_not={"torque": ("no", "")})
    with pytest.raises(ValueError, match="unknown benchmark subject"):
        bm.run_benchmark(["warp_drive"])
    with pytest.raises(ValueError, match="domain"):
        bm.Subject("x", "x", "x", "angular", force_loop=lambda: None)
    with pytest.raises(ValueError, match="zero_force_band"):
        bm.Subject("x", "x", "x", "linear", force_loop=lambda: None, zero_force_band=(2.0, 1.0))


def test_report_section_and_figures(tmp_path, monkeypatch, shared_task_metrics, benchmark_rows):
    # under DRAKE_ACTUATORS_FAST=1 (scripts/test.sh) the arm metrics, the ISO check and the design
    # exploration run on bm.FAST_PROTOCOL's reduced grids: every table, figure and text is produced
    import copy

    from analysis.reproduce.report import write_markdown
    # the benchmark rows (this module's) and the task rows (conftest) are computed once
    monkeypatch.setattr(bm, "run_benchmark", lambda keys=None: copy.deepcopy(benchmark_rows)
                        if keys is None else pytest.fail("report_section asked for a subset"))
    monkeypatch.setattr(bm, "task_metrics", shared_task_metrics)
    sec = bm.report_section(str(tmp_path))
    for name in sec["json"]["figures"] + ["benchmark.md", "benchmark.json", "benchmark_task.md",
                                          "benchmark_task.json"]:
        assert (tmp_path / name).stat().st_size > 500
    write_markdown([], str(tmp_path / "report.md"), {"benchmark": sec})
    text = (tmp_path / "report.md").read_text()
    assert "## Cross-actuator benchmark" in text and "| Electric SEA" in text
    assert "### Shared torque task" in text and "### Design exploration" in text
    assert "(paper)" in text                    # the paper's K_s1 is on the design grid
    import json
    task = {r["key"]: r for r in json.loads((tmp_path / "benchmark_task.json").read_text())["rows"]}
    assert task["cpea_engaged"]["task_rmse"] > 0
    # the HSEA's nonlinear task run is not made (its cost, said in the note); its linearized
    # prediction is
    assert task["hsea_s4"]["task_rmse"] is None and task["hsea_s4"]["task_rmse_linear_pct"] > 0
    assert "nonlinear run not made" in task["hsea_s4"]["notes"][0]
    iso = {(c["actuator"], c["head"], c["covered"]) for c in sec["json"]["iso_speed"]}
    assert ("pa", "constrained", True) in iso and ("cea", "unconstrained", False) in iso
    pa = [c for c in sec["json"]["iso_speed"] if c["actuator"] == "pa" and c["covered"]][0]
    # the covered PA stays under 130 N up to 0.25 m/s: said as a bound, not as n/a
    assert pa["v_sim"] is None and max(pa["mif"]) < 130.0 and "stays under" in pa["note"]
    # the arm joints are measured (simulated stepped sines), every one of the four
    af = sec["json"]["arm_frequency"]
    assert sorted(af) == ["arm_cea", "arm_hpea", "arm_pa", "arm_sea"]
    assert "### Arm joints: simulated frequency response" in text
    rows = {r["key"]: r for r in sec["json"]["rows"]}
    for key in af:
        r = rows[key]
        assert r["z_10hz_position_control"] > 0
        assert r["position_bandwidth_hz"] is not None or r["missing"]["position_loop"][0][
            :1] in "<>0123456789"
        assert "not run" not in [m[0] for m in r["missing"].values()]
    # the pneumatic joints push back like the computed-torque law they are tuned to: at 10 Hz
    # |Z| = |Kp + j w Kd - I w^2| with Kp = I w_n^2, Kd = 2 zeta w_n I (3 Hz, zeta 0.7, I the
    # link and payload, no actuator inertia, eq. 7); the 1 kHz sampling and the velocity filter
    # move it by a few per cent (measured +7 % PA, -2 % HPEA)
    from diagrams.cases.arm_safety import ARM_SAFETY as p
    wn, w = 2 * np.pi * p.bandwidth_hz, 2 * np.pi * 10.0
    ideal = abs(p.arm_inertia * (wn ** 2 + 2j * p.zeta * wn * w - w ** 2))
    for key in ("arm_pa", "arm_hpea"):
        assert rows[key]["z_10hz_position_control"] == pytest.approx(ideal, rel=0.15)
        assert af[key]["impedance"]["coherence"][0] > 0.9
    # each column says which loop it measures; the CPEA's current loop is not a torque loop
    md = (tmp_path / "benchmark.md").read_text()
    assert "Torque/force loop bw [Hz]" in md and "Drive current loop bw" in md
    # a |Z| in a header is escaped, so the Markdown table keeps its columns
    assert all(len(line.replace("\\|", "").split("|")) == len(_COLUMNS) + 2
               for line in md.splitlines() if line.startswith("| "))
    # what a person pushing the arm feels, beside the collision metrics
    arm_md = text.split("### Collision and tracking")[1].split("###")[0]
    assert "Apparent inertia, holding position [kg m^2]" in arm_md and "I_r1" in arm_md
    cpea = md.split("| CPEA, clutch free |")[1].split("\n")[0].split("|")
    assert cpea[0].strip() == "none" and cpea[4].strip() == "2e+03"


def test_arm_metrics_against_a_direct_run_and_the_iso_hand_value(tmp_path):
    from analysis.arm_collision import simulate_arm_collision
    subs = bm.builtin_subjects()
    out = bm.arm_metrics([subs["arm_cea"]], str(tmp_path / "arm.jsonl"),
                         cases=(("constrained", False),), executor="serial")
    r = out["arm_cea"]
    direct = simulate_arm_collision("cea", head="constrained", **bm.arm_run_options())
    assert r["mif_constrained"] == pytest.approx(direct.mif, rel=1e-9)
    assert r["tracking_rmse_mrad"] == pytest.approx(1e3 * direct.rmse, rel=1e-9)
    # CEA: I_r1 = 4.75 + 3 x 0.85^2 + J_1 R^2 (1e-4 x 100^2 = 1) = 7.9175 kg m^2 -> m_R = I/L^2;
    # constrained head: mu = m_R, F = v sqrt(m_R k) = 0.25 sqrt(10.958 x 150e3) = 320.5 N
    m_r = (4.75 + 3 * 0.85 ** 2 + 1.0) / 0.85 ** 2
    assert r["effective_mass_kg"] == pytest.approx(m_r, rel=1e-12)
    assert r["iso_force_constrained"] == pytest.approx(0.25 * np.sqrt(m_r * 150e3), rel=1e-12)
    assert r["under_limit_constrained"] is False and r["iso_ratio_constrained"] > 1.0
    assert "CEA" in bm.write_arm_table(out)


def test_prehydra_loop_gain_closes_to_its_force_loop(rows):
    s = bm.SUBJECTS["prehydra"]
    L, T = s.loop_gain(), s.force_loop()
    f = np.logspace(-1, 2.5, 15)
    Lf, Tf = frequency_response(L, f), frequency_response(T, f)
    lc = Lf.mag * np.exp(1j * np.deg2rad(Lf.phase_deg))
    np.testing.assert_allclose(lc / (1 + lc), Tf.mag * np.exp(1j * np.deg2rad(Tf.phase_deg)),
                               rtol=1e-5)
    r = rows["prehydra"]
    assert r["stable"] and r["apparent_inertia_joint"] is not None
    # zero-force mode with the motion imposed (the pendulum replaced by the imposed angle): the
    # knee feels the actuator's residual inertia, |Z| ~ m w^2 between 2 and 5 Hz
    w = 2 * np.pi * np.array([2.0, 3.5, 5.0])
    zj = frequency_response(s.impedance(), w / (2 * np.pi)).mag * s.moment_arm ** 2
    np.testing.assert_allclose(zj / w ** 2, r["apparent_inertia_joint"], rtol=0.1)
    assert 0 < r["apparent_inertia_joint"] < 0.48      # less than the leg's own 0.48 kg m^2


def test_iso_speed_check_against_hand_values(tmp_path):
    r = bm.iso_speed_check("cea", str(tmp_path / "iso.jsonl"), speeds=(0.05, 0.1),
                           executor="serial")
    m_r = (4.75 + 3 * 0.85 ** 2 + 1.0) / 0.85 ** 2
    assert r["v_iso"] == pytest.approx(130.0 / np.sqrt(m_r * 150e3), rel=1e-12)   # 0.1014 m/s
    (m1, m2), (v1, v2) = r["mif"], r["speeds"]
    assert m1 < 130.0 < m2
    assert r["v_sim"] == pytest.approx(v1 + (130.0 - m1) * (v2 - v1) / (m2 - m1), rel=1e-12)
    # the position controller pushes on during the impact: more force than the two-body model
    assert all(x > 1.0 for x in r["model_ratio"]) and r["gap"] < 0
    with pytest.raises(ValueError, match="speeds"):
        bm.iso_speed_check("cea", str(tmp_path / "x.jsonl"), speeds=(0.1,))
