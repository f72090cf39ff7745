"""A move that starts off the plan's start: ``simulate(start_rad=, start_rad_s=)``.

Checked by physics: each plant's positions equal an exact integration of
beta theta'' + alpha theta' = u_k (+ d held) over each sample from the given
(theta(0), theta'(0)), fed the simulator's own applied inputs (RK4 with 4 substeps on
a linear ODE with a held drive: 1e-9 of the stroke is far above its error); the
scalar path (one plant) and the batched one agree (1e-12 of the stroke); a zero start
is the default start.
"""


import numpy as np
import pytest

from ballscrew_opt.control import ImprovedGSMC
from ballscrew_opt.planning.exact import solve_exact
from ballscrew_opt.problem_io import load_problem
from ballscrew_opt.simulation.batch import SimulationOptions, simulate
from ballscrew_opt.simulation.plant import make_plants
from tests.conftest import exact_held_positions


def test_start_off_the_plan():
    rig = load_problem("problems/choi_son_experiment.toml")
    p = rig.plant
    law = ImprovedGSMC.from_problem(rig, solve_exact(rig).trajectory)
    ts = rig.controller.sample_time_s
    d = p.disturbance_max
    plants = make_plants([p.beta_min, p.beta_max, p.beta_nominal],
                         [p.alpha_max, p.alpha_min, p.alpha_nominal],
                         ["constant", "none", "opposing"], [-d, 0.0, d])
    th0, om0 = np.array([0.05, -0.03, 0.0007]), np.array([0.0, 0.4, -0.2])
    opts = SimulationOptions(0.6, substeps=4)
    run = simulate(law, plants, opts, tolerance_rad=1e-3, history="all", start_rad=th0,
                   start_rad_s=om0)
    h = run.history
    stroke = abs(rig.move.distance_rad)
    np.testing.assert_allclose(h.theta_rad[0], th0, rtol=0, atol=0)
    for i in range(3):
        u = h.u_applied[:, i]
        extra = -d if i == 0 else (-d * np.sign(u) if i == 2 else 0.0)
        ref = exact_held_positions(plants.beta[i], plants.alpha[i], u + extra, ts, th0[i], om0[i])
        assert np.max(np.abs(h.theta_rad[:, i] - ref)) <= 1e-9 * stroke
    alone = simulate(law, plants.subset([1]), opts, history="all", start_rad=th0[1],
                     start_rad_s=om0[1])
    np.testing.assert_allclose(alone.history.theta_rad[:, 0], h.theta_rad[:, 1], rtol=0,
                               atol=1e-12 * stroke)
    zero = simulate(law, plants, opts, history="all", start_rad=0.0)
    default = simulate(law, plants, opts, history="all")
    np.testing.assert_array_equal(zero.history.theta_rad, default.history.theta_rad)
    with pytest.raises(Exception, match="start_rad"):
        simulate(law, plants, opts, start_rad=np.nan)
