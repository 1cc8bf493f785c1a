"""Identification: fit a diagram's parameters to measured records, with uncertainty.

Given a builder (``params -> Diagram``), a base parameter set, the parameters to fit as
``.replace`` paths (``spring__stiffness``; bounds default to the parameter's declared bound) and
one or more records, :func:`identify` fits them jointly by bounded least squares (the core
shared with :mod:`analysis.calibrate`, :mod:`analysis.fitting`) and returns an
:class:`IdentificationResult`: estimates, standard errors and 95 % intervals from the Jacobian
and the residual variance, the correlation matrix, the parameter combinations the data cannot
separate, residual RMS per signal, flags for convergence and bounds, the fitted parameter object
(``result.params``, ready for every builder and analysis) and JSON to rerun and compare.

Records (:mod:`analysis.identify.records`):

* :class:`TimeRecord` -- sample times, inputs on exported input ports (zero-order hold or
  linear), measured exported outputs with noise levels or weights and a mask; from arrays, a
  pandas DataFrame or a CSV whose header names ports and units (checked against the port);
* :class:`FrequencyRecord` -- a ``control.FrequencyResponseData`` between two named ports, fitted
  against the linearization or the simulated stepped-sine response;
* :class:`TargetRecord` -- published numbers (:class:`analysis.fitting.Target`), as the report's
  joint readings use them.

Gradients of time records: AutoDiffXd through the simulation where the diagram converts (checked
against central differences of the state derivatives first), forward differences otherwise (the
result says which, per record, and why). Every bad input -- NaN/inf samples not masked,
non-increasing times, mismatched lengths, unknown ports or paths, a unit that is not the port's,
an input shorter than the fit horizon, bounds outside the declared ones, fewer samples than
unknowns -- is refused before any simulation with a message naming the record, signal or
parameter. Plots: :func:`analysis.plots.fit_time_plot`, :func:`analysis.plots.fit_bode_plot`.

A sketch (the README's recipe)::

    from functools import partial
    from analysis.identify import TimeRecord, identify
    rec = TimeRecord("step", t, inputs={"voltage": u}, outputs={"force": f}, noise={"force": 0.2})
    fit = identify(partial(build_esea, controller="open_loop"), base,
                   ["spring__stiffness", "arm__mass"], rec)
    print(fit.summary()); fit.params   # -> the fitted ESEAParams
"""

from analysis.identify.fit import GRADIENTS, IdentificationError, IdentificationResult, identify
from analysis.identify.model import check_autodiff, declared_bounds, parameter_paths
from analysis.identify.records import (FrequencyRecord, RecordError, TargetRecord, TimeRecord,
                                       port_unit)

__all__ = ["identify", "IdentificationResult", "IdentificationError", "RecordError",
           "TimeRecord", "FrequencyRecord", "TargetRecord", "port_unit", "parameter_paths",
           "declared_bounds", "check_autodiff", "GRADIENTS"]
