"""The report's words say what its numbers are (issue 18 item 9): a longer move is
called longer, a setting that is not admissible is not called tuned, no issue numbers
in the document, and the sizing appendix names the source of each value truly."""

from __future__ import annotations

import re

import pytest

from ballscrew_opt.report.markdown import render_markdown
from ballscrew_opt.report.registry import section_titles
from ballscrew_opt.report.sections import adaptive
from ballscrew_opt.report.text import above_or_below, shorter_or_longer


def test_shorter_or_longer_by_sign():
    assert shorter_or_longer(0.8) == "0.8 % shorter than"
    assert shorter_or_longer(-0.8) == "0.8 % longer than"
    assert shorter_or_longer(-0.04) == "as long as"
    assert above_or_below(0.123) == "0.12 % above"
    assert above_or_below(-0.123) == "0.12 % below"
    assert above_or_below(0.0001) == "at"


def _move(k: int, planned: float, fixed: float, own: float) -> dict:
    return {
        "move": k, "direction": 1 if k % 2 else -1, "planned_t_f_s": planned,
        "settling_time_s": planned + 0.01, "settled": True, "late_s": 0.01,
        "max_abs_input": 4.0, "within_limits": True, "plan_margin": 0.3, "checked": True,
        "true_plant_inside": True, "log_consistent": True,
        "box": {"beta_min": 0.9, "beta_max": 1.1, "alpha_min": 1.9, "alpha_max": 2.1},
        "gain_vs_fixed_percent": 100.0 * (1.0 - planned / fixed),
        "above_own_optimum_percent": 100.0 * (planned / own - 1.0),
    }


def _vertex_move(k: int) -> dict:
    return {"move": k, "mean_planned_t_f_s": 0.44, "mean_time_saved_percent": 1.0,
            "mean_above_own_optimum_percent": 0.5, "max_above_own_optimum_percent": 1.0,
            "true_plant_inside": 4, "outside_max_rel": 0.0, "inconsistent_logs": 0,
            "never_settled": 0, "worst_settling_s": 0.5, "max_abs_input": 4.0,
            "beyond_limits": 0, "max_plan_margin": 0.3, "unchecked": 0}


def _adaptive_data(planned_last: float, fixed: float = 0.4439, own: float = 0.44) -> dict:
    moves = [_move(1, 0.46, fixed, own), _move(2, 0.45, fixed, own),
             _move(3, planned_last, fixed, own)]
    return {"adaptive": {
        "moves": 3, "setting_key": "problem", "setting_name": "problem file's setting",
        "setting": {"reaching_margin": 0.2, "boundary_layer_rad_s": 2.0, "c_per_s": 40.0,
                    "plan_margin": 0.3},
        "horizon_s": 1.5, "tolerance_rad": 0.01,
        "prior_box": {"beta_min": 0.8, "beta_max": 1.2, "alpha_min": 1.8, "alpha_max": 2.2},
        "fixed_robust_t_f_s": fixed, "checked_plans": True, "sample_average": False,
        "gain_floor": None, "input_limits": [-5.0, 5.0],
        "nominal": {"own_optimum_s": own, "moves": moves},
        "nominal_outside_max_rel": 0.0,
        "vertices": {"n_plants": 4, "moves": [_vertex_move(k) for k in (1, 2, 3)]},
    }}


def _adaptive_markdown(data: dict) -> str:
    titles = section_titles(False, adaptive=True)
    return render_markdown(adaptive.blocks(data, titles))


def test_a_longer_last_move_is_called_longer():
    # the case of issue 18 item 9: 0.4476 s against a fixed robust plan of 0.4439 s
    md = _adaptive_markdown(_adaptive_data(0.4476))
    assert "0.44760 s: 0.8 % longer than the fixed robust plan (0.44390 s)" in md
    assert "-0.8 %" not in md and "shorter" not in md
    assert "1.73 % above its own robust optimum" in md


def test_a_shorter_last_move_is_called_shorter():
    md = _adaptive_markdown(_adaptive_data(0.4400, own=0.4410))
    assert "0.44000 s: 0.9 % shorter than the fixed robust plan (0.44390 s)" in md
    assert "0.23 % below its own robust optimum" in md


def test_the_adaptive_section_names_no_issue():
    md = _adaptive_markdown(_adaptive_data(0.4476))
    assert not re.search(r"\bissue\b", md, re.IGNORECASE)
    assert "Move 3 against the target of docs/adaptive.md (within 3 % of the own robust " \
           "optimum)" in md


@pytest.mark.parametrize("module", ["adaptive", "arrival", "closed_loop", "problem",
                                    "reproducibility", "sheet", "sizing", "solvers",
                                    "summary", "table1"])
def test_no_issue_numbers_in_strings_of_the_report_sections(module):
    """No string literal of a section (other than its docstrings) names an issue."""
    import ast
    import importlib

    source = importlib.import_module(f"ballscrew_opt.report.sections.{module}").__file__
    tree = ast.parse(open(source, encoding="utf-8").read())
    docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                  if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef))
                  and node.body and isinstance(node.body[0], ast.Expr)
                  and isinstance(node.body[0].value, ast.Constant)}
    for node in ast.walk(tree):
        if (isinstance(node, ast.Constant) and isinstance(node.value, str)
                and id(node) not in docstrings):
            assert not re.search(r"\bissue\s+\d", node.value, re.IGNORECASE), node.value


# --- a tuned setting that is not admissible (report --tune) ----------------------------
def _tuning(admissible: bool, is_baseline: bool = False, defaulted: bool = True) -> dict:
    return {"c_per_s": 40.0, "reaching_margin": 0.2, "boundary_layer_rad_s": 2.0,
            "plan_margin": 0.3, "worst_settling_s": 1.2, "never_settled": 0 if admissible else 3,
            "max_abs_input": 5.4, "admissible": admissible, "feasible": admissible,
            "is_baseline": is_baseline, "controller_defaulted": defaulted}


def _loop_data(tuning: dict, defaulted: bool) -> tuple[dict, dict]:
    from ballscrew_opt.report.settings import setting_name

    keys = ["tuned"] if defaulted else ["problem", "tuned"]
    entries = [{"key": k, "name": setting_name(k, tuning)} for k in keys]
    data = {"closed_loop": {"settings": entries, "tuning": tuning},
            "problem": {"controller_defaulted": defaulted},
            "comparison": {"paper_problem": False, "paper_shown": False}}
    return data, entries[-1]


@pytest.mark.parametrize("defaulted", [True, False])
def test_a_setting_that_is_not_admissible_is_not_called_tuned(defaulted):
    from ballscrew_opt.report.sections.closed_loop import setting_origin
    from ballscrew_opt.report.sections.summary import _controller_sentence

    data, entry = _loop_data(_tuning(False, defaulted=defaulted), defaulted)
    assert entry["name"] == "closest setting found by the tuner, not admissible"
    summary = _controller_sentence(data)
    assert "tuned for this axis" not in summary
    assert "**no admissible setting found** by `bsopt tune`" in summary
    assert "the report verifies the closest setting found by the tuner, not admissible" in summary
    origin = setting_origin(data, entry)
    assert "tuned setting" not in origin.lower()
    assert "**No setting it tried is admissible**" in origin
    assert "this is the closest it found: worst settling 1.2000 s" in origin
    assert "3 plants never settling" in origin


@pytest.mark.parametrize(("defaulted", "kept"), [
    (True, "default setting, kept by the tuner, not admissible"),
    (False, "problem file's setting, kept by the tuner, not admissible")])
def test_a_kept_baseline_that_is_not_admissible_is_named_for_what_it_is(defaulted, kept):
    from ballscrew_opt.report.sections.closed_loop import setting_origin
    from ballscrew_opt.report.sections.summary import _controller_sentence

    data, entry = _loop_data(_tuning(False, is_baseline=True, defaulted=defaulted), defaulted)
    assert entry["name"] == kept
    assert f"the report verifies the {kept}" in _controller_sentence(data)
    own = "defaults" if defaulted else "problem file's own setting"
    assert f"no searched setting came closer than the {own}, which it keeps" in (
        setting_origin(data, entry))


def test_an_admissible_tuned_setting_keeps_its_words():
    from ballscrew_opt.report.sections.closed_loop import setting_origin
    from ballscrew_opt.report.sections.summary import _controller_sentence

    data, entry = _loop_data(_tuning(True), True)
    assert entry["name"] == "tuned setting"
    assert _controller_sentence(data) == (
        "Controller setting: **tuned for this axis** by `bsopt tune`, because the problem "
        "file has no [controller] section.")
    assert setting_origin(data, entry).startswith("The **tuned setting**: the problem file "
                                                  "has no [controller] section, so `bsopt tune`")


# --- the problem section names the controller defaults a partial [controller] took --------
def test_the_problem_section_says_which_controller_defaults_it_used(tmp_path):
    from conftest import MINIMAL_TOML, write_problem

    from ballscrew_opt import load_problem
    from ballscrew_opt.problem_io import controller_defaults_note
    from ballscrew_opt.report.registry import APPENDICES
    from ballscrew_opt.report.sections.problem import blocks, problem_parameters

    text = MINIMAL_TOML.replace("c = 7.3787\nsample_time_s = 0.905e-3\n",
                                "sample_time_s = 0.5e-3\n")
    problem = load_problem(write_problem(tmp_path, text))
    data = {"problem": {"source": "p.toml", "parameters": problem_parameters(problem),
                        "controller_defaulted": False,
                        "controller_note": controller_defaults_note(problem)},
            "comparison": {"paper_problem": False, "paper_shown": False}}
    md = render_markdown(blocks(data, {**section_titles(False), **APPENDICES}))
    assert ("Defaults used: the file's [controller] leaves out c, reaching_margin, "
            "boundary_layer_rad_s; [input] leaves out feedback_margin: defaults c = 30 1/s, "
            "reaching margin eta = 0.1 u, boundary layer phi = 1.885 rad/s, plan margin "
            "0.2 u (docs/problem_files.md).") in md
    rows = {r["key"]: r["value"] for r in data["problem"]["parameters"]}
    assert rows["reaching_margin"] == pytest.approx(0.1) and rows["feedback_margin"] == (
        pytest.approx(0.2))
