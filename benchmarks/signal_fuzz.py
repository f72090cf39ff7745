"""Signal fuzz: SIGINT/SIGTERM at random moments of a writing command; count stray files.

Issue 19, item 4. Each command writes one output (a file, or the report folder) into a
fresh folder. A first, unsignalled run of the command records with inotify(7) every
temporary name that appears in that folder (the probe of the path check, the
``.bsopt-PID-*.tmp`` file of the atomic write, the report's ``.DIR.tmp-PID-*`` staging
folder and ``.DIR.old-PID-*``) and how long each lived. Every fuzz run then sends SIGINT
or SIGTERM (chosen at random):

* ``window`` (70 % of runs): when the k-th temporary name appears (k at random), after a
  delay uniform over 0 to 1.25 x its measured span (+ 0.5 ms): from its appearance to
  the removal of the last temporary that appeared within 50 ms of it (the probe of the
  path check, then the temporary file, its link into place and its removal), so the
  signals span the whole time the files exist;
* ``tail`` (15 %): uniform over the last 10 % of the measured run time and 50 ms past
  it (the signal that arrives while the finished process exits);
* ``uniform`` (15 %): uniform over the whole measured run time.

After each run it counts stray ``.bsopt-*.tmp``, ``.*.old-*`` and ``.*.tmp-*`` names and
checks the rest of the contract: exit 0 (the run ended first) or 128 + the signal with
exactly one line ``bsopt: interrupted (SIG...)`` on stderr, never a traceback or an
"Exception ignored"; with ``report --force`` the folder holds the old report or the new
one. Run (slow: about 40 min for 100 runs of each command on 2 cores):

    .venv/bin/python benchmarks/signal_fuzz.py --runs 100
    .venv/bin/python benchmarks/signal_fuzz.py --runs 5 --only solve-export

Linux only (inotify). The numbers are recorded in docs/robustness.md.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import random
import re
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BSOPT = str(Path(sys.executable).parent / "bsopt")

#: name -> (arguments, with {out} for the output folder; the output's name; a folder?)
COMMANDS = {
    "solve-export": (["solve", "--export", "{out}/plan.json"], "plan.json", False),
    "size-write-problem": (["size", "problems/sizing_choi_son_rig.toml", "--write-problem",
                            "{out}/sized.toml"], "sized.toml", False),
    "tune-write": (["tune", "--write", "{out}/tuned.toml"], "tuned.toml", False),
    "simulate-plot": (["simulate", "--plot", "{out}/sim.png"], "sim.png", False),
    "report-force": (["report", "-o", "{out}/rep", "--force", "--n", "50", "-N", "50"],
                     "rep", True),
}

STRAY = (re.compile(r"^\.bsopt-.*\.tmp$"), re.compile(r"^\..+\.old-.+$"),
         re.compile(r"^\..+\.tmp-.+$"))
OLD_MARK = "# the previous report\n"

_IN_CREATE, _IN_DELETE, _IN_MOVED_FROM, _IN_MOVED_TO = 0x100, 0x200, 0x40, 0x80
_IN_NONBLOCK = 0o4000
_EVENT = struct.Struct("iIII")


class Watch:
    """inotify on one folder: (time, appeared?, name) of every create/delete/move."""

    def __init__(self, folder: Path):
        self._libc = ctypes.CDLL(None, use_errno=True)
        self.fd = self._libc.inotify_init1(_IN_NONBLOCK)
        if self.fd < 0:
            raise OSError(ctypes.get_errno(), "inotify_init1")
        mask = _IN_CREATE | _IN_DELETE | _IN_MOVED_FROM | _IN_MOVED_TO
        if self._libc.inotify_add_watch(self.fd, str(folder).encode(), mask) < 0:
            raise OSError(ctypes.get_errno(), "inotify_add_watch")

    def events(self, timeout: float) -> list[tuple[float, bool, str]]:
        ready, _, _ = select.select([self.fd], [], [], max(timeout, 0.0))
        if not ready:
            return []
        now = time.monotonic()
        try:
            data = os.read(self.fd, 1 << 16)
        except BlockingIOError:
            return []
        out, offset = [], 0
        while offset < len(data):
            _, mask, _, length = _EVENT.unpack_from(data, offset)
            raw = data[offset + _EVENT.size: offset + _EVENT.size + length]
            offset += _EVENT.size + length
            out.append((now, bool(mask & (_IN_CREATE | _IN_MOVED_TO)),
                        raw.rstrip(b"\0").decode(errors="replace")))
        return out

    def close(self) -> None:
        os.close(self.fd)


def _temporary(name: str) -> bool:
    return any(p.match(name) for p in STRAY)


def _prepare(folder: Path, name: str, is_dir: bool) -> None:
    if is_dir:  # report --force replaces a previous report
        (folder / name).mkdir()
        (folder / name / "report.md").write_text(OLD_MARK)


def _argv(args: list[str], folder: Path) -> list[str]:
    return [BSOPT] + [a.replace("{out}", str(folder)) for a in args]


@dataclass
class Calibration:
    seconds: float
    lifetimes: list[float]  # of each temporary name, in order of appearance
    spans: list[float]  # from its appearance to the end of the last one within 50 ms


def _launch(args, name: str, is_dir: bool, folder: Path):
    """Prepare ``folder``, watch it and start the command: (watch, start time, process)."""
    _prepare(folder, name, is_dir)
    watch = Watch(folder)
    start = time.monotonic()
    proc = subprocess.Popen(_argv(args, folder), cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    return watch, start, proc


def calibrate(command: str) -> Calibration:
    """One unsignalled run: its wall time and the temporaries' lifetimes (s)."""
    args, name, is_dir = COMMANDS[command]
    with tempfile.TemporaryDirectory(prefix="bsopt-sigfuzz-") as tmp:
        folder = Path(tmp)
        watch, start, proc = _launch(args, name, is_dir, folder)
        born: dict[str, tuple[float, int]] = {}  # name -> (when, index in lifetimes)
        lifetimes: list[float] = []
        appeared_at: list[float] = []
        ended = False
        while not ended:
            ended = proc.poll() is not None  # then one last read: the queue is complete
            for when, appeared, entry in watch.events(0.0 if ended else 0.05):
                if not _temporary(entry):
                    continue
                if appeared:
                    born[entry] = (when, len(lifetimes))
                    lifetimes.append(0.0)
                    appeared_at.append(when)
                elif entry in born:
                    since, index = born.pop(entry)
                    lifetimes[index] = when - since
        seconds = time.monotonic() - start
        err = proc.stderr.read()
        watch.close()
        if proc.returncode != 0:
            raise SystemExit(f"{command}: the unsignalled run failed ({proc.returncode}): {err}")
    ends = [t + life for t, life in zip(appeared_at, lifetimes, strict=True)]
    spans = [max(end for t, end in zip(appeared_at, ends, strict=True)
                 if 0 <= t - start_k < 0.05) - start_k for start_k in appeared_at]
    return Calibration(seconds, lifetimes, spans)


@dataclass
class Outcome:
    mode: str
    signum: int
    sent: bool
    sent_at: float  # s after the process was started (nan: not sent)
    present_at_signal: bool
    code: int
    stderr: str
    strays: list[str] = field(default_factory=list)
    problem: str = ""


def one_run(command: str, cal: Calibration, rng: random.Random) -> Outcome:
    args, name, is_dir = COMMANDS[command]
    signum = rng.choice([signal.SIGINT, signal.SIGTERM])
    roll = rng.random()
    mode = "window" if roll < 0.70 and cal.lifetimes else "tail" if roll < 0.85 else "uniform"
    with tempfile.TemporaryDirectory(prefix="bsopt-sigfuzz-") as tmp:
        folder = Path(tmp)
        watch, start, proc = _launch(args, name, is_dir, folder)
        sent = present = False
        sent_at = float("nan")
        if mode == "window":
            k = rng.randrange(len(cal.lifetimes))
            delay = rng.uniform(0.0, 1.25 * cal.spans[k] + 5e-4)
            seen, target = 0, None
            while target is None and proc.poll() is None:
                for _, appeared, entry in watch.events(0.05):
                    if appeared and _temporary(entry):
                        if seen == k:
                            target = entry
                            break
                        seen += 1
            if target is not None:
                time.sleep(delay)
                present = os.path.lexists(folder / target)
                if proc.poll() is None:
                    proc.send_signal(signum)
                    sent, sent_at = True, time.monotonic() - start
        else:
            if mode == "tail":
                at = rng.uniform(0.9 * cal.seconds, cal.seconds + 0.05)
            else:
                at = rng.uniform(0.0, cal.seconds)
            while proc.poll() is None and time.monotonic() - start < at:
                time.sleep(0.001)
            if proc.poll() is None:
                present = any(_temporary(p) for p in os.listdir(folder))
                proc.send_signal(signum)
                sent, sent_at = True, time.monotonic() - start
        err = proc.communicate(timeout=300)[1]
        watch.close()
        outcome = Outcome(mode, int(signum), sent, sent_at, present, proc.returncode, err)
        outcome.strays = sorted(p for p in os.listdir(folder) if _temporary(p))
        outcome.problem = _check(outcome, folder, name, is_dir)
        shutil.rmtree(folder, ignore_errors=True)
    return outcome


def _start_up_s(repeats: int = 5) -> float:
    """The longest of a few start-ups of Python up to the end of ``import bsopt`` (its
    early handlers installed): a signal before that may meet Python's own."""
    longest = 0.0
    for _ in range(repeats):
        start = time.monotonic()
        proc = subprocess.Popen([sys.executable, "-c", "import os, bsopt; os.write(1, b'.')"],
                                cwd=ROOT, stdout=subprocess.PIPE)
        proc.stdout.read(1)
        longest = max(longest, time.monotonic() - start)
        proc.communicate()
    return longest


#: Set by main(): signals sent before this (s) may reach Python's own start-up.
START_UP_S = [0.0]


def _python_start_up(o: Outcome) -> bool:
    """Python's own start-up was signalled, before any bsopt code ran: within
    START_UP_S, killed by the signal with nothing said or a traceback without a frame
    of bsopt (the limit documented in docs/robustness.md, Signals)."""
    if not o.sent or not o.sent_at < START_UP_S[0]:
        return False
    if o.code < 0 and not o.stderr.strip():
        return True
    frames = [line for line in o.stderr.splitlines() if line.strip().startswith("File ")]
    return ("Traceback" in o.stderr and o.stderr.strip().endswith("KeyboardInterrupt")
            and not any(f"{os.sep}ballscrew_opt{os.sep}" in f or f"{os.sep}cli{os.sep}" in f
                        for f in frames))


def _check(o: Outcome, folder: Path, name: str, is_dir: bool) -> str:
    """What broke the contract beyond the stray files ('' if nothing)."""
    if _python_start_up(o):
        return ""
    if "Traceback" in o.stderr or "Exception ignored" in o.stderr:
        return "traceback: " + " | ".join(o.stderr.strip().splitlines()[-3:])
    if o.code == 128 + o.signum:
        # `wrote FILE` is the progress line of a file written before the signal came.
        lines = [line for line in o.stderr.splitlines() if not line.startswith("wrote ")]
        if lines != [f"bsopt: interrupted ({signal.Signals(o.signum).name})"]:
            return f"stderr: {o.stderr!r}"
    elif o.code != 0:
        return f"exit {o.code}: {o.stderr.strip()[-200:]!r}"
    if is_dir:
        report = folder / name / "report.md"
        if not report.is_file():
            return "no report folder (neither the old nor the new one)"
        if o.code == 0 and report.read_text() == OLD_MARK:
            return "exit 0 but the old report is still in place"
    elif o.code == 0 and not (folder / name).is_file():
        return "exit 0 but no output file"
    return ""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100, help="fuzz runs per command")
    parser.add_argument("--only", action="append", choices=sorted(COMMANDS),
                        help="only these commands (repeatable)")
    parser.add_argument("--seed", type=int, default=0)
    options = parser.parse_args()
    rng = random.Random(options.seed)
    failed = False
    for command in options.only or list(COMMANDS):
        START_UP_S[0] = _start_up_s()
        cal = calibrate(command)
        lives = ", ".join(f"{1e3 * t:.2f}" for t in cal.lifetimes)
        spans = ", ".join(f"{1e3 * t:.2f}" for t in cal.spans)
        print(f"{command}: unsignalled run {cal.seconds:.2f} s; temporaries' lifetimes "
              f"[{lives}] ms, spans [{spans}] ms", flush=True)
        outcomes = [one_run(command, cal, rng) for _ in range(options.runs)]
        sent = [o for o in outcomes if o.sent]
        stray = [o for o in outcomes if o.strays]
        broken = [o for o in outcomes if o.problem]
        modes = {m: sum(o.mode == m and o.sent for o in outcomes)
                 for m in ("window", "tail", "uniform")}
        print(f"  runs {len(outcomes)}, signalled {len(sent)} ({modes}), "
              f"signalled while a temporary existed {sum(o.present_at_signal for o in sent)}, "
              f"exit 130/143 {sum(o.code in (130, 143) for o in outcomes)}, "
              f"exit 0 {sum(o.code == 0 for o in outcomes)}, "
              f"Python's start-up signalled {sum(_python_start_up(o) for o in sent)}; "
              f"runs with stray files {len(stray)}, other problems {len(broken)}",
              flush=True)
        for o in stray + broken:
            print(f"    {o.mode} {signal.Signals(o.signum).name} at {o.sent_at:.3f} s, "
                  f"exit {o.code}: strays {o.strays} {o.problem}", flush=True)
        for o in outcomes:
            if _python_start_up(o):
                print(f"    start-up: {o.mode} {signal.Signals(o.signum).name} at "
                      f"{o.sent_at:.3f} s (< {START_UP_S[0]:.3f} s), exit {o.code}",
                      flush=True)
        failed = failed or bool(stray or broken)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
