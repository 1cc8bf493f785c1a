"""The benchmark's metrics over a selection of the registered subjects: :func:`run_benchmark`
(linear metrics) and :func:`run_task` (the shared task)."""

from __future__ import annotations

from analysis.benchmark.linear import linear_metrics
from analysis.benchmark.subjects import builtin_subjects
from analysis.benchmark.task import task_metrics

__all__ = ["select_subjects", "run_benchmark", "run_task"]


def select_subjects(keys=None) -> list:
    """The subjects ``keys`` (default: all the library's, :func:`builtin_subjects`), in order."""
    subs = builtin_subjects()
    keys = list(subs) if keys is None else list(keys)
    unknown = [k for k in keys if k not in subs]
    if unknown:
        raise ValueError(f"unknown benchmark subject(s) {unknown}; registered: {sorted(subs)}")
    return [subs[k] for k in keys]


def run_benchmark(keys=None) -> list:
    """:func:`linear_metrics` of the subjects ``keys`` (default: all registered)."""
    return [linear_metrics(s) for s in select_subjects(keys)]


def run_task(keys=None) -> list:
    """:func:`task_metrics` of the subjects ``keys`` (default: all registered)."""
    return [task_metrics(s) for s in select_subjects(keys)]
