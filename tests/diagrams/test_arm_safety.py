import numpy as np
import pytest

from diagrams.arm_actuator import ArmActuatorPorts
from analysis.arm_collision import simulate_arm_collision
from diagrams.arm_safety import (CEAActuator, SEAActuator, head_position_for, make_actuator)
from diagrams.arm_safety import build_arm_collision as _build_arm_collision
from diagrams.cases.arm_safety import ARM_SAFETY, ASSUMPTIONS, COVERING, TRAJECTORY
from drake_actuators.control.joint_control import quintic_reference as _quintic


def build_arm_collision(actuator, **kw):
    return _build_arm_collision(actuator, params=ARM_SAFETY, **kw)


def quintic_reference(t):
    return _quintic(t, TRAJECTORY)


def test_builder_ports_and_names():
    d = build_arm_collision("cea")
    names = [d.get_output_port(i).get_name() for i in range(d.num_output_ports())]
    for n in ("angle", "contact_force", "actuator_torque", "reaction", "motor_torque"):
        assert n in names
    assert d.num_input_ports() == 0
    sea = SEAActuator(ARM_SAFETY.motor, ARM_SAFETY.velocity_cutoff_hz,
                      ARM_SAFETY.controller_stick_velocity)
    d = build_arm_collision(sea, head="unconstrained", covering=COVERING,
                            reaction="wta")
    assert "head_position" in [d.get_output_port(i).get_name() for i in range(d.num_output_ports())]
    with pytest.raises(ValueError, match="head"):
        build_arm_collision("cea", head="soft")
    with pytest.raises(ValueError, match="actuator"):
        make_actuator("hydraulic", ARM_SAFETY)
    assert isinstance(make_actuator("cea", ARM_SAFETY), CEAActuator)
    with pytest.raises(ValueError, match="params.pa is None"):
        make_actuator("pa", ARM_SAFETY.replace(pa=None))
    with pytest.raises(TypeError, match="params"):
        _build_arm_collision("cea")                   # no preset default: params is required
    assert ASSUMPTIONS["motor_inertia"]["value"] == ARM_SAFETY.motor.motor_inertia


def test_head_placement_contact_after_2s():
    xh = head_position_for(ARM_SAFETY)
    assert xh == pytest.approx(0.85 * np.cos(quintic_reference(2.05)[0]))
    cov = COVERING
    assert head_position_for(ARM_SAFETY, cov) == pytest.approx(xh - 0.01)
    # at 2 s the EE is still 12.5 mm (0.25 m/s x 0.05 s) short of the head
    gap = 0.85 * np.cos(quintic_reference(2.0)[0]) - xh
    assert gap == pytest.approx(0.0125, rel=0.02)


def test_multibody_arm_equals_the_leaf_arm_with_the_exact_lever():
    """Issue 8: the arm as a MultibodyPlant (URDF from the same parameters, the head on its end
    effector through the applied spatial force) gives the leaf arm's response when the leaf
    uses the exact lever -L sin(theta) F; eq. (23)'s -L F differs by the 0.35 % of sin(theta)."""
    kw = dict(t_final=2.25, integrator="rk2", max_step=1e-4,
              log=("angle", "contact_force", "actuator_torque", "desired"))
    leaf = simulate_arm_collision("cea", "constrained", contact_lever="exact", **kw)
    mb = simulate_arm_collision("cea", "constrained", arm="multibody", **kw)
    small = simulate_arm_collision("cea", "constrained", **kw)
    assert leaf.mif > 300.0
    np.testing.assert_allclose(mb["angle"], leaf["angle"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(mb["contact_force"], leaf["contact_force"], rtol=0,
                               atol=1e-6 * leaf.mif)
    assert mb.mif == pytest.approx(leaf.mif, rel=1e-8)
    assert small.mif == pytest.approx(leaf.mif, rel=0.01) and small.mif != leaf.mif


def test_arm_option_errors():
    with pytest.raises(ValueError, match="arm = 'urdf'"):
        build_arm_collision("cea", arm="urdf")
    with pytest.raises(ValueError, match="contact_lever"):
        build_arm_collision("cea", contact_lever="approx")
