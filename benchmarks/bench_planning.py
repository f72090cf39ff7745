"""Timing of the planners on the paper's problem, today's code only (a script).

Run:  python benchmarks/bench_planning.py [--options]
Prints Markdown tables; docs/method.md quotes them. ``run()`` returns the same
figures as a dict (benchmarks/run_all.py collects it into results.json).

Every figure is the minimum of five repeats (the callables of one comparison run
interleaved, so that their ratios hold when other work shares the machine):

* the exact planner: scalar ``solve_exact`` on the paper's problem, under a
  3-point torque-speed curve and with dry friction, and the vectorised
  ``bang_bang_move_times`` over 10,000 problems; a sample of the batched times
  is checked against the scalar ``bang_bang_move`` (``vector_max_rel_diff_vs_scalar``);
* the CasADi warm solve (model cached, the default paper guess) at N = 200 and
  N = 1600, its t_f beside the exact one;
* the cvxpy bracket at N = 200;
* ``--options``: IPOPT option sets x N on the current model (the search that
  chose ``casadi_ocp.IPOPT_OPTIONS``).

Issue 13's baselines (the code of commit 6cb4841, once copied into
benchmarks/baseline_exact.py and baseline_casadi.py, deleted in issue 17) are no
longer timed here: their numbers are recorded once in benchmarks/run_all.py
(``RECORDED_BASELINES``, written into every results.json as
``recorded_baselines``), and ``run_all.py --live-previous [COMMIT]`` runs this
benchmark in a git worktree of an older commit beside today's.

ruckig (optional extra `bench`) is timed beside them, given the best constant
velocity and acceleration limits that keep the envelope over the whole move.
"""

from __future__ import annotations

import dataclasses
import math
import os
import platform
import sys
import time

import numpy as np

from ballscrew_opt import load_problem
from ballscrew_opt.envelope import Envelope, LinearAcceleration
from ballscrew_opt.planning import casadi_ocp, convex, exact

REPEATS = 5
EXACT_CALLS = 2000
VECTOR_PROBLEMS = 10_000
#: Problems of the vectorised set solved one by one with the scalar bang_bang_move,
#: and the relative tolerance their times must agree to.
SCALAR_CHECK_PROBLEMS = 200
SCALAR_CHECK_RTOL = 1e-9
#: IPOPT option sets of the search (overrides of casadi_ocp.IPOPT_OPTIONS; None
#: removes an option, i.e. IPOPT's default).
OPTION_SETS = {
    "defaults (monotone mu, MUMPS auto ordering)": {"mu_strategy": None, "mumps_pivot_order": None},
    "mu_strategy=adaptive": {"mumps_pivot_order": None},
    "mumps_pivot_order=0 (AMD)": {"mu_strategy": None},
    "adaptive + AMD (chosen)": {},
    "adaptive + METIS (5)": {"mumps_pivot_order": 5},
    "adaptive + AMD, bound_relax_factor=0": {"bound_relax_factor": 0.0},
}
OPTION_NS = (200, 400, 800, 1600)


def _min_interleaved(funcs: dict, repeats: int = REPEATS) -> dict:
    """Minimum wall time of each callable over ``repeats`` rounds, run in turn."""
    best = {name: math.inf for name in funcs}
    for _ in range(repeats):
        for name, func in funcs.items():
            start = time.perf_counter()
            func()
            best[name] = min(best[name], time.perf_counter() - start)
    return best


def _vector_problems(n: int):
    """A fixed set of forward problems (A, k, -B, m, r, v_max) around the paper's."""
    rng = np.random.default_rng(13)
    A = rng.uniform(500.0, 5000.0, n)
    B = rng.uniform(500.0, 5000.0, n)
    k = rng.uniform(0.0, 20.0, n)
    m = k * rng.uniform(0.0, 1.0, n)
    r = rng.uniform(1.0, 100.0, n)
    v_max = np.where(rng.random(n) < 0.3, rng.uniform(50.0, 300.0, n), np.inf)
    return r, A, k, -B, m, v_max


def scalar_check(args, t_vector, count: int = SCALAR_CHECK_PROBLEMS) -> float:
    """Largest relative difference of the batched times from the scalar solver.

    ``count`` problems spread over the vectorised set, each solved alone by
    :func:`exact.bang_bang_move` (the closed-form, one-problem path).
    """
    r, A, k, negB, m, v_max = args
    worst = 0.0
    for i in np.linspace(0, r.size - 1, count).astype(int):
        one = exact.bang_bang_move(float(r[i]), LinearAcceleration(float(A[i]), float(k[i])),
                                   LinearAcceleration(float(negB[i]), float(m[i])),
                                   float(v_max[i])).t_f_s
        worst = max(worst, abs(float(t_vector[i]) / one - 1.0))
    return worst


def bench_exact(problem) -> dict:
    # Issue 10: the same rig under a 3-point torque-speed curve that binds (knee at
    # 150 rad/s, 2 V at 400 rad/s: piecewise edges) and with dry friction.
    curved = dataclasses.replace(problem, input=dataclasses.replace(
        problem.input, torque_speed=((0.0, 5.0), (150.0, 5.0), (400.0, 2.0))))
    friction = dataclasses.replace(problem, plant=dataclasses.replace(
        problem.plant, disturbance_max=0.01, coulomb_min=0.01, coulomb_max=0.02))

    def loop(p):
        def run():
            for _ in range(EXACT_CALLS):
                exact.solve_exact(p)

        return run

    best = _min_interleaved({"current": loop(problem), "curve": loop(curved),
                             "friction": loop(friction)})
    scalar = {name: t / EXACT_CALLS for name, t in best.items()}
    args = _vector_problems(VECTOR_PROBLEMS)
    best_v = _min_interleaved({"current": lambda: exact.bang_bang_move_times(*args)})
    t_vector, _ = exact.bang_bang_move_times(*args)
    worst = scalar_check(args, t_vector)
    if not worst <= SCALAR_CHECK_RTOL:
        raise AssertionError(f"batched exact times differ from the scalar solver by {worst:.3g} "
                             f"relative (tolerance {SCALAR_CHECK_RTOL:g})")
    return {
        "scalar_s_per_call": scalar["current"],
        "vector_problems": VECTOR_PROBLEMS,
        "vector_s_per_problem": best_v["current"] / VECTOR_PROBLEMS,
        "vector_scalar_check_problems": SCALAR_CHECK_PROBLEMS,
        "vector_max_rel_diff_vs_scalar": worst,
        "vector_scalar_check_rtol": SCALAR_CHECK_RTOL,
        "t_f_s": exact.solve_exact(problem).t_f_s,
        "curve_s_per_call": scalar["curve"],
        "curve_t_f_s": exact.solve_exact(curved).t_f_s,
        "friction_s_per_call": scalar["friction"],
        "friction_t_f_s": exact.solve_exact(friction).t_f_s,
        "target_curve_s": 100e-6,
        "target_scalar_s": 15e-6,
        "target_vector_s_per_problem": 1e-6,
    }


def bench_casadi(problem) -> dict:
    t_exact = exact.solve_exact(problem).t_f_s
    out = {}
    for n in (200, 1600):
        # build and load once (the IPOPT plugin and the model are cached per process)
        res = casadi_ocp.solve_casadi(problem, intervals=n)
        best = _min_interleaved(
            {"current": lambda n=n: casadi_ocp.solve_casadi(problem, intervals=n)})
        out[f"N{n}"] = {
            "warm_s": best["current"],
            "t_f_s": res.t_f_s,
            "t_f_over_exact": res.t_f_s / t_exact,
            "iterations": res.details["iterations"],
            "status": res.status,
        }
    out["target_N1600_s"] = 0.5
    return out


def bench_options(problem) -> list[dict]:
    """Warm-solve time of each option set at each N (current model), with t_f."""
    rows = []
    for n in OPTION_NS:
        for label, options in OPTION_SETS.items():
            res = casadi_ocp.solve_casadi(problem, intervals=n, ipopt_options=options)
            best = _min_interleaved(
                {"x": lambda n=n, o=options: casadi_ocp.solve_casadi(problem, n, ipopt_options=o)}
            )
            rows.append(
                {
                    "options": label,
                    "intervals": n,
                    "warm_s": best["x"],
                    "t_f_s": res.t_f_s,
                    "iterations": res.details.get("iterations", -1),
                    "status": res.status,
                }
            )
    return rows


def bench_convex(problem) -> dict:
    convex.solve_convex(problem, intervals=200)  # first call canonicalises (DPP)
    best = _min_interleaved({"x": lambda: convex.solve_convex(problem, intervals=200)})
    res = convex.solve_convex(problem, intervals=200)
    return {"s": best["x"], "bracket_s": res.details["bracket_s"],
            "lp_solves": res.details["lp_solves"]}


def constant_limits(problem):
    """Best constant limits (v_max, a_up, a_down) whose move stays inside the envelope.

    A constant-limit planner must use accelerations the envelope admits at every
    speed up to its v_max: speeding up, the edge is weakest at v_max; braking, at
    v = 0 (friction helps braking). So a_up = a_high(v_max), a_down = -a_low(0),
    and v_max is scanned for the shortest asymmetric trapezoid.

    Returns
    -------
    t_f_s, v_max, a_up, a_down : float
    """
    env = Envelope.from_problem(problem)
    r = abs(problem.move.distance_rad)
    a_down = -float(env.acceleration_bounds(0.0)[0])
    best = (math.inf, None, None, a_down)
    for v in np.linspace(1.0, min(problem.limits.velocity_max_rad_s, 1e4), 4000):
        a_up = float(env.acceleration_bounds(v)[1])
        if a_up <= 0:
            continue
        ramps = v * v / 2 * (1 / a_up + 1 / a_down)
        if ramps <= r:
            t = r / v + v / 2 * (1 / a_up + 1 / a_down)
        else:  # the limit is not reached: triangle
            peak = math.sqrt(2 * r * a_up * a_down / (a_up + a_down))
            t = peak / a_up + peak / a_down
        if t < best[0]:
            best = (t, v, a_up, a_down)
    return best


def bench_ruckig(problem) -> dict:
    t_const, v_const, a_up, a_down = constant_limits(problem)
    out = {"constant_limit_t_f_s": t_const, "v_max": v_const, "a_up": a_up, "a_down": a_down}
    try:
        from ruckig import InputParameter, Result, Ruckig, Trajectory
    except ImportError:
        out["s_per_call"] = math.nan
        return out
    otg = Ruckig(1)
    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position = [problem.move.distance_rad]
    inp.target_velocity, inp.target_acceleration = [0.0], [0.0]
    inp.max_velocity, inp.max_jerk = [v_const], [1e12]  # jerk: effectively unlimited
    inp.max_acceleration, inp.min_acceleration = [a_up], [-a_down]
    traj = Trajectory(1)

    def calls():
        for _ in range(EXACT_CALLS):
            assert otg.calculate(inp, traj) == Result.Working

    out["s_per_call"] = _min_interleaved({"x": calls})["x"] / EXACT_CALLS
    out["t_f_s"] = traj.duration
    return out


def machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import casadi

    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "casadi": casadi.__version__,
            "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan}


def run(option_search: bool = False) -> dict:
    """Every figure of this benchmark (today's code) as a dict (seconds)."""
    problem = load_problem()
    out = {"machine": machine(), "exact": bench_exact(problem),
           "casadi": bench_casadi(problem), "convex_N200": bench_convex(problem),
           "ruckig": bench_ruckig(problem)}
    if option_search:
        out["ipopt_option_search"] = bench_options(problem)
    out["machine"]["load_average_1min_after"] = (
        os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    )
    return out


def _us(seconds: float) -> str:
    return f"{seconds * 1e6:.2f} µs" if seconds < 1e-3 else f"{seconds * 1e3:.1f} ms"


def main() -> None:
    figures = run(option_search="--options" in sys.argv)
    m = figures["machine"]
    print(f"machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}, numpy {m['numpy']}, "
          f"casadi {m['casadi']}; load {m['load_average_1min']:.2f} -> "
          f"{m['load_average_1min_after']:.2f}")
    ex, cas = figures["exact"], figures["casadi"]
    print("\n| figure (min of 5) | now | target |")
    print("|---|---|---|")
    print(f"| exact, scalar solve_exact | {_us(ex['scalar_s_per_call'])} | ≤ 15 µs |")
    print(f"| exact, 3-point torque-speed curve (issue 10) | {_us(ex['curve_s_per_call'])} "
          f"| ≤ 100 µs |")
    print(f"| exact, dry friction (issue 10) | {_us(ex['friction_s_per_call'])} | ≤ 15 µs |")
    print(f"| exact, vectorised, per problem of {ex['vector_problems']} | "
          f"{_us(ex['vector_s_per_problem'])} | ≤ 1 µs |")
    for n, target in ((200, "-"), (1600, "≤ 0.5 s")):
        c = cas[f"N{n}"]
        print(f"| CasADi warm, N = {n} ({c['iterations']} it.) | {_us(c['warm_s'])} | "
              f"{target} |")
    print("\nBaselines (6cb4841): recorded in benchmarks/run_all.py (RECORDED_BASELINES); "
          "run_all.py --live-previous [COMMIT] times an older commit beside this one.")
    print(f"\nexact t_f = {ex['t_f_s']:.9f} s (curve {ex['curve_t_f_s']:.9f} s, friction "
          f"{ex['friction_t_f_s']:.9f} s); vectorised times against the scalar solver on "
          f"{ex['vector_scalar_check_problems']} problems: at most "
          f"{ex['vector_max_rel_diff_vs_scalar']:.1e} relative")
    for n in (200, 1600):
        c = cas[f"N{n}"]
        print(f"CasADi N = {n}: t_f = {c['t_f_s']:.9f} s ({c['t_f_over_exact']:.6f} of exact)")
    cv = figures["convex_N200"]
    print(f"cvxpy bracket N = 200 ({cv['lp_solves']} LPs): {_us(cv['s'])}, "
          f"[{cv['bracket_s'][0]:.6f}, {cv['bracket_s'][1]:.6f}] s")
    rk = figures["ruckig"]
    if math.isnan(rk["s_per_call"]):
        print(f"ruckig not installed (pip install '.[bench]'); constant-limit trapezoid "
              f"t_f = {rk['constant_limit_t_f_s']:.6f} s")
    else:
        print(f"ruckig, constant limits v = {rk['v_max']:.1f}, a = +{rk['a_up']:.0f}/"
              f"-{rk['a_down']:.0f}: {_us(rk['s_per_call'])}, t_f = {rk['t_f_s']:.6f} s "
              f"(analytic {rk['constant_limit_t_f_s']:.6f} s)")
    if "ipopt_option_search" in figures:
        print("\n| IPOPT options | " + " | ".join(f"N = {n}" for n in OPTION_NS) + " |")
        print("|---|" + "---|" * len(OPTION_NS))
        rows = figures["ipopt_option_search"]
        for label in OPTION_SETS:
            cells = []
            for n in OPTION_NS:
                row = next(x for x in rows if x["options"] == label and x["intervals"] == n)
                cells.append(f"{_us(row['warm_s'])}, {row['iterations']} it., "
                             f"{row['t_f_s']:.9f}")
            print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
