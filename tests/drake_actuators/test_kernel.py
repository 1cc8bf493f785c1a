"""The component kernel: construction record, generated copy constructor, params check, key."""

import sys

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem_

from simulation import compiled
from drake_actuators.kernel import (component, component_key, continuous_state,
                                    discrete_outputs, keyed_output, law_outputs, scalar_output,
                                    vector_inputs)
from diagrams.cases.arm_safety import JOINT1
from drake_actuators.mechanical.arm_joint import ArmJoint, ArmJointParams


@component("_Scaled_", scope=sys.modules[__name__])
def _Scaled_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, gain=2.0, table=None, converter=None):
            self.gain = gain
            self._u = self.DeclareVectorInputPort("u", 1)
            self.DeclareVectorOutputPort("y", 1, self._calc)

        def _calc(self, context, out):
            out.SetAtIndex(0, self.gain * self._u.Eval(context)[0])

    return Impl


_Scaled = _Scaled_[None]


def test_scalar_conversion_replays_the_constructor_arguments():
    leaf = _Scaled(gain=3.5)
    for other in (leaf.ToAutoDiffXd(), leaf.ToSymbolic()):
        assert other.gain == 3.5
        assert other._construction == ((), {"gain": 3.5})
    ad = leaf.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    from pydrake.autodiffutils import AutoDiffXd
    ad.get_input_port(0).FixValue(ctx, [AutoDiffXd(2.0, np.array([1.0]))])
    y = ad.get_output_port(0).Eval(ctx)[0]
    assert y.value() == 7.0 and y.derivatives()[0] == 3.5


def test_key_equal_for_equal_arguments_and_class():
    a, b = ArmJoint(JOINT1), ArmJoint(JOINT1.replace())    # equal, not the same object
    assert component_key(a) == component_key(b)            # equal frozen dataclasses
    c = ArmJoint(JOINT1.replace(length=0.9))
    assert component_key(a) != component_key(c)
    assert component_key(a) != component_key(a.ToAutoDiffXd())   # the scalar type is in it
    assert component_key(_Scaled(table=np.ones(3))) is None      # unhashable argument
    from pydrake.systems.primitives import Gain
    assert component_key(Gain(1.0, 1)) is None                   # not a kernel component


def test_params_of_the_wrong_class_is_a_type_error_naming_the_component():
    with pytest.raises(TypeError, match="ArmJoint: params must be ArmJointParams, got float"):
        ArmJoint(1.0)
    with pytest.raises(TypeError, match="ArmJoint: params must be ArmJointParams, got str"):
        ArmJoint(params="UR5")


def test_compiled_path_checks_each_component_once_per_process(monkeypatch):
    from diagrams.arm_safety import _build
    from diagrams.cases.arm_safety import ARM_SAFETY
    calls = []
    real = compiled._symbolic_differs
    monkeypatch.setattr(compiled, "_symbolic_differs",
                        lambda *a, **k: calls.append(type(a[0]).__name__) or real(*a, **k))
    monkeypatch.setattr(compiled, "_CHECKED", {})

    def build():
        return _build("cea", "constrained", None, "none", 0.025, ARM_SAFETY, 0,
                      {"contact_force"}, "leaf", "small_angle")[0]
    first = compiled.compile_diagram(build())
    n_first = len(calls)
    assert any("ArmJoint" in c for c in calls)
    second = compiled.compile_diagram(build())
    # the kernel components are not checked again; Drake's primitives (no key) are
    assert not any("ArmJoint" in c or "CEAController" in c for c in calls[n_first:])
    assert len(calls) - n_first < n_first
    # and the compiled diagrams are the same systems
    assert [s.get_name() for s in first.GetSystems()] == \
        [s.get_name() for s in second.GetSystems()]


@component("_Oscillator_", scope=sys.modules[__name__])
def _Oscillator_(T):
    """x'' = -k x + u with the kernel's output factories: scalar_output, keyed_output and
    continuous_state (the accessor the law reads)."""
    class Impl(LeafSystem_[T]):
        def _construct(self, k=4.0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.k = k
            self.DeclareContinuousState(2)
            self._u = self.DeclareVectorInputPort("u", 1)
            state = {self.all_state_ticket()}
            self.DeclareVectorOutputPort("position", 1,
                                         scalar_output(lambda c: continuous_state(c)[0]),
                                         prerequisites_of_calc=state)
            for name in ("stored_energy", "power"):
                self.DeclareVectorOutputPort(name, 1, keyed_output(self.law, name))
            self.DeclareVectorOutputPort("velocity", 1, keyed_output(continuous_state, 1),
                                         prerequisites_of_calc=state)

        def law(self, context):
            x, v = continuous_state(context)
            return {"stored_energy": 0.5 * self.k * x * x + 0.5 * v * v,
                    "power": self._u.Eval(context)[0] * v}

        def DoCalcTimeDerivatives(self, context, derivatives):
            x, v = continuous_state(context)
            a = -self.k * x + self._u.Eval(context)[0]
            derivatives.get_mutable_vector().SetFromVector([v, a])

    return Impl


_Oscillator = _Oscillator_[None]


def test_continuous_state_is_the_state_as_a_tuple_of_scalars():
    sys_ = _Oscillator()
    ctx = sys_.CreateDefaultContext()
    ctx.SetContinuousState([0.3, -1.25])
    assert continuous_state(ctx) == (0.3, -1.25)
    assert all(type(v) is float for v in continuous_state(ctx))
    ad = sys_.ToAutoDiffXd()
    actx = ad.CreateDefaultContext()
    from pydrake.autodiffutils import AutoDiffXd
    actx.SetContinuousState([AutoDiffXd(0.3, np.array([1.0, 0.0])),
                             AutoDiffXd(-1.25, np.array([0.0, 1.0]))])
    x, v = continuous_state(actx)
    assert (x.value(), v.value()) == (0.3, -1.25)
    assert list(v.derivatives()) == [0.0, 1.0]


def test_scalar_and_keyed_outputs_write_the_law_values():
    sys_ = _Oscillator(k=2.0)
    ctx = sys_.CreateDefaultContext()
    ctx.SetContinuousState([0.5, 3.0])
    sys_.get_input_port(0).FixValue(ctx, [1.5])
    out = {sys_.get_output_port(i).get_name(): sys_.get_output_port(i).Eval(ctx)[0]
           for i in range(sys_.num_output_ports())}
    assert out == {"position": 0.5, "velocity": 3.0,
                   "stored_energy": 0.5 * 2.0 * 0.5 * 0.5 + 0.5 * 3.0 * 3.0, "power": 1.5 * 3.0}
    # the declared dependencies are kept: position and velocity do not feed through from u
    assert not sys_.HasDirectFeedthrough(0, 0) and not sys_.HasDirectFeedthrough(0, 3)
    assert sys_.HasDirectFeedthrough(0, 2)
    # and the factories convert with the system (symbolic: the law's expression)
    sym = sys_.ToSymbolic()
    sctx = sym.CreateDefaultContext()
    from pydrake.symbolic import Expression, Variable
    u = Variable("u")
    sym.get_input_port(0).FixValue(sctx, [Expression(u)])
    sctx.SetContinuousState([Expression(0.5), Expression(3.0)])
    assert sym.GetOutputPort("power").Eval(sctx)[0].EqualTo(3.0 * u)


def test_a_migrated_component_has_the_kernel_copy_and_check():
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA_MOTOR
    from drake_actuators.electrical.dc_motor import DCMotor
    from drake_actuators.mechanical.rotary import RotaryInertia, RotaryInertiaParams
    m = DCMotor(LEAL_JUNIOR_2016_ESEA_MOTOR)
    assert m.ToAutoDiffXd()._construction == ((LEAL_JUNIOR_2016_ESEA_MOTOR,), {})
    assert component_key(m) == component_key(DCMotor(LEAL_JUNIOR_2016_ESEA_MOTOR))
    with pytest.raises(TypeError, match="DCMotor: params must be DCMotorParams, got dict"):
        DCMotor({})
    # the _two_ended factories: the component named by the factory's template name
    with pytest.raises(TypeError, match="RotaryInertia: params must be RotaryInertiaParams, "
                                        "got float"):
        RotaryInertia(1.0)
    assert RotaryInertia(RotaryInertiaParams(inertia=2.0)).ToSymbolic().params.inertia == 2.0


def test_state_and_law_outputs_declare_ports_with_their_dependencies():
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA_MOTOR as P
    from drake_actuators.electrical.dc_motor import DCMotor
    m = DCMotor(P)
    names = [m.get_output_port(i).get_name() for i in range(m.num_output_ports())]
    assert names == ["angle", "angular_velocity", "current", "torque", "electrical_power",
                     "stored_energy", "loss_power"]
    ctx = m.CreateDefaultContext()
    m.GetInputPort("voltage").FixValue(ctx, [12.0])
    m.GetInputPort("load_torque").FixValue(ctx, [0.0])
    ctx.SetContinuousState([0.1, 20.0, 2.0])
    ev = {n: m.GetOutputPort(n).Eval(ctx)[0] for n in names}
    assert ev["angle"] == 0.1 and ev["angular_velocity"] == 20.0 and ev["current"] == 2.0
    assert ev["torque"] == pytest.approx(P.torque_constant * 2.0, rel=1e-15)
    assert ev["electrical_power"] == pytest.approx(24.0, rel=1e-15)
    assert ev["stored_energy"] == pytest.approx(0.5 * P.rotor_inertia * 400
                                                + 0.5 * P.armature_inductance * 4, rel=1e-15)
    assert ev["loss_power"] == pytest.approx(P.armature_resistance * 4
                                             + P.viscous_friction * 400, rel=1e-15)
    # state-only ports carry no feedthrough; the electrical power reads the voltage
    for n in names:
        for u in range(2):
            feeds = m.HasDirectFeedthrough(u, m.GetOutputPort(n).get_index())
            assert feeds == (n == "electrical_power" and u == 0), (n, u)


@component("_Inputs_", scope=sys.modules[__name__])
def _Inputs_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, sized=False, converter=None):
            names = {"voltage": 2, "angle": 1} if sized else ["angle", "angular_velocity"]
            self.ports = vector_inputs(self, names)

    return Impl


def test_vector_inputs_declares_the_ports_in_order_and_returns_them():
    pair = _Inputs_[None]()
    assert [(p.get_name(), p.size(), p.get_index()) for p in pair.ports] == \
        [("angle", 1, 0), ("angular_velocity", 1, 1)]
    assert pair.num_input_ports() == 2
    sized = _Inputs_[None](True)
    assert [(p.get_name(), p.size()) for p in sized.ports] == [("voltage", 2), ("angle", 1)]


@component("_OwnOpening_", scope=sys.modules[__name__], params=ArmJointParams, opening=False)
def _OwnOpening_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params=JOINT1, scale=2.0, converter=None):
            LeafSystem_[T].__init__(self, converter)          # opening=False: its own
            self.params = params.replace(length=scale * params.length)
            self.DeclareVectorOutputPort("length", 1, scalar_output(lambda c: self.params.length))

    return Impl


@component("_Sampled_", scope=sys.modules[__name__])
def _Sampled_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, converter=None):
            self._u = self.DeclareVectorInputPort("u", 1)
            self._xd = self.DeclareDiscreteState(4)
            discrete_outputs(self, self._xd, {"pair": (3, 1), "first": 0})
            law_outputs(self, self._law, {"doubled": "twice", "u": "u"}, depends=None)

        def _law(self, context):
            u = self._u.Eval(context)[0]
            return {"twice": 2.0 * u, "u": u}

    return Impl


def test_the_kernel_opens_the_component_unless_told_not_to():
    leaf = ArmJoint(JOINT1)                          # its _construct has no opening
    assert leaf.params is JOINT1 and leaf.ToSymbolic().params is JOINT1
    own = _OwnOpening_[None](JOINT1, scale=3.0)
    assert own.params.length == 3.0 * JOINT1.length
    assert own.ToAutoDiffXd().params == own.params       # the copy replays the arguments
    with pytest.raises(TypeError, match="_OwnOpening: params must be ArmJointParams, got float"):
        _OwnOpening_[None](1.0)
    with pytest.raises(TypeError, match="ArmJoint: params must be ArmJointParams, got int"):
        ArmJoint(params=3)                               # by its name, too


def test_discrete_and_renamed_law_outputs():
    sys_ = _Sampled_[None]()
    names = [sys_.get_output_port(i).get_name() for i in range(sys_.num_output_ports())]
    assert names == ["pair", "first", "doubled", "u"]
    assert [sys_.get_output_port(i).size() for i in range(4)] == [2, 1, 1, 1]
    ctx = sys_.CreateDefaultContext()
    ctx.SetDiscreteState([10.0, 11.0, 12.0, 13.0])
    sys_.get_input_port(0).FixValue(ctx, [1.5])
    assert list(sys_.GetOutputPort("pair").Eval(ctx)) == [13.0, 11.0]
    assert sys_.GetOutputPort("first").Eval(ctx)[0] == 10.0
    assert sys_.GetOutputPort("doubled").Eval(ctx)[0] == 3.0
    # the discrete-state ports do not feed through from the input; the law's do
    assert [sys_.HasDirectFeedthrough(0, i) for i in range(4)] == [False, False, True, True]


@component("_Misnamed_", scope=sys.modules[__name__])
def _Misnamed_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, converter=None):
            self._u = self.DeclareVectorInputPort("u", 1)
            law_outputs(self, self._law, ["twice", "thrice"], depends=None)

        def _law(self, context):
            return {"twice": 2.0 * self._u.Eval(context)[0]}

    return Impl


def test_a_port_whose_key_the_law_lacks_names_the_key_and_the_law_s_keys():
    sys_ = _Misnamed_[None]()
    ctx = sys_.CreateDefaultContext()
    sys_.get_input_port(0).FixValue(ctx, [1.0])
    assert sys_.GetOutputPort("twice").Eval(ctx)[0] == 2.0
    with pytest.raises(KeyError, match=r"returned no entry 'thrice' \(it returns \['twice'\]\)"):
        sys_.GetOutputPort("thrice").Eval(ctx)
