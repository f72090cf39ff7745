"""Benchmark of issue 13's simulation, single-plant, report and start-up targets.

Today's simulator and commands are timed (the machine is shared; absolute times
move by 2x from minute to minute, so each figure is the minimum of several runs):

* batch: 1,000 and 10,000 Monte Carlo plants x 1.2 s (Ts = 0.905 ms, 1326
  samples, RK4 x 2), metrics of every plant; and the same 10,000 with their
  chunks in 1 and in 2 threads (``batch.THREADS``), interleaved. Cross-check
  (untimed): the streamed metrics of up to 1,000 plants spread over the batch
  against ``compute_metrics`` of their kept histories
  (``largest_relative_metric_difference_vs_history``, 0 expected: the same
  floating-point operations);
* peak memory (max RSS of a fresh process) of the 10,000-plant run, and of a
  million plants x 0.3 s through ``bsopt simulate --n 1e6``;
* one plant (Table 1's nominal Coulomb plant, 1.2 s) and ``study.table1``;
* start-up: ``bsopt --help`` beside ``python -c "import typer, rich"``, and
  ``bsopt solve -m exact``, each the minimum of interleaved runs;
* ``bsopt report`` on the paper's problem, wall time.

Issue 13's baselines (commit 6cb4841) are no longer timed in-process: the copy of
its simulator (benchmarks/baseline_simulation.py) was deleted in issue 17 and its
numbers are recorded once in benchmarks/run_all.py (``RECORDED_BASELINES``,
written into every results.json as ``recorded_baselines``; the table below
shows them); ``run_all.py --live-previous [COMMIT]`` runs this benchmark in a
git worktree of an older commit beside today's. Only the commands (start-up and
the report) are still timed at 6cb4841 in the same run, in a ``git archive`` of
that commit (its own package and CLI, no copied files; skip with
``--no-baseline-tree``): the ``baseline_*`` keys of ``startup`` and ``report``.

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

from ballscrew_opt.closed_form import closed_form_arrival
from ballscrew_opt.control import ImprovedGSMC
from ballscrew_opt.problem_io import load_problem
from ballscrew_opt.simulation.batch import SimulationOptions, simulate
from ballscrew_opt.simulation.metrics import compute_metrics
from ballscrew_opt.simulation.plant import monte_carlo_plants, nominal_plants
from ballscrew_opt.studies import simulate as study

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from run_all import RECORDED_BASELINES  # noqa: E402  (the recorded 6cb4841 numbers)

HORIZON_S = 1.2
TOLERANCE_COUNTS = 10.0
#: Plants of a batch whose histories are kept for the metric cross-check (spread over it).
HISTORY_CHECK_PLANTS = 1000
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


def _largest_difference(new, old, index=None) -> float:
    """Largest relative difference of the metrics ``new`` (at ``index``) from ``old``
    (inf when one is NaN and the other not)."""
    worst = 0.0
    for name in METRICS:
        a, b = getattr(new, name), getattr(old, name)
        if index is not None:
            a = a[index]
        both_nan = np.isnan(a) & np.isnan(b)
        if np.any(np.isnan(a) != np.isnan(b)):
            return float("inf")
        diff = np.where(both_nan, 0.0, np.abs(a - b) / np.maximum(np.abs(b), 1e-300))
        worst = max(worst, float(np.max(np.where(both_nan | (a == b), 0.0, diff))))
    return worst


def history_check(law, plants, options, tol) -> tuple[int, float]:
    """Streamed metrics against :func:`compute_metrics` of the kept histories.

    Up to :data:`HISTORY_CHECK_PLANTS` plants spread over the batch keep their
    histories; returns their count and the largest relative metric difference.
    """
    index = np.unique(np.linspace(0, plants.size - 1, min(plants.size, HISTORY_CHECK_PLANTS))
                      .astype(np.intp))
    run = simulate(law, plants, options, tol, history=index)
    return int(index.size), _largest_difference(run.metrics, compute_metrics(run.history, tol),
                                                run.history_index)


def bench_batch(n: int, repeats: int) -> dict:
    """simulate (metrics only) on n plants, and the metric cross-check against histories."""
    _, law, plants, tol = _setup(n)
    options = SimulationOptions(HORIZON_S)
    simulate(law, plants.subset(np.arange(10)), options, tol)  # warm-up
    new_s = _min_time(lambda: simulate(law, plants, options, tol), repeats)
    checked, worst = history_check(law, plants, options, tol)
    return {"plants": n, "horizon_s": HORIZON_S, "samples": 1326, "substeps": 2,
            "new_min_s": new_s, "new_repeats": repeats, "history_check_plants": checked,
            "largest_relative_metric_difference_vs_history": worst}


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


def peak_rss_mib(n: int) -> float:
    """Peak RSS (MiB) of a fresh process that simulates n plants x 1.2 s (interpreter and
    numpy included, about 40 MiB)."""
    code = _PEAK_CODE.format(bench=str(ROOT / "benchmarks"), n=n, h=HORIZON_S)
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
        "start, code = time.perf_counter(), 0\n"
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


def bench_single(repeats: int) -> dict:
    """One plant (Table 1's: box centre, Coulomb D) x 1.2 s, and all of table1()."""
    problem = load_problem()
    law = ImprovedGSMC.from_problem(problem, closed_form_arrival(problem).trajectory())
    plant = nominal_plants(problem, disturbance="coulomb")
    tol = study.default_tolerance_rad(problem, 1.0)
    options = SimulationOptions(HORIZON_S)
    new_s = _min_time(lambda: simulate(law, plant, options, tol), repeats)
    t1_new = _min_time(lambda: study.table1(problem), repeats)
    return {"one_plant_new_min_s": new_s, "table1_new_min_s": t1_new}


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
    """Every figure of this benchmark and its target (seconds, MiB); the ``baseline_*``
    keys of ``startup`` and ``report`` are the commands of 6cb4841 (``git archive``)."""
    reps = 2 if quick else 5
    out: dict = {"targets": TARGETS, "notes": []}
    out["batch_1000"] = bench_batch(1000, reps)
    out["batch_10000"] = bench_batch(10_000, reps)
    out["batch_10000_two_threads"] = bench_threads(10_000, reps)
    out["batch_10000_peak_rss_MiB"] = {"new": peak_rss_mib(10_000)}
    out["million_plants"] = bench_million()
    out["single_plant"] = bench_single(reps)
    with tempfile.TemporaryDirectory() as tmp:
        tree = baseline_tree(Path(tmp)) if with_baseline_tree else None
        if with_baseline_tree and tree is None:
            out["notes"].append(f"no baseline tree: git or commit {BASELINE_COMMIT} missing")
        out["startup"] = bench_startup(4 if quick else 10, tree)
        out["report"] = bench_report(1 if quick else 3, tree)
    return out


def _num(value, fmt: str, scale: float = 1.0, suffix: str = "") -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "-"
    return f"{value * scale:{fmt}}{suffix}"


def table(f: dict, recorded: dict | None = None) -> str:
    """The figures as the Markdown table docs/simulation.md quotes.

    The 6cb4841 column: the commands of the baseline tree when this run timed them
    (``baseline_*`` keys), else the numbers recorded in run_all.py (``recorded``:
    ``RECORDED_BASELINES["6cb4841"]["figures"]`` unless given), marked "(rec.)";
    a results.json of before issue 17 has its in-run baselines, which are shown.
    """
    rec = recorded if recorded is not None else RECORDED_BASELINES["6cb4841"]["figures"]
    b1, b10, t2 = f["batch_1000"], f["batch_10000"], f["batch_10000_two_threads"]
    one, st, rep = f["single_plant"], f["startup"], f["report"]
    rss, mil = f["batch_10000_peak_rss_MiB"], f["million_plants"]

    def old(live, key, fmt, scale=1.0, suffix=""):
        """(text, value) of the 6cb4841 figure: live when present, else recorded."""
        if live is not None:
            return _num(live, fmt, scale, suffix), live
        value = rec.get(key)
        return (_num(value, fmt, scale, suffix) + " (rec.)" if value is not None else "-"), None

    def ratio(live, new):
        return "-" if live is None or not new else f"{live / new:.2f} x"

    o1 = old(b1.get("baseline_min_s"), "closed_loop_1000_s", ".3f", suffix=" s")
    o10 = old(b10.get("baseline_min_s"), "closed_loop_10000_s", ".2f", suffix=" s")
    orss = old(rss.get("baseline"), "closed_loop_10000_peak_rss_MiB", ".0f", suffix=" MiB")
    oone = old(one.get("one_plant_baseline_min_s"), "one_plant_s", ".1f", 1e3, " ms")
    ot1 = old(one.get("table1_baseline_min_s"), "table1_s", ".2f", suffix=" s")
    ohelp = old(st.get("baseline_help_over_import_typer_rich"), "help_over_import_typer_rich",
                ".2f")
    osolve = old(st.get("baseline_solve_exact_s"), "solve_exact_cli_s", ".3f", suffix=" s")
    orep = old(rep.get("baseline_wall_s"), "report_wall_s", ".1f", suffix=" s")
    rows = [
        ("batch, 1,000 plants x 1.2 s", o1[0], f"{b1['new_min_s']:.3f} s",
         ratio(o1[1], b1["new_min_s"]), "<= 0.15 s"),
        ("batch, 10,000 plants x 1.2 s", o10[0], f"{b10['new_min_s']:.2f} s",
         ratio(o10[1], b10["new_min_s"]), "<= 1.0 s"),
        ("same, chunks in 2 threads", "-", f"{t2['two_threads_min_s']:.2f} s",
         f"{t2['two_over_one']:.2f} of 1 thread", "-"),
        ("peak RSS, 10,000 plants (fresh process)", orss[0], f"{rss['new']:.0f} MiB",
         ratio(orss[1], rss["new"]), "< 300 MiB"),
        (f"`simulate --n 1e6 --horizon {mil['horizon_s']}` (wall, peak RSS)", "-",
         f"{mil['wall_s']:.0f} s, {mil['peak_rss_MiB']:.0f} MiB", "-", "bounded"),
        ("one plant x 1.2 s (Coulomb, Table 1's)", oone[0],
         f"{one['one_plant_new_min_s'] * 1e3:.1f} ms", ratio(oone[1], one["one_plant_new_min_s"]),
         "-"),
        ("`study.table1` (all 7 rows)", ot1[0], f"{one['table1_new_min_s']:.3f} s",
         ratio(ot1[1], one["table1_new_min_s"]), "<= 0.5 s"),
        ("`bsopt --help` / `python -c 'import typer, rich'`", ohelp[0],
         f"{st['help_over_import_typer_rich']:.2f} ({st['help_s'] * 1e3:.0f} / "
         f"{st['import_typer_rich_s'] * 1e3:.0f} ms)", "-", "<= 1.6"),
        ("`bsopt solve -m exact` (wall)", osolve[0], f"{st['solve_exact_s']:.3f} s",
         ratio(osolve[1], st["solve_exact_s"]), "<= 0.3 s"),
        ("`bsopt report` (wall)", orep[0], f"{rep['new_wall_s']:.1f} s",
         ratio(orep[1], rep["new_wall_s"]), "<= 5 s"),
    ]
    lines = ["| figure (minimum of runs) | 6cb4841 | now | 6cb4841 / now | target |",
             "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    lines.append("\n(rec.): recorded once in benchmarks/run_all.py (RECORDED_BASELINES, "
                 "another run and possibly another machine: no ratio); the others measured "
                 "in this run.")
    if "largest_relative_metric_difference_vs_history" in b1:
        lines.append(
            "Largest relative metric difference, streamed against computed from kept histories: "
            f"{b1['largest_relative_metric_difference_vs_history']:g} "
            f"({b1['history_check_plants']:,} of 1,000 plants), "
            f"{b10['largest_relative_metric_difference_vs_history']:g} "
            f"({b10['history_check_plants']:,} of 10,000).")
    elif "largest_relative_metric_difference" in b1:  # a results.json of before issue 17
        lines.append(f"Largest relative metric difference, now against 6cb4841: "
                     f"{b1['largest_relative_metric_difference']:g} (1,000 plants), "
                     f"{b10['largest_relative_metric_difference']:g} (10,000); Table 1 rows "
                     f"identical: {one.get('table1_rows_identical')}.")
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
        recorded = ((data.get("recorded_baselines") or {}).get("6cb4841") or {}).get("figures")
        print(table(data["benchmarks"]["bench_simulation"]["figures"], recorded))
        return
    figures = run(args.quick, not args.no_baseline_tree)
    print(json.dumps(figures, indent=1))
    print(table(figures))


if __name__ == "__main__":
    main()
