"""Plan tables: export, read back, check, and follow (ballscrew_opt.plan_io)."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math

import numpy as np
import pytest
from conftest import ROOT

from ballscrew_opt import load_problem
from ballscrew_opt.errors import SpecError
from ballscrew_opt.plan_io import (
    COLUMNS,
    ENVELOPE_TOL,
    envelope_check,
    export_plan,
    plan_table,
    problem_digest,
    read_plan,
)
from ballscrew_opt.planning.casadi_ocp import solve_casadi
from ballscrew_opt.planning.exact import BangBangTrajectory, solve_exact
from ballscrew_opt.simulation.batch import SimulationOptions
from ballscrew_opt.solving import time_optimal_plan
from ballscrew_opt.studies.simulate import build_controller, plan_trajectory, plant_set, run
from ballscrew_opt.trajectory import PiecewiseConstantJerk, SampledTrajectory, TriangularProfile

HEADER = ("t_s,position_rad,velocity_rad_s,acceleration_rad_s2,jerk_rad_s3,tau_high,tau_low,"
          "u_feedforward")
JERK_FILE = ROOT / "problems" / "choi_son_jerk_limited.toml"


@pytest.fixture(scope="module")
def jerk_problem():
    return load_problem(JERK_FILE)


@pytest.fixture(scope="module")
def exported(tmp_path_factory, paper_problem):
    folder = tmp_path_factory.mktemp("plans")
    plan = solve_exact(paper_problem).trajectory
    csv_path = export_plan(paper_problem, folder / "plan.csv", plan)
    json_path = export_plan(paper_problem, folder / "plan.json", plan)
    return csv_path, json_path


# --- writing --------------------------------------------------------------------
def test_csv_header_is_exactly_the_documented_one(exported):
    csv_path, _ = exported
    assert csv_path.read_text(encoding="utf-8").splitlines()[0] == HEADER
    assert ",".join(COLUMNS) == HEADER


def test_rows_fall_on_the_controller_samples_and_end_exactly_at_rest_at_r(paper_problem):
    ts, r = paper_problem.controller.sample_time_s, paper_problem.move.distance_rad
    plan = solve_exact(paper_problem).trajectory
    table = plan_table(paper_problem, plan)
    t = table["t_s"]
    # Rows 0 .. n-2 are k*T_s computed as the simulator computes its grid (bit for bit).
    np.testing.assert_array_equal(t[:-1], np.arange(t.size - 1) * ts)
    assert t[-1] == plan.duration_s and t[-2] < plan.duration_s <= t[-2] + ts
    assert (table["position_rad"][0], table["velocity_rad_s"][0]) == (0.0, 0.0)
    assert (table["position_rad"][-1], table["velocity_rad_s"][-1]) == (r, 0.0)


def test_tau_and_feedforward_columns_against_the_box_vertices(paper_problem):
    # Independent of Envelope's closed form: max / min of beta a + alpha v + d over the
    # box's four vertices and d = +-D, and the nominal plant's beta_hat a + alpha_hat v.
    p = paper_problem.plant
    table = plan_table(paper_problem, solve_exact(paper_problem).trajectory)
    a, v = table["acceleration_rad_s2"], table["velocity_rad_s"]
    values = [b * a + al * v + d for b, al, d in itertools.product(
        (p.beta_min, p.beta_max), (p.alpha_min, p.alpha_max),
        (-p.disturbance_max, p.disturbance_max))]
    # 1e-12 V: round-off of sums of terms up to 5 V.
    np.testing.assert_allclose(table["tau_high"], np.max(values, axis=0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(table["tau_low"], np.min(values, axis=0), rtol=0, atol=1e-12)
    nominal = (p.beta_min + p.beta_max) / 2 * a + (p.alpha_min + p.alpha_max) / 2 * v
    np.testing.assert_allclose(table["u_feedforward"], nominal, rtol=0, atol=1e-12)
    # The exact plan rides the envelope: tau_h = u_max while accelerating.
    assert table["tau_high"][0] == pytest.approx(paper_problem.input.u_max, abs=1e-12)


def test_jerk_column_is_the_derivative_of_the_acceleration(paper_problem):
    plan = solve_exact(paper_problem).trajectory
    table = plan_table(paper_problem, plan)
    t = table["t_s"]
    # Central differences away from the switch (where a jumps): error O(h^2 j'') ~ 1e-6 relative.
    h = 1e-6
    inside = (t > h) & (t < plan.duration_s - h) & (np.abs(t - plan.switch_time_s) > 2e-3)
    t_in = t[inside]
    numeric = (plan.sample(t_in + h).acceleration_rad_s2
               - plan.sample(t_in - h).acceleration_rad_s2) / (2 * h)
    np.testing.assert_allclose(table["jerk_rad_s3"][inside], numeric, rtol=1e-5)


def test_json_holds_the_columns_and_the_analytic_description(exported, paper_problem):
    _, json_path = exported
    document = json.loads(json_path.read_text(encoding="utf-8"))
    exact = solve_exact(paper_problem)
    assert list(document["columns"]) == list(COLUMNS)
    plan = document["plan"]
    assert plan["method"] == "exact" and plan["t_f_s"] == exact.t_f_s
    assert plan["switch_times_s"] == [exact.details["switch_time_s"]]
    assert [phase["name"] for phase in plan["phases"]] == ["accelerate", "brake"]
    assert plan["envelope"]["inside"] is True
    assert document["problem"]["digest_sha256"] == problem_digest(paper_problem)
    assert plan["rows"] == len(document["columns"]["t_s"])


def _check_phases_describe_the_plan(plan: dict, trajectory) -> None:
    """The phases tile [0, t_f] and each law gives the plan's own acceleration inside it."""
    phases = plan["phases"]
    assert phases and phases[0]["start_s"] == 0.0 and phases[-1]["end_s"] == trajectory.duration_s
    for before, after in itertools.pairwise(phases):
        assert before["end_s"] == after["start_s"] and before["end_s"] > before["start_s"]
    for phase in phases:
        t = np.linspace(phase["start_s"], phase["end_s"], 9)[1:-1]
        s = trajectory.sample(t)
        if phase["law"] == "v = v_max":
            np.testing.assert_allclose(s.velocity_rad_s, phase["velocity_rad_s"], rtol=1e-12)
            continue
        if "slope_per_s" in phase:  # a0 + slope (v - v0), exact plan under a curve
            law = phase["a0_rad_s2"] + phase["slope_per_s"] * (s.velocity_rad_s - phase["v0_rad_s"])
        else:  # a0 - k v, exact plan between straight edges
            law = phase["a0_rad_s2"] - phase["k_per_s"] * s.velocity_rad_s
        scale = np.max(np.abs(s.acceleration_rad_s2))
        np.testing.assert_allclose(s.acceleration_rad_s2, law, rtol=0, atol=1e-9 * scale)


CURVE_FILE = ROOT / "problems" / "table_20kg_curve.toml"


def _exported(problem, tmp_path, reverse: bool):
    """The exact plan of ``problem`` (its move reversed when asked) and its JSON export."""
    if reverse:
        problem = dataclasses.replace(problem, move=dataclasses.replace(
            problem.move, distance_rad=-problem.move.distance_rad))
    exact = solve_exact(problem)
    path = export_plan(problem, tmp_path / "plan.json", exact.trajectory)
    return exact, json.loads(path.read_text(encoding="utf-8"))["plan"]


@pytest.mark.parametrize("reverse", [False, True])
def test_exact_plan_under_a_curve_exports_its_pieces(tmp_path, reverse):
    exact, plan = _exported(load_problem(CURVE_FILE), tmp_path, reverse)
    assert plan["method"] == "exact"
    assert plan["kind"] == "piecewise bang-bang (exact, under the torque-speed curve)"
    # table_20kg_curve: the knee at 314.16 rad/s is passed on both edges, then a cruise
    # at the 366 rad/s velocity limit
    assert [p["name"] for p in plan["phases"]] == ["accelerate 1", "accelerate 2", "cruise",
                                                    "brake 1", "brake 2"]
    assert plan["switch_times_s"] == [exact.details["accelerate_end_s"],
                                      exact.details["switch_time_s"]]
    assert [p["v0_rad_s"] for p in plan["phases"] if "v0_rad_s" in p] == pytest.approx(
        [0.0, 314.16, 314.16, 0.0] if not reverse else [0.0, -314.16, -314.16, 0.0])
    assert plan["knot_times_s"] == [plan["phases"][1]["start_s"], plan["phases"][4]["start_s"]]
    _check_phases_describe_the_plan(plan, exact.trajectory)


@pytest.mark.parametrize("reverse", [False, True])
def test_exact_plan_between_straight_edges_laws_hold_both_ways(tmp_path, paper_problem, reverse):
    exact, plan = _exported(paper_problem, tmp_path, reverse)
    assert plan["phases"][0]["law"] == "a = a0 - k v"
    _check_phases_describe_the_plan(plan, exact.trajectory)


def test_export_refuses_to_overwrite_without_force(tmp_path, paper_problem):
    path = tmp_path / "plan.csv"
    path.write_text("keep me", encoding="utf-8")
    with pytest.raises(SpecError, match="exists; pass --force"):
        export_plan(paper_problem, path, solve_exact(paper_problem).trajectory)
    assert path.read_text(encoding="utf-8") == "keep me"
    export_plan(paper_problem, path, solve_exact(paper_problem).trajectory, force=True)
    assert path.read_text(encoding="utf-8").startswith(HEADER)
    with pytest.raises(SpecError, match=r"must end in \.csv or \.json"):
        export_plan(paper_problem, tmp_path / "plan.txt", solve_exact(paper_problem).trajectory)


# --- the problem digest ----------------------------------------------------------
def test_digest_ignores_title_source_and_layout_but_not_numbers(tmp_path, paper_problem):
    text = (ROOT / "problems" / "choi_son_experiment.toml").read_text(encoding="utf-8")
    other = tmp_path / "renamed.toml"
    other.write_text("# a comment\n" + text.replace("title =", "title = 'x'\n#", 1),
                     encoding="utf-8")
    digest = problem_digest(paper_problem)
    assert len(digest) == 64 and int(digest, 16) >= 0
    assert problem_digest(load_problem(other)) == digest
    changed = dataclasses.replace(
        paper_problem, plant=dataclasses.replace(paper_problem.plant, beta_min=6.9096e-4))
    assert problem_digest(changed) != digest


# --- reading back ---------------------------------------------------------------
def test_round_trip_is_exact(exported, paper_problem):
    csv_path, json_path = exported
    original = plan_table(paper_problem, solve_exact(paper_problem).trajectory)
    for path in (csv_path, json_path):
        plan = read_plan(path, paper_problem)
        assert isinstance(plan, SampledTrajectory)
        assert plan.duration_s == original["t_s"][-1]
        back = plan.sample(original["t_s"])
        np.testing.assert_array_equal(back.position_rad, original["position_rad"])
        np.testing.assert_array_equal(back.velocity_rad_s, original["velocity_rad_s"])
        np.testing.assert_array_equal(back.acceleration_rad_s2, original["acceleration_rad_s2"])


def test_round_trip_settles_as_the_time_optimal_plan(exported, paper_problem):
    csv_path, _ = exported
    plants = plant_set(paper_problem, "vertices")
    options = SimulationOptions(1.5)
    tol = 2 * math.pi / 1000 * 10
    settled = {}
    for kind in ("time-optimal", str(csv_path)):
        law = build_controller("improved-gsmc", paper_problem,
                               plan_trajectory(paper_problem, kind))
        settled[kind] = run(law, plants, options, tol).metrics.settling_time_s
    # The controller reads the reference only at k*T_s, where the table holds the
    # plan's values exactly: the settling times agree to the sample (here: exactly).
    difference = np.abs(settled["time-optimal"] - settled[str(csv_path)])
    assert np.sum(np.isfinite(settled["time-optimal"])) >= 20  # most of the 24 plants settle
    assert np.nanmax(difference) <= paper_problem.controller.sample_time_s
    np.testing.assert_array_equal(settled["time-optimal"], settled[str(csv_path)])


def test_read_without_a_problem_takes_r_from_the_last_row(exported, paper_problem):
    plan = read_plan(exported[0])
    assert plan.distance_rad == paper_problem.move.distance_rad


# --- the interpolation ---------------------------------------------------------------
def test_sampled_trajectory_reproduces_a_piecewise_cubic_sampled_at_its_knots():
    rng = np.random.default_rng(1)
    knots = np.cumsum(np.concatenate([[0.0], rng.uniform(0.5e-3, 1.5e-3, 40)]))
    jerk = rng.normal(0.0, 1e5, 40)
    cubic = PiecewiseConstantJerk(knots, jerk, 1.0)
    rows = cubic.sample(knots)
    table = SampledTrajectory(knots, rows.position_rad, rows.velocity_rad_s,
                              rows.acceleration_rad_s2, 1.0)
    fine = np.linspace(0.0, knots[-1], 4001)
    a, b = cubic.sample(fine), table.sample(fine)
    # A cubic is a quintic: the Hermite interpolant is exact up to round-off.
    np.testing.assert_allclose(b.position_rad, a.position_rad, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.velocity_rad_s, a.velocity_rad_s, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.acceleration_rad_s2, a.acceleration_rad_s2, rtol=0, atol=1e-6)
    mid = (knots[:-1] + knots[1:]) / 2
    np.testing.assert_allclose(table.jerk(mid), jerk, rtol=1e-6)


def test_sampled_trajectory_rests_outside_its_rows():
    table = SampledTrajectory([0.0, 1.0], [0.0, 2.0], [0.0, 0.0], [0.0, 0.0], 2.0)
    s = table.sample([-1.0, 0.5, 2.0])
    assert s.position_rad.tolist() == [0.0, 1.0, 2.0]  # smoothstep 10s^3-15s^4+6s^5 at 1/2
    assert s.velocity_rad_s[[0, 2]].tolist() == [0.0, 0.0]
    assert s.velocity_rad_s[1] == pytest.approx(2.0 * 30 / 16)  # x' = 2 * 30 s^2 (1-s)^2


# --- the jerk limit is never dropped ---------------------------------------------
def test_jerk_limited_problem_plans_and_exports_the_casadi_plan(tmp_path, jerk_problem):
    plan = plan_trajectory(jerk_problem, "time-optimal")
    assert isinstance(plan, PiecewiseConstantJerk)
    reference = solve_casadi(jerk_problem, 200)
    assert plan.duration_s == pytest.approx(reference.t_f_s, rel=1e-9)
    assert plan.duration_s > solve_exact(jerk_problem).t_f_s  # the limit costs time
    assert time_optimal_plan(jerk_problem) is time_optimal_plan(jerk_problem)  # cached
    path = export_plan(jerk_problem, tmp_path / "jerk.csv",
                       time_optimal_plan(jerk_problem).require().trajectory)
    data = np.genfromtxt(path, delimiter=",", names=True)
    limit = jerk_problem.limits.jerk_max_rad_s3
    # IPOPT holds the bound to its relative bound_relax_factor (1e-8); 1e-7 leaves room.
    assert np.max(np.abs(data["jerk_rad_s3"])) <= limit * (1 + 1e-7)
    # ... and the acceleration column is continuous: steps of at most jmax * T_s.
    steps = np.abs(np.diff(data["acceleration_rad_s2"])) / np.diff(data["t_s"])
    assert np.max(steps) <= limit * (1 + 1e-7)
    assert data["acceleration_rad_s2"][0] == 0.0
    back = read_plan(path, jerk_problem)
    assert back.duration_s == plan.duration_s


def test_paper_problem_plans_the_exact_move(paper_problem):
    assert isinstance(plan_trajectory(paper_problem, "time-optimal"), BangBangTrajectory)


# --- the envelope check ------------------------------------------------------------
def test_envelope_check_inside_and_outside(paper_problem):
    exact = envelope_check(paper_problem, solve_exact(paper_problem).trajectory)
    assert exact["inside"] and abs(exact["max_violation"]) <= ENVELOPE_TOL
    # The paper's profile squeezed to 90 % of t_min needs more than u_max at the end of
    # its acceleration: tau_h = beta_max a + alpha_max v + D at a = 4r/tf^2, v ~ 2r/tf.
    r, p = paper_problem.move.distance_rad, paper_problem.plant
    tf = 0.9 * 0.6787075253599076
    fast = TriangularProfile(r, tf)
    check = envelope_check(paper_problem, fast)
    ts = paper_problem.controller.sample_time_s
    t_last = np.floor(tf / 2 / ts) * ts  # the last sample before the switch
    expected = (p.beta_max * 4 * r / tf**2 + p.alpha_max * 4 * r / tf**2 * t_last
                + p.disturbance_max - paper_problem.input.u_max)
    assert not check["inside"]
    assert check["max_violation"] == pytest.approx(expected, rel=1e-9)


# --- bounded work: long plans (issue 19 item 1) -------------------------------------------
def _both_checks(problem, plan, monkeypatch):
    """envelope_check one sample at a time, and phase by phase (as for a plan too long)."""
    import ballscrew_opt.plan_io as plan_io

    sampled = envelope_check(problem, plan)
    monkeypatch.setattr(plan_io, "MAX_CHECK_SAMPLES", 0)
    phases = envelope_check(problem, plan)
    assert (sampled["evaluated"], phases["evaluated"]) == ("samples", "phase ends")
    return sampled, phases


def test_the_phase_ends_bound_the_squeezed_profile_exactly(paper_problem, monkeypatch):
    # the triangular profile at 90 % of t_min: a = 4r/tf^2 held to the switch at tf/2, where
    # tau_h = beta_max a + alpha_max a tf/2 + D is largest (continuous time: the bound);
    # the samples stop up to T_s before it, alpha_max a T_s = 0.012 V lower at most
    r, p = paper_problem.move.distance_rad, paper_problem.plant
    tf = 0.9 * 0.6787075253599076
    a = 4 * r / tf**2
    sampled, phases = _both_checks(paper_problem, TriangularProfile(r, tf), monkeypatch)
    expected = (p.beta_max * a + p.alpha_max * a * tf / 2 + p.disturbance_max
                - paper_problem.input.u_max)
    assert phases["max_violation"] == pytest.approx(expected, rel=1e-12)
    assert phases["worst_time_s"] == pytest.approx(tf / 2, rel=1e-12)
    slack = p.alpha_max * a * paper_problem.controller.sample_time_s
    assert 0 <= phases["max_violation"] - sampled["max_violation"] <= slack


@pytest.mark.parametrize("name", ["choi_son_experiment.toml", "table_20kg_curve.toml",
                                  "choi_son_dry_friction.toml", "vertical_z_axis.toml"])
def test_the_phase_ends_bound_every_sample_of_the_exact_plan(name, monkeypatch):
    # straight edges, a torque-speed curve, dry friction, a constant load: the exact plan
    # rides the envelope's edge, so both checks are 0 up to round-off (1e-15 V here)
    problem = load_problem(ROOT / "problems" / name)
    sampled, phases = _both_checks(problem, plan_trajectory(problem, "time-optimal"),
                                   monkeypatch)
    assert phases["max_violation"] >= sampled["max_violation"] - 1e-12
    assert abs(phases["max_violation"]) <= ENVELOPE_TOL and phases["inside"]


def test_the_phase_ends_bound_a_plan_whose_velocity_changes_sign(monkeypatch):
    # constant accelerations +A, -A (through v = 0 at 0.4 s: the dry friction flips), +A;
    # each phase is a straight segment in (a, v), so the bound is at most alpha_max A T_s
    # above the samples' largest violation and never below it
    from ballscrew_opt.trajectory import PiecewiseConstantAcceleration

    problem = load_problem(ROOT / "problems" / "choi_son_dry_friction.toml")
    A = 100.0
    plan = PiecewiseConstantAcceleration([0.0, 0.2, 0.6, 0.8], [A, -A, A], 4.0)
    sampled, phases = _both_checks(problem, plan, monkeypatch)
    slack = problem.plant.alpha_max * A * problem.controller.sample_time_s
    assert 0 <= phases["max_violation"] - sampled["max_violation"] <= slack + 1e-12


def test_a_plan_too_long_to_check_is_one_line(paper_problem):
    # a jerk plan has no straight phases: beyond MAX_CHECK_SAMPLES it is refused
    plan = PiecewiseConstantJerk([0.0, 2e4, 6e4, 8e4], [1e-9, -1e-9, 1e-9], 1.0)
    with pytest.raises(SpecError, match=r"samples to check, above the cap of 1e\+07"):
        envelope_check(paper_problem, plan)


def test_plan_table_refuses_more_rows_than_a_plan_file_reads_back(paper_problem, exported):
    from ballscrew_opt.plan_io import MAX_PLAN_FILE_BYTES, MAX_PLAN_ROWS, MAX_ROW_BYTES

    r, ts = paper_problem.move.distance_rad, paper_problem.controller.sample_time_s
    with pytest.raises(SpecError, match=r"--export: .* rows, above the cap of 261887"):
        plan_table(paper_problem, TriangularProfile(r, (MAX_PLAN_ROWS + 1) * ts),
                   option="--export")
    # the row model covers the written files (rows of 8 numbers: ~150 B in JSON)
    rows = plan_table(paper_problem, solve_exact(paper_problem).trajectory)["t_s"].size
    for path in exported:
        assert path.stat().st_size <= (64 << 10) + rows * MAX_ROW_BYTES
    assert (MAX_PLAN_ROWS + 1) * MAX_ROW_BYTES + (64 << 10) <= MAX_PLAN_FILE_BYTES


# --- bad tables: one rule each ---------------------------------------------------------
REQUIRED = tuple(HEADER.split(",")[:4])


def _csv(rows, header=REQUIRED):
    return ",".join(header) + "\n" + "".join(",".join(str(v) for v in row) + "\n"
                                             for row in rows)


R = 62.83185307179586
GOOD = [[0.0, 0.0, 0.0, 0.0], [0.5, R / 2, R * 2.0, 0.0], [1.0, R, 0.0, 0.0]]


def _good(change):
    rows = [list(row) for row in GOOD]
    change(rows)
    return _csv(rows)


def _set(i, j, value):
    def change(rows):
        rows[i][j] = value
    return change


def _consistent_triangle():
    # a = +-4r, v = 4r t then 4r (1 - t), x matching: a table that passes every rule.
    t = np.linspace(0.0, 1.0, 201)
    plan = TriangularProfile(R, 1.0)
    s = plan.sample(t)
    return np.column_stack([t, s.position_rad, s.velocity_rad_s, s.acceleration_rad_s2])


BAD_TABLES = [
    ("missing column", _csv([[0, 0, 0]], ["t_s", "position_rad", "velocity_rad_s"]),
     "column acceleration_rad_s2 is missing"),
    ("unknown column", _csv([[0, 0, 0, 0, 1]], [*HEADER.split(",")[:4], "jerk"]),
     "column 'jerk' is not known"),
    ("duplicate column", _csv([[0, 0, 0, 0, 0]], [*HEADER.split(",")[:4], "t_s"]),
     "column t_s appears twice"),
    ("not a number", _good(_set(1, 2, "fast")), "row 2: velocity_rad_s ('fast') must be a number"),
    ("nan", _good(_set(1, 1, "nan")), "row 2: position_rad ('nan') must be a finite number"),
    ("inf", _good(_set(1, 3, "inf")), "row 2: acceleration_rad_s2 ('inf') must be a finite"),
    ("short row", _csv([[0, 0, 0, 0], [1, R, 0]]), "row 2: has 3 values; the header has 4"),
    ("one row", _csv([[0, 0, 0, 0]]), "has 1 row; a plan needs at least 2"),
    ("no rows", _csv([]), "has 0 rows; a plan needs at least 2"),
    ("empty file", "", "is empty"),
    ("late start", _good(_set(0, 0, 0.001)), "row 1: t_s (0.001) must be 0"),
    ("time goes back", _good(_set(2, 0, 0.5)), "row 3: t_s (0.5) must be greater than row 2's"),
    ("moving start", _good(_set(0, 2, 3.2)),
     "row 1: velocity_rad_s (3.2) must be 0 at the start"),
    ("offset start", _good(_set(0, 1, 0.1)), "row 1: position_rad (0.1) must be 0 at the start"),
    ("short move", _good(_set(2, 1, 60.0)), "row 3: position_rad (60.0) must be r = "),
    ("moving end", _good(_set(2, 2, 1.0)), "row 3: velocity_rad_s (1.0) must be 0 at the end"),
]


@pytest.mark.parametrize("case, text, fragment", BAD_TABLES, ids=[c[0] for c in BAD_TABLES])
def test_bad_csv_is_one_line_naming_row_and_rule(tmp_path, paper_problem, case, text, fragment):
    path = tmp_path / "plan.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SpecError) as info:
        read_plan(path, paper_problem)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"plan file {str(path)!r}: ")
    assert fragment in message, message


def test_consistent_table_passes_and_a_column_in_rpm_does_not(tmp_path, paper_problem):
    table = _consistent_triangle()
    path = tmp_path / "plan.csv"
    path.write_text(_csv(table.tolist()), encoding="utf-8")
    assert read_plan(path, paper_problem).duration_s == 1.0
    table[:, 2] *= 60 / (2 * math.pi)  # velocity in rpm
    path.write_text(_csv(table.tolist()), encoding="utf-8")
    with pytest.raises(SpecError, match=r"row \d+: position_rad \(.*\) must match row 1's plus "
                                        r"the integral of velocity_rad_s"):
        read_plan(path, paper_problem)
    table[:, 2] *= 2 * math.pi / 60
    table[:, 3] *= 2  # acceleration twice what the velocities say
    path.write_text(_csv(table.tolist()), encoding="utf-8")
    with pytest.raises(SpecError, match=r"row \d+: velocity_rad_s .* integral of acceleration"):
        read_plan(path, paper_problem)


BAD_JSON = [
    ("not json", "{", "not valid JSON"),
    ("no columns", json.dumps({"plan": {}}), 'must be a JSON object with "columns"'),
    ("ragged", json.dumps({"columns": {"t_s": [0, 1], "position_rad": [0, R],
                                       "velocity_rad_s": [0], "acceleration_rad_s2": [0, 0]}}),
     "column velocity_rad_s has 1 rows; t_s has 2"),
    ("null", json.dumps({"columns": {"t_s": [0, 1], "position_rad": [0, None],
                                     "velocity_rad_s": [0, 0], "acceleration_rad_s2": [0, 0]}}),
     "row 2: position_rad (None) must be a number"),
    ("not a list", json.dumps({"columns": {"t_s": 0, "position_rad": [0],
                                           "velocity_rad_s": [0], "acceleration_rad_s2": [0]}}),
     "column t_s must be a list of numbers"),
]


@pytest.mark.parametrize("case, text, fragment", BAD_JSON, ids=[c[0] for c in BAD_JSON])
def test_bad_json_is_one_line(tmp_path, paper_problem, case, text, fragment):
    path = tmp_path / "plan.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SpecError) as info:
        read_plan(path, paper_problem)
    assert "\n" not in str(info.value) and fragment in str(info.value), str(info.value)


def test_missing_file_and_wrong_suffix(tmp_path, paper_problem):
    with pytest.raises(SpecError, match="plan file does not exist"):
        read_plan(tmp_path / "absent.csv", paper_problem)
    with pytest.raises(SpecError, match=r"must end in \.csv or \.json"):
        read_plan(tmp_path / "plan.txt", paper_problem)
