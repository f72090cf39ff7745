"""Benchmark: `tune` on the paper's rig (issue 9, item 4: at most 20 s on 2 cores).

Runs the whole search of :func:`ballscrew_opt.studies.tune.tune` on the 24
vertex x disturbance plants of ``problems/choi_son_experiment.toml`` and prints
the wall time, the CPU time of this process, the settings simulated and the
setting found beside the documented one (eta = 0.1 V, phi = 2 rad/s, c = 30 1/s,
plan margin 0.2 V, worst 0.4326 s). Other processes on the machine inflate the
wall time; the CPU time says how much of it was this run. Run:

    .venv/bin/python benchmarks/bench_tune.py [--repeats N]

Results are recorded in docs/tuning.md.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from ballscrew_opt.problem_io import load_problem
from ballscrew_opt.studies.tune import tune

sys.path.insert(0, str(Path(__file__).resolve().parent))
from run_all import _cpu_model  # noqa: E402  (one place that reads the CPU model)

TARGET_S = 20.0


def run(repeats: int = 2) -> dict:
    """The figures for benchmarks/run_all.py: wall and CPU time of tune on the rig."""
    problem = load_problem()
    wall, cpu = [], []
    result = None
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = tune(problem)
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    s, best = result.setting, result.best
    return {
        "tune_rig": {
            "wall_min_s": min(wall), "cpu_min_s": min(cpu), "repeats": repeats,
            "target_s": TARGET_S, "settings_evaluated": result.settings_evaluated,
            "plants": result.n_plants, "c_per_s": s.c_per_s,
            "reaching_margin": s.reaching_margin,
            "boundary_layer_rad_s": s.boundary_layer_rad_s, "plan_margin": s.plan_margin,
            "worst_settling_s": best.worst_settling_s,
            "documented_setting_worst_settling_s": 0.4326,
        }
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    problem = load_problem()
    wall, cpu = [], []
    result = None
    for _ in range(args.repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = tune(problem)
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"machine: {_cpu_model()}, {os.cpu_count()} CPUs, Python "
          f"{platform.python_version()}, numpy {np.__version__}; load average at the end "
          f"{load[0]:.2f}")
    s, best = result.setting, result.best
    print(f"tune(problems/choi_son_experiment.toml): {result.settings_evaluated} settings x "
          f"{result.n_plants} plants, horizon {result.horizon_s:g} s")
    print(f"wall time: best {min(wall):.2f} s, median {np.median(wall):.2f} s of "
          f"{args.repeats} (target <= {TARGET_S:g} s); CPU time of this process: best "
          f"{min(cpu):.2f} s")
    print(f"found: c = {s.c_per_s:g} 1/s, eta = {s.reaching_margin:g} V, phi = "
          f"{s.boundary_layer_rad_s:g} rad/s, plan margin {s.plan_margin:g} V: worst settling "
          f"{best.worst_settling_s:.6g} s, max |u| {best.max_abs_input:.4g} V, never settled "
          f"{best.never_settled} (documented setting: 0.4326 s)")


if __name__ == "__main__":
    main()
