"""The hydraulic SEA diagram (diagrams.hsea): build forms, operating point, load-pressure closed
forms, physical pressures, closed-loop stability with the published gains, energy.

Leal Junior et al., "Series Elastic Actuator: Design, Analysis and Comparison" (2016),
DOI 10.5772/63573, Section 3 (eqs. (17)-(20), Fig. 20, Tables 3-4).
"""

import control
import numpy as np
import pytest
import scipy.optimize
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Integrator

from analysis.linearization import linearize
from simulation.simulator import simulate
from diagrams.cases.leal_junior_2016 import (HSEA_ASSUMPTIONS, LEAL_JUNIOR_2016_HSEA,
                                             LEAL_JUNIOR_2016_HSEA_GAINS,
                                             LEAL_JUNIOR_2016_HSEA_SEC4, LEAL_JUNIOR_2016_HSEA_TUNED,
                                             LEAL_JUNIOR_2016_HSEA_TUNED_GAINS,
                                             hsea_cylinder_params, hsea_valve_params)
from diagrams.hsea import HSEAParams, build_hsea
from tests.diagrams._sea_ports import check_sea_ports
from drake_actuators.control.pid import PidGains
from drake_actuators.scalar import sqrt_signed

P = LEAL_JUNIOR_2016_HSEA
CYL, VALVE = P.cylinder, P.valve
AREA = CYL.area_a
BETA = CYL.bulk_modulus
VT = CYL.chamber_volume_a + CYL.chamber_volume_b
CL = CYL.leakage_coefficient
PS, PT = VALVE.supply_pressure, VALVE.tank_pressure
P0 = 0.5 * (PS + PT)
K1 = P.spring.stiffness
KQ = VALVE.flow_gain()            # small-signal flow gain dQ_L/du [m^3/s per V]
TAU = VALVE.time_constant

OUTPUTS = ["force", "voltage", "spool_position", "pressure_a", "pressure_b", "volume_flow_a",
           "piston_position", "piston_velocity", "arm_position", "arm_velocity",
           "spring_deflection", "hydraulic_power", "stored_energy", "loss_power"]

# (continuous, discrete) states: valve 1, cylinder 2, piston 2, arm 2 (interface) or load
# integrator 1 (imposed), continuous PID 2, sampled PID 2 discrete + 1 hold.
N_STATES = {
    ("continuous", "interface"): (9, 0), ("continuous", "fixed"): (7, 0),
    ("continuous", "imposed"): (8, 0),
    ("sampled", "interface"): (7, 3), ("sampled", "fixed"): (5, 3), ("sampled", "imposed"): (6, 3),
    ("open_loop", "interface"): (7, 0), ("open_loop", "fixed"): (5, 0),
    ("open_loop", "imposed"): (6, 0),
}

#: A PI that is stable on this plant (checked below); see test_small_pi_gain_is_stable_and_tracks.
SMALL_PI = PidGains(kp=1e-4, ki=0.05, kd=0.0, derivative_filter_frequency=1e4)


def _drop_pressure_sum_mode(sys):
    """The report's reduction (analysis.workspaces.leal_junior_2016.drop_pressure_sum_mode), with
    the test's demand that it applies: at the centred point the p_a + p_b mode is decoupled
    (neither driven nor seen), so exactly that one state is removed."""
    from analysis.workspaces.leal_junior_2016 import drop_pressure_sum_mode
    red = drop_pressure_sum_mode(sys)
    assert red.nstates == sys.nstates - 1, "the p_a + p_b mode is coupled: not removed"
    return red


# ------------------------------------------------------------------------------- building

@pytest.mark.parametrize("controller", ["continuous", "sampled", "open_loop"])
@pytest.mark.parametrize("load_mode", ["interface", "fixed", "imposed"])
def test_builds_every_form_with_documented_ports(controller, load_mode):
    d, ctx = check_sea_ports(build_hsea, P, "hsea", OUTPUTS, controller, load_mode,
                             N_STATES[controller, load_mode])
    # centred operating point: both chambers at (Ps + Pt)/2, no force, no flow, no power
    assert d.GetOutputPort("pressure_a").Eval(ctx)[0] == P0
    assert d.GetOutputPort("pressure_b").Eval(ctx)[0] == P0
    for name in ("force", "volume_flow_a", "hydraulic_power", "stored_energy", "loss_power"):
        assert d.GetOutputPort(name).Eval(ctx)[0] == 0.0


def test_unknown_controller_and_load_mode_raise_with_allowed_values():
    with pytest.raises(ValueError, match=r"controller = 'pid'.*'continuous', 'sampled', "
                                         r"'open_loop'"):
        build_hsea(P, controller="pid")
    with pytest.raises(ValueError, match=r"load_mode = 'free'.*'interface', 'fixed', 'imposed'"):
        build_hsea(P, load_mode="free")
    with pytest.raises(ValueError, match="arm"):
        build_hsea(LEAL_JUNIOR_2016_HSEA_SEC4, load_mode="interface")


def test_params_validation_and_table3_values():
    with pytest.raises(ValueError, match=r"HSEAParams.load_mode = 'free'.*'interface', 'fixed', "
                                         r"'imposed'"):
        P.replace(load_mode="free")
    assert P.replace(arm=None).arm is None          # checked by the builder, on its mode
    with pytest.raises(ValueError, match=r"HSEAParams.arm = None.*load mode 'interface'"):
        build_hsea(P.replace(arm=None))
    assert isinstance(LEAL_JUNIOR_2016_HSEA_SEC4, HSEAParams)
    assert LEAL_JUNIOR_2016_HSEA_SEC4.spring.stiffness == 3.336e6
    # Table 3 in the model: A, beta, Vt split in two equal chambers, the assumed flow gain
    assert (AREA, BETA, VT) == (4.91e-4, 1.23e9, 2.60e-5)
    np.testing.assert_allclose(KQ,
                               HSEA_ASSUMPTIONS["valve_flow_gain_m3_per_s_per_v"]["value"],
                               rtol=1e-12)
    np.testing.assert_allclose(KQ * 10.0, AREA * 0.5, rtol=1e-12)   # +-10 V -> 0.5 m/s
    assert CL == HSEA_ASSUMPTIONS["leakage_coefficient_m3_per_s_pa"]["value"] == 2e-12
    assert CYL.initial_pressure_a == CYL.initial_pressure_b == P0


# ------------------------------------------------------------------------------- operating point

@pytest.mark.parametrize("load_mode", ["interface", "fixed", "imposed"])
def test_centred_point_is_an_equilibrium(load_mode):
    """Zero voltage at the default context: Drake's Linearize accepts it as an equilibrium."""
    d = build_hsea(P, controller="open_loop", load_mode=load_mode)
    lin = linearize(d, "voltage", "force", equilibrium="require", tol=1e-9)
    assert lin.linearization == "equilibrium"
    np.testing.assert_array_equal(lin.operating_point["residual"], 0.0)
    closed = linearize(build_hsea(P, load_mode=load_mode), "force_reference", "force",
                       equilibrium="require", tol=1e-9)
    assert closed.linearization == "equilibrium"


def test_valve_cylinder_gain_is_4_beta_A_over_Vt():
    """d(dF_piston/dt)/dQ_L = 4 beta A / Vt (eq. (18)), from the diagram's own linearization:
    dF/dt = A (dp_a/dt - dp_b/dt) per unit spool opening, over the flow Q_a = Q_L per unit
    opening (volume_flow_a output; at the centred point Q_b = -Q_a)."""
    d = build_hsea(P, controller="open_loop", load_mode="fixed")
    lin = linearize(d, "voltage", "volume_flow_a")
    labels = list(lin.state_labels)
    ixv, ia, ib = (labels.index(k) for k in ("servo_valve[0]", "cylinder[0]", "cylinder[1]"))
    dqa_dxv = lin.C[0, ixv]
    np.testing.assert_allclose(dqa_dxv, KQ / VALVE.command_gain, rtol=1e-9)
    np.testing.assert_allclose(lin.A[ib, ixv], -lin.A[ia, ixv], rtol=1e-12)
    gain = AREA * (lin.A[ia, ixv] - lin.A[ib, ixv]) / dqa_dxv
    np.testing.assert_allclose(gain, 4 * BETA * AREA / VT, rtol=1e-12)
    np.testing.assert_allclose(gain, 9.2912e10, rtol=1e-4)     # [N/m^3] = (N/s) / (m^3/s)
    # the hydraulic stiffness seen by the piston: 4 beta A^2 / Vt
    iv = labels.index("piston[1]")
    np.testing.assert_allclose(AREA * (lin.A[ia, iv] - lin.A[ib, iv]), -4 * BETA * AREA ** 2 / VT,
                               rtol=1e-12)


def _plant_closed_form(s, leakage):
    """voltage -> spring force of the locked-output HSEA with a massless piston:

        F/u = K_Q / (tau s + 1) * A / ((Vt / (4 beta)) s + A^2 s / (K + C s) + Cl)

    eq. (17) (first-order pilot) and eq. (18) (Vt/(4 beta) dp_L/dt = Q_L - A v - Cl p_L) with
    the series spring carrying A p_L (x = A p_L / (K + C s)).
    """
    c1 = P.spring.damping
    return KQ / (TAU * s + 1) * AREA / (VT / (4 * BETA) * s + AREA ** 2 * s / (K1 + c1 * s)
                                         + leakage)


def test_open_loop_plant_matches_load_pressure_closed_form():
    """Table 3's leakage (2e-12 m^3/(s Pa), see HSEA_ASSUMPTIONS) makes the plant type 0: DC gain
    K_Q A / Cl = 6027 N/V and a leakage pole at Cl / (Vt/(4 beta) + A^2/K) = 235 rad/s; only as
    the leakage vanishes is it type 1 (pressure integrates flow)."""
    d = build_hsea(P, controller="open_loop", load_mode="fixed")
    G = linearize(d, "voltage", "force")
    f = np.array([0.01, 0.1, 1.0, 10.0, 50.0])
    s = 2j * np.pi * f
    g_model = np.array([complex(G(si)) for si in s])
    # the piston mass (resonance ~1.4 kHz) is the only thing the closed form leaves out
    np.testing.assert_allclose(g_model, _plant_closed_form(s, CL), rtol=2e-3)
    np.testing.assert_allclose(abs(g_model[0]), KQ * AREA / CL, rtol=1e-4)
    np.testing.assert_allclose(KQ * AREA / CL, 6027.0, rtol=1e-3)
    corner = CL / (VT / (4 * BETA) + AREA ** 2 / K1)
    np.testing.assert_allclose(corner, 235.4, rtol=1e-3)
    poles = _drop_pressure_sum_mode(G).poles()
    assert np.any(np.isclose(poles, -corner, rtol=2e-3))
    assert np.any(np.isclose(poles, -1 / TAU, rtol=1e-9))

    # no leakage: type 1, |G| w = K_Q A / (Vt/(4 beta) + A^2/K) and -90 deg at low frequency
    p0 = P.replace(cylinder=hsea_cylinder_params(leakage=0.0))
    G0 = linearize(build_hsea(p0, controller="open_loop", load_mode="fixed"), "voltage", "force")
    integ = KQ * AREA / (VT / (4 * BETA) + AREA ** 2 / K1)
    for fi in (0.01, 0.1, 1.0):
        g = complex(G0(2j * np.pi * fi))
        np.testing.assert_allclose(abs(g) * 2 * np.pi * fi, integ, rtol=2e-3 * (1 + fi))
        np.testing.assert_allclose(np.degrees(np.angle(g)), -90.0, atol=0.6 * fi + 1e-3)
    # the brief's spring-free estimate 4 beta A K_Q / Vt over-states the gain by (1 + x),
    # x = (A^2/K) / (Vt/(4 beta)) = 0.61: the Table 3 spring is not stiff against the oil
    np.testing.assert_allclose(KQ * 4 * BETA * AREA / VT / integ,
                               1 + AREA ** 2 / K1 / (VT / (4 * BETA)), rtol=1e-12)
    assert 0.55 < AREA ** 2 / K1 / (VT / (4 * BETA)) < 0.65


# ------------------------------------------------------------------------------- pressures

def _leakage_limited_drop():
    """delta = Ps - p_a = p_b - Pt at full opening, output locked: the valve edges feed the
    leakage, Kq sqrt(delta) = Cl (Ps - Pt - 2 delta) (with the model's regularised sqrt)."""
    kq, w = VALVE.flow_coefficient, VALVE.regularisation_pressure
    span = PS - PT
    return scipy.optimize.brentq(lambda dl: kq * sqrt_signed(dl, w) - CL * (span - 2 * dl),
                                 0.0, 0.5 * span, xtol=1e-9)


@pytest.mark.parametrize("voltage", [10.0, -10.0])
def test_pressures_stay_physical_and_force_saturates_at_stall(voltage):
    """Full +-10 V step, output locked: the chambers fill/empty within 1 ms, never leave
    [Pt, Ps] (so also >= minimum_pressure), and the force settles at the stall force
    A (p_a - p_b) = A (Ps - Pt - 2 delta), delta the leakage-limited edge drop (33 kPa)."""
    d = build_hsea(P, controller="open_loop", load_mode="fixed")
    r = simulate(d, 0.01, inputs={"voltage": voltage}, log_period=1e-5,
                 integrator="runge_kutta5", accuracy=1e-6,
                 log=["force", "pressure_a", "pressure_b", "spool_position", "piston_position"])
    pa, pb, F, t = r["pressure_a"], r["pressure_b"], r["force"], r.time
    tol = 1e-6 * PS
    for p in (pa, pb):
        assert p.min() >= CYL.minimum_pressure
        assert p.min() >= PT - tol and p.max() <= PS + tol
    delta = _leakage_limited_drop()
    assert 0 < delta < 0.01 * (PS - PT)                       # ~33 kPa of the 100 bar span
    sign = np.sign(voltage)
    f_stall = sign * AREA * (PS - PT - 2 * delta)
    assert abs(f_stall) < AREA * (PS - PT)                    # 4910 N: the no-leakage limit
    assert np.max(np.abs(F)) < AREA * (PS - PT)
    np.testing.assert_allclose(r["spool_position"][-1], sign * (1 - np.exp(-0.01 / TAU)), rtol=1e-6)
    # the lightly damped piston mode (zeta ~ 0.01) still rings: compare the mean of the last 2 ms
    late = t >= 0.008
    np.testing.assert_allclose(F[late].mean(), f_stall, rtol=1e-3)
    hi, lo = (pa, pb) if voltage > 0 else (pb, pa)
    np.testing.assert_allclose(hi[late].mean(), PS - delta, rtol=1e-4)
    np.testing.assert_allclose(lo[late].mean(), PT + delta, rtol=2e-3)
    # the spring carries the force: the piston sits at F / K, well inside the stroke
    np.testing.assert_allclose(r["piston_position"][late].mean(), f_stall / K1, rtol=1e-3)
    assert abs(f_stall / K1) < 0.5 * CYL.stroke
    # the chambers reach their final pressures within ~1 ms of the step (the pilot stage
    # tau = 1.5 ms opens the spool; the flow then needs only 0.35 ms at full opening)
    assert np.abs(F[t >= 0.004]).min() > 0.95 * abs(f_stall)


# ------------------------------------------------------------------------------- closed loop

def test_table4_gains_are_unstable_on_this_model():
    """FINDING, reported in the reproduction report: with the published Table 4 gains
    (kp = 54.99 V/N, ki = 4412 V/(N s), kd = 0.0575 V s/N) the closed loop of this model is
    unstable -- the largest closed-loop pole has a positive real part (~ +7.7e4 rad/s). The plant
    gain K_Q A / Cl = 6027 N/V (the valve flow gain is not in Table 3 and is assumed from the
    0.5 m/s maximum speed) gives a loop gain kp * 6027 ~ 3.3e5."""
    for mode in ("interface", "fixed"):
        lin = linearize(build_hsea(P, load_mode=mode), "force_reference", "force")
        poles = _drop_pressure_sum_mode(lin).poles()
        worst = poles[np.argmax(poles.real)]
        assert worst.real > 1e4, (mode, worst)
    assert P.gains == LEAL_JUNIOR_2016_HSEA_GAINS


def test_plant_is_proportional_to_the_valve_flow_gain():
    """At the centred spool dQ/dp = 0, so the valve's flow gain K_Q only scales the plant F/u:
    the Table 4 loop at any K_Q is feedback(C G K_Q / K_Q,doc), and the gains of the paper's
    tuning method scale as 1/K_Q (the report's flow-gain inference relies on both)."""
    G0 = _drop_pressure_sum_mode(linearize(build_hsea(P, controller="open_loop"), "voltage", "force"))
    p = P.replace(valve=hsea_valve_params(KQ * 1e-5))
    G1 = _drop_pressure_sum_mode(linearize(build_hsea(p, controller="open_loop"), "voltage",
                                           "force"))
    s = 2j * np.pi * np.logspace(-1, 4, 11)
    np.testing.assert_allclose(G1(s), 1e-5 * G0(s), rtol=1e-9)
    np.testing.assert_allclose(np.sort_complex(G1.poles()), np.sort_complex(G0.poles()),
                               rtol=1e-9)


def test_tuned_gains_are_the_papers_method_on_this_plant_and_stable():
    """The paper's pole placement (10 %, 0.02 s) + 60 deg phase margin on the Table 3 plant has
    its lowest admissible crossover at 49.8 Hz; those gains (kept in the module) give a stable
    loop: DC gain 1, -3 dB at 69.8 Hz, the 1.41 kHz piston mode as a +18.6 dB peak."""
    from analysis.frequency import bandwidth, margins
    from analysis.workspaces.leal_junior_2016 import Workspace
    from drake_actuators.control.pid import pid_transfer_function
    c, ts = Workspace().admissible_tuning("hsea_s3")
    g = LEAL_JUNIOR_2016_HSEA_TUNED_GAINS
    assert ts == 0.02
    for name in ("kp", "ki", "kd"):
        assert getattr(c, name) == pytest.approx(getattr(g, name), rel=1e-5), name
    assert c.crossover_frequency / (2 * np.pi) == pytest.approx(49.77, rel=1e-3)
    assert LEAL_JUNIOR_2016_HSEA_TUNED.gains == g
    lin = _drop_pressure_sum_mode(linearize(build_hsea(LEAL_JUNIOR_2016_HSEA_TUNED),
                                            "force_reference", "force"))
    assert lin.poles().real.max() < -5.0
    np.testing.assert_allclose(control.dcgain(lin), 1.0, rtol=1e-9)
    assert bandwidth(lin, f_min=0.01, f_max=2e4) == pytest.approx(69.8, rel=0.01)
    f_peak = np.sqrt((K1 + 4 * BETA * AREA ** 2 / VT) / P.piston.mass) / (2 * np.pi)
    assert f_peak == pytest.approx(1427, rel=1e-3)
    assert 20 * np.log10(abs(lin(2j * np.pi * 1414.3))) == pytest.approx(18.6, abs=0.5)
    G = _drop_pressure_sum_mode(linearize(build_hsea(P, controller="open_loop"), "voltage", "force"))
    m = margins(control.series(pid_transfer_function(g), G))
    assert m["phase_margin_deg"] == pytest.approx(60.0, abs=0.5)


def test_small_pi_gain_is_stable_and_tracks_1N_step():
    """kp = 1e-4 V/N, ki = 0.05 V/(N s): stable (the brief's ki = 0.5 is not: the type-0 plant
    with its 235 and 667 rad/s poles gives a loop crossing -180 deg near 660 rad/s, a closed-loop
    pair at +88 +- 656j rad/s), and a 1 N step settles at 1 N within ~30 ms (integral action)."""
    brief = PidGains(kp=1e-4, ki=0.5, kd=0.0, derivative_filter_frequency=1e4)
    lin = linearize(build_hsea(P.replace(gains=brief), load_mode="fixed"), "force_reference",
                    "force")
    poles = _drop_pressure_sum_mode(lin).poles()
    assert 50 < poles.real.max() < 150

    for mode in ("fixed", "interface"):
        lin = linearize(build_hsea(P.replace(gains=SMALL_PI), load_mode=mode), "force_reference",
                        "force")
        red = _drop_pressure_sum_mode(lin)
        assert red.poles().real.max() < -5.0, mode
        np.testing.assert_allclose(control.dcgain(red), 1.0, rtol=1e-9)
        t = np.linspace(0.0, 0.1, 20001)
        y = control.step_response(red, t).outputs.ravel()
        np.testing.assert_allclose(y[-1], 1.0, rtol=1e-3)
        assert 1.1 < y.max() < 1.25                           # ~17 % overshoot
        assert np.all(np.abs(y[t >= 0.04] - 1.0) < 0.02)     # settled (2 %) by 40 ms


def test_small_pi_nonlinear_step_matches_linearization():
    """A 1 N step is a small signal (0.2 mV valve command): the nonlinear continuous closed loop
    follows its linearization."""
    p = P.replace(gains=SMALL_PI)
    r = simulate(build_hsea(p, load_mode="fixed"), 0.05, inputs={"force_reference": 1.0},
                 log=["force"], log_period=1e-4, integrator="runge_kutta5", accuracy=1e-8)
    lin = _drop_pressure_sum_mode(linearize(build_hsea(p, load_mode="fixed"),
                                            "force_reference", "force"))
    y = control.step_response(lin, r.time).outputs.ravel()
    np.testing.assert_allclose(r["force"], y, atol=2e-3)
    np.testing.assert_allclose(r["force"][-1], 1.0, rtol=5e-3)


# ------------------------------------------------------------------------------- energy

def _with_energy_integrals(d):
    b = DiagramBuilder()
    s = b.AddSystem(d)
    for k in range(d.num_input_ports()):
        b.ExportInput(s.get_input_port(k), d.get_input_port(k).get_name())
    for name in ("hydraulic_power", "loss_power"):
        it = b.AddNamedSystem(name + "_integral", Integrator(1))
        b.Connect(s.GetOutputPort(name), it.get_input_port())
        b.ExportOutput(it.get_output_port(), name + "_integral")
    for name in ("stored_energy", "pressure_a", "pressure_b"):
        b.ExportOutput(s.GetOutputPort(name), name)
    return b.Build()


def _energy_residual(voltage):
    d = _with_energy_integrals(build_hsea(P, controller="open_loop", load_mode="fixed"))
    r = simulate(d, 0.01, inputs={"voltage": voltage}, log_period=1e-4,
                 integrator="runge_kutta5", accuracy=1e-8)
    e_in = r["hydraulic_power_integral"][-1]
    loss = r["loss_power_integral"][-1]
    d_stored = r["stored_energy"][-1] - r["stored_energy"][0]
    dp = max(abs(r["pressure_a"] - P0).max(), abs(r["pressure_b"] - P0).max())
    return (e_in - d_stored - loss) / e_in, e_in, loss, d_stored, dp


def test_energy_balance_small_voltage():
    """integral(p_a Q_a + p_b Q_b) = delta(stored) + integral(loss), output locked.

    Tolerance. The cylinder stores the linear-compliance energy sum V_i (p_i - p_ref)^2 / (2 beta)
    while the delivered power uses absolute pressures; the exact balance has the extra terms
    p_ref (Q_a + Q_b) and -(p_i - p_ref)^2 dV_i/dt / (2 beta), which vanish at first order at the
    symmetric point (Q_b = -Q_a, dV_b = -dV_a) and leave a relative error that grows with the
    pressure excursion. At 0.01 V (0.5 bar) and 0.05 V (2.6 bar) we measure 5e-6 and 2.5e-5:
    assert 1e-4, and that the residual shrinks with the signal (so it is the model's
    second-order idealisation, not an integration error)."""
    res_small, e_small, loss_small, st_small, dp_small = _energy_residual(0.01)
    res_big, e_big, loss_big, st_big, dp_big = _energy_residual(0.05)
    for res, e_in, loss, stored in ((res_small, e_small, loss_small, st_small),
                                    (res_big, e_big, loss_big, st_big)):
        assert e_in > 0 and loss > 0.3 * e_in and stored > 0.1 * e_in   # every term matters
        assert abs(res) < 1e-4
    assert dp_small < 1e5 and dp_big < 4e5                  # small pressure changes
    assert abs(res_small) < 0.5 * abs(res_big)
