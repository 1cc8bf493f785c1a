"""AutoDiffXd sensitivities of linear metrics against central finite differences."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Variable, sin

from analysis import closed_form as cf
from analysis import sensitivity as se
from analysis.frequency import bandwidth
from diagrams.cases import calanca_sel as calanca

S = cf.SYMBOLS


def test_evaluate_autodiff_carries_derivatives():
    x, y = Variable("x"), Variable("y")
    e = 3 * x * y + x ** 2 / y - 2 + sin(x)
    v = se.evaluate_autodiff(e, {x: AutoDiffXd(0.7, np.array([1.0, 0.0])),
                                 y: AutoDiffXd(2.0, np.array([0.0, 1.0]))})
    assert v.value() == pytest.approx(3 * 0.7 * 2 + 0.49 / 2 - 2 + np.sin(0.7), rel=1e-14)
    np.testing.assert_allclose(v.derivatives(), [3 * 2 + 2 * 0.7 / 2 + np.cos(0.7),
                                                 3 * 0.7 - 0.49 / 4], rtol=1e-14)
    with pytest.raises(ValueError, match="no value"):
        se.evaluate_autodiff(e, {x: 1.0})


def _fd(metric, vals, name, rel=1e-6):
    v = dict(vals)
    h = rel * vals[S[name]]
    v[S[name]] = vals[S[name]] + h
    a = metric(v)
    v[S[name]] = vals[S[name]] - h
    return (a - metric(v)) / (2 * h)


def test_sel_bandwidth_sensitivity_matches_finite_differences():
    tf = cf.transfer_function(cf.ideal_sel(), "tau_ref", "tau_s")
    vals = cf.sel_parameter_values(calanca.CALANCA_SEL)
    names = ["k", "D", "P", "J_m"]
    fb, grad = se.bandwidth_sensitivity(tf, vals, [S[n] for n in names])
    assert fb == pytest.approx(bandwidth(tf.evaluate(vals)), rel=1e-9)
    for n in names:
        fd = _fd(lambda v: bandwidth(tf.evaluate(v)), vals, n)
        assert grad[n] == pytest.approx(fd, rel=1e-5), n
    # a stiffer link raises the torque bandwidth, more inertia lowers it
    assert grad["k"] > 0 and grad["J_m"] < 0


def test_sea_impedance_sensitivity_at_10_hz_matches_finite_differences():
    z = cf.transfer_function(cf.ideal_sea(), "tau_p", "q").times_s(1).inverse()  # tau_p / q'
    vals = cf.sel_parameter_values(calanca.CALANCA_SEA)
    names = ["k", "P", "J_l"]
    mag, grad = se.magnitude_sensitivity(z, vals, [S[n] for n in names], 10.0)
    assert mag == pytest.approx(abs(complex(z.evaluate(vals)(2j * np.pi * 10.0))), rel=1e-12)
    for n in names:
        fd = _fd(lambda v: abs(complex(z.evaluate(v)(2j * np.pi * 10.0))), vals, n)
        assert grad[n] == pytest.approx(fd, rel=1e-5), n


def test_errors():
    tf = cf.transfer_function(cf.ideal_sea(), "tau_ref", "tau_s")   # free link: zero DC gain
    vals = cf.sel_parameter_values(calanca.CALANCA_SEA)
    with pytest.raises(ValueError):
        se.bandwidth_sensitivity(tf, vals, [S["k"]])
    with pytest.raises(ValueError, match="no value"):
        se.magnitude_sensitivity(tf, vals, [S["h"]], 1.0)
