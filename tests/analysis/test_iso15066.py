"""ISO/TS 15066 power-and-force-limiting assessment against hand-computed values."""

import math

import pytest

from analysis import iso15066 as iso


def test_skull_row_matches_the_arm_safety_papers_head():
    from diagrams.cases.arm_safety import HEAD
    r = iso.BODY_REGIONS["skull_forehead"]
    # "Actuators for Improving Robotic Arm Safety ...", Sec. 6.1: K_head = 150 kN/m, m_head = 4.4 kg
    # (its case's HEAD); its safety limit is 130 N.
    assert (r.max_force, r.spring_constant, r.effective_mass) == (130.0, 150e3, 4.4)
    assert (r.spring_constant, r.effective_mass) == (HEAD.stiffness, HEAD.mass)


def test_free_head_hand_computed():
    # mu = 1 / (1/4.4 + 1/10) = 3.05556 kg; v_max = 130 / sqrt(3.05556 * 150e3) = 0.192024 m/s
    a = iso.assess_transient_contact("skull_forehead", 10.0)
    assert a.reduced_mass == pytest.approx(44.0 / 14.4, rel=1e-12)
    assert a.max_speed == pytest.approx(0.192024, rel=1e-5)
    assert a.permissible_energy == pytest.approx(130.0 ** 2 / 300e3, rel=1e-12)
    assert a.passes is None
    # at 0.25 m/s: E = 0.5 mu v^2 = 0.0954861 J, F = sqrt(2 k E) = 169.25 N -> fails
    b = iso.assess_transient_contact("skull_forehead", 10.0, speed=0.25)
    assert b.transferred_energy == pytest.approx(0.5 * 44.0 / 14.4 * 0.0625, rel=1e-12)
    assert b.force_at_speed == pytest.approx(0.25 * math.sqrt(44.0 / 14.4 * 150e3), rel=1e-12)
    assert b.force_at_speed == pytest.approx(169.25, abs=0.01)
    assert b.passes is False and b.margin == pytest.approx(130.0 / b.force_at_speed)


def test_the_speed_limit_gives_the_force_limit_back():
    for name, reg in iso.BODY_REGIONS.items():
        a = iso.assess_transient_contact(name, 7.3)
        b = iso.assess_transient_contact(name, 7.3, speed=a.max_speed)
        assert b.force_at_speed == pytest.approx(reg.max_force, rel=1e-12)


def test_constrained_body_uses_the_robot_mass():
    a = iso.assess_transient_contact("face", 12.0, constrained=True)
    assert a.reduced_mass == 12.0
    assert a.max_speed == pytest.approx(65.0 / math.sqrt(12.0 * 75e3), rel=1e-12)


def test_covering_two_slope_energy_hand_computed():
    cov = iso.Covering(stiffness=15e3, thickness=0.01, min_thickness=0.0025)
    assert cov.bottoming_force() == pytest.approx(112.5)
    ks = 150e3 * 15e3 / 165e3
    # below bottoming: series spring
    assert iso.stored_energy(100.0, 150e3, cov) == pytest.approx(100.0 ** 2 / (2 * ks))
    # above: 112.5^2 / (2 ks) + (130^2 - 112.5^2) / (2 * 150e3) = 0.464063 + 0.014146 J
    e = iso.stored_energy(130.0, 150e3, cov)
    assert e == pytest.approx(0.478208, rel=1e-5)
    assert iso.force_from_energy(e, 150e3, cov) == pytest.approx(130.0, rel=1e-12)
    # continuity at the bottoming force
    fb = cov.bottoming_force()
    assert iso.stored_energy(fb * (1 + 1e-12), 150e3, cov) == pytest.approx(
        iso.stored_energy(fb, 150e3, cov), rel=1e-9)
    a = iso.assess_transient_contact("skull_forehead", 10.0, covering=cov)
    assert a.max_speed == pytest.approx(math.sqrt(2 * 0.478208 / (44.0 / 14.4)), rel=1e-5)
    # a covering that cannot compress is no covering
    rigid = iso.Covering(stiffness=15e3, thickness=0.01, min_thickness=0.01)
    assert iso.max_permissible_speed(130.0, 3.0, 150e3, rigid) == pytest.approx(
        iso.max_permissible_speed(130.0, 3.0, 150e3), rel=1e-12)


def test_impact_force_decides_and_transient_factor_is_explicit():
    a = iso.assess_transient_contact("skull_forehead", 10.0, speed=0.25, impact_force=120.0)
    assert a.passes is True and a.margin == pytest.approx(130.0 / 120.0)
    b = iso.assess_transient_contact("chest", 10.0, transient_factor=2.0)
    assert b.permissible_force == 280.0


def test_effective_masses():
    assert iso.effective_robot_mass(20.0, 3.0) == 13.0
    assert iso.effective_mass_of_joint(9.0, 0.5) == 36.0


@pytest.mark.parametrize("call, match", [
    (lambda: iso.assess_transient_contact("elbowish", 1.0), "unknown"),
    (lambda: iso.assess_transient_contact("face", -1.0), "robot_mass"),
    (lambda: iso.assess_transient_contact("face", 1.0, speed=float("nan")), "speed"),
    (lambda: iso.assess_transient_contact("face", 1.0, transient_factor=0.5), "transient_factor"),
    (lambda: iso.Covering(stiffness=1e3, thickness=0.01, min_thickness=0.02), "min_thickness"),
    (lambda: iso.reduced_mass(math.inf, math.inf), "both infinite"),
    (lambda: iso.stored_energy(-1.0, 1e3), "force"),
])
def test_bad_input_is_a_clear_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()
