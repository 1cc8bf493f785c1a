"""analysis.sweep.SweepResult.to_dataframe and analysis.plots.sweep_plot: the frame holds exactly
the sweep's parameters and scalar metrics, the figure's data is exactly the metric.

Serial sweeps of small closed-form functions (no pydrake): each test runs in well under a second.
"""

import json
import math
import pickle
import sys
import warnings

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import QuadMesh

from analysis.plots import sweep_plot
from analysis.sweep import SweepResult, grid_product, sweep
from tests.analysis import _sweep_fns as fns


def metrics(point):
    """Scalars, a text metric, a nested dict and a list (the list is not a column)."""
    a, b = point["a"], point["b"]
    return {"prod": a * b, "sum": a + b, "sign": "neg" if a * b < 0 else "pos",
            "stats": {"max": max(a, b), "min": min(a, b)}, "vec": [a, b], "ok": a > b}


def fail_big(point):
    if point["a"] > 2:
        raise ValueError(f"too big: {point['a']}")
    return {"prod": point["a"] * point["b"]}


def run(fn, grid, tmp_path, name="s.jsonl", **kw):
    return sweep(fn, grid, tmp_path / name, executor="serial", progress=False, **kw)


def test_frame_has_one_row_per_point_and_the_sweeps_values(tmp_path):
    grid = grid_product(a=[1.0, 2.0, 3.0], b=[0.5, -2.0], actuator="CEA")
    res = run(metrics, grid, tmp_path)
    assert isinstance(res, SweepResult)
    assert res == [json.loads(json.dumps(metrics(p))) for p in grid]
    frame = res.to_dataframe()
    assert list(frame.columns) == ["a", "b", "actuator", "prod", "sum", "sign", "stats.max",
                                   "stats.min", "ok"]  # "vec" (a list) is left out
    assert frame.attrs["parameters"] == ["a", "b", "actuator"]
    assert frame.attrs["metrics"] == ["prod", "sum", "sign", "stats.max", "stats.min", "ok"]
    assert len(frame) == 6 and list(frame.index) == list(range(6)) and frame.index.name == "point"
    for i, (p, r) in enumerate(zip(grid, res)):
        row = frame.loc[i]
        assert (row["a"], row["b"], row["actuator"]) == (p["a"], p["b"], "CEA")
        assert row["prod"] == p["a"] * p["b"] and row["sum"] == p["a"] + p["b"]
        assert row["sign"] == r["sign"] and row["ok"] == (p["a"] > p["b"])
        assert (row["stats.max"], row["stats.min"]) == (max(p["a"], p["b"]), min(p["a"], p["b"]))
    assert frame["prod"].dtype == np.float64 and frame["ok"].dtype == bool
    # a re-run runs nothing and gives the same frame
    again = run(metrics, grid, tmp_path)
    pd.testing.assert_frame_equal(again.to_dataframe(), frame)


def test_metric_named_like_a_parameter_scalar_results_and_duplicates(tmp_path):
    grid = [{"i": 2}, {"i": 0}, {"i": 2}]
    frame = run(fns.marked, grid, tmp_path, "m.jsonl").to_dataframe()
    # fns.marked returns {"i", "square", "root", "pair"}: "i" is also the parameter, "pair" a list
    assert list(frame.columns) == ["i", "result.i", "square", "root"]
    assert frame["i"].tolist() == [2, 0, 2] and frame["result.i"].tolist() == [2, 0, 2]
    assert frame["square"].tolist() == [4, 0, 4]
    assert frame["root"].tolist() == [2 ** 0.5, 0.0, 2 ** 0.5]
    # a result that is a number is the column "result"
    grid = grid_product(a=[1, 2], b=[3.0, 4.0])
    frame = run(fns.scaled, grid, tmp_path, "x.jsonl").to_dataframe()
    assert list(frame.columns) == ["a", "b", "result"]
    assert frame["result"].tolist() == [p["a"] * p["b"] for p in grid]
    # a custom key that ignores "w": each row has its own grid position's parameters
    key = lambda p: f"i={p['i']}"  # noqa: E731
    res = run(fns.marked, [{"i": 1, "w": 0.5}, {"i": 1, "w": 9.0}], tmp_path, "k.jsonl", key=key)
    frame = res.to_dataframe()
    assert frame["w"].tolist() == [0.5, 9.0] and frame["square"].tolist() == [1, 1]


def test_failed_points_are_nan_and_meta_columns_say_why(tmp_path):
    grid = grid_product(a=[1, 2, 3], b=[2.0])
    with pytest.warns(RuntimeWarning, match="1 of 3 points raised"):
        res = run(fail_big, grid, tmp_path)
    assert res == [{"prod": 2.0}, {"prod": 4.0}, None]
    frame = res.to_dataframe()
    assert list(frame.columns) == ["a", "b", "prod"]
    assert frame["prod"].tolist()[:2] == [2.0, 4.0] and math.isnan(frame["prod"].iloc[2])
    meta = res.to_dataframe(meta=True)
    assert list(meta.columns) == ["a", "b", "prod", "error", "seconds"]
    assert meta["error"].isna().tolist() == [True, True, False]
    assert meta["error"].iloc[2] == "ValueError: too big: 3"
    assert (meta["seconds"] >= 0).all() and meta["seconds"].tolist() == res.seconds
    assert res.errors[2]["type"] == "ValueError" and res.errors[:2] == [None, None]


def test_sweep_result_is_still_a_list(tmp_path):
    grid = grid_product(a=[1, 2], b=[3])
    res = run(fns.scaled, grid, tmp_path)
    assert res == [3, 6] and [3, 6] == res and json.dumps(res) == "[3, 6]"
    assert res.points == grid and res.parameters == ["a", "b"]
    back = pickle.loads(pickle.dumps(res))
    assert back == res and back.points == res.points
    pd.testing.assert_frame_equal(back.to_dataframe(), res.to_dataframe())
    res.append(9)
    with pytest.raises(ValueError, match="changed after sweep"):
        res.to_dataframe()
    with pytest.raises(ValueError, match="one of each per grid position"):
        SweepResult([1, 2], points=[{"a": 1}])


def test_to_dataframe_without_pandas_names_the_extra(tmp_path, monkeypatch):
    res = run(fns.scaled, [{"a": 1, "b": 2}], tmp_path)
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas -> ImportError
    with pytest.raises(ImportError, match=r"drake-actuators\[pandas\]"):
        res.to_dataframe()


def test_sweep_plot_one_parameter_line_is_the_metric(tmp_path):
    grid = grid_product(a=[3.0, 1.0, 2.0], b=[0.5])  # not sorted: the line is
    res = run(metrics, grid, tmp_path)
    fig = sweep_plot(res, "prod", x="a", xlabel="a [m]", ylabel="a b [m^2]", logx=True)
    (ax,) = fig.axes
    (line,) = ax.get_lines()
    assert list(line.get_xdata()) == [1.0, 2.0, 3.0]
    assert list(line.get_ydata()) == [0.5, 1.0, 1.5]
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_xscale()) == ("a [m]", "a b [m^2]", "log")
    # the frame works the same, and a filter fixes another parameter
    grid2 = grid_product(a=[1.0, 2.0], b=[0.5, -2.0])
    frame = run(metrics, grid2, tmp_path, "2.jsonl").to_dataframe()
    (line,) = sweep_plot(frame[frame["b"] == -2.0], "sum", x="a").axes[0].get_lines()
    assert list(line.get_ydata()) == [-1.0, 0.0]
    # without the filter the points are ambiguous: the message names the other parameter
    with pytest.raises(ValueError, match=r"same a: the parameter\(s\) \['b'\] vary too"):
        sweep_plot(frame, "sum", x="a")
    with pytest.raises(ValueError, match="no column"):
        sweep_plot(frame, "power", x="a")


def test_sweep_plot_two_parameters_lines_and_heatmap(tmp_path):
    grid = grid_product(a=[1.0, 2.0, 4.0], b=[0.5, -2.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = run(metrics, grid, tmp_path)
    fig = sweep_plot(res, "prod", x="a", by="b")
    ax = fig.axes[0]
    lines = ax.get_lines()
    assert [ln.get_label() for ln in lines] == ["-2.0", "0.5"]  # numbers sorted
    for line, b in zip(lines, (-2.0, 0.5)):
        assert list(line.get_xdata()) == [1.0, 2.0, 4.0]
        assert list(line.get_ydata()) == [a * b for a in (1.0, 2.0, 4.0)]
    assert ax.get_legend().get_title().get_text() == "b"
    fig = sweep_plot(res, "prod", x="a", by="b", kind="heatmap")
    ax = fig.axes[0]
    (mesh,) = [c for c in ax.collections if isinstance(c, QuadMesh)]
    assert np.array_equal(np.asarray(mesh.get_array()).reshape(2, 3),
                          [[a * b for a in (1.0, 2.0, 4.0)] for b in (-2.0, 0.5)])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["1", "2", "4"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["-2", "0.5"]
    assert fig.axes[1].get_ylabel() == "prod"  # the colour bar
    with pytest.raises(ValueError, match="heat map needs a second parameter"):
        sweep_plot(res, "prod", x="a", kind="heatmap")
