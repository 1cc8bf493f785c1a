import dataclasses

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd

from diagrams.cases import arm_safety as case
from drake_actuators.pneumatic.valve import (ProportionalValve,
                                             critical_pressure_ratio,
                                             flow_function, ideal_gas_coefficients,
                                             valve_mass_flow)
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)

P = case.VALVE
C1_IDEAL, C2_IDEAL = ideal_gas_coefficients(1.4, 287.0)
IDEAL = dataclasses.replace(P, sonic_coefficient=C1_IDEAL, subsonic_coefficient=C2_IDEAL)


def test_critical_ratio_and_ideal_gas_coefficients_match_section_6_1():
    assert critical_pressure_ratio(1.4) == pytest.approx((2 / 2.4) ** 3.5, rel=1e-15)
    assert critical_pressure_ratio(1.4) == pytest.approx(0.528282, abs=1e-6)
    # C1 = sqrt(k/R (2/(k+1))^((k+1)/(k-1))), C2 = sqrt(2k/(R(k-1))): the paper's 0.0404, 0.156
    assert C1_IDEAL == pytest.approx(np.sqrt(1.4 / 287 * (2 / 2.4) ** 6), rel=1e-14)
    assert C2_IDEAL == pytest.approx(np.sqrt(2.8 / (287 * 0.4)), rel=1e-14)
    assert P.sonic_coefficient == pytest.approx(C1_IDEAL, rel=6e-4)
    assert P.subsonic_coefficient == pytest.approx(C2_IDEAL, rel=1.2e-3)


def test_choked_flow_continuous_at_the_critical_ratio():
    pcr = critical_pressure_ratio(1.4)
    pu = P.supply_pressure
    for params, tol in [(IDEAL, 1e-6), (P, 1e-3)]:
        below = flow_function(pu, pu * pcr * (1 - 1e-12), params)
        above = flow_function(pu, pu * pcr * (1 + 1e-12), params)
        assert above == pytest.approx(below, rel=tol)
    # ideal gas: the sonic flow is the maximum of the subsonic expression (at r = P_cr)
    r = np.linspace(0.3, 0.999, 2000)
    k = 1.4
    sub = C2_IDEAL * r ** (1 / k) * np.sqrt(1 - r ** ((k - 1) / k))
    assert r[np.argmax(sub)] == pytest.approx(pcr, abs=1e-3)
    assert sub.max() == pytest.approx(C1_IDEAL, rel=1e-6)
    # choked branch closed form: C1 Cf P_u / sqrt(T), independent of P_d
    for pd in [0.1 * pu, 0.3 * pu, 0.5 * pu]:
        assert flow_function(pu, pd, P) == pytest.approx(
            0.0404 * 0.539 * pu / np.sqrt(P.temperature), rel=1e-14)


def test_zero_flow_at_equal_pressures_and_subsonic_closed_form():
    for p in [2e5, 3.5e5, 6e5]:
        assert flow_function(p, p, P) == 0.0
    assert valve_mass_flow(10.0, P.supply_pressure, P) == 0.0
    assert valve_mass_flow(-10.0, P.atmospheric_pressure, P) == 0.0
    assert valve_mass_flow(0.0, 3e5, P) == 0.0
    # subsonic branch (regularisation w = 1e-4 negligible at r = 0.8)
    pu, pd, k = 6e5, 4.8e5, 1.4
    r = pd / pu
    mu = 0.156 * 0.539 * pu / np.sqrt(293.15) * r ** (1 / k) * np.sqrt(1 - r ** ((k - 1) / k))
    assert flow_function(pu, pd, P) == pytest.approx(mu, rel=1e-6)


def test_direction_from_the_command_and_saturation():
    p = 3.5e5
    m_in = valve_mass_flow(4.0, p, P)
    assert m_in == pytest.approx(4.0 * 2e-6 * flow_function(P.supply_pressure, p, P), rel=1e-14)
    m_out = valve_mass_flow(-4.0, p, P)
    assert m_out == pytest.approx(-4.0 * 2e-6 * flow_function(p, P.atmospheric_pressure, P),
                                  rel=1e-14)
    assert m_in > 0 > m_out
    assert valve_mass_flow(25.0, p, P) == valve_mass_flow(10.0, p, P)
    assert valve_mass_flow(-25.0, p, P) == valve_mass_flow(-10.0, p, P)
    # at most the choked flow from the supply
    assert valve_mass_flow(10.0, 1.2e5, P) == pytest.approx(P.max_mass_flow(), rel=1e-14)


def test_flow_differentiable_at_equal_pressure_and_reverses_beyond():
    pd = AutoDiffXd(P.supply_pressure, np.array([1.0]))
    mu = flow_function(P.supply_pressure, pd, P)
    assert mu.value() == 0.0 and np.isfinite(mu.derivatives()[0]) and mu.derivatives()[0] < 0
    assert flow_function(6e5, 6.1e5, P) < 0     # chamber above supply: flows back
    assert np.isfinite(flow_function(6e5, 6.1e5, P))


def test_system_ports_conversion_feedthrough_linearization():
    s = ProportionalValve(P)
    assert [s.get_input_port(i).get_name() for i in range(2)] == ["voltage", "pressure"]
    assert [s.get_output_port(i).get_name() for i in range(2)] == ["mass_flow", "orifice_area"]
    inputs = {"voltage": 3.0, "pressure": 4.2e5}
    ctx = fix_inputs(s, s.CreateDefaultContext(), inputs)
    assert s.GetOutputPort("mass_flow").Eval(ctx)[0] == pytest.approx(
        valve_mass_flow(3.0, 4.2e5, P), rel=1e-15)
    assert s.GetOutputPort("orifice_area").Eval(ctx)[0] == pytest.approx(6e-6)
    check_scalar_conversion(s, inputs)
    check_scalar_conversion(s, {"voltage": -3.0, "pressure": 1.5e5})
    check_feedthrough(s, {("voltage", "mass_flow"): True, ("pressure", "mass_flow"): True,
                          ("pressure", "orifice_area"): False})
    check_linearization_fd(s, inputs, None, "pressure", "mass_flow")
    check_linearization_fd(s, inputs, None, "voltage", "mass_flow")


@pytest.mark.parametrize("field,value", [("area_gain", 0.0), ("discharge_coefficient", 1.5),
                                         ("supply_pressure", 0.5e5), ("heat_capacity_ratio", 1.0),
                                         ("temperature", -1.0), ("max_voltage", 0.0)])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(P, **{field: value})
