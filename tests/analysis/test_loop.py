"""loop_transfer: the open loop of a diagram broken at a named signal, against closed forms."""

import doctest

import control
import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, Gain, Integrator, PassThrough

import analysis.loop
from analysis.frequency import margins
from analysis.linearization import linearize
from analysis.loop import INJECTION, RETURN, break_loop, loop_transfer
from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA, LEAL_JUNIOR_2016_ESEA_SEC4
from diagrams.esea import build_esea
from drake_actuators.control.pid import pid_transfer_function

F = np.logspace(-2, 4, 25)
S = 2j * np.pi * F


def integrator_loop(k=30.0, sign=-1.0, nested=False):
    """r -> (+) -> [k] -> [1/s] -> y, fed back with ``sign``: L = -sign k / s; the gain inside a
    sub-diagram ``ctrl`` if ``nested``; an off-loop branch r -> [2] -> [1/s] -> z."""
    b = DiagramBuilder()
    add = b.AddNamedSystem("sum", Adder(2, 1))
    fb = b.AddNamedSystem("feedback_sign", Gain(sign, 1))
    if nested:
        bi = DiagramBuilder()
        g = bi.AddNamedSystem("gain", Gain(k, 1))
        bi.ExportInput(g.get_input_port(), "error")
        bi.ExportOutput(g.get_output_port(), "command")
        inner = bi.Build()
        inner.set_name("ctrl")
        ctrl = b.AddSystem(inner)
        c_in, c_out = ctrl.GetInputPort("error"), ctrl.GetOutputPort("command")
    else:
        g = b.AddNamedSystem("gain", Gain(k, 1))
        c_in, c_out = g.get_input_port(), g.get_output_port()
    plant = b.AddNamedSystem("plant", Integrator(1))
    ref = b.AddNamedSystem("reference", PassThrough(1))
    side = b.AddNamedSystem("side_gain", Gain(2.0, 1))
    side_int = b.AddNamedSystem("side_integrator", Integrator(1))
    b.Connect(ref.get_output_port(), add.get_input_port(0))
    b.Connect(fb.get_output_port(), add.get_input_port(1))
    b.Connect(add.get_output_port(), c_in)
    b.Connect(c_out, plant.get_input_port())
    b.Connect(plant.get_output_port(), fb.get_input_port())
    b.Connect(ref.get_output_port(), side.get_input_port())
    b.Connect(side.get_output_port(), side_int.get_input_port())
    b.ExportInput(ref.get_input_port(), "r")
    b.ExportOutput(plant.get_output_port(), "y")
    b.ExportOutput(side_int.get_output_port(), "z")
    d = b.Build()
    d.set_name("integrator_loop")
    return d


def test_integrator_loop_closed_form_and_margins():
    k = 30.0
    L = loop_transfer(integrator_loop(k), at="gain.y0")
    assert L.cut == ["plant.u0"] and L.signal == "gain.y0"
    np.testing.assert_allclose(L(S), k / S, rtol=1e-12)
    m = margins(L)
    # |k/(j w)| = 1 at w = k; phase -90 deg everywhere: 90 deg margin, no phase crossover
    assert m["gain_crossover_hz"] == pytest.approx(k / (2 * np.pi), rel=1e-9)
    assert m["phase_margin_deg"] == pytest.approx(90.0, abs=1e-9)
    assert m["gain_margin_db"] == np.inf
    # the same loop broken at the plant output (a different point, the same L) and in the
    # feedback path (to one consumer only)
    np.testing.assert_allclose(loop_transfer(integrator_loop(k), at="y")(S), k / S, rtol=1e-12)
    Lf = loop_transfer(integrator_loop(k), at="plant.y0", to="feedback_sign.u0")
    np.testing.assert_allclose(Lf(S), k / S, rtol=1e-12)
    # closed loop y/r = L/(1 + L), the identity the sign convention is for
    T = linearize(integrator_loop(k), "r", "y")
    np.testing.assert_allclose(T(S), (k / S) / (1 + k / S), rtol=1e-12)


def test_sign_convention_positive_feedback_and_nested_signal():
    # positive feedback: L = -(return)/(injected) = -k/s, phase +90 deg: the Nyquist point -1
    # is crossed on the real axis: k/s with the opposite sign
    Lp = loop_transfer(integrator_loop(5.0, sign=+1.0), at="gain.y0")
    np.testing.assert_allclose(Lp(S), -5.0 / S, rtol=1e-12)
    # the signal inside a sub-diagram: it leaves through the sub-diagram's exported output
    d = integrator_loop(7.0, nested=True)
    Ln = loop_transfer(d, at="ctrl/gain.y0")
    assert Ln.cut == ["ctrl output 'command'"]
    np.testing.assert_allclose(Ln(S), 7.0 / S, rtol=1e-12)
    np.testing.assert_allclose(loop_transfer(d, at="ctrl.command")(S), 7.0 / S, rtol=1e-12)
    # the copy keeps the diagram's ports and state order, plus the two loop ports
    copy, info = break_loop(d, "ctrl/gain.y0")
    assert [copy.get_input_port(i).get_name() for i in range(copy.num_input_ports())] == \
        ["r", INJECTION]
    assert [copy.get_output_port(i).get_name() for i in range(copy.num_output_ports())] == \
        ["y", "z", RETURN]
    assert copy.num_continuous_states() == d.num_continuous_states() == 2


def test_errors_name_the_ports():
    d = integrator_loop()
    with pytest.raises(ValueError, match=r"subsystem 'plant' has no output port 'x'; its output "
                                         r"ports are \['y0'\]"):
        loop_transfer(d, at="plant.x")
    with pytest.raises(ValueError, match=r"neither an exported output of 'integrator_loop' "
                                         r"\(\['y', 'z'\]\)"):
        loop_transfer(d, at="nothing")
    with pytest.raises(ValueError, match=r"no subsystem named 'pump'"):
        loop_transfer(d, at="pump.y0")
    with pytest.raises(ValueError, match=r"'side_integrator.y0' feeds no input port"):
        loop_transfer(d, at="z")
    with pytest.raises(ValueError, match=r"'side_gain.y0' is on no feedback loop"):
        loop_transfer(d, at="side_gain.y0")
    with pytest.raises(ValueError, match=r"to = \['plant.u1'\]: not fed by the signal; it feeds "
                                         r"\['plant.u0'\]"):
        loop_transfer(d, at="gain.y0", to="plant.u1")
    with pytest.raises(TypeError, match="needs a pydrake Diagram"):
        loop_transfer(control.tf([1], [1, 1]), at="x")


@pytest.mark.parametrize("params", [LEAL_JUNIOR_2016_ESEA, LEAL_JUNIOR_2016_ESEA_SEC4],
                         ids=["section2", "section4"])
def test_esea_loop_equals_pid_times_plant(params):
    """The ESEA broken at its armature voltage is C(s) G(s), the loop notebook 01 assembled by
    hand from the PID's transfer function and the open-loop plant voltage -> force."""
    L = loop_transfer(build_esea(params), at="voltage")
    assert L.cut == ["motor.voltage"]
    G = linearize(build_esea(params, controller="open_loop"), "voltage", "force")
    CG = control.series(pid_transfer_function(params.gains), G)
    np.testing.assert_allclose(L(S), CG(S), rtol=1e-9)
    mL, mCG = margins(L), margins(CG)
    for key in ("phase_margin_deg", "gain_crossover_hz", "stability_margin"):
        assert mL[key] == pytest.approx(mCG[key], rel=1e-9), key
    # and the closed loop of the diagram is L/(1 + L)
    T = linearize(build_esea(params), "force_reference", "force")
    np.testing.assert_allclose(T(S), L(S) / (1 + L(S)), rtol=1e-8)
    # the signal's value at the (zero) operating point and the broken-at-the-PID form agree
    assert L.operating_point["signal"] == pytest.approx([0.0])
    Lc = loop_transfer(build_esea(params), at="force_controller/pid_C.y0")
    np.testing.assert_allclose(Lc(S), CG(S), rtol=1e-9)


def test_esea_loop_at_a_loaded_operating_point():
    """At a held force the voltage is not 0 (it holds the stall current): still an equilibrium."""
    d = build_esea(LEAL_JUNIOR_2016_ESEA_SEC4)
    from analysis.linearization import find_equilibrium
    x = find_equilibrium(d, inputs={"force_reference": 10.0})
    L = loop_transfer(d, at="voltage", operating_point={"inputs": {"force_reference": 10.0},
                                                        "state": x})
    m = LEAL_JUNIOR_2016_ESEA_SEC4.motor
    r = LEAL_JUNIOR_2016_ESEA_SEC4.transmission.ratio
    # stall: V = R i = R r F / K_t
    assert L.operating_point["signal"][0] == pytest.approx(
        m.armature_resistance * r * 10.0 / m.torque_constant, rel=1e-6)
    L0 = loop_transfer(d, at="voltage")              # a linear plant: the same L
    np.testing.assert_allclose(L(S), L0(S), rtol=1e-9)


def test_docstring_example():
    res = doctest.testmod(analysis.loop, verbose=False)
    assert res.attempted >= 3 and res.failed == 0
