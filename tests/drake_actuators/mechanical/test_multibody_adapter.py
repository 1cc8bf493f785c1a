import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.framework import DiagramBuilder

from drake_actuators.mechanical.multibody_adapter import PointContactAdapter

P_B = np.array([0.3, -0.1, 0.2])
DIR = np.array([2.0, 0.0, 0.0])      # normalised to +x by the adapter


def _free_body_with_adapter():
    b = DiagramBuilder()
    plant = b.AddSystem(MultibodyPlant(time_step=0.0))
    body = plant.AddRigidBody("box", SpatialInertia(1.0, np.zeros(3), UnitInertia(1.0, 1.0, 1.0)))
    plant.Finalize()
    a = b.AddSystem(PointContactAdapter(body.index(), P_B, DIR))
    b.Connect(plant.get_body_poses_output_port(), a.GetInputPort("body_poses"))
    b.Connect(plant.get_body_spatial_velocities_output_port(),
              a.GetInputPort("body_spatial_velocities"))
    b.Connect(a.GetOutputPort("spatial_force"), plant.get_applied_spatial_force_input_port())
    b.ExportInput(a.GetInputPort("force"), "force")
    d = b.Build()
    return d, plant, body, a


def test_position_velocity_and_force_of_the_point():
    d, plant, body, a = _free_body_with_adapter()
    ctx = d.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    X = RigidTransform(RollPitchYaw(0.3, -0.2, 0.5), [1.0, 2.0, -0.5])
    plant.SetFreeBodyPose(pc, body, X)
    w, v = np.array([0.4, -0.7, 1.1]), np.array([0.5, 0.2, -0.3])
    from pydrake.multibody.math import SpatialVelocity
    plant.SetFreeBodySpatialVelocity(pc, body, SpatialVelocity(w, v))
    d.GetInputPort("force").FixValue(ctx, [3.0])
    ac = a.GetMyContextFromRoot(ctx)
    p_WP = X.multiply(P_B)
    v_WP = v + np.cross(w, X.rotation().multiply(P_B))
    assert a.GetOutputPort("position").Eval(ac)[0] == pytest.approx(p_WP[0], rel=1e-14)
    assert a.GetOutputPort("velocity").Eval(ac)[0] == pytest.approx(v_WP[0], rel=1e-14)
    (F,) = a.GetOutputPort("spatial_force").Eval(ac)
    assert F.body_index == body.index()
    np.testing.assert_array_equal(F.p_BoBq_B, P_B)
    np.testing.assert_array_equal(F.F_Bq_W.translational(), [3.0, 0.0, 0.0])
    np.testing.assert_array_equal(F.F_Bq_W.rotational(), np.zeros(3))
    # the plant feels f n at P: linear acceleration f / m along +x (no gravity coupling in x)
    a_lin = plant.EvalTimeDerivatives(pc).CopyToVector()[-3:]
    assert a_lin[0] == pytest.approx(3.0, rel=1e-12)
    # declared dependencies: no feedthrough force -> position/velocity
    f_in = a.GetInputPort("force").get_index()
    assert not a.HasDirectFeedthrough(f_in, a.GetOutputPort("position").get_index())
    assert not a.HasDirectFeedthrough(f_in, a.GetOutputPort("velocity").get_index())


def test_converts_with_the_plant_and_checks_its_arguments():
    d, plant, body, a = _free_body_with_adapter()
    ad = d.ToAutoDiffXd()
    sym = d.ToSymbolic()
    assert ad is not None and sym is not None
    ctx, ctx_ad = d.CreateDefaultContext(), ad.CreateDefaultContext()
    d.GetInputPort("force").FixValue(ctx, [3.0])
    ad.GetInputPort("force").FixValue(ctx_ad, [3.0])
    x = d.EvalTimeDerivatives(ctx).CopyToVector()
    x_ad = [e.value() for e in ad.EvalTimeDerivatives(ctx_ad).CopyToVector()]
    np.testing.assert_allclose(x_ad, x, rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="direction_W"):
        PointContactAdapter(body.index(), [0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="finite 3-vectors"):
        PointContactAdapter(body.index(), [0, 0], [1, 0, 0])
