"""Exact robust time-optimal move by the phase plane (no jerk limit).

Along a forward move (v >= 0) the envelope of :mod:`ballscrew_opt.envelope`
admits accelerations in [a_low(v), a_high(v)] with, on its edges,

    accelerate:  a = A - k v     (A = (u_high - D)/beta_max, k = alpha_max/beta_max)
    brake:       a = -(B + m v)  (B = (-u_low - D)/beta_max, m = alpha_min/beta_max)

The fastest rest-to-rest move maximises v(x) pointwise, so it rides the
accelerating curve from (0, 0) until it meets the braking curve through (r, 0),
with a cruise at v_max in between when the velocity limit binds. Both curves
are exponentials in time and closed-form in the phase plane:

    x_acc(v)   = v^2/A * g2(k v/A),          t_acc(v)   = v/A * g1(k v/A)
    r - x_brk(v) = v^2/B * g2(-m v/B),       t_brk(v)   = v/B * g1(-m v/B)
    g1(z) = -ln(1 - z)/z,   g2(z) = (-ln(1 - z) - z)/z^2

and the switch is the one root v* of x_acc(v) + (r - x_brk(v)) = r, which is
increasing in v. A reverse move is the mirrored forward move.

Two implementations of the same formulas: :func:`bang_bang_move` (scalar, with
the ``math`` module, the fast path for one problem) and
:func:`bang_bang_move_times` (numpy, vectorised over many plants or candidates,
for sizing). Tests hold them to each other.

Dry friction only moves the edges' intercepts (A = (u_high - D - c_max)/beta_max,
B = (-u_low - D + c_min)/beta_max). A torque-speed curve makes each edge
piecewise linear in v (:meth:`Envelope.edge_pieces`): on a piece the rate of
change of the speed is rho(v) = rho_0 + sigma (v - v_0), so the phase is still
a linear ODE in v, solved by the same exponentials from the piece's start,

    t(v) = w/rho_0 g1(-sigma w/rho_0),   x(v) = v_0 t + w^2/rho_0 g2(-sigma w/rho_0),
    w = v - v_0,

and the pieces join at the curve's breakpoints (:func:`piecewise_bang_bang_move`,
and :func:`piecewise_move_times` for many problems at once). The braking edge
may then weaken with speed (sigma < 0) and have a terminal speed of its own.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ballscrew_opt.envelope import EdgePiece, Envelope, LinearAcceleration
from ballscrew_opt.result import (
    STATUS_INFEASIBLE,
    STATUS_OPTIMAL,
    STATUS_SOLVER_FAILURE,
    PlanResult,
)
from ballscrew_opt.spec import Problem
from ballscrew_opt.trajectory import Trajectory

#: Below this |z| the series of g1, g2 replace the logarithms (their next terms
#: are below 1e-13 relative there), avoiding cancellation near z = 0.
_SERIES_Z = 1e-4
#: The root is polished to this relative width of its bracket (well below the
#: 1e-8 boundary-condition tolerance of the tests).
_ROOT_RTOL = 1e-14
#: Newton stops after a step shorter than this, relative. Newton converges
#: quadratically there, so the point it stops at is exact to ~1e-24 relative;
#: waiting for a 1e-14 step instead let rounding noise in the excess distance
#: (~1e-14 r) reject the steps and fall back to ten bisections.
_NEWTON_STEP_RTOL = 1e-12


# --- phase-plane pieces (scalar) --------------------------------------------------
def _g1(z: float) -> float:
    """-ln(1 - z)/z for z < 1, with g1(0) = 1."""
    if abs(z) < _SERIES_Z:
        return 1.0 + z / 2.0 + z * z / 3.0
    return -math.log1p(-z) / z


def _g2(z: float) -> float:
    """(-ln(1 - z) - z)/z^2 for z < 1, with g2(0) = 1/2."""
    if abs(z) < _SERIES_Z:
        return 0.5 + z / 3.0 + z * z / 4.0
    return (-math.log1p(-z) - z) / (z * z)


def _dist_acc(v: float, A: float, k: float) -> float:
    return v * v / A * _g2(k * v / A)


def _dist_brk(v: float, B: float, m: float) -> float:
    return v * v / B * _g2(-m * v / B)


def _time_acc(v: float, A: float, k: float) -> float:
    return v / A * _g1(k * v / A)


def _time_brk(v: float, B: float, m: float) -> float:
    return v / B * _g1(-m * v / B)


@dataclass(frozen=True)
class BangBangMove:
    """The exact forward move (r > 0) in numbers.

    Attributes
    ----------
    distance_rad : float
        r > 0, rad.
    peak_velocity_rad_s : float
        v* (or v_max when cruising), rad/s.
    accelerate_end_s, brake_start_s, t_f_s : float
        Phase boundaries, s (equal first two when there is no cruise).
    accelerate, brake : LinearAcceleration
        The envelope's edges ridden by the two phases.
    """

    distance_rad: float
    peak_velocity_rad_s: float
    accelerate_end_s: float
    brake_start_s: float
    t_f_s: float
    accelerate: LinearAcceleration
    brake: LinearAcceleration

    @property
    def cruises(self) -> bool:
        return self.brake_start_s > self.accelerate_end_s


def bang_bang_move(
    distance_rad: float,
    accelerate: LinearAcceleration,
    brake: LinearAcceleration,
    velocity_max_rad_s: float = math.inf,
) -> BangBangMove:
    """Solve the forward phase-plane problem for one set of edges.

    Parameters
    ----------
    distance_rad : float
        r > 0, rad.
    accelerate : LinearAcceleration
        a = A - k v with A > 0, k >= 0.
    brake : LinearAcceleration
        a = -B - m v, i.e. ``a0_rad_s2 = -B < 0`` and ``k_per_s = m >= 0``.
    velocity_max_rad_s : float, default inf
        v_max > 0, rad/s.

    Returns
    -------
    BangBangMove
    """
    r = distance_rad
    A, k = accelerate.a0_rad_s2, accelerate.k_per_s
    B, m = -brake.a0_rad_s2, brake.k_per_s

    def excess_v(v: float) -> float:
        return _dist_acc(v, A, k) + _dist_brk(v, B, m) - r

    # The limit binds (cruise) when the move at v_max still falls short of r.
    if velocity_max_rad_s < _terminal(A, k) and excess_v(velocity_max_rad_s) <= 0.0:
        v_peak = velocity_max_rad_s
        t1 = _time_acc(v_peak, A, k)
        t2 = t1 + -excess_v(v_peak) / v_peak
        return BangBangMove(r, v_peak, t1, t2, t2 + _time_brk(v_peak, B, m), accelerate, brake)

    # Solve in the accelerating duration t1, not in v: near the terminal speed
    # A/k the velocity saturates and t(v) = -ln(1 - k v/A)/k loses every digit,
    # while the distance covered grows steadily with t1.
    guess = math.sqrt(2.0 * r * B / (A * (A + B)))  # frictionless switch time
    t1 = _newton_root(_switch_excess, (r, A, k, B, m), 0.0, _t1_upper(r, A, k), guess)
    v_peak = _v_acc(t1, A, k)
    return BangBangMove(r, v_peak, t1, t1, t1 + _time_brk(v_peak, B, m), accelerate, brake)


def _terminal(A: float, k: float) -> float:
    """Terminal speed A/k of the accelerating edge (inf without friction), rad/s."""
    return A / k if k > 0 else math.inf


def _v_acc(t: float, A: float, k: float) -> float:
    """Speed after accelerating for t on a = A - k v from rest: A t h1(k t)."""
    y = k * t
    h1 = 1.0 - y / 2.0 + y * y / 6.0 if abs(y) < _SERIES_Z else -math.expm1(-y) / y
    return A * t * h1


def _h2_scalar(y: float) -> float:
    """(y - 1 + e^-y)/y^2 with h2(0) = 1/2."""
    if abs(y) < 1e-3:  # next term y^3/120
        return 0.5 - y / 6.0 + y * y / 24.0
    return (y + math.expm1(-y)) / (y * y)


#: h2(1) = 1/e; h2 is decreasing, so A t^2 h2(k t) >= A t^2 / e while k t <= 1.
_H2_AT_ONE = math.exp(-1.0)


def _t1_upper(r: float, A: float, k: float) -> float:
    """A duration after which accelerating alone covers r (brackets the switch)."""
    t = math.sqrt(r / (_H2_AT_ONE * A))
    if k * t <= 1.0:
        return t
    return r * k / A + 1.0 / k  # x(t) >= (A/k)(t - 1/k) at any t


def _switch_excess(t1: float, r: float, A: float, k: float, B: float, m: float):
    """Excess distance of switching to braking after accelerating for t1, and its slope.

    Excess = A t1^2 h2(k t1) + (distance to stop from v(t1)) - r; slope =
    v + (v / |a_brk(v)|) a_acc(t1). One function so that v and e^(-k t1) are
    computed once per Newton step.
    """
    y = k * t1
    e = math.exp(-y)
    if abs(y) < _SERIES_Z:
        h1 = 1.0 - y / 2.0 + y * y / 6.0
    else:
        h1 = (1.0 - e) / y if y > 1.0 else -math.expm1(-y) / y
    v = A * t1 * h1
    excess = A * t1 * t1 * _h2_scalar(y) + _dist_brk(v, B, m) - r
    return excess, v + v / (B + m * v) * A * e


def _newton_root(func, args, lo: float, hi: float, guess: float) -> float:
    """Root of an increasing function in [lo, hi]: Newton, falling back to bisection.

    ``func(x, *args)`` returns the value and the slope. Pure Python on floats:
    this is the hot path of a single solve (no scipy call overhead).
    """
    v = min(max(guess, lo), hi)
    for _ in range(200):
        f, d = func(v, *args)
        if f > 0.0:
            hi = v
        else:
            lo = v
        if d > 0.0:
            step = v - f / d
            # Converged: tested before the bracket, because a step below half an
            # ulp lands on v itself, which is an end of the bracket.
            if abs(step - v) <= _NEWTON_STEP_RTOL * v:
                return step
        if not (d > 0.0 and lo < step < hi):
            step = 0.5 * (lo + hi)
        if hi - lo <= _ROOT_RTOL * hi:
            return step
        v = step
    return v


# --- the same, vectorised ------------------------------------------------------
def _g1_array(z: np.ndarray) -> np.ndarray:
    small = np.abs(z) < _SERIES_Z
    safe = np.where(small, 0.5, z)
    return np.where(small, 1.0 + z / 2.0 + z * z / 3.0, -np.log1p(-safe) / safe)


def _g2_array(z: np.ndarray) -> np.ndarray:
    small = np.abs(z) < _SERIES_Z
    safe = np.where(small, 0.5, z)
    return np.where(small, 0.5 + z / 3.0 + z * z / 4.0, (-np.log1p(-safe) - safe) / safe**2)


def bang_bang_move_times(
    distance_rad,
    accel_a0_rad_s2,
    accel_k_per_s,
    brake_a0_rad_s2,
    brake_k_per_s,
    velocity_max_rad_s=math.inf,
    iterations: int = 60,
) -> tuple[np.ndarray, np.ndarray]:
    """Exact move times for many problems at once (numpy broadcasting).

    Same problem and the same safeguarded Newton iteration as
    :func:`bang_bang_move`, on whole arrays: at most ``iterations`` steps, each
    a Newton step or, where that would leave the bracket, a halving of it (60
    halvings reach the double-precision limit; Newton needs 4 to 6 steps).

    Parameters
    ----------
    distance_rad : array_like, r > 0, rad
    accel_a0_rad_s2, accel_k_per_s : array_like
        A > 0 and k >= 0 of the accelerating edge.
    brake_a0_rad_s2, brake_k_per_s : array_like
        -B < 0 and m >= 0 of the braking edge.
    velocity_max_rad_s : array_like, default inf

    Returns
    -------
    t_f_s, peak_velocity_rad_s : ndarray
        Broadcast shape of the inputs.
    """
    r, A, k, negB, m, vmax = np.broadcast_arrays(
        *(
            np.asarray(x, dtype=float)
            for x in (
                distance_rad,
                accel_a0_rad_s2,
                accel_k_per_s,
                brake_a0_rad_s2,
                brake_k_per_s,
                velocity_max_rad_s,
            )
        )
    )
    B = -negB

    def excess_v(v):
        return v * v / A * _g2_array(k * v / A) + v * v / B * _g2_array(-m * v / B) - r

    def v_acc(t):
        return A * t * _h1(k * t)

    def excess_and_slope(t, r, A, k, B, m):  # as bang_bang_move: root in the duration t1
        y = k * t
        v = A * t * _h1(y)
        excess = A * t * t * _h2(y) + v * v / B * _g2_array(-m * v / B) - r
        return excess, v + v / (B + m * v) * A * np.exp(-y)

    safe_k = np.where(k > 0, k, 1.0)
    t_short = np.sqrt(r / (_H2_AT_ONE * A))
    hi = np.where(k * t_short <= 1.0, t_short, r * k / A + 1.0 / safe_k).ravel()
    lo = np.zeros_like(hi)
    # Safeguarded Newton on whole arrays, as the scalar _newton_root: a Newton
    # step, or a halving of the bracket where the step would leave it, so the
    # bracket shrinks at every step. Problems that have converged drop out.
    t1 = np.minimum(np.sqrt(2.0 * r * B / (A * (A + B))).ravel(), hi)  # frictionless switch
    data = [np.ravel(x) for x in (r, A, k, B, m)]
    index = np.arange(t1.size)
    for _ in range(iterations):
        t, lo_a, hi_a = t1[index], lo[index], hi[index]
        f, slope = excess_and_slope(t, *(x[index] for x in data))
        positive = f > 0.0
        hi_a = np.where(positive, t, hi_a)
        lo_a = np.where(positive, lo_a, t)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = t - f / slope
        converged = np.abs(step - t) <= _NEWTON_STEP_RTOL * t  # before the bracket test
        inside = converged | ((lo_a < step) & (step < hi_a))
        step = np.where(inside, step, 0.5 * (lo_a + hi_a))
        t1[index], lo[index], hi[index] = step, lo_a, hi_a
        done = converged | (hi_a - lo_a <= _ROOT_RTOL * hi_a)
        index = index[~done]
        if index.size == 0:
            break
    t1_free = t1.reshape(r.shape)
    v_free = v_acc(t1_free)
    cruise = vmax < v_free
    v_peak = np.where(cruise, vmax, v_free)
    v_cruise = np.where(cruise, vmax, 0.0)  # only cruising moves evaluate t(v) at v_max
    t1_cruise = v_cruise / A * _g1_array(k * v_cruise / A)
    t1 = np.where(cruise, t1_cruise, t1_free)
    t_brk = v_peak / B * _g1_array(-m * v_peak / B)
    d_cruise = np.where(cruise, -excess_v(v_cruise), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_cruise = np.where(cruise, d_cruise / np.where(cruise, v_peak, 1.0), 0.0)
    return t1 + t_brk + t_cruise, v_peak


# --- the trajectory ----------------------------------------------------------------
def _h1(y: np.ndarray) -> np.ndarray:
    """(1 - e^-y)/y, with h1(0) = 1 (y may be negative)."""
    small = np.abs(y) < _SERIES_Z
    safe = np.where(small, 1.0, y)
    return np.where(small, 1.0 - y / 2.0 + y * y / 6.0, -np.expm1(-safe) / safe)


def _h2(y: np.ndarray) -> np.ndarray:
    """(y - 1 + e^-y)/y^2, with h2(0) = 1/2 (y may be negative)."""
    small = np.abs(y) < 1e-3  # cancellation is worse here; next term y^3/120
    safe = np.where(small, 1.0, y)
    return np.where(small, 0.5 - y / 6.0 + y * y / 24.0, (safe + np.expm1(-safe)) / safe**2)


class BangBangTrajectory(Trajectory):
    """The exact move as a reference: exponential accelerate, cruise, exponential brake.

    Parameters
    ----------
    move : BangBangMove
        The forward solution.
    direction : float
        +1 or -1; a reverse move mirrors the forward one.
    """

    def __init__(self, move: BangBangMove, direction: float = 1.0) -> None:
        self.move = move
        self.direction = 1.0 if direction > 0 else -1.0
        self.distance_rad = self.direction * move.distance_rad
        self.duration_s = move.t_f_s
        A, k = move.accelerate.a0_rad_s2, move.accelerate.k_per_s
        t1 = move.accelerate_end_s
        self._d1 = A * t1**2 * _h2_scalar(k * t1)  # distance covered by the end of speeding up

    @property
    def switch_time_s(self) -> float:
        """When braking starts, s."""
        return self.move.brake_start_s

    @property
    def peak_velocity_rad_s(self) -> float:
        return self.move.peak_velocity_rad_s

    def _sample_inside(self, t):
        mv = self.move
        A, k = mv.accelerate.a0_rad_s2, mv.accelerate.k_per_s
        B, m = -mv.brake.a0_rad_s2, mv.brake.k_per_s
        t1, t2, tf = mv.accelerate_end_s, mv.brake_start_s, mv.t_f_s
        vp, r = mv.peak_velocity_rad_s, mv.distance_rad
        # accelerating: v = A t h1(k t), x = A t^2 h2(k t), a = A e^{-k t}
        x_acc = A * t**2 * _h2(k * t)
        v_acc = A * t * _h1(k * t)
        a_acc = A * np.exp(-k * t)
        # cruising at the velocity limit
        x_cru = self._d1 + vp * (t - t1)
        # braking, in time-to-go s: v = B s h1(-m s), r - x = B s^2 h2(-m s), a = -B e^{m s}
        s = tf - t
        x_brk = r - B * s**2 * _h2(-m * s)
        v_brk = B * s * _h1(-m * s)
        a_brk = -B * np.exp(m * s)
        phase = np.where(t < t1, 0, np.where(t < t2, 1, 2))
        x = np.choose(phase, [x_acc, x_cru, x_brk])
        v = np.choose(phase, [v_acc, np.full_like(t, vp), v_brk])
        a = np.choose(phase, [a_acc, np.zeros_like(t), a_brk])
        d = self.direction
        return d * x, d * v, d * a

    def _jerk_inside(self, t):
        # a = A e^{-k t} accelerating, -B e^{m (tf - t)} braking: j = -k a, -m a (0 cruising).
        mv = self.move
        a = self._sample_inside(t)[2]
        k, m = mv.accelerate.k_per_s, mv.brake.k_per_s
        return np.where(t < mv.accelerate_end_s, -k * a, np.where(t < mv.brake_start_s, 0.0,
                                                                  -m * a))


# --- the planner ---------------------------------------------------------------------
def exact_plan(
    envelope: Envelope,
    distance_rad: float,
    velocity_max_rad_s: float = math.inf,
    method: str = "exact",
) -> PlanResult:
    """Exact time-optimal move that stays inside ``envelope``.

    Parameters
    ----------
    envelope : Envelope
        The problem's envelope (not mirrored); a reverse move is mirrored here.
    distance_rad : float
        Signed r, rad (non-zero).
    velocity_max_rad_s : float, default inf
    method : str
        Name recorded in the result.

    Returns
    -------
    PlanResult
        ``details`` has ``switch_time_s``, ``accelerate_end_s``,
        ``peak_velocity_rad_s`` (signed) and ``cruise``.
    """
    start = time.perf_counter()
    reason = envelope.cannot_move_reason(velocity_max_rad_s)
    if reason is not None:
        return PlanResult(method, STATUS_INFEASIBLE, reason, distance_rad)
    direction = 1.0 if distance_rad > 0 else -1.0
    forward = envelope.for_direction(direction)
    if forward.curve is not None:
        return _exact_plan_curve(forward, distance_rad, velocity_max_rad_s, method, start)
    accelerate, brake = forward.bang_bang_phases()
    move = bang_bang_move(abs(distance_rad), accelerate, brake, velocity_max_rad_s)
    if not (0.0 <= move.accelerate_end_s <= move.brake_start_s <= move.t_f_s < math.inf) or not (
        move.t_f_s > 0.0
    ):
        # Cannot happen within spec.MAGNITUDE_RANGE; a guard, never a wrong number.
        return PlanResult(
            method,
            STATUS_SOLVER_FAILURE,
            f"the phase-plane solution is not a move (phases end at {move.accelerate_end_s:.3g}, "
            f"{move.brake_start_s:.3g}, {move.t_f_s:.3g} s)",
            distance_rad,
            solve_time_s=time.perf_counter() - start,
        )
    trajectory = BangBangTrajectory(move, direction)
    return PlanResult(
        method=method,
        status=STATUS_OPTIMAL,
        message="cruises at the velocity limit" if move.cruises else "accelerate then brake",
        distance_rad=distance_rad,
        t_f_s=move.t_f_s,
        trajectory=trajectory,
        solve_time_s=time.perf_counter() - start,
        details={
            "switch_time_s": move.brake_start_s,
            "accelerate_end_s": move.accelerate_end_s,
            "peak_velocity_rad_s": direction * move.peak_velocity_rad_s,
            "cruise": move.cruises,
        },
    )


# --- under a torque-speed curve: piecewise edges -----------------------------------------
class PhaseTable:
    """An edge's pieces with the time and distance at the start of each, from v = 0.

    For the accelerating edge: time and distance from rest; for the braking edge:
    time to go and distance to go to rest. Attributes are tuples, one entry per
    piece: ``v0``, ``v1`` (rad/s), ``rate0`` (rad/s^2), ``slope`` (1/s), ``t0``
    (s), ``x0`` (rad).
    """

    __slots__ = ("v0", "v1", "rate0", "slope", "t0", "x0")

    def __init__(self, pieces: tuple[EdgePiece, ...]) -> None:
        v0, v1, rate0, slope = (tuple(column) for column in zip(*pieces, strict=True))
        t0, x0 = [], []
        t = x = 0.0
        for a, b, rate, sl in pieces:
            t0.append(t)
            x0.append(x)
            dt, dx = _piece_time_distance(b - a, a, rate, sl)
            t, x = t + dt, x + dx
        self.v0, self.v1, self.rate0, self.slope = v0, v1, rate0, slope
        self.t0, self.x0 = tuple(t0), tuple(x0)

    @classmethod
    def from_pieces(cls, pieces: tuple[EdgePiece, ...]) -> PhaseTable:
        return cls(pieces)

    @property
    def end_speed(self) -> float:
        return self.v1[-1]

    def index(self, v: float) -> int:
        """The piece holding speed v (the last one whose start is <= v)."""
        v0 = self.v0
        j = len(v0) - 1
        while j and v0[j] > v:
            j -= 1
        return j

    def time_distance(self, v: float) -> tuple[float, float]:
        """Time and distance from v = 0 to v along the edge (inf at its terminal speed)."""
        j = self.index(v)
        dt, dx = _piece_time_distance(v - self.v0[j], self.v0[j], self.rate0[j], self.slope[j])
        return self.t0[j] + dt, self.x0[j] + dx


def _piece_time_distance(w: float, v0: float, rate0: float, slope: float) -> tuple[float, float]:
    """Time and distance to change the speed by w >= 0 from v0 along rate0 + slope (v - v0)."""
    if w <= 0.0:
        return 0.0, 0.0
    z = -slope * w / rate0
    if z >= 1.0:  # the edge's terminal speed: approached, never reached
        return math.inf, math.inf
    if abs(z) < _SERIES_Z:  # _g1 and _g2, sharing one logarithm
        g1, g2 = 1.0 + z / 2.0 + z * z / 3.0, 0.5 + z / 3.0 + z * z / 4.0
    else:
        log = -math.log1p(-z)
        g1, g2 = log / z, (log - z) / (z * z)
    q = w / rate0
    t = q * g1
    return t, v0 * t + w * q * g2


@dataclass(frozen=True)
class PiecewiseBangBangMove:
    """Forward solution under a torque-speed curve (times in s, speeds in rad/s).

    Attributes
    ----------
    distance_rad, peak_velocity_rad_s, accelerate_end_s, brake_start_s, t_f_s : float
    accelerate, brake : PhaseTable
        The edges ridden: from rest, and (in time to go) to rest.
    """

    distance_rad: float
    peak_velocity_rad_s: float
    accelerate_end_s: float
    brake_start_s: float
    t_f_s: float
    accelerate: PhaseTable
    brake: PhaseTable

    @property
    def cruises(self) -> bool:
        return self.brake_start_s > self.accelerate_end_s


def piecewise_bang_bang_move(
    distance_rad: float, accelerate: PhaseTable, brake: PhaseTable,
    velocity_max_rad_s: float = math.inf,
) -> PiecewiseBangBangMove:
    """Solve the forward phase-plane problem for piecewise-linear edges.

    The excess distance x_acc(v) + x_brk(v) - r increases with v; it is checked
    at every breakpoint of either edge to find the pair of pieces holding the
    switch, and inside them the switch is found in the accelerating time on its
    piece (as :func:`bang_bang_move`, which stays well conditioned near a
    terminal speed).

    Parameters
    ----------
    distance_rad : float, r > 0, rad
    accelerate, brake : PhaseTable
    velocity_max_rad_s : float, default inf

    Returns
    -------
    PiecewiseBangBangMove
    """
    r = distance_rad
    v_cap = min(velocity_max_rad_s, accelerate.end_speed, brake.end_speed)

    def excess(v: float) -> float:
        return accelerate.time_distance(v)[1] + brake.time_distance(v)[1] - r

    if v_cap < math.inf:
        e_cap = excess(v_cap)
        if e_cap <= 0.0:  # cruise at the cap
            t1 = accelerate.time_distance(v_cap)[0]
            t2 = t1 + -e_cap / v_cap
            return PiecewiseBangBangMove(r, v_cap, t1, t2, t2 + brake.time_distance(v_cap)[0],
                                         accelerate, brake)
    # The bracket between breakpoints: excess(lo) <= 0 < excess(hi).
    lo, hi = 0.0, v_cap
    for v in sorted(set(accelerate.v0[1:] + brake.v0[1:])):
        if v >= v_cap:
            break
        if excess(v) > 0.0:
            hi = v
            break
        lo = v
    i, j = accelerate.index(lo), brake.index(lo)
    v0, rate0, k = accelerate.v0[i], accelerate.rate0[i], -accelerate.slope[i]
    tau_lo = _piece_time_distance(lo - v0, v0, rate0, -k)[0]
    tau_hi = _piece_time_distance(hi - v0, v0, rate0, -k)[0] if hi < math.inf else math.inf
    if not tau_hi < math.inf:
        tau_hi = _t1_upper(r - accelerate.x0[i], rate0, k) + tau_lo
    args = (r - accelerate.x0[i], v0, rate0, k, brake.v0[j], brake.rate0[j], brake.slope[j],
            brake.t0[j], brake.x0[j])
    tau = _newton_root(_piece_switch_excess, args, tau_lo, tau_hi, 0.5 * (tau_lo + tau_hi))
    v_peak = v0 + _v_acc(tau, rate0, k)
    t1 = accelerate.t0[i] + tau
    return PiecewiseBangBangMove(r, v_peak, t1, t1, t1 + brake.time_distance(v_peak)[0],
                                 accelerate, brake)


def _piece_switch_excess(tau, r_left, v0, rate0, k, bv0, brate0, bslope, bt0, bx0):
    """Excess distance of switching after tau on an accelerating piece, and its slope."""
    y = k * tau
    e = math.exp(-y)
    if abs(y) < _SERIES_Z:
        h1 = 1.0 - y / 2.0 + y * y / 6.0
    else:
        h1 = (1.0 - e) / y if y > 1.0 else -math.expm1(-y) / y
    v = v0 + rate0 * tau * h1
    x = v0 * tau + rate0 * tau * tau * _h2_scalar(y)
    wb = v - bv0
    _, xb = _piece_time_distance(wb, bv0, brate0, bslope)
    brake_rate = brate0 + bslope * wb
    if not brake_rate > 0.0:
        return math.inf, math.inf
    return x + bx0 + xb - r_left, v + v / brake_rate * rate0 * e


class PiecewiseBangBangTrajectory(Trajectory):
    """The exact move under a torque-speed curve: exponential pieces, cruise, pieces.

    Parameters
    ----------
    move : PiecewiseBangBangMove
    direction : float
        +1 or -1; a reverse move mirrors the forward one.
    """

    def __init__(self, move: PiecewiseBangBangMove, direction: float = 1.0) -> None:
        self.move = move
        self.direction = 1.0 if direction > 0 else -1.0
        self.distance_rad = self.direction * move.distance_rad
        self.duration_s = move.t_f_s
        self._d1 = move.accelerate.time_distance(move.peak_velocity_rad_s)[1]

    @property
    def switch_time_s(self) -> float:
        """When braking starts, s."""
        return self.move.brake_start_s

    @property
    def peak_velocity_rad_s(self) -> float:
        return self.move.peak_velocity_rad_s

    @staticmethod
    def _edge(table: PhaseTable, tau: np.ndarray):
        """(distance, speed, rate, slope) after time tau from v = 0 along an edge."""
        t0 = np.asarray(table.t0)
        j = np.clip(np.searchsorted(t0, tau, side="right") - 1, 0, len(t0) - 1)
        v0, rate0 = np.asarray(table.v0)[j], np.asarray(table.rate0)[j]
        slope, x0 = np.asarray(table.slope)[j], np.asarray(table.x0)[j]
        s = tau - t0[j]
        y = -slope * s
        v = v0 + rate0 * s * _h1(y)
        x = x0 + v0 * s + rate0 * s**2 * _h2(y)
        rate = rate0 * np.exp(-y)
        return x, v, rate, slope

    def _sample_inside(self, t):
        mv = self.move
        t1, t2, tf, vp, r = (mv.accelerate_end_s, mv.brake_start_s, mv.t_f_s,
                             mv.peak_velocity_rad_s, mv.distance_rad)
        x_acc, v_acc, a_acc, _ = self._edge(mv.accelerate, np.minimum(t, t1))
        x_cru = self._d1 + vp * (t - t1)
        xb, vb, rb, _ = self._edge(mv.brake, np.maximum(tf - t, 0.0))
        phase = np.where(t < t1, 0, np.where(t < t2, 1, 2))
        x = np.choose(phase, [x_acc, x_cru, r - xb])
        v = np.choose(phase, [v_acc, np.full_like(t, vp), vb])
        a = np.choose(phase, [a_acc, np.zeros_like(t), -rb])
        d = self.direction
        return d * x, d * v, d * a

    def _jerk_inside(self, t):
        # accelerating: a = rate, da/dt = slope a; braking: a = -rate, da/dt = -slope a.
        mv = self.move
        t1, t2, tf = mv.accelerate_end_s, mv.brake_start_s, mv.t_f_s
        _, _, ra, sa = self._edge(mv.accelerate, np.minimum(t, t1))
        _, _, rb, sb = self._edge(mv.brake, np.maximum(tf - t, 0.0))
        j = np.where(t < t1, sa * ra, np.where(t < t2, 0.0, sb * rb))
        return self.direction * j


def _exact_plan_curve(forward: Envelope, distance_rad: float, velocity_max_rad_s: float,
                      method: str, start: float) -> PlanResult:
    """:func:`exact_plan` for an envelope with a torque-speed curve (forward envelope)."""
    direction = 1.0 if distance_rad > 0 else -1.0
    acc_pieces, brk_pieces = forward.edge_pieces()
    move = piecewise_bang_bang_move(abs(distance_rad), PhaseTable(acc_pieces),
                                    PhaseTable(brk_pieces), velocity_max_rad_s)
    if not (0.0 <= move.accelerate_end_s <= move.brake_start_s <= move.t_f_s < math.inf) or not (
        move.t_f_s > 0.0
    ):
        return PlanResult(
            method, STATUS_SOLVER_FAILURE,
            f"the phase-plane solution is not a move (phases end at {move.accelerate_end_s:.3g}, "
            f"{move.brake_start_s:.3g}, {move.t_f_s:.3g} s)",
            distance_rad, solve_time_s=time.perf_counter() - start,
        )
    peak = move.peak_velocity_rad_s
    cap = ("the velocity limit" if peak >= velocity_max_rad_s
           else "the torque-speed curve's last speed" if peak == forward.curve.end_speed_rad_s
           else "the speed where the curve leaves no braking (or driving) room")
    return PlanResult(
        method=method,
        status=STATUS_OPTIMAL,
        message=f"cruises at {cap}" if move.cruises else "accelerate then brake",
        distance_rad=distance_rad,
        t_f_s=move.t_f_s,
        trajectory=PiecewiseBangBangTrajectory(move, direction),
        solve_time_s=time.perf_counter() - start,
        details={
            "switch_time_s": move.brake_start_s,
            "accelerate_end_s": move.accelerate_end_s,
            "peak_velocity_rad_s": direction * move.peak_velocity_rad_s,
            "cruise": move.cruises,
            "curve_pieces": [len(acc_pieces), len(brk_pieces)],
        },
    )


def solve_exact(problem: Problem, feedback_margin: float | None = None) -> PlanResult:
    """Exact robust time-optimal move of a problem (margin eta applied).

    Parameters
    ----------
    problem : Problem
    feedback_margin : float, optional
        eta, input units; defaults to the problem's.
    """
    envelope = Envelope.from_problem(problem, feedback_margin)
    return exact_plan(envelope, problem.move.distance_rad, problem.limits.velocity_max_rad_s)


# --- under a torque-speed curve, vectorised (sizing) ------------------------------------
def _pieces_time_distance(w, v0, rate0, slope):
    """:func:`_piece_time_distance` on arrays: time and distance to change the speed by w.

    0 where w <= 0; inf where the piece's rate reaches 0 before (or at) v0 + w or its
    start rate is <= 0 (a piece past the edge's terminal speed).
    """
    positive = w > 0.0
    ok = positive & (rate0 > 0.0)
    safe_rate = np.where(ok, rate0, 1.0)
    safe_w = np.where(ok, w, 0.0)
    z = -slope * safe_w / safe_rate
    reach = ok & (z < 1.0)
    zs = np.where(reach, z, 0.0)
    q = safe_w / safe_rate
    t = q * _g1_array(zs)
    x = v0 * t + safe_w * q * _g2_array(zs)
    t = np.where(reach, t, np.where(positive, np.inf, 0.0))
    x = np.where(reach, x, np.where(positive, np.inf, 0.0))
    return t, x


class _EdgeTable:
    """Pieces of one edge for n problems, shape (n, Q), with time and distance at their starts."""

    def __init__(self, pieces: dict) -> None:
        v0 = np.asarray(pieces["v_start"], dtype=float)
        v1 = np.asarray(pieces["v_end"], dtype=float)
        rate0 = np.asarray(pieces["rate_start"], dtype=float)
        slope = np.asarray(pieces["slope"], dtype=float)
        valid = rate0 > 0.0  # a prefix: the rate is concave in v, positive at v = 0
        dt, dx = _pieces_time_distance(np.where(valid, v1 - v0, 0.0), v0, rate0, slope)
        dt, dx = np.where(valid, dt, np.inf), np.where(valid, dx, np.inf)
        zero = np.zeros((v0.shape[0], 1))
        self.t0 = np.concatenate([zero, np.cumsum(dt, axis=1)[:, :-1]], axis=1)
        self.x0 = np.concatenate([zero, np.cumsum(dx, axis=1)[:, :-1]], axis=1)
        self.v0, self.v1, self.rate0, self.slope, self.valid = v0, v1, rate0, slope, valid
        last = np.maximum(valid.sum(axis=1) - 1, 0)
        rows = np.arange(v0.shape[0])
        self.end_speed = np.where(valid.any(axis=1), v1[rows, last], 0.0)

    def index(self, v):
        """The piece holding speed v, shape of v = (n,) or (n, M): last valid start <= v."""
        v = np.asarray(v, dtype=float)
        extra = v.ndim - 1
        v0 = self.v0.reshape(self.v0.shape[:1] + (1,) * extra + self.v0.shape[1:])
        valid = self.valid.reshape(v0.shape)
        return np.maximum(np.sum((v0 <= v[..., None]) & valid, axis=-1) - 1, 0)

    def take(self, name: str, j):
        table = getattr(self, name)
        if j.ndim == 1:
            return table[np.arange(table.shape[0]), j]
        return np.take_along_axis(table, j, axis=1)

    def time_distance(self, v):
        """Time and distance from v = 0 to v along the edge (inf at its terminal speed)."""
        j = self.index(v)
        v0 = self.take("v0", j)
        dt, dx = _pieces_time_distance(v - v0, v0, self.take("rate0", j), self.take("slope", j))
        return self.take("t0", j) + dt, self.take("x0", j) + dx

    def rate_integral(self, v):
        """Integral of the rate over speed from 0 to v, rad^2/s^3 (= the integral of a^2 dt)."""
        v = np.asarray(v, dtype=float)[:, None]
        w = np.clip(np.minimum(v, self.v1) - self.v0, 0.0, None) * self.valid
        return np.sum(self.rate0 * w + 0.5 * self.slope * w * w, axis=1)

    def rate_max(self, v):
        """The largest rate on the edge over speeds [0, v], rad/s^2."""
        v = np.asarray(v, dtype=float)[:, None]
        on = self.valid & (self.v0 <= v)
        w = np.clip(np.minimum(v, self.v1) - self.v0, 0.0, None)
        end = self.rate0 + self.slope * w
        return np.max(np.where(on, np.maximum(self.rate0, end), -np.inf), axis=1)


@dataclass(frozen=True)
class PiecewiseMoveTimes:
    """Exact forward moves of n problems under piecewise edges (arrays of shape (n,)).

    Attributes
    ----------
    t_f_s, peak_velocity_rad_s, accelerate_s, cruise_s, brake_s : ndarray
        inf (times) where the problem cannot move.
    accelerate_rad, brake_rad : ndarray
        Distance covered accelerating and braking, rad (from the solver's own
        switch, not re-derived from the peak speed, which may sit a rounding
        error past a terminal speed).
    accelerate, brake : _EdgeTable
        The edges (for :meth:`_EdgeTable.rate_integral` and friends).
    """

    t_f_s: np.ndarray
    peak_velocity_rad_s: np.ndarray
    accelerate_s: np.ndarray
    cruise_s: np.ndarray
    brake_s: np.ndarray
    accelerate_rad: np.ndarray
    brake_rad: np.ndarray
    accelerate: _EdgeTable
    brake: _EdgeTable


def piecewise_move_times(distance_rad, accelerate: dict, brake: dict,
                         velocity_max_rad_s=math.inf, iterations: int = 100
                         ) -> PiecewiseMoveTimes:
    """Exact move times under piecewise-linear edges for many problems at once.

    The array form of :func:`piecewise_bang_bang_move` (tests hold one to the
    other), with the pieces of :func:`ballscrew_opt.envelope.edge_piece_arrays`.
    The excess distance is evaluated at every breakpoint of both edges to find
    the pair of pieces holding the switch; inside them a safeguarded Newton
    iteration in the accelerating time on the piece (as the scalar solver) finds
    it, on whole arrays, converged problems dropping out. No Python loop runs per
    problem.

    Parameters
    ----------
    distance_rad : array_like, shape (n,), r > 0, rad
    accelerate, brake : dict of ndarray, shape (n, Q)
        ``v_start, v_end, rate_start, slope`` (:func:`edge_piece_arrays`).
    velocity_max_rad_s : array_like, shape (n,), default inf

    Returns
    -------
    PiecewiseMoveTimes
    """
    acc, brk = _EdgeTable(accelerate), _EdgeTable(brake)
    n = acc.v0.shape[0]
    r = np.broadcast_to(np.asarray(distance_rad, dtype=float), (n,)).copy()
    vmax = np.broadcast_to(np.asarray(velocity_max_rad_s, dtype=float), (n,))
    movable = acc.valid[:, 0] & brk.valid[:, 0]
    v_cap = np.minimum(vmax, np.minimum(acc.end_speed, brk.end_speed))
    v_cap = np.where(movable, v_cap, 0.0)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        finite_cap = np.isfinite(v_cap)
        v_eval = np.where(finite_cap, v_cap, 0.0)
        ta_cap, xa_cap = acc.time_distance(v_eval)
        tb_cap, xb_cap = brk.time_distance(v_eval)
        e_cap = np.where(finite_cap, xa_cap + xb_cap - r, np.inf)
        cruise = movable & finite_cap & (e_cap <= 0.0)

        # The bracket between breakpoints: excess(lo) <= 0 < excess(hi).
        points = np.concatenate([acc.v0[:, 1:], brk.v0[:, 1:]], axis=1)
        inside = points < v_cap[:, None]
        p_eval = np.where(inside, points, 0.0)
        excess = acc.time_distance(p_eval)[1] + brk.time_distance(p_eval)[1] - r[:, None]
        lo = np.max(np.where(inside & (excess <= 0.0), points, 0.0), axis=1)
        hi = np.min(np.where(inside & (excess > 0.0), points, np.inf), axis=1)
        hi = np.minimum(hi, v_cap)

        i, j = acc.index(lo), brk.index(lo)
        v0, rate0 = acc.take("v0", i), acc.take("rate0", i)
        k = -acc.take("slope", i)
        x0i, t0i = acc.take("x0", i), acc.take("t0", i)
        bv0, brate0, bslope = brk.take("v0", j), brk.take("rate0", j), brk.take("slope", j)
        bx0 = brk.take("x0", j)
        tau_lo = _pieces_time_distance(lo - v0, v0, rate0, -k)[0]
        hi_finite = np.isfinite(hi)
        tau_hi = np.where(hi_finite, _pieces_time_distance(np.where(hi_finite, hi, v0) - v0, v0,
                                                            rate0, -k)[0], np.inf)
        r_left = r - x0i
        safe_rate = np.where(movable, rate0, 1.0)
        t_short = np.sqrt(np.abs(r_left) / (_H2_AT_ONE * safe_rate))
        safe_k = np.where(k > 0, k, 1.0)
        upper = np.where(k * t_short <= 1.0, t_short, r_left * k / safe_rate + 1.0 / safe_k)
        tau_hi = np.where(np.isfinite(tau_hi), tau_hi, upper + tau_lo)
        solve = movable & ~cruise
        # Start at the frictionless switch of the two pieces (exact without friction,
        # and right even where r is so small that the excess underflows), else mid-bracket.
        safe_b = np.where(brate0 > 0, brate0, 1.0)
        guess = tau_lo + np.sqrt(np.abs(r_left)) * np.sqrt(2.0 * safe_b
                                                           / (safe_rate * (safe_rate + safe_b)))
        tau = np.where((guess > tau_lo) & (guess < tau_hi), guess, 0.5 * (tau_lo + tau_hi))
        lo_t, hi_t = tau_lo.copy(), tau_hi.copy()
        data = (r_left, v0, rate0, k, bv0, brate0, bslope, bx0)
        index = np.flatnonzero(solve)
        for _ in range(iterations):
            if index.size == 0:
                break
            t = tau[index]
            rl, a0v, a0r, kk, b0v, b0r, b0s, b0x = (x[index] for x in data)
            y = kk * t
            ey = np.exp(-y)
            v = a0v + a0r * t * _h1(y)
            x = a0v * t + a0r * t * t * _h2(y)
            _, xb = _pieces_time_distance(v - b0v, b0v, b0r, b0s)
            brake_rate = b0r + b0s * (v - b0v)
            f = x + b0x + xb - rl
            slope = v + v / brake_rate * a0r * ey
            bad = ~(brake_rate > 0.0) | ~np.isfinite(f)
            f = np.where(bad, np.inf, f)
            positive = f > 0.0
            lo_a = np.where(positive, lo_t[index], t)
            hi_a = np.where(positive, t, hi_t[index])
            step = t - f / slope
            good = ~bad & (slope > 0.0)
            converged = good & (np.abs(step - t) <= _NEWTON_STEP_RTOL * t)
            ok = converged | (good & (lo_a < step) & (step < hi_a))
            step = np.where(ok, step, 0.5 * (lo_a + hi_a))
            tau[index], lo_t[index], hi_t[index] = step, lo_a, hi_a
            done = converged | (hi_a - lo_a <= _ROOT_RTOL * hi_a)
            index = index[~done]
        v_switch = v0 + rate0 * tau * _h1(k * tau)
        x_switch = x0i + v0 * tau + rate0 * tau * tau * _h2(k * tau)
        v_peak = np.where(cruise, v_cap, np.where(solve, v_switch, 0.0))
        tb_peak = brk.time_distance(v_peak)[0]
        t_acc = np.where(cruise, ta_cap, t0i + tau)
        t_cru = np.where(cruise, -e_cap / np.where(cruise & (v_cap > 0), v_cap, 1.0), 0.0)
        t_brk = np.where(cruise, tb_cap, tb_peak)
        t_f = np.where(movable, t_acc + t_cru + t_brk, np.inf)
        x_acc = np.where(cruise, xa_cap, np.where(solve, x_switch, 0.0))
        x_brk = np.where(cruise, xb_cap, np.where(solve, r - x_switch, 0.0))
    return PiecewiseMoveTimes(t_f, v_peak, np.where(movable, t_acc, np.inf), t_cru,
                              np.where(movable, t_brk, np.inf), x_acc, x_brk, acc, brk)
