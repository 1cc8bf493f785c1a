"""SeriesSpringWithStops (+-8 mm, 58 kN/m) and LinearEndStops."""

import dataclasses

import pytest

from diagrams.cases.prehydra import PREHYDRA_SERIES_SPRING
from drake_actuators.mechanical.series_spring import (LinearEndStopParams, LinearEndStops,
                                                      SeriesSpringWithStops)
from tests.conformity import (check_feedthrough, check_linearization_fd, check_scalar_conversion,
                              fix_inputs)

P = PREHYDRA_SERIES_SPRING


def _out(s, xa, xb, va=0.0, vb=0.0):
    ctx = fix_inputs(s, s.CreateDefaultContext(), {"position_a": xa, "velocity_a": va,
                                                  "position_b": xb, "velocity_b": vb})
    return {s.get_output_port(i).get_name(): s.get_output_port(i).Eval(ctx)[0]
            for i in range(s.num_output_ports())}


def test_linear_inside_the_stroke_and_464_N_at_the_stop():
    s = SeriesSpringWithStops(P)
    o = _out(s, 0.105, 0.100)            # rod 5 mm ahead: compression, pushes the load
    assert o["force_b"] == pytest.approx(58e3 * 0.005)
    assert o["in_stop"] == 0.0
    assert P.max_spring_force == pytest.approx(464.0)
    o = _out(s, 0.110, 0.100)            # 10 mm: 2 mm into the stop
    assert o["force_b"] == pytest.approx(58e3 * 0.010 + 5.8e6 * 0.002)
    assert o["in_stop"] == 1.0
    o = _out(s, 0.090, 0.100)            # pulling, 10 mm
    assert o["force_b"] == pytest.approx(-(58e3 * 0.010 + 5.8e6 * 0.002))


def test_power_balance():
    s = SeriesSpringWithStops(P)
    h = 1e-8
    for xa, xb, va, vb in ((0.0, 0.004, 0.1, -0.2), (0.0, 0.0095, -0.1, 0.3), (0.0, -0.009, 0.2, 0.0)):
        o = _out(s, xa, xb, va, vb)
        e = lambda t: _out(s, xa + va * t, xb + vb * t)["stored_energy"]
        de = (e(h) - e(-h)) / (2 * h)
        # power into the element = f_a v_a + f_b v_b with the forces the flanges exert on it
        supplied = -(o["force"] * va + o["force_b"] * vb)
        assert de + o["loss_power"] == pytest.approx(supplied, rel=1e-5, abs=1e-9)


def test_end_stops():
    p = LinearEndStopParams(lower=0.0, upper=0.15, stiffness=1e6, damping=100.0)
    s = LinearEndStops(p)
    f = lambda x, v: fix_inputs(s, s.CreateDefaultContext(), {"position": x, "velocity": v})
    assert s.GetOutputPort("force").Eval(f(0.05, 1.0))[0] == 0.0
    assert s.GetOutputPort("force").Eval(f(-0.001, -0.1))[0] == pytest.approx(1e3 + 10.0)
    assert s.GetOutputPort("force").Eval(f(0.152, 0.0))[0] == pytest.approx(-2e3)
    with pytest.raises(ValueError, match="lower"):
        LinearEndStopParams(lower=0.2, upper=0.1, stiffness=1.0)
    check_scalar_conversion(s, {"position": -0.001, "velocity": -0.1})
    check_linearization_fd(s, {"position": -0.001, "velocity": -0.1}, None, "position", "force")


def test_conformity():
    s = SeriesSpringWithStops(P)
    inputs = {"position_a": 0.0, "velocity_a": 0.1, "position_b": 0.003, "velocity_b": -0.1}
    check_scalar_conversion(s, inputs)
    check_feedthrough(s, {("position_a", "force_b"): True, ("velocity_b", "stored_energy"): False})
    lin = check_linearization_fd(s, inputs, None, "position_b", "force_b")
    assert lin.D()[0, 0] == pytest.approx(-58e3)


@pytest.mark.parametrize("field,value", [("stiffness", 0.0), ("stroke", -0.001),
                                         ("stop_stiffness", float("nan")), ("damping", -1.0)])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(P, **{field: value})
