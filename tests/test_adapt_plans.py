"""adapt's plans come from the one batched exact solver (issue 17, item 3).

``robust_plans`` solves every box of a move in one ``move_times`` batch; each plan must
be the plan ``solve_exact`` gives that box alone (durations and samples to 1e-12
relative: the two paths run the same formulas, so only rounding may differ).
"""

import numpy as np
import pytest

from ballscrew_opt.planning.exact import solve_exact
from ballscrew_opt.problem_io import load_problem
from ballscrew_opt.studies.adapt import box_problem, robust_plans

PROBLEMS = ["choi_son_experiment", "choi_son_dry_friction", "vertical_z_axis",
            "table_20kg_curve"]


@pytest.mark.parametrize("name", PROBLEMS)
@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_batched_plans_are_the_single_solves(name, direction):
    problem = load_problem(f"problems/{name}.toml")
    pb = problem.plant
    rng = np.random.default_rng(7)
    n = 12
    b0 = rng.uniform(pb.beta_min, pb.beta_max, n)
    a0 = rng.uniform(pb.alpha_min, pb.alpha_max, n)
    boxes = np.column_stack([b0, np.minimum(1.03 * b0, pb.beta_max),
                             a0, np.minimum(1.03 * a0 + 1e-9, pb.alpha_max)])
    u_room = min(problem.input.u_max, -problem.input.u_min)
    margins = rng.uniform(0.0, 0.05 * u_room, n)
    margins[-1] = 2.0 * u_room  # leaves no input: no plan
    boxes[3] = boxes[2]  # a repeated row shares one plan
    margins[3] = margins[2]
    plans = robust_plans(problem, boxes, margins, direction)
    assert plans[-1] is None
    assert plans[3] is plans[2]
    for box, eta, plan in zip(boxes[:-1], margins[:-1], plans[:-1], strict=True):
        ref = solve_exact(box_problem(problem, tuple(box), direction), float(eta)).require()
        assert plan.duration_s == pytest.approx(ref.t_f_s, rel=1e-12)
        t = np.linspace(0.0, 1.05 * ref.t_f_s, 301)
        got, want = plan.sample(t), ref.trajectory.sample(t)
        for name_ in ("position_rad", "velocity_rad_s", "acceleration_rad_s2"):
            g, w = getattr(got, name_), getattr(want, name_)
            assert np.max(np.abs(g - w)) <= 1e-12 * np.max(np.abs(w)), name_
