"""Guaranteed identification (issue 14): hand-worked case, the guarantee, dishonest logs, logs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ballscrew_opt.control.sliding import ImprovedGSMC
from ballscrew_opt.errors import SpecError
from ballscrew_opt.identification.bounds import (
    START_ON_EDGE,
    Polygon,
    clip_polygon,
    identify,
    lp_box,
    move_constraints,
)
from ballscrew_opt.identification.log import (
    log_from_history,
    log_text,
    read_log,
)
from ballscrew_opt.plan_io import problem_digest
from ballscrew_opt.simulation.batch import SimulationOptions, simulate_batch
from ballscrew_opt.simulation.plant import make_plants, monte_carlo_plants
from ballscrew_opt.studies.simulate import plan_trajectory

# A setting that settles every vertex plant of the rig (docs/tuning.md); only an input here.
SETTING = dict(c_per_s=81.8, reaching_margin=0.0125, boundary_layer_rad_s=1.96)
PLAN_MARGIN = 0.183
Q = 2.0 * math.pi / 1000.0  # the rig's encoder step, rad


def _prior(problem):
    p = problem.plant
    return Polygon.from_box(p.beta_min, p.beta_max, p.alpha_min, p.alpha_max)


def _run(problem, plants, quantise=False):
    plan = plan_trajectory(problem, "time-optimal", PLAN_MARGIN)
    law = ImprovedGSMC.from_problem(problem, plan, **SETTING)
    options = SimulationOptions(1.5, encoder_counts_per_rev=1000 if quantise else None,
                                dac_bits=8 if quantise else None)
    res = simulate_batch(law, plants, options, limit=False)
    counts = np.floor(res.theta_rad[:-1] / Q)
    counts[0] = 0.0
    return counts, res.u_applied, law.sample_time_s


def _identify(problem, counts, u, ts):
    cons = move_constraints(counts, u, ts, 1000, problem.plant.disturbance_max, problem.plant)
    return cons, identify(cons, [_prior(problem)] * counts.shape[1])


def _inside(box, beta, alpha):
    return box[0] <= beta <= box[1] and box[2] <= alpha <= box[3]


def test_hand_worked_constant_input_no_friction():
    # beta theta'' = u with u = 1 held, beta = 0.5, alpha fixed at 0, D = 0: theta = t^2.
    # T_s = 0.1 s, q = 0.001 rad: counts 0, 10, 40, 90 at t = 0, 0.1, 0.2, 0.3.
    # A start on a count edge (START_ON_EDGE): at t = 0.3, U2 = u t^2 / 2 = 0.045, theta in
    # [0.090, 0.091], so 0.090 beta <= 0.045 and 0.091 beta >= 0.045: beta in
    # [0.045/0.091, 0.5] (t = 0.1, 0.2 and the 1-sample windows give looser bounds, worked
    # out in the notes: beta >= 0.4545, >= 0.4878; window beta in [0.4545, 0.5556]).
    counts = np.array([0.0, 10.0, 40.0, 90.0])
    u = np.ones(4)
    prior = {"beta_min": 0.1, "beta_max": 1.0, "alpha_min": 0.0, "alpha_max": 0.0}
    edge = {"windows": (1,), "start_offset_counts": START_ON_EDGE}
    cons = move_constraints(counts, u, 0.1, 2.0 * math.pi / 0.001, 0.0, prior, **edge)
    result = identify(cons, [Polygon.from_box(0.1, 1.0, 0.0, 0.0)])[0]
    assert result.consistent
    # 1e-7: the float margin (1e-9 relative) and the box widening (1e-9 of the width)
    assert result.box[0] == pytest.approx(0.045 / 0.091, rel=1e-7)
    assert result.box[1] == pytest.approx(0.5, rel=1e-7)
    assert result.box[0] <= 0.5 <= result.box[1]
    # a disturbance bound widens it: D = 0.01 adds D t^2 / 2 = 4.5e-4 at t = 0.3
    cons = move_constraints(counts, u, 0.1, 2.0 * math.pi / 0.001, 0.01, prior, **edge)
    wider = identify(cons, [Polygon.from_box(0.1, 1.0, 0.0, 0.0)])[0]
    assert wider.box[1] == pytest.approx((0.045 + 4.5e-4) / 0.090, rel=1e-7)
    assert wider.box[0] == pytest.approx((0.045 - 4.5e-4) / 0.091, rel=1e-7)
    # The default: the start anywhere inside its count (theta(0) = q s, s in [0, 1), the
    # counts floored from the count grid). theta(t) - theta(0) then lies in [q (n - 1),
    # q (n + 1)): at t = 0.3, [0.089, 0.091], so beta in [0.045/0.091, 0.045/0.089] (t = 0.1,
    # 0.2: <= 0.5556, <= 0.5128; the window is unchanged, the offset cancels in it).
    cons = move_constraints(counts, u, 0.1, 2.0 * math.pi / 0.001, 0.0, prior, windows=(1,))
    anywhere = identify(cons, [Polygon.from_box(0.1, 1.0, 0.0, 0.0)])[0]
    assert anywhere.box[0] == pytest.approx(0.045 / 0.091, rel=1e-7)
    assert anywhere.box[1] == pytest.approx(0.045 / 0.089, rel=1e-7)
    # the same axis started 0.7 count in: theta_abs = q (0.7 + 1000 t^2), counts 0, 10, 40, 90
    # again (floor(0.7 + 10) - floor(0.7) = 10 ...), and its true beta is inside
    t = 0.1 * np.arange(4)
    assert np.array_equal(np.floor(0.7 + t ** 2 / 0.001) - np.floor(0.7), counts)
    assert anywhere.box[0] <= 0.5 <= anywhere.box[1]
    # absolute counts (row 0 not 0) give the same inequalities
    shifted = move_constraints(counts + 12345.0, u, 0.1, 2.0 * math.pi / 0.001, 0.0, prior,
                               windows=(1,))
    assert np.array_equal(shifted.b_vector, cons.b_vector)
    assert np.array_equal(shifted.a_matrix, cons.a_matrix)


def test_clipping_polygon_by_hand():
    square = Polygon.from_box(0.0, 1.0, 0.0, 1.0)
    # x + y <= 1 cuts the unit square into the triangle (0,0), (1,0), (0,1)
    tri = clip_polygon(square, np.array([[1.0, 1.0]]), np.array([1.0]))
    assert tri.vertices.shape[0] == 3
    assert sorted(map(tuple, np.round(tri.vertices, 12))) == [(0, 0), (0, 1), (1, 0)]
    # and x >= 2 empties it
    assert clip_polygon(square, np.array([[-1.0, 0.0]]), np.array([-2.0])).empty


@pytest.mark.slow
def test_true_plant_always_inside_monte_carlo_and_vertices(paper_problem):
    p = paper_problem
    pb = p.plant
    # every disturbance class at the bound D: constant +-D (the adversarial edge), sinusoid,
    # random |d| <= D, Coulomb D, at the 4 vertices and the centre, plus 60 Monte Carlo plants
    vert = [(b, a) for b, a in pb.vertices()] + [(pb.beta_nominal, pb.alpha_nominal)]
    cases = [("none", 0.0), ("constant", 1.0), ("constant", -1.0), ("sinusoid", 1.0),
             ("random", 1.0), ("coulomb", 1.0)]
    beta = [b for b, _ in vert for _ in cases]
    alpha = [a for _, a in vert for _ in cases]
    kinds = [k for _ in vert for k, _ in cases]
    levels = [s * pb.disturbance_max for _ in vert for _, s in cases]
    edge = make_plants(beta, alpha, kinds, levels)
    mc = monte_carlo_plants(p, 60, seed=3)
    for plants, quantise in ((edge, False), (mc, False), (edge, True)):
        counts, u, ts = _run(p, plants, quantise)
        cons, results = _identify(p, counts, u, ts)
        slack = cons.slack(plants.beta, plants.alpha)
        assert np.all(slack >= 0), "a true plant violates an inequality"
        for i, r in enumerate(results):
            assert r.consistent
            assert _inside(r.box, plants.beta[i], plants.alpha[i]), plants.labels[i]
        widths = [(r.box[1] - r.box[0]) / (pb.beta_max - pb.beta_min) for r in results]
        # one move narrows beta to a few % of the prior width (measured: 0.0-5 %)
        assert max(widths) < 0.1


def test_lp_box_agrees_with_clipping(paper_problem):
    p = paper_problem
    plants = make_plants([1.2e-3, 2.0e-3], [1.5e-2, 8e-3], ["sinusoid", "coulomb"], [0.03, 0.03])
    counts, u, ts = _run(p, plants)
    cons, results = _identify(p, counts, u, ts)
    prior = _prior(p)
    width = np.array([p.plant.beta_max - p.plant.beta_min] * 2
                     + [p.plant.alpha_max - p.plant.alpha_min] * 2)
    for i, r in enumerate(results):
        lp = np.array(lp_box(prior, cons.a_matrix[i], cons.b_vector[i]))
        # HiGHS's feasibility tolerance (1e-7 on the normalised rows) bounds the difference
        assert np.all(np.abs(lp - np.array(r.box)) <= 1e-6 * width)


def test_three_times_d_never_gives_a_wrong_tight_box(paper_problem):
    p = paper_problem
    pb = p.plant
    big = 3.0 * pb.disturbance_max
    cases = [("constant", 1.0), ("constant", -1.0), ("sinusoid", 1.0), ("random", 1.0),
             ("coulomb", 1.0)]
    vert = list(pb.vertices()) + [(pb.beta_nominal, pb.alpha_nominal)]
    plants = make_plants([b for b, _ in vert for _ in cases], [a for _, a in vert for _ in cases],
                         [k for _ in vert for k, _ in cases],
                         [s * big for _ in vert for _, s in cases])
    counts, u, ts = _run(p, plants)
    _, results = _identify(p, counts, u, ts)
    detected = 0
    for i, r in enumerate(results):
        if r.consistent:
            assert _inside(r.box, plants.beta[i], plants.alpha[i]), plants.labels[i]
        else:
            detected += 1
            assert r.box == r.prior  # the prior is kept
        if plants.kind[i] in ("constant", "coulomb", "sinusoid"):
            # measured: every constant, Coulomb and sinusoid log at 3 D is inconsistent
            assert not r.consistent, plants.labels[i]
    assert detected >= 20  # 4 of the 5 kinds x 5 plants


# --- logs ------------------------------------------------------------------------------
def _log_file(tmp_path, paper_problem, text=None, name="m.csv"):
    if text is None:
        theta = 0.5 * 3000.0 * (np.arange(50) * 0.905e-3) ** 2
        log = log_from_history(theta, np.full(50, 4.0), 0.905e-3, 1000,
                               problem_digest(paper_problem), "test")
        text = log_text(log)
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_log_round_trip(tmp_path, paper_problem):
    theta = 0.5 * 3000.0 * (np.arange(50) * 0.905e-3) ** 2
    log = log_from_history(theta, np.linspace(4.0, -4.0, 50), 0.905e-3, 1000,
                           problem_digest(paper_problem), "a, plant")
    back = read_log(_log_file(tmp_path, paper_problem, log_text(log)), paper_problem)
    assert np.array_equal(back.t_s, log.t_s)
    assert np.array_equal(back.position_counts, log.position_counts)
    assert np.array_equal(back.input_applied, log.input_applied)
    assert back.plant == "a, plant" and back.warnings == ()


def _edit(text: str, row: int, column: int, value: str) -> str:
    lines = text.splitlines()
    head = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    cells = lines[head + row].split(",")
    cells[column] = value
    lines[head + row] = ",".join(cells)
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("change, words", [
    (lambda t: t.replace("t_s,position_counts,input_applied", "t_s,position_counts"),
     ["missing column `input_applied`"]),
    (lambda t: _edit(t, 5, 0, "0.001"), ["row 5", "greater than the row before"]),
    (lambda t: _edit(t, 5, 0, "0.0036"), ["row 5", "sample time does not match"]),
    (lambda t: _edit(t, 1, 1, "3"), ["row 1", "starts at rest"]),
    (lambda t: _edit(t, 3, 1, "40"), ["row 3", "does not start at rest"]),
    (lambda t: _edit(t, 7, 2, "nan"), ["row 7", "`input_applied`", "finite"]),
    (lambda t: _edit(t, 7, 2, "6.5"), ["row 7", "outside the input limits"]),
    (lambda t: _edit(t, 4, 1, "1.5"), ["row 4", "whole number"]),
    (lambda t: t.replace("sample_time_s = 0.000905", "sample_time_s = 0.001"),
     ["header `sample_time_s`"]),
])
def test_malformed_log_names_row_and_rule(tmp_path, paper_problem, change, words):
    good = log_text(log_from_history(0.5 * 3000.0 * (np.arange(50) * 0.905e-3) ** 2,
                                     np.full(50, 4.0), 0.905e-3, 1000))
    path = _log_file(tmp_path, paper_problem, change(good))
    with pytest.raises(SpecError) as err:
        read_log(path, paper_problem)
    message = str(err.value)
    assert "\n" not in message
    for word in words:
        assert word in message, message


def test_a_plant_on_the_prior_edge_stays_inside_when_the_polygon_is_rounded_inwards():
    # After earlier cuts a polygon's vertices may sit an ulp inside the box it was
    # reported as (the 20 kg table's vertex plants met beta_min = 1.2000000000000002e-4
    # for a true 1.2e-4). The new box is clamped to the reported box, not to those
    # rounded bounds, so the plant on the edge stays inside.
    from ballscrew_opt.identification.bounds import Polygon, widened_box

    box = (1.2e-4, 2.0e-4, 1.0e-4, 4.0e-4)
    rounded = Polygon.from_box(float(np.nextafter(box[0], 1.0)), box[1], box[2], box[3])
    assert rounded.bounds()[0] > box[0]
    unclamped = widened_box(rounded, rounded)
    clamped = widened_box(rounded, rounded, clamp=box)
    assert unclamped[0] > box[0]  # what went wrong before
    assert clamped[0] == box[0] and clamped[1] == box[1]
