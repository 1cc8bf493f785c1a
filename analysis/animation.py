"""See the collision: an arm-collision run drawn by Drake's Meshcat on the arm's MultibodyPlant.

:func:`collision_animation` replays a run of :func:`analysis.arm_collision.simulate_arm_collision`
(its logged joint angle, and the head position of an unconstrained head) on the
MultibodyPlant of joint 1 (:func:`diagrams.arm_safety.safety_arm_urdf`, the model the
``arm="multibody"`` runs simulate) with visual geometry added: the links as a bar from the joint
axis to the end effector, the end effector, the 1 cm covering around it when the run has one,
and the head. Drake's :class:`~pydrake.geometry.MeshcatVisualizer` records the frames and
``Meshcat.StaticHtml()`` writes a self-contained HTML page (no server needed to watch it), which
the reproduction report puts in its folder and notebook 04 shows inline.

The drawing is kinematic: it shows the simulated motion, it does not simulate again. The head is
a sphere of :data:`HEAD_RADIUS` whose surface is at the head's position of eqs. (22)/(27) (the
paper models the head as a spring-mass along x only; the sphere is for the eye).
"""

from __future__ import annotations

import os

import numpy as np

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pydrake.geometry import Meshcat

    from analysis.arm_collision import ArmRun
    from diagrams.arm_safety import ArmSafetyParams
    from drake_actuators.human.head import CoveringParams

__all__ = ["collision_animation", "HEAD_RADIUS"]

#: Radius [m] of the sphere drawn for the head (an adult head's breadth is ~0.15 m).
HEAD_RADIUS = 0.075


def collision_animation(run: ArmRun, path: str | os.PathLike | None = None,
                        params: ArmSafetyParams | None = None,
                        covering: CoveringParams | None = None,
                        window: tuple[float, float] | None = None, slow_motion: float = 4.0,
                        fps: float = 60.0, meshcat: Meshcat | None = None) -> str:
    """Draw ``run`` (an :class:`~analysis.arm_collision.ArmRun` with ``"angle"`` logged) on the
    arm's MultibodyPlant in Meshcat and return the static HTML (also written to ``path``).

    Parameters
    ----------
    run : ArmRun
        The simulated collision (``run.time``, ``run["angle"]``; ``run["head_position"]`` if
        logged, else the head stays at :func:`~diagrams.arm_safety.head_position_for`).
    path : str, optional
        Where to write the HTML file.
    params : ArmSafetyParams, optional
        The run's parameters (default ``run.params``).
    covering : CoveringParams, optional
        The run's covering, drawn as a translucent sphere of its thickness around the end
        effector (default: none drawn).
    window : (float, float), optional
        The simulated interval to draw [s] (default: 0.15 s before first contact to 0.45 s
        after; the whole run without contact).
    slow_motion : float
        Playback is this many times slower than real time (> 0; default 4).
    fps : float
        Recorded frames per second of playback (> 0).
    meshcat : pydrake.geometry.Meshcat, optional
        An existing Meshcat (e.g. a notebook's); a new one otherwise.
    """
    from pydrake.geometry import (Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba,
                                  Box, Role, Sphere)
    from pydrake.math import RigidTransform
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from diagrams.arm_safety import head_position_for, safety_arm_urdf

    if "angle" not in getattr(run, "signals", {}):
        raise ValueError("collision_animation: the run has no logged 'angle' (simulate it with "
                         "'angle' in log=)")
    for name, v in (("slow_motion", slow_motion), ("fps", fps)):
        if not (isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0
                and np.isfinite(v)):
            raise ValueError(f"collision_animation: {name} = {v!r} is not allowed: must be a "
                             "finite number > 0")
    p = params if params is not None else run.params
    t = np.asarray(run.time, float)
    q = np.ravel(run["angle"])
    force = np.ravel(run["contact_force"]) if "contact_force" in run.signals else None
    if window is None:
        if force is not None and np.any(force > 0):
            tc = t[int(np.argmax(force > 0))]
            window = (max(t[0], tc - 0.15), min(t[-1], tc + 0.45))
        else:
            window = (t[0], t[-1])
    t0, t1 = map(float, window)
    if not (t[0] <= t0 < t1 <= t[-1]):
        raise ValueError(f"collision_animation: window = {window!r} is not allowed: must be an "
                         f"interval inside the run's [{t[0]:g}, {t[-1]:g}] s")

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    Parser(plant).AddModelsFromString(safety_arm_urdf(p), "urdf")
    L = p.length
    links = plant.GetBodyByName("links")
    ee = plant.GetBodyByName("end_effector")
    plant.RegisterVisualGeometry(links, RigidTransform([L / 2, 0, 0]), Box(L, 0.05, 0.05),
                                 "link_bar", np.array([0.35, 0.45, 0.75, 1.0]))
    plant.RegisterVisualGeometry(links, RigidTransform(), Box(0.12, 0.12, 0.12), "joint_1_hub",
                                 np.array([0.2, 0.2, 0.2, 1.0]))
    plant.RegisterVisualGeometry(ee, RigidTransform(), Sphere(0.02), "end_effector",
                                 np.array([0.8, 0.3, 0.2, 1.0]))
    if covering is not None:
        plant.RegisterVisualGeometry(ee, RigidTransform(), Sphere(covering.thickness),
                                     "covering", np.array([1.0, 0.85, 0.3, 0.45]))
    # the head: a sphere whose surface (nearest the arm) sits at the head's x, at the height
    # of the end effector's path at contact
    xh0 = head_position_for(p, covering) + (0.0 if covering is None else covering.thickness)
    q_c = float(np.interp(t[int(np.argmax(force > 0))] if force is not None and
                          np.any(force > 0) else t1, t, q))
    y_head = L * np.sin(q_c)
    plant.Finalize()
    meshcat = meshcat or Meshcat()
    head_path = "collision/head"
    meshcat.SetObject(head_path, Sphere(HEAD_RADIUS), Rgba(0.95, 0.75, 0.65, 1.0))
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat,
                                   MeshcatVisualizerParams(role=Role.kIllustration))
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    vis = diagram.GetSubsystemByName(
        [diagram.GetSystems()[i].get_name() for i in range(len(diagram.GetSystems()))
         if "Meshcat" in type(diagram.GetSystems()[i]).__name__][0])
    head_x = (np.ravel(run["head_position"]) if "head_position" in run.signals
              else np.full_like(t, xh0 - (0.0 if covering is None else covering.thickness)))
    animation = vis.StartRecording(set_transforms_while_recording=False)
    # one frame every 1/fps s of playback = every 1/(fps * slow_motion) s of simulated time
    frames = np.arange(t0, t1 + 1e-12, 1.0 / (fps * slow_motion))
    for tk in frames:
        tau = (tk - t0) * slow_motion            # playback time
        ctx.SetTime(tau)
        plant.SetPositions(pctx, [float(np.interp(tk, t, q))])
        diagram.ForcedPublish(ctx)
        xh = float(np.interp(tk, t, head_x)) + HEAD_RADIUS
        animation.SetTransform(animation.frame(tau), head_path,
                               RigidTransform([xh, y_head, 0.0]))
    vis.StopRecording()
    vis.PublishRecording()
    html = meshcat.StaticHtml()
    if path is not None:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with open(path, "w") as f:
            f.write(html)
    return html
