"""The loader and the spec rules: every bad input gives one line naming key, value, rule."""

from __future__ import annotations

import dataclasses
import math

import pytest
from conftest import MINIMAL_TOML, write_problem

from ballscrew_opt import load_problem
from ballscrew_opt.errors import SpecError
from ballscrew_opt.problem_io import default_problem_path


def test_default_problem_has_the_papers_values(paper_problem):
    p = paper_problem
    assert p.move.distance_rad == pytest.approx(20 * math.pi, rel=1e-15)
    assert (p.plant.beta_min, p.plant.beta_max) == (6.9095e-4, 2.3320e-3)
    assert (p.plant.alpha_min, p.plant.alpha_max) == (5.9174e-3, 1.9971e-2)
    assert p.plant.disturbance_max == 0.03
    assert (p.input.u_min, p.input.u_max) == (-5.0, 5.0)
    assert (p.controller.c, p.controller.sample_time_s, p.controller.smc_gain_kd) == (
        7.3787, 0.905e-3, 0.05)
    # the paper's printed estimates (Section 5.1) follow from the printed ranges
    assert p.plant.beta_nominal == pytest.approx(1.5115e-3, rel=1e-4)
    assert p.plant.alpha_nominal == pytest.approx(1.2944e-2, rel=1e-4)
    assert p.plant.beta_halfwidth == pytest.approx(8.2051e-4, rel=1e-4)
    assert p.plant.alpha_halfwidth == pytest.approx(7.0270e-3, rel=1e-4)
    rig = p.rig
    assert (rig.lead_m, rig.screw_length_m, rig.screw_diameter_m, rig.nut_mass_kg) == (
        0.02, 0.82, 0.015, 0.5)
    assert (rig.encoder_counts_per_rev, rig.dac_bits) == (1000, 8)
    # 20 pi rad at 0.02 m/rev is 0.2 m of nut travel
    assert p.move.distance_rad / (2 * math.pi) * rig.lead_m == pytest.approx(0.2)
    assert default_problem_path().name == "choi_son_experiment.toml"


def test_minimal_file_takes_defaults(tmp_path):
    p = load_problem(write_problem(tmp_path, MINIMAL_TOML))
    # no input.feedback_margin: the default plan margin, 4 % of the 5 V half-range
    assert p.input.feedback_margin == pytest.approx(0.2, rel=1e-12)
    assert math.isinf(p.limits.velocity_max_rad_s)
    assert p.rig.lead_m is None


def _replace(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


# (edit of the minimal file, a fragment the one-line message must contain)
BAD_FILES = [
    ("missing key", lambda t: _replace(t, "beta_max = 2.3320e-3\n", ""),
     "`plant.beta_max` is missing"),
    ("unknown key", lambda t: _replace(t, "beta_max =", "beta_mx ="),
     "`plant.beta_mx` is not a known key; valid keys in [plant]: beta_min, beta_max, alpha_min"),
    ("unknown section", lambda t: t + "[plnt]\nx = 1\n", "`plnt` is not a known section"),
    ("missing section", lambda t: t.replace("[input]\nu_min = -5.0\nu_max = 5.0\n", ""),
     "section [input] is missing"),
    ("min > max", lambda t: _replace(t, "beta_min = 6.9095e-4", "beta_min = 0.003"),
     "`plant.beta_min` (0.003) must be <= `plant.beta_max` (0.002332)"),
    ("alpha min > max", lambda t: _replace(t, "alpha_min = 5.9174e-3", "alpha_min = 0.1"),
     "`plant.alpha_min` (0.1) must be <= `plant.alpha_max` (0.019971)"),
    ("u_min >= u_max", lambda t: _replace(t, "u_min = -5.0", "u_min = 6.0"),
     "`input.u_min` (6.0) must be < `input.u_max` (5.0)"),
    ("nan", lambda t: _replace(t, "disturbance_max = 0.03", "disturbance_max = nan"),
     "`plant.disturbance_max` (nan) must be a finite number"),
    ("inf", lambda t: _replace(t, "u_max = 5.0", "u_max = inf"),
     "`input.u_max` (inf) must be a finite number"),
    ("beta <= 0", lambda t: _replace(t, "beta_min = 6.9095e-4", "beta_min = 0.0"),
     "`plant.beta_min` (0.0) must be > 0"),
    ("alpha < 0", lambda t: _replace(t, "alpha_min = 5.9174e-3", "alpha_min = -1e-3"),
     "`plant.alpha_min` (-0.001) must be >= 0"),
    ("D < 0", lambda t: _replace(t, "disturbance_max = 0.03", "disturbance_max = -0.03"),
     "`plant.disturbance_max` (-0.03) must be >= 0"),
    ("sample time <= 0", lambda t: _replace(t, "sample_time_s = 0.905e-3", "sample_time_s = 0"),
     "`controller.sample_time_s` (0.0) must be > 0"),
    ("c <= 0", lambda t: _replace(t, "c = 7.3787", "c = -1"), "`controller.c` (-1.0) must be > 0"),
    ("distance 0", lambda t: _replace(t, "distance_rad = 62.83185307179586", "distance_rad = 0"),
     "`move.distance_rad` (0.0) must be non-zero"),
    ("not a number", lambda t: _replace(t, "u_max = 5.0", 'u_max = "five"'),
     "`input.u_max` ('five') must be a number"),
    ("bool", lambda t: _replace(t, "u_max = 5.0", "u_max = true"),
     "`input.u_max` (True) must be a number"),
    ("negative margin", lambda t: _replace(t, "u_max = 5.0", "u_max = 5.0\nfeedback_margin = -1"),
     "`input.feedback_margin` (-1.0) must be >= 0"),
    ("section not a table", lambda t: "move = 3\n" + t.replace("[move]\ndistance_rad = "
                                                              "62.83185307179586\n", ""),
     "`move` must be a table"),
    ("not TOML", lambda t: t + "this is = = not toml\n", "not valid TOML"),
]


@pytest.mark.parametrize("case, edit, fragment", BAD_FILES, ids=[c[0] for c in BAD_FILES])
def test_bad_file_gives_one_line_naming_the_key(tmp_path, case, edit, fragment):
    path = write_problem(tmp_path, edit(MINIMAL_TOML))
    with pytest.raises(SpecError) as info:
        load_problem(path)
    message = str(info.value)
    assert fragment in message
    assert "\n" not in message
    assert message.startswith(str(path))


def test_missing_file(tmp_path):
    with pytest.raises(SpecError, match="problem file does not exist"):
        load_problem(tmp_path / "nope.toml")


def test_directory_is_not_a_problem_file(tmp_path):
    with pytest.raises(SpecError, match="is a directory"):
        load_problem(tmp_path)


# --- physical problem files ([axis]) and the optional [controller] -----------------------
AXIS_TOML = """
[move]
distance_m = 0.5
[axis]
input = "torque"
rotor_inertia_kgm2 = 0.263e-4
screw_length_m = 0.8
screw_diameter_m = 0.020
lead_m = 0.010
load_mass_min_kg = 20.0
load_mass_max_kg = 25.0
torque_gain_tolerance = 0.1
[input]
u_min = -2.23
u_max = 2.23
"""

VOLTAGE_GAINS = (
    "torque_constant_min_nm_a = 0.29\ntorque_constant_max_nm_a = 0.43\n"
    "amplifier_gain_min_a_v = 0.13\namplifier_gain_max_a_v = 0.2\n"
)


def _axis(text: str, old: str, new: str) -> str:
    return _replace(text, old, new)


def _voltage(extra: str = "") -> str:
    return _replace(AXIS_TOML, 'input = "torque"\n', 'input = "voltage"\n' + VOLTAGE_GAINS
                    ).replace("torque_gain_tolerance = 0.1\n", extra)


# (edit of AXIS_TOML, a fragment the one-line message must contain)
BAD_AXIS_FILES = [
    ("plant and axis", lambda t: t + "[plant]\nbeta_min = 1e-4\nbeta_max = 2e-4\n"
     "alpha_min = 0\nalpha_max = 0\ndisturbance_max = 0\n",
     "[plant] and [axis] are both given: a problem gives exactly one of [plant]"),
    ("neither plant nor axis", lambda t: t.split("[axis]")[0] + "[input]" + t.split("[input]")[1],
     "section [plant] or [axis] is missing: a problem gives exactly one of [plant]"),
    ("unknown axis key", lambda t: _axis(t, "lead_m =", "lead_mm ="),
     "`axis.lead_mm` is not a known key; valid keys in [axis]: input, rotor_inertia_kgm2"),
    ("missing axis key", lambda t: _axis(t, "screw_length_m = 0.8\n", ""),
     "`axis.screw_length_m` is missing (required, a number)"),
    ("missing input kind", lambda t: _axis(t, 'input = "torque"\n', ""),
     "`axis.input` is missing (required, text)"),
    ("input kind not text", lambda t: _axis(t, 'input = "torque"', "input = 1"),
     "`axis.input` (1) must be a string"),
    ("unknown input kind", lambda t: _axis(t, 'input = "torque"', 'input = "force"'),
     "`axis.input` ('force') must be one of: voltage, current, torque"),
    ("rotor <= 0", lambda t: _axis(t, "rotor_inertia_kgm2 = 0.263e-4", "rotor_inertia_kgm2 = 0"),
     "`axis.rotor_inertia_kgm2` (0.0) must be > 0"),
    ("lead <= 0", lambda t: _axis(t, "lead_m = 0.010", "lead_m = -0.01"),
     "`axis.lead_m` (-0.01) must be > 0"),
    ("density <= 0", lambda t: t.replace("lead_m = 0.010",
                                         "lead_m = 0.010\nscrew_density_kg_m3 = 0"),
     "`axis.screw_density_kg_m3` (0.0) must be > 0"),
    ("mass min > max", lambda t: _axis(t, "load_mass_min_kg = 20.0", "load_mass_min_kg = 30.0"),
     "`axis.load_mass_min_kg` (30.0) must be <= `axis.load_mass_max_kg` (25.0)"),
    ("mass < 0", lambda t: _axis(t, "load_mass_min_kg = 20.0", "load_mass_min_kg = -1.0"),
     "`axis.load_mass_min_kg` (-1.0) must be >= 0"),
    ("damping min > max", lambda t: t.replace(
        "lead_m = 0.010", "lead_m = 0.010\nguide_damping_min_ns_m = 5\nguide_damping_max_ns_m = 1"),
     "`axis.guide_damping_min_ns_m` (5.0) must be <= `axis.guide_damping_max_ns_m` (1.0)"),
    ("damping < 0", lambda t: t.replace("lead_m = 0.010",
                                        "lead_m = 0.010\nmotor_damping_min_nms_rad = -1e-5"),
     "`axis.motor_damping_min_nms_rad` (-1e-05) must be >= 0"),
    ("inertia tolerance 1", lambda t: t.replace("lead_m = 0.010",
                                                "lead_m = 0.010\ninertia_tolerance = 1.0"),
     "`axis.inertia_tolerance` (1.0) must be in [0, 1)"),
    ("torque gain tolerance", lambda t: _axis(t, "torque_gain_tolerance = 0.1",
                                              "torque_gain_tolerance = -0.1"),
     "`axis.torque_gain_tolerance` (-0.1) must be in [0, 1)"),
    ("disturbance < 0", lambda t: t.replace("lead_m = 0.010",
                                            "lead_m = 0.010\ndisturbance_torque_nm = -0.1"),
     "`axis.disturbance_torque_nm` (-0.1) must be >= 0"),
    ("nan", lambda t: _axis(t, "screw_length_m = 0.8", "screw_length_m = nan"),
     "`axis.screw_length_m` (nan) must be a finite number"),
    ("torque with K_t", lambda t: t.replace("lead_m = 0.010",
                                            "lead_m = 0.010\ntorque_constant_min_nm_a = 0.3"),
     "`axis.torque_constant_min_nm_a` (0.3) does not apply with `axis.input` = 'torque'"),
    ("voltage without K_c", lambda t: _voltage().replace("amplifier_gain_max_a_v = 0.2\n", ""),
     "`axis.amplifier_gain_max_a_v` is missing (required, a number, with `axis.input` = "
     "'voltage')"),
    ("voltage with tolerance", lambda t: _voltage("torque_gain_tolerance = 0.1\n"),
     "`axis.torque_gain_tolerance` (0.1) does not apply with `axis.input` = 'voltage' (its "
     "gain comes from `torque_constant_min_nm_a`"),
    ("voltage K_t min > max", lambda t: _voltage().replace("torque_constant_min_nm_a = 0.29",
                                                           "torque_constant_min_nm_a = 0.5"),
     "`axis.torque_constant_min_nm_a` (0.5) must be <= `axis.torque_constant_max_nm_a` (0.43)"),
    ("voltage K_c <= 0", lambda t: _voltage().replace("amplifier_gain_min_a_v = 0.13",
                                                      "amplifier_gain_min_a_v = 0"),
     "`axis.amplifier_gain_min_a_v` (0.0) must be > 0"),
    ("current with K_c", lambda t: _voltage().replace('input = "voltage"', 'input = "current"'),
     "`axis.amplifier_gain_min_a_v` (0.13) does not apply with `axis.input` = 'current'"),
    ("both distances", lambda t: _axis(t, "distance_m = 0.5", "distance_m = 0.5\ndistance_rad = 3"),
     "`move.distance_rad` (3.0) and `move.distance_m` (0.5) are both given; give exactly one"),
    ("no distance", lambda t: _axis(t, "distance_m = 0.5\n", ""),
     "`move.distance_rad` is missing (required, a number; or give the nut travel "
     "`move.distance_m`"),
    ("distance_m zero", lambda t: _axis(t, "distance_m = 0.5", "distance_m = 0"),
     "`move.distance_m` (0.0) must be non-zero"),
    ("unknown move key", lambda t: _axis(t, "distance_m = 0.5", "distance_mm = 500"),
     "`move.distance_mm` is not a known key; valid keys in [move]: distance_rad, distance_m"),
    ("rig lead differs", lambda t: t + "[rig]\nlead_m = 0.02\n",
     "`rig.lead_m` (0.02) must equal `axis.lead_m` (0.01)"),
]


@pytest.mark.parametrize("case, edit, fragment", BAD_AXIS_FILES,
                         ids=[c[0] for c in BAD_AXIS_FILES])
def test_bad_axis_file_gives_one_line_naming_the_key(tmp_path, case, edit, fragment):
    path = write_problem(tmp_path, edit(AXIS_TOML))
    with pytest.raises(SpecError) as info:
        load_problem(path)
    message = str(info.value)
    assert fragment in message
    assert "\n" not in message
    assert message.startswith(str(path))


def test_distance_m_needs_a_lead_on_a_plant_file(tmp_path):
    text = _replace(MINIMAL_TOML, "distance_rad = 62.83185307179586", "distance_m = 0.2")
    with pytest.raises(SpecError, match=r"`move.distance_m` \(0.2\) needs the screw lead: give "
                                        r"`axis.lead_m` or `rig.lead_m`"):
        load_problem(write_problem(tmp_path, text))
    # with the rig's lead it is the paper's 20 pi rad
    p = load_problem(write_problem(tmp_path, text + "[rig]\nlead_m = 0.02\n"))
    assert p.move.distance_rad == pytest.approx(20 * math.pi, rel=1e-15)
    assert p.move.distance_m == 0.2


def test_axis_file_derives_the_box_and_keeps_the_physics(tmp_path):
    p = load_problem(write_problem(tmp_path, AXIS_TOML))
    assert p.plant_source == "axis" and p.input_kind == "torque"
    assert p.axis is not None and p.axis.lead_m == 0.01
    # 0.5 m at 10 mm/rev is 50 revolutions
    assert p.move.distance_rad == pytest.approx(50 * 2 * math.pi, rel=1e-15)
    # by hand: screw pi 7850 0.8 0.02^4 / 32, load M (l/2pi)^2, g in [0.9, 1.1]
    screw = math.pi * 7850 * 0.8 * 0.02**4 / 32
    r2 = (0.01 / (2 * math.pi)) ** 2
    assert p.plant.beta_min == pytest.approx((0.263e-4 + screw + 20 * r2) / 1.1, rel=1e-12)
    assert p.plant.beta_max == pytest.approx((0.263e-4 + screw + 25 * r2) / 0.9, rel=1e-12)
    assert (p.plant.alpha_min, p.plant.alpha_max, p.plant.disturbance_max) == (0.0, 0.0, 0.0)


def test_plant_file_records_its_source(paper_problem):
    assert paper_problem.plant_source == "plant"
    assert paper_problem.axis is None and paper_problem.input_kind is None
    assert paper_problem.move.distance_m is None


def test_no_controller_section_takes_the_documented_defaults(tmp_path):
    text = MINIMAL_TOML.replace("[controller]\nc = 7.3787\nsample_time_s = 0.905e-3\n", "")
    p = load_problem(write_problem(tmp_path, text))
    assert p.controller_defaulted and p.plan_margin_defaulted
    c = p.controller
    # the tuned paper setting (docs/simulation.md item 7): eta 0.1 V, c 30, margin 0.2 V; phi
    # = c * 1 % of a revolution (no encoder given) = 1.885 rad/s (tuned: 2 rad/s)
    assert (c.c, c.sample_time_s) == (30.0, 1e-3)
    assert c.boundary_layer_rad_s == pytest.approx(30 * 0.01 * 2 * math.pi, rel=1e-15)
    assert c.reaching_margin == pytest.approx(0.1, rel=1e-12)
    assert p.input.feedback_margin == pytest.approx(0.2, rel=1e-12)
    assert (c.smc_gain_kd, c.gsmc_lambda_per_s) == (0.05, None)
    from ballscrew_opt.problem_io import controller_defaults_note

    note = controller_defaults_note(p)
    assert note is not None and "\n" not in note
    assert "c = 30 1/s" in note and "eta = 0.1 u" in note and "plan margin 0.2 u" in note


def test_defaults_scale_with_the_input_range(tmp_path):
    # a torque input of +-2.23 N m: eta = 2 % and the plan margin 4 % of 2.23 N m
    p = load_problem(write_problem(tmp_path, AXIS_TOML))
    assert p.controller.reaching_margin == pytest.approx(0.02 * 2.23, rel=1e-12)
    assert p.input.feedback_margin == pytest.approx(0.04 * 2.23, rel=1e-12)
    from ballscrew_opt.problem_io import controller_defaults_note

    assert "eta = 0.0446 N*m" in controller_defaults_note(p)
    # phi = c * 10 encoder counts when the rig gives the encoder
    q = load_problem(write_problem(tmp_path, AXIS_TOML + "[rig]\nencoder_counts_per_rev = 4000\n"))
    assert q.controller.boundary_layer_rad_s == pytest.approx(30 * 10 * 2 * math.pi / 4000,
                                                              rel=1e-15)


def test_a_given_feedback_margin_is_kept_without_controller(tmp_path):
    text = MINIMAL_TOML.replace("[controller]\nc = 7.3787\nsample_time_s = 0.905e-3\n", "")
    text = _replace(text, "u_max = 5.0", "u_max = 5.0\nfeedback_margin = 0.0")
    p = load_problem(write_problem(tmp_path, text))
    assert p.controller_defaulted and not p.plan_margin_defaulted
    assert p.input.feedback_margin == 0.0


def test_a_full_controller_section_is_taken_as_written(tmp_path, paper_problem):
    text = _replace(MINIMAL_TOML, "sample_time_s = 0.905e-3\n", "sample_time_s = 0.905e-3\n"
                    "reaching_margin = 0.0\nboundary_layer_rad_s = 0.0\n")
    text = _replace(text, "u_max = 5.0", "u_max = 5.0\nfeedback_margin = 0.0")
    p = load_problem(write_problem(tmp_path, text))
    assert not p.controller_defaulted and not p.plan_margin_defaulted
    assert p.controller_keys_defaulted == ()
    c = p.controller
    assert (c.c, c.sample_time_s, c.reaching_margin, c.boundary_layer_rad_s) == (
        7.3787, 0.905e-3, 0.0, 0.0)
    assert p.input.feedback_margin == 0.0
    from ballscrew_opt.problem_io import controller_defaults_note

    assert controller_defaults_note(p) is None
    # the shipped paper files give every key: the paper's eq (4) as printed
    assert not paper_problem.controller_defaulted and not paper_problem.plan_margin_defaulted
    assert paper_problem.controller_keys_defaulted == ()
    assert controller_defaults_note(paper_problem) is None


# --- a [controller] that leaves keys out (issue 18 item 9.9) ------------------------------
def test_a_controller_with_only_the_sample_time_takes_every_other_default(tmp_path):
    text = MINIMAL_TOML.replace("c = 7.3787\nsample_time_s = 0.905e-3\n",
                                "sample_time_s = 0.5e-3\n")
    p = load_problem(write_problem(tmp_path, text))
    none = load_problem(write_problem(
        tmp_path, MINIMAL_TOML.replace("[controller]\nc = 7.3787\nsample_time_s = 0.905e-3\n",
                                       ""), "none.toml"))
    # by hand, +-5 V, no encoder: eta = 2 % of 5 V = 0.1 V, phi = 30 1/s x 1 % of a
    # revolution = 30 x 0.0628319 = 1.884956 rad/s, plan margin 4 % of 5 V = 0.2 V
    c = p.controller
    assert c.sample_time_s == 0.5e-3 and c.c == 30.0
    assert c.reaching_margin == pytest.approx(0.1, rel=1e-12)
    assert c.boundary_layer_rad_s == pytest.approx(1.884956, rel=1e-6)
    assert p.input.feedback_margin == pytest.approx(0.2, rel=1e-12)
    # ... the values a file without [controller] gets, but for the sample time it gives
    assert dataclasses.replace(c, sample_time_s=1e-3) == none.controller
    assert p.input.feedback_margin == none.input.feedback_margin
    assert not p.controller_defaulted and p.plan_margin_defaulted
    assert p.controller_keys_defaulted == ("c", "reaching_margin", "boundary_layer_rad_s")
    from ballscrew_opt.problem_io import controller_defaults_note

    assert controller_defaults_note(p) == (
        "[controller] leaves out c, reaching_margin, boundary_layer_rad_s; [input] leaves "
        "out feedback_margin: defaults c = 30 1/s, reaching margin eta = 0.1 u, boundary "
        "layer phi = 1.885 rad/s, plan margin 0.2 u (docs/problem_files.md)")


def test_a_full_controller_without_feedback_margin_says_so(tmp_path):
    from ballscrew_opt.problem_io import controller_defaults_note

    text = _replace(MINIMAL_TOML, "sample_time_s = 0.905e-3\n", "sample_time_s = 0.905e-3\n"
                    "reaching_margin = 0.0\nboundary_layer_rad_s = 0.0\n")
    p = load_problem(write_problem(tmp_path, text))
    assert p.controller_keys_defaulted == () and p.plan_margin_defaulted
    assert controller_defaults_note(p) == (
        "[input] leaves out feedback_margin: defaults plan margin 0.2 u (docs/problem_files.md)")


def test_a_partial_controller_keeps_what_it_gives(tmp_path):
    # c given: phi = c x band with the file's c (the error at rest stays in the band);
    # eta given 0 stays 0; input.feedback_margin given stays
    text = MINIMAL_TOML.replace("c = 7.3787\nsample_time_s = 0.905e-3\n",
                                "c = 80.0\nreaching_margin = 0.0\nsmc_gain_kd = 0.1\n")
    text = _replace(text, "u_max = 5.0", "u_max = 5.0\nfeedback_margin = 0.3")
    p = load_problem(write_problem(tmp_path, text + "[rig]\nencoder_counts_per_rev = 4000\n"))
    c = p.controller
    assert (c.c, c.reaching_margin, c.smc_gain_kd, c.sample_time_s) == (80.0, 0.0, 0.1, 1e-3)
    assert c.boundary_layer_rad_s == pytest.approx(80 * 10 * 2 * math.pi / 4000, rel=1e-15)
    assert p.input.feedback_margin == 0.3 and not p.plan_margin_defaulted
    assert p.controller_keys_defaulted == ("sample_time_s", "boundary_layer_rad_s")
    from ballscrew_opt.problem_io import controller_defaults_note

    assert controller_defaults_note(p) == (
        "[controller] leaves out sample_time_s, boundary_layer_rad_s: defaults sample time "
        "1 ms, boundary layer phi = 1.257 rad/s (docs/problem_files.md)")
