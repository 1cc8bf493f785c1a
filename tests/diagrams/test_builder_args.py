"""Every builder refuses, before any work and naming the argument, what it would misread or
ignore: a parameter set of the wrong kind, a string or number where a flag is expected, a
non-finite or string number, an argument the chosen mode ignores (issue 16)."""

import functools
import math

import pytest

from analysis.arm_collision import simulate_arm_collision
from diagrams.arm_safety import build_arm_collision
from diagrams.cases import leal_junior_2016 as leal
from diagrams.cases.arm_safety import ARM_SAFETY
from diagrams.cases.penzlin_2019 import PENZLIN_2019_CPEA
from diagrams.cpea import build_cpea, build_cpea_locked
from diagrams.esea import build_esea
from diagrams.hsea import build_hsea
from diagrams.cases.calanca_sel import CALANCA_SEA, CALANCA_SEL
from diagrams.cases.prehydra import PREHYDRA
from diagrams.multibody import SEA_LINK_SDF, build_sea_on_multibody
from diagrams.prehydra import build_prehydra
from diagrams.sel import build_sel


@pytest.mark.parametrize("build, kw", [
    (build_esea, {}), (build_hsea, {}), (build_sel, {}), (build_prehydra, {}),
    (build_cpea, {}), (build_cpea_locked, {}), (build_arm_collision, {}),
    (build_sea_on_multibody, {"model": SEA_LINK_SDF})])
@pytest.mark.parametrize("bad", ["bogus", 1.0, None])
def test_params_of_the_wrong_kind(build, kw, bad):
    with pytest.raises(TypeError, match=r"params = .* is not allowed: must be an? \w+Params"):
        build(params=bad, **kw)


@pytest.mark.parametrize("build, name", [
    (functools.partial(build_sel, CALANCA_SEL), "feedforward"), (build_cpea, "end_stops"),
    (build_cpea, "external_torque"),
    (functools.partial(build_sea_on_multibody, CALANCA_SEA, model=SEA_LINK_SDF), "feedforward")])
@pytest.mark.parametrize("bad", ["no", 1, None, 0.5])
def test_flags_must_be_booleans(build, name, bad):
    required = dict(params=PENZLIN_2019_CPEA) if build is build_cpea else {}
    with pytest.raises(TypeError, match=f"{name} = .* must be True or False"):
        build(**{name: bad}, **required)


@pytest.mark.parametrize("build, P", [(build_esea, leal.LEAL_JUNIOR_2016_ESEA),
                                      (build_hsea, leal.LEAL_JUNIOR_2016_HSEA)])
def test_sea_builders_refuse_what_the_mode_ignores(build, P):
    where = build.__name__
    with pytest.raises(ValueError, match=f"{where}: sample_period = 0.001 is not allowed with "
                                         "controller = 'continuous'"):
        build(P, sample_period=1e-3)
    for bad in ("bogus", math.nan, True, -1e-3):
        with pytest.raises(ValueError, match="sample_period"):
            build(P, controller="sampled", sample_period=bad)
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="delay_steps"):
            build(P, controller="sampled", delay_steps=bad)
    with pytest.raises(ValueError, match="delay_steps = 2 is not allowed with controller"):
        build(P, delay_steps=2)
    with pytest.raises(ValueError, match="tracking_time = 0.01 is only used by anti_windup = "
                                         "'back_calculation'"):
        build(P, controller="sampled", tracking_time=0.01)
    with pytest.raises(ValueError, match="tracking_time"):
        build(P, controller="sampled", anti_windup="back_calculation", tracking_time=math.nan)
    # what is meant still builds
    assert build(P, controller="sampled", sample_period=2e-4, delay_steps=1).num_input_ports() >= 1


@pytest.mark.parametrize("name, bad", [("fixed_angle", math.nan), ("fixed_angle", "1"),
                                       ("fixed_angle", True), ("initial_angle", math.inf),
                                       ("moment_arm", 0.0), ("moment_arm", "0.06")])
def test_prehydra_numbers(name, bad):
    with pytest.raises(ValueError, match=f"build_prehydra: {name} = "):
        build_prehydra(PREHYDRA, **{name: bad})


@pytest.mark.parametrize("kw, match", [
    (dict(drd=True), "drd = True"), (dict(drd="1"), "drd = '1'"), (dict(drd=-0.01), "drd = -0.01"),
    (dict(drd=math.nan), "drd = nan"), (dict(seed=math.nan), "seed = nan"),
    (dict(seed="1"), "seed = '1'"), (dict(seed=-1), "seed = -1")])
def test_arm_builders_numbers(kw, match):
    for fn in (build_arm_collision, simulate_arm_collision):
        with pytest.raises(ValueError, match=f"{fn.__name__}: {match}"):
            fn(params=ARM_SAFETY, **kw)
    assert build_arm_collision(drd=0.0, seed=3, params=ARM_SAFETY).num_output_ports() > 0


def test_multibody_model_and_joint_names():
    for name, bad in (("model", 3), ("model", None), ("joint_name", 3), ("joint_name", "")):
        with pytest.raises(TypeError, match=f"build_sea_on_multibody: {name} = "):
            build_sea_on_multibody(CALANCA_SEA, **{"model": SEA_LINK_SDF, name: bad})


def test_the_message_names_the_class_with_its_article():
    """"must be an ESEAParams", not "a ESEAParams" (issue 30 #5)."""
    with pytest.raises(TypeError, match=r"must be an ESEAParams \(use"):
        build_esea(params="bogus")
    with pytest.raises(TypeError, match=r"must be a SELParams \(use"):
        build_sel(params=1.0)
