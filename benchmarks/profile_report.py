"""Profile `bsopt report` on the paper's problem (cProfile): where the time goes.

Builds the report three times in one process (the first pays the first imports),
profiles the third and prints, as a Markdown table, the cumulative time of each
phase (the functions named below) and the simulator's share.
docs/report.md quotes its output. Run:

    .venv/bin/python benchmarks/profile_report.py [--sizing SPEC]

The phases overlap only where one calls another (the simulator is called by
the Table 1, comparison and nominal-run phases). The first imports of cvxpy,
matplotlib and the like are the first run's time minus the second's.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: (label, file suffix, function name) of each phase.
PHASES = (
    ("solve (closed form, exact, CasADi, convex certificate)", "ballscrew_opt/solving.py",
     "solve_problem"),
    ("Table 1 (6 single-plant runs)", "ballscrew_opt/studies/simulate.py", "table1"),
    ("plan comparison (vertex and Monte Carlo sets)", "ballscrew_opt/studies/simulate.py",
     "compare_plans"),
    ("closed-loop figure runs", "ballscrew_opt/report/build.py", "_nominal_runs"),
    ("tuning", "ballscrew_opt/studies/tune.py", "tune"),
    ("sizing", "ballscrew_opt/report/build.py", "_sizing"),
    ("figures (matplotlib, PNG)", "ballscrew_opt/report/figures_report.py", "figure_png"),
    ("  of which the batch simulator", "ballscrew_opt/simulation/batch.py", "simulate"),
)


def _cumulative(stats: pstats.Stats, suffix: str, name: str) -> float:
    """Cumulative time of the outermost calls of ``name`` in a file ending with ``suffix``."""
    total = 0.0
    for (file, _line, func), (_cc, _nc, _tt, ct, callers) in stats.stats.items():
        if func == name and file.endswith(suffix):
            # count only calls from outside the function itself (recursion, imports)
            outer = {c: v for c, v in callers.items() if c[2] != name}
            total += sum(v[3] for v in outer.values()) if outer else ct
    return total


def _build(sizing: str | None, profiler: cProfile.Profile | None = None) -> float:
    from ballscrew_opt.report.build import ReportOptions
    from ballscrew_opt.report.writer import build_report

    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        if profiler is not None:
            profiler.enable()
        build_report(Path(tmp) / "report", sizing_path=Path(sizing) if sizing else None,
                     options=ReportOptions())
        if profiler is not None:
            profiler.disable()
        return time.perf_counter() - start


def profile(sizing: str | None) -> dict:
    """First run (with the first imports of cvxpy, matplotlib, ...), then a profiled run."""
    first = _build(sizing)
    second = _build(sizing)
    profiler = cProfile.Profile()
    profiled = _build(sizing, profiler)
    stats = pstats.Stats(profiler)
    phases = [(label, _cumulative(stats, suffix, name)) for label, suffix, name in PHASES]
    return {"first_run_s": first, "second_run_s": second, "profiled_run_s": profiled,
            "phases": phases}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizing", default=None)
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    result = profile(args.sizing)
    wall = result["profiled_run_s"]
    print(f"first run {result['first_run_s']:.2f} s, second run {result['second_run_s']:.2f} s "
          f"(the difference is the first imports of cvxpy, matplotlib, ...)\n")
    print("| phase (second run, under cProfile) | s | share |\n|---|---|---|")
    for label, seconds in result["phases"]:
        print(f"| {label} | {seconds:.2f} | {seconds / wall:.0%} |")
    rest = wall - sum(s for label, s in result["phases"] if not label.startswith(" "))
    print(f"| everything else (checks, Markdown, HTML, files) | {rest:.2f} | {rest / wall:.0%} |")
    print(f"| **total** | **{wall:.2f}** | 100% |")

if __name__ == "__main__":
    main()
