import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize, VectorLogSink

from diagrams.ports import connect
from diagrams.cases.leal_junior_2016 import (HSEA_ASSUMPTIONS, LEAL_JUNIOR_2016_HSEA_AREA,
                                             LEAL_JUNIOR_2016_HSEA_BULK_MODULUS,
                                             LEAL_JUNIOR_2016_HSEA_CYLINDER,
                                             LEAL_JUNIOR_2016_HSEA_FLUID_VOLUME,
                                             LEAL_JUNIOR_2016_HSEA_SUPPLY_PRESSURE,
                                             LEAL_JUNIOR_2016_HSEA_VALVE_TIME_CONSTANT)
from drake_actuators.hydraulic.cylinder import HydraulicCylinder, HydraulicCylinderParams
from drake_actuators.hydraulic.servo_valve import ATMOSPHERIC_PRESSURE, ServoValve, ServoValveParams
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs, numeric_jacobians)

BETA = 1.23e9
# asymmetric single-rod cylinder, 25 mm bore, 12 mm rod
P = HydraulicCylinderParams(area_a=4.91e-4, area_b=3.78e-4, bulk_modulus=BETA,
                            chamber_volume_a=2.0e-5, chamber_volume_b=1.5e-5, stroke=0.06,
                            leakage_coefficient=1e-12, minimum_pressure=2e3,
                            initial_pressure_a=3e6, initial_pressure_b=2e6)
INPUTS = {"volume_flow_a": 2e-5, "volume_flow_b": -1e-5, "position": 0.01, "velocity": 0.05}
PS = LEAL_JUNIOR_2016_HSEA_SUPPLY_PRESSURE
PT = ATMOSPHERIC_PRESSURE
#: Table 3's leakage: the adopted reading and the per-kPa alternative (the case's data).
LEAKAGE = HSEA_ASSUMPTIONS["leakage_coefficient_m3_per_s_pa"]


def _simulate(params, inputs, t_final, x0=None, log=("pressure_a", "pressure_b"), accuracy=1e-9):
    b = DiagramBuilder()
    cyl = b.AddSystem(HydraulicCylinder(params))
    for name, val in inputs.items():
        src = b.AddSystem(ConstantVectorSource([val]))
        b.Connect(src.get_output_port(), cyl.GetInputPort(name))
    logs = {}
    for name in log:
        lg = b.AddSystem(VectorLogSink(1))
        b.Connect(cyl.GetOutputPort(name), lg.get_input_port())
        logs[name] = lg
    d = b.Build()
    sim = Simulator(d)
    if x0 is not None:
        cyl.GetMyMutableContextFromRoot(sim.get_mutable_context()).SetContinuousState(x0)
    sim.get_mutable_integrator().set_target_accuracy(accuracy)
    sim.AdvanceTo(t_final)
    out = {}
    for name, lg in logs.items():
        data = lg.FindLog(sim.get_context())
        out["t"] = data.sample_times()
        out[name] = data.data()[0]
    return out


def test_ports_and_default_state():
    c = HydraulicCylinder(P)
    assert [c.get_input_port(i).get_name() for i in range(4)] == \
        ["volume_flow_a", "volume_flow_b", "position", "velocity"]
    assert [c.get_output_port(i).get_name() for i in range(6)] == \
        ["pressure_a", "pressure_b", "force", "load_pressure", "stored_energy", "loss_power"]
    ctx = fix_inputs(c, c.CreateDefaultContext(), INPUTS)
    np.testing.assert_array_equal(ctx.get_continuous_state_vector().CopyToVector(), [3e6, 2e6])
    assert c.GetOutputPort("force").Eval(ctx)[0] == pytest.approx(4.91e-4 * 3e6 - 3.78e-4 * 2e6)
    assert c.GetOutputPort("load_pressure").Eval(ctx)[0] == pytest.approx(1e6)
    assert c.GetOutputPort("loss_power").Eval(ctx)[0] == pytest.approx(1e-12 * 1e12)
    assert c.GetOutputPort("stored_energy").Eval(ctx)[0] == 0.0


def test_derivative_closed_form():
    c = HydraulicCylinder(P)
    ctx = fix_inputs(c, c.CreateDefaultContext(), INPUTS)
    pa, pb = 3.5e6, 1.0e6
    ctx.SetContinuousState([pa, pb])
    x, v = INPUTS["position"], INPUTS["velocity"]
    va, vb = 2.0e-5 + 4.91e-4 * x, 1.5e-5 - 3.78e-4 * x
    leak = 1e-12 * (pa - pb)
    want = [BETA / va * (2e-5 - 4.91e-4 * v - leak), BETA / vb * (-1e-5 + 3.78e-4 * v + leak)]
    np.testing.assert_allclose(c.EvalTimeDerivatives(ctx).CopyToVector(), want, rtol=1e-13)
    e = (va * 0.5e6 ** 2 + vb * 1.0e6 ** 2) / (2 * BETA)
    assert c.GetOutputPort("stored_energy").Eval(ctx)[0] == pytest.approx(e, rel=1e-13)


def test_pressure_build_up_rate_blocked_piston():
    # blocked piston, constant inflow into a: dp_a/dt = beta Q / V_a (linear ramp), b unchanged
    p = HydraulicCylinderParams(area_a=4.91e-4, area_b=3.78e-4, bulk_modulus=BETA,
                                chamber_volume_a=2.0e-5, chamber_volume_b=1.5e-5, stroke=0.06,
                                initial_pressure_a=1e6, initial_pressure_b=1e6)
    q, x = 1e-6, -0.01
    va = 2.0e-5 + 4.91e-4 * x
    out = _simulate(p, {"volume_flow_a": q, "volume_flow_b": 0.0, "position": x, "velocity": 0.0},
                    2e-3, log=("pressure_a", "pressure_b", "stored_energy"))
    t = out["t"]
    np.testing.assert_allclose(out["pressure_a"], 1e6 + BETA * q / va * t, rtol=1e-10)
    np.testing.assert_allclose(out["pressure_b"], 1e6, rtol=1e-14)
    # energy: the flow work int (p - p_ref) Q dt = beta Q^2 t^2 / (2 V) equals V/(2 beta) dp^2
    dp = BETA * q / va * t[-1]
    assert out["stored_energy"][-1] == pytest.approx(va * dp ** 2 / (2 * BETA), rel=1e-9)
    assert out["stored_energy"][-1] == pytest.approx(BETA * q ** 2 * t[-1] ** 2 / (2 * va), rel=1e-9)


def test_compression_by_the_piston_stores_the_compression_work():
    # blocked chamber a (no flow) compressed by the piston: p_a - p0 = beta ln(V0/V) exactly;
    # stored (linear-compliance) energy V/(2 beta) dp^2 vs the work -int (p - p0) dV
    # = beta V0 (1 - u + u ln u), u = V/V0: equal to O(dp / beta)
    p = HydraulicCylinderParams(area_a=4.91e-4, area_b=4.91e-4, bulk_modulus=BETA,
                                chamber_volume_a=1.3e-5, chamber_volume_b=1.3e-5, stroke=0.05,
                                initial_pressure_a=2e5, initial_pressure_b=2e5)
    vel, t_final = -0.2, 2e-4   # 40 um of travel
    # position input constant at the end point: the volume and the chamber ODE are evaluated with
    # V(t) = V0 + A vel t, which needs a time-varying position, so integrate in closed form instead
    c = HydraulicCylinder(p)
    ctx = c.CreateDefaultContext()
    t = np.linspace(0.0, t_final, 401)
    # explicit check of the ODE along the trajectory: dp/dt from the system = d/dt(beta ln(V0/V))
    v0 = p.chamber_volume_a
    for ti in t[::50]:
        x = vel * ti
        vol = v0 + p.area_a * x
        fix_inputs(c, ctx, {"volume_flow_a": 0.0, "volume_flow_b": 0.0, "position": x,
                            "velocity": vel})
        ctx.SetContinuousState([2e5 + BETA * np.log(v0 / vol), 2e5 - BETA * np.log(v0 / (2 * v0 - vol))])
        dpa = c.EvalTimeDerivatives(ctx).CopyToVector()[0]
        assert dpa == pytest.approx(-BETA * p.area_a * vel / vol, rel=1e-12)
    u = (v0 + p.area_a * vel * t_final) / v0
    dp = -BETA * np.log(u)
    work = BETA * v0 * (1 - u + u * np.log(u))
    fix_inputs(c, ctx, {"volume_flow_a": 0.0, "volume_flow_b": 0.0, "position": vel * t_final,
                        "velocity": vel})
    ctx.SetContinuousState([2e5 + dp, 2e5])
    e = c.GetOutputPort("stored_energy").Eval(ctx)[0]
    assert e == pytest.approx(u * v0 * dp ** 2 / (2 * BETA), rel=1e-12)
    assert e == pytest.approx(work, rel=dp / BETA)
    assert dp > 1e6


def test_leakage_decay_time_constant_and_energy_balance():
    # blocked piston, no flow: p_L decays with tau = 1 / (Cl beta (1/V_a + 1/V_b)),
    # V_a p_a + V_b p_b is conserved, and the stored energy is dissipated as Cl p_L^2
    cl = 2e-12
    p = HydraulicCylinderParams(area_a=4.91e-4, area_b=3.78e-4, bulk_modulus=BETA,
                                chamber_volume_a=2.0e-5, chamber_volume_b=1.5e-5, stroke=0.06,
                                leakage_coefficient=cl, initial_pressure_a=3e6,
                                initial_pressure_b=3e6)
    x = 0.004
    va, vb = 2.0e-5 + 4.91e-4 * x, 1.5e-5 - 3.78e-4 * x
    tau = 1.0 / (cl * BETA * (1 / va + 1 / vb))
    x0 = [5e6, 1e6]
    out = _simulate(p, {"volume_flow_a": 0.0, "volume_flow_b": 0.0, "position": x, "velocity": 0.0},
                    3 * tau, x0=x0, log=("pressure_a", "pressure_b", "stored_energy", "loss_power"),
                    accuracy=1e-7)
    t, pa, pb = out["t"], out["pressure_a"], out["pressure_b"]
    np.testing.assert_allclose(pa - pb, 4e6 * np.exp(-t / tau), rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(va * pa + vb * pb, va * 5e6 + vb * 1e6, rtol=1e-12)
    # energy balance: E(0) - E(T) = int Cl p_L^2 dt = Cl pL0^2 tau/2 (1 - exp(-2T/tau))
    e0 = (va * 2e6 ** 2 + vb * 2e6 ** 2) / (2 * BETA)
    assert out["stored_energy"][0] == pytest.approx(e0, rel=1e-12)
    dissipated = cl * 4e6 ** 2 * tau / 2 * (1 - np.exp(-2 * t[-1] / tau))
    assert e0 - out["stored_energy"][-1] == pytest.approx(dissipated, rel=1e-6)
    assert out["loss_power"][0] == pytest.approx(cl * 4e6 ** 2)


def test_pressure_never_below_minimum_when_pulled_fast():
    # the piston is pulled out fast (+x grows V_a) with zero flow: p_a falls to the cavitation floor
    # and stays there while the cavity grows; p_b rises
    pmin = 2e3
    p = HydraulicCylinderParams(area_a=4.91e-4, area_b=4.91e-4, bulk_modulus=BETA,
                                chamber_volume_a=1.3e-5, chamber_volume_b=1.3e-5, stroke=0.05,
                                minimum_pressure=pmin, initial_pressure_a=5e5,
                                initial_pressure_b=5e5)
    t_final = 1e-3
    out = _simulate(p, {"volume_flow_a": 0.0, "volume_flow_b": 0.0, "position": 0.0, "velocity": 1.0},
                    t_final, accuracy=1e-6)
    # time to reach the floor: dp/dt = -beta A v / V_a0 (position input held at 0)
    rate = BETA * 4.91e-4 * 1.0 / 1.3e-5
    t_floor = (5e5 - pmin) / rate
    assert t_final > 10 * t_floor
    t = out["t"]
    assert out["pressure_a"].min() >= pmin
    np.testing.assert_allclose(out["pressure_a"], np.maximum(5e5 - rate * t, pmin), rtol=1e-9)
    np.testing.assert_allclose(out["pressure_b"], 5e5 + rate * t, rtol=1e-9)
    # the state below the floor is the cavity volume: (pmin - z_a) V_a / beta = A v (t - t_floor)
    c = HydraulicCylinder(p)
    ctx = fix_inputs(c, c.CreateDefaultContext(), {"volume_flow_a": 0.0, "volume_flow_b": 0.0,
                                                   "position": 0.0, "velocity": -1.0})
    cavity = 4.91e-4 * 1.0 * 1e-4
    ctx.SetContinuousState([pmin - cavity * BETA / 1.3e-5, 5e5])
    assert c.GetOutputPort("pressure_a").Eval(ctx)[0] == pmin
    assert c.GetOutputPort("force").Eval(ctx)[0] == pytest.approx(4.91e-4 * (pmin - 5e5))
    # compressed again: the cavity collapses first (pressure held at the floor, z_a rising)
    assert c.EvalTimeDerivatives(ctx).CopyToVector()[0] == pytest.approx(rate)


def test_volumes_and_stroke_floor():
    p = LEAL_JUNIOR_2016_HSEA_CYLINDER.replace(stroke=0.05)
    va, vb = p.volumes(0.0)
    assert va == vb == pytest.approx(LEAL_JUNIOR_2016_HSEA_FLUID_VOLUME / 2)
    # beyond the stroke the volumes are held at their end values (floor at the dead volume)
    va_end, vb_end = p.volumes(0.025)
    assert p.volumes(0.04) == (va_end, vb_end)
    assert vb_end == pytest.approx(1.3e-5 - 4.91e-4 * 0.025) and vb_end > 0
    assert p.volumes(-1.0)[0] == pytest.approx(1.3e-5 - 4.91e-4 * 0.025)


def test_leal_junior_constants_and_load_pressure_mapping():
    p = LEAL_JUNIOR_2016_HSEA_CYLINDER
    assert p.area_a == p.area_b == 4.91e-4
    assert p.bulk_modulus == 1.23e9
    assert p.chamber_volume_a + p.chamber_volume_b == pytest.approx(2.6e-5)
    assert p.leakage_coefficient == LEAKAGE["value"] == 2e-12   # "2E-06 (m3 s/kPa)", per MPa
    assert LEAKAGE["alternatives"]["per_kpa"]["value"] == 2e-9
    assert p.stroke == pytest.approx(0.9 * 2.6e-5 / 4.91e-4)
    assert p.initial_pressure_a == p.initial_pressure_b == pytest.approx((PS + PT) / 2)
    q = HydraulicCylinderParams.from_load_pressure_model(1e-3, 1e9, 4e-5, 3e-12)
    assert q.leakage_coefficient == 3e-12 and q.chamber_volume_a == 2e-5
    assert q.stroke == pytest.approx(0.9 * 4e-5 / 1e-3)
    # load-pressure form: Vt/(4 beta) dpL/dt = QL - A v - Cl pL, with QL = (Qa - Qb)/2
    c = HydraulicCylinder(q)
    ctx = fix_inputs(c, c.CreateDefaultContext(), {"volume_flow_a": 3e-5, "volume_flow_b": -1e-5,
                                                   "position": 0.0, "velocity": 0.02})
    ctx.SetContinuousState([4e6, 1e6])
    d = c.EvalTimeDerivatives(ctx).CopyToVector()
    assert 4e-5 / (4 * 1e9) * (d[0] - d[1]) == pytest.approx(2e-5 - 1e-3 * 0.02 - 3e-12 * 3e6, rel=1e-12)


def _valve_cylinder(valve_params, cyl_params):
    b = DiagramBuilder()
    v = b.AddSystem(ServoValve(valve_params))
    c = b.AddSystem(HydraulicCylinder(cyl_params))
    connect(b, v, c, ["volume_flow_a", "volume_flow_b"])
    connect(b, c, v, ["pressure_a", "pressure_b"])
    b.ExportInput(v.GetInputPort("voltage"), "voltage")
    b.ExportInput(c.GetInputPort("position"), "position")
    b.ExportInput(c.GetInputPort("velocity"), "velocity")
    b.ExportOutput(c.GetOutputPort("force"), "force")
    return b.Build()


def _tf(ss, s):
    A, B, C, D = ss
    return (C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D)[0, 0]


@pytest.mark.parametrize("leak", [LEAKAGE["value"], LEAKAGE["alternatives"]["per_kpa"]["value"],
                                  1e-12])
def test_linearized_valve_cylinder_matches_load_pressure_transfer_function(leak):
    # centred operating point: xv = 0, p_a = p_b = (Ps + Pt)/2, x = 0, v = 0 (an equilibrium)
    k, tau = 2e-6, LEAL_JUNIOR_2016_HSEA_VALVE_TIME_CONSTANT
    beta, area, vt = (LEAL_JUNIOR_2016_HSEA_BULK_MODULUS, LEAL_JUNIOR_2016_HSEA_AREA,
                      LEAL_JUNIOR_2016_HSEA_FLUID_VOLUME)
    vp = ServoValveParams.from_linear_gain(k, tau, PS, PT)
    cp = HydraulicCylinderParams.from_load_pressure_model(
        area, beta, vt, leak, stroke=0.05, initial_pressure=(PS + PT) / 2)
    d = _valve_cylinder(vp, cp)
    ctx = d.CreateDefaultContext()
    for name in ("voltage", "position", "velocity"):
        d.GetInputPort(name).FixValue(ctx, [0.0])
    x0 = ctx.get_continuous_state_vector().CopyToVector()
    np.testing.assert_allclose(d.EvalTimeDerivatives(ctx).CopyToVector(), 0.0, atol=1e-9)
    inputs = {"voltage": 0.0, "position": 0.0, "velocity": 0.0}
    for u_name, paper in (
            ("voltage", lambda s: k / (tau * s + 1) * 4 * beta * area / (vt * s + 4 * beta * leak)),
            ("velocity", lambda s: -4 * beta * area ** 2 / (vt * s + 4 * beta * leak))):
        lin = Linearize(d, ctx, input_port_index=d.GetInputPort(u_name).get_index(),
                        output_port_index=d.GetOutputPort("force").get_index())
        fd = numeric_jacobians(d, inputs, x0, [u_name], ["force"], rel_step=1e-7)
        # finite differences of the nonlinear diagram (step relative to the 5 MPa pressures)
        A, B, C, D = fd
        np.testing.assert_allclose(lin.A(), A, rtol=1e-5, atol=1e-5 * np.abs(A).max())
        np.testing.assert_allclose(lin.B(), B, rtol=1e-5, atol=1e-5 * np.abs(B).max())
        np.testing.assert_allclose(lin.C(), C, rtol=1e-9, atol=1e-12)
        for w in (1.0, 30.0, 2 * np.pi * 40, 1e3, 1e4):
            s = 1j * w
            g_ad = _tf((lin.A(), lin.B(), lin.C(), lin.D()), s)
            g_fd = _tf(fd, s)
            assert g_ad == pytest.approx(paper(s), rel=1e-7)
            assert g_fd == pytest.approx(paper(s), rel=1e-4)


def test_conversion_feedthrough_linearization():
    c = HydraulicCylinder(P)
    x = [3.5e6, 1e6]
    check_scalar_conversion(c, INPUTS, x=x)
    check_scalar_conversion(c, INPUTS, x=[P.minimum_pressure - 1e5, 1e6])   # cavitating
    check_feedthrough(c, {("volume_flow_a", "pressure_a"): False,
                          ("velocity", "force"): False, ("position", "force"): False,
                          ("volume_flow_b", "load_pressure"): False,
                          ("velocity", "loss_power"): False,
                          ("position", "stored_energy"): True})
    lin = check_linearization_fd(c, INPUTS, x, "volume_flow_a", "force")
    va = 2.0e-5 + 4.91e-4 * 0.01
    assert lin.B()[0, 0] == pytest.approx(BETA / va)
    assert lin.C()[0, 0] == pytest.approx(4.91e-4) and lin.C()[0, 1] == pytest.approx(-3.78e-4)
    check_linearization_fd(c, INPUTS, x, "position", "stored_energy")
    check_linearization_fd(c, INPUTS, x, "velocity", "pressure_b")


BASE = dict(area_a=4.91e-4, area_b=3.78e-4, bulk_modulus=BETA, chamber_volume_a=2e-5,
            chamber_volume_b=1.5e-5, stroke=0.06, leakage_coefficient=0.0, minimum_pressure=0.0,
            initial_pressure_a=1e5, initial_pressure_b=1e5)


@pytest.mark.parametrize("field,value", [("area_a", 0.0), ("area_b", -1e-4), ("bulk_modulus", 0.0),
                                         ("chamber_volume_a", 0.0), ("chamber_volume_b", -1.0),
                                         ("stroke", 0.0), ("stroke", 0.08),
                                         ("leakage_coefficient", -1e-12),
                                         ("minimum_pressure", -1.0),
                                         ("initial_pressure_a", float("inf")),
                                         ("initial_pressure_b", -1.0)])
def test_bad_parameters_name_the_field(field, value):
    kwargs = dict(BASE)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        HydraulicCylinderParams(**kwargs)


def test_initial_pressure_below_floor_and_bad_type():
    with pytest.raises(ValueError, match="initial_pressure_a"):
        HydraulicCylinderParams(**dict(BASE, minimum_pressure=2e5))
    with pytest.raises(TypeError):
        HydraulicCylinder(BASE)
