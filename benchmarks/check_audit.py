"""Audit of adapt's pre-move check over the whole box (issue 18, item 6).

For each problem: ``adapt`` on Monte Carlo plants (their boxes after the first move
are the "Monte Carlo boxes"), then every box of moves 2..K re-planned as adapt planned
it (its box, its plan margin) and run with ``--points`` plants drawn uniformly inside
it x +-D, a sinusoid (frequency 0.5-20 Hz, random phase), random and the opposing
adversary (:func:`ballscrew_opt.studies.adapt.audit_plans`). Prints, per problem, the
plants run, how many asked more than the input limit, how many settled more than
AUDIT_LATE_SAMPLES samples after the planned end, and the extremes.

    .venv/bin/python benchmarks/check_audit.py                 # 20 boxes, 200 points
    .venv/bin/python benchmarks/check_audit.py --boxes 50 --points 200 --json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

PROBLEMS = ("problems/choi_son_experiment.toml", "problems/choi_son_dry_friction.toml")


def audit_problem(path: str, n_boxes: int, n_points: int, moves: int, seed: int,
                  setting_name: str = "problem") -> dict:
    from ballscrew_opt.api import adapt_setting
    from ballscrew_opt.problem_io import load_problem
    from ballscrew_opt.simulation.plant import monte_carlo_plants
    from ballscrew_opt.studies.adapt import adapt, audit_adapt

    problem = load_problem(path)
    setting = adapt_setting(problem, setting_name)
    plants = monte_carlo_plants(problem, n_boxes, seed=seed)
    start = time.perf_counter()
    result = adapt(problem, plants, moves, setting)
    t_adapt = time.perf_counter() - start
    out = {"problem": path, "boxes": 0, "plants": 0, "over_limit": 0, "late": 0,
           "unchecked_plans": 0, "max_abs_input": -np.inf, "latest_settling_s": -np.inf,
           "adapt_s": t_adapt}
    start = time.perf_counter()
    audits = audit_adapt(problem, result, n_points=n_points, seed=seed)
    for k in range(1, moves):  # move 1's boxes are the prior (not Monte Carlo boxes)
        audit, checked = audits[k], result.checked[k]
        out["boxes"] += checked.size
        out["unchecked_plans"] += int(np.sum(~checked))
        out["plants"] += audit.plants * int(np.sum(checked))
        out["over_limit"] += int(np.sum(audit.over_limit[checked]))
        out["late"] += int(np.sum(audit.late[checked]))
        if checked.any():
            out["max_abs_input"] = max(out["max_abs_input"],
                                       float(np.max(audit.max_abs_input[checked])))
            out["latest_settling_s"] = max(out["latest_settling_s"],
                                           float(np.max(audit.latest_settling_s[checked])))
    out["audit_s"] = time.perf_counter() - start
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--boxes", type=int, default=20, help="Monte Carlo plants (boxes per move)")
    ap.add_argument("--points", type=int, default=200, help="plants drawn in each box")
    ap.add_argument("--moves", type=int, default=2, help="adapt's moves (boxes of 2..K)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--setting", default="problem", choices=("problem", "tune"),
                    help="adapt's --setting")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("problems", nargs="*", default=list(PROBLEMS))
    args = ap.parse_args(argv)
    rows = [audit_problem(p, args.boxes, args.points, args.moves, args.seed, args.setting)
            for p in args.problems]
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        for r in rows:
            print(f"{r['problem']}: {r['boxes']} boxes ({r['unchecked_plans']} plans never "
                  f"passed the check), {r['plants']} audit plants on checked plans: "
                  f"{r['over_limit']} over the limit, {r['late']} late; max |u| "
                  f"{r['max_abs_input']:.6g}, latest settling {1e3 * r['latest_settling_s']:+.2f}"
                  f" ms after the plan (adapt {r['adapt_s']:.1f} s, audit {r['audit_s']:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
