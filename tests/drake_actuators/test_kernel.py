"""The component kernel: construction record, generated copy constructor, params check, key."""

import sys

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem_

from drake_actuators import compiled
from drake_actuators.kernel import component, component_key
from drake_actuators.mechanical.arm_joint import ArmJoint, ArmJointParams, UR5_JOINT1


@component("_Scaled_", scope=sys.modules[__name__])
def _Scaled_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, gain=2.0, table=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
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
    a, b = ArmJoint(UR5_JOINT1), ArmJoint(ArmJointParams())
    assert component_key(a) == component_key(b)            # equal frozen dataclasses
    c = ArmJoint(UR5_JOINT1.replace(length=0.9))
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
    from diagrams.arm_safety import ARM_SAFETY, _build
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
