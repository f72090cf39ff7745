"""The vertical Z axis example end to end (issue 18 items 7 and 8): wall time of each step.

The README's chain on ``problems/sizing_vertical_z.toml`` with default settings, each
command a fresh ``bsopt`` process in a temporary folder (what a user waits for, start-up
included). The target of issue 18 is ``tune``, ``adapt --moves 3`` and ``report`` each
under 20 s on 2 cores. One run each (they are long); the figures are wall seconds.

Run:  .venv/bin/python benchmarks/bench_vertical.py
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STEPS = (
    ("size_write_problem", ["size", "problems/sizing_vertical_z.toml", "--write-problem",
                            "z.toml"]),
    ("tune", ["tune", "z.toml", "--write", "z_tuned.toml"]),
    ("solve_export", ["solve", "z_tuned.toml", "--export", "z_plan.csv"]),
    ("simulate_export_vertices", ["simulate", "z_tuned.toml", "--trajectory", "z_plan.csv",
                                  "--plants", "vertices"]),
    ("report", ["report", "z_tuned.toml", "-o", "z_report"]),
    ("simulate_log", ["simulate", "z_tuned.toml", "--trajectory", "time-optimal", "--log",
                      "z_move.csv"]),
    ("identify", ["identify", "z_tuned.toml", "z_move.csv"]),
    ("adapt_moves_3", ["adapt", "z_tuned.toml", "--moves", "3"]),
)
#: Issue 18's bound on tune, adapt --moves 3 and report, s (2 cores).
TARGET_S = 20.0


def run(quick: bool = False) -> dict:
    script = Path(sys.executable).parent / "bsopt"
    out: dict = {"steps_s": {}, "target_s": TARGET_S}
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copytree(ROOT / "problems", Path(tmp) / "problems")
        for name, args in STEPS:
            start = time.perf_counter()
            done = subprocess.run([str(script), *args], cwd=tmp, capture_output=True, text=True)
            out["steps_s"][name] = round(time.perf_counter() - start, 3)
            if done.returncode != 0:
                out.setdefault("failed", {})[name] = done.stderr.strip().splitlines()[-1:]
    slow = {k: v for k, v in out["steps_s"].items()
            if k in ("tune", "report", "adapt_moves_3") and v > TARGET_S}
    out["met"] = not slow and "failed" not in out
    return out


if __name__ == "__main__":
    print(json.dumps(run("--quick" in sys.argv), indent=2))
