"""The SEL / SEA joints (diagrams.sel): build forms, static torque, Propositions 1-2, transparency,
energy balance, linearization.

Calanca, Dimo, Vicario, Fiorini, Serpelloni, Legnani, "Introducing Series Elastic Links for
Affordable Torque-Controlled Robots", IEEE Robotics and Automation Letters: models (1)-(4),
PD torque control (10), impedance control (11), Propositions 1-2, Experiment 3 (apparent inertia), Table I.

Numbers these tests found (default parameters, D read as 8 ms, 3 kHz, one sample of delay):

* static torque against the surface, tau_ref = 1 N m: 0.8 N m without feedforward (20 % static
  error, P/(P+1)) and 1.0 N m with it, SEL and SEA alike, within 2e-5 once settled (the exact
  sampled loop decays at 17.3 s^-1 (SEL) and 12.5 s^-1 (SEA): 0.9 s and 1.2 s);
* impact (impedance control, q_ref ramped to 0.5 rad in 50 ms, surface at 0.1 rad): peak
  environment torque 3.79 N m for the SEL (tip at 3.78 rad/s at first touch) and 81.4 N m for the
  SEA (link at 2.52 rad/s): the SEA's link inertia hits the 1.2e5 N m/rad surface on its own
  (closed-form spring-damper impact: 81.6 N m); at the peak its spring torque reads 0.29 N m
  (Proposition 1 fails for the SEA);
* zero-force mode, 2 Hz perturbation: J_a = 4.18e-3 kg m^2 (SEL) against (J_m + J_DT)/(P+1) =
  4.172e-3, and 14.79e-3 (SEA) against 14.772e-3 (the paper measures 4.13e-3 and 14.4e-3).
"""

import numpy as np
import pytest
import scipy.signal
from pydrake.systems.framework import DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import Integrator, PassThrough
from pydrake.systems.scalar_conversion import TemplateSystem

from analysis.frequency import minimal_poles
from analysis.linearization import linearize
from simulation.simulator import (set_initial_state, simulate, vector_input_names,
                               vector_output_names)
from diagrams.cases.calanca_sel import ASSUMPTIONS, CALANCA_SEA, CALANCA_SEL
from diagrams.sel import CONFIGS, CONTROLLERS, SELParams, build_sel
from drake_actuators.control.force_control import PDForceGains
from tests.conformity import numeric_jacobians

PARAMS = {"sel": CALANCA_SEL, "sea": CALANCA_SEA}
J_M = CALANCA_SEL.motor.inertia                       # J_m + J_DT = 20.86e-3 kg m^2
D_M = CALANCA_SEL.motor.viscous_damping               # 0.05 N m s/rad (assumed)
J_L = CALANCA_SEA.sea_link.inertia                    # J_RLFS = 10.6e-3 kg m^2
P_GAIN, D_GAIN = CALANCA_SEL.gains.p, CALANCA_SEL.gains.d     # 4, 8e-3 s
H = CALANCA_SEL.link.contact.stiffness                # surface 1.2e5 N m/rad
C = CALANCA_SEL.link.contact.damping                  # 5 N m s/rad
FAR = ASSUMPTIONS["free_surface_angle"]["value"]      # 10 rad: a surface never reached

OUTPUTS = ["link_torque", "link_torque_rate", "environment_torque", "motor_torque", "motor_angle",
           "motor_angular_velocity", "link_angle", "link_angular_velocity", "in_contact",
           "stored_energy", "loss_power"]
FIRST_INPUT = {"force": "torque_reference", "impedance": "equilibrium_angle",
               "open_loop": "motor_torque"}
LINK = {"sel": "elastic_link", "sea": "rigid_link"}


def _contact_state(config, tau_s):
    """The static state (by subsystem) with the link pressed on a surface at 0 with tau_s:
    h q = tau_s at the surface, k (theta - q) = tau_s in the compliance, at rest."""
    p = PARAMS[config]
    q = tau_s / H
    theta = q + tau_s / p.stiffness
    return {"motor": [theta, 0.0], LINK[config]: [q] if config == "sel" else [q, 0.0]}


def _full_state(d, by_subsystem):
    """``by_subsystem`` as the diagram's continuous state vector (PID integral 0)."""
    ctx = d.CreateDefaultContext()
    set_initial_state(d, ctx, by_subsystem)
    return ctx.get_continuous_state_vector().CopyToVector()


# ------------------------------------------------------------------------------- building

# (continuous, discrete) states: motor 2, SEL tip 1 / SEA link 2, PID integral 1 (continuous even
# with ki = 0); sampled: DiscreteTimeDelay(T, 1) of [tau_s, tau_s_dot] (2 x 2) and of tau_ref (2)
N_STATES = {("sel", "continuous"): (4, 0), ("sel", "sampled"): (4, 6),
            ("sea", "continuous"): (5, 0), ("sea", "sampled"): (5, 6)}


@pytest.mark.parametrize("form", ["continuous", "sampled"])
@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("config", CONFIGS)
def test_builds_every_form_with_documented_ports(config, controller, form):
    d = build_sel(PARAMS[config], controller, form)
    assert d.get_name() == f"{config}_{controller}"
    assert vector_input_names(d) == ["surface_angle", "perturbation_torque",
                                     FIRST_INPUT[controller]]
    assert vector_output_names(d) == OUTPUTS
    assert all(d.GetOutputPort(n).size() == 1 for n in OUTPUTS)
    ctx = d.CreateDefaultContext()
    nc = ctx.num_continuous_states()
    n_expected = N_STATES[config, form]
    if controller == "open_loop":          # no controller: no PID integral, nothing sampled
        n_expected = (n_expected[0] - 1, 0)
    assert (nc, ctx.num_total_states() - nc) == n_expected
    # the default context (link at 0 touching a surface at 0, zero inputs) is at rest, unloaded
    for n in vector_input_names(d):
        d.GetInputPort(n).FixValue(ctx, [0.0])
    for n in ("link_torque", "environment_torque", "motor_torque", "in_contact", "stored_energy",
              "loss_power"):
        assert d.GetOutputPort(n).Eval(ctx)[0] == 0.0
    if nc:
        np.testing.assert_array_equal(d.EvalTimeDerivatives(ctx).CopyToVector(), 0.0)


def test_sampled_without_delay_uses_zero_order_holds():
    d = build_sel(CALANCA_SEL.replace(delay_steps=0), "force", "sampled")
    ctx = d.CreateDefaultContext()
    assert ctx.num_total_states() - ctx.num_continuous_states() == 3     # ZOH of 2 + ZOH of 1
    d2 = build_sel(CALANCA_SEL.replace(delay_steps=np.int64(2)), "force", "sampled")
    ctx2 = d2.CreateDefaultContext()
    assert ctx2.num_total_states() - ctx2.num_continuous_states() == 9   # (2 + 1) x (N + 1)


def test_bad_controller_form_config_raise_with_allowed_values():
    with pytest.raises(ValueError, match=r"controller = 'pid'.*'force', 'impedance', 'open_loop'"):
        build_sel(CALANCA_SEL, controller="pid")
    with pytest.raises(ValueError, match=r"form = 'discrete'.*'continuous' or 'sampled'"):
        build_sel(CALANCA_SEL, form="discrete")
    with pytest.raises(ValueError, match=r"SELParams.config = 'rigid'.*\('sel', 'sea'\)"):
        CALANCA_SEL.replace(config="rigid")
    with pytest.raises(ValueError, match=r"feedforward.*open_loop"):
        build_sel(CALANCA_SEL, controller="open_loop", feedforward=True)


def test_params_validation():
    for bad in (-1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match=r"SELParams.impedance_stiffness.*>= 0"):
            CALANCA_SEL.replace(impedance_stiffness=bad)
    for bad in (0.0, -1e-3, np.nan):
        with pytest.raises(ValueError, match=r"SELParams.control_period.*> 0"):
            CALANCA_SEL.replace(control_period=bad)
    for bad in (1.0, 1.5, -1, "1", True):
        with pytest.raises(ValueError, match=r"SELParams.delay_steps.*integer >= 0"):
            CALANCA_SEL.replace(delay_steps=bad)
    with pytest.raises(ValueError, match=r"\bp\b"):
        PDForceGains(p=-1.0)
    # allowed edge values, and the Table I reading of the parameters
    assert isinstance(CALANCA_SEA, SELParams) and CALANCA_SEA.config == "sea"
    assert CALANCA_SEL.replace(impedance_stiffness=0.0, delay_steps=0).delay_steps == 0
    assert CALANCA_SEL.stiffness == 102.0 and CALANCA_SEA.stiffness == 78.0
    np.testing.assert_allclose(J_M, 20.6e-3 + 0.26e-3, rtol=1e-15)
    assert (P_GAIN, D_GAIN) == (4.0, 8e-3) and CALANCA_SEL.control_period == 1 / 3000


# ------------------------------------------------------------------------------- static torque

def _static_tau_s(feedforward, tau_ref=1.0, p=P_GAIN):
    """At rest the motor balances tau_m = tau_s; with tau_m = P (tau_ref - tau_s) (+ tau_ref):
    tau_s = P/(P+1) tau_ref (eq. (10)) or tau_ref (feedforward)."""
    return tau_ref if feedforward else p / (p + 1) * tau_ref


@pytest.mark.parametrize("feedforward", [False, True])
@pytest.mark.parametrize("config", CONFIGS)
def test_static_torque_closed_form_is_the_continuous_equilibrium(config, feedforward):
    """The closed-form contact state is an equilibrium of the continuous model (all physical
    states); the PID integral alone moves, at tau_ref - tau_s (0.2 N m/s, or 0 with
    feedforward), and never reaches the output (ki = 0). The contact loop's slowest pole (SEL
    -21.9, SEA -16.1 rad/s) sets the simulation length of the sampled test below."""
    d = build_sel(PARAMS[config], "force", "continuous", feedforward=feedforward)
    tau_s = _static_tau_s(feedforward)
    np.testing.assert_allclose(tau_s, 0.8 if not feedforward else 1.0, rtol=1e-15)
    x = _full_state(d, _contact_state(config, tau_s))
    at = {"inputs": {"torque_reference": 1.0, "surface_angle": 0.0}, "state": x}
    lin = linearize(d, "torque_reference", ["environment_torque", "link_torque", "motor_torque"],
                    at=at, equilibrium="taylor")
    res = lin.operating_point["residual"]
    labels = list(lin.state_labels)
    i_int = labels.index("torque_controller/pd_force_controller_pid[0]")
    physical = np.delete(res, i_int)
    assert np.max(np.abs(physical)) < 1e-12
    np.testing.assert_allclose(res[i_int], 1.0 - tau_s, atol=1e-12)
    np.testing.assert_allclose(lin.operating_point["outputs"], [tau_s, tau_s, tau_s], rtol=1e-12)  # tau_e = tau_s = tau_m
    # in contact the loop is stable; the integral mode (0) is invisible at the output
    poles = minimal_poles(lin[0, 0])
    assert poles.size == lin.nstates - 1 and np.all(poles.real < 0)
    slowest = np.max(poles.real)
    np.testing.assert_allclose(slowest, {"sel": -21.94, "sea": -16.15}[config], rtol=2e-3)
    # sampling and the one-sample delay slow it down (exact discretization, _sampled_loop_rate)
    np.testing.assert_allclose(_sampled_loop_rate(config), {"sel": -17.31, "sea": -12.54}[config],
                               rtol=2e-3)


def _sampled_loop_rate(config):
    """Slowest decay rate [1/s] of the sampled contact loop, exactly: the open-loop plant
    (motor_torque -> [tau_s, tau_s_dot]) linearized at the contact point, discretized with a
    zero-order hold at T, closed by u_k = -[P, D] y_(k-1) (one sample of delay); rate ln|z|/T."""
    p = PARAMS[config]
    d = build_sel(p, "open_loop", "continuous")
    at = {"inputs": {"motor_torque": 0.8, "surface_angle": 0.0},
          "state": _full_state(d, _contact_state(config, 0.8))}
    lin = linearize(d, "motor_torque", ["link_torque", "link_torque_rate"], at=at)
    assert np.all(lin.D == 0)                        # no feedthrough: the delay model is exact
    T = p.control_period
    ad, bd, cd, _, _ = scipy.signal.cont2discrete((lin.A, lin.B, lin.C, lin.D), T, "zoh")
    gain = np.array([[p.gains.p, p.gains.d]])
    assert p.delay_steps == 1
    acl = np.block([[ad, -bd @ gain], [cd, np.zeros((2, 2))]])
    return float(np.max(np.log(np.abs(np.linalg.eigvals(acl)))) / T)


@pytest.mark.parametrize("feedforward", [False, True])
@pytest.mark.parametrize("config", CONFIGS)
def test_sampled_step_against_surface_settles_to_static_torque(config, feedforward):
    """Sampled (3 kHz, one sample delay) step tau_ref = 1 N m, link at 0 on a surface at 0.
    Settling first: the exact sampled loop decays at sigma = -17.3 (SEL) / -12.5 (SEA) 1/s, so
    simulate ln(1e6)/|sigma| + 0.05 s rounded up to 0.1 s (0.9 s / 1.2 s; the transient starts
    at a few times the step, and 2e-5 is checked). Then tau_s = 0.8 N m
    (eq. (10), 20 % static error) or 1.0 N m (feedforward); tau_e = tau_s = tau_m; motor at rest."""
    t_final = np.ceil(10 * (np.log(1e6) / -_sampled_loop_rate(config) + 0.05)) / 10
    assert t_final == {"sel": 0.9, "sea": 1.2}[config]
    d = build_sel(PARAMS[config], "force", "sampled", feedforward=feedforward)
    r = simulate(d, t_final, inputs={"torque_reference": 1.0, "surface_angle": 0.0,
                                 "perturbation_torque": 0.0},
                 log=["link_torque", "environment_torque", "motor_torque",
                      "motor_angular_velocity", "in_contact"],
                 log_period=1e-3, integrator="radau3" if config == "sel" else "runge_kutta3",
                 accuracy=1e-6, max_step=1e-3)
    tau_s = _static_tau_s(feedforward)
    tail = r.time > t_final - 0.05
    for name in ("link_torque", "environment_torque", "motor_torque"):
        np.testing.assert_allclose(r[name][tail], tau_s, rtol=2e-5, err_msg=name)
    assert np.max(np.abs(r["motor_angular_velocity"][tail])) < 1e-5
    assert np.all(r["in_contact"][tail] == 1.0)
    # the transient is real: the step overshoots (25 Hz, zeta ~ 0.13 loop) before settling
    assert r["link_torque"].max() > 1.15 * tau_s


def test_impedance_feedforward_static_point():
    """Impedance control (11) over the inner P = 2, D = 0 loop, q_ref = 0.3 rad against the
    surface at 0: tau_ref = k_des (q_ref - q), and at rest tau_s = G tau_ref with G = P/(P+1) =
    2/3 (eq. (10)) or 1 (feedforward, passed through to the inner loop). The closed-form state is
    an equilibrium of the continuous model for both, and not for the other's static torque."""
    k_des, p = CALANCA_SEL.impedance_stiffness, CALANCA_SEL.impedance_inner_gains.p
    assert (k_des, p) == (2.0, 2.0)
    for config in CONFIGS:
        for ff in (False, True):
            g = 1.0 if ff else p / (p + 1)
            tau_s = g * k_des * 0.3 / (1 + g * k_des / H)     # q = tau_s / h on the surface
            d = build_sel(PARAMS[config], "impedance", "continuous", feedforward=ff)
            ctx = d.CreateDefaultContext()
            ctx.SetContinuousState(_full_state(d, _contact_state(config, tau_s)))
            for n, v in (("equilibrium_angle", 0.3), ("surface_angle", 0.0),
                         ("perturbation_torque", 0.0)):
                d.GetInputPort(n).FixValue(ctx, [v])
            xd = d.EvalTimeDerivatives(ctx).CopyToVector()
            n_phys = 3 if config == "sel" else 4
            assert np.max(np.abs(xd[:n_phys])) < 1e-10, (config, ff, xd)
            np.testing.assert_allclose(d.GetOutputPort("motor_torque").Eval(ctx)[0], tau_s,
                                       rtol=1e-12)
            # the other static torque is not at rest: the motor accelerates
            ctx.SetContinuousState(_full_state(d, _contact_state(
                config, (p / (p + 1) if ff else 1.0) * k_des * 0.3)))
            assert np.abs(d.EvalTimeDerivatives(ctx).CopyToVector()[1]) > 1.0


# ------------------------------------------------------------------------------- impact

def _impact(config):
    """Impedance control, q_ref ramped 0 -> 0.5 rad in 50 ms, surface at 0.1 rad, 0.15 s."""
    d = build_sel(PARAMS[config], "impedance", "sampled")
    return simulate(d, 0.15, inputs={"equilibrium_angle": lambda t: 0.5 * min(t / 0.05, 1.0),
                                     "surface_angle": 0.1, "perturbation_torque": 0.0},
                    log=["link_torque", "environment_torque", "link_angular_velocity",
                         "in_contact"],
                    log_period=1e-4, integrator="runge_kutta3", accuracy=1e-6, max_step=1e-4)


@pytest.fixture(scope="module")
def impacts():
    return {c: _impact(c) for c in CONFIGS}


def _spring_damper_impact_peak(j, v0):
    """Peak of h x + c x' for J x'' + c x' + h x = 0, x(0) = 0, x'(0) = v0 (until release)."""
    wn = np.sqrt(H / j)
    z = C / (2 * np.sqrt(H * j))
    wd = wn * np.sqrt(1 - z * z)
    t = np.linspace(0, np.pi / wd, 20001)
    x = v0 / wd * np.exp(-z * wn * t) * np.sin(wd * t)
    xd = v0 * np.exp(-z * wn * t) * (np.cos(wd * t) - z * wn / wd * np.sin(wd * t))
    return np.max(H * x + C * xd)


def test_proposition1_sel_link_torque_is_the_environment_torque(impacts):
    """Massless link: tau_s = tau_e at every logged instant, before, during and after impact."""
    r = impacts["sel"]
    te, ts = r["environment_torque"], r["link_torque"]
    assert r["in_contact"].max() == 1.0 and te.max() > 3.0
    assert np.max(np.abs(te - ts)) <= 1e-12 * te.max()


def test_proposition1_fails_for_the_sea_during_impact(impacts):
    """SEA: the link inertia sits between spring and surface (eq. (4)): at the impact peak the
    surface reads 81.4 N m while the spring reads 0.29 N m; the difference is ~ the whole peak."""
    r = impacts["sea"]
    te, ts = r["environment_torque"], r["link_torque"]
    gap = np.max(np.abs(te - ts))
    assert gap > 0.9 * te.max()                     # far above 10 % of the peak
    assert ts[np.argmax(te)] < 0.05 * te.max()      # the spring barely sees the impact
    # free flight before the impact: no contact torque, the spring accelerates the link
    before = r.time < 0.099
    assert np.all(te[before] == 0.0) and np.max(ts[before]) > 0.1


def test_proposition2_sel_peak_impact_torque_far_below_sea(impacts):
    """Same motor, same impedance controller (k_des = 2 N m/rad, inner P = 2, D = 0).

    SEL: first touch at 71 ms with the tip at 3.78 rad/s, peak tau_e = 3.79 N m (14 ms later: the
    motor inertia is slowed through the 102 N m/rad link). SEA: first touch at 99 ms at 2.52 rad/s,
    peak tau_e = 81.4 N m within 0.3 ms: the link inertia J_RLFS alone against the surface, the
    closed-form spring-damper impact peak (81.57 N m, lightly damped v0 sqrt(J h)) to within
    2 % (the 0.1 ms logging of a 1.9 ms contact oscillation; 0.2 % observed). Ratio ~ 21.
    """
    peaks = {}
    for config in CONFIGS:
        r = impacts[config]
        first = int(np.argmax(r["in_contact"] > 0))
        v0 = r["link_angular_velocity"][first - 1]
        peaks[config] = r["environment_torque"].max()
        if config == "sea":
            np.testing.assert_allclose(v0, 2.517, rtol=2e-3)
            np.testing.assert_allclose(r.time[first], 0.0994, atol=2e-4)
            expected = _spring_damper_impact_peak(J_L, v0)
            np.testing.assert_allclose(expected, 81.57, rtol=2e-3)
            np.testing.assert_allclose(peaks["sea"], expected, rtol=0.02)
        else:
            np.testing.assert_allclose(v0, 3.78, rtol=2e-3)
            np.testing.assert_allclose(r.time[first], 0.0711, atol=2e-4)
            # the SEL peak is bounded by the motor's kinetic energy through the link spring plus
            # the static push: v0 sqrt((J_m + J_DT) k_eq) = 5.5 N m
            assert peaks["sel"] < v0 * np.sqrt(J_M * CALANCA_SEL.stiffness)
    np.testing.assert_allclose(peaks["sel"], 3.787, rtol=5e-3)
    np.testing.assert_allclose(peaks["sea"], 81.43, rtol=5e-3)
    assert peaks["sea"] > 15 * peaks["sel"]


# ------------------------------------------------------------------------------- transparency

@pytest.mark.parametrize("config", CONFIGS)
def test_zero_force_mode_apparent_inertia(config):
    """Experiment 3: tau_ref = 0, a 0.1 N m, 2 Hz sine perturbation on the free link (surface at
    10 rad); least-squares fit of J_a q'' + b q' = tau_p (tau_p acts on the link along +q).

    SEL (massless link, tau_s = -tau_p exactly): J theta'' + d_m theta' = (P+1) tau_p + D tau_p',
    so J_a = (J_m + J_DT)/(P+1) = 4.172e-3, b = d_m/(P+1) = 0.01. SEA: the rigid link adds
    J_RLFS: 14.772e-3. Tolerance 1 % on J_a: at 2 Hz the neglected terms are the compliance
    J_a w^2/k (0.6 % SEL, 0.9 % SEA of the motor part), (D w/(P+1))^2 = 1e-3 and the 0.5 ms
    sample-and-delay lag; the D tau_p' term and the lag look like extra damping (~1e-3 N m s/rad),
    hence b within 15 %.
    """
    p = PARAMS[config]
    d = build_sel(p, "force", "sampled")
    tp = lambda t: 0.1 * np.sin(2 * np.pi * 2.0 * t)  # noqa: E731
    r = simulate(d, 0.5, inputs={"torque_reference": 0.0, "surface_angle": FAR,
                                 "perturbation_torque": tp},
                 log=["link_angular_velocity", "link_torque", "in_contact"],
                 log_period=p.control_period, integrator="runge_kutta3", accuracy=1e-6,
                 max_step=1e-4)
    t, v = r.time, r["link_angular_velocity"]
    a = np.gradient(v, t)
    tau = tp(t)
    sl = slice(2, -2)
    X = np.column_stack([a, v])[sl]
    (ja, b), *_ = np.linalg.lstsq(X, tau[sl], rcond=None)
    resid = np.sqrt(np.mean((tau[sl] - X @ [ja, b]) ** 2) / np.mean(tau[sl] ** 2))
    expected = J_M / (P_GAIN + 1) + (J_L if config == "sea" else 0.0)
    np.testing.assert_allclose(expected, {"sel": 4.172e-3, "sea": 14.772e-3}[config], rtol=1e-4)
    np.testing.assert_allclose(ja, expected, rtol=0.01)
    np.testing.assert_allclose(b, D_M / (P_GAIN + 1), rtol=0.15)
    assert resid < 0.03
    assert r["in_contact"].max() == 0.0
    # the force loop masks the motor: far below the unmasked J_m + J_DT (+ J_RLFS)
    assert ja < 0.5 * (J_M + (J_L if config == "sea" else 0.0))
    if config == "sel":   # Proposition 1 in free motion: the link reads minus the hand torque
        np.testing.assert_allclose(r["link_torque"], -tau, atol=1e-15)


# ------------------------------------------------------------------------------- energy

@TemplateSystem.define("_PortPower_")
def _PortPower_(T):
    class Impl(LeafSystem_[T]):
        """tau_m w + tau_p q' [W]: the power entering at the motor and at the link."""

        def _construct(self, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._u = [self.DeclareVectorInputPort(n, 1) for n in (
                "motor_torque", "motor_angular_velocity", "perturbation_torque",
                "link_angular_velocity")]
            self.DeclareVectorOutputPort("power", 1, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, converter=converter)

        def _calc(self, context, out):
            tm, w, tp, qd = (p.Eval(context)[0] for p in self._u)
            out.SetAtIndex(0, tm * w + tp * qd)

    return Impl


def _with_energy_integrals(d):
    """``d`` (open loop) with the integrals of the port power and of loss_power as outputs,
    integrated by the simulation's own integrator."""
    b = DiagramBuilder()
    s = b.AddSystem(d)
    split = b.AddNamedSystem("perturbation_split", PassThrough(1))
    b.ExportInput(split.get_input_port(), "perturbation_torque")
    b.Connect(split.get_output_port(), s.GetInputPort("perturbation_torque"))
    b.ExportInput(s.GetInputPort("motor_torque"), "motor_torque")
    b.ExportInput(s.GetInputPort("surface_angle"), "surface_angle")
    pw = b.AddNamedSystem("port_power", _PortPower_[None]())
    for n in ("motor_torque", "motor_angular_velocity", "link_angular_velocity"):
        b.Connect(s.GetOutputPort(n), pw.GetInputPort(n))
    b.Connect(split.get_output_port(), pw.GetInputPort("perturbation_torque"))
    for name, port in (("input_energy", pw.get_output_port()),
                       ("loss_energy", s.GetOutputPort("loss_power"))):
        it = b.AddNamedSystem(name, Integrator(1))
        b.Connect(port, it.get_input_port())
        b.ExportOutput(it.get_output_port(), name)
    for n in ("stored_energy", "environment_torque", "in_contact"):
        b.ExportOutput(s.GetOutputPort(n), n)
    return b.Build()


@pytest.mark.parametrize("config", CONFIGS)
def test_energy_balance_open_loop_with_impact(config):
    """tau_m = sin(8 pi t) N m, tau_p = 0.1 cos(6 pi t) N m, surface at 0.05 rad (hit within
    0.25 s: one long contact for the SEL, four bounces of the SEA link):
    integral(tau_m w + tau_p q') = delta(stored_energy) + integral(loss_power).

    The balance is exact in continuous time (every component's power balance, the contact's
    release loss included); the integrals are states of the same error-controlled integrator
    (accuracy 1e-7), so the mismatch is integration error: 1e-8 relative is observed, 1e-6
    allowed. Every term is substantial (loss > 20 % of the input)."""
    d = _with_energy_integrals(build_sel(PARAMS[config], "open_loop"))
    inputs = {"motor_torque": lambda t: np.sin(2 * np.pi * 4.0 * t), "surface_angle": 0.05,
              "perturbation_torque": lambda t: 0.1 * np.cos(2 * np.pi * 3.0 * t)}
    r = simulate(d, 0.25, inputs=inputs,
                 log_period=1e-4, integrator="runge_kutta3", accuracy=1e-7, max_step=1e-3)
    e_in, loss = r["input_energy"][-1], r["loss_energy"][-1]
    d_stored = r["stored_energy"][-1] - r["stored_energy"][0]
    assert r["stored_energy"][0] == 0.0
    assert r["in_contact"].max() == 1.0
    n_contacts = int(np.sum(np.diff(r["in_contact"]) > 0))
    assert n_contacts == {"sel": 1, "sea": 4}[config]
    assert r["environment_torque"].max() > {"sel": 3.5, "sea": 60.0}[config]
    assert e_in > 0.2 and loss > 0.2 * e_in and d_stored > 0.2 * e_in
    np.testing.assert_allclose(d_stored + loss, e_in, rtol=1e-6)


# ------------------------------------------------------------------------------- linearization

def test_linearization_free_sea_matches_finite_differences_and_closed_form():
    """Continuous force-controlled SEA, free link (surface at 10 rad), at rest, tau_ref = 0.

    At rest the PID integral's derivative tau_ref - tau_s is 0, so this *is* an equilibrium:
    'require' and 'taylor' agree. Closed-form entries (states motor [theta, w], link [q, q'],
    integral): w' row -(P+1) k/J, -(D k + d_m)/J, +D k/J on q'; q'' row k/J_RLFS. The slow pole
    -0.6775 rad/s is the free joint coasting on the masked motor damping, to first order
    -(d_m/(P+1))/((J_m + J_DT)/(P+1) + J_RLFS) = -0.6770 (0.08 %: the spring mode at 160 rad/s
    couples in); the integral state and the rigid-body angle give the two poles at 0.
    """
    d = build_sel(CALANCA_SEA, "force", "continuous")
    ins, outs = ["torque_reference", "perturbation_torque"], ["link_torque", "link_angle"]
    at = {"inputs": {"surface_angle": FAR}}
    lin = linearize(d, ins, outs, at=at, equilibrium="taylor")
    eq = linearize(d, ins, outs, at=at)
    assert lin.linearization == "taylor" and eq.linearization == "equilibrium"
    np.testing.assert_array_equal(lin.operating_point["residual"], 0.0)
    np.testing.assert_allclose(eq.A, lin.A, rtol=1e-12, atol=0)
    x0 = np.zeros(5)
    A, B, Cm, Dm = numeric_jacobians(d, {"torque_reference": 0.0, "perturbation_torque": 0.0,
                                         "surface_angle": FAR}, x0, ins, outs)
    for name, M, N in zip("ABCD", (A, B, Cm, Dm), (lin.A, lin.B, lin.C, lin.D)):
        scale = max(np.max(np.abs(N)), 1e-300)
        np.testing.assert_allclose(M, N, rtol=1e-6, atol=1e-6 * scale, err_msg=name)
    labels = list(lin.state_labels)
    assert labels == ["motor[0]", "motor[1]", "rigid_link[0]", "rigid_link[1]",
                      "torque_controller/pd_force_controller_pid[0]"]
    k = CALANCA_SEA.stiffness
    w_row = [-(P_GAIN + 1) * k / J_M, -(D_GAIN * k + D_M) / J_M, D_GAIN * k / J_M]
    np.testing.assert_allclose(lin.A[1, [0, 1, 3]], w_row, rtol=1e-12)
    np.testing.assert_allclose(lin.A[3, [0, 2]], [k / J_L, -k / J_L], rtol=1e-12)
    np.testing.assert_allclose(lin.B[1], [P_GAIN / J_M, 0.0], atol=1e-12)
    np.testing.assert_allclose(lin.B[3], [0.0, 1 / J_L], rtol=1e-12)
    np.testing.assert_allclose(lin.B[4], [1.0, 0.0])           # integral of tau_ref - tau_s
    np.testing.assert_allclose(lin.D, 0.0)
    poles = np.sort(lin.poles().real)
    slow = -(D_M / (P_GAIN + 1)) / (J_M / (P_GAIN + 1) + J_L)
    np.testing.assert_allclose(slow, -0.67696, rtol=1e-4)
    assert np.isclose(poles, slow, rtol=2e-3).sum() == 1
    assert np.isclose(poles, -0.67751, rtol=1e-4).sum() == 1
    assert np.sum(np.abs(lin.poles()) < 1e-9) == 2
    assert np.all(poles < 1e-9)


def test_linearization_free_sel_poles_closed_form():
    """Free SEL at rest: tau_s = -tau_p = 0, the controller sees nothing and the motor coasts,
    pole -d_m/(J_m + J_DT) = -2.397; the massless tip relaxes at -k_eq/d_l = -1.02e4 rad/s."""
    d = build_sel(CALANCA_SEL, "force", "continuous")
    lin = linearize(d, "perturbation_torque", "link_angle", at={"inputs": {"surface_angle": FAR}})
    poles = np.sort(lin.poles().real)
    np.testing.assert_allclose(poles[:2], [-CALANCA_SEL.stiffness / CALANCA_SEL.link.link_damping,
                                           -D_M / J_M], rtol=1e-9)
    assert np.sum(np.abs(poles) < 1e-9) == 2


def test_contact_point_without_feedforward_is_not_an_equilibrium_for_require():
    """Against the surface with tau_ref = 1 N m and eq. (10), the physical states rest but the
    PID integral integrates tau_ref - tau_s = 0.2 N m (ki = 0 keeps it off the output):
    'require' refuses the point and names that state; 'taylor' works."""
    d = build_sel(CALANCA_SEA, "force", "continuous")
    x = _full_state(d, _contact_state("sea", 0.8))
    at = {"inputs": {"torque_reference": 1.0, "surface_angle": 0.0}, "state": x}
    with pytest.raises(ValueError, match=r"not an equilibrium.*0\.2.*pd_force_controller_pid"):
        linearize(d, "torque_reference", "environment_torque", at=at)
    lin = linearize(d, "torque_reference", "environment_torque", at=at, equilibrium="taylor")
    np.testing.assert_allclose(lin.operating_point["residual"][4], 0.2, rtol=1e-12)
    # with feedforward the same contact point at tau_s = 1 N m is a true equilibrium
    dff = build_sel(CALANCA_SEA, "force", "continuous", feedforward=True)
    at_ff = dict(at, state=_full_state(dff, _contact_state("sea", 1.0)))
    eq = linearize(dff, "torque_reference", "environment_torque", at=at_ff)
    np.testing.assert_allclose(eq.A, lin.A, rtol=1e-12, atol=1e-9)
