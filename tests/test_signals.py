"""Issue 19, item 4: a handled signal leaves no temporary file or folder, and a signal
at exit changes nothing.

Each test sends the signal at one exact dangerous point of a real `bsopt` process
(a monkeypatched step of the child calls ``os.kill`` on itself), where the fuzz
campaign found a stray file. benchmarks/signal_fuzz.py sends signals at random
moments of real runs (100 runs a command, docs/robustness.md).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from ballscrew_opt import files
from ballscrew_opt.files import (
    deferred_signals,
    forget_temporary,
    hold_signal,
    register_temporary,
    remove_temporaries,
)

ROOT = Path(__file__).resolve().parents[1]

# The child: signal itself (sys.argv[1]: SIGINT or SIGTERM) when the n-th call
# (sys.argv[3]) of sys.argv[2] (`mkstemp`, `mkdtemp`, `rename`, `shutdown`) returns,
# or (`import-files`) while ballscrew_opt.files is being imported; then run `bsopt`
# on the rest of the arguments through the console script's main().
CHILD = textwrap.dedent("""
    import bsopt  # first, as in the console script
    import os, signal, sys, tempfile, threading
    signum = getattr(signal, sys.argv[1])
    what, n = sys.argv[2], int(sys.argv[3])
    calls = [0]

    def after(original):
        def patched(*args, **kwargs):
            result = original(*args, **kwargs)
            calls[0] += 1
            if calls[0] == n:
                os.kill(os.getpid(), signum)
            return result
        return patched

    if what == "mkstemp":
        tempfile.mkstemp = after(tempfile.mkstemp)
    elif what == "mkdtemp":
        tempfile.mkdtemp = after(tempfile.mkdtemp)
    elif what == "rename":
        os.rename = after(os.rename)
    elif what == "shutdown":  # the interpreter's wait for threads, after the run
        threading._shutdown = after(threading._shutdown)
    elif what == "build":  # typer builds the commands, before the run's handlers
        import typer.main
        typer.main.get_command = after(typer.main.get_command)
    elif what == "import-files":  # while ballscrew_opt.files is half imported
        import builtins
        plain_import = builtins.__import__

        def hooked(name, *args, **kwargs):
            files = sys.modules.get("ballscrew_opt.files")
            if files is not None and not hasattr(files, "remove_temporaries") and not calls[0]:
                calls[0] = 1
                os.kill(os.getpid(), signum)
            return plain_import(name, *args, **kwargs)

        builtins.__import__ = hooked
    elif what.startswith(("import:", "swallow:")):  # as module NAME's import starts
        kind, target = what.split(":")

        class Hook:
            def find_spec(self, name, path=None, target_module=None):
                if name == target and not calls[0]:
                    calls[0] = 1
                    if kind == "import":
                        os.kill(os.getpid(), signum)
                    else:  # a library that swallows the signal, then fails half-made
                        try:
                            os.kill(os.getpid(), signum)
                        except KeyboardInterrupt:
                            pass
                        raise AttributeError("partially initialized module")
                return None

        sys.meta_path.insert(0, Hook())
    elif what == "ipopt":  # n/10 s into IPOPT's iterations (their C++ code runs)
        import casadi
        plain_nlpsol = casadi.nlpsol

        def nlpsol(*args, **kwargs):
            solver = plain_nlpsol(*args, **kwargs)

            def solve(*a, **k):
                threading.Timer(n / 10, os.kill, (os.getpid(), signum)).start()
                return solver(*a, **k)
            return solve

        casadi.nlpsol = nlpsol
    if "report" in sys.argv[4:]:  # no minute of work: a few small files
        import ballscrew_opt.report.writer as writer
        writer.collect = lambda *a, **k: None
        writer.render = lambda report: {f"f{i}.png": b"x" * 1000 for i in range(5)}
    from bsopt.app import main
    sys.argv = ["bsopt", *sys.argv[4:]]
    main()
""")


def _run(sig: str, what: str, n: int, *argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", CHILD, sig, what, str(n), *argv], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def _temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def _interrupted(proc: subprocess.CompletedProcess, sig: str) -> None:
    assert proc.returncode == 128 + getattr(signal, sig), (proc.returncode, proc.stderr)
    lines = [line for line in proc.stderr.splitlines() if not line.startswith("wrote ")]
    assert lines == [f"bsopt: interrupted ({sig})"], proc.stderr


# mkstemp calls of `solve --export`: 1 the probe of the check before the work, 2 the
# probe of the check at the write, 3 the temporary file (a signal right after it is
# made, before anything can remove it, left it: the stray `.bsopt-PID-*.tmp`).
@pytest.mark.parametrize("sig, n", [("SIGINT", 1), ("SIGTERM", 2), ("SIGINT", 3),
                                    ("SIGTERM", 3)])
def test_a_signal_as_a_temporary_file_is_made_leaves_none(tmp_path, sig, n):
    out = tmp_path / "plan.json"
    proc = _run(sig, "mkstemp", n, "solve", "-m", "exact", "--export", str(out))
    _interrupted(proc, sig)
    # The signal waits until the file is made and registered, then removes it.
    assert _temporaries(tmp_path) == [] and not out.exists()


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_as_the_staging_folder_is_made_leaves_none(tmp_path, sig):
    out = tmp_path / "report"
    # mkstemp is the probe of -o; mkdtemp 1 is the staging folder.
    proc = _run(sig, "mkdtemp", 1, "report", "-o", str(out))
    _interrupted(proc, sig)
    assert list(tmp_path.iterdir()) == []


# The renames of `report --force`: 1 the old report moved aside, 2 the new one into
# place. A signal right after the second left the old one beside the new one.
@pytest.mark.parametrize("sig, n", [("SIGINT", 1), ("SIGINT", 2), ("SIGTERM", 2)])
def test_a_signal_during_the_swap_of_a_forced_report_leaves_one_report(tmp_path, sig, n):
    out = tmp_path / "report"
    out.mkdir()
    (out / "report.md").write_text("# old\n")
    proc = _run(sig, "rename", n, "report", "-o", str(out), "--force")
    _interrupted(proc, sig)
    # The renames run with the signal held: the swap ends, then the old one goes.
    assert [p.name for p in tmp_path.iterdir()] == ["report"]
    assert sorted(p.name for p in out.iterdir()) == [f"f{i}.png" for i in range(5)]


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_while_the_finished_process_exits_changes_nothing(tmp_path, sig):
    # Before: "Exception ignored in: <function _shutdown ...> KeyboardInterrupt" and
    # exit 0 (SIGINT), or death by SIGTERM without a word (exit -15).
    out = tmp_path / "plan.json"
    proc = _run(sig, "shutdown", 1, "solve", "-m", "exact", "--export", str(out))
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == f"wrote {out}\n"
    assert out.exists() and _temporaries(tmp_path) == []


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("hook, count", [
    # while ballscrew_opt.files is imported (before: AttributeError "partially
    # initialized module 'ballscrew_opt.files' has no attribute 'hold_signal'" from the
    # handler, a traceback and exit 1)
    ("import-files", 0),
    # after the imports, while typer builds the commands (before: SIGTERM killed the
    # process without a word, exit -15)
    ("build", 1),
])
def test_a_signal_before_the_run_s_handlers_is_one_line(tmp_path, sig, hook, count):
    proc = _run(sig, hook, count, "solve", "-m", "exact", "--export",
                str(tmp_path / "plan.json"))
    _interrupted(proc, sig)
    assert list(tmp_path.iterdir()) == []


# The points of a run a Ctrl-C or a SIGTERM can meet, each hit exactly (they replace
# tests that slept for a while and signalled: on a slow machine the signal landed
# elsewhere, once inside cvxpy's import after the run's handlers had muted stderr, and a
# half-imported module's error then ended the run with exit 1 and no word).
SOLVE_BOTH = ("solve", "-m", "casadi", "-m", "convex", "-N", "3000")


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("what", [
    "import:bsopt.solve",  # the command line's imports (the early handler)
    "import:casadi",  # the command's first heavy import (the run's handler)
    "import:cvxpy",  # after IPOPT has finished, as the certificate starts
    "import:highspy",  # deep inside cvxpy's probes of its solvers
    "swallow:cvxpy",  # a library swallows the signal, then fails half-imported
])
def test_a_signal_anywhere_in_a_solve_is_one_line(sig, what):
    _interrupted(_run(sig, what, 1, *SOLVE_BOTH), sig)


@pytest.mark.slow
@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_inside_ipopt_is_one_line(sig):
    # 0.3 s into the iterations of N = 3000 (seconds of work): IPOPT catches the signal
    # itself, stops and returns; the run still ends as interrupted.
    _interrupted(_run(sig, "ipopt", 3, *SOLVE_BOTH), sig)


def test_sigterm_while_bsopt_imports_is_one_line_exit_143():
    # Before: killed by SIGTERM (exit -15) without a word; Ctrl-C there gave 130 already.
    child = ("import os, signal, time\nimport bsopt\n"
             "os.kill(os.getpid(), signal.SIGTERM)\ntime.sleep(30)\n")
    proc = subprocess.run([sys.executable, "-c", child], cwd=ROOT, capture_output=True,
                          text=True, timeout=60)
    _interrupted(proc, "SIGTERM")


# --- the registry and the held sections, in this process -------------------------------
@pytest.fixture
def handler():
    """A SIGTERM handler that acts like the command line's (hold, else record)."""
    seen: list[int] = []

    def on_signal(signum, frame):
        if hold_signal(signum):
            return
        seen.append(signum)
        remove_temporaries()

    previous = signal.signal(signal.SIGTERM, on_signal)
    try:
        yield seen
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_a_signal_in_a_deferred_block_is_handled_when_it_ends(handler, tmp_path):
    made = tmp_path / ".bsopt-1-x.tmp"
    with deferred_signals():
        with deferred_signals():  # blocks nest: the outer one's end counts
            os.kill(os.getpid(), signal.SIGTERM)
            made.write_text("")
            register_temporary(made)
        assert handler == [] and made.exists()
    assert handler == [signal.SIGTERM]
    assert not made.exists() and files._STATE.registered == {}


def test_remove_temporaries_removes_files_folders_and_runs_undos(tmp_path):
    a_file, a_folder = tmp_path / "f.tmp", tmp_path / "d.tmp"
    a_file.write_text("x")
    (a_folder / "sub").mkdir(parents=True)
    undone = []
    register_temporary(a_file)
    register_temporary(a_folder)
    register_temporary(tmp_path / "absent", lambda: undone.append("absent"))
    register_temporary(tmp_path / "kept")
    forget_temporary(tmp_path / "kept")
    assert remove_temporaries() == [str(tmp_path / "absent"), str(a_folder), str(a_file)]
    assert undone == ["absent"] and list(tmp_path.iterdir()) == []
    assert files._STATE.registered == {} and files._STATE.depth == 0
