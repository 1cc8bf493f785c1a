import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression, Variable

from drake_actuators.sensors.power import HydraulicPower, ShaftPower
from tests.conformity import check_feedthrough, check_scalar_conversion, fix_inputs


def _eval(system, inputs):
    c = system.CreateDefaultContext()
    fix_inputs(system, c, inputs)
    return system.GetOutputPort("power").Eval(c)[0]


def test_shaft_power_is_torque_times_speed():
    assert _eval(ShaftPower(), {"torque": 2.5, "angular_velocity": -4.0}) == -10.0
    s = ShaftPower()
    check_scalar_conversion(s, {"torque": 2.5, "angular_velocity": -4.0})
    check_feedthrough(s, {("torque", "power"): True, ("angular_velocity", "power"): True})
    ad = s.ToAutoDiffXd()
    c = ad.CreateDefaultContext()
    ad.GetInputPort("torque").FixValue(c, [AutoDiffXd(2.5, np.array([1.0, 0.0]))])
    ad.GetInputPort("angular_velocity").FixValue(c, [AutoDiffXd(-4.0, np.array([0.0, 1.0]))])
    y = ad.GetOutputPort("power").Eval(c)[0]
    assert y.value() == -10.0
    np.testing.assert_array_equal(y.derivatives(), [-4.0, 2.5])   # d(tau w) = w dtau + tau dw
    sym = s.ToSymbolic()
    c = sym.CreateDefaultContext()
    t, w = Variable("t"), Variable("w")
    sym.GetInputPort("torque").FixValue(c, [Expression(t)])
    sym.GetInputPort("angular_velocity").FixValue(c, [Expression(w)])
    assert sym.GetOutputPort("power").Eval(c)[0].EqualTo(t * w)


def test_hydraulic_power_sums_both_chambers():
    ins = {"pressure_a": 2e6, "volume_flow_a": 1e-5, "pressure_b": 5e5, "volume_flow_b": -2e-5}
    assert _eval(HydraulicPower(), ins) == pytest.approx(2e6 * 1e-5 - 5e5 * 2e-5, rel=1e-15)
    assert _eval(HydraulicPower(), ins) == pytest.approx(10.0, rel=1e-15)
    h = HydraulicPower()
    check_scalar_conversion(h, ins)
    check_feedthrough(h, {(n, "power"): True for n in ins})
