"""Start-up (issue 13, item 6): what `bsopt --help` and `bsopt solve -m exact` import.

The time itself is measured in benchmarks/ (benchmarks/bench_startup.py), never
asserted here; these tests pin its causes, which a careless top-level import
brings back: numpy (~60 ms), rich.markdown with markdown_it (~40 ms, typer's
rich help), the heavy solvers and plotting.

A command that runs imports numpy and typer's pydantic conversion of option values
(~0.1 s together): that is the price of no start-up shims (issue 17, item 7 -- the
deferred-numpy module broke ``np.random`` in `bsopt adapt --plants monte-carlo`, and
the pydantic bypass sat on typer's private internals). `bsopt solve -m exact` stays
within its 0.35 s target with them (benchmarks/).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.conftest import ROOT

_PROBE = """
import json, sys
sys.argv = {argv!r}
try:
    import bsopt.app
    bsopt.app.main()
except SystemExit:
    pass
loaded = sorted(name for name in sys.modules
                if name.split(".")[0] in {heavy!r} or name in {heavy!r})
print(json.dumps(loaded), file=sys.stderr)
"""


def _imported(argv: list[str], heavy: set[str]) -> list[str]:
    code = _PROBE.format(argv=["bsopt", *argv], heavy=sorted(heavy))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=120)
    return json.loads(out.stderr.strip().splitlines()[-1])


@pytest.mark.parametrize("argv", [["--help"], ["simulate", "--help"], ["table1", "--help"]])
def test_help_imports_no_numpy_no_solver_no_markdown(argv):
    heavy = {"numpy", "casadi", "cvxpy", "scipy", "matplotlib", "rich.markdown", "markdown_it"}
    if argv == ["--help"]:
        # typer parses a command's options with pydantic; the bare --help parses none
        heavy |= {"pydantic", "ballscrew_opt.api", "ballscrew_opt.problem_io"}
    assert _imported(argv, heavy) == []


def test_exact_solve_imports_no_solver_no_plotting_no_scipy():
    # numpy and pydantic (typer's option conversion) are imported; the solvers,
    # scipy, plotting and the rich help are not
    heavy = {"casadi", "cvxpy", "scipy", "matplotlib", "rich.markdown", "markdown_it"}
    assert _imported(["solve", "-m", "exact"], heavy) == []


def test_no_module_replaced_at_start_up():
    # the CLI puts no stand-in for a library into sys.modules (issue 17, item 7)
    code = """
import sys
import bsopt.app
print(sorted(name for name, module in sys.modules.items()
             if module is not None and type(module) is not type(sys)
             and name.split(".")[0] in {"numpy", "scipy", "bsopt", "ballscrew_opt"}))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["[]"]


def test_json_of_numpy_values_still_converts():
    # jsonout no longer imports numpy itself; values made by numpy still convert
    import numpy as np

    from ballscrew_opt.jsonout import dumps

    text = dumps({"a": np.float64(1.5), "b": np.array([1.0, np.nan]), "c": np.int64(3),
                  "d": np.bool_(True), "e": float("inf")})
    assert json.loads(text) == {"a": 1.5, "b": [1.0, None], "c": 3, "d": True, "e": None}


def test_help_shows_flags_without_a_value_and_the_slope_defaults():
    from typer.testing import CliRunner

    from bsopt.app import app

    result = CliRunner().invoke(app, ["simulate", "--help"], env={"COLUMNS": "80"})
    assert result.exit_code == 0
    text = " ".join(result.stdout.split())
    assert "<bool>" not in result.stdout
    for flag in ("--json", "--force", "--no-limit"):
        line = next(line for line in result.stdout.splitlines() if line.strip().startswith(flag))
        assert line.split()[0] == flag and "<" not in line.split()[1], line
    assert "controller.c (7.3787 for the paper's rig)" in text
    assert "controller.reaching_margin (0 for the paper's rig)" in text
    assert "controller.boundary_layer_rad_s (0 for the paper's rig)" in text
    assert max(len(line) for line in result.stdout.splitlines()) <= 80
