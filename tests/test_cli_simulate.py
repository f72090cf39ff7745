"""End-to-end `bsopt simulate`: JSON, plot, and one-line errors with exit 2."""

import json

import pytest
from typer.testing import CliRunner

from bsopt.app import app

runner = CliRunner()


def test_json_has_per_run_metrics_and_summary():
    result = runner.invoke(app, ["simulate", "--plants", "vertices", "--trajectory",
                                 "time-optimal", "--eta", "0.1", "--phi", "2", "--c", "30",
                                 "--plan-margin", "0.2", "--horizon", "1.0", "--json"])
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert len(data["runs"]) == 24
    run = data["runs"][0]
    for key in ("arrival_time_s", "settling_time_s", "max_abs_u_requested",
                "max_abs_u_applied", "beta", "alpha", "disturbance"):
        assert key in run
    worst = data["summary"]["settling_time_s"]["worst"]
    # This setting settles every vertex case before 0.45 s (docs/simulation.md: 0.4326 s).
    assert worst is not None and worst < 0.45
    assert data["summary"]["max_abs_u_applied"]["worst"] <= 5.0


def test_never_settling_is_null_not_a_number():
    # The paper's setting (eta = 0) leaves beta_min, alpha_max, d = -D stuck 35 counts short.
    result = runner.invoke(app, ["simulate", "--plants", "vertices", "--json"])
    assert result.exit_code == 0
    data = json.loads(result.stdout)
    stuck = [r for r in data["runs"] if r["label"] == "beta_min, alpha_max, d: -D"][0]
    assert stuck["settling_time_s"] is None and stuck["settled"] is False


def test_plot_writes_a_figure(tmp_path):
    out = tmp_path / "run.png"
    result = runner.invoke(app, ["simulate", "--controller", "smc", "--horizon", "0.3",
                                 "--plot", str(out)])
    assert result.exit_code == 0, result.stderr
    assert out.stat().st_size > 10_000
    assert "settling time" in result.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (["--controller", "pid"], "`--controller` ('pid') must be one of"),
        (["--tolerance-rad", "0"], "`--tolerance-rad` (0.0) must be a finite number > 0"),
        (["--tolerance-counts", "-1"], "`--tolerance-counts` (-1.0) must be a finite number > 0"),
        (["--horizon", "0"], "`--horizon` (0.0) must be a finite number > 0 s"),
        (["--horizon", "-1"], "`--horizon` (-1.0) must be a finite number > 0 s"),
        (["--plants", "monte-carlo", "--n", "0"], "`--n` (0) must be a whole number >= 1"),
        (["--plants", "monte-carlo", "--n", "2.5"], "`--n` (2.5) must be a whole number >= 1"),
        (["--plants", "everything"], "`--plants` ('everything') must be one of"),
        (["--trajectory", "fast"], "`--trajectory` ('fast') must be one of"),
        (["--eta", "-0.1"], "`--eta` (-0.1) must be a finite number >= 0"),
        (["--eta", "inf"], "`--eta` (inf) must be a finite number >= 0"),
        (["--alpha", "-1"], "`--alpha` (-1.0) must be a finite number >= 0"),
        (["--beta", "0"], "`--beta` (0.0) must be a finite number > 0"),
        (["--c", "nan"], "`--c` (nan) must be a finite number > 0"),
        (["--plants", "monte-carlo", "--n", "3", "--seed", "-1"],
         "`--seed` (-1) must be a whole number >= 0"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, message):
    result = runner.invoke(app, ["simulate", *args])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("bsopt: error: ") and message in lines[0]
