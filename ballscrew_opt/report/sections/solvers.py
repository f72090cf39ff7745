"""Section 3, solver agreement: exact, CasADi and the cvxpy certificate on one box.

The convex certificate runs in a second process from the start of the run
(:mod:`ballscrew_opt.report.convex_job`: the same call on the same problem, so the
same numbers) and is added to the solve of :mod:`.arrival` when the run ends; the
data key ``solve`` is then written, as ``solve_problem(problem, ["all"], N)``
would return it.
"""

from __future__ import annotations

from ballscrew_opt.report.document import Block, Paragraph, Table
from ballscrew_opt.report.section import Run, Section
from ballscrew_opt.report.sections.arrival import check
from ballscrew_opt.report.sections.reproducibility import display_path
from ballscrew_opt.report.text import change, finite, heading, num, paper_shown, sig


def start(run: Run) -> None:
    from ballscrew_opt.report import convex_job

    run.convex_job = convex_job.start(run.problem, run.options.intervals)
    run.jobs.append(run.convex_job)


def _with_convex(solved, convex):
    """``solved`` with the convex certificate among its results, in METHODS order (as
    ``solve_problem(problem, ["all"], N)`` returns them)."""
    import dataclasses

    from ballscrew_opt.solving import METHODS

    results = dict(solved.results, convex=convex)
    return dataclasses.replace(
        solved, results={name: results[name] for name in METHODS if name in results})


def finish(run: Run) -> None:
    run.solved = _with_convex(run.solved, run.convex_job.result())
    check(run.solved)
    solve_data = run.solved.to_dict()
    if isinstance(solve_data.get("problem"), dict) and "source" in solve_data["problem"]:
        solve_data["problem"]["source"] = display_path(run.problem_path)
    run.data["solve"] = solve_data


def blocks(data: dict, titles: dict) -> list[Block]:
    solve = data["solve"]
    to = solve["time_optimal"]
    ex, ca, cv = to["exact"], to["casadi"], solve["convex"]
    lo, hi = cv["bracket_s"]
    exact_t = ex["t_f_s"]
    inside = finite(lo) and finite(hi) and lo - 1e-9 <= exact_t <= hi + 1e-9
    start = "the paper's profile" if paper_shown(data) else "the closed-form profile"
    rows = (
        ("exact (phase plane)", num(exact_t, 6), "ref.", "–", sig(ex["solve_time_s"], 3),
         ex["message"]),
        ("CasADi / IPOPT", num(ca["t_f_s"], 6), change(exact_t, ca["t_f_s"]),
         str(ca["intervals"]), sig(ca["solve_time_s"], 3),
         f"{ca['ipopt_status']}, {ca['iterations']} iterations, max violation "
         f"{sig(ca['max_violation'], 2)}"),
        ("cvxpy restriction (upper end of the bracket)", num(hi, 6), change(exact_t, hi),
         str(cv["intervals"]), sig(cv["solve_time_s"], 3),
         f"{cv['lp_solves']} LP solves ({cv['solver']}), both ends"),
        ("cvxpy relaxation (lower end of the bracket)", num(lo, 6), change(exact_t, lo),
         str(cv["intervals"]), "(above)",
         f"bracket width {num(cv['bracket_width_percent'], 2)} %"),
    )
    return [
        heading(2, titles["solvers"]),
        Paragraph(
            "Three independent methods on the same box: the exact phase-plane solution, the "
            f"free-final-time NLP in CasADi (started from {start}, not from the "
            "exact answer), and the cvxpy certificate, whose relaxation uses only the "
            f"envelope. The exact time lies {'inside' if inside else '**outside**'} the "
            f"certified bracket [{num(lo, 6)}, {num(hi, 6)}] s."
        ),
        Table(("method", "t_f (s)", "vs exact", "N", "solve time (s)", "notes"), rows,
              align=("l", "r", "r", "r", "r", "l")),
    ]


SECTION = Section("solvers", "Solver agreement", blocks, start=start, finish=finish)
