"""Sizing files: shipped examples load; bad keys and values give one-line messages."""

from __future__ import annotations

import glob

import pytest

from ballscrew_opt.errors import SpecError
from ballscrew_opt.sizing.spec import load_sizing_spec, sizing_spec_from_dict

BASE = {
    "move": {"stroke_m": 0.2, "move_time_s": 0.5},
    "load": {"mass_min_kg": 1.0, "mass_max_kg": 2.0},
    "drive": {"screw_length_m": 0.5},
}


def test_shipped_sizing_files_load():
    files = sorted(glob.glob("problems/sizing_*.toml"))
    assert len(files) >= 3
    for f in files:
        spec = load_sizing_spec(f)
        assert spec.title and spec.move.stroke_m > 0
    rig = load_sizing_spec("problems/sizing_choi_son_rig.toml")
    assert rig.move.stroke_m == 0.2 and rig.drive.screw_length_m == 0.82


def _with(section, key, value):
    data = {k: dict(v) for k, v in BASE.items()}
    data.setdefault(section, {})[key] = value
    return data


@pytest.mark.parametrize(
    "section, key, value, message",
    [
        ("move", "stroke_m", -0.2, "`move.stroke_m` (-0.2) must be > 0"),
        ("move", "dwell_s", -1.0, "`move.dwell_s` (-1.0) must be >= 0"),
        ("move", "stroke_m", "far", "`move.stroke_m` ('far') must be a number"),
        ("move", "speed", 1.0, "`move.speed` is not a known key; valid keys in [move]: "
                               "stroke_m, move_time_s, dwell_s, profile, accel_time_s, "
                               "accuracy_um"),
        ("load", "mass_max_kg", 0.5,
         "`load.mass_min_kg` (1.0) must be <= `load.mass_max_kg` (0.5)"),
        ("load", "orientation", "diagonal",
         "`load.orientation` ('diagonal') must be one of: horizontal, vertical"),
        ("load", "orientation", 3, "`load.orientation` (3) must be a string"),
        ("drive", "efficiency", 1.5, "`drive.efficiency` (1.5) must be in (0, 1]"),
        ("drive", "end_fixity", "glued",
         "`drive.end_fixity` ('glued') must be one of: fixed-free, supported-supported, "
         "fixed-supported, fixed-fixed"),
        ("drive", "torque_gain_tolerance", 1.0,
         "`drive.torque_gain_tolerance` (1.0) must be in [0, 1)"),
        ("margins", "rms_torque_safety", 0.5, "`margins.rms_torque_safety` (0.5) must be >= 1"),
        ("margins", "objective", "cost",
         "`margins.objective` ('cost') must be one of: power, time, margin"),
        ("margins", "critical_speed_safety", 1.2,
         "`margins.critical_speed_safety` (1.2) must be in (0, 1]"),
    ],
)
def test_bad_values(section, key, value, message):
    with pytest.raises(SpecError) as err:
        sizing_spec_from_dict(_with(section, key, value))
    assert str(err.value) == message


def test_missing_and_unknown_sections():
    with pytest.raises(SpecError, match=r"section \[drive\] is missing"):
        sizing_spec_from_dict({k: v for k, v in BASE.items() if k != "drive"})
    with pytest.raises(SpecError, match="`motor` is not a known section of a sizing file"):
        sizing_spec_from_dict({**BASE, "motor": {}})
    with pytest.raises(SpecError, match=r"`move.move_time_s` is missing \(required, a number\)"):
        sizing_spec_from_dict({**BASE, "move": {"stroke_m": 0.2}})


def test_file_errors_start_with_the_file_name(tmp_path):
    bad = tmp_path / "sizing_bad.toml"
    bad.write_text("[move]\nstroke_m = 0.2\nmove_time_s = 0\n[load]\nmass_min_kg=1\n"
                   "mass_max_kg=1\n[drive]\nscrew_length_m=1\n")
    with pytest.raises(SpecError) as err:
        load_sizing_spec(bad)
    assert str(err.value) == f"{bad}: `move.move_time_s` (0.0) must be > 0"
    broken = tmp_path / "broken.toml"
    broken.write_text("[move\n")
    with pytest.raises(SpecError, match="not valid TOML"):
        load_sizing_spec(broken)
