"""Section 2, arrival time: the closed form, the time-optimal plan, the nominal optimum
and the lower bound, with the profiles figure.

Runs ``solve_problem`` once with every method but the convex certificate (which
:mod:`.solvers` runs beside, in a second process, and adds when the run ends);
the data key ``solve`` is the finished :class:`~ballscrew_opt.solving.SolveReport`.
"""

from __future__ import annotations

from ballscrew_opt.errors import InfeasibleError, SolverError
from ballscrew_opt.report.document import Block, Figure, Paragraph, Table
from ballscrew_opt.report.section import Run, Section
from ballscrew_opt.report.text import change, heading, num, paper_shown, sig

STEP = "solving (closed form, exact, CasADi, cvxpy, bounds)"


def check(solved) -> None:
    """InfeasibleError or SolverError when ``solved`` says the problem failed."""
    if solved.infeasible_reason is not None:
        raise InfeasibleError(solved.infeasible_reason)
    if solved.solver_failure is not None:
        raise SolverError(solved.solver_failure)


def collect(run: Run) -> None:
    from ballscrew_opt.solving import METHODS, solve_problem

    run.tick()
    run.solved = solve_problem(run.problem, [name for name in METHODS if name != "convex"],
                               run.options.intervals)
    check(run.solved)


def figures(run: Run) -> None:
    from ballscrew_opt.envelope import Envelope
    from ballscrew_opt.report.figures_report import figure_png
    from ballscrew_opt.report.figures_solve import plot_profiles

    exact = run.solved.results["exact"]
    closed = run.solved.results["closed_form"]
    if run.with_paper:
        plans = {"paper (closed form)": closed.trajectory(),
                 "time-optimal (exact)": exact.trajectory}
        title = "Fig. 2 of the paper with the time-optimal plan: profiles and input envelope"
    else:
        plans = {"closed form": closed.trajectory(), "time-optimal (exact)": exact.trajectory}
        title = "Closed-form and time-optimal plans: profiles and input envelope"
    from ballscrew_opt.solving import PLAN_EXACT, plan_method

    # the exact plan is the one the closed loop follows, unless a jerk limit is set
    followed = "time-optimal (exact)" if plan_method(run.problem) == PLAN_EXACT else None
    run.images["profiles.png"] = figure_png(plot_profiles(
        plans, Envelope.from_problem(run.problem), title, followed=followed))


def blocks(data: dict, titles: dict) -> list[Block]:
    paper = paper_shown(data)
    solve = data["solve"]
    cf = solve["closed_form"]
    to = solve["time_optimal"]
    ex = to["exact"]
    nom = solve["nominal_optimal"]
    lb = solve["lower_bound"]
    ref = cf["t_min_s"]
    closed_label = ("paper's closed form, eq 26 (triangular profile)" if paper
                    else "closed form, eq 26 (triangular profile)")
    rows = (
        (closed_label, num(ref, 6), "ref.",
         f"binding: {cf['binding']}; a = {num(cf['acceleration_rad_s2'], 2)} rad/s², "
         f"peak {num(cf['peak_velocity_rad_s'], 2)} rad/s"),
        ("**robust time-optimal plan (exact phase plane)**", f"**{num(ex['t_f_s'], 6)}**",
         f"**{change(ref, ex['t_f_s'])}**",
         f"{ex['message']}; switch at {num(ex['switch_time_s'], 4)} s, peak "
         f"{num(ex['peak_velocity_rad_s'], 2)} rad/s"),
        ("nominal-plant optimum (not robust)", num(nom["t_f_s"], 6), change(ref, nom["t_f_s"]),
         f"{nom['message']}; only β = {sig(nom['beta'])}, α = {sig(nom['alpha'])}"),
        ("lower bound for any controller", num(lb["t_f_s"], 6), change(ref, lb["t_f_s"]),
         lb["message"]),
    )
    gain = to["gain_over_paper_percent"]
    if paper:
        caption_gain = f"the gain over the paper is {num(gain, 1)} % of its arrival time."
        figure_text = (
            "The figure is the paper's Fig. 2 (position, velocity, acceleration and the input "
            "envelope τ_h, τ_l the robust controller may need) with the time-optimal plan "
            "drawn on the same axes; dashed lines are the input limits.")
        caption = ("Fig. 2 of the paper beside the time-optimal plan: profiles and input "
                   "envelope τ_h (solid), τ_l (dotted) against the limits (dashed).")
    else:
        caption_gain = f"the gain over the closed form is {num(gain, 1)} % of its arrival time."
        figure_text = (
            "The figure shows both plans' position, velocity and acceleration and the input "
            "envelope τ_h, τ_l the robust controller may need to follow each; dashed lines "
            "are the input limits.")
        caption = ("The closed-form and the time-optimal plans: profiles and input envelope "
                   "τ_h (solid), τ_l (dotted) against the limits (dashed).")
    return [
        heading(2, titles["arrival"]),
        Table(("plan", "t_f (s)", "vs the closed form", "notes"), rows,
              caption="robust = every plant in the box follows the plan within the input "
                      "limits; " + caption_gain,
              align=("l", "r", "r", "l")),
        Paragraph(
            f"The robust plan is {num(lb['robust_excess_percent'], 2)} % above the lower bound, "
            "so little is left for any other controller or plan on this box. " + figure_text
        ),
        Figure("profiles.png", caption, "profiles and input envelope"),
    ]


SECTION = Section(
    "arrival", "Arrival time: closed form, time-optimal plan, nominal optimum, lower bound",
    blocks, collect=collect, figures=figures, steps=lambda run: [STEP])
