"""analysis.calibrate on models whose answers are known in closed form."""

import math

import pytest

from analysis.calibrate import Target, compare_readings, fit, residual, value_needed, within


def model(v):
    a, b = v["a"], v["b"]
    return {"prod": a * b, "ratio": a / b, "a": a}


def test_fit_recovers_a_consistent_set():
    targets = [Target("prod", 6.0), Target("ratio", 1.5), Target("a", 3.0)]
    r = fit(model, targets, bounds={"a": (0.1, 10.0), "b": (0.1, 10.0)}, x0={"a": 1.0, "b": 1.0})
    assert r.values["a"] == pytest.approx(3.0, rel=1e-6)
    assert r.values["b"] == pytest.approx(2.0, rel=1e-6)
    assert r.all_within and r.conflicts == [] and r.at_bound == []
    # d log(a b) / d log b = 1, d log(a / b) / d log b = -1 (forward difference in log space)
    assert r.sensitivity["prod"]["b"] == pytest.approx(1.0, rel=1e-6)
    assert r.sensitivity["ratio"]["b"] == pytest.approx(-1.0, rel=1e-6)


def test_fit_reports_targets_that_pull_against_each_other():
    # one parameter, two targets 2 and 3 for the same output: the least-squares value of the
    # log residuals is the geometric mean sqrt(6); target 2 wants a down, target 3 wants it up
    targets = [Target("a", 2.0, tolerance=0.05), Target("a3", 3.0, tolerance=0.05)]

    def m(v):
        return {"a": v["a"], "a3": v["a"]}
    r = fit(m, targets, bounds={"a": (0.5, 5.0)}, x0={"a": 1.0}, fixed={"b": 1.0})
    assert r.values["a"] == pytest.approx(math.sqrt(6.0), rel=1e-5)
    assert r.values["b"] == 1.0
    assert r.residuals["a"] == pytest.approx(math.log(math.sqrt(6) / 2), rel=1e-4)
    assert r.pulls["a"] == {"up": ["a3"], "down": ["a"]}
    assert r.conflicts == [("a", "a3", "a")] and not r.all_within


def test_fit_onto_a_bound():
    r = fit(lambda v: {"a": v["a"]}, [Target("a", 20.0)], bounds={"a": (0.5, 5.0)},
            x0={"a": 1.0})
    assert r.values["a"] == pytest.approx(5.0, rel=1e-6) and r.at_bound == ["a"]


def test_inequality_targets_are_hinges():
    t_less, t_greater = Target("x", 2.0, check="less"), Target("x", 2.0, check="greater")
    assert residual(1.0, t_less) == 0.0 and residual(4.0, t_less) == pytest.approx(math.log(2))
    assert residual(4.0, t_greater) == 0.0 and residual(1.0, t_greater) == pytest.approx(-math.log(2))
    assert within(1.9, t_less) and not within(2.1, t_less)
    assert within(2.1, Target("x", 2.0, tolerance=0.1)) and not within(2.3, Target("x", 2.0))


def test_value_needed_bisects_in_log_scale():
    t = Target("a2", 4.0)
    v, seen = value_needed(lambda v: {"a2": v["a"] ** 2}, t, "a", (0.1, 100.0), rtol=1e-4)
    assert v == pytest.approx(2.0, rel=1e-4) and len(seen) <= 14
    none, seen = value_needed(lambda v: {"a2": v["a"] ** 2}, t, "a", (3.0, 10.0))
    assert none is None and min(seen.values()) == pytest.approx(9.0)   # the model stays above


def test_compare_readings_counts_what_each_reproduces():
    targets = [Target("prod", 6.0), Target("ratio", 1.5)]
    res = compare_readings(model, targets, {"right": dict(a=3.0, b=2.0),
                                            "wrong": dict(a=3.0, b=1.0)},
                           notes={"right": "the set that fits"})
    assert [r.n_within for r in res] == [2, 0]
    assert res[0].rms == pytest.approx(0.0, abs=1e-12) and res[0].note == "the set that fits"
    assert res[1].residuals["prod"] == pytest.approx(math.log(0.5))


@pytest.mark.parametrize("kw, match", [
    (dict(published=0.0), "published"), (dict(published=float("nan")), "published"),
    (dict(published=1.0, check="about"), "check"), (dict(published=1.0, tolerance=-1), "tolerance")])
def test_targets_refuse_meaningless_values(kw, match):
    with pytest.raises(ValueError, match=match):
        Target("t", **kw)


def test_fit_and_value_needed_refuse_bad_bounds_and_outputs():
    t = [Target("a", 1.0)]
    with pytest.raises(ValueError, match="0 < lo < hi"):
        fit(lambda v: {"a": v["a"]}, t, bounds={"a": (0.0, 1.0)}, x0={"a": 0.5})
    with pytest.raises(ValueError, match="outside its bounds"):
        fit(lambda v: {"a": v["a"]}, t, bounds={"a": (0.1, 1.0)}, x0={"a": 5.0})
    with pytest.raises(KeyError, match="no value for the targets"):
        fit(lambda v: {"b": 1.0}, t, bounds={"a": (0.1, 1.0)}, x0={"a": 0.5})
    with pytest.raises(ValueError, match="no log-ratio"):
        residual(-1.0, t[0])
    with pytest.raises(ValueError, match="bounds"):
        value_needed(lambda v: {"a": v["a"]}, t[0], "a", (1.0, 1.0))
    with pytest.raises(ValueError, match="readings is empty"):
        compare_readings(lambda v: {"a": 1.0}, t, {})


def test_value_needed_takes_a_zero_output_as_below():
    # a model that gives 0 (e.g. no contact) below a threshold: still bracketed
    t = Target("y", 4.0)
    v, seen = value_needed(lambda v: {"y": 0.0 if v["a"] < 1 else v["a"] ** 2}, t, "a",
                           (0.1, 100.0), rtol=1e-3)
    assert v == pytest.approx(2.0, rel=2e-3) and 0.0 in seen.values()
