"""bsopt's sizing numbers against published vendor selection examples, quantity by quantity.

Each example is a spec with one-row catalogues under tests/data/vendor_examples/ (the
files cite the source: vendor, document, section, page, public copy). Tolerances come
from the rounding of the printed numbers; where bsopt differs by a documented
convention (g = 9.80665 against the example's 9.8), the test says so.

Sources (see docs/sizing.md, "Published examples"):

* Yaskawa Sigma-II Series SGMVH User's Manual, 11.1.1 Selection Example for Speed
  Control (p. 11-2): speed diagram, rotation speed, load torque, load inertias.
* Yaskawa Sigma-V Series (E-V-MD) User's Manual, 2.2.2 Selection Calculations (p. 2-5):
  the same kind of axis through a 1/2 gear (R = 2) -- motor and screw speeds, load
  torque and inertias at the motor shaft (issue 20 item 4).
* THK LM Guide Actuator KR, catalogue No. 209-6E, Examples of Rated Life Span
  Calculations (p. 12): buckling load of the ball screw over the mounting span.
* FANUC AC Servo Motor alpha-i/alpha-iS series Descriptions B-65262EN/03, 3.2.1
  Calculating the Load Torque: axial friction force and constant load torque.
* MISUMI FA Mechanical Components Economy Series, Technical Data "Selection of Ball
  Screws" 2 and 3 (2025 Thailand e-catalogue pp. 1676-1678; the critical-speed example
  also in the 2022 edition p. 991): allowable axial load, allowable rotational speed
  (critical speed x 0.8) and life hours, each a worked example with its numbers. They
  give the quantities directly (root diameter, span, mean load, mean speed), not an axis,
  so they are direct calls of the physics functions.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ballscrew_opt.sizing import physics
from ballscrew_opt.sizing.catalogue import load_catalogue
from ballscrew_opt.sizing.evaluate import _evaluate_block, candidate_grid
from ballscrew_opt.sizing.spec import load_sizing_spec

DATA = Path(__file__).parent / "data" / "vendor_examples"


def _one(spec_name: str, screw_csv: str):
    spec = load_sizing_spec(DATA / spec_name)
    motors = load_catalogue(DATA / "motor_standin.csv")
    screws = load_catalogue(DATA / screw_csv)
    block = _evaluate_block(spec, candidate_grid(motors, screws), detail=True)
    phases = {(p["segment"], p["phase"]): p for p in block.pop("_phases")}
    return spec, {k: v[0] for k, v in block.items()}, phases


def _printed(value: float, printed: float, last_digit: float) -> bool:
    """bsopt's value rounds to the printed one: |value - printed| <= half the last digit."""
    return abs(value - printed) <= 0.5 * last_digit * (1 + 1e-9)


def test_yaskawa_sigma2_speed_control_example():
    _, col, ph = _one("yaskawa_sigma2_speed_control.toml", "yaskawa_sigma2_screw.csv")
    # (1) speed diagram: t_a = t_d = 0.1 s, t_c = 1.0 s, cycle t = 60/40 = 1.5 s.
    assert ph[(0, "accelerate")]["duration_s"][0] == pytest.approx(0.1, rel=1e-12)
    assert ph[(0, "decelerate")]["duration_s"][0] == pytest.approx(0.1, rel=1e-12)
    assert ph[(0, "constant speed")]["duration_s"][0] == pytest.approx(1.0, rel=1e-12)
    assert col["cycle_time_s"] == pytest.approx(1.5, rel=1e-12)
    # (2) rotation speed N = V / P_B = 15 / 0.01 = 1500 min^-1 (exact in the example).
    assert col["peak_speed_rpm"] == pytest.approx(1500.0, rel=1e-12)
    # (3) load torque T_L = 9.8 mu M P_B / (2 pi eta) = 1.73 N m (printed to 0.01).
    # bsopt uses g = 9.80665 (0.07 % above the example's 9.8): 1.7342 still rounds to 1.73.
    t_l = ph[(0, "constant speed")]["torque_nm"][0]
    assert _printed(t_l, 1.73, 0.01)
    # (4) inertias, printed to 0.1e-4 kg m^2: J_L1 = M (P_B/2pi)^2 = 12.7e-4,
    # J_B = pi/32 rho L_B D_B^4 = 27.7e-4 (rho = 7.87e3 as in the example), J_C = 4.5e-4,
    # J_L = 44.9e-4.
    j_l1 = col["load_inertia_kgm2"] - col["screw_inertia_kgm2"] - 4.5e-4
    assert _printed(j_l1 * 1e4, 12.7, 0.1)
    assert _printed(col["screw_inertia_kgm2"] * 1e4, 27.7, 0.1)
    assert _printed(col["load_inertia_kgm2"] * 1e4, 44.9, 0.1)


def test_yaskawa_sigma5_geared_example():
    # A 1/2 gear (R = 2 motor turns per screw turn) between motor and screw: every
    # printed figure within 1 % (the acceptance of issue 20 item 4), and to its rounding.
    spec, col, ph = _one("yaskawa_sigma5_gear.toml", "yaskawa_sigma5_screw.csv")
    # (2) n_L = v_L / P_B = 15 / 0.01 = 1500 min^-1 at the screw, n_M = n_L R = 3000 at the
    # motor (exact in the example); the trapezoid cruises at 0.275 / 1.1 s = 0.25 m/s.
    assert col["peak_speed_rpm"] == pytest.approx(3000.0, rel=1e-12)
    assert col["screw_peak_speed_rpm"] == pytest.approx(1500.0, rel=1e-12)
    # The screw-side checks run at the screw's speed, the motor-side ones at the motor's:
    # DN = 1.05 x 20 mm (d_m estimated) x 1500 = 31 500 of the row's 70 000.
    assert col["util_dn_value"] == pytest.approx(1.05 * 20.0 * 1500.0 / 70000.0, rel=1e-12)
    assert col["util_critical_speed"] == pytest.approx(1500.0 / col["critical_speed_rpm"],
                                                       rel=1e-12)
    assert col["util_motor_speed"] == pytest.approx(3000.0 / 6000.0, rel=1e-12)  # stand-in
    # (3) T_L = 9.8 mu m P_B / (2 pi R eta) = 9.8 x 0.2 x 250 x 0.01 / (2 pi 2 x 0.9) =
    # 0.4332, printed 0.43; bsopt's g = 9.80665 gives 0.43355 (+0.07 % on the unrounded
    # value, +0.83 % on the printed one, which it still rounds to).
    t_l = ph[(0, "constant speed")]["torque_nm"][0]
    assert t_l == pytest.approx(9.8 * 0.2 * 250 * 0.01 / (2 * math.pi * 2 * 0.9), rel=1e-3)
    assert t_l == pytest.approx(0.43, rel=0.01) and _printed(t_l, 0.43, 0.01)
    # (4) inertias at the motor shaft, printed to 0.01e-4 kg m^2:
    # J_L1 = m (P_B / (2 pi R))^2 = 250 (0.01 / 4 pi)^2 = 1.583e-4 (printed 1.58e-4),
    # J_B = pi/32 rho l_B d_B^4 / R^2 = 0.309e-4 (printed 0.31e-4), J_G = 0.40e-4,
    # J_L = J_L1 + J_B + J_G = 2.292e-4 (printed 2.29e-4).
    j_b = col["screw_inertia_kgm2"] / 2.0**2  # the column is the screw's own, at the screw
    j_l1 = col["load_inertia_kgm2"] - j_b - 0.40e-4
    for value, printed in ((j_l1, 1.58e-4), (j_b, 0.31e-4), (col["load_inertia_kgm2"], 2.29e-4)):
        assert value == pytest.approx(printed, rel=0.01)
        assert _printed(value * 1e4, printed * 1e4, 0.01)
    # (5) load moving power P_O = 2 pi n_M T_L / 60 = 135 W (printed, from T_L = 0.43):
    # bsopt's unrounded T_L gives 136.2 W (+0.9 %).
    assert 2 * math.pi * 3000 / 60 * t_l == pytest.approx(135.0, rel=0.01)
    # The move in motor angle: 2 pi x 0.275 m x R / P_B = 345.58 rad.
    assert col["distance_rad"] == pytest.approx(2 * math.pi * 0.275 * 2 / 0.01, rel=1e-12)


def test_gear_stage_is_an_axis_of_lead_l_over_r_by_hand():
    # Seen from the motor, a gear stage of ratio R and efficiency eta_g is a screw of lead
    # l / R and efficiency eta eta_g whose rotating screw-side parts count 1 / R^2; a
    # hand-made ungeared twin (lead 5 mm, J_screw and J_coupling / 4 moved into the
    # coupling key, eta 0.9 x 0.95) must give the same box, torques and motor speeds.
    import dataclasses

    from ballscrew_opt.sizing.evaluate import Candidates
    from ballscrew_opt.sizing.spec import sizing_spec_from_dict

    base = {"move": {"stroke_m": 0.2, "move_time_s": 0.5, "dwell_s": 0.2},
            "load": {"mass_min_kg": 20.0, "mass_max_kg": 30.0, "orientation": "vertical",
                     "guide_friction_force_n": 20.0, "guide_friction_force_min_n": 10.0,
                     "external_force_n": 15.0, "guide_damping_max_ns_m": 50.0},
            "drive": {"overall_length_m": 0.6, "coupling_inertia_kgm2": 4.0e-5,
                      "inertia_tolerance": 0.1, "torque_gain_tolerance": 0.05,
                      "motor_damping_max_nms_rad": 1e-4, "screw_damping_max_nms_rad": 4e-4,
                      "efficiency": 0.9}}
    geared = sizing_spec_from_dict({**base, "drive": {**base["drive"], "gear_ratio": 2.0,
                                                      "gear_efficiency": 0.95,
                                                      "gear_inertia_kgm2": 1.0e-5}})
    motor = {"rated_power_w": 400.0, "rated_torque_nm": 1.27, "peak_torque_nm": 4.46,
             "rotor_inertia_kgm2": 0.67e-4, "rated_speed_rpm": 3000.0, "max_speed_rpm": 6000.0}
    screw = {"nominal_diameter_m": 0.02, "root_diameter_m": 0.017, "dynamic_load_rating_n": 2e4,
             "static_load_rating_n": 4e4, "dn_limit_mm_rpm": 7e4}
    c_geared = Candidates.from_arrays(**motor, **screw, lead_m=0.01)
    j_screw = math.pi * 7850.0 * 0.6 * 0.02**4 / 32  # 7.3984e-6 kg m^2 at the screw
    twin = sizing_spec_from_dict({**base, "drive": {
        **base["drive"], "efficiency": 0.9 * 0.95, "screw_density_kg_m3": 1e-9,
        "coupling_inertia_kgm2": 1.0e-5 + (j_screw + 4.0e-5) / 4,
        "screw_damping_max_nms_rad": 4e-4 / 4}})
    c_twin = Candidates.from_arrays(**motor, **screw, lead_m=0.005)
    g = _evaluate_block(geared, c_geared)
    t = _evaluate_block(twin, c_twin)
    for key in ("beta_min", "beta_max", "alpha_max", "disturbance_max_nm", "coulomb_min_nm",
                "coulomb_max_nm", "constant_load_min_nm", "constant_load_max_nm",
                "worst_case_time_s", "required_torque_time_optimal_nm", "rms_torque_nm",
                "peak_speed_rpm", "hold_torque_nm", "max_axial_load_n", "distance_rad"):
        # 1e-9: the twin's shaft of density 1e-9 kg/m^3 adds ~1e-18 kg m^2
        np.testing.assert_allclose(g[key], t[key], rtol=1e-9, err_msg=key)
    # The preload drag is the one term that does not reduce to the twin (its lead angle
    # is the screw's): with no preload here, none. The screw-side speeds are the screw's.
    assert g["screw_peak_speed_rpm"][0] == pytest.approx(g["peak_speed_rpm"][0] / 2, rel=1e-12)
    assert dataclasses.asdict(geared.drive)["gear_ratio"] == 2.0


def test_gear_keys_are_checked():
    from ballscrew_opt.errors import SpecError
    from ballscrew_opt.sizing.spec import sizing_spec_from_dict

    base = {"move": {"stroke_m": 0.2, "move_time_s": 0.5},
            "load": {"mass_min_kg": 1.0, "mass_max_kg": 2.0},
            "drive": {"overall_length_m": 0.5}}
    for key, value, rule in (("gear_ratio", 0.0, "must be > 0"),
                             ("gear_efficiency", 1.2, r"must be in \(0, 1\]"),
                             ("gear_inertia_kgm2", -1e-6, "must be >= 0")):
        with pytest.raises(SpecError, match=rf"^`drive.{key}` \({value!r}\) {rule}$"):
            sizing_spec_from_dict({**base, "drive": {**base["drive"], key: value}})


def test_thk_kr_buckling_over_the_mounting_span():
    spec, col, _ = _one("thk_kr_buckling.toml", "thk_kr_screw.csv")
    # P1 = 4 pi^2 2.06e5 (pi 17.5^4 / 64) / 1300^2 x 0.5 = 11 077 N; printed "11000 N"
    # (two significant figures: +-500 N). The buckling span and fixity are the example's,
    # not the overall length (1.4 m) and end fixity (fixed-supported) of the spec.
    assert _printed(col["buckling_load_n"], 11000.0, 1000.0)
    i_mm4 = math.pi * 17.5**4 / 64
    hand = 4 * math.pi**2 * 2.06e5 * i_mm4 / 1300**2 * 0.5
    assert col["buckling_load_n"] == pytest.approx(hand, rel=1e-12)
    # With the fallback (overall 1.4 m, fixed-supported: N = 2) it would be 4 776 N.
    assert spec.drive.buckling_span_m == 1.3 and spec.drive.buckling_end_fixity == "fixed-fixed"


def test_fanuc_alpha_i_constant_load_torque():
    _, _, ph = _one("fanuc_alpha_i_load_torque.toml", "fanuc_screw.csv")
    cruise = ph[(0, "constant speed")]
    # F = mu (W + F_g) = 612.5 N printed; bsopt's W = 1200 x 9.80665 = 11768 N (the
    # example's g = 9.8): 612.9 N, 0.06 % above (convention, not rounding).
    assert cruise["axial_force_n"][0] == pytest.approx(612.5, rel=1e-3)
    # T_m = F l / (2 pi eta) + T_f = 3.0 N m printed to 0.1.
    assert _printed(cruise["torque_nm"][0], 3.0, 0.1)
    assert cruise["torque_nm"][0] == pytest.approx(612.9 * 0.02 / (2 * math.pi * 0.9) + 0.8,
                                                   rel=1e-3)


def test_examples_are_signed_per_direction():
    # Moving back (-1) reverses friction, not gravity: the same Yaskawa axis driven back
    # needs -T_L at constant speed.
    spec = load_sizing_spec(DATA / "yaskawa_sigma2_speed_control.toml")
    import dataclasses

    back = dataclasses.replace(spec.cycle[0], direction=-1.0)
    spec_back = dataclasses.replace(spec, cycle=(back, spec.cycle[1]))
    motors = load_catalogue(DATA / "motor_standin.csv")
    screws = load_catalogue(DATA / "yaskawa_sigma2_screw.csv")
    block = _evaluate_block(spec_back, candidate_grid(motors, screws), detail=True)
    cruise = next(p for p in block["_phases"] if p["phase"] == "constant speed")
    assert np.isclose(cruise["torque_nm"][0], -0.2 * 500 * 9.80665 * 0.01 / (2 * math.pi * 0.9))


# --- MISUMI "Selection of Ball Screws", technical data (direct physics calls) ---------
# Sources (public copies of the catalogue pages):
#   th.c.misumi-ec.com/book/THA_EconomySeries_e-catalog2025/files/basic-html/page1676.html
#     (4. Allowable Axial Load, calculation example),
#   .../page1677.html (5-1. Critical Speed, "Allowable Rotational Speed Calculation
#     Example"; same example in ebookservicepro.com/showcase/2023/Misumi2022/files/
#     basic-html/page991.html),
#   .../page1678.html (6-1. Life Hours, "Life Calculation Example").
# MISUMI writes each formula with a rounded coefficient: m = 10 (buckling,
# fixed-supported) and g = 15.1 (critical speed, fixed-supported, 0.8 included), and
# prints the result of that coefficient. bsopt computes the coefficient from E, rho and
# lambda/N (physics.py); the tests below rescale the printed value by the ratio of the
# coefficients (a documented convention), then allow the printed rounding.

MISUMI_ROOT_DIAMETER_M = 0.0125  # printed "Screw Shaft Root Diameter d 12.5" (shaft 15 mm, lead 5)


def test_misumi_allowable_axial_load_example():
    # Printed: P = m d^4 / l^2 x 10^4 = 10 x 12.5^4 / 820^2 x 10^4 = 3630 N, fixed-supported,
    # l = 820 mm between the points of the buckling load.
    p_n = physics.buckling_load_n(MISUMI_ROOT_DIAMETER_M, 0.820, "fixed-supported")
    # bsopt's coefficient: 0.5 x N pi^2 E (pi/64) / 1e4 with N = 2, E = 2.06e5 N/mm^2 = 9.980;
    # MISUMI rounds it to m = 10 (0.20 % above). The unrounded printed formula gives
    # 3630.9 N; "3630" is printed to 10 N (+-5 N).
    m_bsopt = 0.5 * 2.0 * math.pi**2 * 2.06e5 * (math.pi / 64.0) / 1e4
    assert m_bsopt == pytest.approx(9.980, abs=5e-4)
    assert _printed(p_n, 3630.0 * m_bsopt / 10.0, 10.0)
    # and, without the rescaling, within the rounding of m = 10 (printed as an integer,
    # +-0.5, +-5 %):
    assert abs(p_n / 3630.0 - 1.0) <= 0.5 / 10.0
    assert p_n == pytest.approx(3623.7, abs=0.1)  # bsopt's value, 0.17 % below the print


def test_misumi_allowable_rotational_speed_example():
    # Printed: N_c = g d / l^2 x 10^7 = 15.1 x 12.5 / 790^2 x 10^7 = 3024 min^-1,
    # fixed-supported, l = 790 mm between the supports, safety factor 0.8 included.
    n_rpm = physics.critical_speed_rpm(MISUMI_ROOT_DIAMETER_M, 0.790, "fixed-supported")
    # bsopt's coefficient: 0.8 x 60 lambda^2 / (2 pi) x sqrt(E / rho) / 4 in mm units with
    # lambda = 3.927 and rho = 7.85e3 kg/m^3 (physics.STEEL_DENSITY_KG_M3): 15.088. MISUMI's
    # g = 15.1 is printed to three figures (+-0.05, +-0.33 %) and its own table lists
    # rho = 7.8e-6 kg/mm^3 (which would give 15.14); bsopt's 15.088 lies inside g's rounding.
    g_hand = (0.8 * 60.0 / (2 * math.pi) * 3.927**2 * math.sqrt(2.06e11 / 7.85e3) * 1e3 / 4.0
              / 1e7)
    assert g_hand == pytest.approx(15.088, abs=5e-4)
    assert abs(g_hand - 15.1) <= 0.05
    # bsopt against the print, with the print rescaled by the coefficient ratio (the
    # unrounded print is 3024.36, printed to 1 min^-1: +-0.5).
    assert _printed(n_rpm, 3024.0 * g_hand / 15.1, 1.0)
    # and, without the rescaling, within g's rounding plus the print's:
    assert abs(n_rpm - 3024.0) <= 3024.0 * 0.05 / 15.1 + 0.5
    assert n_rpm == pytest.approx(3021.9, abs=0.1)  # bsopt's value, 0.07 % below the print


def test_misumi_life_hours_example():
    # Printed: model BSS1520 (shaft 15 mm), C = 4400 N, mean axial load P_m = 250 N, mean
    # speed N_m = 2118 min^-1, work factor f_w = 1.2:
    # L_h = 10^6 / (60 N_m) (C / (P_m f_w))^3 = 24824 h.
    l10_rev = physics.l10_life_rev(4400.0, 250.0, 1.2)
    hours = l10_rev / (60.0 * 2118.0)
    # The printed inputs give 24 826.6 h exactly; the print is 2.6 h (0.011 %) lower, as
    # from rounding an intermediate (e.g. 10^6 / 127 080 = 7.869). Tolerance 0.02 %: that
    # intermediate rounding, not a free margin.
    assert hours == pytest.approx(24824.0, rel=2e-4)
    assert l10_rev == pytest.approx((4400.0 / 300.0) ** 3 * 1e6, rel=1e-12)


# --- THK vertical conveyance system (hold torque convention, issue 20) -------------
def _thk_vertical(hold_rule: str):
    import dataclasses

    spec = load_sizing_spec(DATA / "thk_vertical_conveyance.toml")
    spec = dataclasses.replace(spec, margins=dataclasses.replace(spec.margins,
                                                                 hold_rule=hold_rule))
    block = _evaluate_block(spec, candidate_grid(
        load_catalogue(DATA / "thk_vertical_motor.csv"),
        load_catalogue(DATA / "thk_vertical_screw.csv")), detail=True)
    raw = block.pop("_phases")
    phases = [(p["segment"], p["phase"], float(p["torque_nm"][0])) for p in raw]
    regen = {(p["segment"], p["phase"]): float(p["regen_energy_j"][0]) for p in raw}
    block["_regen"] = [regen]
    return {k: v[0] for k, v in block.items()}, phases


def test_thk_vertical_conveyance_with_thks_hold_rule():
    col, phases = _thk_vertical("thk")
    torque = {(seg, name): t for seg, name, t in phases}
    # The acceptance of issue 20: T_s and T_rms within 0.5 % of the printed 0.658 N m
    # and 0.743 N m. bsopt's g = 9.80665 (THK's 9.8) puts T_s 0.07 % above:
    # (40 x 9.80665 - 20) x 0.01 / (2 pi 0.9) = 0.65831 N m.
    t_s = torque[(2, "dwell servo")]
    assert t_s == pytest.approx((40 * 9.80665 - 20) * 0.01 / (2 * math.pi * 0.9), rel=1e-12)
    assert t_s == pytest.approx(0.658, rel=5e-3)
    assert col["rms_torque_nm"] == pytest.approx(0.743, rel=5e-3)
    # Each printed phase torque: J = 5e-5 + 3.121e-5 (screw, rho 7850) + 50 (0.01/2pi)^2
    # = 2.079e-4 kg m^2 (THK prints 1.58e-4 for screw + load), alpha = 2 pi 1800 / 60 /
    # 0.2 = 942.5 rad/s^2, J alpha = 0.1959 N m, which THK rounds to T3 = 0.2 before
    # adding it to T1 = 0.9019 (printed 0.9) and T2 = 0.8317 (printed 0.83): so each sum
    # may differ from its print by the print's half digit (0.005) + the two roundings
    # (0.0041 + 0.0019) = 0.011 N m.
    assert _printed(col["load_inertia_kgm2"] * 1e4, 1.58, 0.01)
    for key, printed in (((0, "accelerate"), 1.1), ((0, "constant speed"), 0.9),
                         ((0, "decelerate"), 0.7), ((1, "accelerate"), 0.63),
                         ((1, "constant speed"), 0.83), ((1, "decelerate"), 1.03)):
        # bsopt signs torques in the forward (up) direction; THK prints the down
        # stroke's torques, which hold the load back, as positive too: here all
        # positive (gravity outweighs every down-stroke term).
        assert abs(torque[key] - printed) <= 0.011, (key, torque[key])
    assert col["cycle_time_s"] == pytest.approx(12.0, rel=1e-12)
    # Regeneration's convention (issue 20 item 7), by hand: lowering at constant speed
    # over 0.3 x 1.8 = 0.54 m the motor holds back (m g - f) = 50 x 9.80665 - 20 N; its
    # torque carries 1/eta and the energy is multiplied by eta, so it returns F x =
    # 470.33 x 0.54 = 253.98 J (no screw loss, no reverse efficiency).
    regen = col["_regen"]
    assert regen[(1, "constant speed")] == pytest.approx((50 * 9.80665 - 20) * 0.54, rel=1e-9)
    assert regen[(0, "constant speed")] == 0.0  # lifting returns nothing


def test_thk_vertical_conveyance_with_the_conservative_hold_rule():
    # bsopt's default does not credit the guide friction while holding: T_s = m g l /
    # (2 pi eta) = 40 x 9.80665 x 0.01 / (2 pi 0.9) = 0.69368 N m, 5.4 % above THK's; the
    # RMS rises with it to 0.7638 N m, 2.8 % above THK's (hand: the six move phases
    # sum T^2 t = 3.342 N^2 m^2 s, + 0.69368^2 x 7.6 = 3.657, over 12 s: sqrt(0.5833)).
    col, phases = _thk_vertical("conservative")
    t_s = next(t for seg, name, t in phases if name == "dwell servo")
    assert t_s == pytest.approx(40 * 9.80665 * 0.01 / (2 * math.pi * 0.9), rel=1e-12)
    thk, _ = _thk_vertical("thk")
    t_s_thk = (40 * 9.80665 - 20) * 0.01 / (2 * math.pi * 0.9)
    moves_sq = thk["rms_torque_nm"] ** 2 * 12.0 - t_s_thk**2 * 7.6  # the six move phases
    assert col["rms_torque_nm"] == pytest.approx(math.sqrt((moves_sq + t_s**2 * 7.6) / 12.0),
                                                 rel=1e-12)
    assert col["rms_torque_nm"] == pytest.approx(0.7638, abs=2e-4)
