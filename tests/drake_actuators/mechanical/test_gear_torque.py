import dataclasses

import pytest
from pydrake.autodiffutils import AutoDiffXd

from drake_actuators.mechanical.gear_torque import GearJointTorque, LockedGearTorque
from diagrams.cases.penzlin_2019 import PENZLIN_2019_HARMONIC_DRIVE as P
from drake_actuators.mechanical.harmonic_drive import efficiency
from tests.conformity import fix_inputs

UNIT = dataclasses.replace(P, k0=1.0, k1=0.0, k2=0.0, a0=1.0, a1=0.0, a2=0.0, a3=0.0)


def _outputs(system, inputs):
    c = system.CreateDefaultContext()
    fix_inputs(system, c, inputs)
    return {system.get_output_port(i).get_name(): system.get_output_port(i).Eval(c)[0]
            for i in range(system.num_output_ports())}


def test_locked_gear_solves_eq5_at_rest():
    tau = _outputs(LockedGearTorque(P), {"motor_torque": 0.3})["joint_torque"]
    # eq. (5) at w_m = 0: tau_out = r_g tau_m f(0, tau_out), forward branch
    assert tau == pytest.approx(P.ratio * 0.3 * float(efficiency(P, 0.0, tau)), rel=1e-12)
    assert 0.13 * 15.0 < tau < 15.0
    assert _outputs(LockedGearTorque(UNIT), {"motor_torque": 0.3})["joint_torque"] == \
        pytest.approx(15.0, rel=1e-15)
    # the Expression form on variables is the solve as an opaque function of the gear torque
    # (structure only), so Drake's feedthrough analysis is cheap and finds the declared one
    g = LockedGearTorque(P)
    assert g.ToSymbolicMaybe() is not None
    assert g.HasDirectFeedthrough(0, 0)
    ad = g.ToAutoDiffXd()
    c = ad.CreateDefaultContext()
    ad.GetInputPort("motor_torque").FixValue(c, [AutoDiffXd(0.3, [1.0])])
    y = ad.GetOutputPort("joint_torque").Eval(c)[0]
    assert y.value() == tau
    h = 1e-6  # d tau_out / d tau_m against a central difference of the float system
    fd = (_outputs(g, {"motor_torque": 0.3 + h})["joint_torque"]
          - _outputs(g, {"motor_torque": 0.3 - h})["joint_torque"]) / (2 * h)
    assert y.derivatives()[0] == pytest.approx(fd, rel=1e-7)
    with pytest.raises(TypeError, match="LockedGearTorque: params must be HarmonicDriveParams"):
        LockedGearTorque(0.5)


def test_gear_joint_torque_both_branches():
    ins = {"motor_torque": 0.2, "load_torque": -1.5, "angle": 0.3, "angular_velocity": 2.0}
    y = _outputs(GearJointTorque(P), ins)
    wm = P.ratio * 2.0
    T = P.ratio * (0.2 - P.motor_damping * wm)
    f = float(efficiency(P, wm, y["output_torque"]))
    assert y["motor_angular_velocity"] == wm and y["mechanical_power_in"] == 0.2 * wm
    assert y["output_torque"] == pytest.approx(T * f, rel=1e-12)          # motor drives
    assert y["joint_torque"] == y["output_torque"] - 1.5
    assert y["efficiency"] == f
    # back-driven (T w_m < 0): T = tau_out f, the output torque exceeds T in magnitude
    yb = _outputs(GearJointTorque(P), dict(ins, angular_velocity=-2.0))
    Tb = P.ratio * (0.2 + P.motor_damping * wm)
    fb = float(efficiency(P, -wm, yb["output_torque"]))
    assert yb["output_torque"] == pytest.approx(Tb / fb, rel=1e-12)
    # lossless map: tau_out = r_g (tau_m - d w_m)
    yu = _outputs(GearJointTorque(UNIT), ins)
    assert yu["output_torque"] == pytest.approx(T, rel=1e-14)
    g = GearJointTorque(P)
    ad = g.ToAutoDiffXd()
    c = ad.CreateDefaultContext()
    for n, v in ins.items():
        ad.GetInputPort(n).FixValue(c, [v])
    assert ad.GetOutputPort("joint_torque").Eval(c)[0].value() == y["joint_torque"]
    assert g.ToSymbolic() is not None
    with pytest.raises(TypeError, match="GearJointTorque: params must be HarmonicDriveParams"):
        GearJointTorque(UNIT.ratio)


def test_the_symbolic_form_on_variables_is_opaque_with_the_law_s_dependencies():
    """On symbolic variables the solve is harmonic_drive_output_torque(B, w_m): Drake's sparsity
    analysis of GearJointTorque gives the law's true dependencies (it walked the unrolled Newton
    tree for minutes before), and the compiled path refuses the opaque function."""
    from pydrake.symbolic import Expression, ExpressionKind, Variable

    from simulation.compiled import _Opaque, _tree_size
    from drake_actuators.mechanical.harmonic_drive import OPAQUE_TORQUE, solve_output_torque
    B, w = Variable("B"), Variable("w")
    tau = solve_output_torque(P, Expression(B), Expression(w))
    assert tau.get_kind() == ExpressionKind.UninterpretedFunction
    assert tau.to_string().startswith(OPAQUE_TORQUE) and tau.GetVariables().size() == 2
    # constants still give the closed Newton expression, equal to the float law
    c = solve_output_torque(P, Expression(12.0), Expression(30.0))
    assert c.Evaluate() == pytest.approx(float(solve_output_torque(P, 12.0, 30.0)), rel=1e-12)
    g = GearJointTorque(P)
    names = [g.get_output_port(o).get_name() for o in range(g.num_output_ports())]
    feeds = {g.get_input_port(i).get_name(): {n for o, n in enumerate(names)
                                              if g.HasDirectFeedthrough(i, o)}
             for i in range(g.num_input_ports())}
    assert feeds["angle"] == set()
    assert feeds["load_torque"] == {"joint_torque"}
    assert feeds["motor_torque"] == set(names) - {"motor_angular_velocity"}
    assert feeds["angular_velocity"] == set(names)
    with pytest.raises(_Opaque, match=OPAQUE_TORQUE):     # the compiled path keeps the leaf
        _tree_size([tau + 1.0])
