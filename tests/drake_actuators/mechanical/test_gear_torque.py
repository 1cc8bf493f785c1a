import dataclasses

import pytest
from pydrake.autodiffutils import AutoDiffXd

from drake_actuators.mechanical.gear_torque import GearJointTorque, LockedGearTorque
from drake_actuators.mechanical.harmonic_drive import (PENZLIN_2019_HARMONIC_DRIVE as P,
                                                       efficiency)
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
    # float and AutoDiffXd (no Expression form: Drake's feedthrough analysis of the unrolled
    # Newton solve cost every Build ~3 s); the dependency is the declared one
    g = LockedGearTorque(P)
    assert g.ToSymbolicMaybe() is None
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
