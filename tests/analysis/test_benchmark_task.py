"""The benchmark's shared torque task and the CPEA subjects, against closed forms and independent
computations."""

import numpy as np
import pytest

from analysis import benchmark as bm
from analysis.frequency import bandwidth
from diagrams import cpea
from diagrams.cases import penzlin_2019 as penzlin
from drake_actuators.mechanical.harmonic_drive import efficiency, solve_output_torque

P = penzlin.PENZLIN_2019_CPEA

# the task rows come from conftest's session cache, shared with test_benchmark.py's report test
pytestmark = pytest.mark.xdist_group("benchmark_task")


@pytest.fixture(scope="module")
def subjects():
    return bm.builtin_subjects()


@pytest.fixture(scope="module")
def task(subjects, shared_task_metrics):
    return {k: shared_task_metrics(subjects[k]) for k in ("esea_s4", "calanca_sel", "cpea_engaged",
                                                     "cpea_rigid", "hsea_s4", "prehydra",
                                                     "arm_sea")}


def test_task_profile_is_a_smooth_periodic_pulse():
    T = bm.TASK
    t_hold = T["start"] + T["rise"] + 0.5 * T["hold"]
    assert bm.task_profile(0.0) == 0.0 and bm.task_profile(t_hold) == pytest.approx(1.0)
    assert bm.task_profile(t_hold + T["period"]) == pytest.approx(1.0)
    t = np.linspace(0.0, T["period"], 20001)
    s = bm.task_profile(t)
    assert s.min() >= -1e-15 and s.max() == pytest.approx(1.0)
    # quintic: peak slope 15/8 per rise time, at mid-rise
    slope = np.max(np.abs(np.diff(s) / np.diff(t)))
    assert slope == pytest.approx(1.875 / T["rise"], rel=1e-3)


def test_simulated_tracking_agrees_with_the_linear_model(task):
    # ESEA and SEL are linear in the small here (no saturation is reached at half the peak
    # force; the SEL stays pressed on the surface): the nonlinear run and the linearized loop
    # driven by the same reference must give the same RMSE
    for k in ("esea_s4", "calanca_sel"):
        r = task[k]
        assert r["task_rmse_pct"] == pytest.approx(r["task_rmse_linear_pct"], rel=0.02), k
    # the SEL's PD law has the static error 1/(1 + P) = 20 % on the hold: RMSE is of that order
    assert 5.0 < task["calanca_sel"]["task_rmse_pct"] < 20.0


def test_energy_balance_over_the_cycle(task):
    for k in ("esea_s4", "cpea_engaged"):
        r = task[k]
        assert r["task_energy_per_cycle_j"] > 0
        assert abs(r["task_energy_balance_residual_j"]) < 1e-3 * r["task_energy_per_cycle_j"], k


def test_cpea_torque_mode_against_the_static_gear_map(task):
    # rotor locked, current loop at 2 kHz (the pulse's content is < 20 Hz): the joint torque is
    # the gear's static map of the commanded motor torque, and the energy is the copper loss
    r = task["cpea_engaged"]
    k = P.gear.ratio * P.drive.torque_constant
    t = np.linspace(0.0, bm.TASK["period"], 4001)
    ref = r["task_amplitude"] * bm.task_profile(t)
    tau = np.array([solve_output_torque(P.gear, x, 0.0) for x in ref])
    rmse = np.sqrt(np.mean((tau - ref) ** 2))
    assert r["task_rmse"] == pytest.approx(rmse, rel=0.01)
    from scipy.integrate import trapezoid
    e = trapezoid(P.drive.resistance * (ref / k) ** 2, t)
    assert r["task_energy_per_cycle_j"] == pytest.approx(e, rel=0.01)
    # the three configurations share the locked-output task
    assert task["cpea_rigid"]["task_rmse"] == r["task_rmse"]


def test_prehydra_task_runs_its_nonlinear_model(task):
    # issue 13: the full model (Coulomb seals, series-spring stops, cavitation floor) on the
    # task. Output locked and back at rest after the pulse: the motor's energy is dissipated
    # (seals, stops, return element) up to the stored-energy change, and the balance closes on
    # the per-step log (the buzz on the housing stop is resolved, not aliased)
    from diagrams.cases.prehydra import PREHYDRA_SERIES_SPRING as S
    r = task["prehydra"]
    assert r["notes"] == []
    assert r["task_amplitude"] == 550.0
    # the hold is beyond the series spring's stroke (k s = 464 N, Sec. III-B): on the stop
    hold = bm.SUBJECTS["prehydra"].task_offset + r["task_amplitude"]
    assert S.stiffness * S.stroke == pytest.approx(464.0, rel=1e-3) and hold > 464.0
    assert r["task_energy_per_cycle_j"] > 0 and r["task_dissipated_per_cycle_j"] > 0
    assert abs(r["task_energy_balance_residual_j"]) < 5e-3 * r["task_energy_per_cycle_j"]
    # tracking: the linearized loop's prediction and the nonlinear run are both a few percent
    assert 0 < r["task_rmse_linear_pct"] < r["task_rmse_pct"] < 5.0
    assert r["task_rmse_joint"] == pytest.approx(bm.SUBJECTS["prehydra"].moment_arm
                                                 * r["task_rmse"])


def test_subjects_without_a_task_say_why(task):
    # the Sec. 4 HSEA (gains of the paper's method): its linearized loop tracks half its peak
    # force to 0.16 % (the nonlinear run, 0.2 %, costs ~120 s CPU: not made, with the reason)
    h = task["hsea_s4"]
    assert h["task_rmse"] is None and "nonlinear run not made" in h["notes"][0]
    assert h["task_rmse_linear_pct"] == pytest.approx(0.156, rel=0.05)
    assert task["arm_sea"]["task_rmse"] is None and "position-controlled" in \
        task["arm_sea"]["notes"][0]
    text = bm.write_task_table(list(task.values()))
    assert "| CPEA, clutch engaged" in text and "n/a" in text


def test_cpea_linear_metrics_against_closed_forms(subjects):
    rows = {k: bm.linear_metrics(subjects[k]) for k in ("cpea_engaged", "cpea_free")}
    dp = P.drive
    for r in rows.values():
        # PI zero on the electrical pole: i/i_ref = 1 / (1 + s L / kp), loop gain kp / (L s);
        # the drive's current loop is its own column, not a torque loop (no joint torque sensor)
        assert r["current_loop_bandwidth_hz"] == pytest.approx(dp.closed_loop_bandwidth_hz,
                                                               rel=5e-3)
        assert r["current_loop_phase_margin_deg"] == pytest.approx(90.0, abs=0.1)
        assert r["bandwidth_hz"] is None and r["phase_margin_deg"] is None
        assert r["missing"]["torque_loop"][0] == "no loop"
        assert "no joint torque sensor" in r["missing"]["torque_loop"][1]
    # zero current command: the actuator alone is J w^2 (+ K engaged) with J = J_g + r^2 f0
    # (J_m + C_tau k_e / k_i): the rotor (forward branch of the efficiency at rest, see the
    # subject's note) plus the current loop's integral action on the back-EMF k_e w_m, which
    # drives a current i = -(s / k_i) k_e w_m at low frequency: a torque on the acceleration
    f0 = float(efficiency(P.gear, 0.0, 0.0))
    j_loop = P.drive.torque_constant * P.drive.back_emf_constant / P.drive.ki
    J = P.gear.gearbox_inertia + P.gear.ratio ** 2 * f0 * (P.gear.rotor_inertia + j_loop)
    w = 2 * np.pi * 10.0
    assert rows["cpea_free"]["z_10hz"] == pytest.approx(J * w ** 2, rel=1e-3)
    assert rows["cpea_engaged"]["z_10hz"] == pytest.approx(J * w ** 2 - P.spring.stiffness,
                                                          rel=1e-3)
    assert rows["cpea_free"]["apparent_inertia"] == pytest.approx(J, rel=1e-3)
    from analysis.cpea import loop_transfer_functions
    pos = loop_transfer_functions("engaged", params=P)["position_closed"]
    assert rows["cpea_engaged"]["position_bandwidth_hz"] == pytest.approx(
        bandwidth(pos, f_min=0.01, f_max=2e4, n=4000), rel=1e-9)


def test_cpea_external_torque_port_and_errors():
    d = cpea.build_cpea("free", "open_loop", load="none", external_torque=True, params=P)
    assert d.HasInputPort("external_torque")
    with pytest.raises(ValueError, match="external_torque"):
        cpea.build_cpea("free", "open_loop", load="multibody", external_torque=True, params=P)
    with pytest.raises(ValueError, match="task_amplitude"):
        bm.task_metrics(bm.Subject("x", "x", "x", "rotary", force_loop=None,
                                   task=lambda r, t: None, task_amplitude=-1.0))
