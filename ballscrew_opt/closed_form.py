"""The paper's Section 4: closed-form arrival time of the triangular profile.

Along the profile of eq (8) the envelope (:mod:`ballscrew_opt.envelope`) is
largest just before the switch t_b = t_f/2 (eq 17b) and smallest at t_f (eq 19c).
Putting a = 4 r / t_f^2 into those two instants and asking them to fit the input
limits gives eq (23) and (22), whose roots are

    t_hmin = (r alpha_max + sqrt(r^2 alpha_max^2 + 4 r beta_max (u_max - D))) / (u_max - D)   (24)
    t_lmin = sqrt(4 r beta_max / (-u_min - D))                                             (25)
    t_min  = max(t_hmin, t_lmin)                                                             (26)

Extensions, each reducing to the paper when unused: the feedback margin eta
shrinks [u_min, u_max] to [u_min + eta, u_max - eta]; a reverse move (r < 0)
is solved as the mirrored forward move (limits swapped and negated); a velocity
limit adds the candidate t_vmin = 2 |r| / v_max, since the triangular profile
peaks at 2 |r| / t_f. Dry friction f_c in [c_min, c_max] opposes the motion: it
takes c_max from the drive room and adds c_min to the brake room. A known
constant load L in [L_min, L_max] (gravity; positive against the move) is
treated the same way, exactly: it takes L_max from the drive room and adds L_min
to the brake room (on a reverse move the mirrored load, [-L_max, -L_min]), so
eqs (24)-(25) keep their form with u_max - D replaced by the drive room
u_max - eta - D - c_max - L_max (:attr:`Envelope.drive_room`). A
torque-speed curve adds the conditions at the profile's peak speed (the
triangle's envelope is linear in v on each half, the curve concave), solved by
bisection (binding ``"torque_speed"`` when, and only when, the curve asks for a longer
time than eqs (24)-(26) and the velocity limit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ballscrew_opt.envelope import Envelope, forward_edge_terms
from ballscrew_opt.errors import InfeasibleError, SpecError
from ballscrew_opt.result import STATUS_INFEASIBLE, STATUS_OPTIMAL
from ballscrew_opt.spec import PlantBox, Problem
from ballscrew_opt.trajectory import TriangularProfile


@dataclass(frozen=True)
class ClosedFormResult:
    """The paper's closed-form estimate for one problem.

    Attributes
    ----------
    status : str
        ``"optimal"`` or ``"infeasible"`` (then ``message`` says why and times are NaN).
    message : str
    distance_rad : float
        Signed move r, rad.
    t_hmin_s, t_lmin_s : float
        Eq (24) and (25), s: the shortest t_f the upper and the lower limit allow.
    t_vmin_s : float
        2 |r| / v_max, s (0 when there is no velocity limit).
    t_min_s : float
        Eq (26) extended: the largest of the three, s.
    acceleration_rad_s2 : float
        Signed a = 4 r / t_min^2 of the first half, rad/s^2.
    peak_velocity_rad_s : float
        Signed 2 r / t_min, rad/s.
    max_input, min_input : float
        Largest tau_h and smallest tau_l along the profile, input units (eqs 18, 20).
    binding : str
        Which limit sets t_min: ``"u_max"``, ``"u_min"``, ``"velocity"`` or
        ``"torque_speed"`` (for a reverse move ``"u_min"`` drives and ``"u_max"`` brakes).
    """

    status: str
    message: str
    distance_rad: float
    t_hmin_s: float
    t_lmin_s: float
    t_vmin_s: float
    t_min_s: float
    acceleration_rad_s2: float
    peak_velocity_rad_s: float
    max_input: float
    min_input: float
    binding: str

    @property
    def success(self) -> bool:
        return self.status == STATUS_OPTIMAL

    def trajectory(self) -> TriangularProfile:
        """The paper's profile (eq 8) with this arrival time."""
        if not self.success:
            raise InfeasibleError(self.message)
        return TriangularProfile(self.distance_rad, self.t_min_s)


def _t_hmin(r: float, beta: float, alpha: float, drive: float) -> float:
    """Eq (24): root of drive t^2 - 2 r alpha t - 4 r beta = 0; r > 0, drive > 0."""
    return float(triangular_arrival_times(r, beta, alpha, drive, 1.0)[0])


def triangular_arrival_times(
    distance_rad, beta_max, alpha_max, drive_room, brake_room, velocity_max_rad_s=math.inf
):
    """Eqs (24), (25) and the velocity candidate, vectorised (forward moves).

    The one implementation of the paper's formulas: :func:`closed_form_arrival`
    calls it for one problem, sizing for many candidates.

    Parameters
    ----------
    distance_rad : array_like, r > 0, rad
    beta_max, alpha_max : array_like, plant bounds
    drive_room, brake_room : array_like, input units (> 0)
        u_max - eta - D and -u_min - eta - D of the forward move.
    velocity_max_rad_s : array_like, default inf

    Returns
    -------
    t_hmin_s, t_lmin_s, t_vmin_s : ndarray
        t_vmin = 2 r / v_max (0 without a limit).
    """
    r = np.asarray(distance_rad, dtype=float)
    drive = np.asarray(drive_room, dtype=float)
    ra = r * np.asarray(alpha_max, dtype=float)
    t_h = (ra + np.sqrt(ra**2 + 4.0 * r * beta_max * drive)) / drive
    t_l = np.sqrt(4.0 * r * beta_max / np.asarray(brake_room, dtype=float))
    v_max = np.asarray(velocity_max_rad_s, dtype=float)
    t_v = np.where(np.isfinite(v_max), 2.0 * r / v_max, 0.0)
    return t_h, t_l, t_v


def triangular_required_rooms(distance_rad, beta_max, alpha_max, arrival_time_s):
    """Invert (23) and (22): the drive and brake room a triangular move of t_f needs.

    Returns
    -------
    drive_room, brake_room : ndarray, input units
        The limits must satisfy u_max - eta - D >= drive_room and
        -u_min - eta - D >= brake_room (forward move).
    """
    r = np.asarray(distance_rad, dtype=float)
    t = np.asarray(arrival_time_s, dtype=float)
    drive = (2.0 * r * alpha_max * t + 4.0 * r * beta_max) / t**2  # (23)
    brake = 4.0 * r * beta_max / t**2  # (22)
    return drive, brake


def closed_form_arrival(problem: Problem, feedback_margin: float | None = None) -> ClosedFormResult:
    """The paper's closed-form arrival time, acceleration and input extremes.

    Parameters
    ----------
    problem : Problem
    feedback_margin : float, optional
        eta, input units; defaults to the problem's ``input.feedback_margin``.

    Returns
    -------
    ClosedFormResult
        With ``status == "infeasible"`` when the axis cannot move at all.
    """
    envelope = Envelope.from_problem(problem, feedback_margin)
    distance = problem.move.distance_rad
    v_max = problem.limits.velocity_max_rad_s
    reason = envelope.cannot_move_reason(v_max)
    if reason is not None:
        nan = math.nan
        return ClosedFormResult(
            STATUS_INFEASIBLE, reason, distance, nan, nan, nan, nan, nan, nan, nan, nan, ""
        )
    direction = problem.move.direction
    forward = envelope.for_direction(direction)  # the mirrored problem moves forward
    p = problem.plant
    r = abs(distance)
    t_h, t_l, t_v = (
        float(t)
        for t in triangular_arrival_times(
            r, p.beta_max, p.alpha_max, forward.drive_room, forward.brake_room, v_max
        )
    )
    t_flat = max(t_h, t_l, t_v)
    t_curve = _curve_time(forward, r, t_flat) if forward.curve is not None else 0.0
    # The curve binds only when it asks for more time than the flat limits and the
    # velocity limit: _curve_time returns t_flat itself when the triangle of t_flat
    # already fits the curve.
    curve_binds = t_curve > t_flat
    t_min = t_curve if curve_binds else t_flat
    a = 4.0 * r / t_min**2
    # Eqs (17)-(20): the envelope along the profile is linear in t on each half,
    # so its extremes lie at t = 0, t_b -/+ 0 and t_f; ask the envelope there.
    first, second, peak = direction * a, -direction * a, direction * 2.0 * r / t_min
    instants_a = np.array([first, first, second, second])
    instants_v = np.array([0.0, peak, peak, 0.0])
    max_input = float(np.max(envelope.tau_high(instants_a, instants_v, direction)))
    min_input = float(np.min(envelope.tau_low(instants_a, instants_v, direction)))
    if direction > 0:
        names = {"drive": "u_max", "brake": "u_min"}
    else:
        names = {"drive": "u_min", "brake": "u_max"}
    binding = (
        "torque_speed" if curve_binds else
        "velocity" if t_min == t_v else names["drive"] if t_min == t_h else names["brake"]
    )
    return ClosedFormResult(
        status=STATUS_OPTIMAL,
        message=f"t_min set by {binding}",
        distance_rad=distance,
        t_hmin_s=t_h,
        t_lmin_s=t_l,
        t_vmin_s=t_v,
        t_min_s=t_min,
        acceleration_rad_s2=direction * a,
        peak_velocity_rad_s=direction * 2.0 * r / t_min,
        max_input=max_input,
        min_input=min_input,
        binding=binding,
    )


def _curve_time(forward: Envelope, r: float, t_start: float) -> float:
    """Shortest t_f >= t_start at which the triangle fits the torque-speed curve, s.

    Along each half the envelope is linear in v while U_h is concave and U_l
    convex, so the triangle fits when it fits at v = 0 (eqs 24, 25) and at its
    peak v_p = 2 r / t_f <= the curve's last speed:

        beta_max a + alpha_max v_p + D + c_max + L_max <= U_h(v_p),
        beta_max a - alpha_min v_p + D - c_min - L_min <= -U_l(v_p),     a = 4 r / t_f^2

    (the lines of :attr:`Envelope.edges`).

    Both margins grow with t_f (v_p and a fall, U_h(v_p) and -U_l(v_p) rise), so
    the shortest t_f is found by bisection (to 1e-15 relative).
    """
    curve, e = forward.curve, forward.edges

    def fits(t: float) -> bool:
        v_p, a = 2.0 * r / t, 4.0 * r / (t * t)
        if v_p > curve.end_speed_rad_s:
            return False
        limit = curve.value(v_p)
        drive = (min(forward.u_high, limit) - e.beta * a - e.alpha_accelerate * v_p
                 - e.resist_accelerate)
        brake = min(-forward.u_low, limit) - e.beta * a + e.alpha_brake * v_p + e.resist_brake
        return drive >= 0.0 and brake >= 0.0

    lo = max(t_start, 2.0 * r / curve.end_speed_rad_s)
    if fits(lo):
        return lo
    hi = 2.0 * lo
    while not fits(hi):
        lo, hi = hi, 2.0 * hi
        if hi > 1e300:
            return math.inf
    while hi - lo > 1e-15 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if fits(mid) else (mid, hi)
    return hi


@dataclass(frozen=True)
class RequiredInput:
    """Smallest input limits that let the triangular profile arrive at t_f.

    Attributes
    ----------
    u_max, u_min : float
        Input units; the upper limit must be >= u_max and the lower <= u_min.
    symmetric : float
        Smallest U with limits [-U, U]: max(u_max, -u_min).
    """

    u_max: float
    u_min: float
    symmetric: float


def required_input(
    distance_rad: float,
    plant: PlantBox,
    arrival_time_s: float,
    feedback_margin: float = 0.0,
    velocity_max_rad_s: float = math.inf,
) -> RequiredInput:
    """Invert eqs (22)-(23): the input limits a required arrival time needs.

    With the box's dry friction and constant load (the resistances of
    :func:`ballscrew_opt.envelope.forward_edge_terms`, mirrored for a reverse
    move); flat limits only (a torque-speed curve is not inverted here).

    Parameters
    ----------
    distance_rad : float
        Signed move r, rad.
    plant : PlantBox
    arrival_time_s : float
        Required t_f, s (> 0).
    feedback_margin : float, default 0
        eta added to both limits, input units.
    velocity_max_rad_s : float, default inf
        A limit the profile's peak 2 |r| / t_f must respect.

    Raises
    ------
    SpecError
        t_f <= 0 or r = 0.
    InfeasibleError
        The profile would exceed the velocity limit whatever the input.
    """
    if not (math.isfinite(arrival_time_s) and arrival_time_s > 0):
        raise SpecError(f"arrival time ({arrival_time_s!r} s) must be a finite number > 0")
    if not (math.isfinite(distance_rad) and distance_rad != 0):
        raise SpecError(f"distance_rad ({distance_rad!r}) must be finite and non-zero")
    r, t = abs(distance_rad), arrival_time_s
    if 2.0 * r / t > velocity_max_rad_s:
        raise InfeasibleError(
            f"arrival in {t:g} s needs a peak velocity of {2 * r / t:g} rad/s, above "
            f"limits.velocity_max_rad_s = {velocity_max_rad_s:g}"
        )
    edges = forward_edge_terms(plant if distance_rad > 0 else plant.mirrored())
    drive_room, brake_room = triangular_required_rooms(r, plant.beta_max, plant.alpha_max, t)
    drive = feedback_margin + edges.resist_accelerate + float(drive_room)
    brake = feedback_margin - edges.resist_brake + float(brake_room)
    if distance_rad > 0:
        u_max, u_min = drive, -brake
    else:
        u_max, u_min = brake, -drive
    return RequiredInput(u_max=u_max, u_min=u_min, symmetric=max(u_max, -u_min))
