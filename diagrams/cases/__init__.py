"""The cases: one module per paper, holding every number the paper states or we assume for it
(its tables, its assumptions, the readings of ambiguous values, the presets) and every named
set-up the report, the benchmark, the design studies and the notebooks build.

This package imports no case module: importing one case does not import the others.
"""
