"""The collision drawn by Meshcat on the arm's MultibodyPlant (analysis.animation)."""

import pytest

from analysis.animation import collision_animation
from analysis.arm_collision import simulate_arm_collision
from diagrams.cases.arm_safety import ARM_SAFETY


@pytest.fixture(scope="module")
def run():
    return simulate_arm_collision("cea", covering=ARM_SAFETY.covering, t_final=2.4,
                                  log=("angle", "contact_force"))


def test_static_html_holds_the_recorded_frames_of_the_window(run, tmp_path):
    from pydrake.geometry import Meshcat
    meshcat = Meshcat()
    path = tmp_path / "collision.html"
    html = collision_animation(run, str(path), covering=ARM_SAFETY.covering, meshcat=meshcat,
                               window=(2.0, 2.1), slow_motion=2.0, fps=30.0)
    assert path.read_text() == html and html.startswith("<!DOCTYPE html>")
    # the plant's visual geometry and the head are in the scene
    assert meshcat.HasPath("collision/head")
    assert meshcat.HasPath("visualizer")
    # the recording is embedded: twice the window, twice the frames (6 against 12 here)
    meshcat.Delete()
    longer = collision_animation(run, covering=ARM_SAFETY.covering, meshcat=meshcat,
                                 window=(2.0, 2.2), slow_motion=2.0, fps=30.0)
    assert len(longer) > len(html)


def test_bad_arguments_are_clear_errors(run):
    with pytest.raises(ValueError, match="slow_motion = 0 is not allowed"):
        collision_animation(run, slow_motion=0)
    with pytest.raises(ValueError, match="window = .* inside the run"):
        collision_animation(run, window=(2.0, 9.0))
    no_angle = simulate_arm_collision("cea", t_final=0.05, log=("contact_force",))
    with pytest.raises(ValueError, match="no logged 'angle'"):
        collision_animation(no_angle)
