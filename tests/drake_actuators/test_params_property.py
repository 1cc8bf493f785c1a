"""Property-based test (hypothesis) of every parameter class (issue 16).

Over every field of every :class:`drake_actuators.params.Params` subclass, a value drawn from
random finite numbers (negative, zero, tiny, huge), integers, inf, NaN, booleans, strings and None
either gives an object holding a value of the field's kind (a finite real number for a ``float``
field, True/False for a ``bool``, an instance for a nested parameter set, ...) or raises
ValueError/TypeError whose message names the field. For a few builders, a parameter set with one
(nested) field replaced either is refused the same way or builds a diagram that simulates 1 ms
with finite results.
"""

import dataclasses
import importlib
import math
import numbers
import pkgutil
import sys

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import diagrams  # noqa: E402
import drake_actuators  # noqa: E402
from drake_actuators.params import Params, _field_kinds  # noqa: E402

for _pkg in (drake_actuators, diagrams):
    for _m in pkgutil.walk_packages(_pkg.__path__, _pkg.__name__ + "."):
        importlib.import_module(_m.name)


def _subclasses(cls):
    for sub in cls.__subclasses__():
        yield sub
        yield from _subclasses(sub)


CLASSES = sorted({c for c in _subclasses(Params) if dataclasses.is_dataclass(c)},
                 key=lambda c: (c.__module__, c.__qualname__))


def _collect(value, found):
    if isinstance(value, Params) and dataclasses.is_dataclass(value):
        found.setdefault(type(value), value)
        for f in dataclasses.fields(value):
            _collect(getattr(value, f.name), found)
    elif isinstance(value, (tuple, list)):
        for v in value:
            _collect(v, found)


def _bases():
    """A valid instance of every class: a literature set (module constant, or nested in one),
    else the class with its required fields filled with plain valid values."""
    found = {}
    for mod in list(sys.modules.values()):
        if getattr(mod, "__name__", "").startswith(("drake_actuators", "diagrams")):
            for v in list(vars(mod).values()):
                _collect(v, found)
    def build(cls):
        # a class whose fields are parameter sets of classes no preset holds builds those first
        if cls not in found:
            kinds = {name: (kind, target) for name, kind, _, target in _field_kinds(cls)}
            kw = {}
            for f in dataclasses.fields(cls):
                if not f.init or f.default is not dataclasses.MISSING \
                        or f.default_factory is not dataclasses.MISSING:
                    continue
                kind, target = kinds[f.name]
                kw[f.name] = {"float": 1.0, "int": 10, "bool": False, "str": ""}.get(kind) \
                    if kind != "params" else build(target)
            found[cls] = cls(**kw)
        return found[cls]

    for cls in CLASSES:
        build(cls)
    return found


BASES = _bases()

SPECIAL = [math.nan, math.inf, -math.inf, True, False, None, "", "1.0", "abc", 0, 0.0, -0.0, -1,
           -1.0, 1e-300, 1e300, np.float64(2.5), np.nan, np.bool_(True)]
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),        # random reals, +-0, inf, NaN
    st.integers(min_value=-10**9, max_value=10**9),
    st.booleans(),
    st.none(),
    st.text(max_size=4),
    st.sampled_from(SPECIAL),
)


def _is_bool(v):
    return isinstance(v, (bool, np.bool_))


def _of_its_kind(kind, optional, target, value):
    """Whether an accepted ``value`` is of the field's kind (else it was accepted silently)."""
    if value is None:
        return optional or kind is None
    if kind == "float":
        return (not _is_bool(value) and isinstance(value, numbers.Real)
                and math.isfinite(value))
    if kind == "int":
        return not _is_bool(value) and isinstance(value, numbers.Integral)
    if kind == "bool":
        return _is_bool(value)
    if kind == "str":
        return isinstance(value, str)
    if kind == "params":
        return isinstance(value, target)
    if kind == "tuple":
        return isinstance(value, (tuple, list))
    return True  # a field of another annotation: the class's own checks decide


def _fields(cls):
    kinds = {name: (kind, optional, target) for name, kind, optional, target in _field_kinds(cls)}
    return [(f.name, *kinds.get(f.name, (None, True, None)))
            for f in dataclasses.fields(cls) if f.init]


def _check_one(cls, name, kind, optional, target, value):
    base = BASES[cls]
    try:
        obj = dataclasses.replace(base, **{name: value})
    except (ValueError, TypeError) as exc:
        assert name in str(exc), (f"{cls.__name__}.{name} = {value!r} raised an error that does "
                                  f"not name the field: {type(exc).__name__}: {exc}")
        return False
    assert _of_its_kind(kind, optional, target, value), \
        f"{cls.__name__}.{name} ({kind}{' | None' if optional else ''}) silently accepted {value!r}"
    held = getattr(obj, name)
    assert held is value or held == value or (isinstance(held, float) and math.isnan(held))
    return True


def test_every_class_is_enumerated_and_has_a_valid_instance():
    names = {c.__name__ for c in CLASSES}
    assert len(CLASSES) >= 50
    assert {"ESEAParams", "HSEAParams", "SELParams", "PREHydrAParams", "CPEAParams",
            "PidGains", "DCMotorParams", "SpringDamperParams"} <= names
    for cls in CLASSES:
        assert type(BASES[cls]) is cls
        assert dataclasses.replace(BASES[cls]) == BASES[cls]  # the base itself is valid


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_every_field_refuses_non_finite_bool_str_and_none_values(cls):
    """Exhaustive over the fields: NaN, +-inf, a string and None are refused by every float
    field (None unless it is optional), a bool by every number field, 1 by every flag."""
    for name, kind, optional, target in _fields(cls):
        for value in SPECIAL + [1, np.int64(3)]:
            accepted = _check_one(cls, name, kind, optional, target, value)
            if kind == "float" and (isinstance(value, str) or _is_bool(value)
                                    or (isinstance(value, float) and not math.isfinite(value))):
                assert not accepted
            if kind in ("params", "bool", "int", "str") and value is None and not optional:
                assert not accepted
            if kind == "bool" and not _is_bool(value):
                assert not accepted


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
@settings(max_examples=15, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_random_values_in_every_field_are_refused_naming_it_or_of_its_kind(cls, data):
    for name, kind, optional, target in _fields(cls):
        _check_one(cls, name, kind, optional, target, data.draw(VALUES, label=name))


# --- builders --------------------------------------------------------------------------------

def _leaves(params, prefix=""):
    """``outer__inner`` paths of the numeric and flag fields of a nested parameter set."""
    out = []
    for name, kind, optional, target in _fields(type(params)):
        value = getattr(params, name)
        if kind == "params" and value is not None:
            out += _leaves(value, f"{prefix}{name}__")
        elif kind in ("float", "int", "bool"):
            out.append((f"{prefix}{name}", name, value))
    return out


def _builders():
    from diagrams.cases.calanca_sel import CALANCA_SEL
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA, LEAL_JUNIOR_2016_HSEA
    from diagrams.esea import build_esea
    from diagrams.hsea import build_hsea
    from diagrams.sel import build_sel
    return {"esea": (build_esea, LEAL_JUNIOR_2016_ESEA),
            "hsea": (build_hsea, LEAL_JUNIOR_2016_HSEA),
            "sel": (build_sel, CALANCA_SEL)}


BUILDERS = _builders()


def _builder_value(nominal):
    """Near the literature value (x 1e-2 .. 1e2, sign flipped, zero) or a bad kind."""
    if _is_bool(nominal):
        scaled = st.booleans()
    else:
        base = float(nominal) if nominal else 1.0
        scaled = st.floats(-2.0, 2.0).map(lambda e: base * 10.0 ** e)
    return st.one_of(scaled, scaled.map(lambda v: -v), st.sampled_from(
        [0, 0.0, math.nan, math.inf, -math.inf, True, None, "1.0"]))


@pytest.mark.parametrize("builder", sorted(BUILDERS))
@settings(max_examples=10, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_builders_refuse_a_bad_field_naming_it_or_simulate_1ms_finite(builder, data):
    from simulation.simulator import SimulationError, simulate
    build, params = BUILDERS[builder]
    path, name, nominal = data.draw(st.sampled_from(_leaves(params)), label="field")
    value = data.draw(_builder_value(nominal), label="value")
    try:
        diagram = build(params.replace(**{path: value}))
    except (ValueError, TypeError) as exc:
        assert name in str(exc), f"{builder}: {path} = {value!r}: {type(exc).__name__}: {exc}"
        return
    # a value far from the literature one can make the model stiff (the HSEA arm's ground
    # offset at 1 m: a 3.3 MN deflection force), not wrong: the run is bounded by a step
    # budget, and what it computed until then must be finite too
    try:
        result = simulate(diagram, 1e-3, defaults="zero", max_steps=20_000)
    except SimulationError as err:
        if err.budget is None:
            raise
        result = err.result
    for port, signal in result.signals.items():
        assert np.all(np.isfinite(np.asarray(signal, dtype=float))), \
            f"{builder}: {path} = {value!r} gives a non-finite {port}"
