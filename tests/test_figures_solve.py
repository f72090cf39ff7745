"""`solve --plot` labels each curve by its method and marks the plan the other
commands follow (issue 18 item 9.7): export and simulate follow the exact plan
(or, under a jerk limit, the jerk-limited CasADi plan), not the CasADi plan."""

from __future__ import annotations

import pytest
from conftest import ROOT

from ballscrew_opt import load_problem
from ballscrew_opt.envelope import Envelope
from ballscrew_opt.report.figures_solve import (
    FOLLOWED_NOTE,
    NOT_FOLLOWED_NOTE,
    followed_key,
    method_label,
    plot_profiles,
    solve_plot_plans,
)
from ballscrew_opt.solving import PLAN_INTERVALS, solve_problem, time_optimal_plan

CURVE = ROOT / "problems" / "table_20kg_curve.toml"
JERK = ROOT / "problems" / "choi_son_jerk_limited.toml"


@pytest.fixture(scope="module")
def curve_report():
    return solve_problem(load_problem(CURVE), ["closed_form", "exact", "casadi"], 60)


def _legend(fig, panel: int = 0) -> dict[str, float]:
    """Legend text -> line width of the curves of one panel."""
    ax = fig.axes[panel]
    return {line.get_label(): line.get_linewidth() for line in ax.get_lines()
            if not line.get_label().startswith("_")}


def test_the_cli_plans_say_the_casadi_plan_is_not_followed(curve_report):
    # the plans cli/solve.py draws: the closed form and the CasADi plan (exact not drawn)
    r = curve_report.results
    plans = {"paper (closed form)": r["closed_form"].trajectory(),
             "time-optimal (CasADi)": r["casadi"].trajectory}
    assert followed_key(plans) is None
    names = list(_legend(plot_profiles(plans, Envelope.from_problem(curve_report.problem))))
    assert names[0].startswith("paper (closed form) (t_f = ")
    assert names[1].startswith(f"time-optimal (CasADi) ({NOT_FOLLOWED_NOTE}) (t_f = ")


def test_solve_plot_plans_label_by_method_and_mark_the_exact_plan(curve_report):
    plans, followed = solve_plot_plans(curve_report)
    assert list(plans) == ["closed form (eqs 8, 26)", "time-optimal, CasADi",
                           "time-optimal, exact"]
    assert followed == "time-optimal, exact"
    # the plan marked is the one export and simulate follow
    assert plans[followed].duration_s == time_optimal_plan(curve_report.problem).t_f_s
    assert [method_label(p) for p in plans.values()] == ["closed form", "CasADi, N = 60",
                                                         "exact"]
    fig = plot_profiles(plans, Envelope.from_problem(curve_report.problem), speed_plane=True,
                        torque_speed=curve_report.problem.input.torque_speed, followed=followed)
    widths = _legend(fig)
    (marked,) = [name for name in widths if FOLLOWED_NOTE in name and NOT_FOLLOWED_NOTE not in name]
    assert marked.startswith(f"time-optimal, exact: {FOLLOWED_NOTE} (t_f = ")
    assert widths[marked] > max(w for name, w in widths.items() if name != marked)
    (casadi,) = [name for name in widths if "CasADi" in name]
    assert NOT_FOLLOWED_NOTE in casadi
    speed_plane = _legend(fig, 4)
    assert "exact: (v, tau_h)" in speed_plane and "CasADi, N = 60: (v, tau_h)" in speed_plane


def test_under_a_jerk_limit_the_jerk_limited_plan_is_followed():
    problem = load_problem(JERK)
    other_n = solve_problem(problem, ["casadi"], 60)
    assert solve_plot_plans(other_n)[1] is None  # N = 60 is not the plan export writes
    report = solve_problem(problem, ["closed_form", "exact", "casadi"], PLAN_INTERVALS)
    plans, followed = solve_plot_plans(report)
    assert plans[followed].duration_s == time_optimal_plan(problem).t_f_s
    assert followed == "time-optimal, CasADi"
    assert method_label(plans[followed]).startswith("CasADi, jerk-limited")
    assert followed_key(plans) == followed  # the kinds alone say the same
    names = list(_legend(plot_profiles(plans, Envelope.from_problem(report.problem),
                                       followed=followed)))
    exact = [n for n in names if n.startswith("time-optimal, exact")][0]
    assert FOLLOWED_NOTE not in exact and NOT_FOLLOWED_NOTE not in exact
