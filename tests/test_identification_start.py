"""Identification from any start (issue 18 item 5), on held-out logs.

A real move starts at rest wherever the last one stopped: inside an encoder count,
at an unknown sub-count offset s in [0, 1) count. The counts logged relative to the
start are floor(s + theta(t)/q) - floor(s), so theta(t) - theta(0) is known only to
[q (n - 1), q (n + 1)). The from-rest inequalities assumed s = 0 (a start on a count
edge) and excluded the true plant on such logs (issue 18: 23 of 360 logs); they now take
s as unknown (``start_offset_counts``, default (0, 1)).

The logs here do not come from the package's simulator: their positions come from an
independent integrator written below (exact exponentials for a piecewise-constant input
and disturbance, scipy's solve_ivp at rtol 1e-12 for a sinusoid), floored by an encoder
whose count grid is offset from the start. The inputs are the package's closed loop (the
time-optimal plan and the problem's own controller, for realistic inputs) or an open-loop
bang-bang with a stop; only their values are used.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ballscrew_opt import load_problem
from ballscrew_opt.control.sliding import ImprovedGSMC
from ballscrew_opt.errors import SpecError
from ballscrew_opt.identification.bounds import (
    START_ON_EDGE,
    Polygon,
    identify,
    move_constraints,
    refine_friction,
)
from ballscrew_opt.identification.log import identification_bound, log_from_history
from ballscrew_opt.simulation.batch import SimulationOptions, simulate_batch
from ballscrew_opt.simulation.plant import make_plants
from ballscrew_opt.studies.simulate import plan_trajectory
from tests.conftest import ROOT

RIG = "choi_son_experiment.toml"
TABLE = "table_20kg_physical.toml"
#: The plants issue 18 measured the failure on (interior to their boxes).
ISSUE_PLANTS = {RIG: (0.0012, 0.018), TABLE: (1.9604e-4, 1.8135e-4)}
STARTS = (0.1, 0.5, 0.93)  # sub-count offsets of the start, fractions of a count
KINDS = ("plus", "minus", "sinusoid", "random")
SINUSOID_HZ, SINUSOID_PHASE = 5.0, 0.7


# --- the independent integrator -------------------------------------------------------


def exact_step(x, w, beta, alpha, force, h):
    """beta w' + alpha w = force (constant over h), theta' = w: the exact solution."""
    tau = beta / alpha
    w_inf = force / alpha
    e = -np.expm1(-h / tau)  # 1 - exp(-h/tau), accurate for small h/tau
    return x + w_inf * h + (w - w_inf) * tau * e, w_inf + (w - w_inf) * (1.0 - e)


def integrate(beta, alpha, u, h, kind, level, seed=0, x0=0.0, w0=0.0):
    """theta and theta' at every sample instant, shape (N+1, n), for input u (N, n) held
    per sample and d: +level, -level, level sin(2 pi 5 t + 0.7) or uniform in
    [-level, level] held per sample."""
    beta, alpha = np.asarray(beta, float), np.asarray(alpha, float)
    n_s, n = u.shape
    xs, ws = np.empty((n_s + 1, n)), np.empty((n_s + 1, n))
    x, w = np.broadcast_to(np.asarray(x0, float), (n,)).copy(), \
        np.broadcast_to(np.asarray(w0, float), (n,)).copy()
    xs[0], ws[0] = x, w
    if kind == "sinusoid":
        def rhs(t, y, uk):
            d = level * np.sin(2.0 * np.pi * SINUSOID_HZ * t + SINUSOID_PHASE)
            return np.concatenate([y[n:], (uk + d - alpha * y[n:]) / beta])

        y = np.concatenate([x, w])
        for k in range(n_s):
            sol = solve_ivp(rhs, (k * h, (k + 1) * h), y, method="DOP853", rtol=1e-12,
                            atol=1e-14, args=(u[k],))
            y = sol.y[:, -1]
            xs[k + 1], ws[k + 1] = y[:n], y[n:]
        return xs, ws
    rng = np.random.default_rng(seed)
    for k in range(n_s):
        d = {"plus": level, "minus": -level, "none": 0.0}.get(kind)
        if kind == "random":
            d = rng.uniform(-level, level, size=n)
        x, w = exact_step(x, w, beta, alpha, u[k] + d, h)
        xs[k + 1], ws[k + 1] = x, w
    return xs, ws


def encoder_counts(theta, q, offset):
    """The counting encoder read relative to the start: floor(s + theta/q) - floor(s)."""
    c = np.floor(offset + theta / q)
    return c - c[:1]


# --- the held-out set -------------------------------------------------------------------


def _plants(problem, name):
    p = problem.plant
    return [(p.beta_min, p.alpha_min), (p.beta_min, p.alpha_max), (p.beta_max, p.alpha_min),
            (p.beta_max, p.alpha_max),
            (0.5 * (p.beta_min + p.beta_max), 0.5 * (p.alpha_min + p.alpha_max)),
            ISSUE_PLANTS[name]]


def _closed_loop_input(problem, plants, kind, horizon_s):
    """The applied input of the package's closed loop (time-optimal plan, the problem's
    controller) on the plants with d of the same kind: a realistic input, nothing more."""
    plan = plan_trajectory(problem, "time-optimal")
    law = ImprovedGSMC.from_problem(problem, plan)
    level = problem.plant.disturbance_max * (-1.0 if kind == "minus" else 1.0)
    sim_kind = {"plus": "constant", "minus": "constant"}.get(kind, kind)
    ps = make_plants([b for b, _ in plants], [a for _, a in plants], [sim_kind] * len(plants),
                     [level] * len(plants), seed=3)
    res = simulate_batch(law, ps, SimulationOptions(horizon_s), limit=False)
    return res.u_applied, law.sample_time_s


def _bang_bang(problem, n_plants, horizon_s):
    """Open loop: 0.9 u_max until about half the move (nominal rigid plant), as long
    braking, then 0."""
    p = problem.plant
    h = problem.controller.sample_time_s
    big = 0.9 * min(problem.input.u_max, -problem.input.u_min)
    t1 = math.sqrt(problem.move.distance_rad * 0.5 * (p.beta_min + p.beta_max) / big)
    t = np.arange(int(round(horizon_s / h))) * h
    u = np.where(t < t1, big, np.where(t < 2.0 * t1, -big, 0.0))
    return np.repeat(u[:, None], n_plants, axis=1), h


def _cut(problem, counts, u, h, **kw):
    p = problem.plant
    prior = Polygon.from_box(p.beta_min, p.beta_max, p.alpha_min, p.alpha_max)
    cons = move_constraints(counts, u, h, problem.rig.encoder_counts_per_rev,
                            identification_bound(problem), p,
                            constant_load=(p.constant_load_min, p.constant_load_max), **kw)
    return cons, identify(cons, [prior] * counts.shape[1])


@pytest.fixture(scope="module")
def held_out():
    """Every log: (problem, source, kind, start, beta, alpha, counts, u, h); 2 problems x
    2 input sources x 4 disturbances x 6 plants x (3 starts inside a count + 1 on an edge)
    = 384 logs, 6 plants per array."""
    logs = []
    for name in (RIG, TABLE):
        problem = load_problem(ROOT / "problems" / name)
        q = 2.0 * math.pi / problem.rig.encoder_counts_per_rev
        plants = _plants(problem, name)
        beta = np.array([b for b, _ in plants])
        alpha = np.array([a for _, a in plants])
        for source in ("closed loop", "bang-bang"):
            for kind in KINDS:
                if source == "closed loop":
                    u, h = _closed_loop_input(problem, plants, kind, 1.5 if name == RIG else 2.0)
                else:
                    u, h = _bang_bang(problem, len(plants), 1.0 if name == RIG else 1.5)
                theta, _ = integrate(beta, alpha, u, h, kind, problem.plant.disturbance_max,
                                     seed=11)
                for start in (0.0, *STARTS):
                    logs.append((problem, source, kind, start, beta, alpha,
                                 encoder_counts(theta[:-1], q, start), u, h))
    return logs


def _widths(problem, result):
    p = problem.plant
    b = result.box
    return ((b[1] - b[0]) / (p.beta_max - p.beta_min),
            (b[3] - b[2]) / (p.alpha_max - p.alpha_min))


@pytest.mark.slow
def test_held_out_logs_from_inside_a_count_never_exclude_the_truth(held_out):
    # Measured (384 logs, 288 of them starting inside a count): the truth inside every
    # box and polygon, every set non-empty; the true plant's smallest slack > 0 on every
    # row. Beta's box is at most 17.6 % of the prior's width (the table's random d; mean
    # 2.17 %), alpha's 10.9 % on average (up to 100 %: on the table a constant +-D hides
    # alpha at some vertices). With the former assumption (a start on a count edge) 165
    # of the 288 logs inside a count excluded the truth or came back empty.
    widths, edge_failures, inside = [], 0, 0
    for problem, source, kind, start, beta, alpha, counts, u, h in held_out:
        cons, ids = _cut(problem, counts, u, h)
        slack = cons.slack(beta, alpha)
        assert np.all(slack >= 0.0), (problem.title, source, kind, start)
        for j, r in enumerate(ids):
            where = (problem.title, source, kind, start, beta[j], alpha[j])
            assert r.consistent, where
            b = r.box
            assert b[0] <= beta[j] <= b[1] and b[2] <= alpha[j] <= b[3], where
            assert r.polygon.contains(beta[j], alpha[j]), where
            widths.append(_widths(problem, r))
        if start > 0.0:
            inside += len(ids)
            _, old = _cut(problem, counts, u, h, start_offset_counts=START_ON_EDGE)
            edge_failures += sum(
                not (r.consistent and r.box[0] <= beta[j] <= r.box[1]
                     and r.box[2] <= alpha[j] <= r.box[3]) for j, r in enumerate(old))
    widths = np.array(widths)
    assert widths.shape[0] == 384 and inside == 288
    # it still narrows: beta on every log, alpha on average
    assert widths[:, 0].max() < 0.20 and widths[:, 0].mean() < 0.03
    assert widths[:, 1].mean() < 0.15
    # and the held-out set catches the former bug
    assert edge_failures > 100


@pytest.mark.slow
def test_a_start_on_a_count_edge_narrows_about_as_before(held_out):
    # On the 96 logs that do start on a count edge, the former assumption was true: the
    # offset-free bound costs there. Measured mean widths, % of the prior: beta 2.180
    # (was 2.118), alpha 10.990 (was 10.984); the group that loses most (the rig,
    # bang-bang, +D: 6 plants) 0.104 % of beta's prior instead of 0.078 %.
    new, old = [], []
    for problem, _, _, start, _, _, counts, u, h in held_out:
        if start != 0.0:
            continue
        new += [_widths(problem, r) for r in _cut(problem, counts, u, h)[1]]
        old += [_widths(problem, r)
                for r in _cut(problem, counts, u, h, start_offset_counts=START_ON_EDGE)[1]]
    new, old = np.array(new), np.array(old)
    assert new.shape == (96, 2)
    assert np.all(new >= old - 1e-12)  # the edge-known bound is the tighter one
    assert new[:, 0].mean() <= 1.05 * old[:, 0].mean()
    assert new[:, 1].mean() <= 1.01 * old[:, 1].mean()


def test_the_two_integrators_agree():
    # exact exponentials vs solve_ivp (the sinusoid's path) on a constant d: the same to
    # far below a count of the finest encoder here (rig, 1000 counts/rev: 6.3e-3 rad)
    problem = load_problem(ROOT / "problems" / RIG)
    u, h = _bang_bang(problem, 2, 0.3)
    beta, alpha = np.array([7e-4, 2.3e-3]), np.array([0.019, 0.006])
    exact, _ = integrate(beta, alpha, u, h, "plus", 0.03)

    def rhs(t, y, uk):
        return np.concatenate([y[2:], (uk + 0.03 - alpha * y[2:]) / beta])

    y = np.zeros(4)
    for k in range(u.shape[0]):
        y = solve_ivp(rhs, (k * h, (k + 1) * h), y, method="DOP853", rtol=1e-12, atol=1e-14,
                      args=(u[k],)).y[:, -1]
    assert np.max(np.abs(y[:2] - exact[-1])) < 1e-9 * (1.0 + np.max(np.abs(exact[-1])))


# --- consecutive moves ------------------------------------------------------------------


def _stop_and_hold_move(beta, alpha, x0, direction, n_drive, n_total, d_of, h, big):
    """A move from rest at x0: drive at direction * big for n_drive samples, brake at
    -direction * big, and on the sample where the speed would reverse the input that
    stops the axis exactly at the sample's end; then hold u = -d (the axis at rest, the
    disturbance cancelled). Returns theta (n_total + 1,), u (n_total,)."""
    x, w = float(x0), 0.0
    xs, us = [x], []
    stopped = False
    for k in range(n_total):
        d = d_of(k)
        if k < n_drive:
            uk = direction * big
        elif not stopped:
            uk = -direction * big
            _, w_next = exact_step(x, w, beta, alpha, uk + d, h)
            if direction * w_next <= 0.0:  # exact stop at the end of this sample
                e = -math.expm1(-h * alpha / beta)
                uk = alpha * (-w * (1.0 - e) / e) - d
                assert abs(uk) <= big
                stopped = True
        else:
            uk = -d
        x, w = exact_step(x, w, beta, alpha, uk + d, h)
        if stopped:
            w = 0.0 if abs(w) < 1e-9 else w  # exact up to rounding
        xs.append(x)
        us.append(uk)
    assert stopped and w == 0.0
    return np.array(xs), np.array(us)


@pytest.mark.parametrize("kind", ["plus", "minus", "random"])
def test_consecutive_moves_each_from_where_the_last_stopped(kind):
    # Forward, back, forward on the rig, each move starting at rest where the last one
    # stopped (inside a count: the first at 0.37 count, the others wherever they ended),
    # the encoder never re-zeroed: each log is the absolute count, identified with the
    # default (offset unknown) and the previous move's polygon as the prior. The truth
    # stays inside every box; the box shrinks. Measured widths, % of the prior (beta,
    # alpha) after moves 1 / 3: +D 1.06, 2.59 / 0.15, 0.11; -D 0.98, 2.57 / 0.13, 0.10;
    # random 1.40, 2.76 / 1.25, 2.47. Assuming a start on a count edge, every one of these
    # moves came back empty (the held axis' long rest makes the from-rest rows decisive).
    problem = load_problem(ROOT / "problems" / RIG)
    p = problem.plant
    q = 2.0 * math.pi / problem.rig.encoder_counts_per_rev
    h = problem.controller.sample_time_s
    beta, alpha = ISSUE_PLANTS[RIG]
    level, sign = p.disturbance_max, -1.0 if kind == "minus" else 1.0
    rng = np.random.default_rng(5)
    d_seq = rng.uniform(-level, level, size=3 * 800) if kind == "random" else None
    polygon = Polygon.from_box(p.beta_min, p.beta_max, p.alpha_min, p.alpha_max)
    clamp = polygon.bounds()
    x0, start = 0.0, 0.37
    offsets, widths = [], []
    for move, direction in enumerate((1.0, -1.0, 1.0)):
        def d_of(k, move=move):
            return sign * level if d_seq is None else float(d_seq[move * 800 + k])

        theta, u = _stop_and_hold_move(beta, alpha, x0, direction, 160, 800, d_of, h, 4.5)
        counts = np.floor(start + theta[:-1] / q)  # absolute counts (row 0 not 0)
        offsets.append((start + x0 / q) % 1.0)
        cons = move_constraints(counts, u, h, problem.rig.encoder_counts_per_rev,
                                p.disturbance_max, dict(zip(
                                    ("beta_min", "beta_max", "alpha_min", "alpha_max"), clamp,
                                    strict=True)))
        assert cons.slack(beta, alpha).min() >= 0.0
        if move == 0:
            old = identify(move_constraints(counts, u, h, 1000, p.disturbance_max, p,
                                            start_offset_counts=START_ON_EDGE), [polygon])[0]
            assert not old.consistent
        r = identify(cons, [polygon], clamps=[clamp])[0]
        assert r.consistent
        assert r.box[0] <= beta <= r.box[1] and r.box[2] <= alpha <= r.box[3], move
        polygon, clamp = r.polygon, r.box
        widths.append(_widths(problem, r))
        x0 = theta[-1]
    # the later moves started inside a count (not on an edge) ...
    assert all(0.0 < s < 1.0 for s in offsets)
    # ... and the set narrows move by move
    assert widths[2][0] <= widths[0][0] and widths[2][1] <= widths[0][1]
    assert widths[2][0] < 0.03 and widths[2][1] < 0.03


def test_a_start_not_quite_at_rest_needs_its_speed_bound():
    # A log cut 12 samples into a move starts at theta'(0) = w0 != 0. With start_speed_max
    # >= |w0| the truth is kept (the from-rest rows gain beta w0 t_k); assuming rest
    # excludes it (or empties the set).
    problem = load_problem(ROOT / "problems" / RIG)
    p = problem.plant
    q = 2.0 * math.pi / problem.rig.encoder_counts_per_rev
    u, h = _bang_bang(problem, 1, 1.0)
    beta, alpha = np.array([0.0012]), np.array([0.018])
    theta, omega = integrate(beta, alpha, u, h, "plus", p.disturbance_max)
    m = 12
    w0 = float(omega[m, 0])
    counts = encoder_counts(theta[m:-1], q, 0.42)
    cut = u[m:]
    _, ids = _cut(problem, counts, cut, h, start_speed_max=abs(w0) * (1 + 1e-9))
    r = ids[0]
    assert w0 > 1.0  # rad/s: far from rest
    assert r.consistent and r.box[0] <= beta[0] <= r.box[1] and r.box[2] <= alpha[0] <= r.box[3]
    _, ids = _cut(problem, counts, cut, h)
    r = ids[0]
    assert not (r.consistent and r.box[0] <= beta[0] <= r.box[1]
                and r.box[2] <= alpha[0] <= r.box[3])


def test_friction_identification_takes_the_start_offset_too():
    # refine_friction's from-rest rows carry the same offset: a rig move with dry friction
    # (f_c sgn(theta'), integrated exactly while moving) started 0.5 count in keeps f_c
    problem = load_problem(ROOT / "problems" / RIG)
    p = problem.plant
    q = 2.0 * math.pi / problem.rig.encoder_counts_per_rev
    h = problem.controller.sample_time_s
    beta, alpha, f_c, level = 0.0012, 0.018, 0.175, p.disturbance_max
    theta, u = _stop_and_hold_move(beta, alpha, 0.0, 1.0, 160, 700, lambda k: level, h, 4.5)
    # the same trajectory with friction needs f_c more input on every sample it moves
    # forward (theta' > 0 on the whole sample, up to the exact stop); at rest the held
    # input cancels d, so stiction holds the axis with zero friction force
    moving = np.diff(theta) > 0
    assert moving[:150].all() and not moving[-400:].any()
    u_f = u + f_c * moving
    counts = encoder_counts(theta[:-1], q, 0.5)
    prior = (p.beta_min, p.beta_max, p.alpha_min, p.alpha_max, 0.05, 0.3)
    first = identify(move_constraints(counts, u_f, h, 1000, level + prior[5], dict(zip(
        ("beta_min", "beta_max", "alpha_min", "alpha_max"), prior[:4], strict=True))),
        [Polygon.from_box(*prior[:4])])[0]
    fr = refine_friction(first, counts, u_f, h, 1000, level, prior[4:])
    assert fr.consistent
    b = fr.box
    assert b[0] <= beta <= b[1] and b[2] <= alpha <= b[3] and b[4] <= f_c <= b[5]


def test_log_from_history_floors_from_an_offset_grid():
    theta = np.array([0.0, 0.4, 0.6, 1.55, 0.2, -0.45]) * 0.01
    u = np.zeros(6)
    log = log_from_history(theta, u, 0.001, 2.0 * math.pi / 0.01, start_offset_counts=0.5)
    # floor(0.5 + theta/q) - floor(0.5): 0, 0, 1, 2, 0, 0
    assert log.position_counts.tolist() == [0.0, 0.0, 1.0, 2.0, 0.0, 0.0]
    edge = log_from_history(theta, u, 0.001, 2.0 * math.pi / 0.01)
    assert edge.position_counts.tolist() == [0.0, 0.0, 0.0, 1.0, 0.0, -1.0]


@pytest.mark.parametrize("bad", [dict(start_offset_counts=(0.5, 0.2)),
                                 dict(start_offset_counts=(-0.1, 1.0)),
                                 dict(start_offset_counts=(0.0, 1.5)),
                                 dict(start_offset_counts=0.5),
                                 dict(start_speed_max=-1.0),
                                 dict(start_speed_max=math.inf)])
def test_start_arguments_are_checked(bad):
    prior = {"beta_min": 0.1, "beta_max": 1.0, "alpha_min": 0.0, "alpha_max": 0.1}
    with pytest.raises(SpecError):
        move_constraints(np.zeros(4), np.zeros(4), 0.1, 1000, 0.0, prior, **bad)
