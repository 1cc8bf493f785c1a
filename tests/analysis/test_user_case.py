"""A user's own actuator is a case like the papers (issue 26, item 4).

"My SEA": a rotary series elastic joint with its own, made-up but physical values (a small geared
motor, a 150 N m/rad torsion spring, a light link, a PD torque loop at 2 kHz), built with the
library's builder :func:`diagrams.sel.build_sel` from component parameter sets -- no paper case is
imported. It goes through the calls the paper cases go through: the benchmark table
(:func:`analysis.benchmark.register_subject` / :func:`~analysis.benchmark.run_benchmark`), the
ISO/TS 15066 two-body check (:func:`analysis.iso15066.assess_transient_contact`) and a stiffness
sweep (:func:`analysis.sweep.sweep`), without ``analysis.reproduce``. Each value is checked against
an independent computation: the closed forms of :mod:`analysis.closed_form`, a direct
linearization, the standard's formulas, direct calls.
"""

import math

import control
import numpy as np
import pytest

from analysis import closed_form as cf
from analysis import iso15066 as iso
from analysis.benchmark import SUBJECTS, Subject, linear_metrics, register_subject, run_benchmark
from analysis.frequency import bandwidth
from analysis.linearization import linearize
from analysis.sweep import grid_product, sweep
from diagrams.sel import SELParams, build_sel
from drake_actuators.control.force_control import PDForceGains
from drake_actuators.mechanical.contact import ContactParams
from drake_actuators.mechanical.elastic_link import SeriesElasticLinkParams
from drake_actuators.mechanical.rotary import RotaryInertiaParams, TorsionalSpringDamperParams

#: The user's SEA: motor side J_m + gear 5e-3 kg m^2 with 0.02 N m s/rad of viscous loss, a
#: 150 N m/rad spring, a 8e-3 kg m^2 link, PD torque law P = 3, D = 3 ms sampled at 2 kHz with one
#: sample of delay; the stiff test surface (contact 5e4 N m/rad, 3 N m s/rad) the force loop is
#: pressed on. (``link`` is the SEL's elastic link; for config="sea" only its ``contact``, the
#: surface, is used.)
MY_SEA = SELParams(
    config="sea",
    motor=RotaryInertiaParams(inertia=5e-3, viscous_damping=0.02),
    link=SeriesElasticLinkParams(stiffness=150.0, link_damping=0.01,
                                 contact=ContactParams(stiffness=5e4, damping=3.0)),
    sea_spring=TorsionalSpringDamperParams(stiffness=150.0),
    sea_link=RotaryInertiaParams(inertia=8e-3),
    gains=PDForceGains(p=3.0, d=3e-3),
    impedance_stiffness=5.0, impedance_inner_gains=PDForceGains(p=1.0),
    control_period=5e-4, delay_steps=1)
LINK_LENGTH = 0.4      # [m] from the joint to where the link may touch a person
FREE = 10.0            # [rad] a surface angle the link never reaches


def with_spring(k: float) -> SELParams:
    return MY_SEA.replace(sea_spring=MY_SEA.sea_spring.replace(stiffness=float(k)))


def masked_inertia(p: SELParams) -> float:
    """J_l + J_m/(P + 1) [kg m^2]: the link plus the motor side masked by the PD law."""
    return p.sea_link.inertia + p.motor.inertia / (1.0 + p.gains.p)


def force_loop(p: SELParams):
    """tau_ref -> tau_s, link pressed on the surface at 1 N m (the benchmark's locked output):
    Taylor linearization at the static point of eq. (10), tau_s = P/(P + 1) tau_ref."""
    tau = p.gains.p / (1.0 + p.gains.p)
    q0 = tau / p.link.contact.stiffness
    x0 = np.array([q0 + tau / p.sea_spring.stiffness, 0.0, q0, 0.0, 0.0])
    return linearize(build_sel(p, "force", "continuous"), "torque_reference", "link_torque",
                     at={"inputs": {"torque_reference": 1.0, "surface_angle": 0.0}, "state": x0},
                     equilibrium="taylor")


def impedance(p: SELParams):
    """Z = tau_p / q of the free link under zero torque reference."""
    Y = control.tf(linearize(build_sel(p, "force", "continuous"), "perturbation_torque",
                             "link_angle",
                             at={"inputs": {"torque_reference": 0.0, "surface_angle": FREE}}))
    return control.tf(Y.den[0][0], Y.num[0][0])


def subject(p: SELParams, key: str = "my_sea") -> Subject:
    return Subject(key=key, label="My SEA", source="user", domain="rotary",
                   force_loop=lambda: force_loop(p), impedance=lambda: impedance(p),
                   zero_force_band=(0.5, 2.0), notes=f"spring {p.sea_spring.stiffness:g} N m/rad")


def design_point(point: dict) -> dict:
    """One point of the user's stiffness sweep (top level, so a process pool could run it)."""
    row = linear_metrics(subject(with_spring(point["k"]), key=f"my_sea_k{point['k']:g}"))
    return {m: row[m] for m in ("bandwidth_hz", "z_10hz", "apparent_inertia")}


@pytest.fixture(scope="module")
def row():
    register_subject(subject(MY_SEA))
    try:
        (r,) = run_benchmark(["my_sea"])
    finally:
        del SUBJECTS["my_sea"]
    return r


def test_benchmark_row_is_the_linearized_model(row):
    vals = cf.sel_parameter_values(MY_SEA)
    assert row["key"] == "my_sea" and row["stable"] is True
    # bandwidth: the benchmark's equals the direct linearization's ...
    T = control.minreal(control.tf(force_loop(MY_SEA)), verbose=False)
    assert row["bandwidth_hz"] == pytest.approx(bandwidth(T, f_min=0.01, f_max=2e4, n=4000),
                                                rel=1e-9)
    # ... and the locked-output closed form's within the surface's compliance (h = 333 k)
    locked = cf.transfer_function(cf.ideal_sea_locked(), "tau_ref", "tau_s").evaluate(vals)
    assert row["bandwidth_hz"] == pytest.approx(bandwidth(locked), rel=5e-3)
    # |Z| of the free link: the closed form of the ideal SEA under the PD law
    y = cf.transfer_function(cf.ideal_sea(), "tau_p", "q").evaluate(vals)
    for f, key in ((1.0, "z_1hz"), (10.0, "z_10hz")):
        assert row[key] == pytest.approx(1.0 / abs(complex(control.evalfr(y, 2j * np.pi * f))),
                                         rel=1e-8)
    # zero-force mode
    assert row["apparent_inertia"] == pytest.approx(masked_inertia(MY_SEA), rel=5e-3)


def test_iso15066_transient_contact_of_the_users_link(row):
    """The link tip hitting a hand in zero-force mode: the standard's two-body model on the
    benchmark's apparent inertia, checked against its formulas."""
    m_r = iso.effective_mass_of_joint(row["apparent_inertia"], LINK_LENGTH)
    assert m_r == pytest.approx(row["apparent_inertia"] / LINK_LENGTH ** 2)
    a = iso.assess_transient_contact("hand_finger", m_r, speed=0.5)
    mu = 1.0 / (1.0 / 0.6 + 1.0 / m_r)              # hand m_H = 0.6 kg (Table A.3)
    k = 75e3                                          # hand 75 N/mm
    assert a.reduced_mass == pytest.approx(mu)
    assert a.max_speed == pytest.approx(140.0 / math.sqrt(mu * k))   # F_max = 140 N
    assert a.force_at_speed == pytest.approx(0.5 * math.sqrt(mu * k))
    assert a.passes is (a.force_at_speed <= 140.0) and a.passes
    # clamped against a table the hand adds no mass: mu = m_R, a lower permissible speed
    c = iso.assess_transient_contact("hand_finger", m_r, speed=0.5, constrained=True)
    assert c.reduced_mass == pytest.approx(m_r) and c.max_speed < a.max_speed


def test_stiffness_sweep_equals_direct_calls(tmp_path):
    grid = grid_product(k=[75.0, 150.0, 600.0])
    res = sweep(design_point, grid, tmp_path / "my_sea.jsonl", executor="serial", progress=False)
    direct = [design_point(p) for p in grid]
    assert list(res) == direct
    # stiffer is faster; the zero-force inertia is the masked one whatever the spring
    bw = [r["bandwidth_hz"] for r in res]
    assert bw[0] < bw[1] < bw[2]
    assert all(r["apparent_inertia"] == pytest.approx(masked_inertia(MY_SEA), rel=5e-3)
               for r in res)
    assert res[1]["bandwidth_hz"] == pytest.approx(
        bandwidth(control.minreal(control.tf(force_loop(MY_SEA)), verbose=False),
                  f_min=0.01, f_max=2e4, n=4000), rel=1e-9)
    # a re-run reads the file: same results, nothing recomputed
    again = sweep(design_point, grid, tmp_path / "my_sea.jsonl", executor="serial",
                  progress=False)
    assert list(again) == direct


def cli_subject() -> Subject:
    """The user's SEA for ``drake-actuators benchmark --subject
    tests.analysis.test_user_case:cli_subject``."""
    return subject(MY_SEA, key="my_sea_cli")


def test_the_benchmark_command_takes_the_users_subject(tmp_path, capsys):
    """``drake-actuators benchmark esea_s4 --subject MODULE:FUNCTION --out DIR`` writes the
    table (the user's row beside the paper's, equal to run_benchmark's), the task table and the
    figures; ``--list`` lists the keys; an unknown key is refused with the registered ones."""
    import json

    from analysis.cli import main
    out = tmp_path / "bench"
    try:
        assert main(["benchmark", "esea_s4", "--subject",
                     "tests.analysis.test_user_case:cli_subject", "--out", str(out)]) == 0
        rows = {r["key"]: r for r in json.loads((out / "benchmark.json").read_text())["rows"]}
        assert sorted(rows) == ["esea_s4", "my_sea_cli"]
        (direct,) = run_benchmark(["my_sea_cli"])
        assert rows["my_sea_cli"]["bandwidth_hz"] == pytest.approx(direct["bandwidth_hz"],
                                                                  rel=1e-12)
        assert (out / "benchmark.md").read_text().count("My SEA") >= 1
        assert (out / "benchmark_task.md").exists()
        assert sorted(p.name for p in out.glob("*.png")), "the figures"
        assert not list(out.glob(".benchmark-run.*")), "the run's work folder is gone"
        capsys.readouterr()
        assert main(["benchmark", "--list"]) == 0
        assert "esea_s4: " in capsys.readouterr().out
        with pytest.raises(SystemExit):
            main(["benchmark", "no_such_actuator", "--out", str(out)])
        assert "unknown benchmark subject(s) ['no_such_actuator']" in capsys.readouterr().err
    finally:
        SUBJECTS.pop("my_sea_cli", None)
