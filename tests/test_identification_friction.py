"""The (beta, alpha, f_c) identifier with known-sign dry friction (issue 14 item 3)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ballscrew_opt import load_problem
from ballscrew_opt.identification.bounds import identify_friction
from ballscrew_opt.simulation.batch import SimulationOptions, simulate
from ballscrew_opt.simulation.plant import make_plants
from ballscrew_opt.studies.adapt import _box_law, robust_plan, zoh_reaching_floor
from ballscrew_opt.studies.simulate import Setting

C_MIN, C_MAX = 0.05, 0.3  # V: a friction band of the rig's order (its D is 0.03 V)
SETTING = Setting(reaching_margin=0.0125, boundary_layer_rad_s=1.96, c_per_s=81.8,
                  plan_margin=0.3)


def _friction_problem():
    problem = load_problem()
    plant = dataclasses.replace(problem.plant, coulomb_min=C_MIN, coulomb_max=C_MAX)
    return dataclasses.replace(problem, plant=plant)


def _logs(problem, beta, alpha, coulomb, kinds, levels, seed=4, substeps=2):
    """Closed-loop moves from rest with d (one class per plant) plus f_c tanh(theta'/v_s)."""
    pl = problem.plant
    box = (pl.beta_min, pl.beta_max, pl.alpha_min, pl.alpha_max)
    plan = robust_plan(problem, box, SETTING.plan_margin)
    n = len(beta)
    rng = np.random.default_rng(seed)
    plants = make_plants(beta, alpha, kinds, levels, rng.uniform(0.5, 20.0, n),
                         rng.uniform(0.0, 2 * math.pi, n), seed=seed)
    plants = dataclasses.replace(plants, coulomb_level=np.asarray(coulomb, dtype=float))
    options = SimulationOptions(0.6, substeps=substeps)
    ts = problem.controller.sample_time_s
    t_grid = np.arange(options.n_samples(ts) + 1) * ts
    law = _box_law(problem, [plan] * n, [box] * n, SETTING, zoh_reaching_floor(problem, 81.8),
                   t_grid, True, pl.disturbance_max + pl.coulomb_max)
    hist = simulate(law, plants, options, tolerance_rad=0.0628, history="all").history
    counts = np.floor(hist.theta_rad[:-1] / (2 * math.pi / 1000))
    counts[0] = 0.0
    return counts, hist.u_applied


def _prior(problem):
    pl = problem.plant
    return dict(beta_min=pl.beta_min, beta_max=pl.beta_max, alpha_min=pl.alpha_min,
                alpha_max=pl.alpha_max, coulomb_min=pl.coulomb_min, coulomb_max=pl.coulomb_max)


@pytest.mark.slow
def test_true_plant_and_friction_always_inside():
    # 24 Monte Carlo plants: beta, alpha, f_c uniform in the box, each with a constant,
    # sinusoid or random d at a level uniform in [-D, D] on top of the friction (the
    # simulator's tanh friction, v_s = 0.1 rad/s, whose gap to sgn the identifier adds).
    problem = _friction_problem()
    pl = problem.plant
    n = 24
    rng = np.random.default_rng(11)
    beta = rng.uniform(pl.beta_min, pl.beta_max, n)
    alpha = rng.uniform(pl.alpha_min, pl.alpha_max, n)
    coulomb = rng.uniform(C_MIN, C_MAX, n)
    kinds = list(rng.choice(["constant", "sinusoid", "random"], n))
    levels = rng.uniform(-1.0, 1.0, n) * pl.disturbance_max
    counts, u = _logs(problem, beta, alpha, coulomb, kinds, levels)
    widths = []
    for i in range(n):
        r = identify_friction(counts[:, i], u[:, i], problem.controller.sample_time_s, 1000,
                              pl.disturbance_max, _prior(problem))
        b = r.box
        assert r.consistent
        assert b[0] <= beta[i] <= b[1] and b[2] <= alpha[i] <= b[3]
        assert b[4] <= coulomb[i] <= b[5]
        widths.append(((b[1] - b[0]) / (pl.beta_max - pl.beta_min),
                       (b[5] - b[4]) / (C_MAX - C_MIN)))
    widths = np.array(widths)
    # it narrows: beta to a few % of the prior (measured <= 3.5 %), f_c only to 20-82 %
    # of the prior band: a constant d of +-D mimics f_c on a move of one sign, so one move
    # cannot pin f_c to better than 2 D = 24 % of this band (less where the prior clips)
    assert np.max(widths[:, 0]) < 0.1
    assert np.max(widths[:, 1]) < 0.95


def test_friction_three_times_the_bound_is_detected():
    # f_c = 3 coulomb_max, no other d: the log is inconsistent with the box (empty set,
    # prior kept), never a tight box that excludes the truth without saying so
    problem = _friction_problem()
    pl = problem.plant
    beta, alpha = [pl.beta_nominal, pl.beta_max], [pl.alpha_nominal, pl.alpha_min]
    # (4 RK4 substeps: the tanh friction of 0.9 V is stiff at v_s = 0.1 rad/s)
    counts, u = _logs(problem, beta, alpha, [3 * C_MAX] * 2, ["none"] * 2, [0.0] * 2,
                      substeps=4)
    for i in range(2):
        r = identify_friction(counts[:, i], u[:, i], problem.controller.sample_time_s, 1000,
                              pl.disturbance_max, _prior(problem))
        assert not r.consistent
        assert r.box == r.prior


def test_box_law_friction_term_is_the_envelope_s_while_moving():
    # BoxBatchGSMC with a 6-value box against SlidingModeController.law (which reads the
    # friction from the Envelope): equal where |theta'| >= 1 rad/s; slower, the batched
    # law compensates nothing and adds c_max to the gain instead
    from ballscrew_opt.control.sliding import ImprovedGSMC
    from ballscrew_opt.spec import PlantBox

    problem = _friction_problem()
    box = (1.0e-3, 1.2e-3, 8e-3, 1.1e-2, 0.1, 0.25)
    plan = robust_plan(problem, box, 0.2)
    ts = problem.controller.sample_time_s
    t_grid = np.arange(3) * ts
    law = _box_law(problem, [plan] * 6, [box] * 6, SETTING, 0.0, t_grid, False,
                   problem.plant.disturbance_max)
    ref = ImprovedGSMC(plant=PlantBox(*box[:4], problem.plant.disturbance_max, *box[4:]),
                       reference=plan, c_per_s=81.8, sample_time_s=ts, u_min=-5.0, u_max=5.0,
                       reaching_margin=SETTING.reaching_margin,
                       boundary_layer_rad_s=SETTING.boundary_layer_rad_s)
    theta = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    theta_dot = np.array([5.0, -3.0, 1.0, 0.5, 0.0, -0.2])
    u, s = law.law(0.3, 120.0, theta, theta_dot)
    u_ref, s_ref = ref.law(0.3, 120.0, theta, theta_dot)
    np.testing.assert_allclose(s, s_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(u[:3], u_ref[:3], rtol=1e-12, atol=1e-12)
    # below 1 rad/s: centre without c_hat sgn(theta'), gain + c_max instead of + dc
    c_max = 0.25
    w = 120.0 - 81.8 * theta_dot[3:]
    centre = 1.1e-3 * w + 9.5e-3 * theta_dot[3:]
    gain = (1e-4 * np.abs(w) + 1.5e-3 * np.abs(theta_dot[3:]) + SETTING.reaching_margin
            + problem.plant.disturbance_max + c_max)
    expected = centre - gain * np.clip(s[3:] / SETTING.boundary_layer_rad_s, -1, 1)
    np.testing.assert_allclose(u[3:], expected, rtol=1e-12, atol=1e-12)
