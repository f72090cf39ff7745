"""Issue 12, items 3, 4, 5, 7 and 8: output paths, signals, the overwrite race, hostile
input and messages. Each test here failed before its fix (see the commit messages).

Tests run as root in CI, and root ignores permission bits: a "read-only folder" is
therefore tested with paths the kernel refuses to anyone (under /proc, a file used
as a folder), and the mode-based test is skipped when the effective uid is 0.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from ballscrew_opt.errors import SpecError
from ballscrew_opt.files import (
    check_new_file,
    check_output_file,
    remove_stale_temporaries,
    write_new_bytes,
)
from ballscrew_opt.report.writer import check_output_dir, recover_stale_staging, write_files
from bsopt.app import BsoptGroup, app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()
PYTHON = sys.executable


def _one_line(result, code: int) -> str:
    assert result.exit_code == code, (result.exit_code, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bsopt: error: "), lines
    return lines[0]


# --- item 3: output paths checked before the work ------------------------------------------
@pytest.mark.parametrize("path, rule", [
    ("/proc/bsopt.png", "cannot write in folder '/proc'"),
    ("/proc/nope/bsopt.png", "does not exist"),
    ("/dev/null.png", "cannot write in folder '/dev'") if os.geteuid() else
    ("/proc/self/bsopt.png", "cannot write in folder"),
])
def test_plot_into_an_impossible_folder_is_refused(path, rule):
    with pytest.raises(SpecError, match=rule.replace("(", r"\(")):
        check_output_file(Path(path), "--plot")


def test_a_file_as_folder_a_device_and_a_dangling_link_are_refused(tmp_path):
    a_file = tmp_path / "f"
    a_file.write_text("x")
    with pytest.raises(SpecError, match="is not a folder"):
        check_new_file(a_file / "out.toml", "--write")
    with pytest.raises(SpecError, match="is a device; only a regular file"):
        check_new_file("/dev/null", "--export", force=True)  # never replace a device
    link = tmp_path / "plot.png"
    link.symlink_to(tmp_path / "missing" / "x.png")
    with pytest.raises(SpecError, match="symbolic link to .* which does not exist"):
        check_output_file(link, "--plot", force=True)


def test_a_link_to_a_file_is_followed_with_force(tmp_path):
    real = tmp_path / "real.toml"
    real.write_text("old")
    link = tmp_path / "link.toml"
    link.symlink_to(real)
    with pytest.raises(SpecError, match="exists; pass --force"):
        write_new_bytes(link, b"new", "--write")
    write_new_bytes(link, b"new", "--write", force=True)
    assert link.is_symlink() and real.read_text() == "new"


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores a folder's read-only mode")
def test_a_read_only_folder_is_refused(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        with pytest.raises(SpecError, match="cannot write in folder"):
            check_output_file(folder / "p.png", "--plot")
        with pytest.raises(SpecError, match="cannot write in folder"):
            check_output_dir(folder / "report")
    finally:
        folder.chmod(0o755)


def test_report_output_paths(tmp_path):
    target = tmp_path / "real"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target)
    # A link to a folder: the report goes into that folder and the link stays.
    assert write_files({"report.md": b"# r\n"}, link) == target
    assert link.is_symlink() and (target / "report.md").read_bytes() == b"# r\n"
    dangling = tmp_path / "dangling"
    dangling.symlink_to(tmp_path / "nowhere")
    with pytest.raises(SpecError, match="symbolic link to .* which does not exist"):
        check_output_dir(dangling)
    with pytest.raises(SpecError, match="cannot write in folder '/proc'"):
        check_output_dir(Path("/proc/bsopt-report"))
    a_file = tmp_path / "f"
    a_file.write_text("x")
    with pytest.raises(SpecError, match="is a file, not a folder"):
        check_output_dir(a_file / "deeper" / "report")


def test_report_refuses_a_bad_output_before_any_work(monkeypatch):
    import ballscrew_opt.report.build as build

    monkeypatch.setattr(build, "collect", lambda *a, **k: pytest.fail("work started"))
    line = _one_line(runner.invoke(app, ["report", "-o", "/proc/bsopt-report"]), 2)
    assert "-o '/proc/bsopt-report'" in line


# --- item 5: the overwrite race -------------------------------------------------------------
def test_a_plot_file_created_during_the_run_is_kept(tmp_path, monkeypatch):
    import ballscrew_opt.report.figures_solve as figures

    target = tmp_path / "plan.png"
    original = figures.plot_profiles

    def slow_plot(*args, **kwargs):
        target.write_bytes(b"made by someone else meanwhile")
        return original(*args, **kwargs)

    monkeypatch.setattr(figures, "plot_profiles", slow_plot)
    line = _one_line(runner.invoke(app, ["solve", "-m", "exact", "--plot", str(target)]), 2)
    assert "exists; pass --force" in line
    assert target.read_bytes() == b"made by someone else meanwhile"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.png"]  # no temporary left


def test_a_file_created_between_the_last_check_and_the_write_is_kept(tmp_path, monkeypatch):
    target = tmp_path / "plan.toml"
    real_fsync = os.fsync

    def fsync_then_race(fd):  # runs after the last check, before the link
        real_fsync(fd)
        target.write_bytes(b"theirs")

    monkeypatch.setattr(os, "fsync", fsync_then_race)
    with pytest.raises(SpecError, match=r"appeared while bsopt worked\); pass --force"):
        write_new_bytes(target, b"ours", "--write")
    assert target.read_bytes() == b"theirs"
    assert [p.name for p in tmp_path.iterdir()] == ["plan.toml"]


def test_stale_temporaries_of_a_killed_run_are_removed(tmp_path):
    dead = subprocess.run([PYTHON, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    stale = tmp_path / f".bsopt-{dead}-abc.tmp"
    stale.write_text("half")
    live = tmp_path / f".bsopt-{os.getppid()}-abc.tmp"
    live.write_text("a run in progress")
    assert remove_stale_temporaries(tmp_path) == [stale]
    assert live.exists() and not stale.exists()


# --- item 4: signals ------------------------------------------------------------------------
SLOW_REPORT = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    import ballscrew_opt.report.writer as writer
    from bsopt.app import app

    writer.collect = lambda *a, **k: None
    writer.render = lambda report: {f"f{i}.png": b"x" * 1000 for i in range(40)}
    original = Path.write_bytes

    def slow(self, data):
        time.sleep(0.05)
        return original(self, data)

    Path.write_bytes = slow
    app(["report", "-o", sys.argv[1]] + sys.argv[2:])
""")


def _start_slow_report(out: Path, *extra: str) -> subprocess.Popen:
    proc = subprocess.Popen([PYTHON, "-c", SLOW_REPORT, str(out), *extra], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not any(p.name.startswith(f".{out.name}.tmp-") for p in out.parent.iterdir()):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no staging folder after 60 s"
        time.sleep(0.01)
    time.sleep(0.2)  # a few files written
    return proc


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_while_the_report_is_written_leaves_nothing(tmp_path, sig, code):
    out = tmp_path / "report"
    proc = _start_slow_report(out)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert err.strip().splitlines() == [f"bsopt: interrupted ({signal.Signals(sig).name})"]
    assert list(tmp_path.iterdir()) == []  # neither the report nor a staging folder


def test_sigterm_during_a_forced_report_keeps_the_old_one(tmp_path):
    out = tmp_path / "report"
    out.mkdir()
    (out / "report.md").write_text("# old\n")
    proc = _start_slow_report(out, "--force")
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert proc.returncode == 143
    assert [p.name for p in tmp_path.iterdir()] == ["report"]
    assert (out / "report.md").read_text() == "# old\n"


def test_leftovers_of_a_killed_report_are_cleaned_by_the_next_run(tmp_path):
    out = tmp_path / "report"
    proc = _start_slow_report(out)
    proc.send_signal(signal.SIGKILL)  # no handler runs: the staging folder stays
    proc.communicate(timeout=60)
    left = [p for p in tmp_path.iterdir() if p.name.startswith(".report.tmp-")]
    assert len(left) == 1 and str(proc.pid) in left[0].name
    # A previous report moved aside by a run killed between its two renames.
    old = tmp_path / f".report.old-{proc.pid}-xyz"
    old.mkdir()
    (old / "report.md").write_text("# previous\n")
    assert sorted(recover_stale_staging(out)) == sorted([left[0], old])
    assert [p.name for p in tmp_path.iterdir()] == ["report"]
    assert (out / "report.md").read_text() == "# previous\n"  # put back where it was


# A signal at each point of a solve (imports, IPOPT, the certificate): tests/test_signals.py,
# each point hit exactly rather than after a sleep.


# --- item 8: messages -----------------------------------------------------------------------
def _demo_app(body):
    demo = typer.Typer(cls=BsoptGroup, add_completion=False)
    demo.command("go")(body)
    demo.command("other")(lambda: None)
    return demo


def test_library_warnings_become_one_note_or_vanish_behind_an_error():
    import numpy as np

    def warns_then_succeeds():
        with np.errstate(over="warn"):
            np.float64(1e308) * 10.0
        warnings.warn("Solution may be inaccurate.", UserWarning, stacklevel=1)

    ok = runner.invoke(_demo_app(warns_then_succeeds), ["go"])
    assert ok.exit_code == 0
    lines = ok.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bsopt: note: 2 library warning(s) hidden")
    assert "overflow" in lines[0]

    def warns_then_fails():
        warnings.warn("overflow encountered", RuntimeWarning, stacklevel=1)
        raise SpecError("`x` (1) must be 2")

    bad = runner.invoke(_demo_app(warns_then_fails), ["go"])
    assert _one_line(bad, 2) == "bsopt: error: `x` (1) must be 2"


def test_a_closed_stdout_pipe_exits_quietly():
    proc = subprocess.Popen([PYTHON, "-c", "from bsopt.app import main; main()", "size"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.readline()
    proc.stdout.close()  # what `| head -1` does
    err = proc.stderr.read().decode()
    proc.wait(timeout=60)
    assert proc.returncode == 141 and err == "", (proc.returncode, err)


@pytest.mark.parametrize("args, expected", [
    (["simulate", "--controller", "smc", "--kd", "-1"], "`--kd` (-1.0)"),
    (["simulate", "--controller", "gsmc", "--lambda", "0"], "`--lambda` (0.0)"),
    (["simulate", "--tolerance-counts", "1e308"], "`--tolerance-counts` (1e+308) gives inf rad"),
    (["simulate", "--tolerance-counts", "inf"], "`--tolerance-counts` (inf)"),
    (["solve", "-N", "1" + "0" * 47], "(1e+47)"),
])
def test_messages_name_the_flag_and_format_numbers(args, expected):
    line = _one_line(runner.invoke(app, args), 2)
    assert expected in line
    assert "linear_gain_kd" not in line and "lambda_per_s" not in line
    assert "--tolerance-rad" not in line and "0" * 20 not in line


@pytest.mark.parametrize("args, expected", [
    (["size", "problems/choi_son_experiment.toml", "--target-time", "0.5", "--objective",
      "time", "--top", "3"], "--objective, --top have no effect with --target-time"),
    (["simulate", "--plants", "vertices", "--beta", "1e-3"],
     "--beta has no effect with --plants vertices"),
    (["simulate", "--plants", "nominal", "--n", "5"], "--n has no effect with --plants nominal"),
    (["simulate", "--controller", "smc", "--plan-margin", "0.1"],
     "--plan-margin has no effect with --controller smc"),
])
def test_ignored_options_are_refused(args, expected):
    assert expected in _one_line(runner.invoke(app, args), 2)


# --- item 7: hostile input (the fuzz suite has the table; these pin the limits) -----------
def test_size_limits_and_bom(tmp_path):
    from ballscrew_opt.problem_io import MAX_SPEC_FILE_BYTES, read_text_file

    exact = tmp_path / "limit.toml"
    exact.write_bytes(b"\xef\xbb\xbf" + b"#" * (MAX_SPEC_FILE_BYTES - 3))
    assert read_text_file(exact, "problem file") == "#" * (MAX_SPEC_FILE_BYTES - 3)
    over = tmp_path / "over.toml"
    over.write_bytes(b"#" * (MAX_SPEC_FILE_BYTES + 1))
    with pytest.raises(SpecError, match=r"has 1048577 bytes; the limit is 1048576 bytes \(1 MiB"):
        read_text_file(over, "problem file")
    with pytest.raises(SpecError, match="more than 2 bytes"):
        read_text_file("/proc/self/cmdline", "problem file", max_bytes=2)  # st_size is 0


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "p.toml"
    os.mkfifo(fifo)
    done = subprocess.run([PYTHON, "-c", "from bsopt.app import main; main()", "solve",
                           str(fifo)], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert done.returncode == 2
    assert done.stderr == (f"bsopt: error: {fifo}: is a FIFO; a problem file must be a "
                           "regular file\n")


def test_json_of_a_successful_run_is_untouched_by_the_contract():
    result = runner.invoke(app, ["solve", "-m", "exact", "--json"])
    assert result.exit_code == 0 and result.stderr == ""
    assert json.loads(result.stdout)["time_optimal"]["exact"]["t_f_s"] == pytest.approx(
        0.414759, abs=1e-6)  # the paper's rig, README


# --- issue 19 items 6 and 9: a traceback and an option that did nothing --------------------
def _rig_file(tmp_path, name: str, old: str, new: str) -> str:
    from tests.conftest import ROOT

    text = (ROOT / "problems" / "choi_son_experiment.toml").read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new), encoding="utf-8")
    return str(path)


def test_tune_with_a_sample_time_too_long_for_the_move_says_so(tmp_path):
    # sample_time_s = 0.5 s: c T_s <= 0.5 leaves c <= 1 1/s, below every searched slope
    # (it was an IndexError in the search)
    import re

    from tests.conftest import ROOT

    text = (ROOT / "problems" / "choi_son_experiment.toml").read_text(encoding="utf-8")
    line = re.search(r"^sample_time_s = .*$", text, re.M).group(0)
    path = _rig_file(tmp_path, "slow.toml", line, "sample_time_s = 0.5")
    result = runner.invoke(app, ["tune", path])
    assert result.exit_code == 3, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "`controller.sample_time_s` (0.5 s)" in lines[0]
    assert "Traceback" not in result.stderr


def test_quantise_without_encoder_or_dac_is_refused(tmp_path):
    # --quantise with neither rig.encoder_counts_per_rev nor rig.dac_bits changed nothing
    # and said nothing; now it is one line, exit 2, naming the flag and both keys
    import re

    from tests.conftest import ROOT

    text = (ROOT / "problems" / "choi_son_experiment.toml").read_text(encoding="utf-8")
    text = re.sub(r"^(encoder_counts_per_rev|dac_bits) = .*$\n", "", text, flags=re.M)
    path = tmp_path / "plain.toml"
    path.write_text(text, encoding="utf-8")
    result = runner.invoke(app, ["simulate", str(path), "--quantise"])
    assert result.exit_code == 2, result.stderr
    line = result.stderr.strip()
    assert line.startswith("bsopt: error: `--quantise` needs `rig.encoder_counts_per_rev`")
    assert "`rig.dac_bits`" in line and len(line.splitlines()) == 1


@pytest.mark.parametrize("command", [["simulate"], ["tune"], ["adapt"],
                                     ["report", "-o", "{out}"]])
@pytest.mark.parametrize("band", ["5parsec", "0um", "-3counts", "10"])
def test_a_bad_band_is_one_line_naming_the_flag(tmp_path, command, band):
    args = [a.replace("{out}", str(tmp_path / "r")) for a in command] + ["--band", band]
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"bsopt: error: `--band` ({band!r})")
    assert not (tmp_path / "r").exists()  # refused before any work
