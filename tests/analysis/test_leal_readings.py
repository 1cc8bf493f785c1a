"""The ESEA inverse problems of analysis.reproduce.leal_junior_2016_readings: which reading of Table 1 or
of the tuning specification makes eqs. (9)-(10) return Table 2, which Table 1 value the Sec. 2.3
step claims need, and why the Sec. 4 ESEA has no resonance and a slow settling tail."""

import math

import numpy as np
import pytest

from analysis.reproduce import leal_junior_2016_readings as rd
from analysis.reproduce.leal_junior_2016_figures import _esea_inverse_section
from diagrams.cases import leal_junior_2016 as leal


# the workspace of the Leal Junior report (conftest.py), whose inverse problems the report's
# rows and section have computed: one computation for both, in one xdist worker
pytestmark = pytest.mark.xdist_group("leal_junior_2016_report")


@pytest.fixture(scope="module")
def ws(report_and_workspace):
    return report_and_workspace[2]


def test_analytic_plant_is_the_linearized_diagram(ws):
    """esea_plant_ss (eqs. (1)-(6) written out) equals the linearized Drake diagram."""
    for key in ("esea_s2", "esea_s4"):
        G, Ga = ws.plant(key), rd.esea_plant_ss(leal.SETUPS[key][1])
        for f in (0.1, 1.0, 40.0, 259.0, 5e3):
            s = 2j * math.pi * f
            assert abs(G(s) / Ga(s) - 1) < 1e-9, (key, f)


def test_table2_is_the_method_output_only_for_the_spec_it_defines(ws):
    inv = rd.esea_tuning_inverse(ws)
    # eq. (9) with Table 2: the plant value it needs at p1 = -200 + 272.9j, and ours
    assert abs(inv["g_needed"]) == pytest.approx(0.4122, abs=2e-4)
    assert math.degrees(np.angle(inv["g_needed"])) == pytest.approx(128.43, abs=0.02)
    assert abs(inv["ratio"]) == pytest.approx(1.124, abs=1e-3)               # +12.4 %
    assert math.degrees(np.angle(inv["ratio"])) == pytest.approx(-13.64, abs=0.02)
    # Table 2's own loop on our plant: the pair it places and its margin
    assert inv["pair"] == pytest.approx(complex(-239.10, 225.25), abs=0.05)
    assert inv["pm_table2"] == pytest.approx(65.0, abs=0.05)
    assert inv["fc_table2_hz"] == pytest.approx(41.04, abs=0.02)
    # the method with that specification reproduces Table 2 (the inverse is consistent)
    for g, v in dict(kp=2.915, ki=4.129, kd=0.007).items():
        assert inv["respec"][g] == pytest.approx(v, rel=0.01), g
    # ki against the margin: ki = 4.129 needs 57.06 deg, with kp 3.39 and kd 0.0062
    assert inv["ki_per_deg"] == pytest.approx(-17.5, abs=0.2)
    assert inv["pm_for_ki"] == pytest.approx(57.06, abs=0.02)
    assert inv["gains_at_pm_for_ki"]["ki"] == pytest.approx(4.129, rel=1e-3)
    assert inv["gains_at_pm_for_ki"]["kp"] == pytest.approx(3.393, rel=1e-3)
    assert inv["gains_at_pm_for_ki"]["kd"] == pytest.approx(0.006177, rel=1e-3)
    # no single entry closes G(p1): the gain n p fixes |G| and leaves the 13.6 deg
    assert inv["single"]["np"]["factor"] == pytest.approx(1.124, abs=2e-3)
    assert inv["single"]["np"]["phase_deg"] == pytest.approx(-13.6, abs=0.1)
    for e, d in inv["single"].items():
        assert abs(d["mag_pct"]) + abs(d["phase_deg"]) > 5.0, e
    # two-entry exact solutions of eq. (9): none gives eq. (10)'s 60 deg with Table 2
    assert len(inv["pairs"]) == 14
    assert max(q["pm"] for q in inv["pairs"] if q["pm"] < 60) == pytest.approx(57.65, abs=0.05)
    assert all(abs(q["pm"] - 60.0) > 2.0 for q in inv["pairs"])
    assert max(q["settling"] for q in inv["pairs"]) < 0.0185


def test_no_single_table1_value_gives_the_sec2_step(ws):
    inv = rd.esea_step_inverse(ws)
    ok = []
    for e, d in inv["entries"].items():
        if d is None:
            continue
        assert d["overshoot"] == pytest.approx(8.0, abs=0.05), e
        ok.append(0.0225 <= d["settling"] <= 0.0375 and abs(d["fc_hz"] - 40) <= 4
                  and d["resonance_hz"] > 200)
    assert not any(ok)
    kl = inv["entries"]["K_L"]                     # the only one reaching 0.03 s ...
    assert kl["factor"] == pytest.approx(0.156, abs=0.002)
    assert kl["settling"] > 0.0225
    assert kl["resonance_hz"] == pytest.approx(106, abs=2)   # ... drops the resonance below 200 Hz


def test_sec4_esea_modes_and_slow_tail(ws):
    m = rd.esea_s4_modes(ws)
    assert m["reflected_mass_kg"] == pytest.approx(9.51e-5 / (0.003 / (2 * math.pi)) ** 2, rel=1e-9)
    assert m["mode_hz"] == pytest.approx(14.2, abs=0.05)
    assert m["mode_zeta"] == pytest.approx(1.24, abs=0.01)
    assert m["max_mass_for_100hz_kg"] == pytest.approx(8.45, abs=0.01)
    assert all(abs(np.imag(p)) == 0 for p in m["plant_poles"])
    t = rd.esea_s4_slow_tail(ws)
    assert t["slow_pole"] == pytest.approx(-15.32, abs=0.01)
    assert t["slow_fraction"] == pytest.approx(0.0665, abs=2e-4)
    assert t["t_2pc"] == pytest.approx(ws.metrics("esea_s4")["linear_settling"], rel=0.01)


def test_verdicts_of_the_esea_rows(report):
    """The rows whose cause the inverse problems quantify, and the ones left not reproduced
    (as the report evaluated them)."""
    rows = report[1]
    want = dict(esea_s2_phase="differs - explained", esea_s4_resonance="differs - explained",
                esea_s4_settling="differs - explained",
                esea_s4_impedance_peaks="differs - explained",
                esea_s2_overshoot="not reproduced", esea_s2_settling="not reproduced",
                esea_tuning_ki="differs - explained", esea_tuning_kd="differs - explained")
    for rid, verdict in want.items():
        assert rows[rid].verdict == verdict, (rid, rows[rid].verdict)
    phase = rows["esea_s2_phase"]
    assert phase.outcome.value == pytest.approx(85.0, abs=0.1)          # unchanged: closed loop
    assert "lags 115.1 deg" in phase.outcome.explanation
    # the tuning rows: the inconsistency of Tables 1 and 2 under eq. (9), with its size
    for rid in ("esea_tuning_ki", "esea_tuning_kd"):
        text = rows[rid].outcome.explanation
        assert "Tables 1 and 2 disagree by +12.4 % and -13.6 deg at the stated pole" in text
        assert "-17.5 V/(N s) per degree" in text
    assert rows["esea_tuning_ki"].outcome.value == pytest.approx(-50.71, abs=0.01)
    # no peak, no lightly damped pole: the number is the locked mode's sqrt(K/m), overdamped
    res = rows["esea_s4_resonance"].outcome
    assert res.value == pytest.approx(14.2, abs=0.05)
    assert "undamped natural frequency" in res.explanation


def test_report_section_prints_the_inverse_problems(ws):
    md = _esea_inverse_section(ws)
    assert "#### Which reading makes Table 2 the output of eqs. (9)-(10)" in md
    assert "#### The Table 1 value the Sec. 2.3 step claims need" in md
    assert "#### The Sec. 4 ESEA's modes" in md
    rows = [ln for ln in md.splitlines() if ln.startswith("| ") and " x" in ln.split("|")[1]]
    assert len(rows) == len(rd.esea_tuning_inverse(ws)["pairs"]) == 14
