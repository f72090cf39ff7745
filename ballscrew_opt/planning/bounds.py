"""Two references beside the robust plan: the nominal optimum and a lower bound.

* **Nominal**: the nominal plant (beta_hat, alpha_hat, d = 0) moved in its own
  minimum time over the full input range, as a planner that trusts the
  catalogue would do. It is not robust: other plants in the box cannot follow
  it within the limits.
* **Lower bound**: for any plant (beta, alpha) in the box, the disturbance
  d(t) = -D sign(u(t)) always opposes the input, so the plant behaves as one
  with input limits [u_min + D, u_max - D]. No controller, however clever, moves
  that plant faster than its own time-optimal move under those limits, so the
  largest of these times over the box bounds every controller that must serve
  every plant. The time grows with beta (every acceleration shrinks), so
  beta = beta_max; in alpha it need not be monotone (friction slows the start
  but helps the stop), so alpha is searched on a grid and polished.

The robust plan must fit every plant with one reference, so it accelerates as
the worst plant (alpha_max) and brakes as the worst plant (alpha_min) at once;
the lower bound lets each plant be its own worst case. The gap between them is
the price of a single reference.

With dry friction f_c in [c_min, c_max] each plant also has its own f_c (a grid
over the interval; friction slows the start and helps the stop), and likewise
its own constant load L in [L_min, L_max] (a grid; a load that opposes the
move slows the start and helps the stop); with a
torque-speed curve each plant moves under the curve L(|v|) (no margin), with d
= -D sign(u) taking D off it, solved by the exact planner one plant at a time.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ballscrew_opt.axis import feedforward_load
from ballscrew_opt.envelope import Envelope, SpeedCurve, edge_coefficients
from ballscrew_opt.planning.exact import bang_bang_move_times, exact_plan
from ballscrew_opt.result import STATUS_INFEASIBLE, PlanResult
from ballscrew_opt.spec import PlantArrays, Problem

#: Grid over [alpha_min, alpha_max] for the lower bound before polishing.
_ALPHA_GRID = 257


#: Dry-friction levels tried per alpha for the lower bound (ends included); every
#: plant tried is in the box, so the largest time found is a valid bound.
_COULOMB_GRID = 9
#: Constant-load levels tried per alpha (ends included), as for the friction.
_LOAD_GRID = 9
#: The alpha grid with a torque-speed curve (each plant is a scalar exact solve).
_ALPHA_GRID_CURVE = 33


def _full_curve(problem: Problem) -> SpeedCurve | None:
    points = problem.input.torque_speed
    return None if points is None else SpeedCurve.from_points(points, 0.0)


def nominal_optimal(problem: Problem) -> PlanResult:
    """Time-optimal move of the nominal plant with d = 0 and the full input range.

    The nominal plant has the centre of the dry-friction interval, the nominal
    constant load of the move's direction (:func:`ballscrew_opt.axis.feedforward_load`)
    and the problem's torque-speed curve (without the feedback margin).
    """
    p, u = problem.plant, problem.input
    load = feedforward_load(problem, problem.move.direction)
    envelope = Envelope.single_plant(p.beta_nominal, p.alpha_nominal, 0.0, u.u_min, u.u_max,
                                     p.coulomb_nominal, _full_curve(problem), load)
    result = exact_plan(
        envelope, problem.move.distance_rad, problem.limits.velocity_max_rad_s, "nominal_optimal"
    )
    if result.success:
        result.details.update(beta=p.beta_nominal, alpha=p.alpha_nominal, disturbance=0.0)
    return result


def _plant_time(problem: Problem, alphas: np.ndarray, coulombs=0.0, loads=0.0) -> np.ndarray:
    """Own minimum move time of plants (beta_max, alpha, f_c, L) against d = -D sign(u), s."""
    p, u = problem.plant, problem.input
    curve = _full_curve(problem)
    forward = Envelope(p, u.u_min, u.u_max).for_direction(problem.move.direction)
    # the plants' own loads seen by the forward-written move (mirrored for a reverse one)
    loads = np.asarray(loads, dtype=float) * (1.0 if problem.move.direction > 0 else -1.0)
    alphas, coulombs, loads = np.broadcast_arrays(
        np.atleast_1d(np.asarray(alphas, dtype=float)), np.asarray(coulombs, dtype=float), loads)
    if curve is not None:  # one scalar exact solve per plant
        return np.array([
            exact_plan(Envelope.single_plant(p.beta_max, float(a), p.disturbance_max,
                                             forward.u_low, forward.u_high, float(f), curve,
                                             float(load)),
                       abs(problem.move.distance_rad), problem.limits.velocity_max_rad_s).t_f_s
            for a, f, load in zip(alphas.ravel(), coulombs.ravel(), loads.ravel(), strict=True)
        ]).reshape(alphas.shape)
    plants = PlantArrays.plants(p.beta_max, alphas, p.disturbance_max, coulombs, loads)
    acc_a0, acc_k, brk_a0, brk_k = edge_coefficients(plants, forward.u_low, forward.u_high)
    t_f, _ = bang_bang_move_times(
        abs(problem.move.distance_rad),
        acc_a0,
        acc_k,
        brk_a0,
        brk_k,
        problem.limits.velocity_max_rad_s,
    )
    return t_f


def lower_bound(problem: Problem) -> PlanResult:
    """The largest, over plants in the box, of that plant's own minimum time.

    Returns
    -------
    PlanResult
        ``t_f_s`` is the bound; ``details`` names the worst plant (``beta``,
        ``alpha``); ``trajectory`` is that plant's own optimal move.
    """
    start = time.perf_counter()
    p, u = problem.plant, problem.input
    curve = _full_curve(problem)
    # The least friction the box allows: the plant is no slower than the worst of these.
    full = Envelope(dataclasses.replace(p, coulomb_max=p.coulomb_min), u.u_min, u.u_max, curve)
    reason = full.cannot_move_reason(problem.limits.velocity_max_rad_s)
    if reason is not None:
        return PlanResult("lower_bound", STATUS_INFEASIBLE, reason, problem.move.distance_rad)
    n_alpha = _ALPHA_GRID if curve is None else _ALPHA_GRID_CURVE
    alphas = np.linspace(p.alpha_min, p.alpha_max, n_alpha)
    coulomb_worst, load_worst = p.coulomb_min, p.constant_load_min
    if p.coulomb_max or p.constant_load_halfwidth:
        # Friction and a load that opposes the move slow the start and help the
        # stop: search them too (every grid plant is in the box, so the largest
        # time is a bound), then polish alpha.
        frictions = np.linspace(p.coulomb_min, p.coulomb_max,
                                _COULOMB_GRID if p.coulomb_max > p.coulomb_min else 1)
        loads = np.linspace(p.constant_load_min, p.constant_load_max,
                            _LOAD_GRID if p.constant_load_halfwidth else 1)
        grid = _plant_time(problem, alphas[:, None, None], frictions[None, :, None],
                           loads[None, None, :])
        grid = np.where(np.isfinite(grid), grid, -np.inf)
        _, best_f, best_l = np.unravel_index(int(np.argmax(grid)), grid.shape)
        coulomb_worst, load_worst = float(frictions[best_f]), float(loads[best_l])
        times = grid[:, best_f, best_l]
    else:
        times = _plant_time(problem, alphas, coulomb_worst, load_worst)
    best = int(np.argmax(times))
    alpha_worst = float(alphas[best])
    if 0 < best < n_alpha - 1:  # interior maximum: polish between the neighbours
        from scipy.optimize import minimize_scalar

        found = minimize_scalar(
            lambda a: -float(_plant_time(problem, np.array([a]), coulomb_worst, load_worst)[0]),
            bounds=(alphas[best - 1], alphas[best + 1]),
            method="bounded",
            options={"xatol": 1e-12 * max(p.alpha_max, 1e-300)},
        )
        if -found.fun > times[best]:
            alpha_worst = float(found.x)
    worst = Envelope.single_plant(p.beta_max, alpha_worst, p.disturbance_max, u.u_min, u.u_max,
                                  coulomb_worst, curve, load_worst)
    result = exact_plan(
        worst, problem.move.distance_rad, problem.limits.velocity_max_rad_s, "lower_bound"
    )
    friction = f", f_c = {coulomb_worst:g}" if p.coulomb_max else ""
    if p.has_constant_load:
        friction += f", L = {load_worst:g}"
    return PlanResult(
        method="lower_bound",
        status=result.status,
        message=f"worst plant beta = {p.beta_max:g}, alpha = {alpha_worst:g}{friction}, "
        "d = -D sign(u)",
        distance_rad=result.distance_rad,
        t_f_s=result.t_f_s,
        trajectory=result.trajectory,
        solve_time_s=time.perf_counter() - start,
        details={
            **result.details,
            "beta": p.beta_max,
            "alpha": alpha_worst,
            "alpha_at_boundary": alpha_worst in (p.alpha_min, p.alpha_max),
            **({"coulomb": coulomb_worst} if p.coulomb_max else {}),
            **({"constant_load": load_worst} if p.has_constant_load else {}),
            "disturbance": "-D sign(u)",
        },
    )


def gain_percent(reference_s: float, candidate_s: float) -> float:
    """How much shorter ``candidate`` is than ``reference``, in % of the reference."""
    if not (math.isfinite(reference_s) and math.isfinite(candidate_s)):
        return math.nan
    return 100.0 * (reference_s - candidate_s) / reference_s
