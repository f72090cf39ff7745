"""The inverse of the exact solver: the smallest symmetric limit for a target time.

Issue 17's acceptance: ``bsopt size PROBLEM --target-time T`` answers a limit whose
exact plan takes T to 1e-9 relative, with dry friction, torque-speed curves and
constant loads. The round trip goes through the scalar planner of ``bsopt solve``
(:func:`solve_exact` on a problem written with the answered limits), not through
the batched solver the inverse bisects.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from ballscrew_opt.planning.exact import required_symmetric_limit, solve_exact
from ballscrew_opt.problem_io import load_problem, problem_from_dict
from ballscrew_opt.spec import PlantArrays
from bsopt.app import app

DRY = "problems/choi_son_dry_friction.toml"
#: The inverse's root is found to 1e-12 relative in log(U - U0); the time it implies
#: is re-solved by the scalar planner, whose own switch is found to ~1e-13.
TIME_RTOL = 1e-9


def _with_limit(problem, u):
    return dataclasses.replace(problem, input=dataclasses.replace(
        problem.input, u_min=-u, u_max=u))


@pytest.mark.parametrize("target", [0.3, 0.55])
def test_size_target_time_on_dry_friction_is_exact(target):
    # The bug the issue names: the old inverse ignored dry friction and answered
    # 8.88885 at 0.3 s (0.300136 s taken) and 3.291517 at 0.55 s (0.551957 s).
    run = CliRunner().invoke(app, ["size", DRY, "--target-time", str(target), "--json"])
    assert run.exit_code == 0, run.output
    u = json.loads(run.stdout)["required_u_max"]["time_optimal"]
    problem = load_problem(DRY)
    assert problem.plant.coulomb_max > 0
    plan = solve_exact(_with_limit(problem, u))
    assert plan.t_f_s == pytest.approx(target, rel=TIME_RTOL)
    # and it is the smallest: 1e-6 less limit is late
    assert solve_exact(_with_limit(problem, u * (1 - 1e-6))).t_f_s > target


def _random_cases(n, seed):
    rng = np.random.default_rng(seed)
    beta_min = rng.uniform(1e-4, 1e-3, n)
    alpha_max = rng.uniform(0.0, 5e-3, n)
    coulomb_max = rng.uniform(0.0, 0.3, n) * (rng.random(n) < 0.7)
    load = rng.uniform(0.0, 0.4, n) * (rng.random(n) < 0.7)
    load_sign = np.where(rng.random(n) < 0.5, -1.0, 1.0)
    return {
        "beta_min": beta_min,
        "beta_max": beta_min * rng.uniform(1.0, 1.5, n),
        "alpha_min": alpha_max * rng.uniform(0.0, 1.0, n),
        "alpha_max": alpha_max,
        "disturbance_max": rng.uniform(0.0, 0.2, n),
        "coulomb_min": coulomb_max * rng.uniform(0.0, 1.0, n),
        "coulomb_max": coulomb_max,
        # both ends of one sign (a load of known sign), the sign drawn per case
        "constant_load_min": np.minimum(load * load_sign, load * load_sign * 0.6),
        "constant_load_max": np.maximum(load * load_sign, load * load_sign * 0.6),
        "distance_rad": rng.uniform(5.0, 200.0, n) * np.where(rng.random(n) < 0.5, -1, 1),
        "target_s": rng.uniform(0.2, 1.5, n),
        "eta": rng.uniform(0.0, 0.3, n),
        "vmax": np.where(rng.random(n) < 0.5, np.inf, rng.uniform(300.0, 2000.0, n)),
        "curve": rng.random(n) < 0.5,
        "knee": rng.uniform(200.0, 800.0, n),
        "end_fraction": rng.uniform(0.3, 0.9, n),
    }


def _problem(case, i, u):
    curve = None
    doc = {
        "move": {"distance_rad": float(case["distance_rad"][i])},
        "plant": {k: float(case[k][i]) for k in (
            "beta_min", "beta_max", "alpha_min", "alpha_max", "disturbance_max",
            "coulomb_min", "coulomb_max", "constant_load_min", "constant_load_max")},
        "input": {"u_min": -float(u), "u_max": float(u), "feedback_margin": float(case["eta"][i])},
    }
    if math.isfinite(case["vmax"][i]):
        doc["limits"] = {"velocity_max_rad_s": float(case["vmax"][i])}
    if case["curve"][i]:
        curve = _curve(case, i)
        doc["input"]["torque_speed"] = [[float(a), float(b)] for a, b in zip(*curve, strict=True)]
    return problem_from_dict(doc, source=None)


CURVE_PEAK = 6.0


def _curve(case, i):
    knee = case["knee"][i]
    return (np.array([0.0, knee, 3.0 * knee]),
            CURVE_PEAK * np.array([1.0, 1.0, case["end_fraction"][i]]))


def test_required_limit_round_trips_through_the_scalar_planner_on_random_boxes():
    # Dry friction, constant loads of either sign, reverse moves, velocity limits
    # and held torque-speed curves (the problem's own curve: U raises only the
    # flat limit) in one batch, then each answer re-solved alone.
    n = 60
    case = _random_cases(n, seed=17)
    box = PlantArrays(**{k: case[k] for k in (
        "beta_min", "beta_max", "alpha_min", "alpha_max", "disturbance_max",
        "coulomb_min", "coulomb_max", "constant_load_min", "constant_load_max")})
    speeds = np.array([_curve(case, i)[0] for i in range(n)])
    torques = np.array([_curve(case, i)[1] if case["curve"][i] else np.full(3, 1e9)
                        for i in range(n)])
    req = required_symmetric_limit(box, case["distance_rad"], case["target_s"], case["eta"],
                                   case["vmax"], speeds, torques)
    u = req.u_limit
    finite = np.isfinite(u)
    assert finite.sum() >= n // 2  # the draw is mostly reachable, so the test bites
    checked = 0
    for i in np.flatnonzero(finite & req.by_breakaway):
        # The return move's breakaway sets U: the plan is faster than asked, and
        # the scalar planner refuses 1e-9 less (the envelope's symmetric rule).
        assert solve_exact(_problem(case, i, u[i])).t_f_s < case["target_s"][i]
        assert solve_exact(_problem(case, i, u[i] - 1e-9 * u[i])).status == "infeasible"
    assert 0 < req.by_breakaway.sum() < n // 4  # the draw has some, so that branch is tested
    for i in np.flatnonzero(finite & ~req.by_breakaway):
        plan = solve_exact(_problem(case, i, u[i]))
        assert plan.t_f_s == pytest.approx(case["target_s"][i], rel=TIME_RTOL), i
        late = solve_exact(_problem(case, i, u[i] - 1e-6 * (u[i] - case["eta"][i])))
        assert late.t_f_s > case["target_s"][i] or not math.isfinite(late.t_f_s), i
        checked += 1
    assert checked >= n // 2
    # Where no limit reaches the time, the velocity limit or the held curve forbids it.
    for i in np.flatnonzero(~finite):
        r, t = abs(case["distance_rad"][i]), case["target_s"][i]
        v_cap = min(case["vmax"][i], 3.0 * case["knee"][i] if case["curve"][i] else np.inf)
        if r / t < v_cap:  # the speed allows it: the held curve must be what binds
            assert case["curve"][i]
            at_curve = solve_exact(_problem(case, i, CURVE_PEAK))
            assert at_curve.t_f_s > t or not math.isfinite(at_curve.t_f_s)


def test_a_vertical_axis_needs_more_to_lift_than_to_lower():
    # Lifting against the constant load needs a larger limit than lowering with it.
    box = PlantArrays(beta_min=np.array([2e-4]), beta_max=np.array([2.4e-4]),
                      alpha_min=np.array([1e-4]), alpha_max=np.array([2e-4]),
                      disturbance_max=np.array([0.01]), coulomb_min=np.array([0.0]),
                      coulomb_max=np.array([0.0]), constant_load_min=np.array([0.1]),
                      constant_load_max=np.array([0.15]))
    up = required_symmetric_limit(box, 100.0, 0.4, 0.05).u_limit[0]
    down = required_symmetric_limit(box, -100.0, 0.4, 0.05).u_limit[0]
    assert up > down > 0.05


def test_a_held_curve_below_the_return_breakaway_has_no_limit():
    # The load pulls the move along (L in [-0.5, -0.4]); the return move must lift
    # 0.5 + D = 0.52, but the held curve gives at most 0.45 - eta at rest: the
    # planner refuses every U (cannot_move_reason), so the inverse answers none.
    box = PlantArrays(beta_min=np.array([1e-3]), beta_max=np.array([1e-3]),
                      alpha_min=np.array([1e-3]), alpha_max=np.array([1e-3]),
                      disturbance_max=np.array([0.02]), coulomb_min=np.array([0.0]),
                      coulomb_max=np.array([0.0]), constant_load_min=np.array([-0.5]),
                      constant_load_max=np.array([-0.4]))
    curve = [[0.0, 0.45], [100.0, 0.45], [200.0, 0.3]]
    req = required_symmetric_limit(box, 50.0, 1.0, 0.05, np.inf, np.array(curve)[:, 0],
                                   np.array(curve)[:, 1])
    assert req.u_limit[0] == np.inf and not req.by_breakaway[0]
    doc = {"move": {"distance_rad": 50.0},
           "plant": {"beta_min": 1e-3, "beta_max": 1e-3, "alpha_min": 1e-3, "alpha_max": 1e-3,
                     "disturbance_max": 0.02, "constant_load_min": -0.5,
                     "constant_load_max": -0.4},
           "input": {"u_min": -5.0, "u_max": 5.0, "feedback_margin": 0.05,
                     "torque_speed": curve}}
    assert solve_exact(problem_from_dict(doc)).status == "infeasible"
