"""Issue 11: duty cycles, per-check mounting geometry, DN with d_m, regeneration, the sheet."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ballscrew_opt.errors import SpecError
from ballscrew_opt.sizing import physics, size
from ballscrew_opt.sizing.evaluate import BALL_CENTRE_ESTIMATE, RPM_TO_RAD_S
from ballscrew_opt.sizing.sheet import calculation_sheet, sheet_text
from ballscrew_opt.sizing.spec import load_sizing_spec, sizing_spec_from_dict

LIFT = "problems/sizing_vertical_lift_cycle.toml"
BASE = {
    "move": {"stroke_m": 0.2, "move_time_s": 0.5},
    "load": {"mass_min_kg": 1.0, "mass_max_kg": 2.0},
    "drive": {"screw_length_m": 0.5},
}


def test_mounting_lengths_fall_back_to_screw_length_and_end_fixity():
    spec = load_sizing_spec("problems/sizing_choi_son_rig.toml")
    assert spec.drive.buckling_span_m == spec.drive.critical_span_m == 0.82
    assert spec.drive.buckling_end_fixity == spec.drive.critical_end_fixity == "fixed-supported"
    r = size(spec)
    d_r = r.candidates["root_diameter_m"]
    assert np.allclose(r.columns["critical_speed_rpm"],
                       physics.critical_speed_rpm(d_r, 0.82, "fixed-supported"), rtol=1e-12)
    assert np.allclose(r.columns["buckling_load_n"],
                       physics.buckling_load_n(d_r, 0.82, "fixed-supported"), rtol=1e-12)


def test_mounting_lengths_used_per_check():
    spec = load_sizing_spec(LIFT)
    r = size(spec)
    d_r = r.candidates["root_diameter_m"]
    assert np.allclose(r.columns["critical_speed_rpm"],
                       physics.critical_speed_rpm(d_r, 0.5, "fixed-supported"), rtol=1e-12)
    assert np.allclose(r.columns["buckling_load_n"],
                       physics.buckling_load_n(d_r, 0.45, "fixed-supported"), rtol=1e-12)
    # The inertia uses the overall length 0.6 m.
    d = r.candidates["nominal_diameter_m"]
    assert np.allclose(r.columns["screw_inertia_kgm2"],
                       math.pi * 7850 * 0.6 * d**4 / 32, rtol=1e-12)


@pytest.mark.parametrize("patch, message", [
    ({"cycle": [{"type": "jump", "time_s": 1.0}]}, "`cycle[0].type` ('jump') must be one of"),
    ({"cycle": [{"type": "move", "time_s": -1.0, "stroke_m": 0.1}]},
     "`cycle[0].time_s` (-1.0) must be > 0"),
    ({"cycle": [{"type": "dwell", "time_s": 1.0}]}, "`cycle` has no move"),
    ({"drive": {"screw_length_m": 0.5, "buckling_length_m": 0.6}},
     "`drive.buckling_length_m` (0.6) must be <= the overall length (0.5 m)"),
    ({"drive": {"screw_length_m": 0.5, "critical_speed_length_m": 0.7}},
     "`drive.critical_speed_length_m` (0.7) must be <= the overall length"),
    ({"cycle": [{"type": "dwell", "time_s": 1.0, "hold": "magnet"},
                {"type": "move", "time_s": 1.0, "stroke_m": 0.1}]},
     "`cycle[0].hold` ('magnet') must be one of: servo, brake"),
    ({"move": {"stroke_m": 0.2, "move_time_s": 0.5, "profile": "trapezoid",
               "accel_time_s": 0.3}}, "`move.accel_time_s` (0.3) must be <= half"),
])
def test_bad_cycle_specs(patch, message):
    with pytest.raises(SpecError) as err:
        sizing_spec_from_dict({**BASE, **patch})
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_bad_spec_on_the_command_line_is_one_line_exit_2(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[load]\nmass_min_kg = 1.0\nmass_max_kg = 2.0\n[drive]\n'
                    'screw_length_m = 0.5\n[[cycle]]\ntype = "hover"\ntime_s = 1.0\n')
    for text, needle in (
        ('type = "hover"\ntime_s = 1.0\n', "`cycle[0].type` ('hover')"),
        ('type = "move"\nstroke_m = 0.1\ntime_s = -2.0\n', "`cycle[0].time_s` (-2.0)"),
        ('type = "dwell"\ntime_s = 1.0\n', "`cycle` has no move"),
    ):
        path.write_text('[load]\nmass_min_kg = 1.0\nmass_max_kg = 2.0\n[drive]\n'
                        'screw_length_m = 0.5\n[[cycle]]\n' + text)
        run = subprocess.run([str(Path(sys.executable).parent / "bsopt"), "size", str(path)],
                             capture_output=True, text=True)
        assert run.returncode == 2, run.stderr
        assert run.stderr.count("\n") == 1 and needle in run.stderr
        assert "Traceback" not in run.stderr


def test_default_cycle_is_forward_dwell_back_dwell():
    spec = sizing_spec_from_dict({**BASE, "move": {**BASE["move"], "dwell_s": 0.3}})
    kinds = [(s.type, s.direction) for s in spec.segments()]
    assert kinds == [("move", 1.0), ("dwell", 1.0), ("move", -1.0), ("dwell", 1.0)]


def test_vertical_lift_cycle_sizes_and_holds_only_unbraked():
    r = size(LIFT)
    assert len(r.ranking) > 0
    best = int(r.ranking[0])
    sheet = calculation_sheet(r, 1)
    dwells = [p for p in sheet["cycle"] if p["phase"].startswith("dwell")]
    assert dwells[0]["phase"] == "dwell brake" and dwells[0]["torque_nm"] == 0.0
    # The servo dwell holds the empty carriage: m g l / (2 pi eta) / g_min, m = 12 kg
    # (the [load] maximum: the dwell has no mass of its own).
    lead = r.candidates["lead_m"][best]
    hold = 12 * physics.GRAVITY_M_S2 * lead / (2 * math.pi * 0.9) / 0.9
    assert dwells[1]["phase"] == "dwell servo"
    assert dwells[1]["torque_nm"] == pytest.approx(hold, rel=1e-12)
    # Down stroke: braking a descending load returns energy (regeneration > 0 there).
    down_brake = [p for p in sheet["cycle"] if p["segment"] == 2 and p["phase"] == "decelerate"]
    assert down_brake[0]["regen_energy_j"] > 0
    assert r.columns["regen_energy_per_braking_j"][best] <= 10.0  # drive capacity of the spec
    # Energy bound: lowering 4 kg by 0.3 m through the screw cannot give back more
    # than the drive's share of the mechanical work the model charges the motor
    # for holding it, 0.9 x m g h / eta_screw (kinetic energy is zero at both ends).
    m_g_h = 4.0 * physics.GRAVITY_M_S2 * 0.3
    down = [p for p in sheet["cycle"] if p["segment"] == 2]
    assert 0 < sum(p["regen_energy_j"] for p in down) <= 0.9 * m_g_h / 0.9


def test_regeneration_can_fail_and_names_energy_and_capacity():
    spec = load_sizing_spec(LIFT)
    tight = dataclasses.replace(spec, drive=dataclasses.replace(
        spec.drive, regen_energy_capacity_j=1.0))
    r = size(tight)
    assert not r.passes.any()
    message = r.infeasible_message()
    assert "`regen_energy` failed most often" in message
    assert "J per braking against 1 J capacity" in message


def test_dn_uses_the_ball_centre_diameter_estimated_when_missing():
    r = size("problems/sizing_choi_son_rig.toml")
    d = r.candidates["nominal_diameter_m"]
    assert np.all(r.columns["ball_centre_diameter_estimated"])
    assert np.allclose(r.columns["ball_centre_diameter_m"], BALL_CENTRE_ESTIMATE * d)
    assert np.allclose(r.columns["dn_speed_limit_rpm"],
                       r.candidates["dn_limit_mm_rpm"] / (BALL_CENTRE_ESTIMATE * d * 1e3))
    sheet = calculation_sheet(r, 1)
    dn = next(c for c in sheet["checks"] if c["check"] == "dn_value")
    assert "estimated" in dn["note"]


def test_trapezoid_profile_torques_are_the_vendor_sum():
    spec = sizing_spec_from_dict({**BASE, "move": {**BASE["move"], "profile": "trapezoid",
                                                    "accel_time_s": 0.1}})
    r = size(spec)
    i = int(np.flatnonzero(np.isfinite(r.columns["rms_torque_nm"]))[0])
    v = 0.2 / (0.5 - 0.1) * 2 * math.pi / r.candidates["lead_m"][i]
    assert r.columns["peak_speed_rpm"][i] == pytest.approx(v / RPM_TO_RAD_S, rel=1e-12)
    # Frictionless: T = J a while ramping, 0 cruising; RMS over the 1.0 s cycle (2 strokes).
    t_acc = r.columns["inertia_max_kgm2"][i] * v / 0.1
    assert r.columns["required_torque_profile_nm"][i] == pytest.approx(t_acc, rel=1e-12)
    assert r.columns["rms_torque_nm"][i] == pytest.approx(t_acc * math.sqrt(0.4 / 1.0), rel=1e-12)


def test_sheet_fits_80_columns_and_has_every_check():
    r = size(LIFT)
    sheet = calculation_sheet(r, 1)
    text = sheet_text(sheet)
    assert max(len(line) for line in text.splitlines()) <= 80
    assert [c["check"] for c in sheet["checks"]][:3] == ["move_time", "peak_torque",
                                                          "rms_torque"]
    for c in sheet["checks"]:
        assert c["formula"] and c["convention"]
        for item in c["inputs"]:
            assert {"name", "value", "unit", "source"} <= set(item)
    assert "buckling_length_m" in text and "catalogue" in text
