"""Errors that guide: a port an actuator lacks in its mode names the mode that has it."""

import itertools

import pytest
from pydrake.systems.framework import DiagramBuilder

from analysis.linearization import linearize
from analysis.loop import loop_transfer
from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA, LEAL_JUNIOR_2016_HSEA
from diagrams.esea import build_esea
from diagrams.multibody import SEA_LINK_SDF, JointDrive, add_joint_actuators, load_plant
from diagrams.ports import (CPEA_PORTS, PREHYDRA_PORTS, SEA_PORTS, SEL_PORTS, BuildInfo,
                            missing_port_message, port_names)
from diagrams.sea_common import CONTROLLER_FORMS, LOAD_MODES

ESEA = LEAL_JUNIOR_2016_ESEA


def _check_table(diagram, table):
    """Every port of ``table`` exists exactly in the modes the table says (the table is true)."""
    info = diagram.build_info
    assert isinstance(info, BuildInfo)
    for (kind, name), need in table.items():
        expected = all(info.options[opt] in tuple(vals) for opt, vals in need.items())
        assert (name in port_names(diagram, kind)) == expected, (info.describe(), kind, name)


def test_sea_port_table_matches_every_mode():
    from diagrams.hsea import build_hsea
    for controller, mode in itertools.product(CONTROLLER_FORMS, LOAD_MODES):
        _check_table(build_esea(ESEA, controller=controller, load_mode=mode),
                     SEA_PORTS)
    for controller, mode in (("continuous", "interface"), ("open_loop", "external"),
                             ("sampled", "imposed")):
        _check_table(build_hsea(LEAL_JUNIOR_2016_HSEA, controller=controller, load_mode=mode),
                     SEA_PORTS)


def test_sel_cpea_prehydra_port_tables_match():
    from diagrams.cases.penzlin_2019 import PENZLIN_2019_CPEA
    from diagrams.cpea import build_cpea
    from diagrams.cases.calanca_sel import CALANCA_SEA, CALANCA_SEL
    from diagrams.cases.prehydra import PREHYDRA_DESIGN_ANGLE, PREHYDRA_LINEAR
    from diagrams.prehydra import build_prehydra
    from diagrams.sel import build_sel
    for p, controller, form in itertools.product((CALANCA_SEL, CALANCA_SEA),
                                                 ("force", "impedance", "open_loop"),
                                                 ("continuous", "sampled")):
        _check_table(build_sel(p, controller=controller, form=form), SEL_PORTS)
        if p is CALANCA_SEA:
            _check_table(build_sel(p, controller=controller, form=form, link="multibody"),
                         SEL_PORTS)
    for controller, load, ext in (("continuous", "leaf", True), ("open_loop", "none", False),
                                  ("sampled", "leaf", False), ("open_loop", "leaf", True)):
        _check_table(build_cpea("engaged", controller=controller, load=load,
                                external_torque=ext, params=PENZLIN_2019_CPEA), CPEA_PORTS)
    for controller, load in itertools.product(("force", "motion", "open_loop"),
                                              ("pendulum", "fixed", "imposed")):
        _check_table(build_prehydra(PREHYDRA_LINEAR, controller=controller, load=load,
                                    fixed_angle=PREHYDRA_DESIGN_ANGLE),
                     PREHYDRA_PORTS)


def test_linearize_names_the_mode_that_has_the_port():
    with pytest.raises(ValueError) as err:
        linearize(build_esea(ESEA), "load_position", "force")
    msg = str(err.value)
    assert "the diagram's exported vector inputs are ['force_reference']" in msg
    assert "Input 'load_position' is exported with load_mode='external': build_esea(..., " \
           "load_mode='external')" in msg
    assert "This diagram is build_esea(controller='continuous', load_mode='interface')" in msg
    with pytest.raises(ValueError, match=r"Input 'force_reference' is exported with controller "
                                         r"in \('continuous', 'sampled'\)"):
        linearize(build_esea(ESEA, controller="open_loop"), "force_reference", "force")
    from diagrams.cases.calanca_sel import CALANCA_SEL
    from diagrams.sel import build_sel
    with pytest.raises(ValueError, match=r"Input 'link_angle' is exported with link='multibody' "
                                         r"and params.config='sea': build_sel\(params.replace\("
                                         r"config='sea'\), link='multibody'\)"):
        linearize(build_sel(CALANCA_SEL, form="continuous"), "link_angle", "link_torque")
    with pytest.raises(ValueError, match=r"Output 'load_force' is exported with "
                                         r"load_mode='external'"):
        loop_transfer(build_esea(ESEA), at="load_force")
    # a port no mode has: the list of ports only
    with pytest.raises(ValueError) as err:
        linearize(build_esea(ESEA), "force_reference", "torque")
    assert "outputs are ['force'," in str(err.value) and "exported with" not in str(err.value)


def test_driving_a_urdf_joint_with_the_esea_says_how():
    """issue 17: the default ESEA on a joint needs load_mode='external' and JointDrive."""
    b = DiagramBuilder()
    plant, _ = load_plant(b, SEA_LINK_SDF)
    with pytest.raises(ValueError) as err:
        add_joint_actuators(b, plant, {"link_joint": build_esea(ESEA)})
    msg = str(err.value)
    assert msg.startswith("JointDrive.torque_output = 'link_torque_on_load': actuator 'esea' "
                          "(build_esea(controller='continuous', load_mode='interface')) has no "
                          "output port 'link_torque_on_load'; its output ports are ['force',")
    assert "load_mode='external'" in msg and "JointDrive(esea, torque_output='load_force', " \
        "angle_input='load_position', velocity_input='load_velocity', gear_ratio=" in msg
    # the right names but the wrong mode: the mode is named
    b = DiagramBuilder()
    plant, _ = load_plant(b, SEA_LINK_SDF)
    with pytest.raises(ValueError, match=r"Output 'load_force' is exported with "
                                         r"load_mode='external'"):
        add_joint_actuators(b, plant, {"link_joint": JointDrive(
            build_esea(ESEA), "load_force", "load_position", "load_velocity", 0.05)})
    # the recipe works
    b = DiagramBuilder()
    plant, _ = load_plant(b, SEA_LINK_SDF)
    esea = build_esea(ESEA.replace(arm=None), load_mode="external")
    res = add_joint_actuators(b, plant, {"link_joint": JointDrive(
        esea, "load_force", "load_position", "load_velocity", 0.05)})
    assert list(res.joints) == ["link_joint"] and res.uses_actuation_port


def test_without_build_info_the_ports_are_listed():
    d = build_esea(ESEA).Clone()
    assert getattr(d, "build_info", None) is None
    assert missing_port_message(d, "load_position", "input") == (
        "'esea' has no input port 'load_position'; its input ports are ['force_reference'].")
    with pytest.raises(ValueError) as err:
        linearize(d, "load_position", "force")
    assert str(err.value).endswith("inputs are ['force_reference'].")
