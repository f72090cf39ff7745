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


def _typer_and_plain(param):
    from typer._coercion import build_runtime_param

    from bsopt._coerce import PlainRuntimeParam

    descriptor = param.type_descriptor
    plain = PlainRuntimeParam(parameter_info=descriptor.parameter_info,
                              annotation=descriptor.annotation, descriptor=descriptor)
    return build_runtime_param(descriptor), plain


def _outcome(runtime, value, param, ctx):
    try:
        return "ok", runtime.coerce(value, param=param, ctx=ctx)
    except Exception as exc:  # the message is part of what must not change
        return type(exc).__name__, exc.format_message()


def test_plain_option_values_equal_typers_conversion(tmp_path):
    # every option of every command, fed values either path may take, against typer's
    # own (pydantic) conversion: the same value of the same type, or the same error
    import math

    import typer.main

    from bsopt.app import app

    group = typer.main.get_command(app)
    values = ["0", "7", "-3", "007", "+7", "1_000", " 7", "7.0", "1e9", "1E-3", ".5", "5.",
              "-0", "-0.0", "2.5e+3", "inf", "nan", "abc", "", "1e400", "12345678901234567890",
              "x.toml", str(tmp_path), str(tmp_path / "new.png"), "-", 3, 2.5, None]
    checked = 0
    for command in group.commands.values():
        ctx = command.make_context(command.name, [], resilient_parsing=True)
        for param in command.get_params(ctx):
            if not hasattr(param, "type_descriptor") or param.type_descriptor.annotation is bool:
                continue
            typer_runtime, plain = _typer_and_plain(param)
            multi = param.multiple or param.nargs == -1
            for value in values:
                given = (value, value) if multi and value is not None else value
                expected = _outcome(typer_runtime, given, param, ctx)
                got = _outcome(plain, given, param, ctx)
                assert type(got[1]) is type(expected[1]), (command.name, param.name, value)
                if isinstance(expected[1], float) and math.isnan(expected[1]):
                    assert math.isnan(got[1])
                else:
                    assert got == expected, (command.name, param.name, value)
                checked += 1
    assert checked > 1000
