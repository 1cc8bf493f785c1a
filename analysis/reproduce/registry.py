"""The registry of the papers' quantitative claims and the verdict rules.

A :class:`Claim` names the paper, where the claim is made (table, figure, section), the quantity,
the published value with its unit, a tolerance stated per row, and how we compute it (a function
of a shared, cached :class:`Workspace`). A claim is checked as

* ``approx``: ``|ours - published| <= tolerance * |published|`` (relative tolerance), or
* ``greater`` / ``less``: the paper states a bound ("above 200 Hz").

Verdicts (DESIGN.md): ``reproduced`` inside the tolerance; ``differs - explained`` outside it
when the computation identifies the cause with numbers (which parameter or which inconsistency
in the paper, and by how much: ``Outcome.explained``); ``not reproduced`` otherwise, with
whatever we found as a note.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

__all__ = ["Claim", "Outcome", "Row", "REGISTRY", "register", "claims_for", "claim", "published",
           "evaluate",
           "VERDICTS", "PAPERS", "PAPER_MODULES", "paper_modules", "claim_index",
           "render_claims_index", "run_times_from_report"]

VERDICTS = ("reproduced", "differs - explained", "not reproduced")

#: Paper keys -> full citation (cite by title/DOI, never by file name).
PAPERS = {
    "leal_junior_2016": ('Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design, '
                         'Analysis and Comparison", Recent Advances in Robotic Systems (2016), '
                         'DOI 10.5772/63573'),
    "calanca_sel": ('Calanca, Dimo, Vicario, Fiorini, Serpelloni, Legnani, "Introducing Series '
                    'Elastic Links for Affordable Torque-Controlled Robots", IEEE Robotics and '
                    'Automation Letters'),
    "prehydra": ('"Design, Control and Evaluation of the Electro-Hydrostatic Actuator, PREHydrA, '
                 'for Gait Restoration Exoskeleton Technology"'),
    "penzlin_2019": ('Penzlin, Fincan, Li, Ji, Leonhardt, Ngo, "Design and Analysis of a Clutched '
                     'Parallel Elastic Actuator"'),
    "arm_safety": ('"Actuators for Improving Robotic Arm Safety While Maintaining Performance: '
                   'A Comparison Study"'),
}

#: Paper key -> module of :mod:`analysis.reproduce` that registers its claims (imported lazily,
#: in this order). A paper whose module is not written yet has no entry here.
PAPER_MODULES = {
    "leal_junior_2016": "leal_junior_2016",
    "calanca_sel": "calanca_sel",
    "penzlin_2019": "penzlin_2019",
    "arm_safety": "arm_safety",
    "prehydra": "prehydra",
}


def paper_modules(paper: str = "all") -> list:
    """The imported claim modules of ``paper`` (a key of :data:`PAPERS`) or of all papers."""
    import importlib
    if paper != "all" and paper not in PAPERS:
        raise ValueError(f"unknown paper {paper!r}: choose 'all' or one of {sorted(PAPERS)}")
    return [importlib.import_module(f"analysis.reproduce.{m}")
            for k, m in PAPER_MODULES.items() if paper in ("all", k)]


@dataclass
class Outcome:
    """What a claim's computation returns.

    ``value`` is our number (float) in the claim's unit; ``explanation`` a quantified account
    of a difference; ``explained`` says whether that account identifies the cause (a parameter
    or an inconsistency in the paper, with numbers) -- if not, a value outside the tolerance is
    ``not reproduced`` and the explanation is kept as a note; ``details`` free
    numbers shown in the JSON; ``figures`` file names written into the report folder.
    """

    value: float
    explanation: str = ""
    explained: bool = False
    details: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)


@dataclass(frozen=True)
class Claim:
    id: str
    paper: str
    where: str
    quantity: str
    published: float
    unit: str
    compute: Callable
    tolerance: float = 0.10
    check: str = "approx"
    how: str = ""

    def __post_init__(self):
        if self.paper not in PAPERS:
            raise ValueError(f"Claim {self.id}: paper {self.paper!r} is not one of {sorted(PAPERS)}")
        if self.check not in ("approx", "greater", "less"):
            raise ValueError(f"Claim {self.id}: check {self.check!r} must be approx, greater or less")
        if not (self.tolerance >= 0 and math.isfinite(self.tolerance)):
            raise ValueError(f"Claim {self.id}: tolerance {self.tolerance!r} must be >= 0")

    def within(self, value: float) -> bool:
        if value is None or not math.isfinite(value):
            return False
        if self.check == "greater":
            return value > self.published
        if self.check == "less":
            return value < self.published
        return abs(value - self.published) <= self.tolerance * abs(self.published)

    def published_text(self) -> str:
        sym = {"approx": "", "greater": "> ", "less": "< "}[self.check]
        return f"{sym}{self.published:g}"

    def tolerance_text(self) -> str:
        return f"+-{100 * self.tolerance:.0f} %" if self.check == "approx" else "bound"


@dataclass
class Row:
    claim: Claim
    outcome: Outcome | None
    verdict: str
    error: str = ""

    @property
    def ratio(self) -> float:
        if self.outcome is None or not self.claim.published:
            return float("nan")
        return self.outcome.value / self.claim.published

    def to_dict(self) -> dict:
        c = self.claim
        return dict(id=c.id, paper=c.paper, citation=PAPERS[c.paper], where=c.where,
                    quantity=c.quantity, published=c.published, check=c.check,
                    unit=c.unit, tolerance=c.tolerance, how=c.how,
                    ours=None if self.outcome is None else self.outcome.value,
                    ratio=self.ratio, verdict=self.verdict,
                    explanation="" if self.outcome is None else self.outcome.explanation,
                    details={} if self.outcome is None else self.outcome.details,
                    figures=[] if self.outcome is None else self.outcome.figures,
                    error=self.error)


REGISTRY: list[Claim] = []


def register(claim: Claim) -> Claim:
    if any(c.id == claim.id for c in REGISTRY):
        raise ValueError(f"claim id {claim.id!r} registered twice")
    REGISTRY.append(claim)
    return claim


def claims_for(paper: str = "all") -> list[Claim]:
    paper_modules("all")  # importing a module registers its claims
    if paper != "all" and paper not in PAPERS:
        raise ValueError(f"unknown paper {paper!r}: choose 'all' or one of {sorted(PAPERS)}")
    return [c for c in REGISTRY if paper == "all" or c.paper == paper]


def claim(claim_id: str) -> Claim:
    """The registered claim ``claim_id``: the one source of its published value, tolerance and
    check for the rows, the explanations, the figure markers and the notebooks. Looks in the
    claims registered so far (a paper module may ask for its own claims while it registers
    them), then imports every paper module."""
    for c in REGISTRY:
        if c.id == claim_id:
            return c
    for c in claims_for("all"):
        if c.id == claim_id:
            return c
    raise KeyError(f"no claim {claim_id!r} is registered")


_REQUIRED = object()


def published(claim_id: str, default=_REQUIRED) -> float:
    """The published value of the claim ``claim_id`` (:func:`claim`), e.g. a figure's marker
    ``dict(label=f"paper: {published('x'):g} Hz", f_hz=published('x'))``; ``default`` (if
    given) where no such claim is registered (a panel for which the paper states none)."""
    try:
        return claim(claim_id).published
    except KeyError:
        if default is _REQUIRED:
            raise
        return default


def evaluate(claim: Claim, ws) -> Row:
    """Run one claim; exceptions become a ``not reproduced`` row carrying the error."""
    try:
        out = claim.compute(ws)
    except (Exception, SystemExit) as exc:  # reported, not hidden (SystemExit: a Drake assert)
        return Row(claim, None, "not reproduced", error=f"{type(exc).__name__}: {exc}")
    if claim.within(out.value):
        verdict = "reproduced"
    elif out.explained and out.explanation:
        verdict = "differs - explained"
    else:
        verdict = "not reproduced"
    return Row(claim, out, verdict)


# --- the static claim index (analysis/reproduce/claims_index.py) -----------------------------
# ``drake-actuators list`` reads the claims from a generated module instead of importing the paper
# modules (which import pydrake, python-control and scipy). ``drake-actuators index --write``
# regenerates it from this registry; tests/analysis/test_cli.py checks that it equals
# :func:`claim_index`, so it cannot go stale silently.

def claim_index() -> dict:
    """Paper key -> the claims as ``drake-actuators list`` shows them (imports the paper modules)."""
    claims_for("all")
    return {key: [dict(id=c.id, where=c.where, quantity=c.quantity,
                       published=c.published_text(), unit=c.unit)
                  for c in REGISTRY if c.paper == key]
            for key in PAPERS}


def run_times_from_report(path: str) -> tuple:
    """``(seconds per paper, source text)`` from a ``report.json`` written by
    :func:`analysis.reproduce.report.run` (its ``elapsed_by_paper_s``; ``"benchmark"`` is the
    benchmark section of ``reproduce all``)."""
    import datetime
    import json
    import os
    with open(path) as f:
        data = json.load(f)
    if "elapsed_by_paper_s" not in data:
        raise ValueError(f"{path} has no elapsed_by_paper_s (written before per-paper timing)")
    times = data["elapsed_by_paper_s"]
    if data.get("interrupted"):  # keep the parts that finished before Ctrl-C
        if "elapsed_complete" not in data:
            raise ValueError(f"{path} is from an interrupted run")
        times = {k: v for k, v in times.items() if k in data["elapsed_complete"]}
    day = datetime.datetime.fromtimestamp(os.path.getmtime(path), datetime.timezone.utc).date()
    source = (f"report.json of {day.isoformat()}: drake-actuators reproduce "
              f"({'full' if data.get('full_resolution') else 'default'} resolution, "
              f"{'with' if data.get('figures', True) else 'without'} figures), "
              + ("interrupted after " if data.get("interrupted") else "total ")
              + f"{data['elapsed_s']:.0f} s, on a {os.cpu_count()}-core machine")
    return {k: round(float(v), 1) for k, v in times.items()}, source


_INDEX_HEADER = '''"""Static index of the registered claims, for ``drake-actuators list`` (no paper module imported).

GENERATED by ``drake-actuators index --write`` from :mod:`analysis.reproduce.registry`; do not edit.
tests/analysis/test_cli.py checks that it equals the registry. ``run_time_s`` is the last measured
wall time of the paper's claims plus its figures and tables (see RUN_TIMES_SOURCE).
"""
'''


def render_claims_index(index: dict, run_times: dict, source: str) -> str:
    """The text of ``claims_index.py`` for ``index`` (:func:`claim_index`), the measured
    ``run_times`` (paper key, or ``"benchmark"``, -> seconds) and their ``source``; one claim a
    line."""
    other = {k: v for k, v in run_times.items() if k not in index}
    lines = [_INDEX_HEADER, f"RUN_TIMES_SOURCE = {source!r}", "",
             "#: Other measured parts of ``reproduce all`` (seconds).",
             f"OTHER_RUN_TIMES_S = {other!r}", "", "INDEX = {"]
    for key, claims in index.items():
        lines += [f"    {key!r}: {{", f"        'run_time_s': {run_times.get(key)!r},",
                  "        'claims': ["]
        lines += [f"            {c!r}," for c in claims]
        lines += ["        ],", "    },"]
    lines.append("}")
    return "\n".join(lines) + "\n"


def assumptions_section(*modules, title: str = "Assumed values") -> str:
    """A report section reprinting the ``ASSUMPTIONS`` of the diagram ``modules`` (each a dict
    name -> {value, [unit], [table], reason}): the values a paper leaves out or states
    ambiguously, what the model uses and why (the README's promise that every paper's section
    reprints them)."""
    lines = [f"### {title}", ""]
    for mod in modules:
        lines.append(f"From `{mod.__name__}.ASSUMPTIONS`:")
        lines.append("")
        for name, a in mod.ASSUMPTIONS.items():
            v = a.get("value") if isinstance(a, dict) else a
            unit = a.get("unit", "") if isinstance(a, dict) else ""
            table = a.get("table") if isinstance(a, dict) else None
            reason = a.get("reason", "") if isinstance(a, dict) else ""
            val = f"{v:.4g}" if isinstance(v, float) else str(v)
            lines.append(f"- `{name}` = {val}{' ' + unit if unit else ''}"
                         + (f" (paper's table: {table})" if table else "")
                         + (f": {reason}" if reason else ""))
        lines.append("")
    return "\n".join(lines).rstrip()
