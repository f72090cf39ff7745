"""A known-sign constant load L (gravity on a vertical axis) in the simulator and the law.

The plant is beta theta'' + alpha theta' + f_c sgn(theta') + L = u + d (positive L
opposes positive motion); the controller treats L as known: its centre adds the
box's L_hat, its gain the half-width dL (the envelope's tau_h/tau_l carry L_max and
L_min). Checked by physics, each with its tolerance said:

* the right-hand side against scipy's solve_ivp fed the same held inputs;
* an exactly known load (L_min = L_max) is cancelled by the feedforward: the
  closed loop moves as the same axis without load, the input shifted by L;
* a vertical axis (L in 0.084 ... 0.156 N m) follows an up and a down move on
  every vertex plant within the input limits and settles, and at cruise the
  applied input is beta a + alpha v + L (- d), L included.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ballscrew_opt.control import ImprovedGSMC
from ballscrew_opt.control.sliding import LawTerms
from ballscrew_opt.envelope import Envelope
from ballscrew_opt.planning.exact import solve_exact
from ballscrew_opt.problem_io import problem_from_dict
from ballscrew_opt.simulation.batch import SimulationOptions, simulate, simulate_batch
from ballscrew_opt.simulation.plant import (
    make_plants,
    monte_carlo_plants,
    nominal_plants,
    vertex_plants,
)

#: A vertical axis in torque units (N m, rad): about a 200 W motor lifting 6-9 kg on a
#: 16 x 10 mm screw; gravity m g l / (2 pi eta) is 0.084 ... 0.156 N m.
VERTICAL = """
title = "vertical axis, torque input"
[move]
distance_rad = 62.83185307179586
[plant]
beta_min = 5.45e-5
beta_max = 7.29e-5
alpha_min = 6.2e-5
alpha_max = 2.2e-4
disturbance_max = 0.021
constant_load_min = 0.084
constant_load_max = 0.156
[input]
u_min = -1.91
u_max = 1.91
feedback_margin = 0.25
[limits]
velocity_max_rad_s = 314.0
[rig]
encoder_counts_per_rev = 131072
[controller]
sample_time_s = 0.001
c = 80.0
reaching_margin = 0.1
boundary_layer_rad_s = 2.0
"""
#: Settling band: 1 % of a revolution (0.1 mm on the 10 mm lead; the documented band
#: without an encoder). Ten counts of the 17-bit encoder (4.8e-4 rad) cannot be held
#: at T_s = 1 ms on this light axis: sampled stability of the boundary layer needs
#: phi >~ K T_s / beta_min ~ 1.7 rad/s, and the load's uncertainty dL alone then
#: leaves an error up to phi / c at rest (0.025 rad here), inside 0.063 rad.
BAND_RAD = 2 * math.pi / 100


@pytest.fixture(scope="module")
def vertical():
    return problem_from_dict(tomllib.loads(VERTICAL))


def _reverse(problem):
    return dataclasses.replace(problem, move=dataclasses.replace(
        problem.move, distance_rad=-problem.move.distance_rad))


def test_the_law_reads_the_load_off_the_envelope(vertical):
    # centre L_hat, gain D + dL: the envelope's tau_h/tau_l at rest, a = 0 (no friction)
    p = vertical.plant
    terms = LawTerms.from_box(p)
    assert terms.centre_0 == pytest.approx(0.12, rel=1e-12)
    assert terms.gain_0 == pytest.approx(p.disturbance_max + 0.036, rel=1e-12)
    env = Envelope(p, -1.91, 1.91)
    v = np.array([250.0, -100.0, 0.0])
    ctrl = ImprovedGSMC.from_problem(vertical, solve_exact(vertical).trajectory,
                                     reaching_margin=0.0, boundary_layer_rad_s=0.0)
    # s < 0 everywhere (f large): u = tau_h of the envelope at (w, theta') with w = f' -
    # c theta' = -c theta' (f' = 0); s > 0: tau_l (1e-12: the terms read off once)
    c = ctrl.c_per_s
    theta = np.zeros(3)
    for f, tau in ((1e6, env.tau_high), (-1e6, env.tau_low)):
        u, s = ctrl.law(f, 0.0, theta, v)
        np.testing.assert_allclose(u, tau(-c * v, v), rtol=1e-12, atol=1e-15)


def test_plant_sets_carry_the_load(vertical):
    p = vertical.plant
    v = vertex_plants(vertical)
    assert v.size == 48  # 4 vertices x 2 load ends x 6 disturbance cases
    assert sorted(set(v.constant_load.tolist())) == [0.084, 0.156]
    assert "constant_load_max" in v.labels[-1]
    mc = monte_carlo_plants(vertical, 2000, seed=1)
    assert p.constant_load_min <= mc.constant_load.min() < mc.constant_load.max() <= 0.156
    assert nominal_plants(vertical).constant_load[0] == pytest.approx(0.12)
    one = problem_from_dict(tomllib.loads(VERTICAL.replace("0.084", "0.156")))
    assert vertex_plants(one).size == 24 and set(vertex_plants(one).constant_load) == {0.156}
    # a box without load draws the same Monte Carlo plants as before (load drawn last)
    flat = problem_from_dict(tomllib.loads(VERTICAL.replace("constant_load_min = 0.084\n", "")
                                           .replace("constant_load_max = 0.156\n", "")))
    mc0 = monte_carlo_plants(flat, 2000, seed=1)
    np.testing.assert_array_equal(mc0.beta, mc.beta)
    assert not mc0.has_constant_load


def _stick_slip_step(plants, i, u, t0, t1, x):
    """beta theta'' = u + d(t) - L - F sgn(theta') - alpha theta' with stiction, written
    anew on solve_ivp: slip with the friction's sign fixed up to the event theta' = 0,
    then stick (while |u + d - L| <= F, up to the event |u + d - L| = F) or reverse."""
    beta, alpha = plants.beta[i], plants.alpha[i]
    coul, load = plants.coulomb_level[i], plants.constant_load[i]
    amp, w2 = plants.sinusoid_amplitude[i], 2 * math.pi * plants.sinusoid_frequency_hz[i]
    phase, const = plants.sinusoid_phase_rad[i], plants.constant[i]

    def drive(t):
        return u + const + amp * math.sin(w2 * t + phase) - load

    t, x = t0, np.array(x, dtype=float)
    while t < t1 - 1e-15:
        if x[1] == 0.0 and abs(drive(t)) <= coul:  # stuck until the drive breaks away
            def breaks(tt, y):
                return abs(drive(tt)) - coul
            breaks.terminal, breaks.direction = True, 1
            sol = solve_ivp(lambda tt, y: [0.0, 0.0], (t, t1), x, events=breaks,
                            rtol=1e-12, atol=1e-14)
            if sol.status != 1:
                return x
            t = float(sol.t_events[0][0]) + 1e-13
            continue
        s = np.sign(x[1]) if x[1] != 0.0 else np.sign(drive(t))

        def rhs(tt, y, s=s):
            return [y[1], (drive(tt) - coul * s - alpha * y[1]) / beta]

        def stops(tt, y, s=s):
            return y[1] * s
        stops.terminal, stops.direction = True, -1
        sol = solve_ivp(rhs, (t, t1), x, events=stops if coul else None,
                        rtol=1e-12, atol=1e-14)
        x = sol.y[:, -1].copy()
        if sol.status == 1:
            t = float(sol.t_events[0][0])
            x = np.array([sol.y_events[0][0][0], 0.0])
        else:
            t = t1
    return x


def test_right_hand_side_against_solve_ivp(vertical):
    # The simulator's RK4 (h = T_s / 4) with its stick/slip switch against solve_ivp
    # (rtol 1e-12) with events on the same held inputs, for plants with a load, a
    # constant and a sinusoidal disturbance and dry friction with stiction. RK4's error
    # on the smooth pieces is O(h^4) ~ 1e-12 rad per sample and the stops are located
    # exactly on a drive held over the step; 1e-9 rad (1/500,000 of an encoder count)
    # over 300 samples leaves room. With a sinusoid the simulator fixes the friction's
    # direction at each step's start and locates a stop on the step's mid-step drive:
    # a breakaway is found up to one step (h = 0.25 ms) late, so that plant gets 1e-6 rad.
    p = vertical.plant
    plants = make_plants([p.beta_min, p.beta_max, 6e-5, 7e-5, 5.5e-5],
                         [p.alpha_max, p.alpha_min, 1e-4, 1.5e-4, 8e-5],
                         ["none", "sinusoid", "constant", "constant", "sinusoid"],
                         [0.0, 0.021, -0.015, 0.02, 0.021],
                         [5.0, 7.0, 5.0, 5.0, 11.0], [0.0, 0.3, 0.0, 0.0, 1.0],
                         constant_load=[0.084, 0.156, 0.12, 0.156, 0.1],
                         friction=[0.0, 0.0, 0.0, 0.05, 0.04])
    ctrl = ImprovedGSMC.from_problem(vertical, solve_exact(vertical).trajectory)
    options = SimulationOptions(0.3, substeps=4)
    res = simulate_batch(ctrl, plants, options)
    ts = ctrl.sample_time_s
    stuck_samples = 0
    for i in range(plants.size):
        tol = 1e-6 if plants.sinusoid_amplitude[i] and plants.coulomb_level[i] else 1e-9
        x = np.zeros(2)
        for k in range(res.u_applied.shape[0]):
            x = _stick_slip_step(plants, i, res.u_applied[k, i], k * ts, (k + 1) * ts, x)
            assert x[0] == pytest.approx(res.theta_rad[k + 1, i], abs=tol), (i, k)
            stuck_samples += plants.coulomb_level[i] > 0 and res.theta_dot_rad_s[k + 1, i] == 0
    assert stuck_samples > 0  # the friction plants do stick (at the start, at the end)


def test_an_exactly_known_load_is_cancelled_by_the_feedforward(vertical):
    # L_min = L_max = L: the law's centre adds L, the plant subtracts it, so the
    # closed loop is the unloaded one and the applied input is shifted by L (the
    # plan has margin; no request saturates). The two runs differ only by the
    # rounding of + L - L (1e-17 V), which the boundary-layer loop (phi = 2 rad/s,
    # not chattering) keeps at ~1e-12: 1e-9 rad and 1e-9 V relative.
    loaded = problem_from_dict(tomllib.loads(VERTICAL.replace("0.084", "0.12")
                                             .replace("0.156", "0.12")))
    flat = problem_from_dict(tomllib.loads(VERTICAL.replace("constant_load_min = 0.084\n", "")
                                           .replace("constant_load_max = 0.156\n", "")))
    plan = solve_exact(flat).trajectory
    runs = []
    for problem in (loaded, flat):
        ctrl = ImprovedGSMC.from_problem(problem, plan)
        plants = vertex_plants(problem)
        keep = [i for i, k in enumerate(plants.kind) if k != "random"]
        runs.append(simulate_batch(ctrl, plants.subset(keep), SimulationOptions(0.4)))
    a, b = runs
    assert np.all(np.abs(a.u_requested) < 1.91) and np.all(np.abs(b.u_requested) < 1.91)
    np.testing.assert_allclose(a.theta_rad, b.theta_rad, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.u_applied - 0.12, b.u_applied, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("direction", [1.0, -1.0], ids=["up", "down"])
def test_vertical_axis_follows_up_and_down_moves_on_every_vertex(vertical, direction):
    problem = vertical if direction > 0 else _reverse(vertical)
    plan = solve_exact(problem).require().trajectory
    ctrl = ImprovedGSMC.from_problem(problem, plan)
    plants = vertex_plants(problem)
    run = simulate(ctrl, plants, SimulationOptions(0.6), tolerance_rad=BAND_RAD, history="all")
    m, h = run.metrics, run.history
    # every vertex plant (both ends of the load) settles within the band, the requests
    # stay within the input limits
    assert not np.isnan(m.settling_time_s).any()
    assert np.max(m.settling_time_s) <= plan.duration_s + 0.1
    assert np.all(h.u_requested <= problem.input.u_max)
    assert np.all(h.u_requested >= problem.input.u_min)
    # At cruise (the plan at its speed limit, a = 0), each sample's held input satisfies
    # the plant's equation integrated over the hold: u_k + d = beta (v_k+1 - v_k)/T_s +
    # alpha (theta_k+1 - theta_k)/T_s + L exactly up to RK4's error (~1e-12 V here).
    # Averaged over the cruise the acceleration term is small (|beta dv/T| < 2 % of L,
    # checked), so the input the axis needs there is alpha v + L: the load is in it.
    ts = ctrl.sample_time_s
    t = h.t_s[:-1]
    ref = plan.sample(t)
    cruise = np.flatnonzero((np.abs(ref.acceleration_rad_s2) == 0)
                            & (np.abs(ref.velocity_rad_s) > 0.99 * 314.0))
    cruise = cruise[5:-5]  # inside the cruise, away from the corners
    assert cruise.size > 20
    k0, k1 = cruise[0], cruise[-1] + 1
    span = (k1 - k0) * ts
    for i, kind in enumerate(plants.kind):
        if kind not in ("none", "constant"):
            continue
        d = plants.constant[i]
        beta, alpha, load = plants.beta[i], plants.alpha[i], plants.constant_load[i]
        u_mean = np.mean(h.u_applied[k0:k1, i])
        dv = h.theta_dot_rad_s[k1, i] - h.theta_dot_rad_s[k0, i]
        dtheta = h.theta_rad[k1, i] - h.theta_rad[k0, i]
        needed = beta * dv / span + alpha * dtheta / span + load - d
        assert u_mean == pytest.approx(needed, rel=1e-9, abs=1e-12), (i, plants.labels[i])
        assert abs(beta * dv / span) < 0.02 * load
        v_mean = dtheta / span
        assert u_mean + d == pytest.approx(alpha * v_mean + load, abs=0.02 * load)
        assert abs(u_mean + d - alpha * v_mean) > 0.5 * problem.plant.constant_load_min
