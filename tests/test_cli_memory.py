"""A MemoryError (a request too big for the machine) ends as one line and exit 2.

The trigger is cheap: the simulator is replaced by one that raises a MemoryError
with numpy's message (numpy's own error is a subclass), rather than exhausting memory.
"""

from __future__ import annotations

import subprocess
import sys

from typer.testing import CliRunner

from tests.conftest import ROOT

_NUMPY_MESSAGE = ("Unable to allocate 7.45 GiB for an array with shape (1000000000,) and "
                  "data type float64")


def _raise_memory_error(*args, **kwargs):
    raise MemoryError(_NUMPY_MESSAGE)  # what a failed np.empty(10**9) says


def test_memory_error_is_one_line_exit_2_in_cli_runner(monkeypatch):
    import ballscrew_opt.studies.simulate as study
    from bsopt.app import app

    monkeypatch.setattr(study, "simulate_problem", _raise_memory_error)
    result = CliRunner().invoke(app, ["simulate", "--plants", "monte-carlo", "--n", "1e9",
                                      "--no-limit"])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("bsopt: error: out of memory: Unable to allocate ")
    assert "--n" in lines[0] and "--no-limit" in lines[0]
    assert "Traceback" not in result.output


def test_memory_error_in_a_shell_has_no_traceback():
    code = (
        "import sys\n"
        "import tests.test_cli_memory as t\n"
        "import ballscrew_opt.studies.simulate as study\n"
        "study.simulate_problem = t._raise_memory_error\n"
        "sys.argv = ['bsopt', 'simulate', '--plants', 'monte-carlo', '--n', '1e9', "
        "'--no-limit']\n"
        "import bsopt.app\n"
        "bsopt.app.main()\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=120)
    assert out.returncode == 2, out.stderr
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bsopt: error: out of memory: "), out.stderr

