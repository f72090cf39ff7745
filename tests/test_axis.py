"""Axis physics (ballscrew_opt.axis): formulas by independent routes, physical problem files."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from ballscrew_opt import axis, load_problem
from ballscrew_opt.axis import (
    PAPER_PRINTED_BOX,
    STEEL_DENSITY_KG_M3,
    Interval,
    axis_box,
    axis_parts,
    describe_box,
    plant_box_from_physics,
    reproduce_section_5_1,
)
from ballscrew_opt.spec import AxisData

ROOT = Path(__file__).resolve().parents[1]

PHYSICAL_PAPER = "problems/choi_son_physical.toml"
TABLE_20KG = "problems/table_20kg_physical.toml"


def test_sizing_physics_reexports_the_same_objects():
    # one implementation: sizing's names are axis.py's objects, not copies
    from ballscrew_opt.sizing import physics

    for name in ("Interval", "plant_box_from_physics", "cylinder_inertia_kgm2", "axis_box",
                 "reflected_mass_inertia_kgm2", "reflected_damping_nms_rad",
                 "reproduce_section_5_1", "PAPER_PRINTED_BOX", "STEEL_DENSITY_KG_M3"):
        assert getattr(physics, name) is getattr(axis, name)
    assert AxisData.__dataclass_fields__["screw_density_kg_m3"].default == STEEL_DENSITY_KG_M3


def test_cylinder_inertia_is_half_m_r_squared():
    # J = m r^2 / 2 with m = rho pi r^2 L: an independent route to pi rho L d^4 / 32
    length, d = 0.8, 0.02
    mass = STEEL_DENSITY_KG_M3 * math.pi * (d / 2) ** 2 * length
    assert axis.cylinder_inertia_kgm2(length, d) == pytest.approx(0.5 * mass * (d / 2) ** 2,
                                                                  rel=1e-14)
    # and by integrating r^2 dm over the disc numerically (midpoint rule, 1e5 rings)
    r = (np.arange(100000) + 0.5) * (d / 2) / 100000
    dm = STEEL_DENSITY_KG_M3 * length * 2 * math.pi * r * (d / 2) / 100000
    assert axis.cylinder_inertia_kgm2(length, d) == pytest.approx(np.sum(r**2 * dm), rel=1e-9)


def test_reflected_mass_and_damping_by_energy_and_power():
    # kinetic energy 1/2 M v^2 = 1/2 J w^2 and dissipated power c v^2 = B w^2, v = w l / 2pi
    mass, c_guide, lead, w = 25.0, 60.0, 0.01, 123.0
    v = w * lead / (2 * math.pi)
    j = axis.reflected_mass_inertia_kgm2(mass, lead)
    b = axis.reflected_damping_nms_rad(c_guide, lead)
    assert 0.5 * j * w**2 == pytest.approx(0.5 * mass * v**2, rel=1e-14)
    assert b * w**2 == pytest.approx(c_guide * v**2, rel=1e-14)


def test_axis_box_is_interval_arithmetic_and_vectorised():
    rng = np.random.default_rng(3)
    n = 50
    args = dict(
        rotor_inertia_kgm2=rng.uniform(1e-6, 1e-4, n), screw_length_m=rng.uniform(0.3, 1.5, n),
        screw_diameter_m=rng.uniform(0.01, 0.04, n), lead_m=rng.uniform(0.004, 0.04, n),
        load_mass_min_kg=rng.uniform(0, 10, n),
    )
    args["load_mass_max_kg"] = args["load_mass_min_kg"] + rng.uniform(0, 10, n)
    kw = dict(coupling_inertia_kgm2=rng.uniform(0, 1e-5, n),
              inertia_tolerance=rng.uniform(0, 0.3, n),
              motor_damping_min_nms_rad=rng.uniform(0, 1e-4, n),
              guide_damping_min_ns_m=rng.uniform(0, 50, n), gain_min=rng.uniform(0.5, 1, n),
              disturbance_torque_nm=rng.uniform(0, 0.1, n))
    kw["motor_damping_max_nms_rad"] = kw["motor_damping_min_nms_rad"] * 2
    kw["guide_damping_max_ns_m"] = kw["guide_damping_min_ns_m"] + 10
    kw["gain_max"] = kw["gain_min"] * 1.5
    box = axis_box(*args.values(), **kw)
    for i in range(n):  # scalar Interval arithmetic, per plant
        lead = args["lead_m"][i]
        rotating = (args["rotor_inertia_kgm2"][i] + kw["coupling_inertia_kgm2"][i]
                    + math.pi * 7850 * args["screw_length_m"][i] * args["screw_diameter_m"][i]**4
                    / 32)
        tol = kw["inertia_tolerance"][i]
        r2 = (lead / (2 * math.pi)) ** 2
        j = Interval(rotating * (1 - tol) + args["load_mass_min_kg"][i] * r2,
                     rotating * (1 + tol) + args["load_mass_max_kg"][i] * r2)
        b = Interval(kw["motor_damping_min_nms_rad"][i], kw["motor_damping_max_nms_rad"][i]) + (
            Interval(kw["guide_damping_min_ns_m"][i] * r2, kw["guide_damping_max_ns_m"][i] * r2))
        g = Interval(kw["gain_min"][i], kw["gain_max"][i])
        ref = plant_box_from_physics(j, b, g, kw["disturbance_torque_nm"][i])
        for key in ("beta_min", "beta_max", "alpha_min", "alpha_max", "disturbance_max"):
            assert box[key][i] == pytest.approx(getattr(ref, key), rel=1e-12)


def test_sizing_box_equals_the_physical_problem_box(tmp_path):
    # the same motor + screw + load through sizing and through an [axis] problem file
    from ballscrew_opt.sizing.catalogue import load_catalogues
    from ballscrew_opt.sizing.evaluate import axis_arrays, candidate_grid
    from ballscrew_opt.sizing.spec import load_sizing_spec

    spec = load_sizing_spec("problems/sizing_transfer_horizontal.toml")
    cands = candidate_grid(*load_catalogues())
    i = 17
    ax = axis_arrays(spec, cands.take(slice(i, i + 1)))
    d, ld = spec.drive, spec.load
    data = AxisData(
        input="torque", rotor_inertia_kgm2=float(cands["rotor_inertia_kgm2"][i]),
        screw_length_m=d.screw_length_m, screw_diameter_m=float(cands["nominal_diameter_m"][i]),
        lead_m=float(cands["lead_m"][i]), load_mass_min_kg=ld.mass_min_kg,
        load_mass_max_kg=ld.mass_max_kg, coupling_inertia_kgm2=d.coupling_inertia_kgm2,
        inertia_tolerance=d.inertia_tolerance,
        motor_damping_min_nms_rad=d.motor_damping_min_nms_rad,
        motor_damping_max_nms_rad=d.motor_damping_max_nms_rad,
        screw_damping_min_nms_rad=d.screw_damping_min_nms_rad,
        screw_damping_max_nms_rad=d.screw_damping_max_nms_rad,
        guide_damping_min_ns_m=ld.guide_damping_min_ns_m,
        guide_damping_max_ns_m=ld.guide_damping_max_ns_m,
        torque_gain_tolerance=d.torque_gain_tolerance,
    )
    parts = axis_parts(data)
    for key in ("beta_min", "beta_max", "alpha_min", "alpha_max", "inertia_min_kgm2"):
        assert parts[key] == float(ax[key][0])  # the same code: bit for bit


def test_paper_rig_described_physically_is_within_the_papers_2_4_percent():
    p = load_problem(PHYSICAL_PAPER)
    printed = PAPER_PRINTED_BOX
    derived = {k: getattr(p.plant, k) for k in printed}
    # docs/paper.md: the printed beta_min and alpha_min are 2.4 % below the interval
    # arithmetic on the paper's own J, B, K_t, K_c ranges; the maxima agree to 4e-5.
    for key in ("beta_min", "alpha_min"):
        assert 0.0237 < derived[key] / printed[key] - 1 < 0.0238
    for key in ("beta_max", "alpha_max"):
        assert abs(derived[key] / printed[key] - 1) < 4e-5
    # and it is that interval arithmetic: the file's rotor inertia 3.7058e-5 and inertia
    # tolerance 0.21468 are rounded to 5 digits, so J's ends agree to 2e-5.
    interval = reproduce_section_5_1(load_problem().rig).interval
    for key in printed:
        assert derived[key] == pytest.approx(interval[key], rel=2e-5)
    # D = 0.03 V of the paper from 1.1442e-3 N m at the smallest K_t K_c (5 digits)
    assert p.plant.disturbance_max == pytest.approx(0.03, rel=1e-5)
    assert p.move.distance_rad == pytest.approx(20 * math.pi, rel=1e-15)
    assert p.controller == load_problem().controller


def test_paper_rig_physical_j_and_b_are_the_papers_ranges():
    parts = axis_parts(load_problem(PHYSICAL_PAPER).axis)
    rig = load_problem().rig
    assert parts["inertia_min_kgm2"] == pytest.approx(rig.inertia_min_kgm2, rel=2e-5)
    assert parts["inertia_max_kgm2"] == pytest.approx(rig.inertia_max_kgm2, rel=2e-5)
    assert (parts["damping_min_nms_rad"], parts["damping_max_nms_rad"]) == (
        rig.damping_min_nms_rad, rig.damping_max_nms_rad)
    assert parts["gain_min"] == pytest.approx(
        rig.torque_constant_min_nm_a * rig.current_gain_min_a_v, rel=1e-15)


def test_table_example_by_hand():
    p = load_problem(TABLE_20KG)
    r2 = (0.01 / (2 * math.pi)) ** 2
    screw = 7850 * math.pi * 0.8 * 0.02**4 / 32            # 9.8646e-5 kg m^2
    rotating = 0.263e-4 + screw + 0.1e-4
    j_min, j_max = rotating * 0.95 + 20 * r2, rotating * 1.05 + 25 * r2
    b_min = 2e-5 + 5e-5 + 20 * r2
    b_max = 6e-5 + 1.5e-4 + 60 * r2
    assert p.plant.beta_min == pytest.approx(j_min / 1.1, rel=1e-12)
    assert p.plant.beta_max == pytest.approx(j_max / 0.9, rel=1e-12)
    assert p.plant.alpha_min == pytest.approx(b_min / 1.1, rel=1e-12)
    assert p.plant.alpha_max == pytest.approx(b_max / 0.9, rel=1e-12)
    assert p.plant.disturbance_max == pytest.approx(0.05 / 0.9, rel=1e-12)
    assert p.move.distance_rad == pytest.approx(0.5 / 0.01 * 2 * math.pi, rel=1e-15)
    assert p.controller_defaulted and p.plan_margin_defaulted


@pytest.mark.parametrize("kind, units, gain", [
    ("voltage", ("V", "V*s^2/rad", "V*s/rad"), (0.3 * 0.1, 0.4 * 0.2)),
    ("current", ("A", "A*s^2/rad", "A*s/rad"), (0.3, 0.4)),
    ("torque", ("N*m", "kg*m^2", "N*m*s/rad"), (0.95, 1.05)),
])
def test_describe_box_units_and_gain_per_input_kind(kind, units, gain):
    base = load_problem(TABLE_20KG)
    extra = {
        "voltage": dict(torque_constant_min_nm_a=0.3, torque_constant_max_nm_a=0.4,
                        amplifier_gain_min_a_v=0.1, amplifier_gain_max_a_v=0.2),
        "current": dict(torque_constant_min_nm_a=0.3, torque_constant_max_nm_a=0.4),
        "torque": dict(torque_gain_tolerance=0.05),
    }[kind]
    data = dataclasses.replace(base.axis, **{"input": kind, "torque_gain_tolerance": None, **extra})
    problem = dataclasses.replace(base, axis=data, plant=axis.plant_from_axis(data))
    out = describe_box(problem)
    assert (out["input_unit"], out["beta_unit"], out["alpha_unit"]) == units
    assert out["plant_source"] == "axis" and out["input_kind"] == kind
    assert (out["parts"]["gain_min"], out["parts"]["gain_max"]) == pytest.approx(gain, rel=1e-15)
    assert out["beta_min"] == pytest.approx(out["parts"]["inertia_min_kgm2"] / gain[1], rel=1e-15)


def test_describe_box_of_a_plant_file_has_generic_units(paper_problem):
    out = describe_box(paper_problem)
    assert out["plant_source"] == "plant" and "parts" not in out
    assert (out["input_unit"], out["beta_min"]) == ("u", 6.9095e-4)


def test_solve_shows_the_derived_box_with_units_and_the_defaults(monkeypatch):
    from typer.testing import CliRunner

    from bsopt.app import app

    monkeypatch.setenv("COLUMNS", "80")
    result = CliRunner().invoke(app, ["solve", TABLE_20KG, "-m", "exact"])
    assert result.exit_code == 0, result.output
    out = result.stdout
    assert "[0.0001626, 0.0002278] kg*m^2" in out        # beta, torque input
    assert "[0.0001097, 0.0004022] N*m*s/rad" in out     # alpha
    assert "rotor 2.63e-05 + screw 9.865e-05" in out
    assert "box derived from [axis]: input = torque, u in N*m" in out
    flat = " ".join(out.split())
    assert ("no [controller] in the file: defaults c = 30 1/s, sample time 1 ms, reaching "
            "margin eta = 0.0446 N*m, boundary layer phi = 0.4712 rad/s, plan margin 0.0892 "
            "N*m") in flat
    assert "…" not in out and max(len(line) for line in out.splitlines()) <= 80
    # a [plant] file with [controller] prints neither
    paper = CliRunner().invoke(app, ["solve", "-m", "closed_form"]).stdout
    assert "no [controller]" not in paper and "derived from" not in paper


def test_solve_json_says_where_the_box_came_from():
    import json

    from typer.testing import CliRunner

    from bsopt.app import app

    result = CliRunner().invoke(app, ["solve", PHYSICAL_PAPER, "-m", "closed_form", "--json"])
    assert result.exit_code == 0, result.output
    p = json.loads(result.stdout)["problem"]
    assert (p["plant_source"], p["input_kind"], p["input_unit"], p["beta_unit"]) == (
        "axis", "voltage", "V", "V*s^2/rad")
    assert p["distance_m"] == 0.2 and p["controller_defaulted"] is False
    assert p["axis_parts"]["screw_inertia_kgm2"] == pytest.approx(
        math.pi * 7850 * 0.82 * 0.015**4 / 32, rel=1e-14)
    assert p["controller_note"] is None


def test_a_physical_axis_without_a_velocity_limit_is_warned_about(tmp_path):
    # Without limits.velocity_max_rad_s nothing bounds the plan's speed (a reviewer's
    # 32 mm x 1.2 m axis was planned at 8,860 rpm): every command that reads the file
    # says so on stderr, with the screw's permissible speed estimated from [axis].
    import json

    from typer.testing import CliRunner

    from ballscrew_opt.axis import unlimited_speed_warning
    from ballscrew_opt.problem_io import load_problem
    from ballscrew_opt.sizing.physics import critical_speed_rpm
    from bsopt.app import app

    text = (ROOT / "problems" / "table_20kg_physical.toml").read_text(encoding="utf-8")
    start = text.index("[limits]")
    end = text.find("\n[", start + 1)
    unlimited = tmp_path / "unlimited.toml"
    unlimited.write_text(text[:start] + (text[end + 1:] if end >= 0 else ""), encoding="utf-8")
    problem = load_problem(unlimited)
    assert problem.limits.velocity_max_rad_s == float("inf")
    rpm = float(critical_speed_rpm(0.8 * problem.axis.screw_diameter_m,
                                   problem.axis.screw_length_m, "fixed-supported"))
    assert f"{rpm:.0f} rpm" in unlimited_speed_warning(problem)
    assert unlimited_speed_warning(load_problem(ROOT / "problems" / "table_20kg_physical.toml")) \
        is None
    result = CliRunner().invoke(app, ["solve", str(unlimited), "-m", "closed_form"])
    assert result.exit_code == 0
    assert result.stderr.count("bsopt: warning:") == 1
    assert "limits.velocity_max_rad_s" in result.stderr
    assert "no limit" in result.stdout  # t_vmin is not 0 s
    data = json.loads(CliRunner().invoke(app, ["solve", str(unlimited), "-m", "exact",
                                                "--json"]).stdout)
    assert data["status"] == "optimal"


# --- [axis] guide_friction_force_n: the guides' dry friction (issue 18 item 9.10) ---------
def _with_guide_friction(tmp_path, force_n: float):
    """The 20 kg table's file with `axis.guide_friction_force_n = force_n`: (text, path)."""
    text = (ROOT / TABLE_20KG).read_text(encoding="utf-8").replace(
        "disturbance_torque_nm = 0.05",
        f"disturbance_torque_nm = 0.05\nguide_friction_force_n = {force_n!r}")
    path = tmp_path / "friction.toml"
    path.write_text(text, encoding="utf-8")
    return text, path


def test_guide_friction_force_is_the_plants_dry_friction_by_hand(tmp_path):
    # the 20 kg table with 20 N of guide friction: lead 10 mm, screw efficiency 0.9
    # (default), gain 1 +- 0.10. F l / 2 pi = 20 x 0.01 / 2 pi = 0.0318310 N m;
    # coulomb_max = 0.0318310 / (0.9 x 0.9) = 0.0392975, coulomb_min = 0.9 x 0.0318310 / 1.1
    # = 0.02604354 (input units = N m of command)
    text, path = _with_guide_friction(tmp_path, 20.0)
    p = load_problem(path)
    torque = 20.0 * 0.01 / (2 * math.pi)
    assert p.plant.coulomb_max == pytest.approx(torque / (0.9 * 0.9), rel=1e-12)
    assert p.plant.coulomb_min == pytest.approx(0.9 * torque / 1.1, rel=1e-12)
    assert p.plant.coulomb_max == pytest.approx(0.0392975, rel=1e-6)
    assert p.plant.coulomb_min == pytest.approx(0.02604354, rel=1e-6)
    # the rest of the box is the file's without the key; D unchanged (friction has its sign)
    plain = load_problem(TABLE_20KG)
    assert dataclasses.replace(p.plant, coulomb_min=0.0, coulomb_max=0.0) == plain.plant
    parts = describe_box(p)["parts"]
    assert parts["guide_friction_force_n"] == 20.0
    assert parts["coulomb_max"] == p.plant.coulomb_max
    # the key at its default 0 leaves the problem's digest as it was
    from ballscrew_opt.problem_io import problem_digest

    zero = tmp_path / "zero.toml"
    zero.write_text(text.replace("guide_friction_force_n = 20.0", "guide_friction_force_n = 0.0"),
                    encoding="utf-8")
    assert problem_digest(load_problem(zero)) == problem_digest(plain)
    assert problem_digest(p) != problem_digest(plain)


def test_guide_friction_force_must_not_be_negative(tmp_path):
    from ballscrew_opt.errors import SpecError

    _, path = _with_guide_friction(tmp_path, -1.0)
    with pytest.raises(SpecError, match=r"`axis.guide_friction_force_n` \(-1.0\) must be >= 0"):
        load_problem(path)
