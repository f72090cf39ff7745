"""Study of issue 14: learn the plant from each move, re-plan on the shrunken box.

    .venv/bin/python benchmarks/adaptive_study.py [--n 200] [--moves 6] [--json]

1. The setting: ``tune`` once on the prior box (the rig's problem file).
2. Vertices and the nominal plant, no disturbance, 3 moves: move 3's planned
   time against each plant's own robust optimum (target: within 3 %).
3. 200 Monte Carlo plants (beta, alpha uniform in the box) x 6 moves, once per
   disturbance class (none, constant, sinusoid, random, Coulomb; level uniform
   in [0, D], constant with a random sign, sinusoid 0.5-20 Hz), and the
   adversarial constant +-D at full level: the true plant inside every box, every
   move settled within 10 counts, every request inside the input limits, the
   mean planned time saved against the fixed robust plan, and the plan margins the
   certificate chose (``adapt``'s defaults: certified plans, f' averaged over each
   hold, switching-gain floor).

Standalone (a few minutes on 2 shared cores), not part of a quick benchmark run.
Results: docs/adaptive.md.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from ballscrew_opt import load_problem
from ballscrew_opt.simulation.plant import MONTE_CARLO_FREQUENCY_BAND_HZ, make_plants
from ballscrew_opt.studies.adapt import adapt

CLASSES = ("none", "constant", "sinusoid", "random", "coulomb", "constant +D", "constant -D")


def _plants(problem, kind: str, n: int, seed: int):
    p = problem.plant
    rng = np.random.default_rng(seed)
    beta = rng.uniform(p.beta_min, p.beta_max, n)
    alpha = rng.uniform(p.alpha_min, p.alpha_max, n)
    level = rng.uniform(0.0, p.disturbance_max, n) * rng.choice([-1.0, 1.0], n)
    if kind == "constant +D":
        kind, level = "constant", np.full(n, p.disturbance_max)
    elif kind == "constant -D":
        kind, level = "constant", np.full(n, -p.disturbance_max)
    freqs = rng.uniform(*MONTE_CARLO_FREQUENCY_BAND_HZ, n)
    phases = rng.uniform(0.0, 2.0 * math.pi, n)
    return make_plants(beta, alpha, [kind] * n, level, freqs, phases, seed=seed + 1,
                       labels=[f"{kind} {i}" for i in range(n)])


def _stats(result) -> dict:
    s = result.summary()
    planned = result.planned_t_f_s
    settle = result.settling_time_s
    return {
        "true_plant_inside_fraction": s["true_plant_inside_fraction"],
        "never_settled": s["never_settled"],
        "worst_settling_s": s["worst_settling_s"],
        "worst_late_s": float(np.nanmax(settle - planned)),
        "mean_late_s": float(np.nanmean(settle - planned)),
        "unchecked_moves": s["unchecked_moves"],
        "plan_margin_mean": np.mean(result.plan_margin, axis=1).tolist(),
        "plan_margin_max": np.max(result.plan_margin, axis=1).tolist(),
        "moves_outside_limits": int(np.sum(~result.within_limits)),
        "moves_outside_limits_after_move_1": int(np.sum(~result.within_limits[1:])),
        "max_abs_input": s["max_abs_input"],
        "max_abs_input_move_1": float(np.max(result.max_abs_input[0])),
        "inconsistent_logs": s["inconsistent_logs"],
        "mean_time_saved_percent": s["mean_time_saved_percent"],
        "mean_settled_saved_percent": (100.0 * (1.0 - np.nanmean(settle, axis=1)
                                                / np.nanmean(settle[0]))).tolist(),
        "mean_above_own_optimum_percent": s["mean_above_own_optimum_percent"],
        "max_above_own_optimum_percent": s["max_above_own_optimum_percent"],
    }


def run(n: int = 200, moves: int = 6, seed: int = 0) -> dict:
    """The study's numbers (see the module docstring)."""
    from ballscrew_opt.studies.tune import tune

    problem = load_problem()
    start = time.perf_counter()
    tuned = tune(problem)
    setting = tuned.best.setting
    out: dict = {"setting": {"c_per_s": setting.c_per_s, "eta": setting.reaching_margin,
                             "phi": setting.boundary_layer_rad_s,
                             "plan_margin": setting.plan_margin},
                 "tune_s": time.perf_counter() - start}
    pb = problem.plant
    corners = list(pb.vertices()) + [(pb.beta_nominal, pb.alpha_nominal)]
    names = ["beta_min, alpha_min", "beta_min, alpha_max", "beta_max, alpha_min",
             "beta_max, alpha_max", "nominal"]
    plants = make_plants([b for b, _ in corners], [a for _, a in corners], ["none"] * 5,
                         [0.0] * 5, labels=names)
    res = adapt(problem, plants, 3, setting, setting_source="tune")
    out["fixed_robust_t_f_s"] = res.fixed_robust_t_f_s
    out["corners"] = [{"plant": names[i], "own_optimum_s": float(res.own_optimum_s[i]),
                       "planned_t_f_s": res.planned_t_f_s[:, i].tolist(),
                       "move_3_above_own_percent": float(
                           100.0 * (res.planned_t_f_s[2, i] / res.own_optimum_s[i] - 1.0)),
                       "settling_time_s": res.settling_time_s[:, i].tolist(),
                       "plan_margin": res.plan_margin[:, i].tolist(),
                       "max_abs_input": res.max_abs_input[:, i].tolist()}
                      for i in range(5)]
    out["classes"] = {}
    for j, kind in enumerate(CLASSES):
        t0 = time.perf_counter()
        res = adapt(problem, _plants(problem, kind, n, seed + 10 * j), moves, setting,
                    setting_source="tune")
        out["classes"][kind] = {**_stats(res), "wall_s": time.perf_counter() - t0}
    out["wall_s"] = time.perf_counter() - start
    return out


def _print(out: dict) -> None:
    s = out["setting"]
    print(f"setting (tune on the prior box): c {s['c_per_s']:g}, eta {s['eta']:g}, "
          f"phi {s['phi']:g}, plan margin {s['plan_margin']:g}; fixed robust plan "
          f"{out['fixed_robust_t_f_s']:.6f} s")
    print("| plant | own optimum s | planned move 1 / 2 / 3 s | move 3 above own | "
          "settled move 3 s | max abs u move 3 | plan margin move 3 |")
    print("|---|---|---|---|---|---|---|")
    for c in out["corners"]:
        p = c["planned_t_f_s"]
        print(f"| {c['plant']} | {c['own_optimum_s']:.5f} | {p[0]:.5f} / {p[1]:.5f} / "
              f"{p[2]:.5f} | {c['move_3_above_own_percent']:+.2f} % | "
              f"{c['settling_time_s'][2]:.5f} | {c['max_abs_input'][2]:.3f} | "
              f"{c['plan_margin'][2]:.3f} |")
    print("| class | inside | never settled | worst settled s | late s, mean / worst | moves "
          "over limits (after move 1) | uncertified | max abs u | plan margin mean / max, last "
          "move | planned saved move 2 / last | settled saved last | above own, mean / max, "
          "last move |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for kind, c in out["classes"].items():
        saved = c["mean_time_saved_percent"]
        print(f"| {kind} | {100 * c['true_plant_inside_fraction']:.1f} % | "
              f"{c['never_settled']} | {c['worst_settling_s']:.4f} | {c['mean_late_s']:+.4f} / "
              f"{c['worst_late_s']:+.4f} | "
              f"{c['moves_outside_limits']} ({c['moves_outside_limits_after_move_1']}) | "
              f"{c['unchecked_moves']} | {c['max_abs_input']:.3f} | "
              f"{c['plan_margin_mean'][-1]:.3f} / {c['plan_margin_max'][-1]:.3f} | "
              f"{saved[1]:.1f} / {saved[-1]:.1f} % | "
              f"{c['mean_settled_saved_percent'][-1]:.1f} % | "
              f"{c['mean_above_own_optimum_percent'][-1]:.2f} / "
              f"{c['max_above_own_optimum_percent'][-1]:.2f} % |")
    print(f"wall time {out['wall_s']:.1f} s (tune {out['tune_s']:.1f} s)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--moves", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    out = run(args.n, args.moves, args.seed)
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        _print(out)


if __name__ == "__main__":
    main()
