"""Checks and ranking on a small hand-checked catalogue; cross-checks with the scalar planner."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ballscrew_opt.envelope import Envelope
from ballscrew_opt.errors import InfeasibleError
from ballscrew_opt.planning.exact import exact_plan
from ballscrew_opt.sizing.catalogue import catalogue_from_text, load_catalogues
from ballscrew_opt.sizing.evaluate import (
    axis_arrays,
    candidate_grid,
    evaluate_candidates,
    speed_limits,
)
from ballscrew_opt.sizing.result import CHECKS
from ballscrew_opt.sizing.run import size_axis
from ballscrew_opt.sizing.spec import load_sizing_spec, sizing_spec_from_dict
from ballscrew_opt.spec import PlantBox

MOTORS_CSV = """model,vendor,rated_power_w,rated_torque_nm,peak_torque_nm,rotor_inertia_kgm2,\
rated_speed_rpm,max_speed_rpm,torque_constant_nm_a,source
small,toy,50,0.05,0.15,1e-5,3000,6000,0.1,hand-made test row
mid,toy,200,0.5,1.5,5e-5,3000,6000,0.3,hand-made test row
big,toy,400,1.0,3.0,1e-4,3000,6000,0.5,hand-made test row
"""
# The ball-centre diameter is given equal to the nominal one, so that the DN numbers
# below stay hand-checkable (d_m = 16 mm); the estimate is tested on its own.
SCREWS_CSV = """model,vendor,nominal_diameter_m,root_diameter_m,lead_m,dynamic_load_rating_n,\
static_load_rating_n,dn_limit_mm_rpm,ball_centre_diameter_m,source
S10,toy,0.016,0.013,0.010,50000,100000,70000,0.016,hand-made test row
S5,toy,0.016,0.013,0.005,50000,100000,70000,0.016,hand-made test row
"""
# A frictionless, disturbance-free, exactly known 10 kg axis: every number below is a
# double integrator and can be checked by hand. The hand numbers are for a flat peak
# torque (``margins.torque_speed = "flat"``, the check before issue 10): these rows have
# no curve, so the default curve (peak to 3000 rpm, falling to the rated torque at
# 6000 rpm) would bind above 3000 rpm; tests/test_sizing_curve.py checks the curve.
TOY_SPEC = {
    "title": "toy",
    "move": {"stroke_m": 0.2, "move_time_s": 0.5, "dwell_s": 0.0},
    "load": {"mass_min_kg": 10.0, "mass_max_kg": 10.0},
    "drive": {"screw_length_m": 0.5, "efficiency": 1.0},
    # The hand numbers below predate issue 20: the rated speed is not a speed limit
    # under the RMS rule (tests/test_sizing_vendor_rules.py checks the peak rule).
    "margins": {"load_factor_fw": 1.0, "static_safety_fs": 1.0, "torque_speed": "flat",
                "rated_speed_rule": "rms"},
}


@pytest.fixture()
def toy():
    motors = catalogue_from_text(MOTORS_CSV, "motors.csv")
    screws = catalogue_from_text(SCREWS_CSV, "screws.csv")
    spec = sizing_spec_from_dict(TOY_SPEC)
    return spec, motors, screws, size_axis(spec, motors, screws)


def _flat(spec):
    """The spec with ``margins.torque_speed = "flat"`` (today's check before the curve)."""
    import dataclasses

    return dataclasses.replace(spec, margins=dataclasses.replace(spec.margins,
                                                                 torque_speed="flat"))


def _index(result, name):
    return next(i for i in range(len(result.passes)) if result.name(i) == name)


def test_hand_checked_candidate_big_s10(toy):
    spec, motors, screws, result = toy
    i = _index(result, "big + S10")
    c = result.columns
    # J = 1e-4 + pi 7850 0.5 0.016^4 / 32 + 10 (0.01/2pi)^2 = 1e-4 + 2.5256e-5 + 2.5330e-5
    assert c["inertia_max_kgm2"][i] == pytest.approx(1e-4 + 2.5256e-5 + 2.5330e-5, rel=1e-4)
    j = 1e-4 + math.pi * 7850 * 0.5 * 0.016**4 / 32 + 10 * (0.01 / (2 * math.pi)) ** 2
    # DN limit 70000 / 16 mm = 4375 rpm = 458.15 rad/s binds (motor 6000 rpm,
    # critical 15.1 * 13 / 500^2 * 1e7 ~ 7850 rpm).
    v = 4375.0 * 2 * math.pi / 60
    assert c["velocity_limit_rpm"][i] == pytest.approx(4375.0)
    assert c["binding_speed_limit"][i] == "dn_value"
    # r = 0.2 m / 0.01 m * 2 pi = 125.66 rad; A = 3 N m / J; trapezoid t = r/v + v/A.
    r = 0.2 / 0.01 * 2 * math.pi
    a = 3.0 / j
    assert c["worst_case_time_s"][i] == pytest.approx(r / v + v / a, rel=1e-9)  # 0.2973 s
    assert c["worst_case_time_s"][i] == pytest.approx(0.2973, abs=1e-4)
    # Required time 0.5 s: trapezoid v (T - v/A) = r -> A = v / (T - r/v) = 2029.9 rad/s^2.
    a_req = v / (0.5 - r / v)
    assert c["required_torque_time_optimal_nm"][i] == pytest.approx(j * a_req, rel=1e-9)
    # RMS: |u| = U for 2 v/A of the 0.5 s cycle, 0 while cruising (no friction, no dwell).
    rms = j * a_req * math.sqrt(2 * (v / a_req) / 0.5)
    assert c["rms_torque_nm"][i] == pytest.approx(rms, rel=1e-9)  # 0.3057 * 0.9502 = 0.2905 N m
    # Inertia ratio (J - J_M)/J_M = 5.0586e-5 / 1e-4.
    assert c["inertia_ratio"][i] == pytest.approx(0.50586, rel=1e-3)
    # Axial load m a l/2pi = 10 * 2029.9 * 0.01/2pi = 32.31 N in both ramps.
    assert c["max_axial_load_n"][i] == pytest.approx(10 * a_req * 0.01 / (2 * math.pi), rel=1e-9)
    # Revolutions per ramp v^2/(2A)/2pi = 8.227, cruise (r - v^2/A)/2pi = 3.546. The
    # cycle is forward and back; without preload each direction counts its own loads
    # (THK convention): +F while accelerating forward and braking back, i.e. 2 ramps
    # of the 2 strokes' revolutions: F_m = F (2 * 8.227 / 40)^(1/3) (2^(1/3) below the
    # earlier all-magnitudes mean).
    rev_ramp = v**2 / (2 * a_req) / (2 * math.pi)
    rev_total = r / (2 * math.pi)
    fm = 10 * a_req * 0.01 / (2 * math.pi) * (2 * rev_ramp / (2 * rev_total)) ** (1 / 3)
    assert c["mean_axial_load_n"][i] == pytest.approx(fm, rel=1e-9)
    assert result.passes[i]


def test_rejection_reasons_on_hand_checked_catalogue(toy):
    _, _, _, result = toy
    # small + S10: A = 0.15 / 6.0586e-5 = 2476 rad/s^2 meets the time (0.459 s) and the
    # peak (6.0586e-5 * 2029.9 = 0.1230 of 0.15 N m), but its RMS over the 0.5 s cycle,
    # with 2 * 0.2257 s of ramps, is 0.1230 * sqrt(0.9028) = 0.1169 > rated 0.05.
    i = _index(result, "small + S10")
    failed = dict(result.failed_checks(i))
    assert list(failed) == ["rms_torque"]
    assert failed["rms_torque"] == pytest.approx(0.1169 / 0.05, rel=2e-3)
    # Lead 5 mm: the DN speed 4375 rpm is 0.3646 m/s, so 0.2 m needs >= 0.549 s: the
    # time is out of reach; the plan without speed limit (peak 2r/T = 1005 rad/s)
    # shows which speed limits are in the way: DN 2.19x, motor 1.6x, critical 1.22x.
    for name in ("big + S5", "mid + S5", "small + S5"):
        j = _index(result, name)
        failed = dict(result.failed_checks(j))
        assert {"move_time", "dn_value", "motor_speed", "critical_speed"} <= set(failed)
        assert failed["dn_value"] == pytest.approx(1005.3 / 458.15, rel=2e-3)
        assert failed["motor_speed"] == pytest.approx(1005.3 / 628.32, rel=2e-3)
    # small + S5 also lacks peak torque: J = 4.159e-5 times 4 r / T^2 = 4021 -> 0.1672 N m.
    assert "peak_torque" in dict(result.failed_checks(_index(result, "small + S5")))
    assert "peak_torque" not in dict(result.failed_checks(_index(result, "big + S5")))


def test_ranking_objectives(toy):
    spec, motors, screws, result = toy
    names = [result.name(i) for i in result.ranking]
    assert names == ["mid + S10", "big + S10"]  # smallest rated power first
    by_time = size_axis(spec.with_objective("time"), motors, screws)
    # big: 0.2973 s; mid: A = 1.5 / 1.0059e-4 -> 0.2743 + 0.0307 = 0.3050 s.
    assert [by_time.name(i) for i in by_time.ranking] == ["big + S10", "mid + S10"]
    t = by_time.columns["worst_case_time_s"]
    assert t[by_time.ranking[0]] == pytest.approx(0.2973, abs=1e-4)
    assert t[by_time.ranking[1]] == pytest.approx(0.3050, abs=1e-4)
    by_margin = size_axis(spec.with_objective("margin"), motors, screws)
    # Largest non-speed utilisation: mid's peak torque 0.2042/1.5 = 0.136 vs big's
    # 0.3057/3 = 0.102 and inertia ratios 1.01/10 and 0.51/10: big has more margin.
    assert [by_margin.name(i) for i in by_margin.ranking][0] == "big + S10"


def test_failure_summary_and_infeasible_message(toy):
    spec, motors, screws, _ = toy
    impossible = sizing_spec_from_dict({**TOY_SPEC, "move": {**TOY_SPEC["move"],
                                                              "move_time_s": 0.2}})
    result = size_axis(impossible, motors, screws)
    assert not result.passes.any()
    top = result.failure_summary()[0]
    # 0.2 s < r / v_DN = 0.2743 s for every S10 candidate and 0.549 s for S5: all six
    # fail move_time; the nearest miss is big + S10 at (0.2743 + 0.0230)/0.2 = 1.486.
    assert top["check"] == "move_time"
    assert top["failed"] == 6
    assert top["nearest_miss_utilisation"] == pytest.approx(0.2973 / 0.2, abs=1e-3)
    message = result.infeasible_message()
    assert "`move_time` failed most often (6 of 6)" in message
    assert "48.6 % over" in message
    with pytest.raises(InfeasibleError, match="move_time"):
        result.require_feasible()


def test_worst_case_time_matches_scalar_exact_plan_on_rig_spec():
    # The flat check (issue 10's curve: tests/test_sizing_curve.py, against solve_exact).
    spec = _flat(load_sizing_spec("problems/sizing_choi_son_rig.toml"))
    motors, screws = load_catalogues()
    cands = candidate_grid(motors, screws)
    result = evaluate_candidates(spec, cands, motors, screws)
    ax = axis_arrays(spec, cands)
    v_lim = speed_limits(spec, cands)["velocity_limit_rad_s"]
    for i in np.random.default_rng(7).choice(len(cands), 12, replace=False):
        box = PlantBox(ax["beta_min"][i], ax["beta_max"][i], ax["alpha_min"][i],
                       ax["alpha_max"][i], ax["disturbance_max"][i],
                       coulomb_min=ax["coulomb_min"][i], coulomb_max=ax["coulomb_max"][i])
        u = cands["peak_torque_nm"][i] * (1 - spec.margins.feedback_fraction)
        plan = exact_plan(Envelope(box, -u, u), ax["distance_rad"][i], v_lim[i])
        assert result.columns["worst_case_time_s"][i] == pytest.approx(plan.t_f_s, rel=1e-9)


def test_rms_torque_matches_sampled_trajectory_envelope():
    # The RMS is computed from phase durations; sample the exact plan's trajectory and
    # integrate max(|tau_h|, |tau_l|)^2 instead (friction, disturbance and cruise all
    # present on the horizontal transfer spec). This is the flat check's RMS (the
    # envelope's); the curve mode's signed RMS: tests/test_sizing_curve.py.
    spec = _flat(load_sizing_spec("problems/sizing_transfer_horizontal.toml"))
    motors, screws = load_catalogues()
    result = size_axis(spec, motors, screws)
    i = int(result.ranking[0])
    cands = result.candidates
    ax = axis_arrays(spec, cands.take(slice(i, i + 1)))
    box = PlantBox(*(float(ax[k][0]) for k in (
        "beta_min", "beta_max", "alpha_min", "alpha_max", "disturbance_max", "coulomb_min",
        "coulomb_max")))
    eta = spec.margins.feedback_fraction * cands["peak_torque_nm"][i]
    u = result.columns["required_torque_time_optimal_nm"][i] - eta
    v_lim = result.columns["velocity_limit_rpm"][i] * 2 * math.pi / 60
    env = Envelope(box, -u, u)
    plan = exact_plan(env, float(ax["distance_rad"][0]), v_lim)
    assert plan.t_f_s == pytest.approx(spec.move.move_time_s, rel=1e-7)
    assert plan.details["cruise"]
    t = np.linspace(0.0, plan.t_f_s, 200001)
    s = plan.trajectory.sample(t)
    bound = np.maximum(np.abs(env.tau_high(s.acceleration_rad_s2, s.velocity_rad_s)),
                       np.abs(env.tau_low(s.acceleration_rad_s2, s.velocity_rad_s)))
    energy = np.trapezoid(bound**2, t) + float(ax["hold_torque"][0]) ** 2 * spec.move.dwell_s
    rms = math.sqrt(energy / (spec.move.move_time_s + spec.move.dwell_s))
    # 2e5 samples: the trapezoid error at the phase switches is ~1e-5 relative.
    assert result.columns["rms_torque_nm"][i] == pytest.approx(rms, rel=1e-4)


def test_default_catalogue_sizing_is_feasible_and_checks_are_all_reported():
    spec = load_sizing_spec("problems/sizing_choi_son_rig.toml")
    result = size_axis(spec, *load_catalogues())
    assert result.utilisation.shape == (len(result.passes), len(CHECKS))
    assert result.passes.sum() == len(result.ranking) > 0
    best = result.candidate_dict(result.ranking[0])
    assert best["passes"] and best["failed"] == []
    assert set(best["checks"]) == set(CHECKS)
    # Every ranked candidate passes every check; every other one fails at least one.
    assert np.all(result.utilisation[result.ranking] <= 1 + 1e-9)
    rejected = np.flatnonzero(~result.passes)
    assert all(result.failed_checks(int(k)) for k in rejected)


def test_vertical_axis_puts_gravity_in_the_constant_load_not_in_d():
    spec_h = sizing_spec_from_dict(TOY_SPEC)
    vertical = {**TOY_SPEC, "load": {**TOY_SPEC["load"], "orientation": "vertical"}}
    spec_v = sizing_spec_from_dict(vertical)
    lossy = {**vertical, "drive": {**vertical["drive"], "efficiency": 0.9}}
    spec_l = sizing_spec_from_dict(lossy)
    motors = catalogue_from_text(MOTORS_CSV, "motors.csv")
    screws = catalogue_from_text(SCREWS_CSV, "screws.csv")
    cands = candidate_grid(motors, screws)
    h, v, lo = axis_arrays(spec_h, cands), axis_arrays(spec_v, cands), axis_arrays(spec_l, cands)
    assert np.all(h["disturbance_max"] == 0)
    assert np.all(h["constant_load_min"] == 0) and np.all(h["constant_load_max"] == 0)
    # Gravity is a known load of its own sign, not part of the symmetric D.
    assert np.all(v["disturbance_max"] == h["disturbance_max"])
    # m g l / 2 pi with 10 kg, lead 10 mm, eta = 1: 98.0665 * 0.01 / 2pi = 0.156079 N m.
    weight_torque = 10 * 9.80665 * cands["lead_m"] / (2 * math.pi)
    assert v["constant_load_min"] == pytest.approx(weight_torque, rel=1e-12)
    assert v["constant_load_max"] == pytest.approx(weight_torque, rel=1e-12)
    assert v["constant_load_max"][cands["lead_m"] == 0.01][0] == pytest.approx(0.156079, rel=1e-5)
    assert v["hold_torque"] == pytest.approx(weight_torque, rel=1e-12)
    # Through a screw of efficiency 0.9: lifting needs m g l / (2 pi 0.9), lowering
    # gives back 0.9 m g l / 2 pi (the interval's two ends).
    assert lo["constant_load_max"] == pytest.approx(weight_torque / 0.9, rel=1e-12)
    assert lo["constant_load_min"] == pytest.approx(weight_torque * 0.9, rel=1e-12)


def test_inertia_ratio_is_the_vendor_load_to_motor_ratio_by_hand():
    # SGM7J-A5A (rotor 0.0395e-4 kg m^2) + 15 x 20 screw on the paper's rig spec:
    # screw pi 7850 0.82 0.015^4 / 32 = 3.1993e-5, coupling 2e-6, load mass
    # (l/2pi)^2 = 1.01321e-5 per kg. Vendor ratio = (screw + coupling + M (l/2pi)^2) / rotor,
    # no rotor in the numerator and no inertia tolerance (the spec's is 0.2).
    spec = load_sizing_spec("problems/sizing_choi_son_rig.toml")
    assert spec.drive.inertia_tolerance == 0.2
    motors, screws = load_catalogues()
    result = size_axis(spec, motors, screws)
    i = _index(result, "SGM7J-A5A + 1520")
    screw = math.pi * 7850 * 0.82 * 0.015**4 / 32
    assert screw == pytest.approx(3.1993e-5, rel=1e-4)
    per_kg = (0.02 / (2 * math.pi)) ** 2
    rotor = 0.0395e-4
    nominal = (screw + 2e-6 + 0.5 * per_kg) / rotor
    assert nominal == pytest.approx(9.89, abs=0.005)  # the reviewer's hand number
    # bsopt takes the maximum load mass (0.55 kg): 39.565e-6 / 3.95e-6 = 10.017.
    heaviest = (screw + 2e-6 + 0.55 * per_kg) / rotor
    assert result.columns["inertia_ratio"][i] == pytest.approx(heaviest, rel=1e-12)
    assert result.columns["inertia_ratio"][i] == pytest.approx(10.017, abs=5e-4)
    assert result.columns["util_inertia_ratio"][i] == pytest.approx(heaviest / 10.0, rel=1e-12)
    # The old formula, (J_max - J_M)/J_M with the 1.2 factor on rotor + screw + coupling,
    # gave 11.94 for this pair; the ratio must not depend on the inertia tolerance at all.
    old = (1.2 * (rotor + screw + 2e-6) + 0.55 * per_kg - rotor) / rotor
    assert old == pytest.approx(11.94, abs=0.01)
    no_tol = sizing_spec_from_dict({
        "move": {"stroke_m": 0.2, "move_time_s": 0.68, "dwell_s": 0.5},
        "load": {"mass_min_kg": 0.45, "mass_max_kg": 0.55},
        "drive": {"screw_length_m": 0.82, "coupling_inertia_kgm2": 2.0e-6,
                  "inertia_tolerance": 0.0},
    })
    again = size_axis(no_tol, motors, screws)
    assert np.allclose(again.columns["inertia_ratio"], result.columns["inertia_ratio"],
                       rtol=1e-13, atol=0)
    # Rotor excluded: J_load = inertia_max (no tolerance) - rotor.
    assert np.allclose(
        again.columns["load_inertia_kgm2"],
        again.columns["inertia_max_kgm2"] - again.candidates["rotor_inertia_kgm2"], rtol=1e-12)


# --- the guides' friction force (issue 18 item 9.10) --------------------------------------
def test_guide_friction_force_is_the_boxs_dry_friction_by_hand():
    # 30 N of guide friction on a vertical 10 kg axis, efficiency 0.9, no other load, a
    # certain gain: dry friction f_c sgn(v), not D. Largest f_c = F l / (2 pi eta) =
    # 30 x 0.01 / (2 pi 0.9) = 0.0530516 N m (lead 10 mm); smallest (the friction a brake
    # may count on) eta F l / (2 pi) = 0.9 x 30 x 0.01 / (2 pi) = 0.0429718 N m; half of
    # each on the 5 mm lead; D = 0 (mu m g would have given 0 friction here, mu = 0)
    data = {**TOY_SPEC, "load": {**TOY_SPEC["load"], "orientation": "vertical",
                                 "guide_friction_force_n": 30.0},
            "drive": {**TOY_SPEC["drive"], "efficiency": 0.9}}
    spec = sizing_spec_from_dict(data)
    cands = candidate_grid(catalogue_from_text(MOTORS_CSV, "motors.csv"),
                           catalogue_from_text(SCREWS_CSV, "screws.csv"))
    ax = axis_arrays(spec, cands)
    np.testing.assert_array_equal(ax["disturbance_max"], 0.0)
    np.testing.assert_allclose(ax["coulomb_max"], 30.0 * cands["lead_m"] / (2 * math.pi * 0.9),
                               rtol=1e-12)
    np.testing.assert_allclose(ax["coulomb_min"], 0.9 * 30.0 * cands["lead_m"] / (2 * math.pi),
                               rtol=1e-12)
    ten = cands["lead_m"] == 0.01
    assert ax["coulomb_max"][ten][0] == pytest.approx(0.0530516, rel=1e-6)
    assert ax["coulomb_min"][ten][0] == pytest.approx(0.0429718, rel=1e-6)
    np.testing.assert_array_equal(ax["box"].coulomb_max, ax["coulomb_max"])
    np.testing.assert_array_equal(ax["box"].coulomb_min, ax["coulomb_min"])
    np.testing.assert_allclose(ax["axial_force_const_n"], 30.0, rtol=1e-15)
    # a constant force: the same for any carried mass (mu m g would scale with it)
    light = axis_arrays(spec, cands, 2.0, 3.0)
    np.testing.assert_array_equal(light["coulomb_max"], ax["coulomb_max"])
    # the servo hold holds gravity and the external force, not the guide friction
    gravity = 10 * 9.80665 * cands["lead_m"] / (2 * math.pi * 0.9)
    np.testing.assert_allclose(ax["hold_torque"], gravity, rtol=1e-12)
    # 10-30 N with a torque gain of +-3 %: the smallest over g_max, the largest over g_min
    ranged = sizing_spec_from_dict({**data, "load": {**data["load"],
                                                     "guide_friction_force_min_n": 10.0},
                                    "drive": {**data["drive"], "torque_gain_tolerance": 0.03}})
    ax = axis_arrays(ranged, cands)
    np.testing.assert_allclose(ax["coulomb_min"], 0.9 * 10.0 * cands["lead_m"]
                               / (2 * math.pi * 1.03), rtol=1e-12)
    np.testing.assert_allclose(ax["coulomb_max"], 30.0 * cands["lead_m"]
                               / (2 * math.pi * 0.9 * 0.97), rtol=1e-12)


def test_friction_coefficient_gives_a_friction_interval_over_the_mass_range():
    # mu m g over [m_min, m_max] = [mu m_min g, mu m_max g]: TOY_SPEC's masses with mu = 0.02
    data = {**TOY_SPEC, "load": {**TOY_SPEC["load"], "friction_coefficient": 0.02}}
    spec = sizing_spec_from_dict(data)
    lo, hi = spec.load.mass_min_kg, spec.load.mass_max_kg
    f_lo, f_hi = spec.load.guide_friction_range_n(lo, hi)
    assert (f_lo, f_hi) == (pytest.approx(0.02 * lo * 9.80665, rel=1e-15),
                            pytest.approx(0.02 * hi * 9.80665, rel=1e-15))
    cands = candidate_grid(catalogue_from_text(MOTORS_CSV, "motors.csv"),
                           catalogue_from_text(SCREWS_CSV, "screws.csv"))
    ax = axis_arrays(spec, cands)
    eta = spec.drive.efficiency
    np.testing.assert_allclose(ax["coulomb_min"], eta * f_lo * cands["lead_m"] / (2 * math.pi),
                               rtol=1e-12)
    np.testing.assert_allclose(ax["coulomb_max"], f_hi * cands["lead_m"] / (2 * math.pi * eta),
                               rtol=1e-12)


def test_guide_friction_force_equal_to_mu_m_g_sizes_the_same():
    # problems/sizing_vertical_lift.toml: mu = 0.01 of 5-8 kg = 0.490333-0.784532 N. The
    # same interval given as guide_friction_force_min_n / guide_friction_force_n gives the
    # same columns, bit for bit up to rounding (the box's dry friction, the curve, the
    # plan's signed RMS with t_ext0, the duty cycle's f_resist).
    from ballscrew_opt.sizing.spec import read_toml

    doc = read_toml("problems/sizing_vertical_lift.toml")
    spec_mu = sizing_spec_from_dict(doc)
    force = dict(doc, load={k: v for k, v in doc["load"].items() if k != "friction_coefficient"})
    force["load"]["guide_friction_force_n"] = 0.01 * 8.0 * 9.80665
    force["load"]["guide_friction_force_min_n"] = 0.01 * 5.0 * 9.80665
    spec_f = sizing_spec_from_dict(force)
    assert spec_f.load.guide_friction_range_n(5.0, 8.0) == pytest.approx(
        spec_mu.load.guide_friction_range_n(5.0, 8.0), rel=1e-15)
    motors, screws = load_catalogues()
    a, b = size_axis(spec_mu, motors, screws), size_axis(spec_f, motors, screws)
    for key, column in a.columns.items():
        if np.issubdtype(np.asarray(column).dtype, np.floating):
            np.testing.assert_allclose(b.columns[key], column, rtol=1e-12, atol=1e-15,
                                       err_msg=key)
    np.testing.assert_array_equal(a.passes, b.passes)


def test_guide_friction_force_and_coefficient_are_exclusive():
    from ballscrew_opt.errors import SpecError

    data = {**TOY_SPEC, "load": {**TOY_SPEC["load"], "friction_coefficient": 0.01,
                                 "guide_friction_force_n": 30.0}}
    with pytest.raises(SpecError, match="are both given; give one"):
        sizing_spec_from_dict(data)
    data["load"]["guide_friction_force_n"] = -1.0
    data["load"]["friction_coefficient"] = 0.0
    with pytest.raises(SpecError, match="guide_friction_force_n"):
        sizing_spec_from_dict(data)
    # the smallest friction force: only beside the largest, within [0, largest]
    load = {k: v for k, v in TOY_SPEC["load"].items()}
    for extra, message in (
        ({"guide_friction_force_min_n": 5.0},
         r"^`load.guide_friction_force_min_n` \(5.0\) needs `load.guide_friction_force_n`"),
        ({"guide_friction_force_n": 15.0, "guide_friction_force_min_n": 20.0},
         r"^`load.guide_friction_force_min_n` \(20.0\) must be <= "
         r"`load.guide_friction_force_n` \(15.0\)$"),
        ({"guide_friction_force_n": 15.0, "guide_friction_force_min_n": -1.0},
         r"^`load.guide_friction_force_min_n` \(-1.0\) must be >= 0$"),
    ):
        with pytest.raises(SpecError, match=message):
            sizing_spec_from_dict({**TOY_SPEC, "load": {**load, **extra}})


# --- the holding brake of a vertical axis (issue 20 item 3) ------------------------------
def test_brake_holding_torque_and_inertia_by_hand():
    # TOY_SPEC vertical, 10 kg, efficiency 0.9, 5 N external force, a 0.5 N m brake of
    # 2e-6 kg m^2: T_need = (10 x 9.80665 + 5) l / (2 pi 0.9) = 0.18226 N m on the 10 mm
    # lead (0.09113 on the 5 mm one); x 1.5 (the default safety) / 0.5 = 0.54677.
    from ballscrew_opt.sizing.evaluate import _evaluate_block

    data = {**TOY_SPEC, "load": {**TOY_SPEC["load"], "orientation": "vertical",
                                 "external_force_n": 5.0},
            "drive": {**TOY_SPEC["drive"], "efficiency": 0.9, "brake_holding_torque_nm": 0.5,
                      "brake_inertia_kgm2": 2.0e-6}}
    spec = sizing_spec_from_dict(data)
    assert spec.has_brake
    cands = candidate_grid(catalogue_from_text(MOTORS_CSV, "motors.csv"),
                           catalogue_from_text(SCREWS_CSV, "screws.csv"))
    col = _evaluate_block(spec, cands)
    need = (10 * 9.80665 + 5.0) * cands["lead_m"] / (2 * math.pi * 0.9)
    np.testing.assert_allclose(col["brake_torque_needed_nm"], need, rtol=1e-12)
    assert col["brake_torque_needed_nm"][cands["lead_m"] == 0.01][0] == pytest.approx(
        0.18226, rel=1e-4)
    np.testing.assert_allclose(col["util_brake_hold"], 1.5 * need / 0.5, rtol=1e-12)
    assert col["util_brake_hold"][cands["lead_m"] == 0.01][0] == pytest.approx(0.54677,
                                                                              rel=1e-4)
    # the brake's inertia sits on the rotor: the box and the ratio's denominator grow
    no_brake = sizing_spec_from_dict({**data, "drive": TOY_SPEC["drive"] | {"efficiency": 0.9}})
    plain = _evaluate_block(no_brake, cands)
    np.testing.assert_allclose(col["inertia_max_kgm2"] - plain["inertia_max_kgm2"], 2.0e-6,
                               rtol=1e-9)
    np.testing.assert_allclose(col["inertia_ratio"], plain["load_inertia_kgm2"]
                               / (cands["rotor_inertia_kgm2"] + 2.0e-6), rtol=1e-12)
    # without a brake the row is reported, not checked
    assert not no_brake.has_brake
    np.testing.assert_array_equal(plain["util_brake_hold"], 0.0)
    assert np.all(np.isnan(plain["brake_holding_torque_nm"]))
    # too weak a brake fails: 0.2 N m < 1.5 x 0.18226 on the 10 mm lead
    weak = sizing_spec_from_dict({**data, "drive": {**data["drive"],
                                                    "brake_holding_torque_nm": 0.2}})
    assert _evaluate_block(weak, cands)["util_brake_hold"][cands["lead_m"] == 0.01][0] \
        == pytest.approx(1.5 * 0.18226 / 0.2, rel=1e-4)


def test_brake_from_the_motor_row_and_a_braked_dwell():
    # A hold = "brake" dwell says the axis has a brake; the motor rows' own columns give
    # its holding torque and inertia (the "small" row has a 0.3 N m brake of 1e-6).
    from ballscrew_opt.sizing.evaluate import _evaluate_block

    motors = catalogue_from_text(
        MOTORS_CSV.replace("torque_constant_nm_a,source",
                           "torque_constant_nm_a,brake_holding_torque_nm,brake_inertia_kgm2,source")
        .replace("0.1,hand-made", "0.1,0.3,1e-6,hand-made")
        .replace("0.3,hand-made", "0.3,,,hand-made").replace("0.5,hand-made", "0.5,,,hand-made"),
        "motors.csv")
    cycle = [{"type": "move", "time_s": 0.5, "stroke_m": 0.2, "direction": 1},
             {"type": "dwell", "time_s": 0.5, "hold": "brake"},
             {"type": "move", "time_s": 0.5, "stroke_m": 0.2, "direction": -1}]
    spec = sizing_spec_from_dict({**TOY_SPEC, "move": {}, "cycle": cycle,
                                  "load": {**TOY_SPEC["load"], "orientation": "vertical"}})
    assert spec.has_brake
    cands = candidate_grid(motors, catalogue_from_text(SCREWS_CSV, "screws.csv"))
    col = _evaluate_block(spec, cands)
    small = cands.motor_index == 0
    need = 10 * 9.80665 * cands["lead_m"] / (2 * math.pi)  # efficiency 1 in TOY_SPEC
    np.testing.assert_allclose(col["util_brake_hold"][small], 1.5 * need[small] / 0.3,
                               rtol=1e-12)
    np.testing.assert_array_equal(col["util_brake_hold"][~small], 0.0)  # no brake data
    np.testing.assert_array_equal(col["brake_inertia_kgm2"][small], 1e-6)
    np.testing.assert_array_equal(col["brake_inertia_kgm2"][~small], 0.0)


def test_brake_keys_are_checked():
    from ballscrew_opt.errors import SpecError

    for section, key, value, rule in (("drive", "brake_holding_torque_nm", 0.0, "must be > 0"),
                                      ("drive", "brake_inertia_kgm2", -1.0, "must be >= 0"),
                                      ("margins", "brake_safety", 0.9, "must be >= 1")):
        data = {**TOY_SPEC, section: {**TOY_SPEC[section], key: value}}
        with pytest.raises(SpecError, match=rf"^`{section}.{key}` \({value!r}\) {rule}$"):
            sizing_spec_from_dict(data)


# --- the fixed-side support bearing's life (issue 20 item 5) -----------------------------
def test_support_bearing_life_by_hand(toy):
    # big + S10 of test_hand_checked_candidate_big_s10: |F| = 10 a_req l/2pi = 32.31 N on
    # the 4 ramps of the cycle (forward and back), 0 while cruising. The fixed-side
    # bearing takes both directions, so F_m = F (4 rev_ramp / (2 rev_total))^(1/3), twice
    # the nut groove's cube (2^(1/3) = 1.26 times its F_m): 32.30 (4 x 8.229 / 40)^(1/3)
    # = 30.27 N. With C_a = 2000 N and f_w = 1: L10 = (2000 / F_m)^3 1e6 rev over the
    # cycle's 2 x 20 = 40 screw turns in 2 x 0.5 s = 1.0 s: L_h = L10 / 40 x 1.0 / 3600
    # = 2.002e6 h.
    from ballscrew_opt.sizing.evaluate import _evaluate_block

    spec, motors, screws, result = toy
    i = _index(result, "big + S10")
    v = 4375.0 * 2 * math.pi / 60  # the DN limit binds (see the test above)
    r = 0.2 / 0.01 * 2 * math.pi
    a_req = v / (0.5 - r / v)
    force = 10 * a_req * 0.01 / (2 * math.pi)
    rev_ramp = v**2 / (2 * a_req) / (2 * math.pi)
    rev_total = r / (2 * math.pi)  # 20 screw turns per stroke
    fm = force * (4 * rev_ramp / (2 * rev_total)) ** (1 / 3)
    assert fm == pytest.approx(30.27, abs=0.005)
    c = result.columns
    assert c["support_bearing_mean_load_n"][i] == pytest.approx(fm, rel=1e-9)
    assert c["support_bearing_mean_load_n"][i] == pytest.approx(
        2 ** (1 / 3) * c["mean_axial_load_n"][i], rel=1e-9)
    # not given: reported, not checked
    assert np.isnan(c["support_bearing_life_h"][i])
    assert c["util_support_bearing_life"][i] == 0.0
    given = sizing_spec_from_dict({**TOY_SPEC, "drive": {**TOY_SPEC["drive"],
                                                         "support_bearing_rating_n": 2000.0}})
    col = _evaluate_block(given, result.candidates.take(np.array([i])))
    cycle_s = 1.0
    life_h = (2000.0 / fm) ** 3 * 1e6 / (2 * rev_total) * cycle_s / 3600.0
    assert col["support_bearing_life_h"][0] == pytest.approx(life_h, rel=1e-9)
    assert life_h == pytest.approx(2.0025e6, rel=1e-4)
    assert col["util_support_bearing_life"][0] == pytest.approx(20000.0 / life_h, rel=1e-9)
    # a weak bearing fails on its own: C_a = 100 N gives (100 / 30.27)^3 1e6 / 40 / 3600
    # = 250.3 h of the 20 000 h required: utilisation 79.9
    weak = sizing_spec_from_dict({**TOY_SPEC, "drive": {**TOY_SPEC["drive"],
                                                        "support_bearing_rating_n": 100.0}})
    col = _evaluate_block(weak, result.candidates.take(np.array([i])))
    assert col["support_bearing_life_h"][0] == pytest.approx(
        (100.0 / fm) ** 3 * 1e6 / 40 / 3600, rel=1e-9)
    assert col["util_support_bearing_life"][0] == pytest.approx(79.90, abs=0.005)


def test_support_bearing_rating_from_the_screw_row_and_key_checked():
    from ballscrew_opt.errors import SpecError
    from ballscrew_opt.sizing.evaluate import _evaluate_block

    screws = catalogue_from_text(
        SCREWS_CSV.replace("ball_centre_diameter_m,source",
                           "ball_centre_diameter_m,support_bearing_rating_n,source")
        .replace("0.016,hand-made test row\nS5", "0.016,3000,hand-made test row\nS5")
        .replace("0.016,hand-made test row\n", "0.016,,hand-made test row\n"), "screws.csv")
    cands = candidate_grid(catalogue_from_text(MOTORS_CSV, "motors.csv"), screws)
    spec = sizing_spec_from_dict(TOY_SPEC)
    col = _evaluate_block(spec, cands)
    s10 = cands.screw_index == 0
    np.testing.assert_array_equal(col["support_bearing_rating_n"][s10], 3000.0)
    assert np.all(np.isnan(col["support_bearing_rating_n"][~s10]))
    life = (3000.0 / col["support_bearing_mean_load_n"][s10]) ** 3 * 1e6 \
        / col["screw_revolutions_per_cycle"][s10] * col["cycle_time_s"][s10] / 3600.0
    np.testing.assert_allclose(col["support_bearing_life_h"][s10], life, rtol=1e-12)
    np.testing.assert_array_equal(col["util_support_bearing_life"][~s10], 0.0)
    # the key overrides the row
    keyed = sizing_spec_from_dict({**TOY_SPEC, "drive": {**TOY_SPEC["drive"],
                                                         "support_bearing_rating_n": 1500.0}})
    np.testing.assert_array_equal(_evaluate_block(keyed, cands)["support_bearing_rating_n"],
                                  1500.0)
    with pytest.raises(SpecError, match=r"^`drive.support_bearing_rating_n` \(0.0\) must be > 0$"):
        sizing_spec_from_dict({**TOY_SPEC, "drive": {**TOY_SPEC["drive"],
                                                     "support_bearing_rating_n": 0.0}})


# --- the shaft's tensile/compressive yield check (issue 20 item 5, THK A15 eq 6) ----------
def test_shaft_yield_check_by_hand(toy):
    # big + S10: d_r = 13 mm, P = 147e6 pi 0.013^2 / 4 = 19 512 N; the largest axial load
    # is the ramps' 32.30 N (test above): utilisation 32.30 / 19 512 = 1.656e-3.
    _, _, _, result = toy
    i = _index(result, "big + S10")
    c = result.columns
    p_n = 147e6 * math.pi * 0.013**2 / 4
    assert p_n == pytest.approx(19512.0, abs=1.0)
    assert c["shaft_yield_load_n"][i] == pytest.approx(p_n, rel=1e-12)
    assert c["util_shaft_yield"][i] == pytest.approx(c["max_axial_load_n"][i] / p_n, rel=1e-12)
    assert c["util_shaft_yield"][i] == pytest.approx(32.30 / 19512.0, rel=2e-4)


def test_shaft_yield_fails_a_thin_shaft():
    # A 2 mm root (stand-in, not a real screw) holds 147e6 pi 0.002^2 / 4 = 461.8 N; a
    # 1000 N external force on the toy axis pushes more than that on every phase.
    from ballscrew_opt.sizing.evaluate import _evaluate_block

    screws = catalogue_from_text(SCREWS_CSV.replace("0.016,0.013,0.010", "0.016,0.002,0.010"),
                                 "screws.csv")
    cands = candidate_grid(catalogue_from_text(MOTORS_CSV, "motors.csv"), screws)
    spec = sizing_spec_from_dict({**TOY_SPEC, "load": {**TOY_SPEC["load"],
                                                       "external_force_n": 1000.0}})
    col = _evaluate_block(spec, cands)
    thin = cands.screw_index == 0
    np.testing.assert_allclose(col["shaft_yield_load_n"][thin], 461.81, rtol=1e-4)
    assert np.all(col["max_axial_load_n"][thin] >= 1000.0)
    assert np.all(col["util_shaft_yield"][thin] > 2.16)
    np.testing.assert_allclose(col["util_shaft_yield"], col["max_axial_load_n"]
                               / col["shaft_yield_load_n"], rtol=1e-12)


# --- the positioning-accuracy budget (issue 20 item 1) -----------------------------------
def test_accuracy_budget_by_hand(toy):
    # big + S10 on the toy axis, 0.2 m stroke, d_r 13 mm, F_max 32.30 N, L = 0.5 m (the
    # overall length), C5 (18 um / 300 mm), 10 um clearance, dT 3 K, target 40 um:
    # lead 18 x max(1, 0.2/0.3) = 18 um; elastic 32.30 x 0.5 / (2.06e11 x 1.3273e-4)
    # = 0.5907 um; thermal 12e-6 x 3 x 0.2 = 7.2 um; sum 35.79 um, utilisation 0.8948.
    from ballscrew_opt.sizing.evaluate import _evaluate_block

    _, _, _, result = toy
    i = _index(result, "big + S10")
    assert result.columns["util_accuracy"][i] == 0.0  # no target: reported only
    assert result.columns["accuracy_lead_m"][i] == 0.0  # no class: no lead term
    spec = sizing_spec_from_dict({**TOY_SPEC, "move": {**TOY_SPEC["move"], "accuracy_um": 40.0},
                                  "drive": {**TOY_SPEC["drive"], "lead_accuracy_class": "C5",
                                            "axial_clearance_m": 10e-6,
                                            "temperature_rise_k": 3.0}})
    col = _evaluate_block(spec, result.candidates.take(np.array([i])))
    f = col["max_axial_load_n"][0]
    assert f == pytest.approx(32.30, abs=0.005)
    assert col["accuracy_lead_m"][0] == pytest.approx(18e-6, rel=1e-12)
    assert col["accuracy_elastic_m"][0] == pytest.approx(
        f * 0.5 / (2.06e11 * math.pi * 0.013**2 / 4), rel=1e-12)
    assert col["accuracy_elastic_m"][0] == pytest.approx(0.5907e-6, rel=2e-4)
    assert col["accuracy_thermal_m"][0] == pytest.approx(7.2e-6, rel=1e-12)
    assert col["accuracy_budget_m"][0] == pytest.approx(35.79e-6, rel=2e-4)
    assert col["util_accuracy"][0] == pytest.approx(35.79 / 40.0, rel=2e-4)
    # a 1 m stroke prorates the grade: C7 50 um x 1/0.3 = 166.7 um
    long = sizing_spec_from_dict({**TOY_SPEC, "move": {**TOY_SPEC["move"], "stroke_m": 1.0},
                                  "drive": {**TOY_SPEC["drive"], "screw_length_m": 1.2,
                                            "lead_accuracy_class": "C7"}})
    col = _evaluate_block(long, result.candidates.take(np.array([i])))
    assert col["accuracy_lead_m"][0] == pytest.approx(50e-6 / 0.3, rel=1e-12)
    assert col["accuracy_thermal_m"][0] == pytest.approx(12e-6 * 2.0 * 1.0, rel=1e-12)


def test_accuracy_keys_are_checked():
    from ballscrew_opt.errors import SpecError

    for section, key, value, rule in (
            ("drive", "lead_accuracy_class", "C4", "must be one of: C0, C1, C2, C3, C5, C7, "
                                                   "C8, C10"),
            ("drive", "axial_clearance_m", -1.0, "must be >= 0"),
            ("drive", "temperature_rise_k", -1.0, "must be >= 0"),
            ("move", "accuracy_um", 0.0, "must be > 0")):
        data = {**TOY_SPEC, section: {**TOY_SPEC[section], key: value}}
        with pytest.raises(SpecError, match=rf"^`{section}.{key}` \({value!r}\) {rule}$"):
            sizing_spec_from_dict(data)
