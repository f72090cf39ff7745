"""The robust time-optimal move: exact phase plane vs CasADi vs cvxpy, and the references."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import vary
from scipy.integrate import solve_ivp

from ballscrew_opt.envelope import Envelope, LinearAcceleration
from ballscrew_opt.planning.bounds import lower_bound, nominal_optimal
from ballscrew_opt.planning.casadi_ocp import solve_casadi
from ballscrew_opt.planning.convex import solve_convex
from ballscrew_opt.planning.exact import (
    bang_bang_move,
    bang_bang_move_times,
    exact_plan,
    solve_exact,
)

#: Boundary conditions of every plan, relative to |r| (the issue's 1e-8).
BC_RTOL = 1e-8
#: Envelope violation allowed along a returned plan, input units: IPOPT's and
#: Clarabel's feasibility tolerances on the scaled problems are ~1e-8 of u_max.
ENVELOPE_TOL = 1e-6


def check_plan(result, envelope, points=20001):
    """Checks applied to every solution: boundary conditions and the envelope."""
    traj = result.trajectory
    r = result.distance_rad
    end = traj.sample(np.array([0.0, result.t_f_s]))
    assert abs(end.position_rad[0]) <= BC_RTOL * abs(r)
    assert abs(end.position_rad[1] - r) <= BC_RTOL * abs(r)
    v_scale = abs(r) / result.t_f_s
    assert abs(end.velocity_rad_s[0]) <= BC_RTOL * v_scale
    assert abs(end.velocity_rad_s[1]) <= BC_RTOL * v_scale
    t = np.linspace(0.0, result.t_f_s, points)
    s = traj.sample(t)
    assert np.max(envelope.violation(s.acceleration_rad_s2, s.velocity_rad_s)) <= ENVELOPE_TOL
    return s


def test_exact_on_the_papers_problem(paper_problem):
    res = solve_exact(paper_problem)
    assert res.success
    env = Envelope.from_problem(paper_problem)
    s = check_plan(res, env)
    # optimality evidence: the plan rides the envelope's edge all the way
    tau_h = env.tau_high(s.acceleration_rad_s2, s.velocity_rad_s)
    tau_l = env.tau_low(s.acceleration_rad_s2, s.velocity_rad_s)
    accel = s.t_s < res.details["switch_time_s"]
    np.testing.assert_allclose(tau_h[accel], env.u_high, rtol=1e-9)
    np.testing.assert_allclose(tau_l[~accel & (s.t_s < res.t_f_s)], env.u_low, rtol=1e-9)
    assert res.t_f_s == pytest.approx(0.41476, abs=1e-5)
    assert res.details["peak_velocity_rad_s"] < paper_problem.limits.velocity_max_rad_s


def test_exact_phases_against_numerical_integration():
    # An independent method: integrate a = A - k v and a = -(B + m v) with
    # solve_ivp from the exact switch and check that it lands at (r, 0) at t_f.
    acc, brk = LinearAcceleration(2000.0, 8.0), LinearAcceleration(-2500.0, 3.0)
    move = bang_bang_move(60.0, acc, brk)

    def rhs(t, y, edge):
        return [y[1], edge(y[1])]

    up = solve_ivp(rhs, (0, move.accelerate_end_s), [0.0, 0.0], args=(acc,), rtol=1e-12,
                   atol=1e-12)
    down = solve_ivp(rhs, (move.accelerate_end_s, move.t_f_s), up.y[:, -1], args=(brk,),
                     rtol=1e-12, atol=1e-12)
    assert up.y[1, -1] == pytest.approx(move.peak_velocity_rad_s, rel=1e-9)
    assert down.y[0, -1] == pytest.approx(60.0, rel=1e-9)
    assert abs(down.y[1, -1]) < 1e-7 * move.peak_velocity_rad_s


def test_exact_frictionless_is_the_double_integrator():
    # k = m = 0, equal A and B: t_f = 2 sqrt(r / A), v* = sqrt(r A)
    move = bang_bang_move(10.0, LinearAcceleration(40.0, 0.0), LinearAcceleration(-40.0, 0.0))
    assert move.t_f_s == pytest.approx(2 * math.sqrt(10.0 / 40.0), rel=1e-13)
    assert move.peak_velocity_rad_s == pytest.approx(math.sqrt(10.0 * 40.0), rel=1e-13)


def test_exact_cruise_matches_hand_computation():
    # frictionless with a velocity limit: trapezoid, t_f = r/v + v/A (A = B)
    move = bang_bang_move(10.0, LinearAcceleration(40.0, 0.0), LinearAcceleration(-40.0, 0.0),
                          velocity_max_rad_s=10.0)
    assert move.cruises
    assert move.t_f_s == pytest.approx(10.0 / 10.0 + 10.0 / 40.0, rel=1e-13)


def test_vectorised_exact_equals_scalar(paper_problem):
    rng = np.random.default_rng(3)
    A, k = rng.uniform(100, 5000, 200), rng.uniform(0, 20, 200)
    B, m = rng.uniform(100, 5000, 200), rng.uniform(0, 20, 200)
    r, vmax = rng.uniform(1, 100, 200), np.where(rng.random(200) < 0.5, np.inf,
                                                 rng.uniform(20, 300, 200))
    t_vec, v_vec = bang_bang_move_times(r, A, k, -B, m, vmax)
    for i in range(200):
        move = bang_bang_move(r[i], LinearAcceleration(A[i], k[i]),
                              LinearAcceleration(-B[i], m[i]), vmax[i])
        assert t_vec[i] == pytest.approx(move.t_f_s, rel=1e-12)
        assert v_vec[i] == pytest.approx(move.peak_velocity_rad_s, rel=1e-12)


def test_reverse_move_mirrors(paper_problem):
    p = vary(paper_problem, input={"u_min": -3.0})
    fwd = solve_exact(p)
    rev = solve_exact(vary(p, move={"distance_rad": -p.move.distance_rad}))
    mirrored = solve_exact(vary(p, input={"u_min": -5.0, "u_max": 3.0}))
    assert rev.t_f_s == pytest.approx(mirrored.t_f_s, rel=1e-14)
    assert rev.t_f_s != pytest.approx(fwd.t_f_s, rel=1e-3)
    check_plan(rev, Envelope.from_problem(vary(p, move={"distance_rad": -p.move.distance_rad})))
    assert rev.details["peak_velocity_rad_s"] < 0


@pytest.mark.slow
def test_casadi_and_cvxpy_on_the_papers_problem(paper_problem):
    exact = solve_exact(paper_problem)
    casadi = solve_casadi(paper_problem, intervals=200)
    assert casadi.success
    # the NLP is a restriction of the continuous problem: never below the exact optimum
    assert casadi.t_f_s >= exact.t_f_s * (1 - 1e-9)
    assert casadi.t_f_s <= exact.t_f_s * 1.005
    check_plan(casadi, Envelope.from_problem(paper_problem))
    convex = solve_convex(paper_problem, intervals=200)
    lo, hi = convex.details["bracket_s"]
    assert lo < exact.t_f_s <= hi
    assert (hi - lo) / hi <= 0.005
    # the restriction LP and the NLP are the same discretisation: same optimum
    assert hi == pytest.approx(casadi.t_f_s, rel=1e-6)
    check_plan(convex, Envelope.from_problem(paper_problem))


def test_an_lp_clarabel_cannot_answer_is_solved_by_highs(paper_problem, monkeypatch):
    # Clarabel stood in for by a solver that is not installed: every LP raises, HiGHS
    # answers, and the bracket is the same discretisation's (the LP optimum is unique
    # in T; the two solvers agree to their tolerances, 1e-6 relative is ample).
    from ballscrew_opt.planning import convex as convex_module

    reference = solve_convex(paper_problem, intervals=100)
    monkeypatch.setattr(convex_module, "_SOLVER", "NOT_INSTALLED")
    fallback = solve_convex(paper_problem, intervals=100)
    assert fallback.success, fallback.message
    assert fallback.details["fallback_solves"] == fallback.details["lp_solves"]
    assert "re-solved by HIGHS" in fallback.message
    assert reference.details["fallback_solves"] == 0
    np.testing.assert_allclose(fallback.details["bracket_s"], reference.details["bracket_s"],
                               rtol=1e-6)


@pytest.mark.slow
def test_casadi_converges_like_one_over_n(paper_problem):
    exact = solve_exact(paper_problem).t_f_s
    excess = [solve_casadi(paper_problem, intervals=n).t_f_s / exact - 1 for n in (50, 100, 200)]
    assert excess[0] > excess[1] > excess[2] > 0
    # halving h halves the excess (first order), within 10 %
    assert excess[0] / excess[1] == pytest.approx(2.0, rel=0.1)
    assert excess[1] / excess[2] == pytest.approx(2.0, rel=0.1)


def test_casadi_warm_start_from_exact_agrees(paper_problem):
    cold = solve_casadi(paper_problem, intervals=60, initial_guess="paper")
    warm = solve_casadi(paper_problem, intervals=60, initial_guess="exact")
    assert warm.t_f_s == pytest.approx(cold.t_f_s, rel=1e-8)


def test_casadi_jerk_limit(paper_problem):
    p = vary(paper_problem, limits={"jerk_max_rad_s3": 2e5})
    res = solve_casadi(p, intervals=80)
    assert res.success and res.details["jerk_limited"]
    assert res.t_f_s > solve_exact(p).t_f_s
    jerks = res.trajectory.jerk_segments_rad_s3
    assert np.max(np.abs(jerks)) <= 2e5 * (1 + 1e-6)
    # between nodes the envelope is only checked; the violation is reported, small
    assert 0 <= res.details["max_violation"] < 0.05 or res.details["max_violation"] < 0
    end = res.trajectory.sample(np.array([res.t_f_s]))
    assert end.position_rad[0] == pytest.approx(p.move.distance_rad, rel=BC_RTOL)


def test_references_bracket_the_robust_plan(paper_problem):
    robust = solve_exact(paper_problem).t_f_s
    bound = lower_bound(paper_problem)
    nominal = nominal_optimal(paper_problem)
    assert nominal.t_f_s < bound.t_f_s <= robust
    # the bound is the worst over the box: no vertex plant is slower
    p, u = paper_problem.plant, paper_problem.input
    for beta, alpha in p.vertices():
        own = exact_plan(Envelope.single_plant(beta, alpha, p.disturbance_max, u.u_min, u.u_max),
                         paper_problem.move.distance_rad,
                         paper_problem.limits.velocity_max_rad_s).t_f_s
        assert own <= bound.t_f_s * (1 + 1e-12)
    # on the paper's rig the robust plan is within 2 % of what any controller can do
    assert (robust - bound.t_f_s) / bound.t_f_s == pytest.approx(0.0183, abs=0.001)


def test_lower_bound_equals_robust_without_friction_spread(paper_problem):
    # alpha_min = alpha_max: one reference serves every beta, the bound is tight
    p = vary(paper_problem, plant={"alpha_min": 0.01, "alpha_max": 0.01})
    assert lower_bound(p).t_f_s == pytest.approx(solve_exact(p).t_f_s, rel=1e-12)


@pytest.mark.parametrize(
    "sections, fragment",
    [
        ({"limits": {"velocity_max_rad_s": 0.0}}, "velocity_max_rad_s"),
        ({"limits": {"velocity_max_rad_s": -5.0}}, "velocity_max_rad_s"),
        ({"input": {"u_max": 0.5, "feedback_margin": 0.48}}, "disturbance"),
        ({"input": {"u_min": -0.03}}, "disturbance"),
    ],
)
def test_infeasible_is_a_status_with_reason(paper_problem, sections, fragment):
    p = vary(paper_problem, **sections)
    solvers = [solve_exact, solve_casadi, solve_convex]
    if "feedback_margin" not in sections.get("input", {}):
        solvers.append(lower_bound)  # the bound uses the full range, no margin
    if "disturbance" not in fragment:
        solvers.append(nominal_optimal)  # the nominal plant has d = 0
    for solver in solvers:
        res = solver(p)
        assert res.status == "infeasible", solver
        assert fragment in res.message
        assert res.trajectory is None and math.isnan(res.t_f_s)


def test_casadi_solver_failure_is_reported(paper_problem):
    import ballscrew_opt.planning.casadi_ocp as ocp

    res = ocp.solve_casadi(paper_problem, intervals=40, ipopt_options={"max_iter": 2})
    assert res.status == "solver_failure"
    assert "Maximum_Iterations_Exceeded" in res.message
    assert "first_attempt" in res.details  # the retry from the exact solution failed too
    assert res.trajectory is None and math.isnan(res.t_f_s)


def test_casadi_when_braking_is_far_stronger_than_driving():
    # Found by the property test: a near-terminal-speed move (v* = 238 rad/s is the
    # drive's terminal speed) with braking ~650 x r/T0^2. With accelerations scaled
    # by r/T0^2 IPOPT reported Infeasible_Problem_Detected from both guesses; scaled
    # by the envelope's largest acceleration it solves, and agrees with cvxpy.
    from ballscrew_opt.spec import ControllerSettings, InputLimits, Move, PlantBox, Problem

    p = Problem(Move(177.0), PlantBox(1e-4, 1.84375e-4, 0.015625, 0.015625, 0.0),
                InputLimits(-9.5, 3.71875), ControllerSettings(7.0, 1e-3))
    exact = solve_exact(p)
    casadi = solve_casadi(p, intervals=100)
    assert casadi.success, casadi.message
    assert "first_attempt" not in casadi.details
    assert exact.t_f_s <= casadi.t_f_s <= exact.t_f_s * 1.04
    lo, hi = solve_convex(p, intervals=100).details["bracket_s"]
    assert casadi.t_f_s == pytest.approx(hi, rel=1e-5)
    check_plan(casadi, Envelope.from_problem(p))
