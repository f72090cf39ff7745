"""Every shipped sizing spec, written as a problem, runs the closed loop with defaults.

Issue 18's acceptance: ``bsopt size SPEC --write-problem p.toml`` and then
``simulate``, ``tune``, ``report`` and ``adapt`` on ``p.toml`` exit 0 with their
default options. Before issue 18 three of the four shipped specs failed at the
first step (the smoothed dry friction's stiff slope refused RK4's step). The
numbers are not pinned here (other tests check them); that each command runs, on
what ``size`` wrote, is the point. Slow: about 15 s per spec.
"""

from __future__ import annotations

import glob
import json

import pytest
from typer.testing import CliRunner

from bsopt.app import app

SPECS = sorted(glob.glob("problems/sizing_*.toml"))
runner = CliRunner()


def _ok(args):
    result = runner.invoke(app, [str(a) for a in args])
    assert result.exit_code == 0, (args, result.stderr)
    return result


@pytest.mark.slow
@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.split("/")[-1])
def test_written_problem_runs_every_closed_loop_command(spec, tmp_path):
    problem = tmp_path / "p.toml"
    _ok(["size", spec, "--write-problem", problem])
    simulated = json.loads(_ok(["simulate", problem, "--plants", "vertices", "--trajectory",
                                "time-optimal", "--json"]).stdout)
    assert simulated["summary"]["n_runs"] >= 24
    assert simulated["band"]["rad"] > 0 and simulated["simulation"]["substeps"] >= 2
    tuned = tmp_path / "tuned.toml"
    tune = json.loads(_ok(["tune", problem, "--write", tuned, "--json"]).stdout)
    assert tune["feasible"] is True  # every shipped spec has an admissible setting
    _ok(["report", tuned, "-o", tmp_path / "report", "--n", "20"])
    assert (tmp_path / "report" / "report.md").is_file()
    adapt = json.loads(_ok(["adapt", tuned, "--moves", "2", "--json"]).stdout)
    assert adapt["summary"]["inconsistent_logs"] == 0  # gravity is a known load, not d
