"""The command line: start-up imports (no wall-clock thresholds), the static claim index that
``drake-actuators list`` reads, and the per-paper run times recorded in report.json."""

import importlib
import json
import os
import subprocess
import sys
import types

import pytest

import analysis
from analysis.cli import main
from analysis.reproduce import claims_index as ci
from analysis.reproduce import registry

HEAVY = ("pydrake", "control", "scipy", "matplotlib")
PAPER_MODULES = tuple(f"analysis.reproduce.{m}" for m in registry.PAPER_MODULES.values())


def _imported(*args):
    """Modules a fresh ``python -X importtime -m analysis.cli ARGS`` imports, and its stdout."""
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "analysis.cli", *args],
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    mods = {line.split("|")[-1].strip() for line in proc.stderr.splitlines()
            if line.startswith("import time:")}
    assert "analysis.reproduce.registry" in mods or args[-1] == "--help"  # parsing worked
    return mods, proc.stdout


def _heavy(mods):
    return sorted(m for m in mods
                  if m.split(".")[0] in HEAVY or m in PAPER_MODULES
                  or m == "analysis.reproduce.report")


@pytest.mark.parametrize("args", [("--help",), ("reproduce", "--help"), ("index", "--help")])
def test_help_imports_nothing_heavy(args):
    mods, out = _imported(*args)
    assert "usage: drake-actuators" in out
    assert _heavy(mods) == []


def test_list_summary_is_one_line_per_paper():
    """``list --summary`` (issue 30 #5): a line per paper with its claims and last run time,
    then the total; nothing heavy imported."""
    mods, out = _imported("list", "--summary")
    assert _heavy(mods) == []
    lines = out.strip().splitlines()
    assert len(lines) == len(registry.PAPERS) + 1
    for key, line in zip(registry.PAPERS, lines):
        n, t = len(ci.INDEX[key]["claims"]), ci.INDEX[key]["run_time_s"]
        assert line == f"{key}: {n} claims, last run {t:.0f} s"
    assert lines[-1].startswith(f"{sum(len(e['claims']) for e in ci.INDEX.values())} claims")


def test_list_imports_nothing_heavy_and_shows_every_claim():
    mods, out = _imported("list")
    assert _heavy(mods) == []
    assert "analysis.reproduce.claims_index" in mods
    for key, cite in registry.PAPERS.items():
        assert f"{key}: {cite}" in out
        n = len(ci.INDEX[key]["claims"])
        assert f"    {n} claims; last measured run time" in out
    for entry in ci.INDEX.values():
        for c in entry["claims"]:
            assert (f"    {c['id']}: {c['quantity']} ({c['where']}) = {c['published']} "
                    f"{c['unit']}") in out


def test_import_analysis_is_light_and_the_lazy_names_resolve():
    code = ("import sys, analysis\n"
            f"print(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r}))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, check=True)
    assert proc.stdout.strip() == "[]"
    for name in analysis.__all__:
        assert getattr(analysis, name) is not None, name
    from analysis import linearize, simulate
    # no module shares a name with a function it exports (issue 30 #4): the functions stay the
    # package attributes after their modules are imported, and analysis.sweep is a module
    importlib.import_module("analysis.linearization")
    import analysis.sweep as sweep_module
    for fn in (simulate, linearize):
        assert callable(fn) and not isinstance(fn, types.ModuleType)
        assert getattr(analysis, fn.__name__) is fn
    assert isinstance(sweep_module, types.ModuleType) and callable(sweep_module.sweep)
    assert type(analysis) is types.ModuleType, "no custom module class"
    from analysis import closed_form  # any submodule, as before
    assert isinstance(closed_form, types.ModuleType)
    with pytest.raises(AttributeError):
        analysis.no_such_name


def test_static_claim_index_equals_the_registry():
    """If this fails, run ``drake-actuators index --write`` (it imports the paper modules)."""
    assert list(ci.INDEX) == list(registry.PAPERS)
    assert {k: v["claims"] for k, v in ci.INDEX.items()} == registry.claim_index()
    for key, entry in ci.INDEX.items():
        t = entry["run_time_s"]
        assert t is not None and t > 0, f"{key} has no measured run time"
    # the file is exactly what the generator writes (nobody edited it by hand)
    times = {**{k: v["run_time_s"] for k, v in ci.INDEX.items()}, **ci.OTHER_RUN_TIMES_S}
    text = registry.render_claims_index(registry.claim_index(), times, ci.RUN_TIMES_SOURCE)
    with open(ci.__file__) as f:
        assert f.read() == text
    assert main(["index"]) == 0


def test_report_records_per_paper_run_times(tmp_path, monkeypatch):
    from analysis.reproduce import report
    claims = [c for c in registry.claims_for("all")
              if c.paper in ("leal_junior_2016", "calanca_sel")][::20]
    fake = [types.SimpleNamespace(PAPER=p, Workspace=lambda out_dir, full: None,
                                  write_figures_and_tables=lambda ws, out: {})
            for p in ("leal_junior_2016", "calanca_sel")]
    monkeypatch.setattr(report, "claims_for", lambda paper: claims)
    monkeypatch.setattr(report, "_paper_modules", lambda paper: fake)
    monkeypatch.setattr(report, "evaluate",
                        lambda c, ws: registry.Row(c, registry.Outcome(c.published), "reproduced"))
    report.run("leal_junior_2016", str(tmp_path), progress=False, jobs=1)
    data = json.loads((tmp_path / "report.json").read_text())
    assert set(data["elapsed_by_paper_s"]) == {"leal_junior_2016", "calanca_sel"}
    assert all(t >= 0 for t in data["elapsed_by_paper_s"].values())
    assert sum(data["elapsed_by_paper_s"].values()) <= data["elapsed_s"]
    times, source = registry.run_times_from_report(str(tmp_path / "report.json"))
    assert set(times) == {"leal_junior_2016", "calanca_sel"} and "default resolution" in source
    assert data["elapsed_complete"] == list(data["elapsed_by_paper_s"])

    def stop(c, ws):  # Ctrl-C during the claims: no paper's time is complete
        raise KeyboardInterrupt
    monkeypatch.setattr(report, "evaluate", stop)
    report.run("leal_junior_2016", str(tmp_path), progress=False, jobs=1)
    times, source = registry.run_times_from_report(str(tmp_path / "report.json"))
    assert times == {} and "interrupted" in source


def test_parallel_report_equals_the_serial_one(tmp_path, monkeypatch):
    """jobs=2 runs each paper in a worker process (the fakes reach it by fork) and puts the
    rows back in registry order: the same rows, verdicts and values as jobs=1."""
    from analysis.reproduce import report
    claims = [c for c in registry.claims_for("all")
              if c.paper in ("leal_junior_2016", "calanca_sel")][::10]
    fake = [types.SimpleNamespace(PAPER=p, Workspace=lambda out_dir, full: None,
                                  write_figures_and_tables=lambda ws, out: {"json": {"n": 1}})
            for p in ("leal_junior_2016", "calanca_sel")]
    monkeypatch.setattr(report, "claims_for", lambda paper: claims)
    monkeypatch.setattr(report, "_paper_modules", lambda paper: fake)
    monkeypatch.setattr(report, "evaluate", lambda c, ws: registry.Row(
        c, registry.Outcome(2.0 * c.published if c.paper == "calanca_sel" else c.published),
        "not reproduced" if c.paper == "calanca_sel" else "reproduced"))
    out = {}
    for jobs in (1, 2):
        rows = report.run("leal_junior_2016", str(tmp_path / str(jobs)), progress=False,
                          jobs=jobs)
        data = json.loads((tmp_path / str(jobs) / "report.json").read_text())
        out[jobs] = ([(r.claim.id, r.verdict, r.outcome.value) for r in rows], data)
    assert out[1][0] == out[2][0] and [c.id for c in claims] == [r[0] for r in out[2][0]]
    assert out[2][1]["jobs"] == 2 and set(out[2][1]["extra"]) == {"leal_junior_2016",
                                                                  "calanca_sel"}
    assert set(out[2][1]["elapsed_by_paper_s"]) == {"leal_junior_2016", "calanca_sel"}
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="jobs"):
            report.run("leal_junior_2016", str(tmp_path), progress=False, jobs=bad)
