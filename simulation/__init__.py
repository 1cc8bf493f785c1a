"""Run machinery of drake-actuators: what runs a Diagram, below the diagrams and the analysis.

The layers are ``drake_actuators`` (components) -> ``simulation`` (this package) ->
``diagrams`` (builders and the papers' cases) -> ``analysis``; this package imports only
``drake_actuators`` and pydrake/NumPy.

- :mod:`simulation.simulator` -- the one simulator: :func:`~simulation.simulator.simulate`
  (sources, logs, divergence monitor, wall-time and step budgets, the chunked mode of the
  arm-collision runner), :class:`~simulation.simulator.SimulationResult`,
  :func:`~simulation.simulator.profile_steps`, and the one integrator-name map
  (:data:`~simulation.simulator.INTEGRATORS`, :func:`~simulation.simulator.resolve_integrator`);
- :mod:`simulation.diagnostics` -- where a run's steps go (:class:`StepProfile`);
- :mod:`simulation.stats` -- the step statistics every runner reports (:class:`StepStats`) and
  :class:`SimulationError` (the module was ``drake_actuators.simstats``: renamed ``stats`` here,
  the package name says the rest);
- :mod:`simulation.compiled` -- a Diagram's leaves fused into C++ ``SymbolicVectorSystem`` s
  or generated Python (:func:`~simulation.compiled.compile_diagram`);
- :mod:`simulation.introspection` -- port and state helpers (state owners, initial states).

``from analysis import simulate, SimulationResult, SimulationError, profile_steps`` works as
before: :mod:`analysis` exports these names. Importing this package imports none of its modules.
"""
