"""bsopt's sizing numbers against published vendor selection examples, quantity by quantity.

Each example is a spec with one-row catalogues under tests/data/vendor_examples/ (the
files cite the source: vendor, document, section, page, public copy). Tolerances come
from the rounding of the printed numbers; where bsopt differs by a documented
convention (g = 9.80665 against the example's 9.8), the test says so.

Sources (see docs/sizing.md, "Published examples"):

* Yaskawa Sigma-II Series SGMVH User's Manual, 11.1.1 Selection Example for Speed
  Control (p. 11-2): speed diagram, rotation speed, load torque, load inertias.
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
