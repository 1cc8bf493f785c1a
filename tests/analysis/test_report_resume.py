"""The report's row cache: a run interrupted after a paper is resumed with ``--resume`` without
recomputing that paper, and gives the same rows as an uninterrupted run (issue 16).

The papers are fakes (their claims are real registry entries, their computation is a counted
stand-in) so that these tests take seconds; the cache logic they exercise is the real one.
"""

import json
import os
import types
import uuid

import pytest

from analysis.reproduce import registry, report

PAPERS = ("leal_junior_2016", "calanca_sel")


@pytest.fixture
def fake_papers(tmp_path, monkeypatch):
    """Two fake papers; ``calls`` counts evaluations per paper across processes (marker files),
    ``stop_at`` (a claim id) makes that claim raise KeyboardInterrupt, as Ctrl-C would."""
    claims = [c for c in registry.claims_for("all") if c.paper in PAPERS][::12]
    markers = tmp_path / "markers"
    markers.mkdir()
    state = types.SimpleNamespace(stop_at=None, figure=None)

    def evaluate(c, ws):
        if c.id == state.stop_at:
            raise KeyboardInterrupt
        (markers / f"{c.paper}-{uuid.uuid4().hex}").touch()
        value = c.published * (1.0 + 0.01 * len(c.id)) if c.paper == "calanca_sel" \
            else c.published
        out = registry.Outcome(value, explanation=f"fake {c.id}", explained=True,
                               details={"x": [value, 0.1 * value], "n": len(c.id)},
                               figures=[f"{c.paper}_{state.figure}"] if state.figure else [])
        verdict = "reproduced" if c.within(value) else "differs - explained"
        return registry.Row(c, out, verdict)

    def figures_of(paper):
        def write(ws, out_dir):
            (markers / f"fig-{paper}-{uuid.uuid4().hex}").touch()
            return {"intro": f"{paper} intro", "sections": [f"table of {paper}"],
                    "json": {"paper": paper}}
        return write

    fake = [types.SimpleNamespace(PAPER=p, Workspace=lambda out_dir, full: None,
                                  write_figures_and_tables=figures_of(p)) for p in PAPERS]
    monkeypatch.setattr(report, "claims_for", lambda paper: claims)
    monkeypatch.setattr(report, "_paper_modules", lambda paper: fake)
    monkeypatch.setattr(report, "evaluate", evaluate)

    def calls(prefix):
        return sum(1 for n in os.listdir(markers) if n.startswith(prefix))

    state.claims, state.calls = claims, calls
    state.n = {p: sum(c.paper == p for c in claims) for p in PAPERS}
    return state


def table(out_dir):
    data = json.loads((out_dir / "report.json").read_text())
    return data, [dict(r) for r in data["rows"]]


def test_interrupted_serial_run_resumes_without_recomputing_the_finished_paper(tmp_path,
                                                                               fake_papers):
    f = fake_papers
    clean = tmp_path / "clean"
    rows_clean = report.run("leal_junior_2016", str(clean), progress=False, jobs=1)
    _, table_clean = table(clean)
    assert len(rows_clean) == len(f.claims) and f.calls("leal") == f.n["leal_junior_2016"]

    out = tmp_path / "out"
    first_calanca = next(c.id for c in f.claims if c.paper == "calanca_sel")
    f.stop_at = first_calanca  # Ctrl-C at the second paper's first claim
    before = f.calls("leal"), f.calls("calanca")
    report.run("leal_junior_2016", str(out), progress=False, jobs=1)
    data, _ = table(out)
    assert data["interrupted"] is True and len(data["rows"]) == f.n["leal_junior_2016"]
    assert sorted(os.listdir(out / report.CACHE_DIR)) == ["leal_junior_2016.pkl"]
    assert f.calls("leal") - before[0] == f.n["leal_junior_2016"]

    f.stop_at = None
    before = f.calls("leal"), f.calls("calanca"), f.calls("fig-leal")
    rows = report.run("leal_junior_2016", str(out), progress=False, jobs=1, resume=True)
    data, table_resumed = table(out)
    assert f.calls("leal") == before[0], "the finished paper was computed again"
    assert f.calls("fig-leal") == before[2], "its figures were drawn again"
    assert f.calls("calanca") - before[1] == f.n["calanca_sel"]
    assert data["interrupted"] is False and data["resumed"] == ["leal_junior_2016"]
    assert table_resumed == table_clean  # identical rows, values, details, verdicts
    assert [(r.claim.id, r.verdict, r.outcome.value, r.outcome.details) for r in rows] == \
        [(r.claim.id, r.verdict, r.outcome.value, r.outcome.details) for r in rows_clean]
    assert data["extra"] == json.loads((clean / "report.json").read_text())["extra"]
    assert "Resumed: leal_junior_2016" in (out / "report.md").read_text()
    # run times: the reused paper keeps the time it took when it was computed
    assert set(data["elapsed_by_paper_s"]) == set(PAPERS)

    # without --resume everything runs again
    before = f.calls("leal"), f.calls("calanca")
    report.run("leal_junior_2016", str(out), progress=False, jobs=1)
    assert (f.calls("leal") - before[0], f.calls("calanca") - before[1]) == \
        (f.n["leal_junior_2016"], f.n["calanca_sel"])
    assert table(out)[0]["resumed"] == []


def test_parallel_resume_options_in_the_key_and_missing_figures(tmp_path, fake_papers):
    f = fake_papers
    out = tmp_path / "out"
    report.run("leal_junior_2016", str(out), progress=False, jobs=2)
    _, table_first = table(out)
    os.remove(out / report.CACHE_DIR / "calanca_sel.pkl")  # as if killed before it finished
    before = f.calls("leal"), f.calls("calanca")
    report.run("leal_junior_2016", str(out), progress=False, jobs=2, resume=True)
    data, table_resumed = table(out)
    assert (f.calls("leal") - before[0], f.calls("calanca") - before[1]) == \
        (0, f.n["calanca_sel"])
    assert data["resumed"] == ["leal_junior_2016"] and table_resumed == table_first
    # everything cached: no task runs, no worker is needed
    before = f.calls("leal"), f.calls("calanca")
    report.run("leal_junior_2016", str(out), progress=False, jobs=2, resume=True)
    assert (f.calls("leal"), f.calls("calanca")) == before
    assert table(out)[0]["resumed"] == list(PAPERS) and table(out)[1] == table_first
    # the options are part of the key: --no-figures (or --full) does not reuse a figures run
    before = f.calls("leal")
    report.run("leal_junior_2016", str(out), progress=False, jobs=1, figures=False, resume=True)
    assert f.calls("leal") - before == f.n["leal_junior_2016"]
    assert table(out)[0]["resumed"] == []
    # a cached paper whose figure file is gone is run again (to draw it)
    f.figure = "fig.png"  # each outcome lists <paper>_fig.png
    for p in PAPERS:
        (out / f"{p}_fig.png").write_text("png")
    report.run("leal_junior_2016", str(out), progress=False, jobs=1)
    before = f.calls("leal")
    report.run("leal_junior_2016", str(out), progress=False, jobs=1, resume=True)
    assert f.calls("leal") == before and table(out)[0]["resumed"] == list(PAPERS)
    os.remove(out / "leal_junior_2016_fig.png")
    report.run("leal_junior_2016", str(out), progress=False, jobs=1, resume=True)
    assert f.calls("leal") - before == f.n["leal_junior_2016"]
    assert table(out)[0]["resumed"] == ["calanca_sel"]
    # a damaged cache entry is recomputed with a warning, not fatal
    (out / "leal_junior_2016_fig.png").write_text("png")  # (the fake draws no file)
    (out / report.CACHE_DIR / "calanca_sel.pkl").write_bytes(b"not a pickle")
    with pytest.warns(RuntimeWarning, match="unreadable"):
        report.run("leal_junior_2016", str(out), progress=False, jobs=1, resume=True)
    assert table(out)[0]["resumed"] == ["leal_junior_2016"]
    with pytest.raises(ValueError, match="resume"):
        report.run("leal_junior_2016", str(out), progress=False, jobs=1, resume="yes")


def test_cli_resume_flag_and_the_hint_after_an_interruption(tmp_path, fake_papers, capsys):
    from analysis.cli import main
    f = fake_papers
    out = tmp_path / "cli"
    f.stop_at = next(c.id for c in f.claims if c.paper == "calanca_sel")
    assert main(["reproduce", "leal_junior_2016", "--out", str(out), "--quiet", "--jobs", "1",
                 "--no-figures"]) == 130
    assert "rerun with --resume to continue" in capsys.readouterr().out
    f.stop_at = None
    before = f.calls("leal")
    assert main(["reproduce", "leal_junior_2016", "--out", str(out), "--quiet", "--jobs", "1",
                 "--no-figures", "--resume"]) == 0
    assert "resumed: leal_junior_2016 from the cache" in capsys.readouterr().out
    assert f.calls("leal") == before
    assert len(table(out)[1]) == len(f.claims)


def test_code_version_changes_with_the_code(tmp_path, monkeypatch):
    """The key's code version is a hash of the packages' files: editing one changes it."""
    v = report.code_version()
    assert len(v) == 64 and report.code_version() == v  # computed once per process
    pkg = tmp_path / "tree" / "pkg"
    (pkg / "sub" / "__pycache__").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "model.urdf").write_text("<robot/>")
    h = report._tree_hash(str(tmp_path / "tree"), ["pkg"])
    (pkg / "sub" / "__pycache__" / "a.cpython-311.pyc").write_bytes(b"\0")
    assert report._tree_hash(str(tmp_path / "tree"), ["pkg"]) == h  # caches do not count
    (pkg / "a.py").write_text("x = 2\n")
    assert report._tree_hash(str(tmp_path / "tree"), ["pkg"]) != h  # an edit does
    (pkg / "a.py").write_text("x = 1\n")
    assert report._tree_hash(str(tmp_path / "tree"), ["pkg"]) == h
    (pkg / "sub" / "model.urdf").rename(pkg / "sub" / "other.urdf")
    assert report._tree_hash(str(tmp_path / "tree"), ["pkg"]) != h  # so does a rename
    cache = report._RowCache(str(tmp_path), False, True, True, [])
    other = report._RowCache(str(tmp_path), True, True, True, [])
    assert cache.key("prehydra") != other.key("prehydra") != other.key("calanca_sel")
    monkeypatch.setattr(report, "_code_version_memo", ["another code version"])
    assert report._RowCache(str(tmp_path), False, True, True, []).key("prehydra") != \
        cache.key("prehydra")


def test_sigterm_then_resume_through_the_cli(tmp_path):
    """The CLI in a subprocess: SIGTERM while the second paper runs (exit 130); the rerun with
    --resume does not evaluate the first paper again and ends with every row."""
    import signal
    import subprocess
    import sys
    import textwrap
    import time
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    out, log = tmp_path / "report", tmp_path / "evaluated"
    script = tmp_path / "run.py"
    script.write_text(textwrap.dedent(f"""
        import sys, time, types
        sys.path.insert(0, {str(root)!r})
        from analysis.reproduce import registry, report
        claims = [c for c in registry.claims_for("all") if c.paper in {PAPERS!r}][::12]
        report.claims_for = lambda paper: claims
        fake = [types.SimpleNamespace(PAPER=p, Workspace=lambda out_dir, full: None,
                                      write_figures_and_tables=lambda ws, out: {{}})
                for p in {PAPERS!r}]
        report._paper_modules = lambda paper: fake
        def slow(c, ws):
            with open({str(log)!r}, "a") as f:
                f.write(c.paper + "\\n")
            if c.paper == "calanca_sel" and "--resume" not in sys.argv:
                time.sleep(60)
            return registry.Row(c, registry.Outcome(c.published), "reproduced")
        report.evaluate = slow
        from analysis.cli import main
        sys.exit(main(["reproduce", "leal_junior_2016", "--out", {str(out)!r}, "--quiet",
                       "--no-figures", "--jobs", "1", *sys.argv[1:]]))
    """))
    p = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=dict(os.environ, MPLBACKEND="Agg"))
    t0 = time.time()
    while not (log.exists() and "calanca_sel" in log.read_text()) and time.time() - t0 < 60:
        assert p.poll() is None, p.communicate()
        time.sleep(0.05)
    p.send_signal(signal.SIGTERM)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 130, stderr
    assert "rerun with --resume to continue" in stdout
    first = log.read_text().split()
    n_leal = first.count("leal_junior_2016")
    assert n_leal > 0 and (out / report.CACHE_DIR / "leal_junior_2016.pkl").exists()
    p = subprocess.run([sys.executable, str(script), "--resume"], capture_output=True, text=True,
                       env=dict(os.environ, MPLBACKEND="Agg"), timeout=120)
    assert p.returncode == 0, p.stderr
    assert "resumed: leal_junior_2016 from the cache" in p.stdout
    second = log.read_text().split()[len(first):]
    assert "leal_junior_2016" not in second and second.count("calanca_sel") > 0
    data = json.loads((out / "report.json").read_text())
    assert data["interrupted"] is False and data["resumed"] == ["leal_junior_2016"]
    assert len(data["rows"]) == n_leal + second.count("calanca_sel")


def test_markdown_writes_a_shared_explanation_once(tmp_path):
    """Rows with the same explanation refer to one numbered entry instead of repeating it."""
    from analysis.reproduce.registry import Claim, Outcome, Row
    from analysis.reproduce.report import write_markdown

    def row(i, text):
        c = Claim(id=f"x{i}", paper="calanca_sel", where="-", quantity="q", published=1.0,
                  unit="-", compute=lambda ws: None, how="h")
        return Row(claim=c, outcome=Outcome(2.0, explanation=text, explained=True),
                   verdict="differs - explained")
    shared = "the same cause, quantified: 2 against 1"
    rows = [row(1, shared), row(2, "its own cause"), row(3, shared)]
    path = tmp_path / "r.md"
    write_markdown(rows, str(path))
    md = path.read_text()
    assert md.count(shared) == 1
    assert "- **x1** (differs - explained; computed as: h): see shared explanation E1" in md
    assert "- **E1** (x1, x3): " + shared in md
    assert "- **x2** (differs - explained; computed as: h): its own cause" in md
