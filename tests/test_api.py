"""The public API: docs/api.md's examples run as doctests, and to_dict() is the --json."""

from __future__ import annotations

import doctest
import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

import ballscrew_opt as bs
from ballscrew_opt.jsonout import dumps
from bsopt.app import app

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def in_copy(tmp_path, monkeypatch):
    """A folder holding a copy of problems/, as a user's working folder."""
    shutil.copytree(ROOT / "problems", tmp_path / "problems")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_docs_api_examples_run(in_copy):
    failures, tried = doctest.testfile(
        str(ROOT / "docs" / "api.md"), module_relative=False,
        optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False,
    )
    assert tried > 20  # the examples were found (a broken fence would hide them)
    assert failures == 0


def _cli_json(*args: str) -> dict:
    result = CliRunner().invoke(app, [*args, "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def _without_times(value):
    """The same data without wall-clock solve times (the only part that may differ)."""
    if isinstance(value, dict):
        return {k: _without_times(v) for k, v in value.items() if k != "solve_time_s"}
    if isinstance(value, list):
        return [_without_times(v) for v in value]
    return value


def test_solve_to_dict_is_the_json():
    methods = ["closed_form", "exact", "nominal", "lower_bound"]
    cli = _cli_json("solve", *[a for m in methods for a in ("-m", m)])
    api = json.loads(dumps(bs.solve(None, methods=methods).to_dict()))
    assert _without_times(api) == _without_times(cli)


def test_simulate_to_dict_is_the_json():
    cli = _cli_json("simulate", "--plants", "vertices", "--trajectory", "time-optimal")
    report = bs.simulate(None, plants="vertices", trajectory="time-optimal")
    assert json.loads(dumps(report.to_dict())) == cli


def test_size_to_dict_is_the_json():
    cli = _cli_json("size", "--top", "5")
    api = json.loads(dumps(bs.size().to_dict(5)))
    assert _without_times(api) == _without_times(cli)


@pytest.mark.parametrize(
    ("call", "parameter"),
    [
        (lambda: bs.simulate(None, plants="everything"), "`plants`"),
        (lambda: bs.simulate(None, horizon_s=-1.0), "`horizon_s`"),
        (lambda: bs.simulate(None, controller="pid"), "`controller`"),
        (lambda: bs.solve(None, methods=["magic"]), "methods"),
        (lambda: bs.solve(None, intervals=1), "intervals"),
    ],
)
def test_errors_name_parameters_not_flags(call, parameter):
    with pytest.raises(bs.SpecError) as info:
        call()
    assert parameter in str(info.value)
    assert "--" not in str(info.value)


def test_adapt_to_dict_is_the_json_and_carries_the_aggregates():
    # issue 17 item 7: the aggregates the command shows come from the library
    import numpy as np

    from ballscrew_opt import api

    args = dict(plants="monte-carlo", n=3, moves=2, seed=1)
    cli = _cli_json("adapt", "--plants", "monte-carlo", "--n", "3", "--moves", "2",
                    "--seed", "1")
    report = api.adapt(None, **args)
    assert json.loads(dumps(report.to_dict())) == cli
    r, m = report.result, report.moves
    summary = cli["summary"]
    assert m.mean_planned_t_f_s.tolist() == summary["mean_planned_t_f_s"]
    assert m.time_saved_percent.tolist() == summary["mean_time_saved_percent"]
    assert m.max_above_own_optimum_percent.tolist() == summary["max_above_own_optimum_percent"]
    assert report.inconsistent_logs == summary["inconsistent_logs"]
    for k in range(2):
        settle = np.array([p["moves"][k]["settling_time_s"] or np.nan for p in cli["plants"]])
        inside = [p["moves"][k]["true_plant_inside"] for p in cli["plants"]]
        assert m.never_settled[k] == int(np.isnan(settle).sum())
        assert m.worst_settling_s[k] == np.nanmax(settle)
        assert m.true_plant_inside_percent[k] == pytest.approx(100.0 * np.mean(inside))
        assert m.max_abs_input[k] == max(p["moves"][k]["max_abs_input"] for p in cli["plants"])
        for i, plant in enumerate(cli["plants"]):
            box, prior = plant["moves"][k]["box"], cli["prior_box"]
            assert m.beta_box_percent[k, i] == pytest.approx(
                100.0 * (box["beta_max"] - box["beta_min"])
                / (prior["beta_max"] - prior["beta_min"]), rel=1e-12)
            assert m.alpha_box_percent[k, i] == pytest.approx(
                100.0 * (box["alpha_max"] - box["alpha_min"])
                / (prior["alpha_max"] - prior["alpha_min"]), rel=1e-12)
    assert m.beta_box_percent[0].tolist() == [100.0] * 3  # move 1 runs on the prior box
    assert m.mean_coulomb_width is None  # the paper's rig has no dry friction
    assert report.disturbance_bound == bs.load_problem(None).plant.disturbance_max
    assert r.plants.size == 3
    assert json.loads(dumps(m.to_dict()))["never_settled"] == m.never_settled.tolist()


def test_adapt_errors_name_parameters_not_flags():
    from ballscrew_opt import api

    for kwargs, parameter in (({"moves": 0}, "`moves`"), ({"n": 0}, "`n`"),
                              ({"seed": -1}, "`seed`"), ({"friction": "x"}, "`friction`"),
                              ({"setting": "x"}, "`setting`"), ({"plants": "x"}, "`plants`")):
        with pytest.raises(bs.SpecError) as info:
            api.adapt(None, **kwargs)
        assert parameter in str(info.value)
        assert "--" not in str(info.value)


def test_size_summary_is_the_json_and_carries_the_table_columns():
    from ballscrew_opt import api
    from ballscrew_opt.sizing.result import MARGIN_CHECKS

    view = api.size_summary(bs.size(), top=5)
    cli = _cli_json("size", "--top", "5")
    assert _without_times(json.loads(dumps(view.to_dict()))) == _without_times(cli)
    assert len(view.candidates) == len(cli["best"]) == 5
    speed = ("motor_speed", "critical_speed", "dn_value", "linear_speed")
    for columns, candidate in zip(view.candidates, cli["best"], strict=True):
        checks = candidate["checks"]
        assert columns.speed_utilisation == max(checks[k]["utilisation"] for k in speed)
        assert columns.worst_other_check in MARGIN_CHECKS
        assert columns.worst_other_utilisation == max(
            checks[k]["utilisation"] for k in MARGIN_CHECKS)
    assert [a["key"] for a in view.defaults] == [
        a["key"] for a in cli["assumptions"] if a["source"] == "default"]
    assert view.defaults  # the paper's rig spec leaves some keys to their defaults
