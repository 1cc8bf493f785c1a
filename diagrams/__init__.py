"""The papers' actuator systems as Drake Diagram builders with named exported ports.

Each module exposes ``build_<system>(params=..., ...) -> Diagram`` and ``add_<part>(builder, ...)``
helpers that other diagrams reuse. The same Diagram serves simulation and linearization.
"""
