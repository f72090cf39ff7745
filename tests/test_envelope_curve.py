"""Torque-speed curve and dry friction in the spec and the envelope (issue 10 items 1-3).

Bad input is one line and exit 2 (table-driven); a curve that leaves no torque to
start is infeasible, exit 3; the envelope with friction equals brute force over
the box's vertices and the friction interval's ends, with the sign of v.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import MINIMAL_TOML, vary, write_problem
from typer.testing import CliRunner

from ballscrew_opt.envelope import Envelope, SpeedCurve
from ballscrew_opt.errors import SpecError
from ballscrew_opt.problem_io import load_problem
from bsopt.app import app

runner = CliRunner()

BAD = {
    # name: (extra [input] line, extra [plant] lines, words the message must hold)
    "unsorted": ("torque_speed = [[0, 5], [200, 4], [100, 3]]", "", "speeds must increase"),
    "increasing": ("torque_speed = [[0, 4], [100, 5]]", "", "must not increase"),
    "one point": ("torque_speed = [[0, 5]]", "", "at least 2"),
    "not at zero": ("torque_speed = [[10, 5], [100, 4]]", "", "at speed 0"),
    "not finite": ("torque_speed = [[0, 5], [100, nan]]", "", "finite"),
    "not a pair": ("torque_speed = [[0, 5], [100]]", "", "pair"),
    "not numbers": ('torque_speed = [[0, 5], [100, "4"]]', "", "number"),
    "not an array": ("torque_speed = 5", "", "array"),
    "zero limit": ("torque_speed = [[0, 5], [100, 0]]", "", "must be > 0"),
    "convex corner": ("torque_speed = [[0, 5], [100, 2], [200, 1.5]]", "", "concave"),
    "negative friction": ("", "coulomb_min = -0.1", "must be >= 0"),
    "min above max": ("", "coulomb_min = 0.2\ncoulomb_max = 0.1", "must be <="),
    "friction at u_max": ("", "coulomb_max = 5.0", "must be < `input.u_max`"),
    "friction above the curve at rest": (
        "torque_speed = [[0, 2], [100, 1]]", "coulomb_max = 2.5", "torque_speed[0]"),
}


def _file(tmp_path, input_line: str, plant_lines: str):
    text = MINIMAL_TOML.replace("u_max = 5.0", "u_max = 5.0\n" + input_line)
    text = text.replace("disturbance_max = 0.03", "disturbance_max = 0.03\n" + plant_lines)
    return write_problem(tmp_path, text)


@pytest.mark.parametrize("name", list(BAD))
def test_bad_curve_or_friction_is_one_line_exit_2(tmp_path, name):
    input_line, plant_lines, words = BAD[name]
    path = _file(tmp_path, input_line, plant_lines)
    with pytest.raises(SpecError, match=words.replace("[", r"\[").replace("`", "`")):
        load_problem(path)
    result = runner.invoke(app, ["solve", str(path)])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in result.output
    assert "torque_speed" in lines[0] or "coulomb" in lines[0]


def test_good_curve_and_friction_load(tmp_path):
    path = _file(tmp_path, "torque_speed = [[0, 5], [150, 5], [400, 2.0]]",
                 "coulomb_min = 0.01\ncoulomb_max = 0.02")
    p = load_problem(path)
    assert p.input.torque_speed == ((0.0, 5.0), (150.0, 5.0), (400.0, 2.0))
    assert (p.plant.coulomb_min, p.plant.coulomb_max) == (0.01, 0.02)


def test_curve_below_what_it_takes_to_move_is_infeasible_exit_3(tmp_path):
    # L(0) = 0.04 <= D + c_max = 0.03 + 0.02: no torque to break away.
    path = _file(tmp_path, "torque_speed = [[0, 0.04], [100, 0.03]]", "coulomb_max = 0.02")
    result = runner.invoke(app, ["solve", str(path)])
    assert result.exit_code == 3, result.output
    assert "torque-speed curve leaves no torque to start" in result.output


def test_friction_that_cannot_be_overcome_with_the_margin_is_infeasible(tmp_path):
    # u_max - eta = 4.8 - ... : c_max + D = 4.9 > 5.0 - 0.2
    path = _file(tmp_path, "feedback_margin = 0.2", "coulomb_max = 4.87")
    result = runner.invoke(app, ["solve", str(path)])
    assert result.exit_code == 3, result.output
    assert "dry friction" in result.output


def _brute_force(env, a, v):
    """tau_h, tau_l by enumeration: vertices x d = +-D x f_c at both ends, with sgn(v)."""
    p = env.plant
    values = [b * a + al * v + d + f * np.sign(v) for b, al, d, f in itertools.product(
        (p.beta_min, p.beta_max), (p.alpha_min, p.alpha_max),
        (-p.disturbance_max, p.disturbance_max), (p.coulomb_min, p.coulomb_max))]
    return np.max(values, axis=0), np.min(values, axis=0)


def test_tau_with_friction_equals_brute_force(paper_problem):
    problem = vary(paper_problem, plant={"coulomb_min": 0.01, "coulomb_max": 0.04})
    env = Envelope.from_problem(problem)
    rng = np.random.default_rng(1)
    a = rng.uniform(-3000, 3000, 10_000)
    v = rng.uniform(-400, 400, 10_000)
    hi, lo = _brute_force(env, a, v)
    np.testing.assert_allclose(env.tau_high(a, v), hi, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(env.tau_low(a, v), lo, rtol=1e-13, atol=1e-13)


def test_friction_at_rest_is_breakaway_and_in_a_move_its_sign(paper_problem):
    problem = vary(paper_problem, plant={"coulomb_min": 0.01, "coulomb_max": 0.04})
    env = Envelope.from_problem(problem)
    d = problem.plant.disturbance_max
    # at rest: the static friction may oppose either push, up to c_max
    assert float(env.tau_high(0.0, 0.0)) == pytest.approx(d + 0.04, rel=1e-15)
    assert float(env.tau_low(0.0, 0.0)) == pytest.approx(-d - 0.04, rel=1e-15)
    # the first/last instant of a forward move: the limit from v > 0
    assert float(env.tau_low(0.0, 0.0, direction=1.0)) == pytest.approx(-d + 0.01, rel=1e-15)
    assert float(env.tau_high(0.0, 0.0, direction=-1.0)) == pytest.approx(d - 0.01, rel=1e-15)


def test_curve_limits_and_edges(paper_problem):
    problem = vary(paper_problem, input={"torque_speed": ((0, 5.5), (150, 5.5), (400, 2.0)),
                                         "feedback_margin": 0.2},
                   plant={"coulomb_min": 0.01, "coulomb_max": 0.02})
    env = Envelope.from_problem(problem)
    v = np.linspace(0.0, 400.0, 4001)
    # U_h = min(u_max - eta, L - eta): L - eta = 5.3 - 3.5 (v - 150)/250 above the knee
    expected = np.minimum(4.8, np.where(v <= 150, 5.3, 5.3 - 3.5 * (v - 150) / 250))
    np.testing.assert_allclose(env.upper_limit(v), expected, rtol=1e-14)
    np.testing.assert_allclose(env.lower_limit(v), -expected, rtol=1e-14)
    assert env.upper_limit(np.array([400.1]))[0] == -np.inf  # beyond the last point
    # The pieces ride the admissible set's edges (a_high and -a_low).
    acc, brk = env.edge_pieces()
    a_lo, a_hi = env.acceleration_bounds(v, direction=1.0)
    for pieces, edge in ((acc, a_hi), (brk, -a_lo)):
        for piece in pieces:
            inside = (v >= piece.v_start_rad_s) & (v <= piece.v_end_rad_s)
            rate = piece.rate_start_rad_s2 + piece.slope_per_s * (v[inside] - piece.v_start_rad_s)
            np.testing.assert_allclose(rate, edge[inside], rtol=1e-12, atol=1e-9)
    # The lines of edge_lines are the same limits (each a vertex row set).
    upper, lower = env.edge_lines()
    p = problem.plant
    bound_hi = np.min(upper[:, :1] + upper[:, 1:] * v, axis=0)
    np.testing.assert_allclose(bound_hi, expected - p.disturbance_max - p.coulomb_max,
                               rtol=1e-12, atol=1e-12)
    bound_lo = np.max(lower[:, :1] + lower[:, 1:] * v, axis=0)
    np.testing.assert_allclose(bound_lo, -expected + p.disturbance_max - p.coulomb_min,
                               rtol=1e-12, atol=1e-12)


def test_mirror_keeps_curve_and_friction(paper_problem):
    problem = vary(paper_problem, input={"torque_speed": ((0, 5.0), (300, 3.0)), "u_min": -4.0},
                   plant={"coulomb_min": 0.01, "coulomb_max": 0.02})
    env = Envelope.from_problem(problem)
    m = env.mirrored()
    a = np.array([100.0, -300.0, 50.0])
    v = np.array([50.0, -20.0, 250.0])
    np.testing.assert_allclose(m.violation(-a, -v), env.violation(a, v), rtol=1e-14)


def test_speed_curve_value_matches_interp():
    curve = SpeedCurve.from_points(((0, 5.0), (100, 4.0), (300, 1.0)), 0.25)
    for s in (0.0, 50.0, 100.0, 123.4, 300.0):
        assert curve.value(s) == pytest.approx(float(curve(s)), rel=1e-15)


def test_edge_piece_arrays_match_edge_pieces(paper_problem):
    # The vectorised pieces (for sizing) against the scalar ones, on three boxes.
    from ballscrew_opt.envelope import edge_piece_arrays
    from ballscrew_opt.spec import PlantArrays

    curves = [((0, 5.0), (150, 5.0), (400, 2.0)), ((0, 4.0), (100, 3.9), (300, 1.0)),
              ((0, 6.0), (200, 5.5), (350, 4.0))]
    envs = [Envelope.from_problem(vary(paper_problem, input={"torque_speed": c},
                                       plant={"coulomb_min": 0.01 * i, "coulomb_max": 0.02 * i}))
            for i, c in enumerate(curves)]
    p = paper_problem.plant
    box = PlantArrays(p.beta_min, p.beta_max, p.alpha_min, p.alpha_max, p.disturbance_max,
                      np.array([e.plant.coulomb_min for e in envs]),
                      np.array([e.plant.coulomb_max for e in envs]))
    acc, brk = edge_piece_arrays(box, -5.0, 5.0, [c.curve.speeds_rad_s for c in envs],
                                 [c.curve.limits for c in envs])
    v = np.linspace(0.0, 399.0, 800)
    for i, env in enumerate(envs):
        for arrays, pieces in zip((acc, brk), env.edge_pieces(), strict=True):
            for piece in pieces:
                inside = (v >= piece.v_start_rad_s) & (v <= piece.v_end_rad_s)
                want = piece.rate_start_rad_s2 + piece.slope_per_s * (
                    v[inside] - piece.v_start_rad_s)
                j = np.clip(np.searchsorted(arrays["v_start"][i], v[inside], "right") - 1, 0,
                            None)
                got = arrays["rate_start"][i][j] + arrays["slope"][i][j] * (
                    v[inside] - arrays["v_start"][i][j])
                np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)
