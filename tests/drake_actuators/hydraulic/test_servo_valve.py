import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from diagrams.cases.leal_junior_2016 import (LEAL_JUNIOR_2016_HSEA_SUPPLY_PRESSURE,
                                             LEAL_JUNIOR_2016_HSEA_VALVE_TIME_CONSTANT)
from drake_actuators.hydraulic.servo_valve import ATMOSPHERIC_PRESSURE, ServoValve, ServoValveParams
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)

PS = LEAL_JUNIOR_2016_HSEA_SUPPLY_PRESSURE
PT = ATMOSPHERIC_PRESSURE
TAU = LEAL_JUNIOR_2016_HSEA_VALVE_TIME_CONSTANT
P = ServoValveParams(time_constant=TAU, command_gain=0.1, flow_coefficient=4e-8,
                     supply_pressure=PS, tank_pressure=PT)
INPUTS = {"voltage": 3.0, "pressure_a": 4e6, "pressure_b": 2.5e6}


def _ctx(valve, xv, inputs):
    ctx = valve.CreateDefaultContext()
    ctx.SetContinuousState([xv])
    return fix_inputs(valve, ctx, inputs)


def _load_flow(valve, xv, pl):
    """Q_L = (Q_a - Q_b)/2 at spool xv, p_a - p_b = pl, p_a + p_b = Ps + Pt."""
    p = valve.params
    s = p.supply_pressure + p.tank_pressure
    ctx = _ctx(valve, xv, {"voltage": 0.0, "pressure_a": 0.5 * (s + pl), "pressure_b": 0.5 * (s - pl)})
    return 0.5 * (valve.GetOutputPort("volume_flow_a").Eval(ctx)[0]
                  - valve.GetOutputPort("volume_flow_b").Eval(ctx)[0])


def test_ports_and_sizes():
    v = ServoValve(P)
    assert [v.get_input_port(i).get_name() for i in range(3)] == ["voltage", "pressure_a", "pressure_b"]
    assert [v.get_output_port(i).get_name() for i in range(3)] == \
        ["volume_flow_a", "volume_flow_b", "spool_position"]
    assert v.num_continuous_states() == 1
    assert v.CreateDefaultContext().get_continuous_state_vector().GetAtIndex(0) == 0.0


@pytest.mark.parametrize("xv", [0.6, -0.4])
def test_steady_flow_closed_form(xv):
    v = ServoValve(P)
    pa, pb = INPUTS["pressure_a"], INPUTS["pressure_b"]
    ctx = _ctx(v, xv, INPUTS)
    kq = P.flow_coefficient
    if xv >= 0:
        qa, qb = kq * xv * np.sqrt(PS - pa), -kq * xv * np.sqrt(pb - PT)
        qs, qt = qa, -qb
    else:
        qa, qb = kq * xv * np.sqrt(pa - PT), -kq * xv * np.sqrt(PS - pb)
        qs, qt = qb, -qa
    assert v.GetOutputPort("volume_flow_a").Eval(ctx)[0] == pytest.approx(qa, rel=1e-7)
    assert v.GetOutputPort("volume_flow_b").Eval(ctx)[0] == pytest.approx(qb, rel=1e-7)
    assert v.GetOutputPort("spool_position").Eval(ctx)[0] == xv
    assert v.GetOutputPort("supply_volume_flow").Eval(ctx)[0] == pytest.approx(qs, rel=1e-7)
    loss = PS * qs - PT * qt - pa * qa - pb * qb
    # equivalently the sum over the two open edges of Q * dp, which is >= 0
    edges = (qa * (PS - pa) + (-qb) * (pb - PT)) if xv >= 0 else ((-qa) * (pa - PT) + qb * (PS - pb))
    assert loss == pytest.approx(edges, rel=1e-12)
    assert v.GetOutputPort("loss_power").Eval(ctx)[0] == pytest.approx(loss, rel=1e-6)
    assert loss > 0


def test_flow_reverses_with_pressure_difference():
    # p_a above the supply with the spool open P->A: flow goes back into the supply (signed sqrt)
    v = ServoValve(P)
    ctx = _ctx(v, 0.5, {"voltage": 0.0, "pressure_a": PS + 1e6, "pressure_b": PT})
    qa = v.GetOutputPort("volume_flow_a").Eval(ctx)[0]
    assert qa == pytest.approx(-P.flow_coefficient * 0.5 * np.sqrt(1e6), rel=1e-6)
    assert v.GetOutputPort("volume_flow_b").Eval(ctx)[0] == pytest.approx(0.0, abs=1e-12)
    # closed spool: no flow at all (zero-lapped, no leakage)
    ctx0 = _ctx(v, 0.0, INPUTS)
    assert v.GetOutputPort("volume_flow_a").Eval(ctx0)[0] == 0.0
    assert v.GetOutputPort("volume_flow_b").Eval(ctx0)[0] == 0.0


def _simulate_spool(u, t_final):
    b = DiagramBuilder()
    v = b.AddSystem(ServoValve(P))
    for name, val in (("voltage", u), ("pressure_a", 3e6), ("pressure_b", 3e6)):
        src = b.AddSystem(ConstantVectorSource([val]))
        b.Connect(src.get_output_port(), v.GetInputPort(name))
    log = b.AddSystem(VectorLogSink(1))
    b.Connect(v.GetOutputPort("spool_position"), log.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-9)
    sim.AdvanceTo(t_final)
    lg = log.FindLog(sim.get_context())
    return lg.sample_times(), lg.data()[0]


def test_spool_first_order_and_saturation():
    # unsaturated: xv = g u (1 - exp(-t/tau))
    t, xv = _simulate_spool(5.0, 5 * TAU)
    np.testing.assert_allclose(xv, 0.5 * (1 - np.exp(-t / TAU)), atol=1e-6)
    # saturated command (g u = 10): the spool goes to 1 with the same time constant, never beyond
    t, xv = _simulate_spool(100.0, 8 * TAU)
    np.testing.assert_allclose(xv, 1 - np.exp(-t / TAU), atol=1e-6)
    assert xv.max() <= 1.0
    v = ServoValve(P)
    ctx = _ctx(v, 0.0, {"voltage": 100.0, "pressure_a": 3e6, "pressure_b": 3e6})
    assert v.EvalTimeDerivatives(ctx).CopyToVector()[0] == pytest.approx(1.0 / TAU)
    ctx = _ctx(v, 0.2, {"voltage": -100.0, "pressure_a": 3e6, "pressure_b": 3e6})
    assert v.EvalTimeDerivatives(ctx).CopyToVector()[0] == pytest.approx(-1.2 / TAU)


@pytest.mark.parametrize("load_pressure", [0.0, 2e6, -3e6])
def test_from_linear_gain_reproduces_gain(load_pressure):
    k = 2.5e-6   # m^3/s per V
    p = ServoValveParams.from_linear_gain(k, TAU, PS, PT, load_pressure=load_pressure)
    assert p.flow_gain(load_pressure) == pytest.approx(k, rel=1e-12)
    # closed form g Kq sqrt((Ps - Pt - pL)/2), regularisation negligible here
    assert k == pytest.approx(p.command_gain * p.flow_coefficient
                              * np.sqrt((PS - PT - load_pressure) / 2), rel=1e-7)
    # finite difference of the system's load flow, spool at its steady state xv = g u
    v = ServoValve(p)
    h = 1e-4   # V
    xv = p.command_gain * h
    fd = (_load_flow(v, xv, load_pressure) - _load_flow(v, 0.0, load_pressure)) / h
    assert fd == pytest.approx(k, rel=1e-9)
    if load_pressure == 0.0:   # symmetric: the negative side has the same slope
        fdm = (_load_flow(v, 0.0, 0.0) - _load_flow(v, -xv, 0.0)) / h
        assert fdm == pytest.approx(k, rel=1e-9)


@pytest.mark.parametrize("xv,pl", [(0.5, 0.0), (0.3, 2e6), (-0.7, 1e6), (0.0, 1e6)])
def test_pressure_flow_coefficient_fd_and_closed_form(xv, pl):
    v = ServoValve(P)
    h = 1e2
    fd = -(_load_flow(v, xv, pl + h) - _load_flow(v, xv, pl - h)) / (2 * h)
    kc = P.pressure_flow_coefficient(pl, xv)
    assert kc == pytest.approx(fd, rel=1e-6, abs=1e-20)
    closed = P.flow_coefficient * abs(xv) / (4 * np.sqrt((PS - PT - np.sign(xv) * pl) / 2))
    assert kc == pytest.approx(closed, rel=1e-6, abs=1e-20)


def test_conversion_feedthrough_linearization():
    v = ServoValve(P)
    ad, sym = check_scalar_conversion(v, INPUTS, x=[0.3])
    check_scalar_conversion(v, INPUTS, x=[-0.3])
    check_feedthrough(v, {("pressure_a", "volume_flow_a"): True,
                          ("pressure_b", "volume_flow_b"): True,
                          ("voltage", "volume_flow_a"): False,
                          ("voltage", "volume_flow_b"): False,
                          ("voltage", "spool_position"): False,
                          ("pressure_a", "spool_position"): False,
                          ("pressure_a", "loss_power"): True})
    # symbolic outputs evaluate to the float ones
    ctx = _ctx(v, 0.3, INPUTS)
    ctx_s = sym.CreateDefaultContext()
    ctx_s.SetContinuousState([0.3])
    for name, val in INPUTS.items():
        sym.GetInputPort(name).FixValue(ctx_s, [val])
    for name in ("volume_flow_a", "volume_flow_b", "loss_power"):
        assert sym.GetOutputPort(name).Eval(ctx_s)[0].Evaluate() == \
            pytest.approx(v.GetOutputPort(name).Eval(ctx)[0], rel=1e-12)
    lin = check_linearization_fd(v, INPUTS, [0.3], "pressure_a", "volume_flow_a")
    assert lin.D()[0, 0] < 0   # higher chamber pressure, less inflow
    lin = check_linearization_fd(v, INPUTS, [-0.2], "voltage", "volume_flow_a")
    assert lin.A()[0, 0] == pytest.approx(-1 / TAU)
    assert lin.B()[0, 0] == pytest.approx(P.command_gain / TAU)


@pytest.mark.parametrize("field,value", [("time_constant", 0.0), ("command_gain", -1.0),
                                         ("flow_coefficient", 0.0), ("supply_pressure", -1.0),
                                         ("tank_pressure", -1.0), ("tank_pressure", PS),
                                         ("regularisation_pressure", 0.0),
                                         ("flow_coefficient", float("nan"))])
def test_bad_parameters_name_the_field(field, value):
    kwargs = dict(time_constant=TAU, command_gain=0.1, flow_coefficient=4e-8, supply_pressure=PS,
                  tank_pressure=PT, regularisation_pressure=1e3)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        ServoValveParams(**kwargs)


def test_bad_linear_gain_arguments():
    with pytest.raises(ValueError, match="flow_gain"):
        ServoValveParams.from_linear_gain(0.0, TAU, PS)
    with pytest.raises(ValueError, match="load_pressure"):
        ServoValveParams.from_linear_gain(1e-6, TAU, PS, load_pressure=PS)
    with pytest.raises(ValueError, match="xv"):
        P.pressure_flow_coefficient(0.0, 1.5)
    with pytest.raises(TypeError):
        ServoValve(object())
