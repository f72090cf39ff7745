"""Identification with a known constant load (gravity): a known term, not noise.

A vertical axis (the issue's 6-9 kg on a 16 x 10 mm screw, torque input) is
simulated here by scipy's solve_ivp, independently of bsopt's simulator, under a
bang-bang-like input that lifts the load; the log is floored to encoder counts.
With the load known, the true (beta, alpha) stays inside the identified box and
the box narrows; with the load lumped into the disturbance bound D (what bsopt
could do before the load existed) the same log narrows the box far less. With the
load an unknown of its own (a payload range), the truth stays in the (beta,
alpha, L) box, and a move down taken with the move up narrows L further.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ballscrew_opt.axis import gravity_load
from ballscrew_opt.identification.bounds import Polygon, identify, move_constraints, refine_friction

BETA = (1.6e-4, 2.4e-4)  # kg m^2 (torque input: beta is the inertia)
ALPHA = (1e-4, 4e-4)  # N m s/rad
D = 0.01  # N m
COUNTS = 2**17
TS = 1e-3


def _lift(t):
    return 0.45 if t < 0.15 else -0.1


def _log(beta, alpha, load, d_of_t, drive=_lift):
    """The encoder log of a move from rest under the input ``drive(t)`` (the load held
    from 0.3 s on), integrated by scipy's solve_ivp; the default lifts the load."""
    def u_of(t):
        return drive(t) if t < 0.3 else load

    n = 400
    u = np.array([u_of(k * TS) for k in range(n)])

    def rhs(t, y):
        k = min(int(t / TS), n - 1)
        return [y[1], (u[k] + d_of_t(t) - alpha * y[1] - load) / beta]

    times = np.arange(n) * TS
    sol = solve_ivp(rhs, (0.0, times[-1]), [0.0, 0.0], t_eval=times, max_step=TS / 4,
                    rtol=1e-11, atol=1e-14)
    counts = np.floor(sol.y[0] / (2 * math.pi / COUNTS))
    return counts, u


def _box(counts, u, d_bound, load):
    prior = {"beta_min": BETA[0], "beta_max": BETA[1], "alpha_min": ALPHA[0],
             "alpha_max": ALPHA[1]}
    cons = move_constraints(counts, u, TS, COUNTS, d_bound, prior, constant_load=load)
    return identify(cons, [Polygon.from_box(*BETA, *ALPHA)])[0]


def test_known_load_keeps_the_truth_and_narrows():
    load_min, load_max = (float(x) for x in gravity_load(6.0, 9.0, 0.01, 90.0, 0.9))
    rng = np.random.default_rng(7)
    narrowed_known, narrowed_lumped = [], []
    for _ in range(4):
        beta, alpha = rng.uniform(*BETA), rng.uniform(*ALPHA)
        load = rng.uniform(load_min, load_max)
        phase = rng.uniform(0, 2 * math.pi)
        counts, u = _log(beta, alpha, load, lambda t, p=phase: D * math.sin(40 * t + p))
        known = _box(counts, u, D, (load_min, load_max))
        assert known.consistent
        b0, b1, a0, a1 = known.box
        assert b0 <= beta <= b1 and a0 <= alpha <= a1
        # lumped: the load counted as a disturbance of unknown sign, |d| <= D + L_max
        lumped = _box(counts, u, D + load_max, (0.0, 0.0))
        assert lumped.consistent
        narrowed_known.append(1 - (b1 - b0) / (BETA[1] - BETA[0]))
        narrowed_lumped.append(1 - (lumped.box[1] - lumped.box[0]) / (BETA[1] - BETA[0]))
    # the known load learns beta from one move; lumped into D it learns far less
    # (measured: known 0.44-0.62 of the prior's width removed, lumped 0.03-0.62)
    assert min(narrowed_known) > 0.3
    assert all(k >= m - 1e-9 for k, m in zip(narrowed_known, narrowed_lumped, strict=True))
    assert np.mean(narrowed_known) > 1.5 * np.mean(narrowed_lumped)


def _learnt(counts, u, load, earlier=None):
    """The (beta, alpha, f_c, L) box of one log, the load an unknown of its own."""
    first = _box(counts, u, D, load)
    return refine_friction(first, counts, u, TS, COUNTS, D, (0.0, 0.0), constant_load=load,
                           learn_load=True, earlier=earlier)


def _lower(t):
    """A move down: the input below the load lets gravity drive it, then brakes."""
    return 0.0 if t < 0.1 else 0.3


def test_the_load_learnt_as_an_unknown_keeps_the_truth_and_a_move_each_way_separates_it():
    # One move up cannot tell the drag alpha theta' from the load L (both resist it at
    # cruise); the same plant's move down, taken with the first move's inequalities
    # (refine_friction's `earlier`), can: alpha and L narrow further, the truth kept.
    load = tuple(float(x) for x in gravity_load(6.0, 9.0, 0.01, 90.0, 0.9))
    rng = np.random.default_rng(11)
    for _ in range(4):
        beta, alpha = rng.uniform(*BETA), rng.uniform(*ALPHA)
        true_load = rng.uniform(*load)
        phase = rng.uniform(0, 2 * math.pi)
        d_of_t = lambda t, p=phase: D * math.sin(40 * t + p)  # noqa: E731
        up = _learnt(*_log(beta, alpha, true_load, d_of_t), load)
        both = _learnt(*_log(beta, alpha, true_load, d_of_t, _lower), load, earlier=up)
        for result in (up, both):
            assert result.consistent and result.learns_load
            b0, b1, a0, a1, c0, c1, l0, l1 = result.box
            assert b0 <= beta <= b1 and a0 <= alpha <= a1 and l0 <= true_load <= l1
            assert c0 == c1 == 0.0
        narrowed_up, narrowed_both = (r.to_dict()["narrowed_percent"] for r in (up, both))
        for name in ("beta", "alpha", "constant_load"):  # an intersection: never wider
            assert narrowed_both[name] >= narrowed_up[name] - 1e-6
        # this move's speed changes already separate L (97-98 % of its prior width
        # removed by the move up); the move down leaves 0.34-0.49 of what remained
        left_up, left_both = (100.0 - x["constant_load"] for x in (narrowed_up, narrowed_both))
        assert left_both <= 0.7 * left_up
