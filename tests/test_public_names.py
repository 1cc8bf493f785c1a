"""Every name a module lists in ``__all__`` exists (``from module import *`` works)."""

import importlib
import pkgutil

import pytest

import analysis
import diagrams
import drake_actuators


def _modules():
    for pkg in (drake_actuators, diagrams, analysis):
        yield pkg.__name__
        for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            yield m.name


@pytest.mark.parametrize("name", sorted(_modules()))
def test_all_names_exist(name):
    mod = importlib.import_module(name)
    missing = [n for n in getattr(mod, "__all__", ()) if not hasattr(mod, n)]
    assert not missing, f"{name}.__all__ lists names it does not define: {missing}"
