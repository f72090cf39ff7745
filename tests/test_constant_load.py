"""A known-sign constant load (gravity) in every planner, against an independent quadrature.

The reference below knows nothing of ``ballscrew_opt.envelope``: it enumerates the
box's corners (beta, alpha, f_c, L, d = +-D) by brute force to get the largest
admissible acceleration and the smallest admissible deceleration at each speed of
a forward move, and integrates the bang-bang move in the phase plane with scipy's
adaptive quadrature (distance = int v / |a| dv, time = int 1 / |a| dv), the switch
speed by a root finder. A reverse move is the same physics with the axis turned
round (theta -> -theta), done here by negating the load and swapping the limits.

Tolerances: the quadrature is asked for 1e-12 relative and the root to 1e-14, so
1e-8 relative on the time leaves room; CasADi N = 200 is a discretisation of the
same problem, within +0.5 % above the exact time (the issue's target) and never
below it by more than IPOPT's tolerance; the LP bracket holds the exact time.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from ballscrew_opt.planning.bounds import lower_bound
from ballscrew_opt.planning.casadi_ocp import solve_casadi
from ballscrew_opt.planning.convex import solve_convex
from ballscrew_opt.planning.exact import solve_exact
from tests.conftest import vary

LOAD = (0.8, 1.2)  # V: a load a third or so of the paper's +-5 V limits


def _corners(plant, load_sign: float):
    """Every corner (beta, alpha, f_c, L) of the box, the load as a forward move sees it."""
    loads = [load_sign * plant.constant_load_min, load_sign * plant.constant_load_max]
    return list(itertools.product((plant.beta_min, plant.beta_max),
                                  (plant.alpha_min, plant.alpha_max),
                                  (plant.coulomb_min, plant.coulomb_max), loads))


def _reference_time(problem) -> float:
    """Robust minimum time by brute-force corners and adaptive quadrature, s."""
    p, u = problem.plant, problem.input
    eta, r = u.feedback_margin, problem.move.distance_rad
    forward = r > 0
    u_high, u_low = (u.u_max - eta, u.u_min + eta) if forward else (-(u.u_min + eta),
                                                                       -(u.u_max - eta))
    corners = _corners(p, 1.0 if forward else -1.0)
    d = p.disturbance_max

    def a_up(v):  # largest a with beta a + alpha v + f_c + L + D <= u_high at every corner
        return min((u_high - al * v - c - load - d) / be for be, al, c, load in corners)

    def a_down(v):  # most negative a with beta a + alpha v + f_c + L - D >= u_low everywhere
        return max((u_low - al * v - c - load + d) / be for be, al, c, load in corners)

    v_max = problem.limits.velocity_max_rad_s
    v_term = brentq(a_up, 0.0, 1e6) if a_up(1e6) < 0 else math.inf

    def reach(v):  # distance to reach v and to stop from v
        acc = quad(lambda w: w / a_up(w), 0.0, v, epsabs=0, epsrel=1e-12, limit=200)[0]
        brk = quad(lambda w: w / -a_down(w), 0.0, v, epsabs=0, epsrel=1e-12, limit=200)[0]
        return acc + brk

    def time_to(v):
        acc = quad(lambda w: 1.0 / a_up(w), 0.0, v, epsabs=0, epsrel=1e-12, limit=200)[0]
        brk = quad(lambda w: 1.0 / -a_down(w), 0.0, v, epsabs=0, epsrel=1e-12, limit=200)[0]
        return acc + brk

    dist = abs(r)
    if v_max < v_term:
        if reach(v_max) <= dist:  # cruise at the limit for the rest
            return time_to(v_max) + (dist - reach(v_max)) / v_max
        high = v_max
    else:  # the terminal speed is approached, never reached: bracket below it
        high = 0.5 * v_term
        while reach(high) < dist:
            high += 0.5 * (v_term - high)
    v_switch = brentq(lambda v: reach(v) - dist, 0.0, high, xtol=1e-14 * high, rtol=1e-14)
    return time_to(v_switch)


def _loaded(paper_problem, *, up: bool, friction: bool, vmax: bool, asymmetric: bool):
    plant = {"constant_load_min": LOAD[0], "constant_load_max": LOAD[1]}
    if not friction:
        plant.update(coulomb_min=0.0, coulomb_max=0.0)
    else:
        plant.update(coulomb_min=0.01, coulomb_max=0.02, disturbance_max=0.01)
    r = paper_problem.move.distance_rad
    return vary(
        paper_problem,
        move={"distance_rad": r if up else -r},
        plant=plant,
        input={"u_min": -3.5 if asymmetric else -5.0, "u_max": 5.0},
        limits={"velocity_max_rad_s": 200.0 if vmax else math.inf},
    )


CASES = list(itertools.product((True, False), repeat=4))


def _case_id(case):
    up, friction, vmax, asym = case
    return "-".join(["up" if up else "down", "friction" if friction else "no-friction",
                     "vmax" if vmax else "no-vmax", "asym" if asym else "sym"])


@pytest.mark.parametrize("case", CASES, ids=[_case_id(c) for c in CASES])
def test_exact_matches_the_quadrature(paper_problem, case):
    up, friction, vmax, asym = case
    problem = _loaded(paper_problem, up=up, friction=friction, vmax=vmax, asymmetric=asym)
    exact = solve_exact(problem)
    assert exact.success, exact.message
    assert exact.t_f_s == pytest.approx(_reference_time(problem), rel=1e-8)


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[_case_id(c) for c in CASES])
def test_casadi_convex_and_the_lower_bound_agree(paper_problem, case):
    up, friction, vmax, asym = case
    problem = _loaded(paper_problem, up=up, friction=friction, vmax=vmax, asymmetric=asym)
    t_exact = solve_exact(problem).t_f_s
    casadi = solve_casadi(problem, 200)
    assert casadi.success, casadi.message
    assert t_exact * (1 - 1e-6) <= casadi.t_f_s <= t_exact * 1.005
    convex = solve_convex(problem, 200)
    lo, hi = convex.details["bracket_s"]
    assert lo * (1 - 1e-9) <= t_exact <= hi * (1 + 1e-9)
    bound = lower_bound(problem)
    assert bound.success
    assert bound.t_f_s <= t_exact * (1 + 1e-12)
    # the bound is the worst plant's own time: check that plant by quadrature ...
    det = bound.details
    load = det.get("constant_load", LOAD[0])
    one = vary(problem, plant={"beta_min": det["beta"], "beta_max": det["beta"],
                               "alpha_min": det["alpha"], "alpha_max": det["alpha"],
                               "coulomb_min": det.get("coulomb", 0.0),
                               "coulomb_max": det.get("coulomb", 0.0),
                               "constant_load_min": load, "constant_load_max": load})
    assert bound.t_f_s == pytest.approx(_reference_time(one), rel=1e-8)
    # ... and no corner plant is slower than the bound (it is the largest)
    p = problem.plant
    for be, al, c, ld in itertools.product((p.beta_max,), (p.alpha_min, p.alpha_max),
                                           {p.coulomb_min, p.coulomb_max},
                                           (p.constant_load_min, p.constant_load_max)):
        corner = vary(problem, plant={"beta_min": be, "beta_max": be, "alpha_min": al,
                                      "alpha_max": al, "coulomb_min": c, "coulomb_max": c,
                                      "constant_load_min": ld, "constant_load_max": ld})
        assert _reference_time(corner) <= bound.t_f_s * (1 + 1e-8)


def test_up_is_slower_than_horizontal_and_down_differs(paper_problem):
    base = vary(paper_problem, plant={"coulomb_min": 0.0, "coulomb_max": 0.0})
    horizontal = solve_exact(base).t_f_s
    up = solve_exact(_loaded(paper_problem, up=True, friction=False, vmax=False,
                             asymmetric=False)).t_f_s
    down = solve_exact(_loaded(paper_problem, up=False, friction=False, vmax=False,
                               asymmetric=False)).t_f_s
    assert up > horizontal * 1.01
    assert abs(up - down) > 0.01 * horizontal


def test_a_load_the_axis_cannot_hold_is_named(paper_problem):
    from ballscrew_opt.envelope import Envelope

    problem = vary(paper_problem, plant={"constant_load_min": 4.9, "constant_load_max": 5.0,
                                         "coulomb_min": 0.0, "coulomb_max": 0.0})
    reason = Envelope.from_problem(problem).cannot_move_reason()
    assert reason is not None and "plant.constant_load_max" in reason
    exact = solve_exact(problem)
    assert not exact.success and "constant_load" in exact.message


def test_a_load_of_unknown_sign_is_refused(paper_problem):
    from ballscrew_opt.errors import SpecError

    with pytest.raises(SpecError, match="constant_load_min.*one sign"):
        vary(paper_problem, plant={"constant_load_min": -0.1, "constant_load_max": 0.1})



def _vertical(changes=None):
    """problems/vertical_z_axis.toml with {(section, key): value} changed (None: removed)."""
    import tomllib

    from ballscrew_opt.problem_io import problem_from_dict
    from tests.conftest import ROOT

    raw = tomllib.loads((ROOT / "problems" / "vertical_z_axis.toml").read_text("utf-8"))
    for (section, key), value in (changes or {}).items():
        if value is None:
            raw[section].pop(key, None)
        else:
            raw[section][key] = value
    return problem_from_dict(raw)


def test_vertical_axis_file_up_down_and_flat():
    up = solve_exact(_vertical()).t_f_s
    down = solve_exact(_vertical({("move", "distance_m"): -0.1})).t_f_s
    flat = solve_exact(_vertical({("axis", "incline_deg"): 0.0})).t_f_s
    assert up > flat  # lifting is slower than moving flat
    assert abs(up - down) > 1e-5 * up  # up and down are different problems
    # the derived load is gravity through the screw, by hand: 6-9 kg at 90 degrees
    p = _vertical().plant
    g, lead, eta = 9.80665, 0.010, 0.9
    assert p.constant_load_max == pytest.approx(9.0 * g * lead / (2 * math.pi * eta * 0.95),
                                                rel=1e-12)
    assert p.constant_load_min == pytest.approx(eta * 6.0 * g * lead / (2 * math.pi * 1.05),
                                                rel=1e-12)


@pytest.mark.parametrize("distance_m", [0.1, -0.1], ids=["up", "down"])
def test_feedforward_at_cruise_includes_gravity_by_hand(distance_m):
    from ballscrew_opt.plan_io import plan_table

    # one mass and one gain: the nominal load is m g l / (2 pi eta) lifting, eta m g l / 2 pi
    # lowering, exactly
    problem = _vertical({("axis", "load_mass_min_kg"): 8.0, ("axis", "load_mass_max_kg"): 8.0,
                         ("axis", "torque_gain_tolerance"): 0.0,
                         ("move", "distance_m"): distance_m})
    table = plan_table(problem, solve_exact(problem).trajectory)
    a, v = table["acceleration_rad_s2"], table["velocity_rad_s"]
    cruise = (np.abs(a) < 1e-9) & (np.abs(v) > 0)
    assert np.any(cruise)
    weight_torque = 8.0 * 9.80665 * 0.010 / (2 * math.pi)
    gravity = weight_torque / 0.9 if distance_m > 0 else 0.9 * weight_torque
    by_hand = problem.plant.alpha_nominal * v[cruise] + gravity  # [axis]: no dry friction
    # 1e-12 relative: sums of a few terms of 0.1 N m
    np.testing.assert_allclose(table["u_feedforward"][cruise], by_hand, rtol=1e-12)
    assert gravity > 0.1  # about 0.139 N m lifting, 0.112 N m lowering
