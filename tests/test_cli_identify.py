"""`bsopt simulate --log` -> `bsopt identify`: round trip, --write, bad logs, a dishonest log."""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest
from typer.testing import CliRunner

from ballscrew_opt import load_problem
from ballscrew_opt.identification.log import log_from_history, log_text
from bsopt.app import app
from tests.conftest import ROOT

runner = CliRunner()
PROBLEM = str(ROOT / "problems" / "choi_son_experiment.toml")
TRUE = (2.0e-3, 1.0e-2)
TUNED = ["--trajectory", "time-optimal", "--c", "81.8", "--eta", "0.0125", "--phi", "1.96",
         "--plan-margin", "0.183"]


def _log(tmp_path, disturbance="sinusoid"):
    path = tmp_path / "move.csv"
    result = runner.invoke(app, ["simulate", PROBLEM, *TUNED, "--beta", str(TRUE[0]),
                                 "--alpha", str(TRUE[1]), "--disturbance", disturbance,
                                 "--log", str(path)])
    assert result.exit_code == 0, result.stderr
    return path


def test_round_trip_simulate_log_identify(tmp_path):
    path = _log(tmp_path)
    text = path.read_text()
    assert "# sample_time_s = 0.000905" in text and "# problem_digest = " in text
    assert "t_s,position_counts,input_applied" in text
    result = runner.invoke(app, ["identify", PROBLEM, str(path), "--json"])
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    box = data["box"]
    assert data["consistent"] is True
    assert box["beta_min"] <= TRUE[0] <= box["beta_max"]
    assert box["alpha_min"] <= TRUE[1] <= box["alpha_max"]
    # one move narrows both intervals by more than 90 % (measured: 98.4 %, 98.6 %; 98.5 %
    # for beta when the from-rest rows assumed a start on a count edge)
    assert data["narrowed_percent"]["beta"] > 90 and data["narrowed_percent"]["alpha"] > 90
    assert data["prior"]["beta_min"] == 6.9095e-4


def test_write_gives_a_problem_with_the_box_and_refuses_to_overwrite(tmp_path):
    path = _log(tmp_path, "coulomb")
    out = tmp_path / "tight.toml"
    result = runner.invoke(app, ["identify", PROBLEM, str(path), "--write", str(out), "--json"])
    assert result.exit_code == 0, result.stderr
    box = json.loads(result.stdout)["box"]
    plant = tomllib.loads(out.read_text())["plant"]
    assert [plant[k] for k in ("beta_min", "beta_max", "alpha_min", "alpha_max")] == [
        box[k] for k in ("beta_min", "beta_max", "alpha_min", "alpha_max")]
    assert load_problem(out).plant.disturbance_max == 0.03
    again = runner.invoke(app, ["identify", PROBLEM, str(path), "--write", str(out)])
    assert again.exit_code == 2 and "--force" in again.stderr
    forced = runner.invoke(app, ["identify", PROBLEM, str(path), "--write", str(out), "--force"])
    assert forced.exit_code == 0, forced.stderr


def test_bad_log_is_one_line_exit_2(tmp_path):
    path = _log(tmp_path)
    lines = path.read_text().splitlines()
    lines[-1] = lines[-1].split(",")[0] + ",12,nan"
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    result = runner.invoke(app, ["identify", PROBLEM, str(bad)])
    assert result.exit_code == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert "row 1658" in result.stderr and "finite" in result.stderr
    missing = runner.invoke(app, ["identify", PROBLEM, str(tmp_path / "none.csv")])
    assert missing.exit_code == 2 and "does not exist" in missing.stderr


def test_dishonest_log_warns_and_keeps_the_prior(tmp_path):
    # a plant pushed by a constant 3 D: no plant of the box explains it under |d| <= D
    from ballscrew_opt.control.sliding import ImprovedGSMC
    from ballscrew_opt.simulation.batch import SimulationOptions, simulate_batch
    from ballscrew_opt.simulation.plant import make_plants
    from ballscrew_opt.studies.simulate import plan_trajectory

    problem = load_problem(PROBLEM)
    plan = plan_trajectory(problem, "time-optimal", 0.183)
    law = ImprovedGSMC.from_problem(problem, plan, c_per_s=81.8, reaching_margin=0.0125,
                                    boundary_layer_rad_s=1.96)
    res = simulate_batch(law, make_plants([TRUE[0]], [TRUE[1]], ["constant"], [0.09]),
                         SimulationOptions(1.5))
    log = log_from_history(res.theta_rad[:, 0], res.u_applied[:, 0], law.sample_time_s, 1000)
    path = tmp_path / "dishonest.csv"
    path.write_text(log_text(log))
    out = tmp_path / "never.toml"
    result = runner.invoke(app, ["identify", PROBLEM, str(path), "--json", "--write", str(out)])
    assert result.exit_code == 0
    data = json.loads(result.stdout)
    assert data["consistent"] is False
    assert data["box"] == data["prior"]
    assert "assumptions were violated" in result.stderr and "prior box is kept" in result.stderr
    assert not out.exists()


def test_log_needs_one_plant():
    result = runner.invoke(app, ["simulate", "--plants", "vertices", "--log", "x.csv"])
    assert result.exit_code == 2 and "--log needs a single plant" in result.stderr
    assert math.isfinite(np.float64(1.0))


def _friction_problem(tmp_path, c_min=0.05, c_max=0.3):
    """The rig with dry friction f_c in [c_min, c_max] V beside |d| <= D = 0.03 V."""
    text = (ROOT / "problems" / "choi_son_experiment.toml").read_text()
    line = "disturbance_max = 0.03"
    assert text.count(line) == 1
    path = tmp_path / "friction.toml"
    path.write_text(text.replace(line, f"{line}\ncoulomb_min = {c_min}\ncoulomb_max = {c_max}"))
    return path


@pytest.mark.parametrize("disturbance", ["none", "constant"])
def test_round_trip_with_dry_friction_gives_an_f_c_interval(tmp_path, disturbance):
    # simulate gives the nominal plant f_c = (0.05 + 0.3)/2 = 0.175 V (the simulator's
    # tanh friction, plant.py); identify must keep it and may only narrow the prior
    problem = _friction_problem(tmp_path)
    path = tmp_path / "move.csv"
    result = runner.invoke(app, ["simulate", str(problem), *TUNED[:-1], "0.3", "--beta",
                                 str(TRUE[0]), "--alpha", str(TRUE[1]), "--disturbance",
                                 disturbance, "--log", str(path)])
    assert result.exit_code == 0, result.stderr
    assert "f_c=0.175" in path.read_text()
    out = tmp_path / "tight.toml"
    result = runner.invoke(app, ["identify", str(problem), str(path), "--json",
                                 "--write", str(out)])
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    box, prior = data["box"], data["prior"]
    assert data["consistent"] is True and data["dry_friction"] is True
    assert (prior["coulomb_min"], prior["coulomb_max"]) == (0.05, 0.3)
    assert box["coulomb_min"] <= 0.175 <= box["coulomb_max"]
    assert prior["coulomb_min"] <= box["coulomb_min"] and box["coulomb_max"] <= prior["coulomb_max"]
    # measured: the band narrows by 32 % (none) and 37 % (constant +D): one move cannot
    # tell f_c from a constant d (|d| <= D), so never below 2 D = 0.06 V of 0.25 V
    assert 10 < data["narrowed_percent"]["coulomb"] < 100 * (1 - 0.06 / 0.25) + 1e-9
    assert box["beta_min"] <= TRUE[0] <= box["beta_max"]
    assert box["alpha_min"] <= TRUE[1] <= box["alpha_max"]
    assert data["narrowed_percent"]["beta"] > 90 and data["narrowed_percent"]["alpha"] > 85
    plant = load_problem(out).plant
    assert (plant.coulomb_min, plant.coulomb_max) == (box["coulomb_min"], box["coulomb_max"])
    assert plant.disturbance_max == 0.03  # d alone: the friction is its own term now
    table = runner.invoke(app, ["identify", str(problem), str(path)], env={"COLUMNS": "80"})
    assert table.exit_code == 0 and "coulomb_max" in table.stdout
    assert "…" not in table.stdout


def test_friction_above_its_bound_warns_and_keeps_the_prior(tmp_path):
    # the log's plant has f_c = 0.175 V, the problem claims f_c <= 0.02 and |d| <= 0.01:
    # 0.145 V of friction unexplained, the set is empty and nothing is narrowed
    problem = _friction_problem(tmp_path)
    path = tmp_path / "move.csv"
    result = runner.invoke(app, ["simulate", str(problem), *TUNED[:-1], "0.3", "--log",
                                 str(path)])
    assert result.exit_code == 0, result.stderr
    claim = ROOT / "problems" / "choi_son_dry_friction.toml"
    result = runner.invoke(app, ["identify", str(claim), str(path), "--json"])
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["consistent"] is False and data["box"] == data["prior"]
    assert "f_c in [0.01, 0.02]" in result.stderr and "prior box is kept" in result.stderr


def _fine_encoder_problem(tmp_path, counts: int):
    text = (ROOT / "problems" / "choi_son_experiment.toml").read_text()
    old = "encoder_counts_per_rev = 1000 "
    assert text.count(old) == 1
    path = tmp_path / f"rig_{counts}.toml"
    path.write_text(text.replace(old, f"encoder_counts_per_rev = {counts} "))
    return str(path)


@pytest.mark.parametrize("counts", [2 ** 20, 2 ** 23])
def test_fine_encoder_log_round_trips(tmp_path, counts):
    # issue 18: the header was written with %g, 2**20 as 1.04858e+06, and identify refused
    # every log of an encoder with >= 1e6 counts/rev ("(1.04858e+06) is not the problem's
    # (1.04858e+06)"). It is now written exactly (a whole number) and read back equal.
    problem = _fine_encoder_problem(tmp_path, counts)
    path = tmp_path / "move.csv"
    result = runner.invoke(app, ["simulate", problem, *TUNED, "--beta", str(TRUE[0]),
                                 "--alpha", str(TRUE[1]), "--disturbance", "constant",
                                 "--log", str(path)])
    assert result.exit_code == 0, result.stderr
    assert f"# encoder_counts_per_rev = {counts}\n" in path.read_text()
    result = runner.invoke(app, ["identify", problem, str(path), "--json"])
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    box = data["box"]
    assert data["consistent"] is True and data["warnings"] == []
    assert box["beta_min"] <= TRUE[0] <= box["beta_max"]
    assert box["alpha_min"] <= TRUE[1] <= box["alpha_max"]
    # a finer encoder narrows at least as much as the rig's 1000 counts (> 90 % here)
    assert data["narrowed_percent"]["beta"] > 90 and data["narrowed_percent"]["alpha"] > 90
    # and against a problem with another encoder the message names both exactly
    other = _fine_encoder_problem(tmp_path, counts + 1)
    wrong = runner.invoke(app, ["identify", other, str(path)])
    assert wrong.exit_code == 2
    assert f"({counts}) is not the problem's `rig.encoder_counts_per_rev` ({counts + 1})" \
        in wrong.stderr


def test_log_with_a_rounded_legacy_encoder_header_is_still_read(tmp_path):
    # a log written before the fix (%g: 1.04858e+06) is read against a problem whose encoder
    # it is, rounded to 6 digits, with a warning; without the problem's encoder it is
    # refused (the header alone does not say which encoder it was)
    counts = 2 ** 20
    problem = _fine_encoder_problem(tmp_path, counts)
    path = tmp_path / "move.csv"
    result = runner.invoke(app, ["simulate", problem, *TUNED, "--beta", str(TRUE[0]),
                                 "--alpha", str(TRUE[1]), "--log", str(path)])
    assert result.exit_code == 0, result.stderr
    legacy = tmp_path / "legacy.csv"
    legacy.write_text(path.read_text().replace(f"encoder_counts_per_rev = {counts}",
                                               "encoder_counts_per_rev = 1.04858e+06"))
    result = runner.invoke(app, ["identify", problem, str(legacy), "--json"])
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["consistent"] is True
    assert any("rounded to 6 digits" in w for w in data["warnings"])
    assert data["box"]["beta_min"] <= TRUE[0] <= data["box"]["beta_max"]
    # another encoder that rounds differently is still refused
    other = _fine_encoder_problem(tmp_path, 2 ** 23)
    wrong = runner.invoke(app, ["identify", other, str(legacy)])
    assert wrong.exit_code == 2 and "is not the problem's" in wrong.stderr
    bare = tmp_path / "no_encoder.toml"
    bare.write_text("\n".join(line for line in (ROOT / "problems" / "choi_son_experiment.toml")
                              .read_text().splitlines()
                              if not line.startswith("encoder_counts_per_rev")) + "\n")
    refused = runner.invoke(app, ["identify", str(bare), str(legacy)])
    assert refused.exit_code == 2 and "may be rounded to 6 digits" in refused.stderr
    exact = runner.invoke(app, ["identify", str(bare), str(path), "--json"])  # the new header
    assert exact.exit_code == 0, exact.stderr
    assert json.loads(exact.stdout)["consistent"] is True
