"""Workspaces: the computations on a case's set-ups that several callers share, cached.

A case (:mod:`diagrams.cases`) holds a paper's numbers and named set-ups; computing on them
(linearizations, tunings, simulated steps) needs :mod:`analysis`, a layer above the cases, so the
cached computations that the reproduction report, the benchmark and the design studies share live
here, one module per case that has them. This package imports none of them.
"""
