"""Controller tuning (`ballscrew_opt.studies.tune`, `bsopt tune`; docs/tuning.md)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from ballscrew_opt import load_problem
from ballscrew_opt.control.sliding import ImprovedGSMC
from ballscrew_opt.errors import SpecError
from ballscrew_opt.simulation.batch import SimulationOptions, simulate_batch
from ballscrew_opt.studies.simulate import (
    Setting,
    default_tolerance_rad,
    plan_trajectory,
    plant_set,
)
from ballscrew_opt.studies.tune import (
    default_horizon_s,
    sample_grid,
    score_runs,
    settings_controller,
    simulate_setting,
    tile_plants,
    tune,
)
from bsopt.app import app

runner = CliRunner()

#: docs/simulation.md: eta = 0.1 V, phi = 2 rad/s, c = 30 1/s, plan margin 0.2 V.
DOCUMENTED = Setting(reaching_margin=0.1, boundary_layer_rad_s=2.0, c_per_s=30.0, plan_margin=0.2)
DOCUMENTED_WORST_S = 0.4326

#: A torque-input axis of another scale (N m, kg m^2; a 20 kg table on a 10 mm lead,
#: 0.2 m move, 1 ms drive period) without [controller]: the defaults are its baseline.
TABLE_AXIS = """
title = "torque axis, 0.2 m"
[move]
distance_rad = 125.66370614359172
[plant]
beta_min = 1.2e-4
beta_max = 1.5e-4
alpha_min = 2.0e-4
alpha_max = 6.0e-4
disturbance_max = 0.05
[input]
u_min = -1.9
u_max = 1.9
[limits]
velocity_max_rad_s = 500.0
[rig]
encoder_counts_per_rev = 4000
"""


@pytest.fixture(scope="module")
def rig_result(paper_problem):
    return tune(paper_problem)


# --- the batched law -----------------------------------------------------------------
def test_settings_batch_is_the_single_controller_plant_for_plant(paper_problem):
    # Three settings (two plans) in one batch: every plant's history must be the one
    # ImprovedGSMC gives it alone: the same law with its parameters per plant, so to
    # 1e-9 (rad, and relative on the inputs), far below an encoder count or a D/A
    # step; the loops here (phi >= 1 rad/s) do not chatter. The random-disturbance
    # plants are left out: their draws depend on the batch size.
    p = paper_problem
    vertices = plant_set(p, "vertices")
    plants = vertices.subset([i for i, k in enumerate(vertices.kind) if k != "random"])
    settings = [Setting(0.1, 2.0, 30.0, 0.2), Setting(0.05, 1.0, 60.0, 0.1),
                Setting(0.2, 4.0, 15.0, 0.2)]
    plans = {m: plan_trajectory(p, "time-optimal", m) for m in (0.1, 0.2)}
    options = SimulationOptions(0.5)
    t_grid = sample_grid(p.controller.sample_time_s, options.horizon_s)
    law = settings_controller(p, settings, plans, t_grid, plants.size)
    assert law.c_per_s.shape == (3 * plants.size,)
    batch = simulate_batch(law, tile_plants(plants, len(settings)), options)
    n = plants.size
    for j, s in enumerate(settings):
        alone = simulate_batch(ImprovedGSMC.from_problem(
            p, plans[s.plan_margin], c_per_s=s.c_per_s, reaching_margin=s.reaching_margin,
            boundary_layer_rad_s=s.boundary_layer_rad_s), plants, options)
        cols = slice(j * n, (j + 1) * n)
        np.testing.assert_allclose(batch.theta_rad[:, cols], alone.theta_rad, rtol=0,
                                   atol=1e-9)
        np.testing.assert_allclose(batch.u_requested[:, cols], alone.u_requested, rtol=1e-9,
                                   atol=1e-12)


def test_per_plant_parameters_are_checked(paper_problem):
    p = paper_problem
    plan = plan_trajectory(p, "time-optimal", 0.0)
    with pytest.raises(SpecError, match="per-plant parameters differ in length"):
        ImprovedGSMC.from_problem(p, plan, c_per_s=np.array([30.0, 40.0]),
                                  reaching_margin=np.array([0.1, 0.1, 0.1]))
    with pytest.raises(SpecError, match="boundary_layer_rad_s"):
        ImprovedGSMC.from_problem(p, plan, boundary_layer_rad_s=np.array([1.0, -1.0]))
    law = ImprovedGSMC.from_problem(p, plan, forcing_table=(np.zeros((10, 2)),
                                                            np.zeros((10, 2))))
    with pytest.raises(SpecError, match="forcing_table` and the sample grid"):
        law.reference_table(np.zeros(11))


# --- scoring ---------------------------------------------------------------------------
def test_score_counts_never_settled_and_requests_beyond_the_limits():
    s = DOCUMENTED
    u = np.array([[4.0, -3.0], [5.0, -5.0]])  # exactly at the limits: admissible
    ok = score_runs(s, np.array([0.41, 0.43]), u, -5.0, 5.0, 0.42)
    assert ok.admissible and ok.worst_settling_s == 0.43 and ok.median_settling_s == 0.42
    assert ok.max_abs_input == 5.0 and ok.excess_input == 0.0
    never = score_runs(s, np.array([0.41, np.nan]), u, -5.0, 5.0, 0.42)
    assert not never.admissible and never.never_settled == 1
    assert never.worst_settling_s == math.inf
    over = score_runs(s, np.array([0.41, 0.43]), u - 0.01, -5.0, 5.0, 0.42)
    assert not over.admissible and over.excess_input == pytest.approx(0.01)
    assert not over.within_limits and never.within_limits
    diverged = score_runs(s, np.array([0.41, 0.43]), np.array([[np.nan, 0.0]]), -5.0, 5.0, 0.4)
    assert not diverged.admissible and diverged.excess_input == math.inf
    # Ranking: admissible first, then by worst settling.
    assert sorted([over, never, ok], key=lambda x: x.key())[0] is ok


def test_default_horizon_is_simulates_unless_the_plan_is_long():
    assert default_horizon_s(0.4148) == 1.5  # the rig: bsopt simulate's default
    assert default_horizon_s(0.6697) == 2.1  # 3 x 0.6697 = 2.009, rounded up to 2 digits
    assert default_horizon_s(40.1) == 130.0


def test_library_errors_name_the_parameter(paper_problem):
    with pytest.raises(SpecError, match=r"`keep` \(0\) must be a whole number >= 1"):
        tune(paper_problem, keep=0)
    with pytest.raises(SpecError, match=r"`tolerance_rad` \(-1.0\) must be a finite"):
        tune(paper_problem, tolerance_rad=-1.0)


# --- the paper's rig -----------------------------------------------------------------
@pytest.mark.slow
def test_rig_is_at_least_as_good_as_the_documented_setting(rig_result, paper_problem):
    p = paper_problem
    plants = plant_set(p, "vertices")
    documented = simulate_setting(p, DOCUMENTED, plants, SimulationOptions(1.5),
                                  default_tolerance_rad(p))
    # The documented number, to half a sample (Ts = 0.905 ms; settling is sampled).
    assert documented.worst_settling_s == pytest.approx(DOCUMENTED_WORST_S, abs=4.6e-4)
    best = rig_result.best
    assert best.admissible and best.never_settled == 0
    assert best.worst_settling_s <= documented.worst_settling_s
    assert best.max_abs_input <= 5.0
    # The paper's own setting (eta = 0, phi = 0, no margin): 3 vertex plants never settle
    # and the request leaves +-5 V (docs/simulation.md, item 7).
    assert rig_result.baseline.never_settled == 3 and not rig_result.baseline.admissible
    # Search ranges relative to the rig: margins in V of the 10 V range, c over t_f.
    t_f = plan_trajectory(p, "time-optimal", 0.0).duration_s
    assert rig_result.search["plan_margin"] == [0.05, 0.1, 0.2, 0.4]
    assert rig_result.search["c_per_s"][0] == pytest.approx(6.0 / t_f, rel=5e-3)
    assert rig_result.horizon_s == 1.5 and rig_result.n_plants == 24


@pytest.mark.slow
def test_written_file_gives_the_same_worst_settling(rig_result, tmp_path, monkeypatch):
    # The CLI's --json and --write on the tuned result (the search itself is the
    # fixture's: the CLI's tune() is replaced so it does not run twice).
    monkeypatch.setattr("ballscrew_opt.studies.tune.tune", lambda problem, **kw: rig_result)
    out = tmp_path / "tuned.toml"
    result = runner.invoke(app, ["tune", "--json", "--write", str(out)])
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    for key in ("c_per_s", "reaching_margin", "boundary_layer_rad_s", "plan_margin",
                "worst_settling_s", "max_abs_input", "never_settled", "baseline",
                "settings_evaluated"):
        assert key in data
    assert data["written"] == str(out) and data["never_settled"] == 0
    assert data["baseline"]["worst_settling_s"] is None  # never: null, not a number
    assert data["settings_evaluated"] > 100
    problem = load_problem(out)
    assert problem.controller.c == data["c_per_s"]
    assert problem.controller.reaching_margin == data["reaching_margin"]
    assert problem.controller.boundary_layer_rad_s == data["boundary_layer_rad_s"]
    assert problem.input.feedback_margin == data["plan_margin"]
    assert problem.plant == load_problem().plant
    sim = runner.invoke(app, ["simulate", str(out), "--plants", "vertices", "--trajectory",
                              "time-optimal", "--json"])
    assert sim.exit_code == 0, sim.stderr
    summary = json.loads(sim.stdout)["summary"]
    assert summary["settling_time_s"]["worst"] == data["worst_settling_s"]
    assert summary["settling_time_s"]["never"] == 0
    assert summary["max_abs_u_requested"]["worst"] == pytest.approx(data["max_abs_input"],
                                                                    rel=1e-12)
    text = out.read_text(encoding="utf-8")
    assert "feedback_margin" in text and "plan margin" in text
    assert text.startswith("# Copy of choi_son_experiment.toml:")  # its name, not a path

    # An existing file is kept without --force and replaced with it.
    out.write_text("keep me", encoding="utf-8")
    again = runner.invoke(app, ["tune", "--write", str(out)])
    assert again.exit_code == 2
    assert again.stderr.strip().splitlines() == [
        f"bsopt: error: --write {str(out)!r} exists; pass --force to replace it"]
    assert out.read_text(encoding="utf-8") == "keep me"
    forced = runner.invoke(app, ["tune", "--write", str(out), "--force"])
    assert forced.exit_code == 0, forced.stderr
    assert load_problem(out).controller.c == data["c_per_s"]


@pytest.mark.slow
def test_json_is_the_results_to_dict(rig_result, monkeypatch):
    from ballscrew_opt.jsonout import dumps

    monkeypatch.setattr("ballscrew_opt.studies.tune.tune", lambda problem, **kw: rig_result)
    result = runner.invoke(app, ["tune", "--json"])
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout) == json.loads(dumps(rig_result.to_dict()))


@pytest.mark.slow
def test_table_fits_80_columns(rig_result, monkeypatch):
    monkeypatch.setattr("ballscrew_opt.studies.tune.tune", lambda problem, **kw: rig_result)
    result = runner.invoke(app, ["tune"], env={"COLUMNS": "80"})
    assert result.exit_code == 0, result.stderr
    assert result.stderr == ""  # no progress bar when stderr is not a terminal
    lines = result.stdout.splitlines()
    assert max(len(line) for line in lines[:-1]) <= 80  # the last line: a command to copy
    assert "…" not in result.stdout
    best = rig_result.best
    assert f"{best.worst_settling_s:.6g}" in result.stdout
    assert f"c = {best.setting.c_per_s!r}" in result.stdout
    assert "never" in result.stdout  # the paper's own setting
    assert lines[-1].startswith("bsopt simulate --plants vertices --trajectory time-optimal")


@pytest.mark.slow
def test_no_admissible_setting_is_exit_3_and_nothing_written(rig_result, tmp_path,
                                                             monkeypatch):
    failed = dataclasses.replace(rig_result, best=rig_result.baseline)
    monkeypatch.setattr("ballscrew_opt.studies.tune.tune", lambda problem, **kw: failed)
    out = tmp_path / "t.toml"
    result = runner.invoke(app, ["tune", "--write", str(out)])
    assert result.exit_code == 3
    assert result.stderr.startswith("bsopt: error: infeasible: no searched setting settles")
    assert len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--tolerance-rad", "0"], "`--tolerance-rad` (0.0) must be a finite number > 0"),
        (["--tolerance-counts", "nan"], "`--tolerance-counts` (nan) must be a finite number"),
        (["--horizon", "-1"], "`--horizon` (-1.0) must be a finite number > 0 s"),
        (["--write", "no/such/folder/t.toml"], "folder 'no/such/folder' does not exist"),
        (["--write", "tests"], "--write 'tests' is a directory"),
    ],
)
def test_bad_options_are_one_line_exit_2(args, message):
    result = runner.invoke(app, ["tune", *args])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]


# --- another axis, without [controller] ------------------------------------------------
@pytest.mark.slow
def test_other_axis_without_controller_section(tmp_path):
    source = tmp_path / "axis.toml"
    source.write_text(TABLE_AXIS, encoding="utf-8")
    problem = load_problem(source)
    assert problem.controller_defaulted
    out = tmp_path / "axis_tuned.toml"
    result = runner.invoke(app, ["tune", str(source), "--json", "--write", str(out)])
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["controller_defaulted"] and data["feasible"] and data["never_settled"] == 0
    assert data["max_abs_input"] <= 1.9
    # Ranges follow this axis: margins of its 3.8 N m range, phi of its peak speed
    # (the 500 rad/s limit), c over its own t_f.
    t_f = plan_trajectory(problem, "time-optimal", 0.0).duration_s
    assert data["search"]["plan_margin"] == [0.019, 0.038, 0.076, 0.152]
    assert data["search"]["boundary_layer_rad_s"] == [1.25, 2.5, 5.0, 10.0]
    assert data["search"]["c_per_s"][0] == pytest.approx(6.0 / t_f, rel=5e-3)
    # Not worse than the defaults: they are among the candidates.
    base = data["baseline"]["worst_settling_s"]
    assert base is None or data["worst_settling_s"] <= base
    tuned = load_problem(out)
    assert not tuned.controller_defaulted
    assert tuned.controller.sample_time_s == problem.controller.sample_time_s
    args = ["simulate", str(out), "--plants", "vertices", "--trajectory", "time-optimal",
            "--json"]
    if data["horizon_s"] != 1.5:
        args += ["--horizon", str(data["horizon_s"])]
    summary = json.loads(runner.invoke(app, args).stdout)["summary"]
    assert summary["settling_time_s"]["worst"] == data["worst_settling_s"]


def test_no_encoder_settles_into_one_percent_of_a_revolution(tmp_path):
    # docs/problem_files.md: without `rig.encoder_counts_per_rev` the band simulate and
    # tune settle into is 1 % of a revolution (the band the default phi is sized for);
    # a band asked for in counts still needs the encoder.
    from ballscrew_opt.studies.simulate import default_tolerance_rad

    source = tmp_path / "no_encoder.toml"
    source.write_text(TABLE_AXIS.replace("[rig]\nencoder_counts_per_rev = 4000\n", ""),
                      encoding="utf-8")
    # (neither an encoder nor a lead: 1 % of a revolution; with a lead it would be the
    # larger of that and 10 um of nut travel)
    assert default_tolerance_rad(load_problem(source)) == pytest.approx(0.02 * math.pi)
    result = runner.invoke(app, ["tune", str(source), "--tolerance-counts", "10"])
    assert result.exit_code == 2
    assert "rig.encoder_counts_per_rev" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    # ... and tune takes that default band (no longer an error without an encoder)
    from ballscrew_opt.studies.simulate import settling_band

    band = settling_band(load_problem(source))
    assert band.source == "default" and band.counts is None and band.metres is None
    assert band.rad == pytest.approx(0.02 * math.pi)
