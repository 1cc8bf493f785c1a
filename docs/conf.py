"""Sphinx configuration of the drake-actuators documentation (built by ``bash scripts/docs.sh``).

The API reference is generated from the docstrings of the three packages (a page per module);
the markdown pages are read with myst-parser and the notebooks with myst-nb, which never executes
them here (``nb_execution_mode = "off"``): each page shows the copy of its notebook that the last
test command executed (``bash scripts/test.sh`` runs nbmake ``--overwrite`` on copies of the
notebooks and keeps them in ``docs/_build/executed/``), or the notebook without outputs if there
is no such copy, it has other code (the notebook changed since) or it was not run. This file
writes ``docs/api/`` and ``docs/notebooks/`` on every build (generated, not version-controlled).
"""

from __future__ import annotations

import importlib
import inspect
import json
import os
import pkgutil
import shutil
import sys
from pathlib import Path

from sphinx.util import logging

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))  # the packages of a source checkout (an editable install has them)
os.environ.setdefault("MPLBACKEND", "Agg")

project = "drake-actuators"
author = "drake-actuators contributors"
copyright = "drake-actuators contributors, BSD-3-Clause"
release = version = "0.1.0"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "myst_nb",  # also loads myst_parser for the .md pages
]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
# .nbrun.*: the notebook copies a running test command executes (scripts/test.sh)
exclude_patterns = ["_build", ".nbrun.*", ".ipynb_checkpoints",
                    "**/.ipynb_checkpoints"]

# API reference: docs/api/, one page per public module of the packages, written below on every
# build from the packages themselves (pkgutil; private modules, ``_name``, are left out), each an
# automodule of its members (its __all__ where it has one); a package's page has its docstring
# and its modules (the names a package re-exports are documented on the page of the module that
# defines them: documenting them twice is a duplicate-object warning)
PACKAGES = ("drake_actuators", "simulation", "diagrams", "analysis")
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_class_signature = "separated"
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
napoleon_use_ivar = True  # "Attributes" as fields: a property of the same name is no duplicate
nitpicky = False
# objects (classes, functions) are not entries of the table of contents: with them, the navigation
# tree that the theme draws on every page holds every function of the packages (2/3 of the build)
toc_object_entries = False

# markdown
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# notebooks: rendered, never executed by the docs build
nb_execution_mode = "off"
nb_output_stderr = "remove"  # progress bars (tqdm) and warnings printed by the runs

# sphinx-rtd-theme draws the navigation of the current page's branch only: a quarter less build
# time than furo, whose navigation on every page is the whole tree of the ~100 pages
html_theme = "sphinx_rtd_theme"
html_title = "drake-actuators"
html_theme_options = {"collapse_navigation": True, "navigation_depth": 3}

_log = logging.getLogger(__name__)


def _code(nb: dict) -> list[str]:
    """The sources of the code cells."""
    return ["".join(c.get("source", "")) for c in nb.get("cells", [])
            if c.get("cell_type") == "code"]


def _executed(nb: dict) -> bool:
    """Every code cell was run (a copy left by a test run that deselected it was not)."""
    return all(c.get("execution_count") is not None for c in nb.get("cells", [])
               if c.get("cell_type") == "code" and "".join(c.get("source", "")).strip())


def _has_error(nb: dict) -> bool:
    return any(o.get("output_type") == "error" for c in nb.get("cells", [])
               for o in c.get("outputs", ()))


def _write(path: Path, text: str) -> None:
    """Write ``path`` only if its text changes (an unchanged page is not read again)."""
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def _prune(folder: Path, keep: set[str]) -> None:
    for old in folder.iterdir():
        if old.name not in keep:
            shutil.rmtree(old) if old.is_dir() else old.unlink()


def _summary(module) -> str:
    """First line of a module's docstring (and the next ones while an inline literal is open)."""
    text = ""
    for line in (module.__doc__ or "").strip().splitlines():
        text = f"{text} {line.strip()}".strip()
        if not line.strip() or text.count("``") % 2 == 0:
            break
    return text


def _reexported(module) -> list[str]:
    """Names of ``__all__`` that are classes or functions of another module of the packages:
    documented on that module's page (twice would be a duplicate and an ambiguous reference)."""
    names = []
    for name in getattr(module, "__all__", ()):
        obj = getattr(module, name, None)
        home = getattr(obj, "__module__", None) or ""
        if (inspect.isclass(obj) or inspect.isfunction(obj)) and home != module.__name__ \
                and home.split(".")[0] in PACKAGES:
            names.append(name)
    return names


def _write_api_pages() -> None:
    """docs/api/<module>.rst for every public module of PACKAGES, and docs/api/index.rst."""
    out = DOCS / "api"
    out.mkdir(exist_ok=True)
    pages = {}
    for top in PACKAGES:
        walk = pkgutil.walk_packages(importlib.import_module(top).__path__, top + ".")
        names = [top] + [m.name for m in walk
                         if not any(part.startswith("_") for part in m.name.split("."))]
        for name in names:
            module = importlib.import_module(name)  # the module (``analysis.sweep`` etc. are
            children = [n for n in names            # also functions of the package)
                        if n.rpartition(".")[0] == name]
            title = f"``{name}``"
            text = [title, "=" * len(title), "", f".. automodule:: {name}"]
            elsewhere = _reexported(module)
            if hasattr(module, "__path__"):
                text += ["   :no-members:", "", ".. rubric:: Modules", ""]
                text += [f"- :mod:`{c}` -- {_summary(importlib.import_module(c))}"
                         for c in children]
                text += ["", ".. toctree::", "   :hidden:", ""] + [f"   {c}" for c in children]
            elif elsewhere:
                text += [f"   :exclude-members: {', '.join(elsewhere)}", "",
                         "Also exported here, documented where they are defined: "
                         + ", ".join(f":obj:`{n} <{getattr(module, n).__module__}.{n}>`"
                                     for n in elsewhere) + "."]
            pages[f"{name}.rst"] = "\n".join(text) + "\n"
    index = ["API reference", "=============", "",
             "Generated from the docstrings (numpy style) of the packages: a page per public "
             "module, each package's page listing its modules.", ""]
    index += [f"- :mod:`{top}` -- {_summary(importlib.import_module(top))}" for top in PACKAGES]
    index += ["", ".. toctree::", "   :hidden:", ""] + [f"   {top}" for top in PACKAGES]
    pages["index.rst"] = "\n".join(index) + "\n"
    for name, text in pages.items():
        _write(out / name, text)
    _prune(out, set(pages))


def _fill_notebooks() -> None:
    """docs/notebooks/: each notebook of notebooks/, as executed by the test command if that copy
    has the same code and no error, else as it is (without outputs)."""
    out = DOCS / "notebooks"
    out.mkdir(exist_ok=True)
    executed_dir = DOCS / "_build" / "executed"
    used, plain = [], []
    for src in sorted((ROOT / "notebooks").glob("*.ipynb")):
        nb = json.loads(src.read_text(encoding="utf-8"))
        copy = executed_dir / src.name
        pick = src
        if copy.exists():
            ran = json.loads(copy.read_text(encoding="utf-8"))
            if _has_error(ran):
                _log.warning(f"{copy} ended in an error (see the test command's output): showing "
                             f"{src.name} without outputs")
            elif _code(ran) == _code(nb) and _executed(ran):
                pick = copy
        (used if pick is copy else plain).append(src.name)
        # the notebooks have no cell ids (format 4.4): the copy gets ids (format 4.5), or
        # nbformat warns (MissingIDFieldWarning) on every read
        nb = json.loads(pick.read_text(encoding="utf-8"))
        for i, cell in enumerate(nb.get("cells", [])):
            cell.setdefault("id", f"cell-{i}")
        if nb.get("nbformat") == 4:
            nb["nbformat_minor"] = max(nb.get("nbformat_minor", 0), 5)
        _write(out / src.name, json.dumps(nb, indent=1) + "\n")
    _prune(out, {src.name for src in (ROOT / "notebooks").glob("*.ipynb")})
    print(f"docs: notebooks: {len(used)} as executed by the test command, {len(plain)} without "
          f"outputs ({', '.join(plain) or 'none'})")


_write_api_pages()
_fill_notebooks()
