"""Fixtures shared between the analysis test modules."""

import copy

import pytest


@pytest.fixture(scope="session")
def shared_task_metrics():
    """:func:`analysis.benchmark.task_metrics`, memoized by subject key for the session.

    The shared-task simulations take tens of seconds; test_benchmark_task.py asserts on their
    rows and test_benchmark.py's report-section test writes their table, from one run each.
    Both modules are in the xdist group ``benchmark_task`` so that ``pytest -n N --dist
    loadgroup`` (scripts/test.sh) runs them in one worker, which holds this cache. Every call
    returns a fresh copy of the row.
    """
    from analysis import benchmark as bm
    compute, cache = bm.task_metrics, {}

    def task_metrics(subject):
        if subject.key not in cache:
            cache[subject.key] = compute(subject)
        return copy.deepcopy(cache[subject.key])

    return task_metrics


@pytest.fixture(scope="session")
def report_and_workspace(tmp_path_factory):
    """The Leal Junior report (one paper: run in this process) and the workspace it computed
    its rows in, so that tests of the workspace's cached computations (the flow-gain
    inference, the ESEA inverse problems) read the report's instead of computing them again.
    The modules that use it (test_reproduce.py, test_leal_readings.py) are in the xdist group
    ``leal_junior_2016_report``: one worker computes it once."""
    from analysis.reproduce import leal_junior_2016 as lj
    from analysis.reproduce.report import run
    made = []

    class Recorded(lj.Workspace):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self)

    out = tmp_path_factory.mktemp("report")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(lj, "Workspace", Recorded)
        rows = run("leal_junior_2016", str(out), progress=False)
    assert len(made) == 1
    return out, {r.claim.id: r for r in rows}, made[0]


@pytest.fixture(scope="session")
def report(report_and_workspace):
    return report_and_workspace[:2]
