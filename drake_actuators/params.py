"""Validation helpers for the frozen ``FooParams`` dataclasses.

Every parameter dataclass calls these from ``__post_init__`` so that a non-physical value raises
``ValueError`` naming the field, the value and the allowed range, e.g.::

    ValueError: DCMotorParams.armature_resistance = -1.0 [Ohm] is not allowed: must be > 0

One way to vary a parameter: every parameter class derives from :class:`Params` and has
``p.replace(field=value, ...)`` (:func:`replace`): a new instance, validated by its
``__post_init__`` like any other; an unknown field name raises :class:`UnknownParameterError`
naming the allowed fields; ``outer__inner=value`` replaces a field of a nested parameter set
(``ESEA.replace(spring__stiffness=1e5)``).

A parameter is declared once, with its unit, its allowed values and its meaning, as field
metadata (:func:`param`); :func:`parameters` makes the frozen dataclass and writes the
``Attributes`` section of its docstring from those declarations, and :class:`Params` checks every
declared bound before the class's own ``__post_init__`` (left for the checks that relate fields in
other ways)::

    @parameters
    class DCMotorParams(Params):
        '''Parameters of :class:`DCMotor`.'''
        armature_inductance: float = param("H", "> 0", "L.")
        viscous_friction: float = param("N m s/rad", ">= 0", "C.", default=0.0)

The bound is one of ``"> a"``, ``">= a"``, ``"< b"``, ``"<= b"`` or an interval ``"[a, b]"``,
``"(a, b]"``, ... whose ends are numbers, ``inf`` or the name of another field of the class
(``"[0, supply_pressure)"``); ``None`` for a value only required finite (a ``float``) or not
checked here. The message names the unit, and a one-sided bound naming a field that field's
value (``... = 1.0 [Pa] is not allowed: must be >= minimum_pressure = 2300.0``); an interval
is named as such (``must be in [0.0, 1e7) (the bound supply_pressure = 1e7)``). :func:`field_info` lists a class's declarations (unit, bound, doc) for tools: sweep
axes, sensitivity tables.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
import numbers
import re
import textwrap
import types
import typing

__all__ = ["check_positive", "check_nonnegative", "check_finite", "check_range", "validate",
           "check_number", "check_flag", "check_instance", "check_field_types", "replace", "Params",
           "UnknownParameterError", "ParameterTypeError", "param", "parameters", "field_info",
           "check_declared"]


def _fmt(obj, field, value, unit):
    u = f" [{unit}]" if unit else ""
    return f"{type(obj).__name__}.{field} = {value!r}{u} is not allowed"


def _is_bool(value) -> bool:
    return isinstance(value, bool) or type(value).__name__ == "bool_"  # numpy.bool_


def _a(name: str) -> str:
    """``name`` with its indefinite article: "a float", "an int", "an ESEAParams"."""
    return f"{'an' if name[:1].upper() in 'AEIOU' else 'a'} {name}"


def check_finite(obj, field, unit=""):
    value = getattr(obj, field)
    if _is_bool(value) or isinstance(value, (str, bytes)):
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be a finite real number, not "
                         f"{_a(type(value).__name__)}")
    try:
        ok = math.isfinite(value)
    except TypeError:
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be a finite real number") from None
    if not ok:
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be finite")
    return value


def check_positive(obj, field, unit=""):
    value = check_finite(obj, field, unit)
    if not value > 0:
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be > 0")
    return value


def check_nonnegative(obj, field, unit=""):
    value = check_finite(obj, field, unit)
    if not value >= 0:
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be >= 0")
    return value


def check_range(obj, field, lo=-math.inf, hi=math.inf, unit="", lo_open=False, hi_open=False,
                lo_field=None, hi_field=None):
    """``lo <= value <= hi`` (open ends with ``lo_open``/``hi_open``); ``lo_field``/``hi_field``
    name the fields a bound comes from, so the message names both parameters."""
    value = check_finite(obj, field, unit)
    lo_ok = value > lo if lo_open else value >= lo
    hi_ok = value < hi if hi_open else value <= hi
    if not (lo_ok and hi_ok):
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        src = [f"{name} = {bound!r}" for name, bound in ((lo_field, lo), (hi_field, hi)) if name]
        why = f" (the bound {' and '.join(src)})" if src else ""
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be in {lb}{lo}, {hi}{rb}{why}")
    return value


def validate(obj, positive=(), nonnegative=(), finite=(), units=None):
    """Check groups of fields of a dataclass instance; ``units`` maps field -> unit string."""
    units = units or {}
    for f in positive:
        check_positive(obj, f, units.get(f, ""))
    for f in nonnegative:
        check_nonnegative(obj, f, units.get(f, ""))
    for f in finite:
        check_finite(obj, f, units.get(f, ""))


def check_number(where: str, name: str, value, unit: str = "", positive: bool = False):
    """A function argument that must be a real number (not a bool or a string), finite and,
    with ``positive``, > 0; returns it as float or raises ValueError naming ``where`` and
    ``name``, e.g. ``simulate(): t_start = -inf [s] is not allowed: must be a finite number``."""
    u = f" [{unit}]" if unit else ""
    need = "a finite number > 0" if positive else "a finite number"
    ok = not isinstance(value, bool)
    if ok:
        try:
            x = float(value) if not isinstance(value, (str, bytes)) else math.nan
        except (TypeError, ValueError):
            x = math.nan
        ok = math.isfinite(x) and (x > 0 or not positive)
    if not ok:
        raise ValueError(f"{where}: {name} = {value!r}{u} is not allowed: must be {need}")
    return x


def check_flag(where: str, name: str, value) -> bool:
    """A function argument that must be True or False (not 1, 'no' or None: a string would read
    as true); returns it or raises TypeError naming ``where`` and ``name``."""
    if not isinstance(value, bool):
        raise TypeError(f"{where}: {name} = {value!r} is not allowed: must be True or False")
    return value


def check_instance(where: str, name: str, value, cls, allow_none: bool = False):
    """A function argument that must be an instance of ``cls`` (a parameter set, typically);
    returns it or raises TypeError naming ``where``, ``name`` and the class."""
    if (value is None and allow_none) or isinstance(value, cls):
        return value
    need = _a(cls.__name__) + (" or None" if allow_none else "")
    raise TypeError(f"{where}: {name} = {value!r} is not allowed: must be {need} (use "
                    f"{cls.__name__}(...) or .replace(...) on one of the module's sets)")


class UnknownParameterError(TypeError, ValueError):
    """A field name that the parameter class does not have (a TypeError, as Python raises for an
    unknown keyword argument, and a ValueError, as for every other bad parameter here)."""


def _init_fields(params):
    return [f.name for f in dataclasses.fields(params) if f.init]


def replace(params, **changes):
    """A copy of the parameter dataclass ``params`` with ``changes`` applied, validated.

    The copy is made through the class's ``__init__``, so ``__post_init__`` checks the new
    values exactly as for a new instance (a bad value raises ``ValueError`` naming the field).
    ``outer__inner=value`` replaces ``inner`` of the nested parameter set held in ``outer``
    (any depth), e.g. ``replace(esea, spring__stiffness=1e5, motor__armature_resistance=2.0)``.

    Raises
    ------
    UnknownParameterError
        A name that is not a field (the message lists the fields), or ``outer__inner`` where
        ``outer`` does not hold a parameter dataclass.
    TypeError
        ``params`` is not a dataclass instance.
    """
    if not dataclasses.is_dataclass(params) or isinstance(params, type):
        raise TypeError(f"replace() needs a parameter dataclass instance, got "
                        f"{type(params).__name__}")
    cls = type(params).__name__
    allowed = _init_fields(params)
    direct, nested = {}, {}
    for key, value in changes.items():
        head, sep, rest = key.partition("__")
        if head not in allowed or (sep and not rest):
            raise UnknownParameterError(f"{cls} has no parameter {key!r}; its parameters are "
                                        f"{allowed}")
        if sep:
            nested.setdefault(head, {})[rest] = value
        else:
            direct[head] = value
    for head, sub in nested.items():
        if head in direct:
            raise ValueError(f"{cls}.replace: {head!r} is given both whole and as "
                             f"{[f'{head}__{k}' for k in sub]}")
        inner = getattr(params, head)
        if not dataclasses.is_dataclass(inner) or isinstance(inner, type):
            raise UnknownParameterError(
                f"{cls}.{head} is {type(inner).__name__}, not a parameter set: "
                f"{[f'{head}__{k}' for k in sub]} cannot be replaced inside it")
        try:
            direct[head] = replace(inner, **sub)
        except UnknownParameterError as err:
            raise UnknownParameterError(f"{cls}.{head}: {err}") from None
    return dataclasses.replace(params, **direct)


# --- field kinds from the annotations -------------------------------------------------------

class ParameterTypeError(TypeError, ValueError):
    """A parameter field holding the wrong kind of value (a string for a number, 1 for a flag,
    a number for a nested parameter set): a TypeError, and a ValueError like every other bad
    parameter here, so ``except ValueError`` catches all bad parameters."""


_KIND_CACHE: dict = {}


def _field_kinds(cls) -> list:
    """``[(field, kind, optional, target)]`` of a parameter dataclass from its annotations:
    kind ``"float"``, ``"int"``, ``"bool"``, ``"str"``, ``"params"`` (target: the class),
    ``"tuple"``; fields of any other annotation are left to the class's own checks."""
    if cls in _KIND_CACHE:
        return _KIND_CACHE[cls]
    try:
        hints = typing.get_type_hints(cls)
    except Exception:  # noqa: BLE001 - an annotation that cannot be resolved: no generic check
        hints = {}
    kinds = []
    for f in dataclasses.fields(cls):
        if not f.init or f.name not in hints:
            continue
        hint, optional = hints[f.name], False
        if typing.get_origin(hint) in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(hint) if a is not type(None)]
            optional = len(args) < len(typing.get_args(hint))
            if len(args) != 1:
                continue
            hint = args[0]
        origin = typing.get_origin(hint) or hint
        if hint is float:
            kinds.append((f.name, "float", optional, None))
        elif hint is bool:
            kinds.append((f.name, "bool", optional, None))
        elif hint is int:
            kinds.append((f.name, "int", optional, None))
        elif hint is str:
            kinds.append((f.name, "str", optional, None))
        elif origin in (tuple, list):
            kinds.append((f.name, "tuple", optional, None))
        elif isinstance(hint, type) and issubclass(hint, Params):
            kinds.append((f.name, "params", optional, hint))
    _KIND_CACHE[cls] = kinds
    return kinds


def check_field_types(obj, before: bool = False) -> None:
    """Check every field of a parameter dataclass against its annotation (:class:`Params` runs
    this around each subclass's ``__post_init__``):

    - ``float``: a real number (not a bool, a string or None), finite;
    - ``int``: an integer (not a bool); ``bool``: True or False (not 0/1, not a string);
    - ``str``: a string; a parameter class: an instance of it; ``tuple``: a tuple or list;
    - ``X | None`` / ``Optional[X]``: None or the above.

    ``before=True`` (ahead of the class's own checks) tests only what those checks need to
    run: that ``float`` fields hold real numbers, nested sets their class and ``tuple`` fields
    a tuple or list. A wrong kind raises :class:`ParameterTypeError` (a TypeError and a
    ValueError; a plain ValueError for a non-finite or non-numeric float) naming the class, the
    field, the value and what is allowed.
    """
    for name, kind, optional, target in _field_kinds(type(obj)):
        if before and kind not in ("float", "params", "tuple"):
            continue
        value = getattr(obj, name)
        if value is None and optional:
            continue
        head = f"{type(obj).__name__}.{name} = {value!r} is not allowed"
        tail = " or None" if optional else ""
        if kind == "float":
            # a number's messages name the unit declared with param(), as check_finite's do
            head = _fmt(obj, name, value, _units(type(obj)).get(name, ""))
            if _is_bool(value) or not isinstance(value, numbers.Real):
                raise ValueError(f"{head}: must be a finite real number{tail}")
            if not before and not math.isfinite(value):
                raise ValueError(f"{head}: must be finite{tail}")
        elif kind == "int":
            if _is_bool(value) or not isinstance(value, numbers.Integral):
                raise ParameterTypeError(f"{head}: must be an integer{tail}")
        elif kind == "bool":
            if not _is_bool(value):
                raise ParameterTypeError(f"{head}: must be True or False{tail}")
        elif kind == "str":
            if not isinstance(value, str):
                raise ParameterTypeError(f"{head}: must be a string{tail}")
        elif kind == "tuple":
            if not isinstance(value, (tuple, list)):
                raise ParameterTypeError(f"{head}: must be a tuple{tail}")
        elif kind == "params":
            if not isinstance(value, target):
                raise ParameterTypeError(f"{head}: must be {_a(target.__name__)}{tail}")


# --- declared parameters: unit, bound and doc once, as field metadata ----------------------

_NUM = r"[-+]?(?:inf|\d+(?:\.\d*)?(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)"
_END = rf"(?:{_NUM}|[A-Za-z_]\w*)"
_CMP_RE = re.compile(rf"^\s*(>=|<=|>|<)\s*({_END})\s*$")
_INT_RE = re.compile(rf"^\s*([\[(])\s*({_END})\s*,\s*({_END})\s*([\])])\s*$")


@dataclasses.dataclass(frozen=True)
class _Bound:
    """A parsed bound: ``lo``/``hi`` numbers or field names (str), open or closed ends."""
    text: str
    lo: object = -math.inf
    hi: object = math.inf
    lo_open: bool = False
    hi_open: bool = False


@functools.lru_cache(maxsize=None)
def _parse_bound(text: str) -> _Bound:
    def end(tok):
        try:
            return float(tok)
        except ValueError:
            return tok  # a field name
    m = _CMP_RE.match(text)
    if m:
        op, value = m.group(1), end(m.group(2))
        if op[0] == ">":
            return _Bound(text, lo=value, lo_open=(op == ">"))
        return _Bound(text, hi=value, hi_open=(op == "<"))
    m = _INT_RE.match(text)
    if m:
        return _Bound(text, lo=end(m.group(2)), hi=end(m.group(3)), lo_open=m.group(1) == "(",
                      hi_open=m.group(4) == ")")
    raise ValueError(f"param(): bound {text!r} is not understood: use '> a', '>= a', '< b', "
                     f"'<= b' or an interval such as '[a, b)' whose ends are numbers, inf or "
                     f"field names")


def param(unit: str = "", bound: str | None = None, doc: str = "", *,
          default=dataclasses.MISSING, default_factory=dataclasses.MISSING):
    """A dataclass field of a :class:`Params` class with its unit, allowed values and meaning.

    Parameters
    ----------
    unit : str
        The unit (``"N m/rad"``, ``"-"`` for a ratio, ``""`` for none), shown in the docstring
        and in every error message about the field.
    bound : str or None
        The allowed values (see the module docstring): checked when an instance is made, the
        message naming the field, the value, the unit and the bound.
    doc : str
        What the parameter is, with its symbol and source; the docstring's ``Attributes`` entry.
    default, default_factory
        As for :func:`dataclasses.field`; without either the field is required.
    """
    if bound is not None:
        _parse_bound(bound)  # a typo in a bound fails at import, not at the first instance
    meta = {"unit": unit, "bound": bound, "doc": doc}
    return dataclasses.field(default=default, default_factory=default_factory, metadata=meta)


def field_info(cls) -> dict:
    """``{field: {"unit", "bound", "doc"}}`` of the fields a parameter class declares with
    :func:`param` (an instance works too), in field order."""
    cls = cls if isinstance(cls, type) else type(cls)
    return {f.name: dict(f.metadata) for f in dataclasses.fields(cls) if "bound" in f.metadata}


_DECLARED_CACHE: dict = {}
_UNITS_CACHE: dict = {}


def _units(cls) -> dict:
    """``{field: unit}`` of the fields ``cls`` declares with :func:`param`."""
    if cls not in _UNITS_CACHE:
        _UNITS_CACHE[cls] = {f.name: f.metadata["unit"] for f in dataclasses.fields(cls)
                             if "unit" in f.metadata}
    return _UNITS_CACHE[cls]


def _declared(cls):
    if cls not in _DECLARED_CACHE:
        _DECLARED_CACHE[cls] = [(f.name, f.metadata["unit"], _parse_bound(f.metadata["bound"]))
                                for f in dataclasses.fields(cls)
                                if f.metadata.get("bound") is not None]
    return _DECLARED_CACHE[cls]


def check_declared(obj) -> None:
    """Check every field of a parameter dataclass against the bound :func:`param` declared for
    it (:class:`Params` runs this before the class's own ``__post_init__``). ``None`` passes (an
    optional field; whether None is allowed is the annotation's business,
    :func:`check_field_types`); a bound naming another field reads that field's value. A
    one-sided bound naming a field says so (``must be >= minimum_pressure = 100000.0``), a
    two-sided one gives the interval (``must be in [0.0, 1e7) (the bound supply_pressure =
    1e7)``)."""
    for name, unit, b in _declared(type(obj)):
        if getattr(obj, name) is None:
            continue
        if b.lo == 0.0 and b.hi == math.inf and not isinstance(b.lo, str):
            (check_positive if b.lo_open else check_nonnegative)(obj, name, unit)
            continue
        if isinstance(b.lo, str) and b.hi == math.inf:
            _check_against_field(obj, name, unit, ">" if b.lo_open else ">=", b.lo)
            continue
        if isinstance(b.hi, str) and b.lo == -math.inf:
            _check_against_field(obj, name, unit, "<" if b.hi_open else "<=", b.hi)
            continue
        lo = getattr(obj, b.lo) if isinstance(b.lo, str) else b.lo
        hi = getattr(obj, b.hi) if isinstance(b.hi, str) else b.hi
        check_range(obj, name, lo, hi, unit=unit, lo_open=b.lo_open, hi_open=b.hi_open,
                    lo_field=b.lo if isinstance(b.lo, str) else None,
                    hi_field=b.hi if isinstance(b.hi, str) else None)


_COMPARE = {">": lambda a, b: a > b, ">=": lambda a, b: a >= b, "<": lambda a, b: a < b,
            "<=": lambda a, b: a <= b}


def _check_against_field(obj, field, unit, op, other):
    """``field op other`` (a one-sided bound naming the field ``other``), finite first."""
    value = check_finite(obj, field, unit)
    bound = getattr(obj, other)
    if not _COMPARE[op](value, bound):
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be {op} {other} = {bound!r}")
    return value


def _type_name(annotation) -> str:
    if isinstance(annotation, str):
        return annotation
    return getattr(annotation, "__name__", None) or str(annotation).replace("typing.", "")


def _default_text(f) -> str:
    if f.default is not dataclasses.MISSING:
        return f" (default {f.default!r})"
    return ""


def _attributes_section(cls) -> str:
    lines = ["Attributes", "----------"]
    for f in dataclasses.fields(cls):
        if "bound" not in f.metadata:
            continue
        m = f.metadata
        unit = f"[{m['unit']}]" if m["unit"] and m["unit"] != "-" else ""
        bound = f", {m['bound']}" if m["bound"] else ""
        spec = f"{unit}{bound}{_default_text(f)}".strip(" ,")
        text = f"{spec}. {m['doc'].strip()}" if spec else m["doc"].strip()
        lines.append(f"{f.name} : {_type_name(f.type)}")
        lines.extend(textwrap.wrap(text, 92, initial_indent="    ", subsequent_indent="    ")
                     or ["    "])
    return "\n".join(lines)


def parameters(cls=None, /, **dataclass_options):
    """Make ``cls`` (a :class:`Params` subclass) a frozen dataclass and append an ``Attributes``
    section to its docstring generated from the :func:`param` declarations: name, type, doc,
    unit, bound and default, written once where the field is declared. ``dataclass_options``
    go to :func:`dataclasses.dataclass` (``frozen=True`` always)."""
    def wrap(c):
        if not (isinstance(c, type) and issubclass(c, Params)):
            raise TypeError(f"@parameters needs a subclass of Params (whose instances check the "
                            f"declared bounds), got {c!r}")
        c = dataclasses.dataclass(frozen=True, **dataclass_options)(c)
        if any("bound" in f.metadata for f in dataclasses.fields(c)):
            doc = inspect.cleandoc(c.__doc__ or "")
            c.__doc__ = (doc + "\n\n" if doc else "") + _attributes_section(c) + "\n"
        return c
    return wrap if cls is None else wrap(cls)


class Params:
    """Base of the frozen parameter dataclasses (``FooParams``, ``FooGains``).

    ``p.replace(**changes)`` is :func:`replace`: a validated copy; unknown names raise
    :class:`UnknownParameterError` listing the fields; ``outer__inner=`` reaches into a nested
    parameter set.

    Every subclass's ``__post_init__`` (one is added if it has none) is wrapped in
    :func:`check_declared` (the bounds declared with :func:`param`, checked first) and
    :func:`check_field_types`: before it, ``float`` fields must hold real numbers, nested
    parameter sets their class and ``tuple`` fields a tuple or list, so the class's own checks
    run on such values and give their range messages; after it, every field must hold the kind its annotation says (a finite real number
    for ``float``, True/False for ``bool``, an integer for ``int``, ...), also the fields the
    class does not check itself.
    """

    __slots__ = ()

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        own = cls.__dict__.get("__post_init__")
        if own is not None and getattr(own, "_checks_field_types", False):
            return  # already wrapped (a class re-created by dataclass(slots=True))
        if own is None:
            if getattr(cls, "__post_init__", None) is not None:
                return  # inherited from a Params subclass: that wrapper checks type(self)

            def __post_init__(self):
                check_field_types(self, before=True)
                check_declared(self)
                check_field_types(self)
        else:
            @functools.wraps(own)
            def __post_init__(self, *args):
                check_field_types(self, before=True)
                check_declared(self)
                own(self, *args)
                check_field_types(self)
        __post_init__._checks_field_types = True
        cls.__post_init__ = __post_init__

    def replace(self, **changes):
        """A validated copy with ``changes`` applied (see :func:`drake_actuators.params.replace`)."""
        return replace(self, **changes)
