"""The vectorised closed form against the scalar library (the exact inverse: test_exact_inverse)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ballscrew_opt.closed_form import closed_form_arrival, required_input
from ballscrew_opt.envelope import Envelope
from ballscrew_opt.problem_io import load_problem
from ballscrew_opt.sizing.kinematics import (
    closed_form_required_input,
    closed_form_times,
    input_rooms,
)
from ballscrew_opt.spec import MotionLimits, PlantArrays, PlantBox

#: The exact planner's root is polished to ~1e-14; the inverse bisects to ~1e-15 in
#: its variable, so times agree to well below this.
ROUND_TRIP_RTOL = 1e-7

RNG = np.random.default_rng(20240501)


def _random_boxes(n=25):
    beta_min = RNG.uniform(1e-5, 1e-2, n)
    beta_max = beta_min * RNG.uniform(1.0, 3.0, n)
    alpha_min = RNG.uniform(0.0, 2e-2, n)
    alpha_max = alpha_min * RNG.uniform(1.0, 3.0, n) + RNG.uniform(0.0, 1e-3, n)
    dist = RNG.uniform(0.0, 0.2, n)
    return [PlantBox(*v) for v in zip(beta_min, beta_max, alpha_min, alpha_max, dist, strict=True)]


@pytest.mark.parametrize("v_max", [math.inf, 300.0, 150.0])
def test_closed_form_times_mirror_closed_form_arrival(v_max):
    base = load_problem()
    for box in _random_boxes(10):
        problem = dataclasses.replace(base, plant=box, limits=MotionLimits(v_max))
        expected = closed_form_arrival(problem)
        ours = closed_form_times(base.move.distance_rad, box, base.input.u_min,
                                 base.input.u_max, v_max)
        assert float(ours) == pytest.approx(expected.t_min_s, rel=1e-13)


def test_closed_form_required_input_mirrors_required_input():
    r = load_problem().move.distance_rad
    for box in _random_boxes(10):
        for t in (0.3, 0.7, 2.0):
            expected = required_input(r, box, t, 0.1, 1000.0).symmetric
            ours = closed_form_required_input(r, box, t, 0.1, 1000.0)
            assert float(ours) == pytest.approx(expected, rel=1e-13)
    # Above the velocity limit the triangular profile cannot meet the time at all.
    assert closed_form_required_input(r, PlantBox(1e-3, 1e-3, 0.0, 1e-2, 0.0), 0.1, 0.0,
                                      100.0) == np.inf


def test_closed_forms_see_friction_and_load_as_the_scalar_library():
    # With dry friction and a constant load (either sign) the rooms are those of
    # forward_edge_terms, as closed_form.required_input / closed_form_arrival use them.
    base = load_problem()
    r = base.move.distance_rad
    for box in _random_boxes(10):
        loaded = dataclasses.replace(box, coulomb_min=0.01, coulomb_max=0.03,
                                     constant_load_min=0.1, constant_load_max=0.2)
        for t in (0.5, 1.5):
            expected = required_input(r, loaded, t, 0.1).symmetric
            assert float(closed_form_required_input(r, loaded, t, 0.1)) == pytest.approx(
                expected, rel=1e-13)
            back = required_input(-r, loaded, t, 0.1).symmetric
            assert float(closed_form_required_input(r, loaded.mirrored(), t, 0.1)) == \
                pytest.approx(back, rel=1e-13)
        problem = dataclasses.replace(base, plant=loaded)
        expected = closed_form_arrival(problem)
        if expected.success:
            ours = closed_form_times(r, loaded, base.input.u_min, base.input.u_max,
                                     base.limits.velocity_max_rad_s)
            assert float(ours) == pytest.approx(expected.t_min_s, rel=1e-13)


def test_input_rooms_mirror_the_envelope():
    boxes = _random_boxes()
    u_low = -RNG.uniform(0.0, 5.0, len(boxes))
    u_high = RNG.uniform(0.0, 5.0, len(boxes))
    drive, brake = input_rooms(PlantArrays(*(np.array([getattr(b, f) for b in boxes]) for f in (
        "beta_min", "beta_max", "alpha_min", "alpha_max", "disturbance_max"))), u_low, u_high)
    for i, box in enumerate(boxes):
        env = Envelope(box, u_low[i], u_high[i])
        assert drive[i] == env.drive_room
        assert brake[i] == env.brake_room
