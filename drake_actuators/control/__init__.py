"""Controllers: PID (continuous and sampled Drake forms), its tunings, and the python-control <->
Drake ``LinearSystem`` converter.

* :mod:`~drake_actuators.control.linear` -- :func:`to_linear_system`, :func:`from_linear_system`
* :mod:`~drake_actuators.control.pid` -- :class:`PidGains`, :func:`pid_transfer_function`,
  :func:`add_pid`, :func:`make_pid_diagram`, :func:`add_error_pid`, :func:`make_drake_pid`
* :mod:`~drake_actuators.control.tuning` -- :func:`dominant_poles`,
  :func:`tune_pid_pole_placement_phase_margin` (Leal Junior et al., "Series Elastic Actuator:
  Design, Analysis and Comparison", 2016, DOI 10.5772/63573, eqs. (7)-(16))
"""

from drake_actuators.control.linear import from_linear_system, to_linear_system
from drake_actuators.control.pid import (DEFAULT_DERIVATIVE_FILTER_FREQUENCY, PidGains, add_error_pid,
                                         add_pid, make_drake_pid, make_pid_diagram,
                                         pid_discrete_transfer_function, pid_transfer_function)
from drake_actuators.control.tuning import (TuningCandidate, TuningResult,
                                            damping_ratio_from_overshoot, dominant_poles,
                                            pole_placement_curves,
                                            tune_pid_pole_placement_phase_margin)

__all__ = ["to_linear_system", "from_linear_system", "PidGains", "DEFAULT_DERIVATIVE_FILTER_FREQUENCY",
           "pid_transfer_function", "pid_discrete_transfer_function", "add_pid", "add_error_pid",
           "make_pid_diagram", "make_drake_pid", "dominant_poles", "damping_ratio_from_overshoot",
           "pole_placement_curves", "TuningCandidate", "TuningResult",
           "tune_pid_pole_placement_phase_margin"]
