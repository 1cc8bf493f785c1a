"""A Drake assertion reaches Python as ``SystemExit`` (not an ``Exception``): the runners, the
sweep's worker and the report's row evaluation turn it into the project's error."""

import numpy as np
import pytest
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from analysis.reproduce import registry
from simulation.simulator import SimulationError, simulate
from analysis.sweep import _run_point
from simulation.stats import SimulationError as LowerSimulationError


class _AssertsAtHalfSecond(LeafSystem):
    """x' = 1; its derivative raises what pydrake raises for a failed DRAKE_DEMAND."""

    def __init__(self):
        super().__init__()
        self.DeclareContinuousState(BasicVector([0.0]))
        self.DeclareVectorOutputPort("x", 1, lambda c, o: o.SetFromVector(
            c.get_continuous_state_vector().CopyToVector()))

    def DoCalcTimeDerivatives(self, context, derivatives):
        if context.get_time() > 0.5:
            raise SystemExit("Failure at systems/framework/foo.cc:1 in Bar(): condition 'x' "
                             "failed.")
        derivatives.get_mutable_vector().SetAtIndex(0, 1.0)


def _diagram():
    b = DiagramBuilder()
    s = b.AddNamedSystem("asserts", _AssertsAtHalfSecond())
    b.ExportOutput(s.get_output_port(0), "x")
    d = b.Build()
    d.set_name("asserting")
    return d


def test_simulate_turns_a_drake_abort_into_simulation_error():
    assert SimulationError is LowerSimulationError
    with pytest.raises(SimulationError, match=r"simulate\('asserting'\): Drake aborted at t = "
                                              r"0\.5.*condition 'x' failed") as e:
        simulate(_diagram(), 1.0, log=["x"], max_step=0.01)
    assert 0.5 <= e.value.time <= 0.51


@pytest.mark.parametrize("bad", [-np.inf, np.nan, True, "0"])
def test_simulate_checks_its_time_arguments_first(bad):
    with pytest.raises(ValueError, match="t_start"):
        simulate(_diagram(), 1.0, t_start=bad)


def test_sweep_worker_and_report_row_record_a_system_exit():
    def fn(point):
        raise SystemExit("Failure at x.cc:1")
    rec = _run_point(fn, {"a": 1})
    assert rec["result"] is None and rec["error"]["type"] == "SystemExit"
    assert rec["error"]["message"] == "Failure at x.cc:1"
    claim = registry.Claim(id="t_abort", paper="leal_junior_2016", where="-", quantity="q",
                           published=1.0, unit="-", compute=lambda ws: fn(None))
    row = registry.evaluate(claim, None)
    assert row.verdict == "not reproduced" and row.error.startswith("SystemExit")
