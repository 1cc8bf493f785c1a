import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from diagrams.cases.penzlin_2019 import (PENZLIN_2019_HIP_FOURIER, PENZLIN_2019_LOAD_ARM,
                                         PENZLIN_2019_LOAD_INERTIA, PENZLIN_2019_LOAD_MASS)
from drake_actuators.control.reference import (FourierReference, fit_parallel_spring,
                                               fourier_angle, fourier_derivatives, gait_period,
                                               harmonic_fourier_table, make_hip_reference_source,
                                               model_hip_torque)

TAB = PENZLIN_2019_HIP_FOURIER
HARM = harmonic_fourier_table(TAB)


def test_table4_reading():
    # Table 4: offset 19.77 deg at f_0 = 0, first harmonic 24.47 deg at 0.47 Hz, -39.16 deg
    assert TAB.frequencies[0] == 0.0 and TAB.frequencies[1] == 0.47
    assert TAB.magnitudes[0] == pytest.approx(np.radians(19.77))
    assert TAB.phases[1] == pytest.approx(np.radians(-39.16))
    # at t = 0 eq. (12) is sum m_i cos(dphi_i), in degrees
    m = np.array([19.77, 24.47, 14.84, 5.53, 0.33, 1.16, 0.80])
    p = np.radians([0, -39.16, -88.16, 88.64, 61.51, 90.33, 29.73])
    assert np.degrees(fourier_angle(0.0, TAB)) == pytest.approx(np.sum(m * np.cos(p)), rel=1e-12)
    # a cycle: mean = offset, range as documented for the literal reading
    t = np.linspace(0, gait_period(HARM), 4000, endpoint=False)
    phi = np.degrees(fourier_angle(t, HARM))
    assert phi.mean() == pytest.approx(19.77, abs=1e-9)
    assert phi.min() == pytest.approx(-8.47, abs=0.05)
    assert phi.max() == pytest.approx(57.55, abs=0.05)


def test_single_term_closed_form():
    tab = FourierReference(frequencies=(0.0, 2.0), magnitudes=(0.1, 0.5), phases=(0.0, 0.3))
    t = np.array([0.0, 0.1, 0.37])
    w = 4 * np.pi
    np.testing.assert_allclose(fourier_angle(t, tab), 0.1 + 0.5 * np.cos(w * t + 0.3), rtol=1e-14)
    np.testing.assert_allclose(fourier_derivatives(t, tab, 1), -0.5 * w * np.sin(w * t + 0.3),
                               rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(fourier_derivatives(t, tab, 2), -0.5 * w**2 * np.cos(w * t + 0.3),
                               rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_derivatives_vs_central_differences(order):
    t = np.linspace(0.0, 2.2, 23)
    h = 1e-5
    fd = (fourier_derivatives(t + h, TAB, order - 1)
          - fourier_derivatives(t - h, TAB, order - 1)) / (2 * h)
    exact = fourier_derivatives(t, TAB, order)
    scale = np.max(np.abs(exact))
    np.testing.assert_allclose(fd, exact, atol=1e-7 * scale)


def test_periodicity():
    # the printed frequencies are the harmonics n f_1 of one f_1 within their 0.005 Hz rounding
    f = np.array(TAB.frequencies[1:])
    n = np.arange(1, 7)
    lo, hi = np.max((f - 0.005) / n), np.min((f + 0.005) / n)
    assert lo == pytest.approx(0.474167, abs=1e-6) and hi == pytest.approx(0.475, abs=1e-9)
    assert lo < HARM.frequencies[1] < hi
    np.testing.assert_allclose(np.array(HARM.frequencies) / HARM.frequencies[1], np.arange(7),
                               rtol=1e-12)
    assert gait_period(HARM) == pytest.approx(2.10746, abs=1e-5)
    t = np.linspace(0, 3, 31)
    for order in (0, 1, 2):
        np.testing.assert_allclose(fourier_derivatives(t + gait_period(HARM), HARM, order),
                                   fourier_derivatives(t, HARM, order), atol=1e-9)
    # the table as printed is only approximately periodic over 1/0.47 s
    assert gait_period(TAB) == pytest.approx(1 / 0.47)
    mismatch = np.max(np.abs(fourier_angle(t + gait_period(TAB), TAB) - fourier_angle(t, TAB)))
    assert np.radians(0.5) < mismatch < np.radians(5.0)


@pytest.mark.parametrize("units,scale", [("rad", 1.0), ("deg", 180 / np.pi)])
def test_source_matches_function(units, scale):
    src = make_hip_reference_source(TAB, output_units=units)
    assert [src.get_output_port(i).get_name() for i in range(src.num_output_ports())] == \
        ["angle", "angular_velocity", "angular_acceleration"]
    assert src.num_input_ports() == 0
    ctx = src.CreateDefaultContext()
    for t in (0.0, 0.3, 1.234, 5.0):
        ctx.SetTime(t)
        for order in range(3):
            assert src.get_output_port(order).Eval(ctx)[0] == pytest.approx(
                scale * fourier_derivatives(t, TAB, order), rel=1e-14, abs=1e-14)


def test_source_in_diagram_simulation():
    builder = DiagramBuilder()
    src = builder.AddSystem(make_hip_reference_source(TAB, with_derivatives=False))
    assert src.num_output_ports() == 1
    log = builder.AddSystem(VectorLogSink(1, publish_period=0.1))
    builder.Connect(src.get_output_port(0), log.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(1.0)
    data = log.FindLog(sim.get_context())
    np.testing.assert_allclose(data.data()[0], fourier_angle(data.sample_times(), TAB), rtol=1e-13)


def test_spring_fit_recovers_synthetic_spring():
    phi = fourier_angle(np.linspace(0, 2.1, 500), TAB)
    K, phi_eq = 30.0, np.radians(20.0)
    fit = fit_parallel_spring(phi, K * (phi - phi_eq))
    assert fit.stiffness == pytest.approx(K, rel=1e-12)
    assert fit.equilibrium_angle == pytest.approx(phi_eq, rel=1e-12)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-12)


def test_spring_fit_r_squared_closed_form():
    # tau = phi + e with e orthogonal to [phi, 1]: K = 1, phi_eq = 0, R^2 = var(phi)/(var(phi)+var(e))
    phi = np.array([-1.0, 0.0, 1.0, 0.0])
    e = np.array([0.0, 1.0, 0.0, -1.0])
    fit = fit_parallel_spring(phi, phi + e)
    assert fit.stiffness == pytest.approx(1.0)
    assert fit.equilibrium_angle == pytest.approx(0.0, abs=1e-12)
    assert fit.r_squared == pytest.approx(0.5)


def test_model_hip_torque_and_paper_comparison():
    t = np.linspace(0, gait_period(HARM), 2000, endpoint=False)
    J, m, l = PENZLIN_2019_LOAD_INERTIA, PENZLIN_2019_LOAD_MASS, PENZLIN_2019_LOAD_ARM
    assert J == pytest.approx(m * l**2)
    tau = model_hip_torque(t, HARM, J, m, l)
    phi = fourier_angle(t, HARM)
    np.testing.assert_allclose(tau, J * fourier_derivatives(t, HARM, 2) + m * 9.81 * l * np.sin(phi))
    # gravity alone is almost a linear spring of m g l sinc-weighted stiffness, phi_eq ~ 0
    g_fit = fit_parallel_spring(phi, model_hip_torque(t, HARM, J, m, l) - J * fourier_derivatives(
        t, HARM, 2))
    assert 15.0 < g_fit.stiffness < m * 9.81 * l and g_fit.r_squared > 0.99
    # full pendulum torque: inertia (-omega^2 phase) cancels most of gravity's stiffness
    # (values reported, not tuned: K ~ 2.06 N m/rad, R^2 ~ 0.016 vs the paper's 30 N m/rad, 60.6 %)
    fit = fit_parallel_spring(phi, tau)
    assert fit.stiffness == pytest.approx(2.057, abs=0.01)
    assert fit.r_squared == pytest.approx(0.0163, abs=0.001)


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="same length"):
        FourierReference((0.0, 1.0), (1.0,), (0.0, 0.0))
    with pytest.raises(ValueError, match="frequencies"):
        FourierReference((-1.0,), (1.0,), (0.0,))
    with pytest.raises(ValueError, match="magnitudes"):
        FourierReference((1.0,), (np.nan,), (0.0,))
    with pytest.raises(ValueError, match="phases"):
        FourierReference((1.0,), (1.0,), ())
    with pytest.raises(ValueError, match="order"):
        fourier_derivatives(0.0, TAB, -1)
    with pytest.raises(ValueError, match="order"):
        fourier_derivatives(0.0, TAB, 1.5)
    with pytest.raises(ValueError, match="t ="):
        fourier_angle(np.inf, TAB)
    with pytest.raises(ValueError, match="table"):
        fourier_angle(0.0, "not a table")
    with pytest.raises(ValueError, match="non-zero frequency"):
        gait_period(FourierReference((0.0,), (1.0,), (0.0,)))
    with pytest.raises(ValueError, match="output_units"):
        make_hip_reference_source(TAB, output_units="grad")
    with pytest.raises(ValueError, match="same length"):
        fit_parallel_spring([0.0, 1.0], [1.0])
    with pytest.raises(ValueError, match="constant"):
        fit_parallel_spring([1.0, 1.0, 1.0], [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="K = 0"):
        fit_parallel_spring([0.0, 1.0, 2.0], [3.0, 3.0, 3.0])
    with pytest.raises(ValueError, match="finite"):
        fit_parallel_spring([0.0, np.nan], [0.0, 1.0])
    with pytest.raises(ValueError, match="at least 2"):
        fit_parallel_spring([0.0], [1.0])
    for kw in ({"inertia": 0.0}, {"m": -5.0}, {"l": np.nan}, {"g": -9.81}):
        args = {"inertia": 0.8, "m": 5.0, "l": 0.4, "g": 9.81} | kw
        with pytest.raises(ValueError, match=list(kw)[0]):
            model_hip_torque(0.0, TAB, **args)


def test_source_converts_to_autodiff_and_symbolic():
    """The source is scalar-generic: AutoDiffXd and Expression copies give the float values."""
    from pydrake.symbolic import Variable
    src = make_hip_reference_source(TAB)
    ad, sym = src.ToAutoDiffXd(), src.ToSymbolic()
    t = 0.37
    ctx = ad.CreateDefaultContext()
    ctx.SetTime(t)
    for order, name in enumerate(("angle", "angular_velocity", "angular_acceleration")):
        want = fourier_derivatives(t, PENZLIN_2019_HIP_FOURIER, order)
        got = ad.GetOutputPort(name).Eval(ctx)[0].value()
        assert abs(got - want) <= 1e-12 * (1 + abs(want))
    sctx = sym.CreateDefaultContext()
    tv = Variable("t")
    sctx.SetTime(tv)
    e = sym.GetOutputPort("angle").Eval(sctx)[0]
    assert abs(e.Evaluate({tv: t}) - fourier_derivatives(t, PENZLIN_2019_HIP_FOURIER, 0)) < 1e-12
