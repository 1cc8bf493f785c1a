"""PREHydrA knee set-up diagrams: ports, equilibria, linearization, energy, unidirectionality."""

import numpy as np
import pytest

from analysis.linearization import linearize
from simulation.simulator import simulate
from analysis import frequency as fr
from diagrams.cases.prehydra import (ASSUMPTIONS, PREHYDRA, PREHYDRA_DESIGN_ANGLE,
                                     PREHYDRA_FINAL_ANGLE, PREHYDRA_LINEAR, PREHYDRA_PENDULUM)
from diagrams.prehydra import build_prehydra, equilibrium_state, rest_angle, state_vector

TH = PREHYDRA_DESIGN_ANGLE
OUTS = ["force", "velocity_command", "pendulum_angle", "pendulum_angular_velocity",
        "input_position", "input_velocity", "output_position", "output_velocity",
        "input_pressure", "output_pressure", "return_force", "spring_deflection", "moment_arm",
        "motor_torque", "cavity_volume", "cavitation_time", "motor_power", "stored_energy",
        "loss_power"]


def _names(d, inputs=True):
    n = d.num_input_ports() if inputs else d.num_output_ports()
    g = d.get_input_port if inputs else d.get_output_port
    return [g(i).get_name() for i in range(n)]


def test_ports_of_every_variant():
    assert _names(build_prehydra(PREHYDRA, controller="force")) == ["force_reference"]
    assert _names(build_prehydra(PREHYDRA, controller="open_loop")) == ["velocity_command"]
    d = build_prehydra(PREHYDRA, controller="motion", form="sampled")
    assert _names(d) == ["angle_reference"]
    assert _names(d, False) == OUTS + ["force_reference", "feedforward"]
    assert _names(build_prehydra(PREHYDRA, controller="force", load="imposed")) == \
        ["force_reference", "pendulum_angular_velocity"]
    assert _names(build_prehydra(PREHYDRA, controller="open_loop", load="fixed", fixed_angle=TH), False) == OUTS
    with pytest.raises(ValueError, match="controller"):
        build_prehydra(PREHYDRA, controller="pd")
    with pytest.raises(ValueError, match="load"):
        build_prehydra(PREHYDRA, load="wall")
    with pytest.raises(ValueError, match="fixed_angle"):
        build_prehydra(PREHYDRA, controller="open_loop", load="fixed")
    assert "velocity_loop" in ASSUMPTIONS and all("reason" in v for v in ASSUMPTIONS.values())


@pytest.mark.parametrize("load,r0", [("pendulum", None), ("pendulum", 0.11), ("fixed", 0.11),
                                     ("imposed", None)])
def test_closed_form_equilibrium_is_an_equilibrium(load, r0):
    d = build_prehydra(PREHYDRA_LINEAR, controller="force", load=load, moment_arm=r0,
                       fixed_angle=TH)
    eq = equilibrium_state(PREHYDRA_LINEAR, TH, load=load, moment_arm=r0)
    ctx = d.CreateDefaultContext()
    ctx.SetContinuousState(state_vector(d, eq))
    for i in range(d.num_input_ports()):
        d.get_input_port(i).FixValue(ctx, [eq["force"]] if i == 0 else [0.0])
    xd = d.EvalTimeDerivatives(ctx).CopyToVector()
    # pressures are ~1e5 Pa states: their rates relative to that scale
    assert np.max(np.abs(xd)) < 1e-6 * eq["pressure"]
    assert d.GetOutputPort("force").Eval(ctx)[0] == pytest.approx(eq["force"], rel=1e-9, abs=1e-9)


def test_force_plant_antiresonance_is_the_gravity_pendulum_for_every_arm():
    c = PREHYDRA_PENDULUM.gravity_gain * np.cos(TH)
    want = np.sqrt(c / PREHYDRA_PENDULUM.effective_inertia) / (2 * np.pi)
    for r0 in (0.06, 0.185):
        d = build_prehydra(PREHYDRA_LINEAR, controller="open_loop", moment_arm=r0)
        G = linearize(d, "velocity_command", "force",
                      at={"state": state_vector(d, equilibrium_state(PREHYDRA_LINEAR, TH, moment_arm=r0))},
                      tol=1e-3)
        assert fr.antiresonances(G, 0.2, 3.0)[0][0] == pytest.approx(want, rel=1e-4)
        # resonance: pendulum on the spring through r (the column in series lowers it a few %)
        k = PREHYDRA.series_spring.stiffness
        est = np.sqrt((c + k * r0 ** 2) / PREHYDRA_PENDULUM.effective_inertia) / (2 * np.pi)
        res = fr.resonances(G, 1.0, 30.0)[0][0]
        assert 0.9 * est < res < est


def test_linearization_matches_finite_differences_of_the_full_diagram():
    from pydrake.systems.primitives import FirstOrderTaylorApproximation
    d = build_prehydra(PREHYDRA_LINEAR, controller="open_loop", moment_arm=None)
    x0 = state_vector(d, equilibrium_state(PREHYDRA_LINEAR, TH))
    ctx = d.CreateDefaultContext()
    ctx.SetContinuousState(x0)
    d.get_input_port(0).FixValue(ctx, [0.01])
    lin = FirstOrderTaylorApproximation(d, ctx)

    def f(x, u):
        c = d.CreateDefaultContext()
        c.SetContinuousState(x)
        d.get_input_port(0).FixValue(c, [u])
        return d.EvalTimeDerivatives(c).CopyToVector()
    A = np.zeros((x0.size, x0.size))
    for j in range(x0.size):
        h = 1e-6 * max(1.0, abs(x0[j]))
        e = np.zeros_like(x0)
        e[j] = h
        A[:, j] = (f(x0 + e, 0.01) - f(x0 - e, 0.01)) / (2 * h)
    np.testing.assert_allclose(lin.A(), A, rtol=1e-4, atol=1e-4 * np.abs(A).max())


def test_energy_balance_open_loop_with_return_springs():
    """Motor power in = stored energy change + losses (drive, fluid, return element, friction,
    spring, pendulum with gravity) while the actuator swings the pendulum through the
    end-of-stroke engagement."""
    P = PREHYDRA
    d = build_prehydra(P, controller="open_loop")
    eq = equilibrium_state(P, -0.05)            # x = 104 mm: just below the 110 mm engagement
    r = simulate(d, 0.22, inputs={"velocity_command": lambda t: np.array([0.15 * np.sin(2 * np.pi * 2.5 * t)])},
                 initial_state={k: eq[k] for k in ("drive", "hydraulics", "output_piston", "pendulum")},
                 log=["stored_energy", "loss_power", "motor_power", "return_force", "output_position"],
                 integrator="runge_kutta2", max_step=4e-5, log_period=4e-5)
    t = r.time
    e_in = np.trapezoid(r["motor_power"] - r["loss_power"], t)
    de = r["stored_energy"][-1] - r["stored_energy"][0]
    assert r["output_position"].max() > 0.112     # the cord spring engaged
    assert de == pytest.approx(e_in, abs=0.01 * np.trapezoid(np.abs(r["motor_power"]), t))


def test_the_fluid_column_never_pulls_in_a_fast_swing():
    """Motion control, 0.35 s swing: the absolute pressure stays at or above the vapour floor, so
    the fluid force on the output piston is never a pull, and the return element never pushes."""
    P = PREHYDRA
    from drake_actuators.control.lead_lag import skewed_sine
    d = build_prehydra(P, controller="motion", form="sampled")
    q0 = rest_angle(P)
    eq = equilibrium_state(P, q0)
    r = simulate(d, 0.5, inputs={"angle_reference": lambda t: np.array([skewed_sine(t - 0.05, 0.35, q0, PREHYDRA_FINAL_ANGLE)])},
                 initial_state={k: eq[k] for k in ("drive", "hydraulics", "output_piston", "pendulum")},
                 log=["output_pressure", "input_pressure", "return_force", "pendulum_angle", "cavity_volume"],
                 integrator="runge_kutta2", max_step=1e-4, log_period=1e-3)
    floor = P.hydraulics.minimum_pressure
    assert r["output_pressure"].min() >= floor and r["input_pressure"].min() >= floor
    assert r["return_force"].min() >= 0.0
    assert r["pendulum_angle"].max() > 0.1         # it swung through


def test_multibody_pendulum_equals_the_leaf_pendulum():
    """Issue 8: the knee pendulum as a MultibodyPlant joint gives the LeafSystem pendulum's
    simulated response and linearization (for a pendulum that is a rigid body: the paper's
    J = 0.48 kg m^2 is below m l^2 = 0.64, so the point-mass reading is used here)."""
    import dataclasses

    import control
    from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

    from analysis.linearization import linearize
    from diagrams import prehydra as ph
    from drake_actuators.mechanical.pendulum import PendulumParams
    with pytest.raises(ValueError, match="below m l"):
        ph.build_prehydra(PREHYDRA, load="multibody")
    P = dataclasses.replace(PREHYDRA_LINEAR,
                            pendulum=PendulumParams(mass=4.0, length=0.4, g=9.81))
    angle = -16 * np.pi / 180
    traces, freq = {}, {}
    f = np.logspace(-1, 2, 12)
    for load in ("pendulum", "multibody"):
        d = ph.build_prehydra(P, controller="force", form="continuous", load=load)
        x0 = ph.state_vector(d, ph.equilibrium_state(P, angle, load=load))
        fstar = ph.equilibrium_state(P, angle, load=load)["force"]
        at = {"inputs": {"force_reference": fstar}, "state": x0}
        lin = linearize(d, "force_reference", "force", at=at, equilibrium="taylor")
        freq[load] = np.array([complex(control.evalfr(lin, 2j * np.pi * fi)) for fi in f])
        ctx = d.CreateDefaultContext()
        ctx.SetContinuousState(x0)
        d.GetInputPort("force_reference").FixValue(ctx, [fstar + 20.0])   # a 20 N step
        sim = Simulator(d, ctx)
        ResetIntegratorFromFlags(sim, "runge_kutta2", 1e-4)
        out = []
        for t in np.linspace(0.0, 0.2, 5):
            sim.AdvanceTo(t)
            out.append([d.GetOutputPort("pendulum_angle").Eval(ctx)[0],
                        d.GetOutputPort("force").Eval(ctx)[0]])
        traces[load] = np.array(out)
    assert abs(traces["pendulum"][-1, 1] - traces["pendulum"][0, 1]) > 5.0    # it moved
    np.testing.assert_allclose(traces["multibody"], traces["pendulum"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(freq["multibody"], freq["pendulum"], rtol=1e-8)
