"""The electric SEA diagram (diagrams.esea): build forms, closed forms, energy, linearization.

Leal Junior et al., "Series Elastic Actuator: Design, Analysis and Comparison" (2016),
DOI 10.5772/63573, Section 2 (eqs. (1)-(6), Fig. 14, Tables 1-2) and Section 4 (Figs. 23-24).
"""

import dataclasses

import control
import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import Integrator
from pydrake.systems.scalar_conversion import TemplateSystem

from analysis.frequency import output_impedance
from analysis.linearization import find_equilibrium, linearize
from simulation.simulator import simulate, vector_input_names
from diagrams.cases.leal_junior_2016 import (ESEA_ASSUMPTIONS, LEAL_JUNIOR_2016_ESEA,
                                             LEAL_JUNIOR_2016_ESEA_SEC4)
from diagrams.esea import ESEAParams, build_esea
from tests.diagrams._sea_ports import check_sea_ports
from drake_actuators.mechanical.spring_damper import SpringDamperParams
from drake_actuators.mechanical.transmission import RotaryToLinearParams

P = LEAL_JUNIOR_2016_ESEA
R_TRANS = P.transmission.ratio            # n p / 2 pi [m/rad]
K_SPRING = P.spring.stiffness
C_SPRING = P.spring.damping

OUTPUTS = ["force", "voltage", "motor_angle", "motor_angular_velocity", "motor_current",
           "nut_position", "nut_velocity", "arm_position", "arm_velocity", "spring_deflection",
           "electrical_power", "stored_energy", "loss_power"]

# (continuous states, discrete states) per controller form and load mode: motor 3 (angle, w, i),
# arm 2 (interface) or load-position integrator 1 (imposed), continuous PID 2 (filtered
# derivative + integral), sampled PID 2 discrete + 1 zero-order hold.
N_STATES = {
    ("continuous", "interface"): (7, 0), ("continuous", "fixed"): (5, 0),
    ("continuous", "imposed"): (6, 0),
    ("sampled", "interface"): (5, 3), ("sampled", "fixed"): (3, 3), ("sampled", "imposed"): (4, 3),
    ("open_loop", "interface"): (5, 0), ("open_loop", "fixed"): (3, 0),
    ("open_loop", "imposed"): (4, 0),
}


def _kb_equal_kt(params):
    """``params`` with Kb = Kt (a physically consistent motor: no power created in the motor)."""
    return params.replace(motor=dataclasses.replace(
        params.motor, back_emf_constant=params.motor.torque_constant))


# ------------------------------------------------------------------------------- building

@pytest.mark.parametrize("controller", ["continuous", "sampled", "open_loop"])
@pytest.mark.parametrize("load_mode", ["interface", "fixed", "imposed"])
def test_builds_every_form_with_documented_ports(controller, load_mode):
    d, ctx = check_sea_ports(build_esea, P, "esea", OUTPUTS, controller, load_mode,
                             N_STATES[controller, load_mode])
    # the default context is the rest state: zero force, zero stored energy, zero power
    for name in ("force", "stored_energy", "loss_power", "electrical_power", "spring_deflection"):
        assert d.GetOutputPort(name).Eval(ctx)[0] == 0.0


def test_section4_params_build_fixed_and_imposed_but_not_interface():
    p = LEAL_JUNIOR_2016_ESEA_SEC4
    assert isinstance(p, ESEAParams)
    assert p.spring.stiffness == 3.336e6 and p.arm is None and p.load_mode == "fixed"
    assert vector_input_names(build_esea(p)) == ["force_reference"]
    assert vector_input_names(build_esea(p, load_mode="imposed")) == ["force_reference",
                                                                     "load_velocity"]
    with pytest.raises(ValueError, match="arm"):
        build_esea(p, load_mode="interface")


def test_unknown_controller_and_load_mode_raise_with_allowed_values():
    with pytest.raises(ValueError, match=r"controller = 'pid'.*'continuous', 'sampled', "
                                         r"'open_loop'"):
        build_esea(P, controller="pid")
    with pytest.raises(ValueError, match=r"load_mode = 'free'.*'interface', 'fixed', 'imposed'"):
        build_esea(P, load_mode="free")


def test_params_validation():
    with pytest.raises(ValueError, match=r"ESEAParams.load_mode = 'free'.*'interface', 'fixed', "
                                         r"'imposed'"):
        P.replace(load_mode="free")
    # no arm is a valid parameter set; the builder checks it against the mode it builds
    assert P.replace(arm=None).arm is None
    with pytest.raises(ValueError, match=r"ESEAParams.arm = None.*load mode 'interface' "
                                         r"\(params.load_mode\)"):
        build_esea(P.replace(arm=None))
    with pytest.raises(ValueError, match=r"ESEAParams.arm = None.*'interface' \(load_mode\)"):
        build_esea(P.replace(arm=None, load_mode="fixed"), load_mode="interface")
    for bad in (0.0, -48.0, np.nan, np.inf):
        with pytest.raises(ValueError, match=r"ESEAParams.supply_voltage.*> 0"):
            P.replace(supply_voltage=bad)
    # the component parameter classes validate their own fields
    with pytest.raises(ValueError, match="stiffness"):
        SpringDamperParams(stiffness=-1.0)
    with pytest.raises(ValueError, match="gear_ratio"):
        RotaryToLinearParams(gear_ratio=0.0, lead=0.003)
    # allowed: no arm with the locked output
    assert P.replace(arm=None, load_mode="fixed").arm is None


def test_table1_interpretation_in_params():
    """n p / 2 pi with n = 1 (ESEA_ASSUMPTIONS['gear_ratio']): no-load nut speed at 48 V ~ 15.6 cm/s."""
    assert ESEA_ASSUMPTIONS["gear_ratio"]["value"] == P.transmission.gear_ratio == 1.0
    np.testing.assert_allclose(R_TRANS, 0.003 / (2 * np.pi), rtol=1e-15)
    m = P.motor
    w0 = m.torque_constant * 48.0 / (m.torque_constant * m.back_emf_constant
                                     + m.armature_resistance * m.viscous_friction)
    np.testing.assert_allclose(w0 * R_TRANS, 0.156, rtol=5e-3)


# ------------------------------------------------------------------------------- stall force

def test_open_loop_locked_output_stall_force_closed_form():
    """Constant V, output locked: the motor stalls, i = V/R and F = Kt V / (R r).

    The slow mode (spring K r^2 against the back-EMF damping Kt Kb / R, the rotor inertia barely
    matters) is at -0.355 rad/s, so 30 s leave exp(-0.355 * 30) = 2.4e-5 of the transient.
    """
    V = 0.01
    m = P.motor
    f_stall = m.torque_constant * V / (m.armature_resistance * R_TRANS)
    np.testing.assert_allclose(f_stall, 2.98909, rtol=1e-5)
    d = build_esea(P, controller="open_loop", load_mode="fixed")
    slow = np.max(linearize(d, "voltage", "force").poles().real)
    np.testing.assert_allclose(slow, -0.3553, rtol=1e-3)

    r = simulate(d, 30.0, inputs={"voltage": V}, log_period=0.1, integrator="radau3",
                 accuracy=1e-8, log=["force", "motor_current", "motor_angular_velocity",
                                     "spring_deflection", "loss_power", "electrical_power"])
    np.testing.assert_allclose(r["force"][-1], f_stall, rtol=1e-4)
    np.testing.assert_allclose(r["motor_current"][-1], V / m.armature_resistance, rtol=1e-4)
    assert abs(r["motor_angular_velocity"][-1]) < 1e-4 * (V / m.back_emf_constant)
    np.testing.assert_allclose(r["spring_deflection"][-1], -f_stall / K_SPRING, rtol=1e-4)
    # at stall all the electrical power is Joule heat
    np.testing.assert_allclose(r["loss_power"][-1], r["electrical_power"][-1], rtol=1e-4)
    np.testing.assert_allclose(r["electrical_power"][-1], V ** 2 / m.armature_resistance,
                               rtol=1e-4)
    # monotone approach (the two real slow poles): no overshoot of the stall force
    assert np.all(r["force"] <= f_stall * (1 + 1e-9))

    # the exact equilibrium, with the nominal and with 100x the motor viscous friction
    for c in (m.viscous_friction, 100 * m.viscous_friction):
        p = P.replace(motor=dataclasses.replace(m, viscous_friction=c))
        dd = build_esea(p, controller="open_loop", load_mode="fixed")
        x = find_equilibrium(dd, inputs={"voltage": V})
        angle, w, i = x
        np.testing.assert_allclose(i, V / m.armature_resistance, rtol=1e-10)
        assert abs(w) < 1e-12
        np.testing.assert_allclose(angle, f_stall / (K_SPRING * R_TRANS), rtol=1e-10)


# ------------------------------------------------------------------------------- energy

def _with_energy_integrals(d, extra_power=None):
    """Wrap ``d``: integrate electrical_power and loss_power (and ``extra_power(builder, d)``,
    an output port, as ``extra_integral``) with the simulation's own integrator."""
    b = DiagramBuilder()
    s = b.AddSystem(d)
    for k in range(d.num_input_ports()):
        b.ExportInput(s.get_input_port(k), d.get_input_port(k).get_name())
    sources = {"electrical_power": s.GetOutputPort("electrical_power"),
               "loss_power": s.GetOutputPort("loss_power")}
    if extra_power is not None:
        sources["extra"] = extra_power(b, s)
    for name, port in sources.items():
        it = b.AddNamedSystem(name + "_integral", Integrator(1))
        b.Connect(port, it.get_input_port())
        b.ExportOutput(it.get_output_port(), name + "_integral")
    b.ExportOutput(s.GetOutputPort("stored_energy"), "stored_energy")
    b.ExportOutput(s.GetOutputPort("force"), "force")
    return b.Build()


@TemplateSystem.define("_CreatedPower_")
def _CreatedPower_(T):
    class Impl(LeafSystem_[T]):
        """(Kt - Kb) i w [W]: the power a motor with Kt != Kb creates (DCMotor docstring)."""

        def _construct(self, dk, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.dk = dk
            self._i = self.DeclareVectorInputPort("current", 1)
            self._w = self.DeclareVectorInputPort("angular_velocity", 1)
            self.DeclareVectorOutputPort("power", 1, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.dk, converter=converter)

        def _calc(self, context, out):
            out.SetAtIndex(0, self.dk * self._i.Eval(context)[0] * self._w.Eval(context)[0])

    return Impl


def _motor_created_power(kt_minus_kb):
    def add(b, s):
        prod = b.AddNamedSystem("created_power", _CreatedPower_[None](kt_minus_kb))
        b.Connect(s.GetOutputPort("motor_current"), prod.GetInputPort("current"))
        b.Connect(s.GetOutputPort("motor_angular_velocity"), prod.GetInputPort("angular_velocity"))
        return prod.get_output_port()
    return add


def _energy_run(params, voltage, t_final, extra=None):
    d = _with_energy_integrals(build_esea(params, controller="open_loop", load_mode="interface"),
                               extra)
    r = simulate(d, t_final, inputs={"voltage": voltage}, log_period=1e-3,
                 integrator="runge_kutta3", accuracy=1e-8, max_step=1e-3)
    e_in = r["electrical_power_integral"][-1]
    loss = r["loss_power_integral"][-1]
    d_stored = r["stored_energy"][-1] - r["stored_energy"][0]
    created = r["extra_integral"][-1] if extra is not None else 0.0
    return e_in, loss, d_stored, created, r


def test_energy_balance_constant_voltage_consistent_motor():
    """Kb = Kt: integral(V i) = delta(motor + spring + arm energy) + integral(all losses)."""
    e_in, loss, d_stored, _, r = _energy_run(_kb_equal_kt(P), 2.0, 0.5)
    assert e_in > 0.1 and loss > 0.01 and d_stored > 0.1     # every term is substantial
    np.testing.assert_allclose(d_stored + loss, e_in, rtol=1e-6)
    assert r["stored_energy"][0] == 0.0


def test_energy_balance_sinusoidal_voltage_consistent_motor():
    """A 50 Hz, 5 V sine: energy flows in and back out of the motor; the balance still holds."""
    u = lambda t: 5.0 * np.sin(2 * np.pi * 50.0 * t)  # noqa: E731
    e_in, loss, d_stored, _, _ = _energy_run(_kb_equal_kt(P), u, 0.06)
    assert loss > 0 and abs(d_stored) > 1e-4
    np.testing.assert_allclose(d_stored + loss, e_in, rtol=1e-6)


def test_energy_balance_table1_motor_includes_created_power():
    """Table 1's Kt = 0.1470 != Kb = 0.1469: the motor creates (Kt - Kb) i w. Without that term
    the balance misses by ~6e-4 relative; with it, it closes."""
    m = P.motor
    dk = m.torque_constant - m.back_emf_constant
    assert dk > 0
    e_in, loss, d_stored, created, _ = _energy_run(P, 2.0, 0.5, _motor_created_power(dk))
    assert created > 0
    miss = (d_stored + loss - e_in) / e_in
    assert 3e-4 < miss < 1e-3
    np.testing.assert_allclose(d_stored + loss, e_in + created, rtol=1e-6)


# ------------------------------------------------------------------------------- linearization

def _finite_difference(d, input_name, output_name, at_state, at_input, rel=1e-6):
    """Central differences of EvalTimeDerivatives and of the output on the diagram context."""
    ctx = d.CreateDefaultContext()
    ip, op = d.GetInputPort(input_name), d.GetOutputPort(output_name)
    for name in vector_input_names(d):
        d.GetInputPort(name).FixValue(ctx, [0.0])

    def ev(x, u):
        ctx.SetContinuousState(x)
        ip.FixValue(ctx, [u])
        return d.EvalTimeDerivatives(ctx).CopyToVector(), op.Eval(ctx).copy()

    x0 = np.asarray(at_state, float)
    n = x0.size
    A, C = np.zeros((n, n)), np.zeros((1, n))
    for j in range(n):
        h = rel * (1.0 + abs(x0[j]))
        e = np.zeros(n)
        e[j] = h
        (fp, yp), (fm, ym) = ev(x0 + e, at_input), ev(x0 - e, at_input)
        A[:, j], C[:, j] = (fp - fm) / (2 * h), (yp - ym) / (2 * h)
    h = rel * (1.0 + abs(at_input))
    (fp, yp), (fm, ym) = ev(x0, at_input + h), ev(x0, at_input - h)
    return A, ((fp - fm) / (2 * h))[:, None], C, ((yp - ym) / (2 * h))[:, None]


def _assert_matrices_close(fd, lin, rtol=1e-5):
    for name, M, N in zip("ABCD", fd, (lin.A, lin.B, lin.C, lin.D)):
        scale = max(np.max(np.abs(N)), 1e-300)
        np.testing.assert_allclose(M, N, rtol=rtol, atol=rtol * scale, err_msg=name)


def test_linearization_matches_finite_differences_at_default():
    d = build_esea(P)
    lin = linearize(d, "force_reference", "force", equilibrium="taylor")
    assert lin.linearization == "taylor"
    np.testing.assert_array_equal(lin.operating_point["residual"], 0.0)   # rest: equilibrium
    x0 = d.CreateDefaultContext().get_continuous_state_vector().CopyToVector()
    _assert_matrices_close(_finite_difference(d, "force_reference", "force", x0, 0.0), lin)
    # spot values: the current row is -R/L, the PID filter pole -2 pi 10 kHz
    labels = list(lin.state_labels)
    ii = labels.index("motor[2]")
    np.testing.assert_allclose(lin.A[ii, ii], -P.motor.armature_resistance
                               / P.motor.armature_inductance, rtol=1e-12)
    assert np.any(np.isclose(np.diag(lin.A), -2 * np.pi * 10e3, rtol=1e-12))
    # 'require' agrees with 'taylor' at this equilibrium
    eq = linearize(d, "force_reference", "force")
    np.testing.assert_allclose(eq.A, lin.A, rtol=1e-12, atol=0)


def test_linearization_matches_finite_differences_lossy_screw_off_equilibrium():
    """A screw with efficiency 0.9 makes the model piecewise (power-direction branch); at a
    moving, loaded state away from the branch switch the Taylor model still matches FD."""
    p = P.replace(transmission=dataclasses.replace(P.transmission, efficiency=0.9))
    d = build_esea(p)
    x0 = np.array([0.2, 30.0, 1.5, -1e-4, 2e-3, 0.3, -4.0])   # motor, arm, PID states
    at = {"state": x0, "inputs": {"force_reference": 5.0}}
    lin = linearize(d, "force_reference", "force", at=at, equilibrium="taylor")
    assert np.max(np.abs(lin.operating_point["residual"])) > 1.0      # not an equilibrium
    _assert_matrices_close(_finite_difference(d, "force_reference", "force", x0, 5.0), lin)


# ------------------------------------------------------------------------------- closed loop

def test_closed_loop_continuous_and_sampled_steps_agree_and_reach_1N():
    res = {}
    for form in ("continuous", "sampled"):
        res[form] = simulate(build_esea(P, controller=form), 0.1, inputs={"force_reference": 1.0},
                             log=["force", "voltage"], log_period=1e-4, integrator="runge_kutta3",
                             accuracy=1e-6, max_step=1e-4)
    fc, fs = res["continuous"]["force"], res["sampled"]["force"]
    t = res["continuous"].time
    # Table 2's gains on this plant: ~6 % overshoot at ~12 ms, settled by 20 ms
    assert 1.03 < fc.max() < 1.09
    assert 0.009 < t[np.argmax(fc)] < 0.015
    np.testing.assert_allclose(fs.max(), fc.max(), rtol=0.02)
    np.testing.assert_allclose(fs[-1], fc[-1], rtol=0.02)
    np.testing.assert_allclose(fc[-1], 1.0, rtol=5e-3)
    np.testing.assert_allclose(fs[-1], 1.0, rtol=5e-3)
    # the sampled drive saturates at the 48 V supply (the first derivative kick), the
    # continuous form does not saturate
    assert np.max(np.abs(res["sampled"]["voltage"])) <= P.supply_voltage + 1e-12
    assert np.max(np.abs(res["continuous"]["voltage"])) > P.supply_voltage
    # the model is linear: the simulated continuous step is the linearization's step response
    lin = linearize(build_esea(P), "force_reference", "force")
    y = control.step_response(lin, t).outputs.ravel()
    np.testing.assert_allclose(fc, y, atol=1e-4)
    # integral action: unit DC gain, and the slow PI-zero tail has died out by 3 s
    np.testing.assert_allclose(control.dcgain(lin), 1.0, rtol=1e-10)
    tt = np.linspace(0, 3.0, 3001)
    np.testing.assert_allclose(control.step_response(lin, tt).outputs.ravel()[-1], 1.0,
                               rtol=1e-4)
    assert np.max(lin.poles().real) < 0


# ------------------------------------------------------------------------------- impedance

def test_imposed_motion_impedance_tends_to_spring_at_high_frequency():
    """Z = -s G(s), G: load_velocity -> force (force on the load, so force_sign=-1). Above the
    force-loop band the motor side cannot follow and Z -> k + c s of the series spring; below
    it the force control makes the actuator far softer than its spring."""
    for controller in ("continuous", "open_loop"):
        G = linearize(build_esea(P, controller=controller, load_mode="imposed"),
                      "load_velocity", "force")
        Z = output_impedance(G, force_sign=-1)
        for f, tol in ((1e3, 1e-2), (1e4, 1e-3), (1e5, 1e-5)):
            s = 2j * np.pi * f
            z = complex(Z(s))
            spring = K_SPRING + C_SPRING * s
            assert abs(z - spring) / abs(spring) < tol, (controller, f, z)
            np.testing.assert_allclose(z.real, K_SPRING, rtol=tol)
    Zc = output_impedance(linearize(build_esea(P, load_mode="imposed"), "load_velocity", "force"),
                          force_sign=-1)
    assert abs(Zc(2j * np.pi * 0.01)) < 1e-4 * K_SPRING
    assert abs(Zc(2j * np.pi * 1.0)) < 0.05 * K_SPRING
    # open loop, low frequency: the spring in series with the 417 kg reflected inertia J / r^2
    Zo = output_impedance(linearize(build_esea(P, controller="open_loop", load_mode="imposed"),
                                    "load_velocity", "force"), force_sign=-1)
    s100 = 2j * np.pi * 100.0
    m_ref = P.motor.rotor_inertia / R_TRANS ** 2
    np.testing.assert_allclose(m_ref, 417.16, rtol=1e-4)
    spring = K_SPRING + C_SPRING * s100
    assert abs(Zo(s100) - spring) / abs(spring) < 3 * abs(spring) / (m_ref * abs(s100) ** 2)


def test_builder_validates_the_merged_load_mode():
    """issue 17: ``build_esea(P.replace(arm=None), load_mode="external")`` was refused because the
    parameters were validated on their own (unmerged) load mode."""
    d = build_esea(P.replace(arm=None), load_mode="external")
    assert [d.get_input_port(i).get_name() for i in range(d.num_input_ports())] == \
        ["force_reference", "load_position", "load_velocity"]
    assert d.GetOutputPort("load_force").size() == 1
    # the same diagram as from parameters that carry the mode themselves
    d2 = build_esea(P.replace(arm=None, load_mode="external"))
    assert d2.num_continuous_states() == d.num_continuous_states() == 5
    with pytest.raises(ValueError, match=r"load_mode = 'free' is not allowed"):
        build_esea(P.replace(arm=None), load_mode="free")
