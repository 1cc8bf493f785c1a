import numpy as np
import pytest

from drake_actuators.mechanical.spring_damper import SpringDamper, SpringDamperParams
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)

P = SpringDamperParams(stiffness=3.27e4, damping=0.8)
INPUTS = {"position_a": 0.01, "velocity_a": 0.2, "position_b": 0.004, "velocity_b": -0.1}


def test_ports_and_sizes():
    s = SpringDamper(P)
    assert [s.get_input_port(i).get_name() for i in range(4)] == \
        ["position_a", "velocity_a", "position_b", "velocity_b"]
    for name in ["force", "force_b", "deflection", "stored_energy", "loss_power"]:
        assert s.GetOutputPort(name).size() == 1


def test_static_force_closed_form():
    s = SpringDamper(P)
    ctx = fix_inputs(s, s.CreateDefaultContext(), INPUTS)
    f = P.stiffness * (0.004 - 0.01) + P.damping * (-0.1 - 0.2)
    assert s.GetOutputPort("force").Eval(ctx)[0] == pytest.approx(f, rel=1e-14)
    assert s.GetOutputPort("force_b").Eval(ctx)[0] == pytest.approx(-f, rel=1e-14)
    assert s.GetOutputPort("stored_energy").Eval(ctx)[0] == pytest.approx(0.5 * P.stiffness * 0.006 ** 2)
    assert s.GetOutputPort("loss_power").Eval(ctx)[0] == pytest.approx(P.damping * 0.3 ** 2)


def test_conversion_feedthrough_linearization():
    s = SpringDamper(P)
    check_scalar_conversion(s, INPUTS)
    check_feedthrough(s, {("position_a", "force"): True, ("velocity_b", "force_b"): True})
    lin = check_linearization_fd(s, INPUTS, None, "position_a", "force")
    assert lin.D()[0, 0] == pytest.approx(-P.stiffness)


@pytest.mark.parametrize("field,value", [("stiffness", 0.0), ("stiffness", -1.0),
                                         ("damping", -0.1), ("free_offset", float("nan"))])
def test_bad_parameters_name_the_field(field, value):
    kwargs = dict(stiffness=1.0, damping=0.0, free_offset=0.0)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        SpringDamperParams(**kwargs)


def test_port_orders_and_type_check_unchanged_by_shared_implementation():
    s = SpringDamper(P)
    assert [s.get_input_port(i).get_name() for i in range(s.num_input_ports())] == \
        ["position_a", "velocity_a", "position_b", "velocity_b"]
    assert [s.get_output_port(i).get_name() for i in range(s.num_output_ports())] == \
        ["force", "force_b", "deflection", "stored_energy", "loss_power"]
    ctx = fix_inputs(s, s.CreateDefaultContext(), INPUTS)
    assert s.tension(ctx) == s.GetOutputPort("force").Eval(ctx)[0]
    assert s.ToAutoDiffXd().params == P
    with pytest.raises(TypeError, match="SpringDamper: params must be SpringDamperParams"):
        SpringDamper(1.0)
