"""The paper's closed form (Section 4) against values worked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import vary

from ballscrew_opt.closed_form import closed_form_arrival, required_input
from ballscrew_opt.envelope import Envelope
from ballscrew_opt.errors import InfeasibleError, SpecError

# Double-precision arithmetic of a handful of operations: 1e-12 relative is
# loose enough for rounding, tight enough that any slip in a formula shows.
EXACT = 1e-12


def test_papers_problem_by_hand(paper_problem):
    # Printed parameters: r = 20 pi, beta_max = 2.3320e-3, alpha_max = 1.9971e-2,
    # D = 0.03, u_max = 5, u_min = -5.
    #   r alpha_max            = 62.831853 * 0.019971        = 1.2548149
    #   (r alpha_max)^2                                       = 1.5745605
    #   4 r beta_max (u_max-D) = 4 * 62.831853 * 2.332e-3 * 4.97 = 2.9128948
    #   sqrt(1.5745605 + 2.9128948)                          = 2.1183615
    #   t_hmin (24) = (1.2548149 + 2.1183615) / 4.97         = 0.6787075 s
    #   t_lmin (25) = sqrt(4 r beta_max / 4.97) = sqrt(0.1179267) = 0.3434045 s
    #   a = 4 r / t_hmin^2 = 251.32741 / 0.4606439           = 545.60021 rad/s^2
    #   eq (19c): min input = -a beta_max - D = -1.2723397 - 0.03 = -1.3023397
    res = closed_form_arrival(paper_problem)
    assert res.success
    assert res.t_hmin_s == pytest.approx(0.6787075, abs=1e-7)
    assert res.t_lmin_s == pytest.approx(0.3434045, abs=1e-7)
    assert res.t_min_s == res.t_hmin_s
    assert res.acceleration_rad_s2 == pytest.approx(545.60021, abs=1e-5)
    assert res.peak_velocity_rad_s == pytest.approx(2 * 20 * math.pi / 0.6787075, rel=1e-7)
    assert res.max_input == pytest.approx(5.0, rel=EXACT)  # t_hmin makes (21) an equality
    assert res.min_input == pytest.approx(-1.3023397, abs=1e-7)
    assert res.binding == "u_max"
    # Table 1 prints 0.6769 s; the printed parameters give 0.27 % more (docs/paper.md).
    assert (res.t_min_s - 0.6769) / 0.6769 == pytest.approx(0.00267, abs=5e-5)


def test_no_disturbance_no_friction_is_bang_bang_of_a_double_integrator(paper_problem):
    # alpha = 0, D = 0: t_hmin = sqrt(4 r beta / u_max), the textbook result.
    p = vary(paper_problem, plant={"alpha_min": 0.0, "alpha_max": 0.0, "disturbance_max": 0.0},
             limits={"velocity_max_rad_s": math.inf})
    res = closed_form_arrival(p)
    r, beta = p.move.distance_rad, p.plant.beta_max
    assert res.t_hmin_s == pytest.approx(math.sqrt(4 * r * beta / 5.0), rel=EXACT)
    assert res.t_lmin_s == pytest.approx(res.t_hmin_s, rel=EXACT)


def test_asymmetric_limits_choose_the_binding_one(paper_problem):
    # A weak brake: u_min = -0.5 gives t_lmin = sqrt(4 r beta_max / 0.47) > t_hmin.
    p = vary(paper_problem, input={"u_min": -0.5})
    res = closed_form_arrival(p)
    expected = math.sqrt(4 * p.move.distance_rad * p.plant.beta_max / 0.47)
    assert res.t_lmin_s == pytest.approx(expected, rel=EXACT)
    assert res.t_min_s == res.t_lmin_s and res.binding == "u_min"
    assert res.min_input == pytest.approx(-0.5, rel=EXACT)
    assert res.max_input < 5.0


def test_reverse_move_is_the_mirror(paper_problem):
    p = vary(paper_problem, input={"u_min": -3.0, "u_max": 5.0})
    fwd = closed_form_arrival(p)
    rev = closed_form_arrival(vary(p, move={"distance_rad": -p.move.distance_rad}))
    mirrored = closed_form_arrival(vary(p, input={"u_min": -5.0, "u_max": 3.0}))
    # reverse with [-3, 5] drives with u_min = -3: the same times as forward with [-5, 3]
    assert rev.t_min_s == pytest.approx(mirrored.t_min_s, rel=EXACT)
    assert rev.t_min_s > fwd.t_min_s
    assert rev.acceleration_rad_s2 == pytest.approx(-mirrored.acceleration_rad_s2, rel=EXACT)
    assert rev.min_input == pytest.approx(-mirrored.max_input, rel=EXACT)
    assert rev.max_input == pytest.approx(-mirrored.min_input, rel=EXACT)
    assert rev.binding == "u_min"


def test_symmetric_reverse_has_the_same_time(paper_problem):
    rev = closed_form_arrival(vary(paper_problem, move={"distance_rad": -20 * math.pi}))
    assert rev.t_min_s == pytest.approx(closed_form_arrival(paper_problem).t_min_s, rel=EXACT)
    assert rev.peak_velocity_rad_s < 0


def test_velocity_limit_adds_a_candidate(paper_problem):
    p = vary(paper_problem, limits={"velocity_max_rad_s": 100.0})
    res = closed_form_arrival(p)
    assert res.t_min_s == pytest.approx(2 * p.move.distance_rad / 100.0, rel=EXACT)
    assert res.binding == "velocity"
    assert res.peak_velocity_rad_s == pytest.approx(100.0, rel=EXACT)


def test_feedback_margin_shrinks_the_limits(paper_problem):
    with_margin = closed_form_arrival(vary(paper_problem, input={"feedback_margin": 0.5}))
    narrower = closed_form_arrival(vary(paper_problem, input={"u_min": -4.5, "u_max": 4.5}))
    assert with_margin.t_min_s == pytest.approx(narrower.t_min_s, rel=EXACT)
    assert with_margin.max_input == pytest.approx(4.5, rel=EXACT)


@pytest.mark.parametrize(
    "sections, fragment",
    [
        ({"input": {"u_max": 0.03}}, "must exceed the disturbance bound"),
        ({"input": {"u_min": -0.02}}, "must be below -plant.disturbance_max"),
        ({"input": {"feedback_margin": 4.98}}, "must exceed the disturbance bound"),
        ({"limits": {"velocity_max_rad_s": 0.0}}, "velocity_max_rad_s = 0 must be > 0"),
    ],
)
def test_cannot_move_is_infeasible_with_reason(paper_problem, sections, fragment):
    res = closed_form_arrival(vary(paper_problem, **sections))
    assert res.status == "infeasible" and not res.success
    assert fragment in res.message
    assert math.isnan(res.t_min_s)
    with pytest.raises(InfeasibleError):
        res.trajectory()


def test_input_extremes_match_the_envelope_along_the_profile(paper_problem):
    # eqs (18), (20): the envelope's extremes along the profile are the closed
    # form's max/min input, at t_b - 0 and t_f respectively.
    res = closed_form_arrival(paper_problem)
    traj = res.trajectory()
    env = Envelope.from_problem(paper_problem)
    t = np.linspace(0.0, res.t_min_s, 200_001)
    s = traj.sample(t)
    tau_h = env.tau_high(s.acceleration_rad_s2, s.velocity_rad_s)
    tau_l = env.tau_low(s.acceleration_rad_s2, s.velocity_rad_s)
    assert tau_h.max() == pytest.approx(res.max_input, rel=1e-5)
    assert t[np.argmax(tau_h)] == pytest.approx(res.t_min_s / 2, abs=2 * t[1])
    assert tau_l.min() == pytest.approx(res.min_input, rel=1e-9)
    assert t[np.argmin(tau_l)] == pytest.approx(res.t_min_s, abs=2 * t[1])


@pytest.mark.parametrize("distance", [20 * math.pi, -20 * math.pi, 1.0])
@pytest.mark.parametrize("limits", [(-5.0, 5.0), (-2.0, 7.0)])
def test_required_input_round_trip(paper_problem, distance, limits):
    # limits -> t_min -> required limits: the binding side comes back exactly,
    # the other side is no larger than what was given.
    p = vary(paper_problem, move={"distance_rad": distance},
             input={"u_min": limits[0], "u_max": limits[1]}, limits={"velocity_max_rad_s": 1e9})
    res = closed_form_arrival(p)
    need = required_input(distance, p.plant, res.t_min_s)
    assert need.u_max <= limits[1] * (1 + EXACT)
    assert need.u_min >= limits[0] * (1 + EXACT)
    binding_side = need.u_max if res.binding == "u_max" else need.u_min
    assert binding_side == pytest.approx(limits[1] if res.binding == "u_max" else limits[0],
                                         rel=1e-12)
    # and the required limits give back the same time
    back = closed_form_arrival(vary(p, input={"u_min": need.u_min, "u_max": need.u_max}))
    assert back.t_min_s == pytest.approx(res.t_min_s, rel=1e-12)


def test_required_input_with_margin_and_bad_values(paper_problem):
    plant = paper_problem.plant
    plain = required_input(20 * math.pi, plant, 0.6)
    margin = required_input(20 * math.pi, plant, 0.6, feedback_margin=0.25)
    assert margin.u_max == pytest.approx(plain.u_max + 0.25, rel=EXACT)
    assert margin.symmetric == max(margin.u_max, -margin.u_min)
    with pytest.raises(SpecError, match="arrival time"):
        required_input(20 * math.pi, plant, 0.0)
    with pytest.raises(InfeasibleError, match="velocity_max_rad_s"):
        required_input(20 * math.pi, plant, 0.1, velocity_max_rad_s=300.0)


# --- which limit binds under a torque-speed curve (issue 18 item 9.5) -------------------
#: The paper's rig (t_hmin = 0.6787 s, peak 2 r / t = 185.2 rad/s) under three curves.
HIGH_CURVE = ((0.0, 5.0), (300.0, 5.0), (400.0, 4.0))  # 5 V beyond the peak speed
LOW_CURVE = ((0.0, 5.0), (150.0, 5.0), (400.0, 2.0))  # 4.58 V at 185 rad/s: binds


@pytest.mark.parametrize(("curve", "v_max", "binding"), [
    (HIGH_CURVE, 100.0, "velocity"),  # t_v = 2 r / 100 = 1.2566 s, 5 V at 100 rad/s
    (HIGH_CURVE, math.inf, "u_max"),  # the curve is the flat 5 V up to the peak
    (LOW_CURVE, math.inf, "torque_speed"),
    (LOW_CURVE, 100.0, "velocity"),  # at 100 rad/s the curve is still 5 V
])
def test_the_curve_binds_only_when_it_asks_for_more_time(paper_problem, curve, v_max, binding):
    flat = closed_form_arrival(vary(paper_problem, limits={"velocity_max_rad_s": v_max}))
    res = closed_form_arrival(vary(paper_problem, input={"torque_speed": curve},
                                   limits={"velocity_max_rad_s": v_max}))
    assert res.binding == binding and res.message == f"t_min set by {binding}"
    if binding == "torque_speed":
        assert res.t_min_s > flat.t_min_s
    else:  # the curve changes nothing: the flat limits' time and binding
        assert res.t_min_s == flat.t_min_s and flat.binding == binding


def test_table_20kg_curve_is_bound_by_its_velocity_limit():
    from conftest import ROOT

    from ballscrew_opt import load_problem

    problem = load_problem(ROOT / "problems" / "table_20kg_curve.toml")
    res = closed_form_arrival(problem)
    # 2 r / v_max = 2 x 314.159 / 366 = 1.71672 s; the curve gives 1.82 N m at 366 rad/s,
    # far above the 0.30 N m the triangle asks there
    assert res.binding == "velocity"
    assert res.t_min_s == pytest.approx(2 * problem.move.distance_rad / 366.0, rel=EXACT)
