import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize, LogVectorOutput

from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA_LOAD
from drake_actuators.mechanical.mass import Mass, MassParams
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)

P = MassParams(mass=1.261, ground_stiffness=3.0e4, ground_damping=8.08, ground_position=0.002)
OUTPUTS = ["position", "velocity", "ground_force", "stored_energy", "loss_power"]
X = [0.01, -0.3]


def test_ports_and_sizes():
    s = Mass(P)
    assert [s.get_input_port(i).get_name() for i in range(s.num_input_ports())] == ["force"]
    assert [s.get_output_port(i).get_name() for i in range(s.num_output_ports())] == OUTPUTS
    assert all(s.get_output_port(i).size() == 1 for i in range(5))
    assert s.CreateDefaultContext().num_continuous_states() == 2


def test_table1_load():
    assert LEAL_JUNIOR_2016_ESEA_LOAD == MassParams(mass=1.261, ground_stiffness=3.303e6,
                                                    ground_damping=8.08)


def test_outputs_closed_form():
    s = Mass(P)
    ctx = fix_inputs(s, s.CreateDefaultContext(), {"force": 25.0})
    ctx.SetContinuousState(X)
    x, v = X
    y = {n: s.GetOutputPort(n).Eval(ctx)[0] for n in OUTPUTS}
    fg = P.ground_stiffness * (x - 0.002) + P.ground_damping * v
    assert y["position"] == x and y["velocity"] == v
    assert y["ground_force"] == pytest.approx(fg, rel=1e-14)
    assert y["stored_energy"] == pytest.approx(0.5 * P.mass * v ** 2
                                               + 0.5 * P.ground_stiffness * (x - 0.002) ** 2, rel=1e-14)
    assert y["loss_power"] == pytest.approx(P.ground_damping * v ** 2, rel=1e-14)
    xd = s.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose(xd, [v, (25.0 - fg) / P.mass], rtol=1e-14)
    # instantaneous power balance: f v = dE/dt + loss
    dE = P.mass * v * xd[1] + P.ground_stiffness * (x - 0.002) * v
    assert 25.0 * v == pytest.approx(dE + y["loss_power"], rel=1e-12)


@pytest.mark.parametrize("params", [P, LEAL_JUNIOR_2016_ESEA_LOAD])
def test_natural_frequency_and_damping_from_linearization(params):
    s = Mass(params)
    ctx = fix_inputs(s, s.CreateDefaultContext(), {"force": 0.0})
    ctx.SetContinuousState([params.ground_position, 0.0])
    lin = Linearize(s, ctx, input_port_index=s.GetInputPort("force").get_index(),
                    output_port_index=s.GetOutputPort("position").get_index())
    eig = np.linalg.eigvals(lin.A())
    wn = np.sqrt(params.ground_stiffness / params.mass)
    zeta = params.ground_damping / (2 * np.sqrt(params.ground_stiffness * params.mass))
    assert np.abs(eig) == pytest.approx([wn, wn], rel=1e-12)
    assert -eig.real / np.abs(eig) == pytest.approx([zeta, zeta], rel=1e-10)
    assert sorted(eig.imag) == pytest.approx([-wn * np.sqrt(1 - zeta ** 2), wn * np.sqrt(1 - zeta ** 2)],
                                             rel=1e-12)
    np.testing.assert_allclose(lin.B(), [[0.0], [1 / params.mass]], rtol=1e-14)


def test_free_mass_is_double_integrator():
    s = Mass(MassParams(mass=2.0))
    ctx = fix_inputs(s, s.CreateDefaultContext(), {"force": 0.0})
    lin = Linearize(s, ctx)
    np.testing.assert_array_equal(lin.A(), [[0.0, 1.0], [0.0, 0.0]])


def _simulate(params, force, t_final, x0, log_period=None):
    b = DiagramBuilder()
    m = b.AddSystem(Mass(params))
    src = b.AddSystem(ConstantVectorSource([force]))
    b.Connect(src.get_output_port(), m.GetInputPort("force"))
    logs = {n: LogVectorOutput(m.GetOutputPort(n), b, publish_period=log_period)
            for n in OUTPUTS} if log_period else {}
    d = b.Build()
    sim = Simulator(d)
    ctx = m.GetMyContextFromRoot(sim.get_mutable_context())
    ctx.SetContinuousState(x0)
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    sim.get_mutable_integrator().set_maximum_step_size(1e-4)
    sim.AdvanceTo(t_final)
    return m, ctx, {n: lg.FindLog(sim.get_context()) for n, lg in logs.items()}


def test_static_deflection_under_constant_force():
    params = MassParams(mass=1.261, ground_stiffness=3.27e4, ground_damping=80.0, ground_position=0.01)
    F = 45.0
    # settle: decay rate zeta wn = c / (2 m) ~ 31.7 1/s -> 1.5 s is ~48 time constants
    m, ctx, _ = _simulate(params, F, 1.5, [0.01, 0.0])
    x = m.GetOutputPort("position").Eval(ctx)[0]
    assert x == pytest.approx(0.01 + F / params.ground_stiffness, rel=1e-8)
    assert m.GetOutputPort("velocity").Eval(ctx)[0] == pytest.approx(0.0, abs=1e-8)
    assert m.GetOutputPort("ground_force").Eval(ctx)[0] == pytest.approx(F, rel=1e-8)


def test_free_mass_constant_force_closed_form():
    params = MassParams(mass=2.0)
    m, ctx, _ = _simulate(params, 3.0, 0.5, [0.1, 0.2])
    a, t = 3.0 / 2.0, 0.5
    assert m.GetOutputPort("position").Eval(ctx)[0] == pytest.approx(0.1 + 0.2 * t + 0.5 * a * t * t,
                                                                     rel=1e-9)
    assert m.GetOutputPort("velocity").Eval(ctx)[0] == pytest.approx(0.2 + a * t, rel=1e-9)


def test_energy_balance_over_simulated_run():
    params = MassParams(mass=1.261, ground_stiffness=3.27e4, ground_damping=8.0)
    F = 30.0
    m, ctx, log = _simulate(params, F, 0.2, [0.0, 0.5], log_period=2e-5)
    t = log["velocity"].sample_times()
    sig = {n: lg.data()[0] for n, lg in log.items()}
    w_in = np.trapezoid(F * sig["velocity"], t)
    e_loss = np.trapezoid(sig["loss_power"], t)
    dE = sig["stored_energy"][-1] - sig["stored_energy"][0]
    assert e_loss > 0.05 * abs(dE)
    assert w_in == pytest.approx(dE + e_loss, rel=1e-4, abs=1e-5 * sig["stored_energy"].max())


def test_feedthrough_conversion_linearization():
    s = Mass(P)
    check_feedthrough(s, {("force", n): False for n in OUTPUTS})
    ad, sym = check_scalar_conversion(s, {"force": 12.0}, X)
    assert ad.params == P and sym.params == P
    for out in ["velocity", "ground_force", "stored_energy", "loss_power"]:
        check_linearization_fd(s, {"force": 12.0}, X, "force", out)


@pytest.mark.parametrize("field,value", [("mass", 0.0), ("mass", -1.0), ("ground_stiffness", -1.0),
                                         ("ground_damping", -0.1), ("ground_position", float("nan")),
                                         ("mass", float("inf"))])
def test_bad_parameters_name_the_field(field, value):
    kwargs = dict(mass=1.0, ground_stiffness=0.0, ground_damping=0.0, ground_position=0.0)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        MassParams(**kwargs)
