"""The ``opposing`` adversary, d = -D sgn(u) on each sample's held input (issue 18, item 6).

Checked by physics: the positions the simulator gives an opposing plant equal an
exact integration of beta theta'' + alpha theta' = u_k - D sgn(u_k) over each sample,
fed the simulator's own applied inputs (RK4 with 2+ substeps on a linear ODE with
a held drive: 1e-9 of the stroke is far above its error, ~1e-13 here); the scalar path
(one plant) and the batched path (with other plants beside it) give the same motion
(1e-12). (It is not always the largest request: on the rig's beta_max, alpha_max
corner +D held asks 5.0257 V, the adversary 5.0253 V; the certificate runs both.)
"""


import numpy as np
import pytest

from ballscrew_opt.control import ImprovedGSMC
from ballscrew_opt.planning.exact import solve_exact
from ballscrew_opt.problem_io import load_problem
from ballscrew_opt.simulation.batch import SimulationOptions, simulate
from ballscrew_opt.simulation.plant import make_plants
from tests.conftest import exact_held_positions


@pytest.fixture(scope="module")
def rig():
    return load_problem("problems/choi_son_experiment.toml")


def _law(problem):
    return ImprovedGSMC.from_problem(problem, solve_exact(problem).trajectory)


def test_opposing_plant_is_the_held_adversary(rig):
    p = rig.plant
    law = _law(rig)
    ts = rig.controller.sample_time_s
    d = p.disturbance_max
    opts = SimulationOptions(0.6, substeps=4)
    plants = make_plants([p.beta_min, p.beta_max, p.beta_max],
                         [p.alpha_max, p.alpha_min, p.alpha_max],
                         ["opposing", "constant", "opposing"], [d, d, d])
    run = simulate(law, plants, opts, tolerance_rad=1e-3, history="all")
    h = run.history
    for i in (0, 2):
        u = h.u_applied[:, i]
        ref = exact_held_positions(plants.beta[i], plants.alpha[i], u - d * np.sign(u), ts)
        err = np.max(np.abs(h.theta_rad[:, i] - ref))
        assert err <= 1e-9 * abs(rig.move.distance_rad), err
    alone = simulate(law, plants.subset([2]), opts, tolerance_rad=1e-3, history="all")
    np.testing.assert_allclose(alone.history.theta_rad[:, 0], h.theta_rad[:, 2],
                               rtol=0, atol=1e-12 * abs(rig.move.distance_rad))
    assert plants.describe(0)["kind"] == "opposing"
