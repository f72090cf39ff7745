"""Issue 18 item 3 and issue 19 items 7 and 8: one set of closed-loop options, messages
that name the flags of the command run, and one number formatter.

Each message test runs a command whose request is refused before any simulation
(the caps of docs/simulation.md), so every test here takes a second or two.
"""

from __future__ import annotations

import os
import re

import pytest
from typer.testing import CliRunner

from ballscrew_opt.units import number
from bsopt.app import app
from tests.conftest import PAPER_TOML, ROOT

runner = CliRunner()
#: What a message of the CLI must never say: the library's parameter names.
LIBRARY_WORDS = ("limit=False", "n_plants", "horizon_s", "(substeps)", "(n)", "plant.beta_min")
#: A run of digits no formatted number prints (a 300-digit "% over" has hundreds).
LONG_DIGITS = re.compile(r"\d{13,}")


def _error_line(args: list[str], code: int = 2) -> str:
    result = runner.invoke(app, [str(a) for a in args])
    assert result.exit_code == code, (result.exit_code, result.stderr, result.stdout[-500:])
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bsopt: error: "), lines
    for word in LIBRARY_WORDS:
        assert word not in lines[0], (word, lines[0])
    assert not LONG_DIGITS.search(lines[0]), lines[0]
    return lines[0]


# --- issue 18 item 3: one set of closed-loop options ------------------------------------
#: The shared options each closed-loop command takes (cli/common.py defines each once).
#: report draws every plant set itself and chooses its horizons; table1 runs the paper's
#: nominal plant, quantised and not, in the paper's one-count band.
COMMAND_FLAGS = {
    "simulate": ("--plants", "--n", "--seed", "--substeps", "--band", "--horizon",
                 "--no-limit", "--quantise"),
    "tune": ("--plants", "--n", "--seed", "--substeps", "--band", "--horizon", "--no-limit",
             "--quantise"),
    "adapt": ("--plants", "--n", "--seed", "--substeps", "--band", "--horizon", "--no-limit",
              "--quantise"),
    "report": ("--n", "--seed", "--substeps", "--band", "--no-limit"),
    "table1": ("--substeps", "--horizon", "--no-limit"),
}


@pytest.mark.parametrize("command", sorted(COMMAND_FLAGS))
def test_each_closed_loop_command_takes_the_shared_options(command):
    result = runner.invoke(app, [command, "--help"])
    assert result.exit_code == 0
    flags = set(re.findall(r"(--[a-z][a-z-]*)", result.stdout))
    assert set(COMMAND_FLAGS[command]) <= flags, set(COMMAND_FLAGS[command]) - flags


def test_the_shared_help_is_word_for_word_the_same():
    def help_of(command: str, flag: str) -> str:
        text = runner.invoke(app, [command, "--help"]).stdout
        block = text[text.index(f"  {flag} "):]
        return " ".join(block.split("\n  --")[0].split())

    for flag in ("--seed", "--quantise", "--no-limit", "--substeps"):
        texts = {help_of(c, flag) for c in ("simulate", "tune", "adapt")}
        assert len(texts) == 1, texts


def test_quantise_without_encoder_or_dac_is_refused_alike(tmp_path):
    text = "\n".join(line for line in PAPER_TOML.splitlines()
                     if not line.startswith(("encoder_counts_per_rev", "dac_bits")))
    path = tmp_path / "no_rig_quantisers.toml"
    path.write_text(text, encoding="utf-8")
    lines = {_error_line([command, path, "--quantise"]).split("error: ")[1]
             for command in ("simulate", "tune")}
    assert lines == {"`--quantise` needs `rig.encoder_counts_per_rev` or `rig.dac_bits`; the "
                     "problem gives neither, so there is nothing to quantise"}
    # adapt reads encoder counts whatever --quantise says: its own rule comes first
    assert "needs `rig.encoder_counts_per_rev`" in _error_line(["adapt", path, "--quantise"])


# --- issue 19 item 7: the flags of the command run ----------------------------------------
def test_tune_names_its_own_flags_in_the_compute_cap():
    line = _error_line(["tune", "--substeps", "1000000000"])
    # 64 settings x 24 vertex plants in one batch, 1658 samples of 0.905 ms in 1.5 s
    assert "1536 plants (64 settings of the search x 24 plants, --plants vertices)" in line
    # no --horizon given: the message says which horizon tune chose
    assert "1.5 s (the default --horizon, max(1.5 s, 3 t_f))" in line
    assert "1000000000 substeps (--substeps)" in line
    assert line.endswith("ask for less, or pass --no-limit")


def test_tune_band_in_counts_beyond_float_names_band():
    line = _error_line(["tune", "--band", "1e308counts"])
    assert "`--band` (1e+308) gives inf rad" in line


def test_table1_names_its_own_flags():
    line = _error_line(["table1", "--substeps", "1000000000"])
    assert "(the paper's nominal plant)" in line and "3 s (--horizon)" in line
    assert "(--substeps)" in line and line.endswith("or pass --no-limit")


def test_adapt_unstable_step_advises_its_own_flags():
    # alpha/beta = 100 / 1.51e-3 = 6.6e4 1/s: an RK4 step of 0.905 ms / 2 is unstable
    line = _error_line(["adapt", "--alpha", "100", "--substeps", "2"])
    assert "`--substeps` = 2" not in line and "--substeps = 2 is an RK4 step" in line
    assert line.endswith("raise --substeps, or pass --no-limit")


def test_adapt_horizon_beyond_the_sample_cap_names_horizon():
    line = _error_line(["adapt", "--horizon", "1e300"])
    assert line.startswith("bsopt: error: 1e+300 s (--horizon) / 0.000905 s "
                           "(controller.sample_time_s) is 1.105e+303 samples")


def test_the_sample_cap_holds_with_no_limit_and_names_horizon():
    line = _error_line(["simulate", "--horizon", "1e300", "--no-limit"])
    assert "1e+300 s (--horizon)" in line and "whatever --no-limit says" in line


def test_a_tiny_beta_is_named_as_the_flag_that_set_it():
    # the substeps chosen for alpha/beta of 1.3e298 1/s are what the cap refuses
    for command in ("adapt", "simulate"):
        line = _error_line([command, "--beta", "1e-300"])
        assert "4.6858e+295 substeps (chosen from the stiffest plant's alpha/beta, here of " \
            "--beta 1e-300; --substeps sets them)" in line
        assert line.endswith("or pass --no-limit")


def test_report_names_n_and_no_limit_before_any_work(tmp_path):
    line = _error_line(["report", "-o", tmp_path / "r", "--n", "10000000"])
    # --n and --monte-carlo are one option; the report chooses its horizon, and its
    # Monte Carlo set runs once per plan and setting (their compute adds up)
    assert line.startswith("bsopt: error: 10000000 plants (--n or --monte-carlo) x 1.5 s "
                           "(the report's horizon, at least 1.5 s)")
    assert "4 runs (2 plans x 2 settings)" in line
    assert line.endswith("or pass --no-limit")
    assert not (tmp_path / "r").exists()


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_report_sizing_on_a_fifo_says_what_it_is(tmp_path):
    fifo = tmp_path / "spec.toml"
    os.mkfifo(fifo)
    line = _error_line(["report", "-o", tmp_path / "r", "--sizing", fifo])
    assert line.endswith(f"--sizing {str(fifo)!r}: is a FIFO; a sizing spec must be a regular "
                         "file")
    line = _error_line(["report", "-o", tmp_path / "r", "--sizing", tmp_path / "none.toml"])
    assert line.endswith("none.toml': file does not exist")


# --- issue 19 item 8: one number formatter --------------------------------------------------
@pytest.mark.parametrize("value, kwargs, text", [
    (1e-300, {}, "1e-300"),
    (1.5700384774566461e302, {}, "1.57004e+302"),
    (48.61234, {"digits": 3}, "48.6"),
    (0.6776, {"decimals": 5}, "0.67760"),
    (2.414026e63, {"decimals": 0}, "2.41403e+63"),  # fixed decimals only below 1e6
    (123456.4, {"decimals": 0}, "123456"),
    (10**30, {}, "1e+30"),
    (None, {}, "-"),
    (float("nan"), {}, "-"),
    (float("-inf"), {"unit": "s"}, "-inf s"),
    (2.5, {"digits": 4, "unit": "rpm"}, "2.5 rpm"),
])
def test_number_prints_at_most_six_significant_digits(value, kwargs, text):
    assert number(value, **kwargs) == text


def test_a_regen_capacity_of_1e_minus_300_prints_short_numbers(tmp_path):
    spec = (ROOT / "problems" / "sizing_vertical_lift_cycle.toml").read_text(encoding="utf-8")
    path = tmp_path / "lift.toml"
    path.write_text(spec.replace("regen_energy_capacity_j = 10.0",
                                 "regen_energy_capacity_j = 1e-300"), encoding="utf-8")
    line = _error_line(["size", path], code=3)
    # 1.62 J against 1e-300 J: a utilisation of 1.62e300, 1.62e302 % over (the nearest
    # candidate since the vendors' rated-speed rule, issue 20; 1.57 J before)
    assert "nearest miss at utilisation 1.62e+300 (1.62e+302 % over;" in line
    assert "1.62 J per braking against 1e-300 J capacity" in line


def test_a_1e_minus_30_m_screw_prints_a_short_speed(tmp_path):
    text = (ROOT / "problems" / "table_20kg_physical.toml").read_text(encoding="utf-8")
    text = re.sub(r"(?m)^velocity_max_rad_s = .*$", "", text)
    text = re.sub(r"(?m)^screw_length_m = 0\.8 ", "screw_length_m = 1e-30 ", text)
    path = tmp_path / "short_screw.toml"
    path.write_text(text, encoding="utf-8")
    result = runner.invoke(app, ["solve", str(path), "-m", "closed_form"])
    warning = [line for line in result.stderr.splitlines() if "bsopt: warning:" in line]
    assert len(warning) == 1 and not LONG_DIGITS.search(warning[0]), warning
    # n_cr ~ d / L^2: 2.4e63 rpm for a 1e-30 m screw
    assert re.search(r"20 mm x 1e-30 m screw allows about 2\.414\d\de\+63 rpm = "
                     r"2\.52\d\d\de\+62 rad/s", warning[0]), warning[0]


@pytest.mark.parametrize("command, advice", [
    ("simulate", "(fewer plants with --n, a shorter --horizon, or keep the request limits: "
                 "drop --no-limit)"),
    ("solve", "(fewer intervals with -N or --intervals)"),
    ("size", "(a smaller problem)"),
])
def test_out_of_memory_advice_names_only_the_flags_of_the_command_run(command, advice):
    from bsopt import app as cli_app

    cli_app._command[0] = command
    try:
        line = cli_app._out_of_memory(MemoryError("Unable to allocate 80 GiB"))
    finally:
        cli_app._command[0] = None
    assert line == f"out of memory: Unable to allocate 80 GiB; ask for less {advice}"
