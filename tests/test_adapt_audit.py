"""adapt's pre-move check stands for the whole box (issue 18, item 6).

The check runs a few plants of each box (corners, centre) x disturbance cases; here
``audit_adapt`` runs 200 plants drawn uniformly inside each of 20 Monte Carlo boxes
(the boxes adapt identified after one move) x +-D, a sinusoid of random frequency and
phase, random, and the opposing adversary: 20,000 plants per problem, on the plans
that passed the check. None may ask more than the input limit (the check keeps its
plants within 99.8 % of it) nor settle later than the band time 1/c after the
planned end. Measured (benchmarks/check_audit.py, each move starting where the
last stopped): rig max 4.9795 V, latest +130 ms (1/c = 136 ms); dry friction max
4.9797 V, latest -1.8 ms.
"""

import numpy as np
import pytest

from ballscrew_opt.api import adapt_setting
from ballscrew_opt.problem_io import load_problem
from ballscrew_opt.simulation.plant import monte_carlo_plants
from ballscrew_opt.studies.adapt import adapt, audit_adapt, band_time_s


@pytest.mark.slow
@pytest.mark.parametrize("name", ["choi_son_experiment", "choi_son_dry_friction"])
def test_no_interior_plant_violates_a_checked_plan(name):
    problem = load_problem(f"problems/{name}.toml")
    setting = adapt_setting(problem, "problem")
    result = adapt(problem, monte_carlo_plants(problem, 20, seed=0), 2, setting)
    audit = audit_adapt(problem, result, n_points=200)[1]
    checked = result.checked[1]
    assert audit.plants == 1000
    assert checked.sum() >= 18  # measured: all 20 pass on both problems
    assert np.all(audit.over_limit[checked] == 0)
    assert np.all(audit.late[checked] == 0)
    u_lim = min(problem.input.u_max, -problem.input.u_min)
    assert np.max(audit.max_abs_input[checked]) <= u_lim
    assert np.max(audit.latest_settling_s[checked]) <= band_time_s(setting)
