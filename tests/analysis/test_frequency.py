"""Frequency-domain computations against closed forms and python-control."""

import control
import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, Gain, Integrator, LinearSystem

from analysis.frequency import (FrequencyData, antiresonances, apparent_inertia, bandwidth,
                                frequency_response, impedance_db, margins, output_impedance,
                                phase_at, resonances)
from analysis.linearization import linearize

WN, ZETA = 2 * np.pi * 12.0, 0.15


def second_order(wn=WN, z=ZETA):
    return control.tf([wn**2], [1, 2 * z * wn, wn**2])


def test_frequency_response_matches_python_control():
    sys = control.ss(control.tf([3, 1, 50], [1, 4, 30, 20]))
    f = np.logspace(-2, 2, 50)
    fr = frequency_response(sys, f)
    assert isinstance(fr, FrequencyData) and fr.f_hz.size == 50
    np.testing.assert_array_equal(fr.f_hz, f)
    mag, phase, _ = control.frequency_response(sys, 2 * np.pi * f)
    np.testing.assert_allclose(fr.mag, mag, rtol=1e-12)
    np.testing.assert_allclose(fr.mag_db, 20 * np.log10(mag), rtol=1e-12)
    np.testing.assert_allclose(np.exp(1j * np.radians(fr.phase_deg)), np.exp(1j * phase), atol=1e-9)
    np.testing.assert_allclose(fr.complex, sys(2j * np.pi * f), rtol=1e-12)
    # unwrapped: a triple lag goes continuously to -270 deg
    lag3 = control.tf([1], [1, 3, 3, 1])
    ph = frequency_response(lag3, np.logspace(-3, 3, 400)).phase_deg
    assert ph[-1] == pytest.approx(-270, abs=0.1) and np.all(np.diff(ph) < 1e-9)


def test_frequency_data_is_a_python_control_frd():
    """python-control's margins, Bode and Nyquist plots take our FrequencyData as they are."""
    import matplotlib
    matplotlib.use("Agg")
    L = control.tf([50 * 400], [1, 8, 400, 0])     # 50 x 400/(s^2 + 8 s + 400) x 1/s
    f = np.logspace(-2, 3, 4000)
    fr = frequency_response(L, f)
    assert isinstance(fr, control.FrequencyResponseData)
    np.testing.assert_allclose(fr.omega, 2 * np.pi * f, rtol=1e-15)
    np.testing.assert_allclose(fr.frdata[0, 0], L(2j * np.pi * f), rtol=1e-12)
    # margins from the samples agree with the rational L's (grid interpolation: ~1e-8)
    exact, sampled = margins(L), margins(fr)
    for k in ("gain_margin_db", "phase_margin_deg", "gain_crossover_hz", "phase_crossover_hz"):
        assert sampled[k] == pytest.approx(exact[k], rel=1e-6), k
    # closed form: the phase is -180 deg where w^2 = 400, |L| there = 50 * 400 / (8 * 400) = 6.25
    assert exact["phase_crossover_hz"] == pytest.approx(20 / (2 * np.pi), rel=1e-9)
    assert exact["gain_margin_db"] == pytest.approx(-20 * np.log10(6.25), rel=1e-9)
    gm, pm, *_ = control.stability_margins(fr)
    assert 20 * np.log10(gm) == pytest.approx(exact["gain_margin_db"], rel=1e-6)
    # python-control's Bode plot draws our samples: |L| on the magnitude axis
    cp = control.bode_plot(fr, Hz=True, dB=False)
    x, y = cp.lines[0, 0][0].get_data()
    np.testing.assert_allclose(x, f, rtol=1e-12)
    np.testing.assert_allclose(y, fr.mag, rtol=1e-12)
    # ... and Nyquist: the curve passes through L(j w) (the first samples, before any offset)
    cn = control.nyquist_plot(frequency_response(control.tf([1], [1, 2, 1]), f),
                              warn_encirclements=False)
    xn, yn = cn.lines[0][0][0].get_data()
    g0 = control.tf([1], [1, 2, 1])(2j * np.pi * f[0])
    assert xn[0] == pytest.approx(g0.real, rel=1e-9) and yn[0] == pytest.approx(g0.imag, abs=1e-9)


def test_discrete_frequency_response():
    sysd = control.c2d(control.tf([1], [0.05, 1]), 0.001)
    f = np.array([0.1, 1.0, 10.0, 100.0])
    fr = frequency_response(sysd, f)
    np.testing.assert_allclose(fr.complex, sysd(np.exp(2j * np.pi * f * 0.001)), rtol=1e-12)


def test_second_order_bandwidth_closed_form():
    wb = WN * np.sqrt(1 - 2 * ZETA**2 + np.sqrt(2 - 4 * ZETA**2 + 4 * ZETA**4))
    # the closed form is the half-power point |G| = 1/sqrt(2), i.e. a 10 log10(2) dB drop
    f_bw = bandwidth(second_order(), drop_db=10 * np.log10(2))
    assert f_bw == pytest.approx(wb / (2 * np.pi), rel=1e-10)
    # python-control's bandwidth uses a 3 dB drop: same definition
    assert bandwidth(second_order(), 3.0) == pytest.approx(
        control.bandwidth(second_order(), dbdrop=-3) / (2 * np.pi), rel=1e-6)


def test_bandwidth_peak_reference_and_errors():
    G = second_order()
    f_bw = bandwidth(G, drop_db=6.0, reference="peak")
    peak_db = 20 * np.log10(1 / (2 * ZETA * np.sqrt(1 - ZETA**2)))
    assert 20 * np.log10(abs(G(2j * np.pi * f_bw))) == pytest.approx(peak_db - 6.0, abs=1e-8)
    assert f_bw > WN * np.sqrt(1 - 2 * ZETA**2) / (2 * np.pi)
    with pytest.raises(ValueError, match="DC gain"):
        bandwidth(control.tf([1], [1, 0]))            # integrator
    with pytest.raises(ValueError, match="never drops"):
        bandwidth(control.tf([1, 1], [1, 10]), f_min=0.001, f_max=100)   # gain rises
    with pytest.raises(ValueError, match="drop_db"):
        bandwidth(G, drop_db=-3)


def test_resonance_closed_form_and_antiresonance_of_inverse():
    G = second_order()
    peaks = resonances(G, 0.1, 1000.0)
    assert len(peaks) == 1
    f_r, m_r = peaks[0]
    assert f_r == pytest.approx(WN * np.sqrt(1 - 2 * ZETA**2) / (2 * np.pi), rel=1e-7)
    assert m_r == pytest.approx(20 * np.log10(1 / (2 * ZETA * np.sqrt(1 - ZETA**2))), abs=1e-9)
    dips = antiresonances(1 / G, 0.1, 1000.0)
    assert len(dips) == 1
    assert dips[0][0] == pytest.approx(f_r, rel=1e-7) and dips[0][1] == pytest.approx(-m_r, abs=1e-9)
    # two modes: two peaks, and the zero pair between them gives one dip
    two = control.tf([1, 2 * 0.05 * 30, 30**2], [1, 2 * 0.02 * 10, 100]) * \
        control.tf([2500], [1, 2 * 0.03 * 50, 2500])
    assert [round(f * 2 * np.pi) for f, _ in resonances(two, 0.1, 100)] == [10, 50]
    assert [round(f * 2 * np.pi) for f, _ in antiresonances(two, 0.1, 100)] == [30]
    assert resonances(control.tf([1], [1, 1]), 0.01, 10) == []


def test_phase_at():
    lag = control.tf([1], [1 / (2 * np.pi * 5.0), 1])       # corner at 5 Hz
    assert phase_at(lag, 5.0) == pytest.approx(-45.0, abs=1e-6)
    np.testing.assert_allclose(phase_at(lag, [0.5, 5.0]), np.degrees(-np.arctan([0.1, 1.0])), atol=1e-6)
    # unwrapped: third-order lag at 10x its corner reads about -3 * 84.3 deg, not +107 deg
    lag3 = control.tf([1], [1, 3, 3, 1])
    assert phase_at(lag3, 10 / (2 * np.pi)) == pytest.approx(-3 * np.degrees(np.arctan(10)), abs=1e-6)


def test_margins_closed_form_and_python_control():
    K = 2.0
    L = control.tf([K], [1, 3, 2, 0])       # K / (s (s+1) (s+2)): phase -180 deg at w = sqrt(2)
    m = margins(L)
    assert m["phase_crossover_hz"] == pytest.approx(np.sqrt(2) / (2 * np.pi), rel=1e-6)
    assert m["gain_margin_db"] == pytest.approx(20 * np.log10(6 / K), rel=1e-6)
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(L)
    assert m["phase_margin_deg"] == pytest.approx(pm)
    assert m["gain_crossover_hz"] == pytest.approx(wgc / (2 * np.pi))
    w = 2 * np.pi * m["gain_crossover_hz"]
    assert abs(L(1j * w)) == pytest.approx(1.0, rel=1e-6)
    assert 180 + np.degrees(np.angle(L(1j * w))) == pytest.approx(m["phase_margin_deg"], abs=1e-4)
    m1 = margins(control.tf([1], [1, 1]))
    assert m1["gain_margin_db"] == np.inf and np.isnan(m1["phase_crossover_hz"])


K_SPRING, M_MOTOR = 5000.0, 2.0


def sea_open_loop_diagram():
    """Motor mass on a spring whose far end is the imposed load motion (motor unactuated).

    Spring tension f = k (x_load - x_motor) is the sensed 'force' (it pulls the motor forward
    and resists the load). Z(s) = F/X_load = k m s^2 / (m s^2 + k).
    """
    b = DiagramBuilder()
    load = b.AddSystem(Integrator(1))
    load.set_name("load_position")
    motor = b.AddSystem(LinearSystem(np.array([[0, 1], [0, 0]]), np.array([[0], [1 / M_MOTOR]]),
                                     np.array([[1, 0]]), np.zeros((1, 1))))
    motor.set_name("motor")
    diff = b.AddSystem(Adder(2, 1))
    neg = b.AddSystem(Gain(-1.0, 1))
    k = b.AddSystem(Gain(K_SPRING, 1))
    b.ExportInput(load.get_input_port(), "load_velocity")
    b.Connect(load.get_output_port(), diff.get_input_port(0))
    b.Connect(motor.get_output_port(), neg.get_input_port())
    b.Connect(neg.get_output_port(), diff.get_input_port(1))
    b.Connect(diff.get_output_port(), k.get_input_port())
    b.Connect(k.get_output_port(), motor.get_input_port())
    b.ExportOutput(k.get_output_port(), "force")
    return b.Build()


def test_output_impedance_of_linearized_diagram():
    G = linearize(sea_open_loop_diagram(), "load_velocity", "force")
    Z = output_impedance(G)
    f = np.array([0.05, 1.0, 30.0, 300.0])
    s = 2j * np.pi * f
    expected = K_SPRING * M_MOTOR * s**2 / (M_MOTOR * s**2 + K_SPRING)
    np.testing.assert_allclose(frequency_response(Z, f).complex, expected, rtol=1e-8)
    # high frequency: the spring, +k; low frequency: the motor mass, |Z| = m w^2
    assert frequency_response(Z, [1e4]).complex[0].real == pytest.approx(K_SPRING, rel=1e-3)
    assert impedance_db(Z, [1e4])[0] == pytest.approx(20 * np.log10(K_SPRING), abs=0.01)
    assert apparent_inertia(Z, [0.01, 0.02, 0.05]) == pytest.approx(M_MOTOR, rel=1e-4)
    # mechanical impedance F/V and the sign flip for a force-on-load output
    Zv = output_impedance(G, motion="velocity")
    np.testing.assert_allclose(frequency_response(Zv, f).complex, expected / s, rtol=1e-8)
    Zneg = output_impedance(G, force_sign=-1)
    np.testing.assert_allclose(frequency_response(Zneg, f).complex, -expected, rtol=1e-8)
    with pytest.raises(ValueError, match="motion"):
        output_impedance(G, motion="acceleration")


def test_apparent_inertia_force_per_accel():
    m = 0.7
    G = control.tf([m], [1 / (2 * np.pi * 100), 1])   # F/A: mass with a 100 Hz roll-off
    assert apparent_inertia(G, [0.1, 0.5], kind="force_per_accel") == pytest.approx(m, rel=1e-5)
    with pytest.raises(ValueError, match="f_hz"):
        apparent_inertia(G, [0.0, 1.0])


def test_mimo_channel_must_be_chosen():
    sys = control.ss(-np.eye(2), np.diag([1.0, 3.0]), np.eye(2), np.zeros((2, 2)),
                     inputs=["u1", "u2"], outputs=["y1", "y2"])
    with pytest.raises(ValueError, match="choose a channel"):
        frequency_response(sys, [0.0])
    assert frequency_response(sys, [0.0], input="u2", output="y2").mag[0] == pytest.approx(3.0)
    assert frequency_response(sys, [0.0], input=1, output=0).mag[0] == pytest.approx(0.0)


def test_pydrake_linear_system_accepted():
    sys = LinearSystem(np.array([[-2.0]]), np.array([[1.0]]), np.array([[4.0]]), np.zeros((1, 1)))
    assert frequency_response(sys, [0.0]).mag[0] == pytest.approx(2.0)
    assert bandwidth(sys, 10 * np.log10(2)) == pytest.approx(2 / (2 * np.pi), rel=1e-9)


def test_minimal_poles_drops_a_cancelled_neutral_mode():
    """A pole at 0 that the output never sees (uncontrollable) is dropped; real poles stay."""
    import control
    import numpy as np
    from analysis.frequency import minimal_poles
    A = np.diag([0.0, -2.0, -50.0])
    B = np.array([[0.0], [1.0], [1.0]])       # mode 0 is uncontrollable
    C = np.array([[1.0, 1.0, 3.0]])
    p = np.sort(minimal_poles(control.ss(A, B, C, 0)).real)
    np.testing.assert_allclose(p, [-50.0, -2.0], rtol=1e-9)
    # an observable, controllable integrator is kept
    p2 = minimal_poles(control.tf([1.0], [1.0, 0.0]))
    np.testing.assert_allclose(p2, [0.0], atol=1e-12)


def test_the_recommended_minimal_realization_runs_on_a_linearized_model():
    """DESIGN_NOTES recommends minimal_poles (and control.minreal on the transfer function) for
    the zero-lapped valve's neutral mode: both run on a linearized HSEA without slycot, and the
    minimal realization keeps every pole of the stable (tuned) force loop in the left half plane
    (the Table 4 gains are unstable on this plant: the report's HSEA rows)."""
    import control

    from analysis.frequency import minimal_poles
    from analysis.linearization import linearize
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_HSEA_TUNED
    from diagrams.hsea import build_hsea
    T = linearize(build_hsea(LEAL_JUNIOR_2016_HSEA_TUNED), "force_reference", "force")
    p = minimal_poles(T)
    assert 0 < p.size < T.nstates and np.all(p.real < 0)
    m = control.minreal(control.tf(T), verbose=False)
    assert np.all(np.real(control.poles(m)) < 0)
    assert abs(complex(control.evalfr(m, 2j * np.pi * 10.0))) == pytest.approx(
        abs(complex(control.evalfr(T, 2j * np.pi * 10.0))), rel=1e-6)
