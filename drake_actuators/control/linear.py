"""The one converter between python-control linear models and Drake ``LinearSystem``.

A transfer function given in a paper (a controller, a filter, a reduced plant) enters a Drake
diagram through :func:`to_linear_system`; a Drake linearization goes back to python-control
through :func:`from_linear_system`, so users keep every python-control tool (bode, margins,
``step_info``, feedback).

Conversion chain::

    control.TransferFunction --control.ss--> control.StateSpace (A, B, C, D)
        --[control.c2d(sys, dt, method) if a period is asked for]--> LinearSystem(A, B, C, D, dt)

A continuous ``LinearSystem`` realises ``xdot = A x + B u, y = C x + D u``; a discrete one
(``time_period = dt > 0``) realises ``x[n+1] = A x[n] + B u[n], y[n] = C x[n] + D u[n]`` with its
periodic update at ``t = n dt``, ``n = 0, 1, ...``. Drake timing: the update of ``t = n dt`` is
applied at the start of ``[n dt, (n+1) dt)``, so the context holds ``x[n+1]`` there and the output
port gives ``C x[n+1] + D u(t)`` (``D u`` evaluated continuously). A ``ZeroOrderHold(dt)`` after
it samples the pre-update values and holds ``y[n] = C x[n] + D u(n dt)`` on that interval, the
usual sampled-data convention (used by :mod:`drake_actuators.control.pid`).

Ports of the returned ``LinearSystem``: input ``u`` (size = number of inputs of ``sys``),
output ``y`` (size = number of outputs of ``sys``).
"""

from __future__ import annotations

import numpy as np
import control
from pydrake.systems.primitives import LinearSystem

__all__ = ["to_linear_system", "from_linear_system"]


def _check_proper(tf: control.TransferFunction):
    """Raise ValueError for an improper transfer function (any entry with deg num > deg den)."""
    for i in range(tf.noutputs):
        for j in range(tf.ninputs):
            num = np.trim_zeros(np.atleast_1d(np.asarray(tf.num[i][j], float)), "f")
            den = np.trim_zeros(np.atleast_1d(np.asarray(tf.den[i][j], float)), "f")
            if num.size == 0:  # zero entry
                continue
            dn, dd = num.size - 1, den.size - 1
            if dn > dd:
                where = f" (output {i}, input {j})" if (tf.noutputs, tf.ninputs) != (1, 1) else ""
                raise ValueError(
                    f"to_linear_system: the transfer function{where} is improper: numerator degree "
                    f"{dn} > denominator degree {dd}; a state-space (Drake LinearSystem) realisation "
                    f"needs deg(num) <= deg(den). Add a filter pole (e.g. a derivative filter "
                    f"kd s / (s / w_d + 1) instead of kd s).")


def to_linear_system(sys, dt=None, method: str = "tustin") -> LinearSystem:
    """Convert a python-control ``TransferFunction`` or ``StateSpace`` to a Drake ``LinearSystem``.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        SISO or MIMO, proper (deg num <= deg den for every entry), continuous or discrete.
    dt : float or None
        Sample period [s]. ``None``: keep the time base of ``sys`` (a continuous ``sys`` gives a
        continuous ``LinearSystem``; a discrete ``sys`` uses ``sys.dt``). A positive value with a
        continuous ``sys``: discretize with ``control.c2d(sys, dt, method)``. A positive value with a
        discrete ``sys`` must equal ``sys.dt`` (no resampling is done).
    method : str
        ``control.c2d`` method used when discretizing (default ``'tustin'``; also ``'zoh'``,
        ``'foh'``, ``'backward_diff'``, ``'euler'``, ...).

    Returns
    -------
    pydrake.systems.primitives.LinearSystem
        Input port ``u`` (size ``sys.ninputs``), output port ``y`` (size ``sys.noutputs``);
        ``time_period()`` is 0 for continuous, ``dt`` for discrete.

    Raises
    ------
    ValueError
        Improper transfer function (the message gives the numerator and denominator degrees),
        non-positive ``dt``, a discrete ``sys`` with an unspecified or different period.
    TypeError
        ``sys`` is not a python-control ``TransferFunction`` or ``StateSpace``.

    Examples
    --------
    >>> import control
    >>> lin = to_linear_system(control.tf([1.0], [0.1, 1.0]))      # first-order low pass
    >>> lin.A().shape, lin.time_period()
    ((1, 1), 0.0)
    """
    if isinstance(sys, control.TransferFunction):
        _check_proper(sys)
        ss = control.ss(sys)
    elif isinstance(sys, control.StateSpace):
        ss = sys
    else:
        raise TypeError(f"to_linear_system: sys must be a control.TransferFunction or StateSpace, "
                        f"got {type(sys).__name__}")
    if dt is not None:
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"to_linear_system: dt = {dt!r} [s] is not allowed: must be finite and > 0")
        dt = float(dt)
    sys_dt = ss.dt
    continuous = sys_dt is None or (sys_dt is not True and sys_dt == 0)
    if continuous:
        if dt is not None:
            ss = control.c2d(ss, dt, method=method)
            period = dt
        else:
            period = 0.0
    else:
        if sys_dt is True:
            if dt is None:
                raise ValueError("to_linear_system: sys is discrete with an unspecified period "
                                 "(dt=True); pass dt")
            period = dt
        else:
            if dt is not None and not np.isclose(dt, sys_dt, rtol=1e-12, atol=0):
                raise ValueError(f"to_linear_system: sys is discrete with dt = {sys_dt} s but "
                                 f"dt = {dt} s was requested; resample explicitly first")
            period = float(sys_dt)
    A, B, C, D = (np.atleast_2d(np.asarray(m, float)) for m in (ss.A, ss.B, ss.C, ss.D))
    n = ss.nstates
    A = A.reshape(n, n)
    B = B.reshape(n, ss.ninputs)
    C = C.reshape(ss.noutputs, n)
    D = D.reshape(ss.noutputs, ss.ninputs)
    return LinearSystem(A, B, C, D, period)


def from_linear_system(lin) -> control.StateSpace:
    """Convert a Drake ``LinearSystem`` (or ``AffineSystem`` with zero offsets) to ``control.StateSpace``.

    The inverse of :func:`to_linear_system`: ``dt = lin.time_period()`` (0 means continuous).

    Parameters
    ----------
    lin : pydrake.systems.primitives.LinearSystem
        E.g. the result of ``pydrake.systems.primitives.Linearize``.

    Returns
    -------
    control.StateSpace
    """
    A, B, C, D = (np.asarray(m(), float) for m in (lin.A, lin.B, lin.C, lin.D))
    for name in ("f0", "y0"):
        off = getattr(lin, name, None)
        if off is not None and np.any(np.asarray(off()) != 0):
            raise ValueError(f"from_linear_system: the system has a non-zero affine offset {name}; "
                             f"only linear systems convert to control.StateSpace")
    n, m, p = A.shape[0], D.shape[1], D.shape[0]
    return control.ss(A.reshape(n, n), B.reshape(n, m), C.reshape(p, n), D.reshape(p, m),
                      lin.time_period())
