from analysis.reproduce import arm_safety as m
from analysis.reproduce import arm_safety_readings as rd
from diagrams.cases import arm_safety as case
from analysis.reproduce import registry


def _claim(cid):
    return next(c for c in registry.REGISTRY if c.paper == m.PAPER and c.id == cid)


def test_claims_registered():
    ids = {c.id for c in registry.REGISTRY if c.paper == m.PAPER}
    for cid in ("rmse_cea", "rmse_sea", "mif_constrained_cea", "mif_sea_limit_cycle",
                "mif_unconstrained_lower_cea"):
        assert cid in ids
    assert m.PAPER in registry.PAPERS


def test_representative_rows():
    ws = m.Workspace()
    row = registry.evaluate(_claim("mif_constrained_cea_above_limit"), ws)
    assert row.verdict == "reproduced" and row.outcome.value > 130
    row = registry.evaluate(_claim("rmse_cea"), ws)
    assert row.outcome is not None and row.outcome.value > 0
    assert "friction" in row.outcome.explanation


def test_fig16_point_zero_stiffness_wta_5ms_never_touches():
    # contact is detected at the covering surface (proximity), so with a zero-stiffness covering
    # and a 5 ms DRD the withdrawing CEA never compresses it to its limit (Sec. 6.3.2)
    assert rd.mif_point(dict(actuator="cea", stiffness=0.0, reaction="wta", drd=0.005)) == 0.0
    assert rd.mif_point(dict(actuator="cea", stiffness=0.0, reaction="none", drd=0.0)) > 130.0


def test_joint_readings_parameters_in_closed_form():
    """The readings of the motor values: the J_1 at which eq. (48) gives K_tau_p1 = 0, and the
    friction moved to the joint side (tau_C1 / R_g1, C_v1 / R_g1^2 on the motor)."""
    import pytest
    from drake_actuators.control.joint_control import natural_frequency, sea_gains
    p = case.ARM_SAFETY
    mo = p.motor
    j_k = rd._k_tau_p_zero_inertia()
    w_in = 5 * natural_frequency(p.bandwidth_hz, p.zeta)
    assert j_k == pytest.approx(mo.spring_stiffness / (mo.gear_ratio ** 2 * w_in ** 2), rel=1e-12)
    assert sea_gains(p.arm_inertia, j_k, mo.gear_ratio, mo.spring_stiffness, p.bandwidth_hz,
                     p.zeta, p.zeta).k_tau_p == \
        pytest.approx(0.0, abs=1e-12)
    q = case.reading_params("joint", 2e-4)
    R = mo.gear_ratio
    assert q.motor.motor_inertia == 2e-4
    assert q.motor.coulomb * R == pytest.approx(mo.coulomb)
    assert q.motor.viscous * R ** 2 == pytest.approx(mo.viscous)
    assert case.reading_params("motor", mo.motor_inertia) == p          # the documented set
    # joint friction left by the 25 % low estimate at 1.8/L_1 rad/s
    v = 1.8 / p.length
    assert rd._friction_mismatch("motor") == pytest.approx(0.25 * (mo.coulomb + mo.viscous * R * v) * R)
    assert rd._friction_mismatch("joint") == pytest.approx(0.25 * (mo.coulomb + mo.viscous * v))
    with pytest.raises(ValueError, match="friction_side"):
        case.reading_params("gear", 1e-4)


def test_pneumatic_readings_parameters_and_torque_need():
    """The PA/HPEA readings of the tracking rows: eq. (21)'s viscous term on the rack
    (documented, r_p^2 C_vf) or at the joint (r_p C_vf), the cutoff passed through, and the
    trajectory's torque need against (P_s - P_atm) A_g r_p in closed form."""
    import pytest
    a = case.PA_PARAMS.actuator
    rp = a.pinion_radius
    j = case.pneumatic_actuator("pa", 11.0, "joint")
    assert not j.hybrid and j.params.velocity_cutoff_hz == 11.0
    assert j.params.actuator.viscous_friction * rp * rp == pytest.approx(a.viscous_friction * rp)
    assert case.pneumatic_actuator("hpea").params == case.HPEA_PARAMS        # the documented set
    with pytest.raises(ValueError, match="viscous"):
        case.pneumatic_actuator("pa", None, "gear")
    need_r, cap, cap_h, frac_r, fr_r = rd.pneumatic_torque_need("rack")
    need_j, _, _, frac_j, fr_j = rd.pneumatic_torque_need("joint")
    v = a.valve
    assert cap == pytest.approx((v.supply_pressure - v.atmospheric_pressure) * a.piston_area * rp)
    assert cap_h == pytest.approx(cap + 11.6)
    w = 1.8 / 0.85                      # the trajectory's peak joint speed [rad/s]
    assert fr_r == pytest.approx(rp * a.coulomb_friction + rp * rp * a.viscous_friction * w,
                                 rel=1e-3)
    assert fr_j == pytest.approx(rp * a.coulomb_friction + rp * a.viscous_friction * w, rel=1e-3)
    # the documented reading never needs more than the PA has; the joint reading does, briefly,
    # and stays within the HPEA's capacity (Sec. 6.3.1: 'not able to produce enough torque')
    assert need_r < cap and frac_r == 0.0
    assert cap < need_j < cap_h and 0.0 < frac_j < 0.2
