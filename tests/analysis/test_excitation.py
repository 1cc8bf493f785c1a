"""Stepped-sine frequency response of simulated diagrams (analysis.excitation)."""

import control
import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem, MatrixGain, Saturation

from analysis.excitation import (ExcitationResponse, fit_sinusoid, sampled_bandwidth,
                                 simulated_frequency_response)
from analysis.frequency import bandwidth, frequency_response


def _exported(system, inp="u", out="y"):
    b = DiagramBuilder()
    s = b.AddSystem(system)
    b.ExportInput(s.get_input_port(), inp)
    b.ExportOutput(s.get_output_port(), out)
    return b.Build()


WN, ZETA = 2 * np.pi * 10.0, 0.3
SECOND_ORDER = control.tf([WN ** 2], [1.0, 2 * ZETA * WN, WN ** 2])


@pytest.fixture(scope="module")
def second_order():
    ss = control.ss(SECOND_ORDER)
    return _exported(LinearSystem(ss.A, ss.B, ss.C, ss.D))


def test_linear_system_equals_its_transfer_function(second_order):
    f = [1.0, 5.0, 10.0, 20.0, 50.0]
    # the slowest mode decays with 1/(zeta w_n) = 53 ms: 0.8 s of settling leaves e^-15
    r = simulated_frequency_response(second_order, "u", "y", f, 0.1, periods=2,
                                     settle_periods=1, settle_time=0.8, accuracy=1e-9)
    exact = np.array([complex(control.evalfr(SECOND_ORDER, 2j * np.pi * x)) for x in f])
    np.testing.assert_allclose(r.response, exact, rtol=3e-6)
    np.testing.assert_allclose(r.coherence, 1.0, atol=1e-10)
    assert np.all(r.fit_residual < 2e-6)
    assert r.amplitude == 0.1 and r.input == "u" and r.output == "y"
    # python-control takes the result as it is
    frd = r.frd
    assert isinstance(frd, control.FrequencyResponseData)
    np.testing.assert_allclose(np.ravel(frd.frdata), r.response)
    np.testing.assert_allclose(frd.omega, 2 * np.pi * np.array(f))
    fd = r.as_frequency_data()
    model = frequency_response(SECOND_ORDER, f)
    np.testing.assert_allclose(fd.mag_db, model.mag_db, atol=3e-5)
    np.testing.assert_allclose(fd.phase_deg, model.phase_deg, atol=2e-4)


def test_one_run_for_all_frequencies_gives_the_same_response(second_order):
    # runs="one": the frequencies one after another in one simulation, samples at the steps
    f = [2.0, 10.0, 30.0]
    r = simulated_frequency_response(second_order, "u", "y", f, 0.1, periods=2,
                                     settle_periods=1, settle_time=0.8, accuracy=1e-9,
                                     runs="one")
    exact = np.array([complex(control.evalfr(SECOND_ORDER, 2j * np.pi * x)) for x in f])
    np.testing.assert_allclose(r.response, exact, rtol=3e-6)
    assert r.steps.size == 1 and r.runs == "one"
    back = ExcitationResponse.from_dict(r.to_dict())
    np.testing.assert_array_equal(back.response, r.response)
    assert back.runs == "one" and back.amplitude == 0.1
    with pytest.raises(ValueError, match="runs"):
        simulated_frequency_response(second_order, "u", "y", f, 0.1, runs="all")


def test_an_unsettled_transient_shows_in_the_coherence(second_order):
    # 3 periods at 50 Hz = 60 ms, about one time constant: the fit is off and says so
    r = simulated_frequency_response(second_order, "u", "y", [50.0], 0.1, periods=2,
                                     settle_periods=3)
    exact = complex(control.evalfr(SECOND_ORDER, 2j * np.pi * 50.0))
    assert abs(r.response[0] / exact - 1) > 0.05
    assert r.coherence[0] < 0.95 and r.fit_residual[0] > 0.2


def test_derivative_port_gets_the_exact_derivatives():
    # y = entry 1 of [u, du/dt]: G = j w exactly (no state, no transient)
    d = _exported(MatrixGain(np.array([[0.0, 1.0]])))
    f = [0.5, 3.0, 40.0]
    r = simulated_frequency_response(d, "u", "y", f, 0.2, derivatives=True, periods=1,
                                     settle_periods=0)
    np.testing.assert_allclose(r.response, 2j * np.pi * np.array(f), rtol=1e-12)


def test_saturation_gives_its_describing_function():
    # a memoryless unit-slope saturation at +-a driven at amplitude A > a: the fundamental is
    # N(A) A sin with N = (2/pi) (asin(r) + r sqrt(1 - r^2)), r = a/A (a real gain, no phase)
    a, A = 1.0, 2.5
    d = _exported(Saturation([-a], [a]))
    r = simulated_frequency_response(d, "u", "y", [2.0], A, periods=2, settle_periods=0,
                                     samples_per_period=4096)
    ratio = a / A
    n = 2 / np.pi * (np.arcsin(ratio) + ratio * np.sqrt(1 - ratio ** 2))
    assert r.response[0].real == pytest.approx(n, rel=2e-4)
    assert abs(r.response[0].imag) < 1e-9
    assert 0.9 < r.coherence[0] < 0.999      # the odd harmonics of the clipped sine
    # about an operating point inside the linear range, a small amplitude is linear
    r = simulated_frequency_response(d, "u", "y", [2.0], 0.1, at={"inputs": {"u": 0.5}},
                                     periods=1, settle_periods=0)
    assert r.response[0] == pytest.approx(1.0, abs=1e-12)
    assert r.output_mean[0] == pytest.approx(0.5, abs=1e-12)


def test_sampled_bandwidth_interpolates_between_the_points():
    fc = 10.0
    first = control.tf([1.0], [1.0 / (2 * np.pi * fc), 1.0])
    f = np.array([2.0, 8.0, 12.0, 20.0])
    exact = np.array([complex(control.evalfr(first, 2j * np.pi * x)) for x in f])
    r = ExcitationResponse(f_hz=f, response=exact, amplitude=1.0, input="u", output="y")
    db = 20 * np.log10(np.abs(exact))
    x = (db[0] - 3.0 - db[1]) / (db[2] - db[1])
    expect = 10 ** (np.log10(8.0) + x * (np.log10(12.0) - np.log10(8.0)))
    assert sampled_bandwidth(r) == pytest.approx(expect, rel=1e-12)
    assert sampled_bandwidth(r) == pytest.approx(bandwidth(first), rel=0.03)
    assert sampled_bandwidth(r, drop_db=20.0) is None      # still above -20 dB at 20 Hz
    with pytest.raises(ValueError, match="already"):
        sampled_bandwidth(r, reference=10.0)


def test_fit_sinusoid_recovers_offset_and_phasor():
    t = np.linspace(0.0, 1.0, 200, endpoint=False)
    y = 0.3 + 2.0 * np.cos(2 * np.pi * 3 * t + 0.4)
    c, ph, res = fit_sinusoid(t, y, 3.0)
    assert c == pytest.approx(0.3, abs=1e-12) and res < 1e-12
    assert ph == pytest.approx(2.0 * np.exp(0.4j), abs=1e-12)


def test_bad_arguments_are_named(second_order):
    call = simulated_frequency_response
    with pytest.raises(ValueError, match="input = 'v' is not an exported vector input"):
        call(second_order, "v", "y", [1.0], 0.1)
    with pytest.raises(ValueError, match="output = 'z'"):
        call(second_order, "u", "z", [1.0], 0.1)
    for f in ([0.0], [-1.0], [np.nan], [], ["1"]):
        with pytest.raises(ValueError, match="f_hz"):
            call(second_order, "u", "y", f, 0.1)
    for a in (0.0, -1.0, np.inf, True):
        with pytest.raises(ValueError, match="amplitude"):
            call(second_order, "u", "y", [1.0], a)
    with pytest.raises(ValueError, match="periods"):
        call(second_order, "u", "y", [1.0], 0.1, periods=0)
    with pytest.raises(ValueError, match="settle_time"):
        call(second_order, "u", "y", [1.0], 0.1, settle_time=-1.0)
    with pytest.raises(ValueError, match="operating point keys"):
        call(second_order, "u", "y", [1.0], 0.1, at={"input": {}})
    with pytest.raises(ValueError, match="unknown input port"):
        call(second_order, "u", "y", [1.0], 0.1, at={"inputs": {"w": 1.0}})
    vec = _exported(MatrixGain(np.eye(2)))
    with pytest.raises(ValueError, match="input_index"):
        call(vec, "u", "y", [1.0], 0.1, output_index=0)
    with pytest.raises(ValueError, match="output_index"):
        call(vec, "u", "y", [1.0], 0.1, input_index=0)
    with pytest.raises(ValueError, match="output_index = 2"):
        call(vec, "u", "y", [1.0], 0.1, input_index=0, output_index=2)
    with pytest.raises(TypeError, match="Diagram"):
        call(object(), "u", "y", [1.0], 0.1)


# ---------------------------------------------------------------- linearization vs simulation

def _compare(T, r):
    model = frequency_response(T, r.f_hz)
    return r.mag_db - model.mag_db, r.phase_deg - model.phase_deg


def test_esea_linearization_agrees_with_the_sampled_nonlinear_model():
    # the benchmark's ESEA (Leal Junior 2016, Sec. 4, gains retuned by the paper's method):
    # the continuous-controller linearization against the *sampled* diagram (10 kHz ZOH, the
    # armature voltage saturated at 48 V) simulated with a 10 N force amplitude
    from analysis.benchmark import subjects as bs
    from diagrams.esea import build_esea
    _, p, _ = bs._leal_ws().setup("esea_s4")
    T = control.minreal(control.tf(bs._leal_ws().closed_loop("esea_s4")), verbose=False)
    bw = bandwidth(T, f_min=0.01, f_max=2e4, n=4000)          # 67 Hz
    r = simulated_frequency_response(build_esea(p, controller="sampled"), "force_reference",
                                     "force", np.array([0.1, 0.4, 0.9]) * bw, 10.0,
                                     periods=3, settle_periods=2, settle_time=0.05)
    ddb, dph = _compare(T, r)
    # measured: +0.002 / +0.04 / +0.25 dB, -0.01 / -0.01 / -1.0 deg (the ZOH's half-sample lag)
    assert np.all(np.abs(ddb) < 1.0) and np.all(np.abs(dph) < 5.0)
    assert np.all(r.coherence > 0.9999)
    assert dph[-1] < -0.3            # the sampled loop lags: the comparison sees the ZOH


def test_sel_linearization_agrees_with_the_nonlinear_model_on_the_surface():
    # the SEL pressed on the stiff surface (one-sided contact) at a 1 N m reference, excited
    # with 0.1 N m: the contact never opens, so the continuous nonlinear diagram's small-signal
    # response is the Taylor linearization's, through the lightly damped 23 Hz resonance
    from analysis.benchmark import subjects as bs
    from diagrams import sel
    from diagrams.cases.calanca_sel import CALANCA_SEL
    T = control.minreal(control.tf(bs._sel_force_loop("sel")), verbose=False)
    bw = bandwidth(T, f_min=0.01, f_max=2e4, n=4000)          # 38 Hz
    d = sel.build_sel(CALANCA_SEL, "force", "continuous")
    r = simulated_frequency_response(
        d, "torque_reference", "link_torque", np.array([0.1, 0.6, 0.9]) * bw, 0.1,
        at={"inputs": {"torque_reference": 1.0, "surface_angle": 0.0,
                       "perturbation_torque": 0.0}},
        periods=3, settle_periods=2, settle_time=0.2)
    ddb, dph = _compare(T, r)
    assert np.all(np.abs(ddb) < 1.0) and np.all(np.abs(dph) < 5.0)
    # measured: within 0.05 dB and 0.04 deg (the resonance peak +8.5 dB at 0.6 bw included)
    assert np.all(np.abs(ddb) < 0.1) and np.all(np.abs(dph) < 0.2)
    assert r.output_mean == pytest.approx(0.8, abs=1e-3)      # P/(1+P) of the 1 N m reference
