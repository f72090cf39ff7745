"""Identification with a known constant load (gravity): a known term, not noise.

A vertical axis (the issue's 6-9 kg on a 16 x 10 mm screw, torque input) is
simulated here by scipy's solve_ivp, independently of bsopt's simulator, under a
bang-bang-like input that lifts the load; the log is floored to encoder counts.
With the load known, the true (beta, alpha) stays inside the identified box and
the box narrows; with the load lumped into the disturbance bound D (what bsopt
could do before the load existed) the same log narrows the box far less.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ballscrew_opt.axis import gravity_load
from ballscrew_opt.identification.bounds import Polygon, identify, move_constraints

BETA = (1.6e-4, 2.4e-4)  # kg m^2 (torque input: beta is the inertia)
ALPHA = (1e-4, 4e-4)  # N m s/rad
D = 0.01  # N m
COUNTS = 2**17
TS = 1e-3


def _log(beta, alpha, load, d_of_t):
    def u_of(t):
        return 0.45 if t < 0.15 else (-0.1 if t < 0.3 else load)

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
