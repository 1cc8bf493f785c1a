"""The cases: one module per paper, the only place where that paper's numbers live.

A case module holds every number its paper states (its tables, as a mapping where one exists) or
that we assume for it (its ``ASSUMPTIONS``, with the reason for each value), the one adopted
reading of every printed value that can be read two ways (the alternatives beside it, as data),
the presets built from them (the component parameter sets and the builders' parameter objects)
and every named set-up that the reproduction report, the benchmark, the design studies and the
notebooks build. It uses the library the way a user's own actuator would: the components of
:mod:`drake_actuators` and the builders of :mod:`diagrams`, which never import a case.

Import a case directly (``from diagrams.cases import leal_junior_2016 as leal``); this package
imports none of them, so importing one case does not import the others.
"""
