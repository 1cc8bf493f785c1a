"""CPEA hip test bench (diagrams.cpea): Penzlin et al., "Design and Analysis of a Clutched Parallel
Elastic Actuator", Actuators (2019): cascade gains, linearized loops, equilibrium, sampled step,
spring configurations, power bookkeeping."""

import numpy as np
import pytest

from analysis.linearization import linearize
from simulation.simulator import simulate, vector_input_names, vector_output_names
from analysis.cpea import loop_transfer_functions
from diagrams.cases.penzlin_2019 import ASSUMPTIONS, PENZLIN_2019_CPEA
from diagrams.cpea import build_cpea, design_cascade_gains, holding_current, speed_loop_plant
from drake_actuators.mechanical.harmonic_drive import efficiency
from drake_actuators.mechanical.pendulum import PendulumParams

P = PENZLIN_2019_CPEA
DESIGN = dict(speed_crossover_hz=ASSUMPTIONS["speed_crossover_hz"]["value"],
              zero_ratio=ASSUMPTIONS["speed_pi_zero_ratio"]["value"],
              position_ratio=ASSUMPTIONS["position_ratio"]["value"])
OUTPUTS = ["angle", "angular_velocity", "motor_angular_velocity", "motor_current",
           "current_command", "motor_voltage", "electrical_power", "copper_loss_power",
           "motor_mechanical_power", "gear_output_torque", "joint_power", "spring_torque"]


def test_speed_plant_gain_and_gain_design_closed_form():
    f0 = float(efficiency(P.gear, 0.0, 25.0))
    assert f0 == pytest.approx(0.8776 * (1.019 - 0.00765 - 0.849 * 10 ** -1.758), rel=1e-12)
    b = 50 ** 2 * 0.136 * f0 / (0.8 + 1.93e-5 + 50 ** 2 * 5.3e-4 * f0)
    assert speed_loop_plant(P.gear, P.drive, P.load_inertia) == pytest.approx(b, rel=1e-12)
    g = design_cascade_gains(P.gear, P.drive, P.load_inertia, **DESIGN)
    wc = 2 * np.pi * ASSUMPTIONS["speed_crossover_hz"]["value"]
    assert g.kp_speed == pytest.approx(wc / b)
    assert g.ki_speed == pytest.approx(g.kp_speed * wc / ASSUMPTIONS["speed_pi_zero_ratio"]["value"])
    assert g.kp_position == pytest.approx(wc / ASSUMPTIONS["position_ratio"]["value"])
    assert P.gains == g
    with pytest.raises(ValueError, match="speed_crossover_hz"):
        design_cascade_gains(P.gear, P.drive, P.load_inertia,
                             **dict(DESIGN, speed_crossover_hz=-1.0))


def test_ports_in_order():
    d = build_cpea("engaged", "sampled", params=P)
    assert vector_input_names(d) == ["angle_reference"]
    assert vector_output_names(d) == OUTPUTS
    assert vector_input_names(build_cpea("rigid", "open_loop", params=P)) == ["current_command"]
    ilc = build_cpea("rigid", "ilc", params=P)
    assert vector_output_names(ilc) == OUTPUTS + ["learned_input", "angle_command",
                                                   "ilc_last_rmse"]
    with pytest.raises(ValueError, match="config"):
        build_cpea("stiff", params=P)
    with pytest.raises(ValueError, match="needs params.ilc"):
        build_cpea("rigid", "ilc", params=P.replace(ilc=None))


@pytest.mark.parametrize("config", ["rigid", "engaged"])
def test_continuous_closed_loop_rests_at_the_holding_point(config):
    """At phi = 0.35 rad with the holding current the continuous cascade is an equilibrium."""
    phi0 = 0.35
    i0 = holding_current(P, config, phi0)
    d = build_cpea(config, "continuous", end_stops=False, params=P)
    at = dict(inputs={"angle_reference": phi0},
              state={"drive": [i0, P.drive.resistance * i0 / P.drive.ki],
                     "geared_drive": [phi0, 0.0], "cascade": [i0 / P.gains.ki_speed]})
    sys = linearize(d, "angle_reference", "angle", at=at, tol=1e-9)
    # unit DC gain (integral action in the speed loop), stable
    assert np.all(np.real(sys.poles()) < 0)
    assert float(np.real(sys(0))) == pytest.approx(1.0, abs=1e-6)
    if config == "rigid":
        assert abs(i0) == pytest.approx(
            P.pendulum.gravity_gain * np.sin(phi0) / float(efficiency(P.gear, 0, 6.72))
            / (50 * 0.136), rel=1e-2)
    else:   # at the spring's equilibrium the spring torque is zero: same current as rigid
        assert i0 == pytest.approx(holding_current(P, "rigid", phi0), rel=1e-12)


def test_linearized_loops_margins_with_and_without_spring():
    res = {c: loop_transfer_functions(c, params=P) for c in ("rigid", "engaged")}
    for c, r in res.items():
        ms, mp = r["margins_speed"], r["margins_position"]
        # design: speed crossover 10 Hz at f0; at rest the efficiency differs a little
        assert 8.0 < ms["gain_crossover_hz"] < 14.0, c
        assert ms["phase_margin_deg"] > 60.0, c
        assert 1.6 < mp["gain_crossover_hz"] < 2.8, c
        assert mp["phase_margin_deg"] > 60.0, c
        assert np.all(np.real(r["position_closed"].poles()) < 0)
    # the spring moves the pendulum's open-loop poles: sqrt((m g l cos + K)/J_total) vs without
    wr = np.max(np.abs(np.imag(res["rigid"]["plant_speed"].poles())))
    we = np.max(np.abs(np.imag(res["engaged"]["plant_speed"].poles())))
    assert we > 1.5 * wr
    # but the loops, designed once for both, cross over at the same frequencies
    assert res["rigid"]["margins_speed"]["gain_crossover_hz"] == pytest.approx(
        res["engaged"]["margins_speed"]["gain_crossover_hz"], rel=0.02)


def _step(config, amp_deg=20.0, t_final=0.8):
    d = build_cpea(config, "sampled", params=P)
    return simulate(d, t_final, inputs={"angle_reference": np.radians(amp_deg)},
                    log=OUTPUTS, log_period=1e-3, integrator="runge_kutta2", max_step=1e-4)


def test_step_rigid_is_current_limited_and_settles():
    r = _step("rigid")
    q = np.degrees(r["angle"])
    assert np.max(np.abs(r["current_command"])) <= 8.0 + 1e-12
    assert np.max(np.abs(r["motor_current"])) < 8.0 * 1.05
    # current at the limit for a while at the start (the torque limits the response)
    assert np.mean(np.abs(r["current_command"][r.time < 0.1]) > 7.99) > 0.5
    t98 = r.time[np.argmax(q >= 0.98 * 20.0)]
    assert 0.2 < t98 < 0.6
    assert abs(q[-1] - 20.0) < 0.05
    assert np.all(r["spring_torque"] == 0.0)
    # power bookkeeping: supply power = copper loss + electromagnetic power + d/dt (L i^2 / 2)
    t = r.time
    e_el = np.trapezoid(r["electrical_power"], t)
    e_rest = np.trapezoid(r["copper_loss_power"] + r["motor_mechanical_power"], t)
    dE_L = 0.5 * P.drive.inductance * (r["motor_current"][-1] ** 2 - r["motor_current"][0] ** 2)
    # 1 % : the outputs are logged every 1 ms while the voltage moves at every 0.1 ms sample, and
    # C_tau = 0.136 vs 1/C_omega = 0.13605 (Table 3 rounding)
    assert e_el == pytest.approx(e_rest + dE_L, rel=1e-2)
    # joint power = gear output torque x load speed
    np.testing.assert_allclose(r["joint_power"], r["gear_output_torque"] * r["angular_velocity"],
                               rtol=1e-12, atol=1e-12)


def test_free_clutch_equals_rigid_and_engaged_spring_law():
    a, b = _step("rigid", 5.0, 0.3), _step("free", 5.0, 0.3)
    np.testing.assert_allclose(a["angle"], b["angle"], atol=1e-12)
    e = _step("engaged", 5.0, 0.3)
    K, eq = P.spring.stiffness, P.spring.fixed_equilibrium
    np.testing.assert_allclose(e["spring_torque"], K * (eq - e["angle"]), atol=1e-9)


def test_sampled_matches_continuous_in_the_linear_range():
    """A 1 deg step (no saturation): 10 kHz ZOH cascade vs the continuous form."""
    amp = np.radians(1.0)
    s = simulate(build_cpea("rigid", "sampled", end_stops=False, params=P), 0.5,
                 inputs={"angle_reference": amp}, log=["angle", "motor_current"],
                 log_period=1e-3, integrator="runge_kutta2", max_step=1e-4)
    c = simulate(build_cpea("rigid", "continuous", end_stops=False, params=P), 0.5,
                 inputs={"angle_reference": amp}, log=["angle", "motor_current"],
                 log_period=1e-3, integrator="runge_kutta2", max_step=1e-4)
    assert np.max(np.abs(s["motor_current"])) < 8.0
    np.testing.assert_allclose(s["angle"], c["angle"], atol=0.01 * amp)


# ------------------------------------------------------------------ multibody load

def _ideal_gear_params():
    from drake_actuators.mechanical.harmonic_drive import HarmonicDriveParams
    g = P.gear
    ideal = HarmonicDriveParams(ratio=g.ratio, rated_torque=g.rated_torque, k0=1.0, k1=0.0,
                                k2=0.0, k3=0.0, a0=1.0, a1=0.0, a2=0.0, a3=0.0,
                                gearbox_inertia=g.gearbox_inertia, rotor_inertia=g.rotor_inertia,
                                motor_damping=g.motor_damping)
    return P.replace(gear=ideal)


def test_multibody_pendulum_equals_leaf_load():
    """The pendulum on a MultibodyPlant joint vs the LeafSystem load: with a lossless gear
    (f = 1) the two are the same equations; sampled step and linearization agree."""
    p = _ideal_gear_params()
    res = {}
    for load in ("leaf", "multibody"):
        d = build_cpea("engaged", "sampled", load=load, params=p, end_stops=False)
        assert vector_output_names(d) == OUTPUTS
        res[load] = simulate(d, 0.05, inputs={"angle_reference": np.radians(20.0)},
                             log=["angle", "motor_current", "gear_output_torque"],
                             log_period=1e-3, integrator="runge_kutta2", max_step=1e-4)
    np.testing.assert_allclose(res["multibody"]["angle"], res["leaf"]["angle"], atol=1e-12)
    np.testing.assert_allclose(res["multibody"]["motor_current"], res["leaf"]["motor_current"],
                               atol=1e-9)
    assert np.max(np.abs(res["leaf"]["angle"])) > 1e-3        # it moved
    f = np.array([0.1, 1.0, 10.0, 100.0])
    # the multibody pendulum is built from params.pendulum: another pendulum agrees as well
    other = p.replace(pendulum=PendulumParams(mass=3.0, length=0.5))
    for q in (p, other):
        H = {}
        for load in ("leaf", "multibody"):
            d = build_cpea("rigid", "continuous", load=load, params=q, end_stops=False)
            sys = linearize(d, "angle_reference", "angle",
                            at=dict(inputs={"angle_reference": 0.0}))
            H[load] = np.array([complex(sys(2j * np.pi * x)) for x in f])
        np.testing.assert_allclose(H["multibody"], H["leaf"], rtol=1e-9)
