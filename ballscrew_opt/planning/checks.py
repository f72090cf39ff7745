"""Self-checks a discretised plan must pass before it may be called optimal.

A solver's "success" is a statement about its own scaled problem. A plan is
reported as optimal only if, in the problem's units,

* it ends at r: |x(t_f) - r| <= ``end_position_rtol`` |r|;
* it ends at rest: |v(t_f)| <= ``end_velocity_rtol`` |r| / t_f;
* it stays inside the envelope between the nodes: on each side, the worst
  excess over the limit is at most ``envelope_rtol`` times that side's room
  (u_high - D above, -u_low - D below; with dry friction or a torque-speed
  curve, the rooms at rest of :class:`Envelope`), plus any allowance the discretisation
  itself implies (the jerk-limited plan's, stated by the caller);
* it is no faster than the exact optimum: t_f >= (1 - ``time_rtol``) T*
  (every admissible move takes at least T*; the discrete plans are admissible,
  so a shorter t_f is a wrong answer, not a better one).

Otherwise the planner returns ``status = "solver_failure"`` with the check that
failed (``bsopt solve`` exits 4), or tries its fallback first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ballscrew_opt.envelope import Envelope


@dataclass(frozen=True)
class PlanTolerances:
    """The named tolerances of :func:`check_plan` (see the module docstring).

    Attributes
    ----------
    end_position_rtol : float, default 1e-8
        Of |r|: the boundary-condition tolerance of the tests (IPOPT meets its
        equality constraints to ~1e-10 of r on the scaled problem).
    end_velocity_rtol : float, default 1e-8
        Of |r| / t_f.
    envelope_rtol : float, default 1e-7
        Of each side's room. IPOPT relaxes bounds by 1e-8 of the scaled row
        (its ``bound_relax_factor``) and Clarabel meets them to ~1e-8; 1e-7
        leaves a factor of ten (0.5 uV on the paper's 5 V rig).
    time_rtol : float, default 1e-7
        Of T*: the solvers' feasibility tolerances buy at most ~1e-8 of time
        (1.4e-9 seen on a frictionless box the grid represents exactly).
    """

    end_position_rtol: float = 1e-8
    end_velocity_rtol: float = 1e-8
    envelope_rtol: float = 1e-7
    time_rtol: float = 1e-7


@dataclass(frozen=True)
class CheckOutcome:
    """What :func:`check_plan` measured; ``failure`` is None when every check passed."""

    failure: str | None
    details: dict = field(default_factory=dict)


def check_plan(
    trajectory,
    envelope: Envelope,
    exact_t_f_s: float,
    grid_s: np.ndarray | None = None,
    violation_allowance: float = 0.0,
    tolerances: PlanTolerances = PlanTolerances(),
) -> CheckOutcome:
    """Check a piecewise-cubic plan against its own problem.

    Parameters
    ----------
    trajectory : PiecewiseConstantAcceleration or PiecewiseConstantJerk
        The plan, signed, starting at rest at 0.
    envelope : Envelope
        The problem's envelope (margin applied, not mirrored).
    exact_t_f_s : float
        T* from the exact planner, s (NaN skips the time check).
    grid_s : ndarray, optional
        Instants to check the envelope at, s. Default: both ends of every
        interval with that interval's acceleration, which covers every instant
        when the acceleration is constant on each interval (v linear, rows
        linear in v).
    violation_allowance : float, default 0
        Envelope excess the discretisation is known to allow, input units.
    tolerances : PlanTolerances

    Returns
    -------
    CheckOutcome
        ``details``: ``max_violation`` (input units), ``end_position_error_rad``,
        ``end_velocity_error_rad_s``, ``exact_t_f_s``.
    """
    tol = tolerances
    r = trajectory.distance_rad
    t_f = trajectory.duration_s
    end_x = float(trajectory.knot_position_rad[-1])
    end_v = float(trajectory.knot_velocity_rad_s[-1])
    if grid_s is None:
        a = np.repeat(trajectory.acceleration_segments_rad_s2, 2)
        v = np.column_stack(
            [trajectory.knot_velocity_rad_s[:-1], trajectory.knot_velocity_rad_s[1:]]
        ).ravel()
    else:
        sample = trajectory.sample(grid_s)
        a, v = sample.acceleration_rad_s2, sample.velocity_rad_s
    p = envelope.plant
    if envelope.curve is None and not p.coulomb_max and not p.has_constant_load:
        room_high = envelope.u_high - p.disturbance_max
        room_low = -envelope.u_low - p.disturbance_max
        excess_high = float(np.max(envelope.tau_high(a, v) - envelope.u_high))
        excess_low = float(np.max(envelope.u_low - envelope.tau_low(a, v)))
    else:
        # Dry friction: the plan's instants at v = 0 are judged from inside the move;
        # the rooms are those at rest of the move's own direction.
        direction = 1.0 if r > 0 else -1.0
        forward = envelope.for_direction(direction)
        room_high, room_low = (
            (forward.drive_room, forward.brake_room) if direction > 0
            else (forward.brake_room, forward.drive_room)
        )
        # A speed of the wrong sign within the end-velocity tolerance is rest:
        # rounding must not flip the friction.
        at_rest = tol.end_velocity_rtol * abs(r) / t_f if math.isfinite(t_f) and t_f > 0 else 0.0
        v = np.where(np.abs(v) <= at_rest, 0.0, v)
        v_limits = v
        if envelope.curve is not None:  # the solvers meet the speed bound to their tolerance
            end = envelope.curve.end_speed_rad_s
            v_limits = np.where(np.abs(v) <= end * (1.0 + tol.envelope_rtol),
                                np.clip(v, -end, end), v)
        excess_high = float(np.max(envelope.tau_high(a, v, direction)
                                   - envelope.upper_limit(v_limits)))
        excess_low = float(np.max(envelope.lower_limit(v_limits)
                                  - envelope.tau_low(a, v, direction)))
    details = {
        "max_violation": max(excess_high, excess_low),
        "end_position_error_rad": abs(end_x - r),
        "end_velocity_error_rad_s": abs(end_v),
        "exact_t_f_s": exact_t_f_s,
    }
    failure = None
    if not (math.isfinite(t_f) and t_f > 0):
        failure = f"its duration t_f = {t_f:.3g} s is not a positive number"
    elif not abs(end_x - r) <= tol.end_position_rtol * abs(r):
        failure = (
            f"its plan ends {abs(end_x - r):.3g} rad from r = {r:.6g} rad "
            f"(end_position_rtol {tol.end_position_rtol:g} of |r|)"
        )
    elif not abs(end_v) <= tol.end_velocity_rtol * abs(r) / t_f:
        failure = (
            f"its plan ends at {end_v:.3g} rad/s, not at rest "
            f"(end_velocity_rtol {tol.end_velocity_rtol:g} of |r|/t_f)"
        )
    elif not excess_high <= tol.envelope_rtol * room_high + violation_allowance:
        failure = (
            f"its plan needs {excess_high:.3g} input units above u_max - feedback_margin "
            f"(envelope_rtol {tol.envelope_rtol:g} of the room {room_high:.3g})"
        )
    elif not excess_low <= tol.envelope_rtol * room_low + violation_allowance:
        failure = (
            f"its plan needs {excess_low:.3g} input units below u_min + feedback_margin "
            f"(envelope_rtol {tol.envelope_rtol:g} of the room {room_low:.3g})"
        )
    elif math.isfinite(exact_t_f_s) and not t_f >= (1.0 - tol.time_rtol) * exact_t_f_s:
        failure = (
            f"its t_f = {t_f:.9g} s is below the exact optimum {exact_t_f_s:.9g} s "
            f"(time_rtol {tol.time_rtol:g})"
        )
    return CheckOutcome(failure, details)
