"""drake_actuators.scalar across float, AutoDiffXd and Expression."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression, Variable

from drake_actuators.scalar import clamp, maximum, minimum, smooth_abs, sqrt_signed, where


def test_float_values():
    assert clamp(3.0, -1.0, 1.0) == 1.0 and clamp(-3.0, -1.0, 1.0) == -1.0
    assert maximum(2.0, 3.0) == 3.0 and minimum(2.0, 3.0) == 2.0
    assert where(True, 1.0, 2.0) == 1.0
    assert sqrt_signed(-4.0, 1e-9) == pytest.approx(-2.0, rel=1e-9)
    with pytest.raises(ValueError, match="lower bound"):
        clamp(0.0, 1.0, -1.0)


def test_saturated_autodiff_keeps_a_gradient():
    """A clamped AutoDiffXd keeps derivatives of the right size (zero when saturated)."""
    x = AutoDiffXd(3.0, np.array([1.0, 2.0]))
    y = clamp(x, -1.0, 1.0)
    assert isinstance(y, AutoDiffXd) and y.value() == 1.0
    np.testing.assert_array_equal(y.derivatives(), [0.0, 0.0])
    z = clamp(AutoDiffXd(0.5, np.array([1.0, 2.0])), -1.0, 1.0)
    np.testing.assert_array_equal(z.derivatives(), [1.0, 2.0])


def test_symbolic():
    v = Variable("v")
    e = clamp(Expression(v), -1.0, 1.0)
    assert e.Evaluate({v: 3.0}) == 1.0 and e.Evaluate({v: 0.25}) == 0.25
    a = smooth_abs(Expression(v), 1e-3)
    assert a.Evaluate({v: -2.0}) == pytest.approx(2.0, abs=2e-3)
