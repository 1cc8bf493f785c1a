"""The packages' layers: analysis -> diagrams -> simulation -> drake_actuators, never back, no
import cycle; nothing below the diagrams names a paper; only the report imports the report.

The import graph of every module of the three packages is read from their source with ``ast``:
every ``import`` / ``from ... import`` at any depth (module level and inside functions; the ones
under ``if TYPE_CHECKING:`` count for the layers but not for the cycles, since they never run).
``from pkg import name`` is an edge to ``pkg.name`` when that is a module, else to ``pkg``; the
implicit import of a parent package is not an edge. Dynamic imports (``importlib`` with a computed
name) are not seen.

Run as a script (``python -m tests.test_layers``) it prints the cycles and the upward imports.
"""

from __future__ import annotations

import ast
import json
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parent.parent
#: The packages, lowest layer first: a module may import its own package and the ones before it.
LAYERS = ("drake_actuators", "simulation", "diagrams", "analysis")


def _modules() -> dict:
    """Module name -> source path of every module of :data:`LAYERS`."""
    mods = {}
    for top in LAYERS:
        for path in sorted((ROOT / top).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            mods[".".join(parts)] = path
    return mods


def _is_type_checking(test) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(name: str, path: pathlib.Path, mods: dict):
    """(target module, line, type_checking_only) for each import of module ``name``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []

    def visit(node, guarded):
        for child in ast.iter_child_nodes(node):
            g = guarded or (isinstance(child, ast.If) and _is_type_checking(child.test))
            if isinstance(child, ast.Import):
                for a in child.names:
                    target = a.name
                    while target and target not in mods:
                        target = target.rpartition(".")[0]
                    if target:
                        out.append((target, child.lineno, g))
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[:len(base) - child.level + 1]
                    src = ".".join(base + ([child.module] if child.module else []))
                else:
                    src = child.module or ""
                for a in child.names:
                    full = f"{src}.{a.name}"
                    target = full if full in mods else src
                    while target and target not in mods:
                        target = target.rpartition(".")[0]
                    if target:
                        out.append((target, child.lineno, g))
            # the else branch of ``if TYPE_CHECKING`` runs: only the body is guarded
            if isinstance(child, ast.If) and _is_type_checking(child.test):
                for stmt in child.body:
                    visit(ast.Module(body=[stmt], type_ignores=[]), True)
                for stmt in child.orelse:
                    visit(ast.Module(body=[stmt], type_ignores=[]), guarded)
            else:
                visit(child, g)

    visit(tree, False)
    return out


def import_graph() -> tuple[dict, dict]:
    """``(edges, where)``: ``edges[a]`` the set of modules ``a`` imports at run time (any
    depth), ``where[(a, b)]`` = [(line, type_checking_only), ...] of every such import."""
    mods = _modules()
    edges, where = {m: set() for m in mods}, {}
    for m, path in mods.items():
        for target, line, guarded in _imports(m, path, mods):
            if target == m:
                continue
            where.setdefault((m, target), []).append((line, guarded))
            if not guarded:
                edges[m].add(target)
    return edges, where


def cycles(edges: dict) -> list:
    """The strongly connected components with more than one module (Tarjan), sorted."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            strong(v)
    return sorted(out)


def upward_imports(where: dict) -> list:
    """``(importer, imported, line)`` of every import of a higher layer (type-only ones
    included)."""
    rank = {top: i for i, top in enumerate(LAYERS)}
    return sorted((a, b, line) for (a, b), hits in where.items()
                  for line, _ in hits if rank[b.split(".")[0]] > rank[a.split(".")[0]])


def test_no_import_cycle():
    edges, _ = import_graph()
    assert cycles(edges) == []


def test_no_upward_import():
    _, where = import_graph()
    assert upward_imports(where) == []


def test_the_graph_sees_function_level_and_from_imports():
    """The reader finds what it must: a from-import of a submodule, an import in a function."""
    edges, where = import_graph()
    assert "analysis.iso15066" in edges["analysis.arm_collision"]
    fn_level = [(a, b) for (a, b), hits in where.items() if a == "analysis.cli"]
    assert fn_level, "analysis.cli imports its commands' modules inside functions"
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]



# --- issue 26: the papers are cases -------------------------------------------------------

#: A paper's name, as a constant, class or function would carry it.
PAPER_NAME = re.compile(r"leal|penzlin|calanca|prehydra|ur5|arm_safety", re.IGNORECASE)
#: Where the papers' numbers and set-ups live, and the package that claims and compares.
CASES, REPORT = "diagrams.cases", "analysis.reproduce"
#: The one module allowed to import the report: the command line, its entry point (``drake-actuators
#: reproduce / list / index``), which sits above everything and nothing imports.
REPORT_ENTRY_POINTS = ("analysis.cli",)


def _identifiers(path: pathlib.Path):
    """(name, line) of every identifier a module defines or uses -- names, attributes, defs,
    classes, arguments, import aliases and the strings of ``__all__`` -- but no docstring,
    comment or other string (a citation of the equations' source is allowed)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            yield node.id, node.lineno
        elif isinstance(node, ast.Attribute):
            yield node.attr, node.lineno
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            yield node.name, node.lineno
        elif isinstance(node, ast.arg):
            yield node.arg, node.lineno
        elif isinstance(node, ast.alias):
            yield (node.asname or node.name), node.lineno
        elif isinstance(node, ast.keyword) and node.arg:
            yield node.arg, node.lineno
        elif (isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__"
                                                    for t in node.targets)
              and isinstance(node.value, (ast.List, ast.Tuple))):
            for e in node.value.elts:
                if isinstance(e, ast.Constant) and isinstance(e.value, str):
                    yield e.value, node.lineno


def paper_names_below_diagrams() -> list:
    """``(module, line, name)`` of every identifier named after a paper in the layers below
    the diagrams (components and run machinery)."""
    mods = _modules()
    return sorted((m, line, name) for m, path in mods.items()
                  if m.split(".")[0] in LAYERS[:LAYERS.index("diagrams")]
                  for name, line in _identifiers(path) if PAPER_NAME.search(name))


def _notebook_imports():
    """(notebook, imported module) of every import in the notebooks' code cells."""
    out = []
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        cells = json.loads(nb.read_text(encoding="utf-8"))["cells"]
        for cell in cells:
            if cell.get("cell_type") != "code":
                continue
            src = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
            src = "\n".join(l for l in src.splitlines() if not l.lstrip().startswith(("%", "!")))
            for node in ast.walk(ast.parse(src)):
                if isinstance(node, ast.Import):
                    out += [(nb.name, a.name) for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.module:
                    out += [(nb.name, f"{node.module}.{a.name}") for a in node.names]
    return out


def imports_of_the_report() -> list:
    """``(importer, line)`` of every import of :data:`REPORT` from outside it: modules of the
    packages, notebooks and benchmark scripts."""
    _, where = import_graph()
    found = [(a, line) for (a, b), hits in where.items() for line, _ in hits
             if (b == REPORT or b.startswith(REPORT + ".")) and not
             (a == REPORT or a.startswith(REPORT + ".") or a in REPORT_ENTRY_POINTS)]
    found += [(nb, 0) for nb, mod in _notebook_imports()
              if mod == REPORT or mod.startswith(REPORT + ".")]
    for script in sorted((ROOT / "benchmarks").glob("*.py")):
        tree = ast.parse(script.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            found += [(f"benchmarks/{script.name}", node.lineno) for n in names
                      if n == REPORT or n.startswith(REPORT + ".")]
    return sorted(found)


def test_nothing_below_the_diagrams_names_a_paper():
    assert paper_names_below_diagrams() == []


def test_only_the_report_imports_the_report():
    assert imports_of_the_report() == []
    edges, _ = import_graph()
    assert not any(e in REPORT_ENTRY_POINTS for targets in edges.values() for e in targets), \
        "an entry point of the report is imported by a module"


def test_the_name_rule_sees_what_it_must():
    """The reader finds a paper's name in a constant, a default and __all__, and not in a
    docstring."""
    import tempfile
    src = ('"""Leal Junior et al., eq. (3)."""\n__all__ = ["PENZLIN_PE"]\n'
           'PENZLIN_PE = 1.0\ndef f(x=UR5_JOINT):\n    "Calanca."\n    return x\n')
    with tempfile.TemporaryDirectory() as d:
        p = pathlib.Path(d) / "m.py"
        p.write_text(src)
        names = {n for n, _ in _identifiers(p) if PAPER_NAME.search(n)}
    assert names == {"PENZLIN_PE", "UR5_JOINT"}

if __name__ == "__main__":
    e, w = import_graph()
    found = cycles(e)
    print(f"{len(e)} modules, {sum(map(len, e.values()))} run-time import edges")
    print(f"cycles: {len(found)}")
    for c in found:
        inner = sorted((a, b, [line for line, g in w[(a, b)] if not g]) for a in c
                       for b in e[a] if b in c)
        print("  " + " <-> ".join(c))
        for a, b, lines in inner:
            print(f"      {a} -> {b} (line {', '.join(map(str, lines))})")
    up = upward_imports(w)
    print(f"upward imports: {len(up)}")
    for a, b, line in up:
        print(f"  {a}:{line} -> {b}")
    named = paper_names_below_diagrams()
    print(f"paper names below the diagrams: {len(named)}")
    for m, line, name in named:
        print(f"  {m}:{line} {name}")
    rep = imports_of_the_report()
    print(f"imports of {REPORT} from outside it: {len(rep)}")
    for a, line in rep:
        print(f"  {a}:{line}")
