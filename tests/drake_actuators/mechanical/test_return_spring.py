"""ReturnElement (pretensioned full-stroke spring + cord-engaged end-of-stroke spring)."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from diagrams.cases.prehydra import KNEE_SWING_RETURN_FORCE_REQUIREMENT, PREHYDRA_RETURN_ELEMENT
from drake_actuators.mechanical.mass import Mass, MassParams
from drake_actuators.mechanical.return_spring import ReturnElement, return_force
from tests.conformity import (check_feedthrough, check_linearization_fd, check_scalar_conversion,
                              fix_inputs)

P = PREHYDRA_RETURN_ELEMENT


def _eval(sys, x, v, name):
    ctx = fix_inputs(sys, sys.CreateDefaultContext(), {"position": x, "velocity": v})
    return sys.GetOutputPort(name).Eval(ctx)[0]


def test_two_spring_law_closed_form():
    s = ReturnElement(P)
    for x, want in ((0.0, 80.0), (0.05, 130.0), (0.110, 190.0), (0.13, 210.0 + 7.76e3 * 0.02)):
        assert _eval(s, x, 0.0, "return_force") == pytest.approx(want)
        assert _eval(s, x, 0.0, "force") == pytest.approx(-want)
        assert return_force(P, x) == pytest.approx(want)
    assert _eval(s, 0.10, 0.0, "end_spring_engaged") == 0.0
    assert _eval(s, 0.12, 0.0, "end_spring_engaged") == 1.0


def test_the_cords_never_push():
    s = ReturnElement(dataclasses.replace(P, damping=300.0))
    for x in np.linspace(-0.2, 0.16, 37):
        for v in (-2.0, -0.1, 0.0, 0.5):
            assert _eval(s, x, v, "force") <= 0.0
    # beyond the full-stroke cord's slack point nothing acts at all
    assert _eval(s, -0.09, 0.0, "force") == 0.0


def test_force_is_minus_energy_gradient():
    s = ReturnElement(P)
    h = 1e-7
    for x in (0.02, 0.105, 0.125):
        de = (_eval(s, x + h, 0.0, "stored_energy") - _eval(s, x - h, 0.0, "stored_energy")) / (2 * h)
        assert _eval(s, x, 0.0, "force") == pytest.approx(-de, rel=1e-6)


def test_meets_the_knee_swing_requirement_near_full_extension():
    """Fig. 3: the return force reaches the 337 N knee swing requirement before 142 mm."""
    assert return_force(P, 0.142) > KNEE_SWING_RETURN_FORCE_REQUIREMENT
    assert return_force(P, 0.110) < KNEE_SWING_RETURN_FORCE_REQUIREMENT


def test_energy_balance_mass_on_return_springs():
    """A 1 kg rod released at 135 mm: kinetic + spring energy is conserved through the cord
    engagement and the slack flight."""
    b = DiagramBuilder()
    m = b.AddSystem(Mass(MassParams(mass=1.0)))
    r = b.AddSystem(ReturnElement(P))
    b.Connect(m.GetOutputPort("position"), r.GetInputPort("position"))
    b.Connect(m.GetOutputPort("velocity"), r.GetInputPort("velocity"))
    b.Connect(r.GetOutputPort("force"), m.GetInputPort("force"))
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    m.GetMyContextFromRoot(ctx).SetContinuousState([0.135, 0.0])
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    sim.get_mutable_integrator().set_maximum_step_size(1e-3)

    def energy():
        return (m.GetOutputPort("stored_energy").Eval(m.GetMyContextFromRoot(ctx))[0]
                + r.GetOutputPort("stored_energy").Eval(r.GetMyContextFromRoot(ctx))[0])
    e0 = energy()
    xs = []
    for t in np.linspace(0.01, 1.0, 100):
        sim.AdvanceTo(t)
        xs.append(m.GetMyContextFromRoot(ctx).get_continuous_state_vector()[0])
        assert energy() == pytest.approx(e0, rel=1e-6)
    assert min(xs) < P.full_stroke_slack_position   # it did fly slack


def test_conformity():
    s = ReturnElement(P)
    inputs = {"position": 0.12, "velocity": 0.1}
    check_scalar_conversion(s, inputs)
    check_feedthrough(s, {("position", "force"): True, ("velocity", "stored_energy"): False})
    lin = check_linearization_fd(s, inputs, None, "position", "force")
    assert lin.D()[0, 0] == pytest.approx(-(1e3 + 7.76e3))


@pytest.mark.parametrize("field,value", [("full_stroke_stiffness", 0.0), ("pretension", -1.0),
                                         ("end_stroke_stiffness", float("nan")),
                                         ("engagement", -0.01), ("damping", -1.0)])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(P, **{field: value})
