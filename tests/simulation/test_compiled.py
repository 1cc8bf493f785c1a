"""The compiled path (simulation.compiled): fused groups give the original trajectories,
linearizations and ports; the code printer agrees with Drake's own Expression evaluation."""

import math

import numpy as np
import pytest
from pydrake.symbolic import (Expression, Variable, atan2, cos, if_then_else, logical_and, sqrt,
                              tanh)
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from diagrams.arm_safety import build_arm_collision as _build_arm_collision
from diagrams.cases import arm_safety as case
from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA
from diagrams.esea import build_esea
from simulation.compiled import (CompileError, FloatOnlySystem, codegen, compile_diagram,
                                      transfer_state)


def build_arm_collision(actuator, **kw):
    """The collision diagram on the paper's set-up."""
    return _build_arm_collision(actuator, params=case.ARM_SAFETY, **kw)


def _run(diagram, t_final, outputs, inputs=None, step=None, accuracy=None):
    """Simulate with a fixed-step RK2 (``step``) or error-controlled RK3 (``accuracy``); return
    {output: samples} and the integrator's step count."""
    b = DiagramBuilder()
    b.AddSystem(diagram)
    for name, value in (inputs or {}).items():
        src = b.AddSystem(ConstantVectorSource([value]))
        b.Connect(src.get_output_port(), diagram.GetInputPort(name))
    sinks = {}
    for name in outputs:
        port = diagram.GetOutputPort(name)
        sinks[name] = b.AddSystem(VectorLogSink(port.size()))
        b.Connect(port, sinks[name].get_input_port())
    sim = Simulator(b.Build())
    if step:
        ResetIntegratorFromFlags(sim, "runge_kutta2", step)
    else:
        ResetIntegratorFromFlags(sim, "runge_kutta3", 1e-3)
        sim.get_mutable_integrator().set_target_accuracy(accuracy)
    sim.Initialize()
    sim.AdvanceTo(t_final)
    logs = {n: s.FindLog(sim.get_context()).data() for n, s in sinks.items()}
    return logs, sim.get_integrator().get_num_steps_taken()


def _port_names(d):
    return ([d.get_input_port(i).get_name() for i in range(d.num_input_ports())],
            [d.get_output_port(i).get_name() for i in range(d.num_output_ports())])


@pytest.mark.parametrize("backend", ["drake", "python", "numba"])
def test_esea_compiled_trajectory_equals_original_at_fixed_step(backend):
    if backend == "numba":
        pytest.importorskip("numba")
    d = build_esea(LEAL_JUNIOR_2016_ESEA)
    c = compile_diagram(d, backend=backend)
    assert _port_names(c) == _port_names(d)
    assert c.compile_info["kept"] == {}          # every ESEA leaf converts and is continuous
    outs = ["force", "motor_current", "arm_position"]
    a, _ = _run(d, 0.02, outs, {"force_reference": 1.0}, step=1e-5)
    b, _ = _run(c, 0.02, outs, {"force_reference": 1.0}, step=1e-5)
    for k in outs:
        scale = np.max(np.abs(a[k]))
        assert scale > 0
        np.testing.assert_allclose(b[k], a[k], rtol=0, atol=1e-9 * scale)


def test_esea_compiled_linearization_equals_original():
    import control
    from analysis.linearization import linearize
    d = build_esea(LEAL_JUNIOR_2016_ESEA)
    c = compile_diagram(d)                       # drake backend: C++ systems, AutoDiff-capable
    T1 = linearize(d, input="force_reference", output="force")
    T2 = linearize(c, input="force_reference", output="force")
    w = np.logspace(-1, 3.5, 30)
    H1 = control.frequency_response(T1, w).complex
    H2 = control.frequency_response(T2, w).complex
    np.testing.assert_allclose(H2, H1, rtol=1e-9)


def test_arm_collision_compiled_groups_and_kept_leaves():
    d = build_arm_collision("cea")
    c = compile_diagram(d)
    info = c.compile_info
    # the encoder's own symbolic form leaves out the quantization (so that it linearizes);
    # its compiled_form() keeps it, so it fuses; the sampled controller and detector fuse into
    # one 1 kHz discrete group
    assert info["kept"] == {}
    assert set(info["groups"]["discrete 0.001 s"]) == {"cea_controller", "detector"}
    assert {"joint", "head", "cea_drive", "contact_lever", "reference", "encoder"} <= \
        set(info["groups"]["continuous"])
    outs = ["angle", "contact_force", "motor_torque", "measured_angle"]
    a, _ = _run(d, 0.3, outs, step=1e-4)
    b, _ = _run(c, 0.3, outs, step=1e-4)
    for k in outs:
        np.testing.assert_allclose(b[k], a[k], rtol=0, atol=1e-9 * max(1.0, np.max(np.abs(a[k]))))


def test_arm_collision_compiled_same_steps_and_impact_force_error_controlled():
    from analysis.arm_collision import max_impact_force
    d = build_arm_collision("cea")
    c = compile_diagram(d)
    a, na = _run(d, 1.6, ["contact_force", "angle"], accuracy=1e-3)
    b, nb = _run(c, 1.6, ["contact_force", "angle"], accuracy=1e-3)
    assert abs(nb - na) <= 0.01 * na
    np.testing.assert_allclose(b["angle"][0, -1], a["angle"][0, -1], rtol=1e-6)


def test_transfer_state_maps_every_leaf():
    d = build_arm_collision("cea")
    c = compile_diagram(d)
    cd, cc = d.CreateDefaultContext(), c.CreateDefaultContext()
    x = np.array([1.1, -0.3])
    cd.SetContinuousState(x)
    cd.SetDiscreteState(0, [0.7])
    transfer_state(d, cd, c, cc)
    np.testing.assert_allclose(c.GetOutputPort("angle").Eval(cc), [1.1], rtol=1e-15)
    np.testing.assert_allclose(c.GetOutputPort("angular_velocity").Eval(cc), [-0.3], rtol=1e-15)
    for name in ("contact_force", "actuator_torque", "motor_torque", "friction_torque"):
        np.testing.assert_allclose(c.GetOutputPort(name).Eval(cc), d.GetOutputPort(name).Eval(cd),
                                   rtol=1e-12, atol=1e-12)


def test_codegen_matches_drake_evaluation():
    x, y, t = Variable("x"), Variable("y"), Variable("t")
    e = [2.0 + 3 * x * y + x ** 2 + cos(x) / y + if_then_else(x > y, sqrt(x), 2 * y),
         atan2(y, x) * tanh(t) + Expression(x).__pow__(3) - abs(x - y),
         if_then_else(logical_and(x > 0.5, y < 2.0), x, y)]
    names = {x.get_id(): "x[0]", y.get_id(): "x[1]", t.get_id(): "t"}
    src = codegen({"f": e}, names)
    ns = {"math": math}
    exec(src, ns)
    rng = np.random.default_rng(1)
    for _ in range(20):
        xv, yv, tv = rng.uniform(0.1, 3.0, 3)
        out = np.zeros(3)
        ns["f"](tv, np.array([xv, yv]), np.zeros(0), out)
        env = {x: xv, y: yv, t: tv}
        want = [ei.Evaluate(env) for ei in e]
        np.testing.assert_allclose(out, want, rtol=1e-14)


def test_codegen_shares_common_subexpressions():
    x = Variable("x")
    s = sqrt(x * x + 1.0)
    e = [s * s + s, s]
    src = codegen({"f": e}, {x.get_id(): "x[0]"})
    assert src.count("math.sqrt") == 1


def test_codegen_rejects_a_free_variable():
    x, p = Variable("x"), Variable("p")
    with pytest.raises(CompileError, match="free variable 'p'"):
        codegen({"f": [x + p]}, {x.get_id(): "x[0]"})


class _Ramp(FloatOnlySystem):
    def __init__(self, slope, offset=0.0):
        super().__init__()
        self.slope, self.offset = slope, offset
        self.DeclareVectorOutputPort("y", 1, lambda c, o: o.SetAtIndex(
            0, self.offset + self.slope * c.get_time()))


class _NotRecreatable(LeafSystem):
    def __init__(self):
        super().__init__()
        self.DeclareVectorOutputPort("y", 1, lambda c, o: o.SetAtIndex(0, 1.0))


def test_pneumatic_sensor_with_numeric_only_symbolic_form_is_kept():
    d = build_arm_collision("pa")
    info = compile_diagram(d).compile_info
    assert info["kept"]["pa_pressure_sensor"].startswith("symbolic form needs numeric values")
    assert "pa_controller" in info["groups"]["discrete 0.001 s"]


def test_float_only_system_recreate_and_compile_errors():
    r = _Ramp(2.0, offset=1.0)
    r.set_name("ramp")
    q = r.recreate()
    assert q is not r and q.get_name() == "ramp" and (q.slope, q.offset) == (2.0, 1.0)
    b = DiagramBuilder()
    b.AddNamedSystem("bad", _NotRecreatable())
    b.ExportOutput(b.GetSubsystemByName("bad").get_output_port(0), "y")
    with pytest.raises(CompileError, match="neither be cloned"):
        compile_diagram(b.Build())
    with pytest.raises(TypeError, match="needs a pydrake Diagram"):
        compile_diagram(r)
    with pytest.raises(ValueError, match="backend = 'cuda' is not allowed"):
        compile_diagram(build_esea(LEAL_JUNIOR_2016_ESEA), backend="cuda")


def test_simulate_compiled_switch_and_initial_state_by_subsystem_name():
    from simulation.simulator import simulate
    d = build_esea(LEAL_JUNIOR_2016_ESEA)
    x_arm = [0.002, 0.0]
    kw = dict(inputs={"force_reference": 1.0}, integrator="runge_kutta2", max_step=1e-5,
              log=["force", "arm_position"], initial_state={"arm": x_arm})
    a = simulate(d, 0.01, **kw)
    b = simulate(d, 0.01, compiled=True, **kw)
    assert b["arm_position"][0] == pytest.approx(0.002, rel=1e-15)
    for k in ("force", "arm_position"):
        np.testing.assert_allclose(b[k], a[k], rtol=0, atol=1e-9 * np.max(np.abs(a[k])))
    with pytest.raises(TypeError, match="compiled must be True or False"):
        simulate(d, 0.01, compiled="yes", **kw)


def test_output_of_state_and_input_with_nonzero_default_state():
    """A fused output that depends on an input *and* on a state whose default is not zero runs
    in a stateless SymbolicVectorSystem fed the dynamics system's state; that state is the
    deviation z = x - x0, and the output must see x (regression: it once saw x0 twice)."""
    from drake_actuators.mechanical.arm_joint import GearedMotorParams, SEADrive
    b = DiagramBuilder()
    s = b.AddNamedSystem("sea_drive", SEADrive(case.JOINT1_MOTOR, initial_angle=0.5))
    b.ExportInput(s.GetInputPort("motor_torque"), "motor_torque")
    b.ExportInput(s.GetInputPort("angle"), "angle")
    for name in ("torque", "friction_torque", "stored_energy", "motor_angle"):
        b.ExportOutput(s.GetOutputPort(name), name)
    d = b.Build()
    c = compile_diagram(d)
    assert c.compile_info["groups"]["continuous"] == ["sea_drive"]
    def outputs(system):
        ctx = system.CreateDefaultContext()
        system.GetInputPort("motor_torque").FixValue(ctx, [0.1])
        system.GetInputPort("angle").FixValue(ctx, [0.5001])
        return {k: system.GetOutputPort(k).Eval(ctx)[0]
                for k in ("torque", "friction_torque", "stored_energy", "motor_angle")}

    want, got = outputs(d), outputs(c)
    for k, v in want.items():
        assert got[k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
    assert want["motor_angle"] == pytest.approx(50.0)
    # stuck: the friction holds the motor against tau_M - tau_A/R (both nonzero here)
    assert want["friction_torque"] == pytest.approx(0.1 - 20e3 * (0.5 - 0.5001) / 100)


def test_discrete_group_in_cpp_when_small_python_when_large():
    """A small discrete group (the CEA's controller + detector) runs as a ZeroOrderHold of its
    state sampling a stateless SymbolicVectorSystem; a large one (the PA controller, ~15k tree
    nodes) as generated Python. Both give the original's sequence of states (the 1 kHz motor
    torque at a fixed step equals the Python leaves' to 1e-9, tested above for the CEA)."""
    from pydrake.systems.primitives import ZeroOrderHold
    from simulation.compiled import DISCRETE_SVS_MAX_CHARS, CompiledSubsystem
    kinds = {}
    for act in ("cea", "pa"):
        c = compile_diagram(build_arm_collision(act))
        kinds[act] = {type(s) for s in c.GetSystems()}
    assert ZeroOrderHold in kinds["cea"] and CompiledSubsystem not in kinds["cea"]
    assert CompiledSubsystem in kinds["pa"] and ZeroOrderHold not in kinds["pa"]
    assert DISCRETE_SVS_MAX_CHARS == 30_000
    # the PA's discrete group (generated Python) gives the original's states. The actuator is
    # kept out of the fusion here: alone, its fused law equals the float law to 1e-14
    # (derivatives and outputs at 3,000 points around the operating point, stick band
    # included), but in the fused group the shaft held by the seals at rest (the float law's
    # net torque is exactly 0 there) creeps from 5.6 ms at -5e-6 rad/s, inside the stick band,
    # and a 2e-7 rad difference follows over 50 ms. TODO: find the residual torque of the fused
    # stuck case (the error-controlled MIF agrees to 1e-12).
    outs = ["angle", "contact_force"]          # fresh diagrams: the pressure sensor is seeded
    a, _ = _run(build_arm_collision("pa"), 0.05, outs, step=1e-4)
    b, _ = _run(compile_diagram(build_arm_collision("pa"), exclude=("pa_actuator",)), 0.05,
                outs, step=1e-4)
    for k in outs:
        np.testing.assert_allclose(b[k], a[k], rtol=0, atol=1e-9 * max(1.0, np.max(np.abs(a[k]))))


def test_printed_length_bounds_tree_nodes():
    """_fits decides a tree-size budget from the printed length (C++) when it can: that is
    sound only if every node prints at least one character. Checked on expressions of every
    kind the components use, and on the fused groups of the four arm actuators."""
    from pydrake.symbolic import Variable, abs as sabs, floor, if_then_else, logical_and, \
        max as smax, min as smin, pow as spow, sin
    from simulation.compiled import _fits, _printed_length, _tree_size
    x, y = Variable("x"), Variable("y")
    exprs = [x + 2 * y + 3, x * y * 0.5, spow(x, 3), sin(x) / (1 + y), floor(x / 7.85e-5),
             if_then_else(x > y, smin(x, y), smax(x, 1.0)), sabs(x - y) * -1.0,
             if_then_else(logical_and(x > 0, y < 1), x, if_then_else(x < 0, -x, 0 * y))]
    for e in exprs:
        assert _tree_size([e]) <= _printed_length([e]), e
    assert _fits(exprs, _tree_size(exprs)) and not _fits(exprs, _tree_size(exprs) - 1)


def test_outputs_merged_into_the_dynamics_unless_that_closes_a_loop():
    """compile_diagram puts every output of the continuous group on its dynamics SVS (no
    stateless SVS, each of which costs a derivative evaluation of its dummy state); when a kept
    leaf feeds back an output that has no feedthrough in the original, the merged port would
    close an algebraic loop, and the layout falls back to one SVS per input set. The fallback
    gives the original's trajectory."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Adder, Gain, Integrator, SymbolicVectorSystem

    b = DiagramBuilder()
    x = b.AddNamedSystem("x", Integrator(1))
    add = b.AddNamedSystem("sum", Adder(2, 1))           # x + u: feedthrough from u
    k = b.AddNamedSystem("k", Gain(-2.0, 1))               # kept (excluded): u = -2 x
    b.Connect(x.get_output_port(), add.get_input_port(0))
    b.Connect(k.get_output_port(), add.get_input_port(1))
    b.Connect(k.get_output_port(), x.get_input_port())
    b.Connect(x.get_output_port(), k.get_input_port())
    b.ExportOutput(add.get_output_port(), "y")
    b.ExportOutput(x.get_output_port(), "x")
    d = b.Build()
    c = compile_diagram(d, exclude=("k",))
    assert sum(isinstance(s, SymbolicVectorSystem) for s in c.GetSystems()) == 2  # fell back
    out = []
    for dd in (d, c):
        sim = Simulator(dd)
        ctx = sim.get_mutable_context()
        dd.GetSubsystemByName("x" if dd is d else "compiled_dynamics").GetMyMutableContextFromRoot(
            ctx).SetContinuousState([1.0])          # the SVS holds x - x0 with x0 = 0
        sim.AdvanceTo(0.5)
        out.append([dd.GetOutputPort(n).Eval(ctx)[0] for n in ("x", "y")])
    # x' = -2 x (RK3 at the default accuracy), y = x + u = -x
    assert out[0] == pytest.approx([np.exp(-1.0), -np.exp(-1.0)], rel=1e-4)
    assert out[1] == pytest.approx(out[0], rel=1e-12)
    # the arm's CEA has no such feedback: its outputs merge (dynamics + the discrete update)
    c = compile_diagram(build_arm_collision("cea"))
    assert sum(isinstance(s, SymbolicVectorSystem) for s in c.GetSystems()) == 2


def test_a_law_whose_tree_expands_exponentially_is_kept_not_printed():
    """A law that reuses a sub-expression (a DAG) expands to ~2^18 tree nodes: the per-leaf
    check counts it with the capped walk, which stops at its budget (the printer would build
    the whole tree: the CPEA's geared drive took > 2 GB), and keeps the leaf as it is. (Deeper
    nesting would stall DiagramBuilder.Build itself: its feedthrough analysis walks the tree.)"""
    import sys

    from pydrake.systems.framework import DiagramBuilder, LeafSystem_
    from pydrake.systems.primitives import ConstantVectorSource

    from simulation.compiled import compile_diagram
    from drake_actuators.kernel import component
    from drake_actuators.scalar import cos, sin

    @component("_Nested_", scope=sys.modules[__name__])
    def _Nested_(T):
        class Impl(LeafSystem_[T]):
            def _construct(self, depth=16, converter=None):
                LeafSystem_[T].__init__(self, converter)
                self.depth = depth
                self._u = self.DeclareVectorInputPort("u", 1)
                self.DeclareVectorOutputPort("y", 1, self._calc)

            def _calc(self, context, out):
                e = self._u.Eval(context)[0]
                for _ in range(self.depth):
                    e = 0.5 * (sin(e) + cos(e))     # shared: each level uses the last twice
                out.SetAtIndex(0, e)
        return Impl

    b = DiagramBuilder()
    src = b.AddSystem(ConstantVectorSource([0.5]))
    leaf = b.AddNamedSystem("nested", _Nested_[None]())
    b.Connect(src.get_output_port(), leaf.get_input_port())
    b.ExportOutput(leaf.get_output_port(), "y")
    c = compile_diagram(b.Build())
    kept = c.compile_info["kept"]
    assert any("nested" in k and "larger than" in why for k, why in kept.items()), kept
