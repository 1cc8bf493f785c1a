import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from diagrams.cases import arm_safety as case
from drake_actuators.sensors.pressure import PressureSensor, PressureSensorParams, uniform_hash
from tests.conformity import check_feedthrough, check_scalar_conversion, fix_inputs

P_TRUE = [3.5e5, 4.2e5]


def _run(seed, t_final=0.5, params=case.PRESSURE_SENSOR):
    b = DiagramBuilder()
    src = b.AddSystem(ConstantVectorSource(P_TRUE))
    s = b.AddSystem(PressureSensor(params))
    b.Connect(src.get_output_port(), s.GetInputPort("pressure"))
    log = b.AddSystem(VectorLogSink(2, publish_period=params.sample_period))
    b.Connect(s.GetOutputPort("pressure"), log.get_input_port())
    d = b.Build()
    ctx = d.CreateDefaultContext()
    s.set_seed(s.GetMyMutableContextFromRoot(ctx), seed)
    sim = Simulator(d, ctx)
    sim.AdvanceTo(t_final)
    return log.FindLog(sim.get_context()).data()


def test_noise_within_a_tenth_of_a_percent_and_uniform():
    y = _run(seed=7, t_final=2.0)[:, 1:]           # drop the noiseless t = 0 publish
    rel = y / np.array(P_TRUE)[:, None] - 1.0
    assert np.all(np.abs(rel) <= 1e-3)
    assert rel.shape[1] >= 1999
    # uniform on [-1e-3, 1e-3]: mean 0 (std err 1.3e-5), std 1e-3/sqrt(3), extremes near the edges
    for ch in rel:
        assert abs(ch.mean()) < 6e-5
        assert ch.std() == pytest.approx(1e-3 / np.sqrt(3), rel=0.05)
        assert ch.max() > 0.99e-3 and ch.min() < -0.99e-3
    assert abs(np.corrcoef(rel[0], rel[1])[0, 1]) < 0.1       # channels independent


def test_reproducible_with_the_seed():
    a = _run(seed=3)
    np.testing.assert_array_equal(a, _run(seed=3))
    assert not np.array_equal(a, _run(seed=4))
    assert uniform_hash(3, 10, 1) == uniform_hash(3, 10, 1)
    assert 0.0 <= uniform_hash(0, 0, 0) < 1.0


def test_default_seed_from_params_and_sample_and_hold_timing():
    params = PressureSensorParams(size=2, relative_noise=1e-3, sample_period=1e-3, seed=11)
    s = PressureSensor(params)
    ctx = s.CreateDefaultContext()
    fix_inputs(s, ctx, {"pressure": P_TRUE})
    np.testing.assert_array_equal(s.GetOutputPort("pressure").Eval(ctx), P_TRUE)  # before t = 0
    sim = Simulator(s, ctx)
    sim.AdvanceTo(2.5e-3)                           # updates at t = 0, 1, 2 ms -> sample k = 2
    n = s.noise(11, 2)
    np.testing.assert_allclose(s.GetOutputPort("relative_noise").Eval(ctx), n, rtol=0, atol=0)
    np.testing.assert_allclose(s.GetOutputPort("pressure").Eval(ctx),
                               np.array(P_TRUE) * (1 + n), rtol=1e-15)


def test_conversion_and_feedthrough():
    s = PressureSensor(case.PRESSURE_SENSOR)
    check_scalar_conversion(s, {"pressure": P_TRUE})
    check_feedthrough(s, {("pressure", "pressure"): True, ("pressure", "relative_noise"): False})


@pytest.mark.parametrize("field,value", [("size", 0), ("relative_noise", -1e-3),
                                         ("sample_period", 0.0), ("seed", -1)])
def test_bad_parameters_name_the_field(field, value):
    kwargs = dict(size=2, relative_noise=1e-3, sample_period=1e-3, seed=0)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        PressureSensorParams(**kwargs)
