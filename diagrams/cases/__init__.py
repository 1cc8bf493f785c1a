"""The papers as cases of the library: one module per paper with every number the paper states or
we assume for it (its tables, its assumed values, the readings of ambiguous values, the parameter
presets) and every named set-up (the configurations the report, the benchmark, the design studies
and the notebooks build). This package imports no case module: importing one case does not import
the others.
"""
