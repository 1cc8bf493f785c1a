"""analysis.identify: recovery with honest intervals, unidentifiable pairs, AutoDiffXd gradients,
records as plain data, and every bad input refused before any simulation.

Cheap formulations on purpose: the electric SEA's 20-seed coverage runs on frequency records
(its linearization, ~10 ms per model evaluation), the nonlinear case (a pneumatic valve filling
and exhausting a chamber: sonic/subsonic orifice flow) on 80-sample time records.
"""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

import analysis.identify.fit as fit_mod
from analysis.calibrate import Target
from analysis.identify import (FrequencyRecord, IdentificationError, IdentificationResult,
                               RecordError, TargetRecord, TimeRecord, identify, port_unit)
from analysis.identify.examples import (ESEA_EXAMPLE as ESEA, ESEA_PATHS, VALVE_CHAMBER_EXAMPLE
                                        as VC, VALVE_CHAMBER_PATHS as VC_PATHS,
                                        ValveChamberParams, build_esea_open_loop as BUILD_ESEA,
                                        build_valve_chamber)
from analysis.identify.model import frequency_model, get_value, run_time_record

SEEDS = range(20)
VC_NOISE = 400.0     # Pa


def _truth(params, paths):
    return {p: get_value(params, p) for p in paths}


def _esea_frequency_record(seed, n_freq=24, noise=0.03, name="force"):
    f = np.geomspace(0.5, 300.0, n_freq)
    rec0 = FrequencyRecord(name, control.frd(np.ones(n_freq, complex), 2 * np.pi * f),
                           "voltage", "force")
    G = frequency_model(BUILD_ESEA(ESEA), rec0)
    rng = np.random.default_rng(seed)
    Gm = G * np.exp(noise * (rng.standard_normal(n_freq) + 1j * rng.standard_normal(n_freq)))
    return FrequencyRecord(name, control.frd(Gm, 2 * np.pi * f), "voltage", "force",
                           noise=noise, unit="N/V")


def _vc_inputs(periods):
    t = np.arange(0, 0.04 * periods, 1e-3)
    u = np.where((t % 0.04) < 0.02, 2.0, -2.0)
    return t, u


def _vc_record(seed, periods=2):
    t, u = _vc_inputs(periods)
    rec0 = TimeRecord("valve", t, inputs={"voltage": u}, outputs={"pressure": np.zeros_like(t)})
    y, _ = run_time_record(build_valve_chamber, VC, rec0, ["pressure"])
    rng = np.random.default_rng(seed)
    return TimeRecord("valve", t, inputs={"voltage": u},
                      outputs={"pressure": y["pressure"][:, 0]
                               + VC_NOISE * rng.standard_normal(t.size)},
                      noise={"pressure": VC_NOISE}, units={"pressure": "Pa", "voltage": "V"})


def _start(truth, seed):
    rng = np.random.default_rng(1000 + seed)
    return {p: v * float(np.exp(0.15 * rng.standard_normal())) for p, v in truth.items()}


# --------------------------------------------------------------------------- recovery

def test_esea_four_parameters_recovered_inside_intervals_in_18_of_20_seeds():
    truth = _truth(ESEA, ESEA_PATHS)
    inside = {p: 0 for p in ESEA_PATHS}
    for seed in SEEDS:
        res = identify(BUILD_ESEA, ESEA, ESEA_PATHS, _esea_frequency_record(seed),
                       start=_start(truth, seed))
        assert res.converged, res.message
        for p, ok in res.contains(truth).items():
            inside[p] += ok
    print("ESEA coverage of 20 seeds:", inside)
    assert all(n >= 18 for n in inside.values()), inside


def test_nonlinear_valve_recovered_inside_intervals_in_18_of_20_seeds():
    truth = _truth(VC, VC_PATHS)
    inside = {p: 0 for p in VC_PATHS}
    for seed in SEEDS:
        res = identify(build_valve_chamber, VC, VC_PATHS, _vc_record(seed),
                       start=_start(truth, seed), gradient="finite_differences")
        assert res.converged, res.message
        for p, ok in res.contains(truth).items():
            inside[p] += ok
    print("valve coverage of 20 seeds:", inside)
    assert all(n >= 18 for n in inside.values()), inside


def _widths(res):
    return {p: np.log(res.intervals[p][1] / res.intervals[p][0]) for p in res.names}


def test_intervals_shrink_as_the_record_grows():
    truth = _truth(ESEA, ESEA_PATHS)
    short = identify(BUILD_ESEA, ESEA, ESEA_PATHS, _esea_frequency_record(3, n_freq=12),
                     start=truth)
    long = identify(BUILD_ESEA, ESEA, ESEA_PATHS, _esea_frequency_record(3, n_freq=96),
                    start=truth)
    ratio = {p: _widths(long)[p] / _widths(short)[p] for p in ESEA_PATHS}
    print("ESEA interval width ratio (96 / 12 frequencies):", ratio)
    assert all(r < 0.8 for r in ratio.values()), ratio
    vtruth = _truth(VC, VC_PATHS)
    vs = identify(build_valve_chamber, VC, VC_PATHS, _vc_record(3, periods=1), start=vtruth)
    vl = identify(build_valve_chamber, VC, VC_PATHS, _vc_record(3, periods=4), start=vtruth)
    vratio = {p: _widths(vl)[p] / _widths(vs)[p] for p in VC_PATHS}
    print("valve interval width ratio (160 / 40 samples):", vratio)
    assert all(r < 0.8 for r in vratio.values()), vratio


# --------------------------------------------------------------------- identifiability

def test_unidentifiable_pair_is_named():
    # the ball screw's gear ratio and lead enter the model only as the product n p / 2 pi
    res = identify(BUILD_ESEA, ESEA, ["transmission__gear_ratio", "transmission__lead"],
                   _esea_frequency_record(0), start={"transmission__gear_ratio": 1.2,
                                                     "transmission__lead": 0.0028})
    text = " ".join(res.warnings)
    assert "transmission__gear_ratio" in text and "transmission__lead" in text, res.warnings
    assert "cannot separate" in text or "hardly separate" in text
    assert res.unidentifiable or any("hardly" in w for w in res.warnings)


# ------------------------------------------------------------------------- gradients

def test_autodiff_gradient_equals_central_differences():
    t = np.arange(0, 0.03, 1e-3)
    u = np.where(t < 0.01, 4.0, -2.0)
    rec = TimeRecord("step", t, inputs={"voltage": u},
                     outputs={"force": np.zeros_like(t), "motor_angle": np.zeros_like(t)})
    _v, g = run_time_record(BUILD_ESEA, ESEA, rec, ["force", "motor_angle"], paths=ESEA_PATHS,
                            autodiff=True)
    for k, p in enumerate(ESEA_PATHS):
        v = get_value(ESEA, p)
        h = 1e-5 * v
        hi, _ = run_time_record(BUILD_ESEA, ESEA.replace(**{p: v + h}), rec,
                                ["force", "motor_angle"])
        lo, _ = run_time_record(BUILD_ESEA, ESEA.replace(**{p: v - h}), rec,
                                ["force", "motor_angle"])
        for s in ("force", "motor_angle"):
            fd = (hi[s] - lo[s])[:, 0] / (2 * h)
            ad = g[s][:, 0, k]
            err = np.max(np.abs(fd - ad)) / np.max(np.abs(ad))
            assert err < 1e-6, (p, s, err)


def test_autodiff_fit_matches_finite_difference_fit_and_says_which():
    rec = _vc_record(5, periods=1)
    a = identify(build_valve_chamber, VC, VC_PATHS, rec, gradient="autodiff",
                 start=_start(_truth(VC, VC_PATHS), 5))
    f = identify(build_valve_chamber, VC, VC_PATHS, rec, gradient="finite_differences",
                 start=_start(_truth(VC, VC_PATHS), 5))
    assert a.gradient == {"valve": "autodiff"} and f.gradient == {"valve": "finite_differences"}
    for p in VC_PATHS:
        assert a.estimates[p] == pytest.approx(f.estimates[p], rel=1e-5)
        assert a.standard_errors[p] == pytest.approx(f.standard_errors[p], rel=1e-3)


# --------------------------------------------------------------- several records, data

def test_time_frequency_and_target_records_in_one_fit_and_json_rerun(tmp_path):
    truth = _truth(VC, VC_PATHS)
    trec = _vc_record(7, periods=1)
    targets = TargetRecord("published", [Target("supply", truth["valve__supply_pressure"],
                                                tolerance=0.01)],
                           _supply_pressure, weights={"supply": 50.0})
    res = identify(build_valve_chamber, VC, VC_PATHS, [trec, targets], start=_start(truth, 7))
    assert set(res.rms) == {"valve", "published"}
    assert res.rms["valve"]["pressure"] == pytest.approx(VC_NOISE, rel=0.3)
    assert res.initial_state == {"valve": "the diagram's default state"}
    assert isinstance(res.params, ValveChamberParams)
    path = tmp_path / "fit.json"
    res.to_json(path)
    back = IdentificationResult.from_json(path)
    assert back.estimates == res.estimates and back.intervals == res.intervals
    assert isinstance(back.params, ValveChamberParams)
    again = back.rerun()
    for p in VC_PATHS:
        assert again.estimates[p] == pytest.approx(res.estimates[p], rel=1e-6)
    json.loads(res.to_json())


def _supply_pressure(params):
    return {"supply": params.valve.supply_pressure}


def test_csv_round_trip_and_unit_check(tmp_path):
    rec = _vc_record(0, periods=1)
    path = rec.to_csv(tmp_path / "valve.csv")
    assert path.with_suffix(".json").exists()
    back = TimeRecord.from_csv(path)
    assert np.array_equal(back.outputs["pressure"], rec.outputs["pressure"])
    assert back.noise == rec.noise and back.units["pressure"] == "Pa"
    text = path.read_text().replace("pressure [Pa]", "pressure [bar]")
    bad = tmp_path / "bad.csv"
    bad.write_text(text)
    (tmp_path / "bad.json").write_text(path.with_suffix(".json").read_text())
    with pytest.raises(IdentificationError, match=r"'pressure' is in 'bar'.*'Pa'"):
        identify(build_valve_chamber, VC, VC_PATHS, TimeRecord.from_csv(bad))


def test_port_units_follow_the_naming_convention():
    assert port_unit("motor_angular_velocity") == "rad/s"
    assert port_unit("force_reference") == "N"
    assert port_unit("arm_position") == "m"
    assert port_unit("stored_energy") == "J"
    assert port_unit("in_contact") is None


def test_bound_hit_and_non_convergence_are_stated():
    rec = _vc_record(1, periods=1)
    res = identify(build_valve_chamber, VC, {"valve__discharge_coefficient": (0.1, 0.4)},
                   rec, start={"valve__discharge_coefficient": 0.3})
    assert res.at_bound == ["valve__discharge_coefficient"]
    assert any("upper bound" in w for w in res.warnings)
    res = identify(build_valve_chamber, VC, VC_PATHS, rec, max_nfev=1,
                   start={"valve__discharge_coefficient": 0.3, "valve__supply_pressure": 4e5})
    assert not res.converged and any("did not converge" in w for w in res.warnings)


# ---------------------------------------------------------- bad inputs, before any run

@pytest.fixture
def no_simulation(monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("a simulation ran before the input was refused")
    monkeypatch.setattr(fit_mod, "run_time_record", refuse)
    monkeypatch.setattr(fit_mod, "frequency_model", refuse)
    monkeypatch.setattr(fit_mod, "check_autodiff", refuse)


T = np.arange(0, 0.01, 1e-3)


def _rec(**kw):
    args = dict(name="bench", time=T, inputs={"voltage": np.ones_like(T)},
                outputs={"pressure": 1e5 + T})
    args.update(kw)
    return TimeRecord(**args)


@pytest.mark.parametrize("make, match", [
    (lambda: _rec(outputs={"pressure": np.where(T > 0.005, np.nan, 1e5)}),
     r"record 'bench': signal 'pressure' sample 6 .* nan"),
    (lambda: _rec(outputs={"pressure": np.full(T.size, np.inf)}),
     r"record 'bench': signal 'pressure' sample 0"),
    (lambda: _rec(inputs={"voltage": np.where(T > 0.005, np.nan, 1.0)}),
     r"record 'bench': input 'voltage' sample 6"),
    (lambda: _rec(time=np.r_[T[:5], T[4], T[6:]]),
     r"record 'bench': time must be strictly increasing: duplicate times at samples 4 and 5"),
    (lambda: _rec(time=T[::-1]), r"record 'bench': time must be strictly increasing: decreasing"),
    (lambda: _rec(outputs={"pressure": np.ones(T.size - 1)}),
     r"record 'bench': signal 'pressure' has 9 samples, the record's time has 10"),
    (lambda: _rec(noise={"pressure": -1.0}), r"record 'bench': noise\['pressure'\] = -1.0"),
    (lambda: _rec(mask={"force": np.ones(T.size, bool)}), r"mask names \['force'\]"),
    (lambda: FrequencyRecord("frf", control.frd(np.array([1, np.nan, 1]), np.array([1., 2, 3])),
                             "voltage", "force"), r"record 'frf': response sample 1"),
    (lambda: FrequencyRecord("frf", control.frd(np.ones(3), np.array([1., 3, 2])), "voltage",
                             "force"), r"record 'frf': data.omega must be strictly increasing"),
])
def test_bad_records_refused_naming_record_and_signal(make, match):
    with pytest.raises(RecordError, match=match):
        make()


def test_masked_nan_is_allowed():
    y = np.where(T > 0.005, np.nan, 1e5)
    rec = _rec(outputs={"pressure": y}, mask={"pressure": ~np.isnan(y)})
    assert rec.n_samples == 6


@pytest.mark.parametrize("kwargs, records, match", [
    (dict(fit=["valve__discharge_coeff"]), None,
     r"unknown parameter path\(s\) \['valve__discharge_coeff'\].*valve__discharge_coefficient"),
    (dict(fit={"valve__discharge_coefficient": (0.1, 2.0)}), None,
     r"'valve__discharge_coefficient' = \(0.1, 2.0\) .* outside its declared bound '\(0, 1\]'"),
    (dict(fit=["valve__discharge_coefficient"], start={"valve__discharge_coefficient": 1.5}),
     None, r"start value of parameter 'valve__discharge_coefficient' = 1.5"),
    (dict(), lambda: _rec(outputs={"force": T}),
     r"record 'bench': output signal\(s\) \['force'\] are not exported .*\['pressure'\]"),
    (dict(), lambda: _rec(inputs={"voltage": T, "current": T}),
     r"record 'bench': input signal\(s\) \['current'\] .* inputs are \['voltage'\]"),
    (dict(), lambda: _rec(inputs={}), r"record 'bench': the diagram's exported input\(s\) "
                                      r"\['voltage'\] are not given"),
    (dict(), lambda: _rec(inputs={"voltage": (T[:5], np.ones(5))}),
     r"record 'bench': input 'voltage' covers \[0, 0.004\] s, shorter than the fit horizon"),
    (dict(), lambda: _rec(units={"pressure": "bar"}),
     r"record 'bench': signal 'pressure' is in 'bar', the port's unit is 'Pa'"),
    (dict(fit=VC_PATHS), lambda: _rec(time=T[:2], inputs={"voltage": [1.0, 1.0]},
                                      outputs={"pressure": [1e5, 1e5]},
                                      mask={"pressure": [True, False]}),
     r"1 used samples, fewer than the 2 fitted unknowns"),
    (dict(), lambda: FrequencyRecord("frf", control.frd(np.ones(3), np.array([1., 2, 3])),
                                     "voltage", "force"),
     r"record 'frf': output 'force' is not an exported output .*\['pressure'\]"),
    (dict(gradient="symbolic"), None, r"gradient = 'symbolic' is not allowed"),
])
def test_bad_fits_refused_before_any_simulation(no_simulation, kwargs, records, match):
    args = dict(fit=["valve__discharge_coefficient"])
    args.update(kwargs)
    recs = records() if records else _rec()
    with pytest.raises(IdentificationError, match=match):
        identify(build_valve_chamber, VC, args.pop("fit"), recs, **args)


def test_initial_state_fitted_with_the_parameters():
    t = np.arange(0, 0.04, 1e-3)
    u = np.where(t < 0.02, 2.0, -2.0)
    x0 = np.array([2.0e5])            # the chamber starts at 2 bar, not the default 1 atm
    probe = TimeRecord("v", t, inputs={"voltage": u}, outputs={"pressure": t})
    y, _ = run_time_record(build_valve_chamber, VC, probe, ["pressure"], initial_state=x0)
    rng = np.random.default_rng(0)
    rec = TimeRecord("v", t, inputs={"voltage": u},
                     outputs={"pressure": y["pressure"][:, 0] + 300 * rng.standard_normal(t.size)},
                     noise={"pressure": 300}, initial_state="fit")
    res = identify(build_valve_chamber, VC, ["valve__discharge_coefficient"], rec,
                   start={"valve__discharge_coefficient": 0.45})
    assert res.names == ["valve__discharge_coefficient", "v.x0[0]"]
    assert res.initial_state == {"v": "fitted"}
    assert res.contains({"valve__discharge_coefficient": 0.539, "v.x0[0]": 2.0e5}) == {
        "valve__discharge_coefficient": True, "v.x0[0]": True}


def test_published_numbers_alone_need_no_diagram():
    rec = TargetRecord("published", [Target("flow", 0.6, 0.01)],
                       lambda p: {"flow": p.valve.discharge_coefficient * 1.1})
    res = identify(None, VC, ["valve__discharge_coefficient"], rec)
    assert res.estimates["valve__discharge_coefficient"] == pytest.approx(0.6 / 1.1, rel=1e-9)
