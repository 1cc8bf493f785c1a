"""The papers as cases of the library: one module per paper (``diagrams.cases.<paper key>``), with
every number the paper states or we assume for it -- its tables, its ``ASSUMPTIONS``, the readings
of ambiguous values, the presets (component parameter sets) -- and every named set-up that the
reproduction report, the benchmark, the design studies and the notebooks build.

This package imports no case module: importing one case does not import the others.
"""
