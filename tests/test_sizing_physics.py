"""Axis physics against vendor-catalogue formulas and worked numbers, and Section 5.1."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ballscrew_opt.errors import SpecError
from ballscrew_opt.problem_io import load_problem
from ballscrew_opt.sizing import physics

# THK Ball Screw General Catalog A15, "Permissible Rotational Speed", eq (7), simplified
# form N1 = lambda2 * d1 / lb^2 * 1e7 (rpm, mm) with the 0.8 safety factor included.
THK_LAMBDA2 = {
    "fixed-free": 3.4,
    "supported-supported": 9.7,
    "fixed-supported": 15.1,
    "fixed-fixed": 21.9,
}
# THK A15 "Permissible Axial Load", eq (5), simplified P1 = eta2 * d1^4 / la^2 * 1e4 (N, mm)
# with the 0.5 safety factor included (HIWIN/NSK print the same m = 1.3/5.1/10.2/20.3
# in kgf with 1e3).
THK_ETA2 = {
    "fixed-free": 1.3,
    "supported-supported": 5.1,
    "fixed-supported": 10.2,
    "fixed-fixed": 20.3,
}


@pytest.mark.parametrize("fixity", list(THK_LAMBDA2))
def test_critical_speed_matches_thk_simplified_coefficients(fixity):
    # Worked case: d1 = 26.4 mm (a 32 mm screw), lb = 1000 mm.
    # fixed-supported by hand: 15.1 * 26.4 / 1000^2 * 1e7 = 3986.4 rpm.
    thk_rpm = THK_LAMBDA2[fixity] * 26.4 / 1000.0**2 * 1e7
    ours = physics.critical_speed_rpm(0.0264, 1.0, fixity)
    # THK rounds lambda2 to 2-3 significant figures: 3.4 vs 3.44 from 1.875 is the
    # worst (1.3 %); the others agree to 0.5 %.
    assert ours == pytest.approx(thk_rpm, rel=0.015)


def test_critical_speed_fixed_supported_worked_number():
    # 60/(2 pi) * 0.8 * 3.927^2 * sqrt(2.06e11/7850) * d/4 / L^2 with d = 0.0264, L = 1:
    # 9.5493 * 0.8 * 15.4213 * 5122.7 * 0.0066 = 3983 rpm (THK simplified: 3986 rpm).
    assert physics.critical_speed_rpm(0.0264, 1.0, "fixed-supported") == pytest.approx(
        3983.0, rel=1e-3
    )
    # Without the safety factor the critical speed itself is 1/0.8 of that.
    assert physics.critical_speed_rpm(0.0264, 1.0, "fixed-supported", safety=1.0) == (
        pytest.approx(3983.0 / 0.8, rel=1e-3)
    )


@pytest.mark.parametrize("fixity", list(THK_ETA2))
def test_buckling_matches_thk_simplified_coefficients(fixity):
    # Worked case: d1 = 26.4 mm, la = 1000 mm; fixed-supported by hand:
    # 10.2 * 26.4^4 / 1000^2 * 1e4 = 10.2 * 485753 / 100 = 49547 N.
    thk_n = THK_ETA2[fixity] * 26.4**4 / 1000.0**2 * 1e4
    ours = physics.buckling_load_n(0.0264, 1.0, fixity)
    # THK's eta2 = 5.1 is the kgf coefficient 5.09 reused with N (x 10 instead of
    # x 9.81): from E = 2.06e5 N/mm^2 the N coefficient is 4.99, 2.2 % lower;
    # fixed-free 1.3 vs 1.25 is 4 % (rounding).
    assert ours == pytest.approx(thk_n, rel=0.045)
    assert ours < thk_n  # first principles is the conservative side of THK's rounding


def test_buckling_worked_number():
    # 0.5 * 2 * pi^2 * 2.06e11 * (pi * 0.0264^4 / 64) / 1^2
    # = 0.5 * 2 * 9.8696 * 2.06e11 * 2.3844e-8 = 48478 N.
    assert physics.buckling_load_n(0.0264, 1.0, "fixed-supported") == pytest.approx(
        48478.0, rel=1e-3
    )


def test_permissible_tensile_load_thk_eq_6_by_hand():
    # THK A15 eq (6): P = sigma A, sigma = 147 MPa, A = pi d_r^2 / 4 (the root section).
    # d_r = 12.5 mm: A = pi 12.5^2 / 4 = 122.72 mm^2, P = 147 x 122.72 = 18 040 N.
    assert physics.shaft_root_area_m2(0.0125) == pytest.approx(122.718e-6, rel=1e-5)
    assert physics.permissible_tensile_load_n(0.0125) == pytest.approx(18040.0, abs=1.0)
    # THK prints the same as P = 116 d_r^2 (d_r in mm): 116 x 12.5^2 = 18 125 N, its
    # coefficient 147 pi / 4 = 115.45 rounded up (+0.47 %).
    assert physics.permissible_tensile_load_n(0.0125) / 0.0125e3**2 == pytest.approx(
        115.45, abs=0.005)
    thk = 116.0 * 12.5**2
    assert physics.permissible_tensile_load_n(0.0125) == pytest.approx(thk, rel=0.0048)
    # vectorised, quadratic in d_r; another stress scales it
    d = np.array([0.0096, 0.0125, 0.0264])
    np.testing.assert_allclose(physics.permissible_tensile_load_n(d),
                               147e6 * math.pi * d**2 / 4, rtol=1e-14)
    assert physics.permissible_tensile_load_n(0.01, 100e6) == pytest.approx(
        100e6 * math.pi * 1e-4 / 4, rel=1e-14)


def test_screw_inertia_matches_thk_per_length_table():
    # THK A15 dimensional tables list the screw shaft's inertial moment per mm; for a
    # 20 mm shaft 1.23e-3 kg cm^2/mm (as recalled): 1 m of it is 1.23 kg cm^2 =
    # 1.23e-4 kg m^2. By hand: pi * 7850 * 1 * 0.02^4 / 32 = 1.2331e-4 kg m^2.
    j = physics.cylinder_inertia_kgm2(1.0, 0.020)
    assert j == pytest.approx(1.2331e-4, rel=1e-4)
    assert j == pytest.approx(1.23e-4, rel=0.005)


def test_reflected_mass_inertia_worked_number():
    # 60 kg on a 20 mm lead: 60 * (0.02 / 2 pi)^2 = 60 * 1.01321e-5 = 6.0793e-4 kg m^2.
    assert physics.reflected_mass_inertia_kgm2(60.0, 0.02) == pytest.approx(6.0793e-4, rel=1e-4)


def test_force_to_torque_and_preload_torque():
    # 100 N on a 10 mm lead at eta = 0.9: 100 * 0.01 / (2 pi 0.9) = 0.176839 N m.
    assert physics.force_to_torque_nm(100.0, 0.01, 0.9) == pytest.approx(0.176839, rel=1e-5)
    # THK preload torque, F_a0 = 300 N, lead 10 mm, d = 20 mm: tan b = 0.01/(pi 0.02) =
    # 0.159155; 0.05 * 0.159155^-0.5 * 300 * 0.01 / (2 pi) = 0.05 * 2.50663 * 0.477465
    # = 0.059842 N m.
    assert physics.preload_torque_nm(300.0, 0.01, 0.02) == pytest.approx(0.059842, rel=1e-4)


def test_l10_life_worked_number():
    # THK A15 "Service Life": L = (Ca / (fw Fa))^3 * 1e6 rev. Ca = 6900 N, Fa = 500 N,
    # fw = 1.2: (6900 / 600)^3 * 1e6 = 11.5^3 * 1e6 = 1.520875e9 rev.
    assert physics.l10_life_rev(6900.0, 500.0, 1.2) == pytest.approx(1.520875e9, rel=1e-12)


def test_mean_axial_load_cubic_mean():
    # THK A15 average axial load Fm = (sum F^3 l / sum l)^(1/3): loads 1000, 100, 500 N
    # over 1, 8, 1 rev: (1e9 + 8e6 + 1.25e8) / 10 = 1.133e8 -> 483.9 N.
    fm = physics.mean_axial_load_n(np.array([1000.0, 100.0, 500.0]), np.array([1.0, 8.0, 1.0]))
    assert fm == pytest.approx(1.133e8 ** (1 / 3), rel=1e-12)
    assert fm == pytest.approx(483.9, abs=0.05)


def test_dn_value():
    # 20 mm at 3500 rpm: DN = 70000 (THK's limit for precision screws, as used here).
    assert physics.dn_value(0.020, 3500.0) == pytest.approx(70000.0)


def test_preloaded_nut_load():
    # Below release: F0 (1 + F/(2^1.5 F0))^1.5; at F = 0 the nut carries the preload.
    assert physics.preloaded_nut_load_n(0.0, 300.0) == pytest.approx(300.0)
    f = physics.preloaded_nut_load_n(300.0, 300.0)
    assert f == pytest.approx(300.0 * (1 + 1 / 2**1.5) ** 1.5)
    # Continuous at the release load 2^1.5 F0, and the plain load above it.
    release = 2**1.5 * 300.0
    assert physics.preloaded_nut_load_n(release * (1 - 1e-9), 300.0) == pytest.approx(release)
    assert physics.preloaded_nut_load_n(2 * release, 300.0) == pytest.approx(2 * release)
    assert physics.preloaded_nut_load_n(123.0, 0.0) == pytest.approx(123.0)


def test_unknown_end_fixity_is_a_spec_error():
    with pytest.raises(SpecError, match=r"`end_fixity` \('fixed-loose'\) must be one of"):
        physics.critical_speed_rpm(0.01, 1.0, "fixed-loose")


def test_interval_arithmetic():
    a = physics.Interval(1.0, 2.0)
    b = physics.Interval(4.0, 8.0)
    assert (a + b) == physics.Interval(5.0, 10.0)
    assert (a * b) == physics.Interval(4.0, 16.0)
    assert (a / b) == physics.Interval(0.125, 0.5)
    with pytest.raises(SpecError):
        physics.Interval(2.0, 1.0)
    with pytest.raises(SpecError):
        a / physics.Interval(-1.0, 1.0)


def test_section_5_1_reproduction():
    rep = physics.reproduce_section_5_1(load_problem().rig)
    # beta_max = J_max / (Kt_min Kc_min) = 8.8940e-5 / (0.29026 * 0.13140) = 2.33192e-3
    # and alpha_max = 7.6170e-4 / 0.0381402 = 1.99711e-2: the printed values to 4 digits.
    assert rep.interval["beta_max"] == pytest.approx(2.33192e-3, rel=1e-5)
    assert rep.relative_difference["beta_max"] == pytest.approx(0.0, abs=1e-4)
    assert rep.relative_difference["alpha_max"] == pytest.approx(0.0, abs=1e-4)
    # beta_min = 5.9293e-5 / (0.42528 * 0.19710) = 7.0737e-4, 2.4 % above the printed
    # 6.9095e-4 (docs/paper.md: the printed minima are about 2.4 % lower); same for alpha.
    assert rep.interval["beta_min"] == pytest.approx(7.0737e-4, rel=1e-4)
    assert rep.relative_difference["beta_min"] == pytest.approx(0.0238, abs=0.001)
    assert rep.relative_difference["alpha_min"] == pytest.approx(0.0238, abs=0.001)


def test_plant_box_from_physics_is_interval_division():
    box = physics.plant_box_from_physics(
        physics.Interval(1e-4, 2e-4), physics.Interval(1e-3, 3e-3), physics.Interval(0.9, 1.1),
        0.05,
    )
    assert box.beta_min == pytest.approx(1e-4 / 1.1)
    assert box.beta_max == pytest.approx(2e-4 / 0.9)
    assert box.alpha_min == pytest.approx(1e-3 / 1.1)
    assert box.alpha_max == pytest.approx(3e-3 / 0.9)
    assert box.disturbance_max == pytest.approx(0.05 / 0.9)
    assert math.isfinite(box.beta_nominal)
