"""HydrostaticTransmission (input cylinder - hose - output cylinder) and SealFriction."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from diagrams.cases.prehydra import (CLIPPARD_H9C_6D_AREA, PREHYDRA_HYDROSTATIC,
                                     PREHYDRA_SEAL_FRICTION)
from drake_actuators.hydraulic.hydrostatic import (HydrostaticTransmission, PRESSURE_STATE_UNIT,
                                                   SealFriction, SealFrictionParams,
                                                   hydrostatic_state)
from drake_actuators.hydraulic.servo_valve import ATMOSPHERIC_PRESSURE
from tests.conformity import (check_feedthrough, check_linearization_fd, check_scalar_conversion,
                              fix_inputs)

P = dataclasses.replace(PREHYDRA_HYDROSTATIC, fluid_inertia=True)
PR = PREHYDRA_HYDROSTATIC            # the rigid-column default
A = CLIPPARD_H9C_6D_AREA
PATM = ATMOSPHERIC_PRESSURE
INPUTS = {"position_a": 0.05, "velocity_a": 0.1, "position_b": 0.06, "velocity_b": 0.08}
X = hydrostatic_state(12e5, 11.5e5, 2e-6)      # pressures in Pa -> state (MPa)


def _ctx(sys, x, inputs):
    ctx = sys.CreateDefaultContext()
    ctx.SetContinuousState(x)
    fix_inputs(sys, ctx, inputs)
    return ctx


def test_derived_constants():
    assert A == pytest.approx(1.6035e-4, rel=1e-3)
    assert P.inertance == pytest.approx(1070 * 0.5 / (np.pi * 0.002 ** 2))
    assert P.resistance == pytest.approx(128 * 4e-3 * 0.5 / (np.pi * 0.004 ** 4))
    ca, cb = P.compliances(0.05, 0.06)
    hose = 0.5 * P.hose_volume * (1 / 2.5e9 + 1 / 0.5e9)
    assert ca == pytest.approx((2e-6 + A * (P.stroke - 0.05)) / 2.5e9 + hose)
    assert cb == pytest.approx((2e-6 + A * 0.06) / 2.5e9 + hose)


def test_derivatives_and_forces_closed_form():
    h = HydrostaticTransmission(P)
    ctx = _ctx(h, X, INPUTS)
    ca, cb = P.compliances(0.05, 0.06)
    xd = h.EvalTimeDerivatives(ctx).CopyToVector()
    u = PRESSURE_STATE_UNIT
    np.testing.assert_allclose(xd, [(A * 0.1 - 2e-6) / ca / u, (2e-6 - A * 0.08) / cb / u,
                                    (0.5e5 - P.resistance * 2e-6) / P.inertance, 0.0], rtol=1e-12)
    assert h.GetOutputPort("force_a").Eval(ctx)[0] == pytest.approx(-A * (12e5 - PATM))
    assert h.GetOutputPort("force_b").Eval(ctx)[0] == pytest.approx(A * (11.5e5 - PATM))
    assert h.GetOutputPort("loss_power").Eval(ctx)[0] == pytest.approx(P.resistance * 4e-12)


def test_rigid_column_mode_is_one_volume():
    assert PR.fluid_inertia is False
    h = HydrostaticTransmission(PR)
    x = hydrostatic_state(12e5)
    ctx = _ctx(h, x, INPUTS)
    ca, cb = PR.compliances(0.05, 0.06)
    xd = h.EvalTimeDerivatives(ctx).CopyToVector()
    rate = A * (0.1 - 0.08) / (ca + cb) / PRESSURE_STATE_UNIT
    np.testing.assert_allclose(xd, [rate, rate, 0.0, 0.0], rtol=1e-12)
    dE, ctx = _energy_rate(h, x, INPUTS)
    fa = h.GetOutputPort("force_a").Eval(ctx)[0]
    fb = h.GetOutputPort("force_b").Eval(ctx)[0]
    assert dE == pytest.approx(-fa * 0.1 - fb * 0.08, rel=1e-6)
    check_scalar_conversion(h, INPUTS, x)


def _energy_rate(h, x, inputs):
    """dE/dt along xdot by central differences (positions fixed)."""
    ctx = _ctx(h, x, inputs)
    xd = h.EvalTimeDerivatives(ctx).CopyToVector()
    eps = 1e-7
    e = lambda y: h.GetOutputPort("stored_energy").Eval(_ctx(h, y, inputs))[0]
    return (e(np.asarray(x) + eps * xd) - e(np.asarray(x) - eps * xd)) / (2 * eps), ctx


@pytest.mark.parametrize("x", [X, hydrostatic_state(-3e5, 4e5, -1e-6)])   # second: input side cavitating
def test_power_balance_fixed_positions(x):
    h = HydrostaticTransmission(P)
    dE, ctx = _energy_rate(h, x, INPUTS)
    fa = h.GetOutputPort("force_a").Eval(ctx)[0]
    fb = h.GetOutputPort("force_b").Eval(ctx)[0]
    loss = h.GetOutputPort("loss_power").Eval(ctx)[0]
    supplied = -fa * INPUTS["velocity_a"] - fb * INPUTS["velocity_b"]
    assert dE + loss == pytest.approx(supplied, rel=1e-6, abs=1e-9)


def test_the_fluid_column_never_pulls_and_records_the_cavity():
    """Input piston pulled back at 0.3 m/s, output piston held: the pressure stops at the vapour
    floor, the fluid force on each piston stays >= 0, and the cavity grows at A v."""
    b = DiagramBuilder()
    h = b.AddSystem(HydrostaticTransmission(P))
    for name, v in (("position_a", 0.1), ("velocity_a", -0.3), ("position_b", 0.05),
                    ("velocity_b", 0.0)):
        src = b.AddSystem(ConstantVectorSource([v]))
        b.Connect(src.get_output_port(), h.GetInputPort(name))
    d = b.Build()
    sim = Simulator(d)
    ctx = h.GetMyContextFromRoot(sim.get_context())
    ctx.SetContinuousState(hydrostatic_state(3e5))
    sim.get_mutable_integrator().set_target_accuracy(1e-8)
    ts, pa, fa, cav = [], [], [], []
    for t in np.linspace(0.002, 0.05, 25):
        sim.AdvanceTo(t)
        ts.append(t)
        pa.append(h.GetOutputPort("pressure_a").Eval(ctx)[0])
        fa.append(h.GetOutputPort("force_a").Eval(ctx)[0])
        cav.append(h.GetOutputPort("cavity_volume").Eval(ctx)[0])
        p_b = h.GetOutputPort("pressure_b").Eval(ctx)[0]
        assert pa[-1] >= P.minimum_pressure and p_b >= P.minimum_pressure
        # fluid force on the input piston A p_a >= 0: the net force with atmosphere >= -A p_atm
        assert -fa[-1] + A * PATM >= 0.0
    assert pa[-1] == pytest.approx(P.minimum_pressure)
    # once open, the cavity grows at the displaced rate (the hose flow has settled by then)
    rate = (cav[-1] - cav[-5]) / (ts[-1] - ts[-5])
    assert rate == pytest.approx(A * 0.3, rel=0.02)
    t_cav = h.GetOutputPort("cavitation_time").Eval(ctx)[0]
    assert 0.0 < t_cav < 0.05


def test_seal_friction_closed_form_and_dissipative():
    f = SealFriction(PREHYDRA_SEAL_FRICTION)
    for v in (-0.3, -1e-3, 0.0, 2e-4, 0.5):
        ctx = fix_inputs(f, f.CreateDefaultContext(), {"velocity": v})
        want = -(10.0 * np.tanh(v / 1e-2) + 50.0 * v)
        assert f.GetOutputPort("force").Eval(ctx)[0] == pytest.approx(want, abs=1e-14)
        assert f.GetOutputPort("loss_power").Eval(ctx)[0] >= 0.0
    check_scalar_conversion(f, {"velocity": 0.01})
    check_feedthrough(f, {("velocity", "force"): True})
    check_linearization_fd(f, {"velocity": 0.002}, None, "velocity", "force")


def test_conformity():
    h = HydrostaticTransmission(P)
    check_scalar_conversion(h, INPUTS, X)
    check_feedthrough(h, {("velocity_a", "force_a"): False, ("position_b", "force_b"): False,
                          ("velocity_b", "pressure_b"): False,
                          ("position_a", "stored_energy"): True})
    check_linearization_fd(h, INPUTS, X, "velocity_a", "force_b", rtol=1e-4)
    check_linearization_fd(h, INPUTS, X, "position_b", "stored_energy", rtol=1e-4)


@pytest.mark.parametrize("field,value", [("area_a", 0.0), ("hose_diameter", -1e-3),
                                         ("fluid_bulk_modulus", float("inf")),
                                         ("minimum_pressure", -1.0)])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(P, **{field: value})
    with pytest.raises(ValueError, match="velocity_width"):
        SealFrictionParams(1.0, 1.0, velocity_width=0.0)


def test_pressure_state_is_held_in_mpa():
    """The pressure states are z / 1 MPa (Drake's error control is absolute in the state's unit);
    ports and the default state are unchanged in SI."""
    assert PRESSURE_STATE_UNIT == 1e6
    assert hydrostatic_state(3.2e6, 1e5, 1e-6, 0.5) == [3.2, 0.1, 1e-6, 0.5]
    h = HydrostaticTransmission(PR)
    ctx = h.CreateDefaultContext()
    np.testing.assert_allclose(ctx.get_continuous_state_vector().CopyToVector(),
                               [PATM / 1e6, PATM / 1e6, 0.0, 0.0], rtol=1e-15)
    ctx = _ctx(h, hydrostatic_state(3.2e6), INPUTS)
    assert h.GetOutputPort("pressure_b").Eval(ctx)[0] == pytest.approx(3.2e6, rel=1e-15)
    assert h.GetOutputPort("force_b").Eval(ctx)[0] == pytest.approx(A * (3.2e6 - PATM), rel=1e-14)
    with pytest.raises(ValueError, match="pressure_a"):
        hydrostatic_state(float("nan"))
