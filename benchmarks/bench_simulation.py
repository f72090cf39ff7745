"""Benchmark of issue 13's simulation, single-plant, report and start-up targets.

Every figure is timed beside its baseline in the same run (the machine is shared;
absolute times move by 2x from minute to minute, ratios much less):

* batch: 1,000 and 10,000 Monte Carlo plants x 1.2 s (Ts = 0.905 ms, 1326
  samples, RK4 x 2), metrics of every plant, against the simulator of 6cb4841
  (``benchmarks/baseline_simulation.py``, histories kept, metrics from them);
  the largest metric difference between the two is reported (0 expected: same
  floating-point operations);
* peak memory (max RSS of a fresh process) of the 10,000-plant run, both ways,
  and of a million plants x 0.3 s through ``bsopt simulate --n 1e6``;
* one plant (Table 1's nominal Coulomb plant, 1.2 s) and ``study.table1``;
* start-up: ``bsopt --help`` beside ``python -c "import typer, rich"``, and
  ``bsopt solve -m exact``, each the minimum of interleaved runs;
* ``bsopt report`` on the paper's problem, wall time.

The commands are also timed in a copy of commit 6cb4841 (``git archive``; skip
with ``--no-baseline-tree``), for the baselines of start-up and the report.
Run:  .venv/bin/python benchmarks/bench_simulation.py [--quick] [--no-baseline-tree]
      .venv/bin/python benchmarks/bench_simulation.py --table benchmarks/results.json
``run()`` returns the figures as a dict (benchmarks/run_all.py collects it).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import baseline_simulation as baseline  # noqa: E402

from ballscrew_opt.closed_form import closed_form_arrival  # noqa: E402
from ballscrew_opt.control import ImprovedGSMC  # noqa: E402
from ballscrew_opt.problem_io import load_problem  # noqa: E402
from ballscrew_opt.simulation.batch import SimulationOptions, SimulationRun, simulate  # noqa: E402
from ballscrew_opt.simulation.metrics import compute_metrics  # noqa: E402
from ballscrew_opt.simulation.plant import monte_carlo_plants, nominal_plants  # noqa: E402
from ballscrew_opt.studies import simulate as study  # noqa: E402

HORIZON_S = 1.2
TOLERANCE_COUNTS = 10.0
BASELINE_COMMIT = "6cb4841"
METRICS = ("arrival_time_s", "settling_time_s", "overshoot_rad", "final_error_rad",
           "max_abs_u_requested", "max_abs_u_applied", "saturated_fraction",
           "total_variation_u")
TARGETS = {
    "batch_1000_s": 0.15, "batch_10000_s": 1.0, "batch_10000_peak_MiB": 300.0,
    "table1_s": 0.5, "report_wall_s": 5.0, "help_over_import_typer_rich": 1.6,
    "solve_exact_wall_s": 0.3,
}


def _min_time(func, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - start)
    return best


def _setup(n: int):
    problem = load_problem()
    law = ImprovedGSMC.from_problem(problem, closed_form_arrival(problem).trajectory())
    plants = monte_carlo_plants(problem, n, seed=0)
    tol = study.default_tolerance_rad(problem, TOLERANCE_COUNTS)
    return problem, law, plants, tol


def _largest_difference(new, old) -> float:
    worst = 0.0
    for name in METRICS:
        a, b = getattr(new, name), getattr(old, name)
        both_nan = np.isnan(a) & np.isnan(b)
        if np.any(np.isnan(a) != np.isnan(b)):
            return float("inf")
        diff = np.where(both_nan, 0.0, np.abs(a - b) / np.maximum(np.abs(b), 1e-300))
        worst = max(worst, float(np.max(np.where(both_nan | (a == b), 0.0, diff))))
    return worst


def bench_batch(n: int, repeats: int, baseline_repeats: int) -> dict:
    """New simulate (metrics only) and the 6cb4841 simulator on n plants, side by side."""
    _, law, plants, tol = _setup(n)
    options = SimulationOptions(HORIZON_S)
    old_options = baseline.SimulationOptions(HORIZON_S)
    simulate(law, plants.subset(np.arange(10)), options, tol)  # warm-up
    new_s = old_s = float("inf")
    for i in range(max(repeats, baseline_repeats)):  # interleaved
        if i < repeats:
            new_s = min(new_s, _min_time(lambda: simulate(law, plants, options, tol), 1))
        if i < baseline_repeats:
            old_s = min(old_s, _min_time(lambda: compute_metrics(
                baseline.simulate_batch(law, plants, old_options), tol), 1))
    new_m = simulate(law, plants, options, tol).metrics
    old_m = compute_metrics(baseline.simulate_batch(law, plants, old_options), tol)
    return {"plants": n, "horizon_s": HORIZON_S, "samples": 1326, "substeps": 2,
            "new_min_s": new_s, "baseline_min_s": old_s, "speedup": old_s / new_s,
            "new_repeats": repeats, "baseline_repeats": baseline_repeats,
            "largest_relative_metric_difference": _largest_difference(new_m, old_m)}


def bench_threads(n: int, repeats: int) -> dict:
    """The batch with its chunks in 1 and in 2 threads (batch.THREADS), interleaved."""
    from ballscrew_opt.simulation import batch

    _, law, plants, tol = _setup(n)
    options = SimulationOptions(HORIZON_S)
    best = {1: float("inf"), 2: float("inf")}
    saved = batch.THREADS
    try:
        for _ in range(repeats):
            for threads in best:
                batch.THREADS = threads
                best[threads] = min(best[threads], _min_time(
                    lambda: simulate(law, plants, options, tol), 1))
    finally:
        batch.THREADS = saved
    return {"one_thread_min_s": best[1], "two_threads_min_s": best[2],
            "two_over_one": best[2] / best[1], "default_threads": saved}


_PEAK_CODE = """
import sys
sys.path.insert(0, {bench!r})
import bench_simulation as b
problem, law, plants, tol = b._setup({n})
if {old}:
    b.compute_metrics(b.baseline.simulate_batch(law, plants, b.baseline.SimulationOptions({h})),
                      tol)
else:
    b.simulate(law, plants, b.SimulationOptions({h}), tol)
print(b.peak_rss_of_this_process_mib())
"""


def peak_rss_of_this_process_mib() -> float:
    """VmHWM of /proc/self/status, MiB: this process's peak. (getrusage's ru_maxrss is
    inherited across fork and exec on Linux, so a child of a big parent reports the
    parent's peak.)"""
    with open("/proc/self/status", encoding="utf-8") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) / 1024
    return float("nan")


def peak_rss_mib(n: int, old: bool) -> float:
    """Peak RSS (MiB) of a fresh process that simulates n plants x 1.2 s (interpreter and
    numpy included, about 40 MiB)."""
    code = _PEAK_CODE.format(bench=str(ROOT / "benchmarks"), n=n, old=old, h=HORIZON_S)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def bench_million(horizon_s: float = 0.3) -> dict:
    """`bsopt simulate --plants monte-carlo --n 1e6`: wall time and max RSS (metrics only)."""
    code = (
        f"import sys, time\nsys.path.insert(0, {str(ROOT / 'benchmarks')!r})\n"
        "import bench_simulation as b\n"
        "sys.argv = ['bsopt', 'simulate', '--plants', 'monte-carlo', '--n', '1e6', "
        f"'--horizon', '{horizon_s}', '--json']\n"
        "import bsopt.app\n"
        "start = time.perf_counter()\n"
        "try:\n    bsopt.app.main()\nexcept SystemExit as e:\n    code = e.code\n"
        "print('WALL', time.perf_counter() - start, b.peak_rss_of_this_process_mib(), code, "
        "file=sys.stderr)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    line = [x for x in out.stderr.splitlines() if x.startswith("WALL")][-1].split()
    data = json.loads(out.stdout)
    return {"plants": 1_000_000, "horizon_s": horizon_s, "wall_s": float(line[1]),
            "peak_rss_MiB": float(line[2]), "exit_code": int(line[3]),
            "runs_listed": len(data["runs"]), "n_runs": data["summary"]["n_runs"]}


def _baseline_table1(problem) -> dict:
    """study.table1 with the 6cb4841 simulator under it."""
    def old_simulate(controller, plants, options, tolerance_rad=None, history=None,
                     progress=None, limit=True):
        result = baseline.simulate_batch(controller, plants, baseline.SimulationOptions(
            options.horizon_s, options.substeps, options.encoder_counts_per_rev,
            options.dac_bits))
        return SimulationRun(compute_metrics(result, tolerance_rad), result,
                             np.arange(plants.size), plants, controller, options,
                             result.t_s.size - 1, float(result.t_s[-1]))

    saved = study.simulate
    study.simulate = old_simulate
    try:
        return study.table1(problem)
    finally:
        study.simulate = saved


def bench_single(repeats: int) -> dict:
    """One plant (Table 1's: box centre, Coulomb D) x 1.2 s, and all of table1()."""
    problem = load_problem()
    law = ImprovedGSMC.from_problem(problem, closed_form_arrival(problem).trajectory())
    plant = nominal_plants(problem, disturbance="coulomb")
    tol = study.default_tolerance_rad(problem, 1.0)
    options = SimulationOptions(HORIZON_S)
    new_s = _min_time(lambda: simulate(law, plant, options, tol), repeats)
    old_s = _min_time(lambda: compute_metrics(baseline.simulate_batch(
        law, plant, baseline.SimulationOptions(HORIZON_S)), tol), repeats)
    t1_new = _min_time(lambda: study.table1(problem), repeats)
    t1_old = _min_time(lambda: _baseline_table1(problem), max(2, repeats // 2))
    same = json.dumps(study.table1(problem)["ours"]) == json.dumps(
        _baseline_table1(problem)["ours"])  # NaN == NaN in the text
    return {"one_plant_new_min_s": new_s, "one_plant_baseline_min_s": old_s,
            "one_plant_speedup": old_s / new_s, "table1_new_min_s": t1_new,
            "table1_baseline_min_s": t1_old, "table1_speedup": t1_old / t1_new,
            "table1_rows_identical": bool(same)}


# --- commands ---------------------------------------------------------------------------
def _bsopt(tree: Path | None) -> tuple[list[str], dict, Path]:
    """The command, environment and folder that run bsopt from the repo (None) or from
    an extracted old tree (run inside it, so that its own package is imported)."""
    env = dict(os.environ)
    if tree is None:
        return [str(Path(sys.executable).with_name("bsopt"))], env, ROOT
    env["PYTHONPATH"] = str(tree)
    code = "import sys; from bsopt.app import main; sys.exit(main())"
    return [sys.executable, "-c", code], env, tree


def _cmd_min(cmd, env, cwd, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        done = subprocess.run(cmd, env=env, cwd=cwd, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE)
        if done.returncode != 0:
            raise RuntimeError(f"{cmd} failed: {done.stderr.decode()[-300:]}")
        best = min(best, time.perf_counter() - start)
    return best


def bench_startup(repeats: int, tree: Path | None) -> dict:
    """Interleaved minimum of ``repeats`` runs of each command."""
    bsopt, env, cwd = _bsopt(None)
    cmds = {"import_typer_rich_s": ([sys.executable, "-c", "import typer, rich"], env, cwd),
            "help_s": (bsopt + ["--help"], env, cwd),
            "solve_exact_s": (bsopt + ["solve", "-m", "exact"], env, cwd)}
    if tree is not None:
        old, old_env, old_cwd = _bsopt(tree)
        cmds["baseline_help_s"] = (old + ["--help"], old_env, old_cwd)
        cmds["baseline_solve_exact_s"] = (old + ["solve", "-m", "exact"], old_env, old_cwd)
    best = {k: float("inf") for k in cmds}
    for _ in range(repeats):
        for key, (cmd, e, where) in cmds.items():
            best[key] = min(best[key], _cmd_min(cmd, e, where, 1))
    best["help_over_import_typer_rich"] = best["help_s"] / best["import_typer_rich_s"]
    if tree is not None:
        best["baseline_help_over_import_typer_rich"] = (
            best["baseline_help_s"] / best["import_typer_rich_s"])
    best["repeats"] = repeats
    return best


def bench_report(repeats: int, tree: Path | None) -> dict:
    """`bsopt report -o DIR` on the paper's problem, wall time (minimum of ``repeats``)."""
    out: dict = {}
    variants = [("new", None)] + ([("baseline", tree)] if tree is not None else [])
    for key, where in variants:
        cmd, env, cwd = _bsopt(where)
        best = float("inf")
        for _ in range(repeats if key == "new" else 1):
            with tempfile.TemporaryDirectory() as tmp:
                start = time.perf_counter()
                done = subprocess.run(cmd + ["report", "-o", str(Path(tmp) / "r")], env=env,
                                      cwd=cwd, capture_output=True, text=True)
                best = min(best, time.perf_counter() - start)
                out[f"{key}_exit_code"] = done.returncode
        out[f"{key}_wall_s"] = best
    if tree is not None:
        out["speedup"] = out["baseline_wall_s"] / out["new_wall_s"]
    return out


def baseline_tree(dest: Path) -> Path | None:
    """Extract commit BASELINE_COMMIT into ``dest`` (None when git or the commit is absent)."""
    if shutil.which("git") is None:
        return None
    archive = subprocess.run(["git", "archive", BASELINE_COMMIT], cwd=ROOT,
                             capture_output=True)
    if archive.returncode != 0:
        return None
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive.stdout, check=True)
    (dest / "bsopt").symlink_to(dest / "cli")  # the CLI folder installs as `bsopt`
    (dest / "ballscrew_opt" / "problems").symlink_to(dest / "problems")  # package data
    return dest


def run(quick: bool = False, with_baseline_tree: bool = True) -> dict:
    """Every figure of this benchmark with its baseline and target (seconds, MiB)."""
    reps = 2 if quick else 5
    out: dict = {"targets": TARGETS, "notes": []}
    out["batch_1000"] = bench_batch(1000, reps, 2 if quick else 3)
    out["batch_10000"] = bench_batch(10_000, reps, 1 if quick else 2)
    out["batch_10000_two_threads"] = bench_threads(10_000, reps)
    out["batch_10000_peak_rss_MiB"] = {"new": peak_rss_mib(10_000, False),
                                       "baseline": peak_rss_mib(10_000, True)}
    out["million_plants"] = bench_million()
    out["single_plant"] = bench_single(reps)
    with tempfile.TemporaryDirectory() as tmp:
        tree = baseline_tree(Path(tmp)) if with_baseline_tree else None
        if with_baseline_tree and tree is None:
            out["notes"].append(f"no baseline tree: git or commit {BASELINE_COMMIT} missing")
        out["startup"] = bench_startup(4 if quick else 10, tree)
        out["report"] = bench_report(1 if quick else 3, tree)
    return out


def table(f: dict) -> str:
    """The figures as the Markdown table docs/simulation.md quotes."""
    b1, b10, t2 = f["batch_1000"], f["batch_10000"], f["batch_10000_two_threads"]
    one, st, rep = f["single_plant"], f["startup"], f["report"]
    rss, mil = f["batch_10000_peak_rss_MiB"], f["million_plants"]
    rows = [
        ("batch, 1,000 plants x 1.2 s", f"{b1['baseline_min_s']:.3f} s",
         f"{b1['new_min_s']:.3f} s", f"{b1['speedup']:.2f} x", "<= 0.15 s"),
        ("batch, 10,000 plants x 1.2 s", f"{b10['baseline_min_s']:.2f} s",
         f"{b10['new_min_s']:.2f} s", f"{b10['speedup']:.2f} x", "<= 1.0 s"),
        ("same, chunks in 2 threads", "-", f"{t2['two_threads_min_s']:.2f} s",
         f"{t2['two_over_one']:.2f} of 1 thread", "-"),
        ("peak RSS, 10,000 plants (fresh process)", f"{rss['baseline']:.0f} MiB",
         f"{rss['new']:.0f} MiB", f"{rss['baseline'] / rss['new']:.1f} x", "< 300 MiB"),
        (f"`simulate --n 1e6 --horizon {mil['horizon_s']}` (wall, peak RSS)", "-",
         f"{mil['wall_s']:.0f} s, {mil['peak_rss_MiB']:.0f} MiB", "-", "bounded"),
        ("one plant x 1.2 s (Coulomb, Table 1's)",
         f"{one['one_plant_baseline_min_s'] * 1e3:.1f} ms",
         f"{one['one_plant_new_min_s'] * 1e3:.1f} ms", f"{one['one_plant_speedup']:.1f} x", "-"),
        ("`study.table1` (all 7 rows)", f"{one['table1_baseline_min_s']:.2f} s",
         f"{one['table1_new_min_s']:.3f} s", f"{one['table1_speedup']:.1f} x", "<= 0.5 s"),
        ("`bsopt --help` / `python -c 'import typer, rich'`",
         f"{st.get('baseline_help_over_import_typer_rich', float('nan')):.2f}",
         f"{st['help_over_import_typer_rich']:.2f} ({st['help_s'] * 1e3:.0f} / "
         f"{st['import_typer_rich_s'] * 1e3:.0f} ms)", "-", "<= 1.6"),
        ("`bsopt solve -m exact` (wall)", f"{st.get('baseline_solve_exact_s', float('nan')):.3f} s",
         f"{st['solve_exact_s']:.3f} s", "-", "<= 0.3 s"),
        ("`bsopt report` (wall)", f"{rep.get('baseline_wall_s', float('nan')):.1f} s",
         f"{rep['new_wall_s']:.1f} s", f"{rep.get('speedup', float('nan')):.2f} x", "<= 5 s"),
    ]
    lines = ["| figure (minimum of runs) | 6cb4841 | now | ratio | target |",
             "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    same = b1["largest_relative_metric_difference"], b10["largest_relative_metric_difference"]
    lines.append(f"\nLargest relative metric difference, now against 6cb4841: {same[0]:g} "
                 f"(1,000 plants), {same[1]:g} (10,000); Table 1 rows identical: "
                 f"{one['table1_rows_identical']}.")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--no-baseline-tree", action="store_true",
                        help=f"do not time the commands in a copy of {BASELINE_COMMIT}")
    parser.add_argument("--table", type=Path, default=None,
                        help="print the Markdown table of this results.json and stop")
    args = parser.parse_args()
    if args.table is not None:
        data = json.loads(args.table.read_text(encoding="utf-8"))
        print(table(data["benchmarks"]["bench_simulation"]["figures"]))
        return
    figures = run(args.quick, not args.no_baseline_tree)
    print(json.dumps(figures, indent=1))
    print(table(figures))


if __name__ == "__main__":
    main()
