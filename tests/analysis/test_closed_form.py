"""Symbolic closed-form transfer functions of the ideal SEA and SEL, against the diagrams."""

import control
import numpy as np
import pytest
from pydrake.symbolic import Variable

from analysis import closed_form as cf
from analysis.linearization import linearize
from diagrams import sel
from diagrams.cases import calanca_sel as calanca

F_HZ = np.logspace(-1, 3.5, 25)


def _fr(sys, f):
    return np.array([complex(control.evalfr(sys, 2j * np.pi * fi)) for fi in f])


def _close(a, b, rtol=1e-8):
    np.testing.assert_allclose(a, b, rtol=rtol, atol=rtol * np.max(np.abs(b)))


def test_sea_force_loop_has_the_textbook_denominator():
    tf = cf.transfer_function(cf.ideal_sea(), "tau_ref", "tau_s")
    sym = cf.SYMBOLS
    vals = {sym[n]: v for n, v in dict(J_m=2.0, d_m=0.3, k=50.0, c=0.0, J_l=0.5, P=3.0,
                                        D=0.01).items()}
    num, den = tf.coefficients(vals)
    # free link, c = 0: den = s [J_m J_l s^3 + (d_m J_l + D k J_l) s^2 + (J_m + (1+P) J_l) k s
    # + d_m k] / (J_m J_l); num = P k J_l s^2 / (J_m J_l)
    JmJl = 2.0 * 0.5
    expect_den = np.array([JmJl, 0.3 * 0.5 + 0.01 * 50 * 0.5, (2.0 + 4.0 * 0.5) * 50.0,
                           0.3 * 50.0, 0.0]) / JmJl
    np.testing.assert_allclose(den, expect_den, rtol=1e-14)
    # (the c s^3 term of the numerator is there with a zero coefficient)
    np.testing.assert_allclose(num, np.array([0.0, 3.0 * 50.0 * 0.5, 0.0, 0.0]) / JmJl,
                               rtol=1e-14)


@pytest.mark.parametrize("inp, out, dinp, dout", [
    ("tau_ref", "tau_s", "torque_reference", "link_torque"),
    ("tau_p", "q", "perturbation_torque", "link_angle"),
    ("tau_ref", "q", "torque_reference", "link_angle"),
])
def test_sea_closed_form_equals_the_diagrams_linearization(inp, out, dinp, dout):
    p = calanca.CALANCA_SEA
    tf = cf.transfer_function(cf.ideal_sea(), inp, out).evaluate(cf.sel_parameter_values(p))
    d = sel.build_sel(p, "force", "continuous")
    lin = linearize(d, dinp, dout, at={"inputs": {"surface_angle": 10.0}})  # free link
    _close(_fr(tf, F_HZ), _fr(lin, F_HZ))


def test_sea_open_loop_closed_form_equals_the_diagram():
    p = calanca.CALANCA_SEA
    tf = cf.transfer_function(cf.ideal_sea(controller=False), "tau_m", "tau_s").evaluate(
        cf.sel_parameter_values(p))
    d = sel.build_sel(p, "open_loop", "continuous")
    lin = linearize(d, "motor_torque", "link_torque", at={"inputs": {"surface_angle": 10.0}})
    _close(_fr(tf, F_HZ), _fr(lin, F_HZ))


@pytest.mark.parametrize("inp, out, dinp, dout", [
    ("tau_ref", "tau_s", "torque_reference", "link_torque"),
    ("tau_p", "q", "perturbation_torque", "link_angle"),
])
def test_sel_in_contact_closed_form_equals_the_diagram(inp, out, dinp, dout):
    p = calanca.CALANCA_SEL
    d = sel.build_sel(p, "force", "continuous")
    inputs = {"torque_reference": 1.0, "surface_angle": 0.0}
    # pressed on the surface: tau_s = P/(1+P) tau_ref = 0.8 N m, the tip penetrates 0.8/h; the
    # PD law's (unused, ki = 0) integrator state integrates the 0.2 N m error, so the point is
    # static but not an equilibrium of that state: first-order Taylor (its A, B, C, D are the
    # linearization; the integrator is unobservable)
    p_h = p.link.contact.stiffness
    q0 = 0.8 / p_h
    x0 = np.array([q0 + 0.8 / p.link.stiffness, 0.0, q0, 0.0])
    lin = linearize(d, dinp, dout, at={"inputs": inputs, "state": x0}, equilibrium="taylor")
    np.testing.assert_allclose(lin.operating_point["residual"][:3], 0.0, atol=1e-12)
    tf = cf.transfer_function(cf.ideal_sel(), inp, out).evaluate(cf.sel_parameter_values(p))
    _close(_fr(tf, F_HZ), _fr(lin, F_HZ))
    if inp == "tau_ref" and out == "tau_s":
        assert complex(control.evalfr(tf, 0)).real == pytest.approx(4.0 / 5.0, rel=1e-12)


def test_impedance_is_the_inverse_of_s_times_the_admittance():
    vals = cf.sel_parameter_values(calanca.CALANCA_SEA)
    y = cf.transfer_function(cf.ideal_sea(), "tau_p", "q")      # q / tau_p
    z = y.times_s(1).inverse()                                   # tau_p / (s q)
    for f in (0.5, 5.0, 50.0):
        jw = 2j * np.pi * f
        assert complex(control.evalfr(z.evaluate(vals), jw)) == pytest.approx(
            1.0 / (jw * complex(control.evalfr(y.evaluate(vals), jw))), rel=1e-10)


def test_errors():
    tf = cf.transfer_function(cf.ideal_sea(), "tau_ref", "tau_s")
    with pytest.raises(ValueError, match="no value given"):
        tf.coefficients({cf.SYMBOLS["k"]: 1.0})
    with pytest.raises(ValueError, match="unknown input"):
        cf.transfer_function(cf.ideal_sea(), "voltage", "tau_s")
    with pytest.raises(ValueError, match="unknown output"):
        cf.transfer_function(cf.ideal_sel(), "tau_ref", "force")
    assert isinstance(cf.S, Variable)


def test_locked_sea_is_the_stiff_surface_limit():
    # pressed on a surface h -> inf the SEL/SEA loop tends to the locked one; closed form:
    # tau_s/tau_ref = P k / (J_m s^2 + (d_m + D k) s + (1 + P) k)  (c = 0)
    vals = cf.sel_parameter_values(calanca.CALANCA_SEA)
    tf = cf.transfer_function(cf.ideal_sea_locked(), "tau_ref", "tau_s").evaluate(vals)
    p = calanca.CALANCA_SEA
    J, dm, k, P, D = p.motor.inertia, p.motor.viscous_damping, p.sea_spring.stiffness, \
        p.gains.p, p.gains.d
    ref = control.tf([P * k], [J, dm + D * k, (1 + P) * k])
    _close(_fr(tf, F_HZ), _fr(ref, F_HZ), rtol=1e-12)
