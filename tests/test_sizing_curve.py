"""Sizing under the motor's torque-speed curve (issue 10 item 5).

Every number is held to an independent path: the vectorised piecewise solver to the
scalar exact planner (``solve_exact`` on a problem with ``input.torque_speed``), the
plan's curve scale to a scalar solve at that scale, the signed RMS to a sampled
trajectory, the written problem to ``bsopt solve``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ballscrew_opt.envelope import edge_piece_arrays
from ballscrew_opt.errors import SpecError
from ballscrew_opt.planning.exact import piecewise_move_times, solve_exact
from ballscrew_opt.problem_io import problem_from_dict
from ballscrew_opt.sizing.catalogue import catalogue_from_text, load_catalogues, motor_curves
from ballscrew_opt.sizing.evaluate import axis_arrays
from ballscrew_opt.sizing.problem import candidate_problem
from ballscrew_opt.sizing.run import size_axis
from ballscrew_opt.sizing.spec import load_sizing_spec
from ballscrew_opt.spec import PlantArrays

RPM = 2 * math.pi / 60


def _problem(r, beta_min, beta_max, alpha_min, alpha_max, dist, u, eta, points, vmax=None,
             load=(0.0, 0.0), coulomb=(0.0, 0.0)):
    doc = {
        "move": {"distance_rad": float(r)},
        "plant": {"beta_min": float(beta_min), "beta_max": float(beta_max),
                  "alpha_min": float(alpha_min), "alpha_max": float(alpha_max),
                  "disturbance_max": float(dist), "constant_load_min": float(load[0]),
                  "constant_load_max": float(load[1]), "coulomb_min": float(coulomb[0]),
                  "coulomb_max": float(coulomb[1])},
        "input": {"u_min": -float(u), "u_max": float(u), "feedback_margin": float(eta),
                  "torque_speed": [[float(a), float(b)] for a, b in points]},
    }
    if vmax is not None and math.isfinite(vmax):
        doc["limits"] = {"velocity_max_rad_s": float(vmax)}
    return problem_from_dict(doc, source=None)


def test_piecewise_move_times_equal_scalar_exact_on_random_problems():
    rng = np.random.default_rng(10)
    n = 200
    beta = rng.uniform(1e-4, 1e-3, n)
    a_max = rng.uniform(0.0, 5e-3, n)
    a_min = a_max * rng.uniform(0.0, 1.0, n)
    dist = rng.uniform(0.0, 0.3, n)
    peak = rng.uniform(1.0, 5.0, n)
    knee = rng.uniform(100.0, 500.0, n)
    end = knee + rng.uniform(10.0, 400.0, n)
    t_end = peak * rng.uniform(0.1, 1.0, n)  # down to 10 %: the curve binds hard
    eta = 0.05 * peak
    speeds = np.stack([np.zeros(n), knee, end], axis=1)
    torques = np.stack([peak, peak, t_end], axis=1)
    r = rng.uniform(1.0, 2000.0, n)
    vmax = np.where(rng.uniform(size=n) < 0.3, rng.uniform(50.0, 600.0, n), np.inf)
    box = PlantArrays(beta, beta, a_min, a_max, dist)
    acc, brk = edge_piece_arrays(box, -(peak - eta), peak - eta, speeds, torques - eta[:, None])
    times = piecewise_move_times(r, acc, brk, vmax)
    cruising = 0
    for i in range(n):
        problem = _problem(r[i], beta[i] * 0.9, beta[i], a_min[i], a_max[i], dist[i], peak[i],
                           eta[i], zip(speeds[i], torques[i], strict=True), vmax[i])
        plan = solve_exact(problem)
        assert plan.success, plan.message
        # Both solve the same phase-plane root to ~1e-14; 1e-9 is the brief's bound.
        assert times.t_f_s[i] == pytest.approx(plan.t_f_s, rel=1e-9)
        assert times.peak_velocity_rad_s[i] == pytest.approx(
            abs(plan.details["peak_velocity_rad_s"]), rel=1e-9)
        cruising += bool(plan.details["cruise"])
    assert 0 < cruising < n  # both kinds of move were exercised


def test_motor_curves_default_rule_and_given_columns():
    speeds, torques, estimated = motor_curves(
        [1.11, 1.11, 1.11], [0.318, 0.318, 0.318], [3000, 3000, 3000], [6000, 6000, 6000],
        [np.nan, 4500, 6000], [np.nan, 0.5, 1.11])
    assert estimated.tolist() == [True, False, False]
    # default: peak to the rated speed, linear to the rated torque at the maximum speed
    assert speeds[0].tolist() == pytest.approx([0, 3000 * RPM, 6000 * RPM])
    assert torques[0].tolist() == [1.11, 1.11, 0.318]
    assert speeds[1].tolist() == pytest.approx([0, 4500 * RPM, 6000 * RPM])
    assert torques[1].tolist() == [1.11, 1.11, 0.5]
    # knee at the maximum speed: flat (middle point at half of it)
    assert torques[2].tolist() == [1.11, 1.11, 1.11]


HEADER = ("model,vendor,rated_power_w,rated_torque_nm,peak_torque_nm,rotor_inertia_kgm2,"
          "rated_speed_rpm,max_speed_rpm,torque_constant_nm_a,knee_speed_rpm,"
          "torque_at_max_speed_nm,source\n")


@pytest.mark.parametrize("cells, message", [
    ("7000,0.5", r"line 2: `knee_speed_rpm` \(7000.0\) must be <= `max_speed_rpm`"),
    ("4500,2.0", r"line 2: `torque_at_max_speed_nm` \(2.0\) must be <= `peak_torque_nm`"),
    ("6000,0.5", r"`torque_at_max_speed_nm` \(0.5\) must equal `peak_torque_nm`"),
    ("-1,0.5", r"`knee_speed_rpm` \('-1'\) must be a finite number > 0 or empty"),
])
def test_bad_curve_columns_one_line(cells, message):
    text = HEADER + f"m,v,100,0.318,1.11,6e-6,3000,6000,0.4,{cells},test row\n"
    with pytest.raises(SpecError, match=message):
        catalogue_from_text(text, "motors.csv")
    ok = catalogue_from_text(HEADER + "m,v,100,0.318,1.11,6e-6,3000,6000,0.4,4500,,row\n",
                             "motors.csv")
    assert math.isnan(ok["torque_at_max_speed_nm"][0]) and ok["knee_speed_rpm"][0] == 4500


@pytest.fixture(scope="module")
def lift():
    spec = load_sizing_spec("problems/sizing_vertical_lift.toml")
    motors, screws = load_catalogues()
    return spec, size_axis(spec, motors, screws)


def test_worst_case_time_and_written_problem_equal_solve_exact(lift):
    spec, result = lift
    for rank in (1, 2, 3):
        i = int(result.ranking[rank - 1])
        problem = candidate_problem(result, rank)
        assert problem.input.torque_speed is not None
        plan = solve_exact(problem)
        assert result.columns["worst_case_time_s"][i] == pytest.approx(plan.t_f_s, rel=1e-9)


def test_plan_scale_is_the_smallest_curve_fraction_that_meets_the_time(lift):
    spec, result = lift
    eta_frac = spec.margins.feedback_fraction
    checked = 0
    for i in np.flatnonzero(np.isfinite(result.columns["curve_scale"]))[::37][:8]:
        c = result.candidates.take(slice(i, i + 1))
        ax = axis_arrays(spec, c)
        s = float(result.columns["curve_scale"][i])
        peak = float(c["peak_torque_nm"][0])
        assert result.utilisation[i, 1] == pytest.approx(s, rel=1e-12)  # peak_torque column
        from ballscrew_opt.sizing.evaluate import candidate_curves

        speeds, torques, _ = candidate_curves(c)
        v_lim = float(result.columns["velocity_limit_rad_s"][i])

        def t_at(scale, speeds=speeds, torques=torques, ax=ax, peak=peak, v_lim=v_lim,
                 sign=1.0):
            points = zip(speeds[0], scale * torques[0], strict=True)
            return solve_exact(_problem(sign * ax["distance_rad"][0], ax["beta_min"][0],
                                        ax["beta_max"][0], ax["alpha_min"][0],
                                        ax["alpha_max"][0], ax["disturbance_max"][0],
                                        scale * peak, eta_frac * peak, points, v_lim,
                                        (ax["constant_load_min"][0],
                                         ax["constant_load_max"][0]),
                                        (ax["coulomb_min"][0], ax["coulomb_max"][0]))).t_f_s

        def t_worst(scale, t_at=t_at, r=ax["distance_rad"][0]):
            # The vertical lift's up move and its down move (the load mirrored, as
            # a move of -r): the curve fraction is the one the slower of them needs.
            return max(t_at(scale, sign=1.0), t_at(scale, sign=-1.0))

        # at s the plan arrives in the required time; 1e-6 less curve is late
        assert t_worst(s) == pytest.approx(spec.move.move_time_s, rel=1e-9)
        assert t_worst(s * (1 - 1e-6)) > spec.move.move_time_s
        checked += 1
    assert checked >= 4


def test_curve_changes_verdicts_only_through_the_curve(lift):
    spec, result = lift
    motors, screws = load_catalogues()
    flat = size_axis(dataclasses.replace(spec, margins=dataclasses.replace(
        spec.margins, torque_speed="flat")), motors, screws)
    # The curve can only raise the peak-torque and move-time utilisations
    for j in (0, 1):
        assert np.all(result.utilisation[:, j] >= flat.utilisation[:, j] * (1 - 1e-9))
    # (the RMS may move either way: the curve plan is another plan, with signed loads)


def test_signed_plan_rms_against_sampled_trajectory():
    # Horizontal transfer, top candidate: sample the curve plan (solve_exact at the
    # candidate's curve scale) and integrate the signed torque (J a + friction sgn v +
    # viscous) ^2 over the cycle. The sizing value is exact but for the viscous term's
    # square, bounded above (integral of v^2 dt <= v_pk x distance), so it may only
    # exceed the sample.
    spec = load_sizing_spec("problems/sizing_transfer_horizontal.toml")
    motors, screws = load_catalogues()
    result = size_axis(spec, motors, screws)
    i = int(result.ranking[0])
    c = result.candidates.take(slice(i, i + 1))
    from ballscrew_opt.sizing import physics
    from ballscrew_opt.sizing.evaluate import candidate_curves

    ax = axis_arrays(spec, c)
    s = float(result.columns["curve_scale"][i])
    peak = float(c["peak_torque_nm"][0])
    speeds, torques, _ = candidate_curves(c)
    problem = _problem(ax["distance_rad"][0], ax["beta_min"][0], ax["beta_max"][0],
                       ax["alpha_min"][0], ax["alpha_max"][0], ax["disturbance_max"][0],
                       s * peak, spec.margins.feedback_fraction * peak,
                       zip(speeds[0], s * torques[0], strict=True),
                       float(result.columns["velocity_limit_rad_s"][i]),
                       coulomb=(ax["coulomb_min"][0], ax["coulomb_max"][0]))
    plan = solve_exact(problem)
    t = np.linspace(0.0, plan.t_f_s, 400001)
    sample = plan.trajectory.sample(t)
    a, v = sample.acceleration_rad_s2, sample.velocity_rad_s
    load, drive = spec.load, spec.drive
    lead = float(c["lead_m"][0])
    g_min = 1 - drive.torque_gain_tolerance
    weight = load.mass_max_kg * physics.GRAVITY_M_S2
    f = (load.friction_coefficient * weight + load.external_force_n
         + load.guide_damping_max_ns_m * v * lead / (2 * math.pi))
    pre = physics.preload_torque_nm(drive.preload_n, lead, float(c["nominal_diameter_m"][0]))
    c_v = (physics.force_to_torque_nm(f, lead, drive.efficiency) + pre
           + drive.disturbance_torque_nm
           + (drive.motor_damping_max_nms_rad + drive.screw_damping_max_nms_rad) * v)
    torque = (float(ax["inertia_max_kgm2"][0]) * a + c_v) / g_min
    energy_move = np.trapezoid(torque**2, t)
    hold = float(ax["hold_torque"][0])
    cycle = spec.move.move_time_s + spec.move.dwell_s
    # forward and back are mirror images on a horizontal axis: same energy each way
    n_moves = sum(1 for seg in spec.segments() if seg.is_move)
    dwell_energy = sum(hold**2 * seg.time_s for seg in spec.segments()
                       if not seg.is_move and seg.hold == "servo")
    total = sum(seg.time_s for seg in spec.segments())
    rms = math.sqrt((n_moves * energy_move + dwell_energy) / total)
    sized = float(result.columns["rms_torque_nm"][i])
    assert cycle > 0
    assert sized >= rms * (1 - 1e-5)   # an upper bound (sampling error ~1e-6)
    # The viscous bound (integral of v^2 dt <= v_pk x distance) costs 2.05 % here
    # (0.4511 against 0.4420 N m): this axis has 0.25 N m of damping torque at top speed.
    assert sized == pytest.approx(rms, rel=0.03)


def test_calculation_sheet_shows_the_curve(lift):
    from ballscrew_opt.sizing.sheet import calculation_sheet, sheet_text

    spec, result = lift
    sheet = calculation_sheet(result, 1)
    row = next(c for c in sheet["checks"] if c["check"] == "peak_torque")
    names = {x["name"]: x for x in row["inputs"]}
    i = int(result.ranking[0])
    knee = names["knee speed (peak torque held to it)"]
    # shipped rows: the default curve, knee at the rated speed (3000 rpm for all of them)
    assert knee["value"] == pytest.approx(3000.0) and "not confirmed" in knee["source"]
    top = names["curve's torque at the plan's top speed"]["value"]
    assert top == pytest.approx(result.columns["curve_torque_at_peak_speed_nm"][i])
    assert row["utilisation"] == pytest.approx(result.columns["curve_scale"][i], rel=1e-12)
    assert "under the torque-speed curve" in sheet_text(sheet)
