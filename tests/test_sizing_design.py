"""Continuous design: optimal lead and the required input, both methods, round trips."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ballscrew_opt.closed_form import closed_form_arrival
from ballscrew_opt.envelope import Envelope
from ballscrew_opt.errors import InfeasibleError, SpecError
from ballscrew_opt.planning.exact import exact_plan
from ballscrew_opt.problem_io import load_problem
from ballscrew_opt.sizing.catalogue import load_catalogues
from ballscrew_opt.sizing.design import (
    lead_sweep,
    optimal_lead,
    required_input_for_time,
    smallest_motor_by_method,
)
from ballscrew_opt.sizing.run import size_axis
from ballscrew_opt.sizing.spec import load_sizing_spec
from ballscrew_opt.spec import InputLimits

#: Both inverses are solved to ~1e-12; the exact planner's root to 1e-14.
ROUND_TRIP_RTOL = 1e-7


@pytest.mark.parametrize("target", [0.5, 0.68, 1.0, 2.0])
def test_required_input_round_trip_both_methods(target):
    problem = load_problem()
    req = required_input_for_time(problem, target)
    # Closed form: the paper's arrival time with limits [-U, U] is the target.
    cf_problem = dataclasses.replace(
        problem, input=InputLimits(-req.closed_form, req.closed_form, problem.input.feedback_margin)
    )
    assert closed_form_arrival(cf_problem).t_min_s == pytest.approx(target, rel=1e-12)
    # Time-optimal: the exact plan with limits [-U, U] arrives at the target.
    u = req.time_optimal - problem.input.feedback_margin
    plan = exact_plan(Envelope(problem.plant, -u, u), problem.move.distance_rad,
                      problem.limits.velocity_max_rad_s)
    assert plan.t_f_s == pytest.approx(target, rel=ROUND_TRIP_RTOL)
    # The true optimum needs less than the paper's closed form.
    assert req.time_optimal < req.closed_form
    assert req.ratio == pytest.approx(req.time_optimal / req.closed_form)


def test_required_input_at_the_papers_time_reproduces_5_volts():
    # Table 1 / eq (26): t_min = 0.6776 s at +-5 V (closed form, with the printed box).
    problem = load_problem()
    t_cf = closed_form_arrival(problem).t_min_s
    req = required_input_for_time(problem, t_cf)
    assert req.closed_form == pytest.approx(5.0, rel=1e-12)
    # The exact plan needs about half of it (2.50 V) for the same time.
    assert req.time_optimal == pytest.approx(2.50, abs=0.02)


def test_required_input_with_margin_and_reverse_move():
    problem = load_problem()
    reverse = dataclasses.replace(
        problem,
        move=dataclasses.replace(problem.move, distance_rad=-problem.move.distance_rad),
        input=InputLimits(-5.0, 5.0, 0.2),
    )
    forward = dataclasses.replace(problem, input=InputLimits(-5.0, 5.0, 0.2))
    a = required_input_for_time(reverse, 0.8)
    b = required_input_for_time(forward, 0.8)
    assert a.time_optimal == pytest.approx(b.time_optimal, rel=1e-12)
    assert a.closed_form == pytest.approx(b.closed_form, rel=1e-12)
    base = required_input_for_time(problem, 0.8)
    assert b.time_optimal - base.time_optimal == pytest.approx(0.2, rel=1e-9)


def test_required_input_errors():
    problem = load_problem()
    asym = dataclasses.replace(problem, input=InputLimits(-4.0, 5.0))
    with pytest.raises(SpecError, match="must equal"):
        required_input_for_time(asym, 0.7)
    with pytest.raises(SpecError, match="must be a finite number > 0"):
        required_input_for_time(problem, -1.0)
    # r / v_max = 62.83 / 300 = 0.209 s: below that nothing arrives.
    with pytest.raises(InfeasibleError):
        required_input_for_time(problem, 0.2)
    # 0.4 s: the triangle would peak at 2r/t = 314 rad/s > 300, the exact plan cruises.
    req = required_input_for_time(problem, 0.4)
    assert req.closed_form == math.inf and "314.159 rad/s" in req.closed_form_note
    assert math.isfinite(req.time_optimal)
    assert req.to_dict()["time_optimal_over_closed_form"] is None


def _rig_best():
    spec = load_sizing_spec("problems/sizing_choi_son_rig.toml")
    motors, screws = load_catalogues()
    result = size_axis(spec, motors, screws)
    best = int(result.ranking[0])
    motor = motors.row(int(result.candidates.motor_index[best]))
    screw = screws.row(int(result.candidates.screw_index[best]))
    return spec, result, best, motor, screw


def test_lead_sweep_matches_catalogue_candidate_and_optimum_is_a_minimum():
    spec, result, best, motor, screw = _rig_best()
    t = lead_sweep(spec, motor, screw, np.array([screw["lead_m"]]))
    assert t[0] == pytest.approx(result.columns["worst_case_time_s"][best], rel=1e-12)
    opt = optimal_lead(spec, motor, screw, 0.002, 0.2)
    assert not opt.at_bound
    neighbours = lead_sweep(spec, motor, screw, opt.lead_m * np.array([0.97, 1.03]))
    assert np.all(neighbours >= opt.worst_case_time_s)
    assert opt.worst_case_time_s <= result.columns["worst_case_time_s"][best]


def test_optimal_lead_reports_the_bound():
    spec, _, _, motor, screw = _rig_best()
    opt = optimal_lead(spec, motor, screw, 0.002, 0.01)
    assert opt.at_bound and opt.lead_m == pytest.approx(0.01, rel=1e-6)
    with pytest.raises(SpecError):
        optimal_lead(spec, motor, screw, 0.02, 0.01)


def test_smallest_motor_by_method_on_vertical_lift():
    spec = load_sizing_spec("problems/sizing_vertical_lift.toml")
    # The paper's closed form is a triangle that knows no rated-speed cap: compare the
    # two methods under the RMS rule (under the peak rule the triangle exceeds 3000 rpm
    # for every candidate and the closed form accepts none).
    spec = dataclasses.replace(spec, margins=dataclasses.replace(spec.margins,
                                                                 rated_speed_rule="rms"))
    result = size_axis(spec, *load_catalogues())
    small = smallest_motor_by_method(result)
    # The time-optimal plan accepts a smaller motor than the paper's closed form.
    assert small["time_optimal"]["rated_power_w"] < small["closed_form"]["rated_power_w"]
    for method in ("time_optimal", "closed_form"):
        m = small[method]
        assert m["required_torque_nm"] <= m["peak_torque_nm"] * (1 + 1e-9)
    assert math.isfinite(small["time_optimal"]["required_torque_nm"])


def test_both_methods_agree_without_friction_and_differ_by_half_when_friction_dominates():
    base = load_problem()
    no_limit = dataclasses.replace(base, limits=dataclasses.replace(
        base.limits, velocity_max_rad_s=math.inf))
    # alpha = 0, D = 0: the exact move is the triangle, U = 4 r beta_max / t^2 for both.
    frictionless = dataclasses.replace(no_limit, plant=dataclasses.replace(
        base.plant, alpha_min=0.0, alpha_max=0.0, disturbance_max=0.0))
    req = required_input_for_time(frictionless, 1.0)
    expected = 4 * base.move.distance_rad * base.plant.beta_max / 1.0**2
    assert req.closed_form == pytest.approx(expected, rel=1e-12)
    assert req.time_optimal == pytest.approx(expected, rel=1e-9)
    # Friction-dominated (beta tiny): the closed form pays alpha_max * 2r/t at the
    # triangle's peak, the exact plan about alpha_max * r/t at a steady speed: ratio -> 1/2.
    sticky = dataclasses.replace(no_limit, plant=dataclasses.replace(
        base.plant, beta_min=1e-7, beta_max=1e-7, disturbance_max=0.0))
    req = required_input_for_time(sticky, 1.0)
    assert req.ratio == pytest.approx(0.5, abs=0.01)
