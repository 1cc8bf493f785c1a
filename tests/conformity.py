"""Shared conformity checks for every component (imported by the component tests).

A component passes when it converts to AutoDiffXd and Expression, its outputs agree across
scalar types, its declared direct feedthrough is what the physics says, and its AutoDiffXd
linearization matches central finite differences of the float system.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector

__all__ = ["fix_inputs", "constant_inputs", "check_scalar_conversion", "check_feedthrough",
           "check_linearization_fd", "numeric_jacobians"]


def fix_inputs(system, context, inputs: dict):
    """Fix each named vector input port to the given value (a float or sequence)."""
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(context, np.atleast_1d(np.asarray(value, float)))
    return context


def constant_inputs(builder, system, inputs: dict):
    """Drive each named vector input of ``system`` (added to ``builder``) by a constant source
    of the given value (a float or sequence), the way :func:`fix_inputs` fixes a context."""
    from pydrake.systems.primitives import ConstantVectorSource
    for name, value in inputs.items():
        src = builder.AddSystem(ConstantVectorSource(np.atleast_1d(np.asarray(value, float))))
        builder.Connect(src.get_output_port(), system.GetInputPort(name))
    return system


def _set_state(system, context, x):
    if x is None:
        return
    x = np.asarray(x, float)
    nc = context.num_continuous_states()
    if nc:
        context.SetContinuousState(x[:nc])
    if context.num_discrete_state_groups():
        context.SetDiscreteState(x[nc:])


def check_scalar_conversion(system, inputs: dict, x=None, rtol=1e-12):
    """Convert to AutoDiffXd and Expression; outputs (and derivatives) must match the float system."""
    ad = system.ToAutoDiffXd()
    sym = system.ToSymbolic()
    assert ad is not None and sym is not None
    ctx = system.CreateDefaultContext()
    _set_state(system, ctx, x)
    fix_inputs(system, ctx, inputs)
    ctx_ad = ad.CreateDefaultContext()
    ctx_ad.SetTimeStateAndParametersFrom(ctx)
    for name, value in inputs.items():
        ad.GetInputPort(name).FixValue(ctx_ad, np.atleast_1d(np.asarray(value, float)))
    for i in range(system.num_output_ports()):
        port = system.get_output_port(i)
        if port.get_data_type().name != "kVectorValued":
            continue
        v = port.Eval(ctx)
        v_ad = np.array([e.value() for e in ad.get_output_port(i).Eval(ctx_ad)])
        np.testing.assert_allclose(v_ad, v, rtol=rtol, atol=1e-12 * (1 + np.max(np.abs(v), initial=0)),
                                   err_msg=f"output {port.get_name()} differs for AutoDiffXd")
    if ctx.num_continuous_states():
        xd = system.EvalTimeDerivatives(ctx).CopyToVector()
        xd_ad = np.array([e.value() for e in ad.EvalTimeDerivatives(ctx_ad).CopyToVector()])
        np.testing.assert_allclose(xd_ad, xd, rtol=rtol, atol=1e-12 * (1 + np.max(np.abs(xd))))
    return ad, sym


def check_feedthrough(system, expected: dict):
    """``expected`` maps (input name, output name) -> bool; each must match HasDirectFeedthrough."""
    for (u, y), want in expected.items():
        got = system.HasDirectFeedthrough(system.GetInputPort(u).get_index(),
                                          system.GetOutputPort(y).get_index())
        assert got == want, f"feedthrough {u} -> {y}: expected {want}, got {got}"


def numeric_jacobians(system, inputs: dict, x, input_order, output_order, rel_step=1e-6):
    """Central finite differences of (xdot, y) with respect to (x, u) for a float system."""
    x = np.asarray(x, float)
    u0 = np.concatenate([np.atleast_1d(np.asarray(inputs[n], float)) for n in input_order]) \
        if input_order else np.zeros(0)
    sizes = [system.GetInputPort(n).size() for n in input_order]

    def f(xv, uv):
        ctx = system.CreateDefaultContext()
        _set_state(system, ctx, xv)
        d = dict(inputs)
        k = 0
        for n, s in zip(input_order, sizes):
            d[n] = uv[k:k + s]
            k += s
        fix_inputs(system, ctx, d)
        xd = system.EvalTimeDerivatives(ctx).CopyToVector() if ctx.num_continuous_states() \
            else np.zeros(0)
        y = np.concatenate([system.GetOutputPort(n).Eval(ctx) for n in output_order]) \
            if output_order else np.zeros(0)
        return xd, y

    xd0, y0 = f(x, u0)
    A = np.zeros((xd0.size, x.size)); C = np.zeros((y0.size, x.size))
    B = np.zeros((xd0.size, u0.size)); D = np.zeros((y0.size, u0.size))
    for j in range(x.size):
        h = rel_step * max(1.0, abs(x[j]))
        e = np.zeros_like(x); e[j] = h
        xp, yp = f(x + e, u0); xm, ym = f(x - e, u0)
        A[:, j] = (xp - xm) / (2 * h); C[:, j] = (yp - ym) / (2 * h)
    for j in range(u0.size):
        h = rel_step * max(1.0, abs(u0[j]))
        e = np.zeros_like(u0); e[j] = h
        xp, yp = f(x, u0 + e); xm, ym = f(x, u0 - e)
        B[:, j] = (xp - xm) / (2 * h); D[:, j] = (yp - ym) / (2 * h)
    return A, B, C, D


def check_linearization_fd(system, inputs: dict, x, input_name, output_name, rtol=1e-5):
    """Drake's AutoDiffXd ``FirstOrderTaylorApproximation`` vs central finite differences.

    All inputs but ``input_name`` are fixed at their values in ``inputs``; the point need not be
    an equilibrium (Taylor approximation, not ``Linearize``).
    """
    from pydrake.systems.primitives import FirstOrderTaylorApproximation
    ctx = system.CreateDefaultContext()
    _set_state(system, ctx, x)
    fix_inputs(system, ctx, inputs)
    lin = FirstOrderTaylorApproximation(
        system, ctx, input_port_index=system.GetInputPort(input_name).get_index(),
        output_port_index=system.GetOutputPort(output_name).get_index())
    A, B, C, D = numeric_jacobians(system, inputs, x if x is not None else np.zeros(0),
                                   [input_name], [output_name])
    scale = lambda M: 1e-9 * (1 + np.max(np.abs(M), initial=0))
    if A.size:
        np.testing.assert_allclose(lin.A(), A, rtol=rtol, atol=rtol * (1 + np.abs(A).max()))
        np.testing.assert_allclose(lin.B(), B, rtol=rtol, atol=rtol * (1 + np.abs(B).max()) + scale(B))
        np.testing.assert_allclose(lin.C(), C, rtol=rtol, atol=rtol * (1 + np.abs(C).max()) + scale(C))
    np.testing.assert_allclose(lin.D(), D, rtol=rtol, atol=rtol * (1 + np.abs(D).max()) + scale(D))
    return lin
