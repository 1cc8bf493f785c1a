import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from diagrams.cases import arm_safety as case
from drake_actuators.sensors.encoder import QuantizingEncoder
from drake_actuators.sensors.encoder import quantize_angle as _quantize

E = case.ENCODER


def quantize_angle(theta):
    return _quantize(theta, E.counts_per_revolution)


Q = 2 * np.pi / 80000


def test_quantization_is_round_not_floor():
    assert E.resolution == pytest.approx(Q)
    assert quantize_angle(0.49 * Q) == 0.0
    assert quantize_angle(0.51 * Q) == pytest.approx(Q)
    assert quantize_angle(-0.51 * Q) == pytest.approx(-Q)
    x = np.random.default_rng(1).uniform(-7, 7, 10000)
    err = quantize_angle(x) - x
    assert np.max(np.abs(err)) <= Q / 2 + 1e-15
    assert abs(np.mean(err)) < 0.02 * Q          # unbiased (floor would give -Q/2)
    assert np.allclose(quantize_angle(x) / Q, np.round(quantize_angle(x) / Q))


def test_stateless_and_held_forms():
    s = QuantizingEncoder(E)
    c = s.CreateDefaultContext()
    s.get_input_port(0).FixValue(c, [1.257])
    assert s.get_output_port(0).Eval(c)[0] == pytest.approx(quantize_angle(1.257))
    b = DiagramBuilder()
    src = b.AddSystem(ConstantVectorSource([0.3]))
    e = b.AddSystem(QuantizingEncoder(E, sample_period=1e-3, initial_angle=0.0))
    b.Connect(src.get_output_port(), e.get_input_port(0))
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    ec = e.GetMyContextFromRoot(ctx)
    assert e.get_output_port(0).Eval(ec)[0] == 0.0
    sim.AdvanceTo(0.0005)
    assert e.get_output_port(0).Eval(ec)[0] == pytest.approx(quantize_angle(0.3))
    with pytest.raises(ValueError, match="sample_period"):
        QuantizingEncoder(E, sample_period=0.0)


def test_scalar_conversion_passes_the_angle_through():
    """For AutoDiffXd/Expression the quantizer is its small-signal model, the identity (round()
    has zero derivative almost everywhere and no symbolic form)."""
    from pydrake.autodiffutils import AutoDiffXd
    from pydrake.symbolic import Expression, Variable
    s = QuantizingEncoder(E)
    ad = s.ToAutoDiffXd()
    c = ad.CreateDefaultContext()
    ad.get_input_port(0).FixValue(c, [AutoDiffXd(0.3 + 0.4 * Q, np.array([1.0]))])
    y = ad.get_output_port(0).Eval(c)[0]
    assert y.value() == pytest.approx(0.3 + 0.4 * Q, rel=0, abs=1e-15)
    np.testing.assert_allclose(y.derivatives(), [1.0])
    sym = s.ToSymbolic()
    cs = sym.CreateDefaultContext()
    x = Variable("x")
    sym.get_input_port(0).FixValue(cs, [Expression(x)])
    assert sym.get_output_port(0).Eval(cs)[0].EqualTo(Expression(x))


def test_compiled_form_quantizes_in_its_symbolic_form():
    """compiled_form() (what compile_diagram fuses) gives the float law in Expression form."""
    from pydrake.symbolic import Expression
    s = QuantizingEncoder(E)
    sym = s.compiled_form().ToSymbolic()
    cs = sym.CreateDefaultContext()
    for theta in (0.3 + 0.4 * Q, 0.3 + 0.6 * Q, -0.3 - 0.4 * Q, -0.3 - 0.6 * Q, 2.5 * Q, -2.5 * Q,
                  0.0, 1.257):
        sym.get_input_port(0).FixValue(cs, [Expression(theta)])
        got = sym.get_output_port(0).Eval(cs)[0].Evaluate()
        assert got == quantize_angle(theta), theta
    with pytest.raises(TypeError, match="exact_symbolic"):
        QuantizingEncoder(E, exact_symbolic="yes")
