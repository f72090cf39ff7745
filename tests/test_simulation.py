"""Batch simulator: RK4 order, zero-order hold, plants, closed-loop acceptance."""

import math

import numpy as np
import pytest

from ballscrew_opt.closed_form import closed_form_arrival
from ballscrew_opt.control import ImprovedGSMC, SlidingModeController, StepReference
from ballscrew_opt.errors import SpecError
from ballscrew_opt.problem_io import load_problem
from ballscrew_opt.simulation.batch import SimulationOptions, simulate_batch
from ballscrew_opt.simulation.metrics import (
    compute_metrics,
    tolerance_from_counts,
    total_variation,
)
from ballscrew_opt.simulation.plant import (
    make_plants,
    monte_carlo_plants,
    nominal_plants,
    vertex_plants,
)
from ballscrew_opt.spec import PlantBox


@pytest.fixture(scope="module")
def problem():
    return load_problem()


class ConstantInput(SlidingModeController):
    """u = u0 regardless of the state (for the integrator test)."""

    def law(self, f, f_dot, theta, theta_dot):
        return np.full_like(theta, 1.0), np.zeros_like(theta)


def _constant_input_error(substeps: int) -> float:
    # beta theta'' + alpha theta' = u0 with k = alpha/beta = 200 1/s and a 5 ms hold,
    # so k h is 0.25 ... 0.03: the asymptotic RK4 regime, above round-off.
    beta, alpha, u0, ts, horizon = 1e-3, 0.2, 1.0, 5e-3, 0.05
    box = PlantBox(beta, beta, alpha, alpha, 0.0)
    law = ConstantInput(box, StepReference(1.0), 1.0, ts, -10.0, 10.0)
    plants = make_plants([beta], [alpha], ["none"], [0.0])
    res = simulate_batch(law, plants, SimulationOptions(horizon, substeps=substeps))
    k, t = alpha / beta, res.t_s
    exact = u0 / alpha * (t - (1 - np.exp(-k * t)) / k)
    return float(np.max(np.abs(res.theta_rad[:, 0] - exact)))


def test_rk4_error_falls_16x_per_halving():
    errors = [_constant_input_error(n) for n in (4, 8, 16)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    # Fourth order: 2^4 = 16 (measured 17.8 and 16.9 at k h = 0.125 ... 0.03).
    for ratio in ratios:
        assert 14.0 < ratio < 19.0, (errors, ratios)


def _known_plant_max_s(problem, sample_time_s):
    p = problem.plant
    box = PlantBox(p.beta_nominal, p.beta_nominal, p.alpha_nominal, p.alpha_nominal, 0.0)
    traj = closed_form_arrival(problem).trajectory()
    law = ImprovedGSMC(box, traj, problem.controller.c, sample_time_s, -5.0, 5.0)
    plants = make_plants([p.beta_nominal], [p.alpha_nominal], ["none"], [0.0])
    res = simulate_batch(law, plants, SimulationOptions(1.0))
    return float(np.max(np.abs(res.sliding_rad_s))), traj


def test_known_plant_without_disturbance_keeps_s_near_zero(problem):
    # Exactly known plant (degenerate box, D = 0): the law is the computed torque,
    # s' = 0 in continuous time, and the only error is the zero-order hold: f' =
    # x'' + c x' is held while x' grows by a Ts, so s drifts at c |a| Ts / 2 until
    # the switch t_b. That bound (0.62 rad/s, e = s/c < 0.1 rad) must hold, and the
    # drift must halve with Ts (first order in the hold, not a fault of the law).
    # Measured: 0.716 rad/s against the leading-term 0.618 (the held alpha theta'
    # term adds to it), so 1.25x the estimate.
    ts = problem.controller.sample_time_s
    s_max, traj = _known_plant_max_s(problem, ts)
    bound = problem.controller.c * abs(traj.acceleration_rad_s2) * ts / 2 * traj.switch_time_s
    assert s_max <= 1.25 * bound
    s_half, _ = _known_plant_max_s(problem, ts / 2)
    assert s_half / s_max == pytest.approx(0.5, abs=0.05)
    # The uncertain box's switching gain, by contrast, chatters: its input's total
    # variation is orders of magnitude above the known plant's smooth input.
    p = problem.plant
    plant = make_plants([p.beta_nominal], [p.alpha_nominal], ["none"], [0.0])
    box = PlantBox(p.beta_nominal, p.beta_nominal, p.alpha_nominal, p.alpha_nominal, 0.0)
    smooth = ImprovedGSMC(box, traj, problem.controller.c, ts, -5.0, 5.0)
    switching = ImprovedGSMC.from_problem(problem, traj)
    tv = [
        total_variation(simulate_batch(law, plant, SimulationOptions(1.0)).u_applied[:, 0])
        for law in (smooth, switching)
    ]
    assert tv[1] > 20 * tv[0]


def test_improved_gsmc_nominal_arrives_within_2_percent_of_plan(problem):
    traj = closed_form_arrival(problem).trajectory()
    law = ImprovedGSMC.from_problem(problem, traj)
    res = simulate_batch(law, nominal_plants(problem), SimulationOptions(1.2))
    # Arrival within 1 count (the 10-count band is entered 15 ms, 2.2 %, before t_f
    # by the reference itself: sqrt(2 * 0.0628 / 546) = 0.0152 s).
    tol = tolerance_from_counts(1, problem.rig.encoder_counts_per_rev)
    m = compute_metrics(res, tol)
    assert abs(m.arrival_time_s[0] - traj.duration_s) <= 0.02 * traj.duration_s
    assert m.max_abs_u_applied[0] <= problem.input.u_max


def test_batch_equals_one_plant_at_a_time(problem):
    traj = closed_form_arrival(problem).trajectory()
    law = ImprovedGSMC.from_problem(problem, traj, boundary_layer_rad_s=1.0)
    plants = vertex_plants(problem)
    together = simulate_batch(law, plants, SimulationOptions(0.3))
    for i in (0, 9, 23):  # random-disturbance plants excepted: their stream depends on n
        alone = simulate_batch(law, plants.subset([i]), SimulationOptions(0.3))
        if plants.kind[i] != "random":
            np.testing.assert_allclose(alone.theta_rad[:, 0], together.theta_rad[:, i],
                                       rtol=1e-12, atol=1e-12)


def test_saturation_and_dac_quantisation(problem):
    from ballscrew_opt.control import ConventionalSMC

    law = ConventionalSMC.from_problem(problem)
    opts = SimulationOptions(0.05, dac_bits=8, encoder_counts_per_rev=1000)
    res = simulate_batch(law, nominal_plants(problem), opts)
    assert res.u_requested.max() > 20.0 and res.u_applied.max() == pytest.approx(5.0)
    step = 10.0 / 255
    levels = (res.u_applied + 5.0) / step
    np.testing.assert_allclose(levels, np.round(levels), atol=1e-9)


def test_vertex_and_monte_carlo_sets_stay_in_the_box(problem):
    p = problem.plant
    v = vertex_plants(problem)
    assert v.size == 24 and set(zip(v.beta, v.alpha, strict=True)) == set(p.vertices())
    mc = monte_carlo_plants(problem, 500, seed=3)
    assert np.all((mc.beta >= p.beta_min) & (mc.beta <= p.beta_max))
    bound = (np.abs(mc.constant) + mc.sinusoid_amplitude + mc.random_amplitude
             + mc.coulomb_level)
    assert np.all(bound <= p.disturbance_max + 1e-15)
    again = monte_carlo_plants(problem, 500, seed=3)
    np.testing.assert_array_equal(mc.beta, again.beta)
    with pytest.raises(SpecError, match="must be a whole number >= 1"):
        monte_carlo_plants(problem, 0)


def test_coulomb_friction_opposes_motion_and_sticks_at_rest():
    from ballscrew_opt.simulation.plant import coulomb_direction, resolve_stops

    plants = make_plants([1e-3], [0.0], ["coulomb"], [0.03])
    assert plants.coulomb_level[0] == 0.03
    f = np.full(4, 0.03)
    # moving: against the motion whatever the drive; at rest: held inside the band,
    # breaking away beyond it, in the drive's direction
    s, stuck = coulomb_direction(np.array([5.0, -2.0, 0.0, 0.0]),
                                 np.array([-1.0, 1.0, 0.02, -0.05]), f)
    np.testing.assert_array_equal(s, [1.0, -1.0, 0.0, -1.0])
    np.testing.assert_array_equal(stuck, [2])
    # a plant braking to a stop inside a step of 1 ms: theta' = 0.1 rad/s, net
    # deceleration (drive 0.01 + F 0.03) / beta 1e-3 = 40 rad/s^2 stops it after
    # 2.5 ms... in a step of 5 ms, after 0.1 / 40 s = 2.5 ms and 0.1^2 / 80 = 1.25e-4 rad
    # (alpha = 0: uniform deceleration), and it sticks there (|0.01| <= 0.03).
    one = np.ones(1)
    theta, omega = resolve_stops(0.0 * one, 0.1 * one, 1.0 * one, -0.1 * one, one,
                                 np.zeros(0, int), -0.01 * one, 0.03 * one, 0.0 * one,
                                 1e3 * one, 5e-3)
    assert theta[0] == pytest.approx(1.25e-4, rel=1e-12) and omega[0] == 0.0


def test_one_sample_map_is_the_rk4_substeps_one_after_the_other():
    # plant.sample_coefficients against classical RK4 written out on acceleration, 3
    # substeps, a held drive D plus A sin(w t + phi) at the nodes (t_k = 0.37 s). Both
    # are the same arithmetic in exact arithmetic: they differ by rounding, some 1e-16
    # of each term; 1e-12 relative would catch a wrong node time (w h / 2 ~ 1e-2) or a
    # coefficient off by one substep (~ h lambda ~ 1e-2) by ten orders of magnitude.
    from ballscrew_opt.simulation.plant import acceleration, sample_coefficients

    beta, alpha = np.array([7e-4, 2.3e-3, 1e-3]), np.array([0.02, 0.006, 0.0])
    w, phi, amp = np.array([31.4, 125.0, 3.0]), np.array([0.3, -1.2, 2.0]), 0.03
    h, subs, t_k, drive = 1e-3 / 3, 3, 0.37, np.array([0.5, -1.0, 0.01])
    om0, th0 = np.array([3.0, -20.0, 0.0]), np.array([1.0, 0.5, -2.0])
    m = sample_coefficients(alpha, 1.0 / beta, h, subs, w)
    s_k, c_k = np.sin(w * t_k + phi), np.cos(w * t_k + phi)
    om = m["A"] * om0 + m["B"] * drive + amp * (m["P_w"] * s_k + m["Q_w"] * c_k)
    th = th0 + m["C"] * om0 + m["E"] * drive + amp * (m["P_t"] * s_k + m["Q_t"] * c_k)

    def d(t):
        return drive + amp * np.sin(w * t + phi)

    ref_om, ref_th = om0.copy(), th0.copy()
    for j in range(subs):
        t0 = t_k + j * h
        a1 = acceleration(d(t0), ref_om, alpha, 1.0 / beta)
        a2 = acceleration(d(t0 + h / 2), ref_om + h / 2 * a1, alpha, 1.0 / beta)
        a3 = acceleration(d(t0 + h / 2), ref_om + h / 2 * a2, alpha, 1.0 / beta)
        a4 = acceleration(d(t0 + h), ref_om + h * a3, alpha, 1.0 / beta)
        ref_th = ref_th + h / 6 * (ref_om + 2 * (ref_om + h / 2 * a1)
                                   + 2 * (ref_om + h / 2 * a2) + ref_om + h * a3)
        ref_om = ref_om + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    np.testing.assert_allclose(om, ref_om, rtol=1e-12)
    np.testing.assert_allclose(th - th0, ref_th - th0, rtol=1e-12)


def test_options_reject_bad_values():
    with pytest.raises(SpecError, match="`horizon_s`"):
        SimulationOptions(0.0)
    with pytest.raises(SpecError, match="`substeps`"):
        SimulationOptions(1.0, substeps=0)


@pytest.mark.slow
def test_zero_reaching_margin_leaves_a_vertex_stuck_and_eta_fixes_it(problem):
    # beta_min, alpha_max, d = -D: at rest eq (4) asks +D, exactly cancelling d.
    traj = closed_form_arrival(problem).trajectory()
    plants = vertex_plants(problem)
    idx = [i for i, lab in enumerate(plants.labels) if lab == "beta_min, alpha_max, d: -D"]
    tol = tolerance_from_counts(10, 1000)
    stuck = compute_metrics(simulate_batch(ImprovedGSMC.from_problem(problem, traj),
                                           plants.subset(idx), SimulationOptions(1.5)), tol)
    assert math.isnan(stuck.settling_time_s[0])
    fixed_law = ImprovedGSMC.from_problem(problem, traj, reaching_margin=0.1)
    fixed = compute_metrics(simulate_batch(fixed_law, plants.subset(idx),
                                           SimulationOptions(1.5)), tol)
    assert fixed.settling_time_s[0] < 1.0
