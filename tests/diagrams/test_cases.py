"""The papers are cases (issue 26): every paper number has one home, its case module.

* every module-level parameter set (a :class:`~drake_actuators.params.Params` instance: a preset)
  of the library is defined in a case module of :mod:`diagrams.cases` -- a module elsewhere may
  import one, never define one (the two floors of one printed number, e.g. Table 3's leakage of
  Leal Junior et al. read 2e-9 by a component preset and 2e-12 by the report's diagram, cannot
  come back);
* a printed value a case reads two ways has one adopted reading with the alternatives beside it
  as data (an entry with ``alternatives``): the adopted value is not among them, and each
  alternative is a plain value, never a second parameter set;
* the cases list their constants, and no two module-level constants of one case hold the same
  preset (one name per preset).
"""

from __future__ import annotations

import importlib
import pkgutil

import pytest

import analysis
import diagrams
import drake_actuators
import simulation
from drake_actuators.params import Params

#: Modules outside the cases allowed to define parameter sets, with the reason.
ALLOWED = {
    "analysis.identify.examples": ("the identification worked examples: generic set-ups of the "
                                   "notebook, tests and benchmark, built from a case's preset "
                                   "with their own values, not a paper's reading"),
}


def _modules():
    out = {}
    for pkg in (drake_actuators, simulation, diagrams, analysis):
        out[pkg.__name__] = pkg
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            out[info.name] = importlib.import_module(info.name)
    return out


MODULES = _modules()
CASES = {n: m for n, m in MODULES.items() if n.startswith("diagrams.cases.")}


def test_there_is_a_case_per_paper():
    from analysis.reproduce.registry import PAPERS
    assert sorted(n.rsplit(".", 1)[1] for n in CASES) == sorted(PAPERS)


def presets_outside_the_cases() -> list:
    """``(module, name, class)`` of every module-level Params instance defined outside the
    cases (an object that is not one of a case's module-level values)."""
    of_cases = {id(v) for m in CASES.values() for v in vars(m).values()}
    return sorted((n, k, type(v).__name__) for n, m in MODULES.items()
                  if n not in CASES and n != "diagrams.cases" and n not in ALLOWED
                  for k, v in vars(m).items()
                  if isinstance(v, Params) and id(v) not in of_cases)


def test_every_preset_is_defined_in_a_case():
    assert presets_outside_the_cases() == []


def _readings(obj, path=()):
    """(path, adopted, alternatives) of every entry with ``alternatives`` in ``obj``."""
    if isinstance(obj, dict):
        if "alternatives" in obj:
            adopted = obj.get("value", obj.get("adopted"))
            yield path, adopted, obj["alternatives"]
        for k, v in obj.items():
            if k != "alternatives":
                yield from _readings(v, path + (k,))


def _plain(v):
    return v.get("value") if isinstance(v, dict) else v


@pytest.mark.parametrize("case", sorted(CASES))
def test_one_adopted_reading_and_the_alternatives_as_data(case):
    m = CASES[case]
    found = [(name,) + r for name, v in vars(m).items() if name.isupper()
             for r in _readings(v)]
    for name, path, adopted, alternatives in found:
        where = f"{case}.{name}{''.join(f'[{p!r}]' for p in path)}"
        assert adopted is not None, f"{where}: no adopted reading ('value' or 'adopted')"
        assert isinstance(alternatives, dict) and alternatives, f"{where}: alternatives empty"
        for alt_name, alt in alternatives.items():
            value = _plain(alt)
            assert not isinstance(value, Params), (
                f"{where}: alternative {alt_name!r} is a parameter set, not data")
            assert value != adopted, f"{where}: alternative {alt_name!r} equals the adopted value"


def test_the_leakage_has_one_reading():
    """The issue's example: Table 3's leakage coefficient, one adopted value (the report's)
    used by the case's cylinder, the per-kPa reading beside it as data."""
    from diagrams.cases import leal_junior_2016 as leal
    a = leal.HSEA_ASSUMPTIONS["leakage_coefficient_m3_per_s_pa"]
    assert a["value"] == pytest.approx(2e-12)
    assert a["alternatives"]["per_kpa"]["value"] == pytest.approx(2e-9)
    leaks = {id(v): v for m in MODULES.values() for v in vars(m).values()
             if type(v).__name__ == "HydraulicCylinderParams"}
    assert leaks, "the case defines the HSEA cylinder"
    for v in leaks.values():
        assert v.leakage_coefficient == pytest.approx(a["value"]), v


@pytest.mark.parametrize("case", sorted(CASES))
def test_one_name_per_preset(case):
    m = CASES[case]
    names = {}
    for k, v in vars(m).items():
        if isinstance(v, Params) and not k.startswith("_"):
            names.setdefault(id(v), []).append(k)
    assert [n for n in names.values() if len(n) > 1] == []
