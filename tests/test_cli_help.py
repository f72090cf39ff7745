"""The top-level --help lists every command whole at 80 columns (issue 18, item 9)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_top_level_help_is_whole_at_80_columns():
    script = Path(sys.executable).parent / "bsopt"
    out = subprocess.run([str(script), "--help"], capture_output=True, text=True, cwd=ROOT,
                         env={"COLUMNS": "80", "PATH": str(script.parent)}, timeout=60)
    assert out.returncode == 0
    lines = out.stdout.splitlines()
    commands = lines[lines.index("Commands:") + 1:]
    names = [line.split()[0] for line in commands if line.strip()]
    assert names == ["solve", "simulate", "table1", "size", "report", "tune", "identify",
                     "adapt"]
    assert all(len(line) <= 80 for line in lines)
    assert not any(line.rstrip().endswith("...") for line in commands)


def test_piped_tables_carry_no_padding():
    # rich pads each line to the console's width; in a pipe that was ~100 blank columns
    script = Path(sys.executable).parent / "bsopt"
    out = subprocess.run([str(script), "solve", "-m", "exact"], capture_output=True, text=True,
                         cwd=ROOT, env={"PATH": str(script.parent)}, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert len(lines) > 10
    assert not [line for line in lines if line != line.rstrip(" ")]
    assert "0.414759" in out.stdout
