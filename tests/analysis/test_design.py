"""Stiffness trade-offs through analysis.sweep, against closed forms and the benchmark."""

import json

import numpy as np
import pytest

from analysis import design


def test_calanca_sea_tradeoff(tmp_path):
    ks = [20.0, 78.0, 300.0, 3000.0]
    r = design.stiffness_tradeoff("calanca_sea", ks, str(tmp_path / "t.jsonl"),
                                  executor="serial", progress=False)
    bw = [x["bandwidth_hz"] for x in r]
    z = [x["z_10hz"] for x in r]
    assert all(np.diff(bw) > 0)                      # stiffer: faster
    # at 10 Hz a soft spring adds its own stiffness to the felt impedance; a stiff one couples the
    # masked motor rigidly, and |Z| falls to the rigid limit (J_l + J_m/(P+1)) w^2
    assert all(np.diff(z) < 0)
    w = 2 * np.pi * 10.0
    assert z[-1] == pytest.approx(r[-1]["apparent_inertia"] * w * w, rel=0.02)
    # closed form of the locked loop at the chosen stiffness: wn^2 = (1+P) k / J_m
    from diagrams.cases import calanca_sel as calanca
    from analysis import closed_form as cf
    from analysis.frequency import bandwidth
    vals = cf.sel_parameter_values(calanca.CALANCA_SEA)
    T = cf.transfer_function(cf.ideal_sea_locked(), "tau_ref", "tau_s").evaluate(vals)
    assert r[1]["bandwidth_hz"] == pytest.approx(bandwidth(T), rel=1e-9)
    lines = (tmp_path / "t.jsonl").read_text().splitlines()
    assert len(lines) == 4 and {json.loads(s)["params"]["stiffness"] for s in lines} == set(ks)


def test_esea_chosen_design_matches_the_benchmark(tmp_path):
    from analysis import benchmark as bm
    r = design.stiffness_tradeoff("esea", [3.336e6], str(tmp_path / "e.jsonl"),
                                  executor="serial", progress=False)[0]
    row = bm.linear_metrics(bm.builtin_subjects()["esea_s4"])
    assert r["bandwidth_hz"] == pytest.approx(row["bandwidth_hz"], rel=1e-6)
    assert r["z_10hz"] == pytest.approx(row["z_10hz"], rel=1e-6)
    assert r["phase_margin_deg"] == pytest.approx(row["phase_margin_deg"], rel=1e-6)


def test_errors(tmp_path):
    with pytest.raises(ValueError, match="design"):
        design.tradeoff_point({"design": "tsa", "stiffness": 1.0})
    with pytest.raises(ValueError, match="stiffness"):
        design.tradeoff_point({"design": "esea", "stiffness": -1.0})
    with pytest.raises(ValueError, match="design"):
        design.stiffness_tradeoff("tsa", [1.0], str(tmp_path / "x.jsonl"))


def test_covering_tradeoff_against_direct_runs_and_the_iso_model(tmp_path):
    from analysis import iso15066 as iso
    from analysis.arm_collision import simulate_arm_collision
    from drake_actuators.human.head import CoveringParams
    r = design.covering_tradeoff("cea", [0.01, 0.02], [7.5e3, 15e3], str(tmp_path / "c.jsonl"),
                                 executor="serial")
    # the (10 mm, 15 kN/m) point is the paper's covering: the same run as the direct one
    direct = simulate_arm_collision("cea", covering=CoveringParams(15e3, 0.01, 0.0025),
                                    accuracy=1e-4, log=("contact_force", "angle", "desired"))
    assert r["mif"][0][1] == pytest.approx(direct.mif, rel=1e-9)
    # the model column is iso15066 for the same covering (d_min = 0.25 d) at 0.25 m/s
    m_r = r["effective_mass_kg"]
    expect = iso.assess_transient_contact("skull_forehead", m_r, speed=0.25, constrained=True,
                                          covering=iso.Covering(7.5e3, 0.02, 0.005))
    assert r["iso_force"][1][0] == pytest.approx(expect.force_at_speed, rel=1e-12)
    opt = design.covering_optimum(r)
    for o, row in zip(opt, r["mif"]):
        assert o["mif"] == min(row) and o["interior"] is False   # a 2-point grid has no interior


def test_covering_optimum_picks_the_least_mif_and_flags_the_edge():
    fake = dict(thickness=[0.01], stiffness=[1.0, 2.0, 3.0], mif=[[5.0, 3.0, 4.0]],
                iso_force=[[9.0, 8.0, 1.0]])
    o = design.covering_optimum(fake)[0]
    assert (o["stiffness"], o["mif"], o["interior"], o["iso_stiffness"]) == (2.0, 3.0, True, 3.0)
    with pytest.raises(ValueError, match="thickness"):
        design.covering_tradeoff("cea", [0.0], [1e3], "unused.jsonl")
    with pytest.raises(ValueError, match="spring_stiffness"):
        design.impact_point(dict(actuator="sea", spring_stiffness=-1.0))


def test_arm_sea_tradeoff_at_the_paper_stiffness_is_the_default_run(tmp_path):
    from analysis.arm_collision import simulate_arm_collision
    r = design.arm_sea_tradeoff([20e3], str(tmp_path / "s.jsonl"), executor="serial")[0]
    direct = simulate_arm_collision("sea", accuracy=1e-4,
                                    log=("contact_force", "angle", "desired"))
    assert r["mif"] == pytest.approx(direct.mif, rel=1e-9)
    assert r["tracking_rmse_mrad"] == pytest.approx(1e3 * direct.rmse, rel=1e-9)


def test_covering_tradeoff_rejects_an_unknown_actuator_before_any_run(tmp_path):
    with pytest.raises(ValueError, match="actuator"):
        design.covering_tradeoff("warp", [0.01], [1e3], str(tmp_path / "c.jsonl"))
    assert not (tmp_path / "c.jsonl").exists()
