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
