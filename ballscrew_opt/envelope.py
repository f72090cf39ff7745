"""The input envelope: the one question every part of bsopt asks.

For a reference with velocity v (rad/s) and acceleration a (rad/s^2), the robust
controller may have to apply, over every plant in the box,

    tau_h(a, v) = max over beta, alpha, d of  beta a + alpha v + d
                = beta_hat a + dbeta |a| + alpha_hat v + dalpha |v| + D
    tau_l(a, v) = min over beta, alpha, d of  beta a + alpha v + d
                = beta_hat a - dbeta |a| + alpha_hat v - dalpha |v| - D

(the paper's eqs 10-12 with theta'' = a on the sliding surface). A reference is
admissible when ``u_low <= tau_l`` and ``tau_h <= u_high`` at every instant,
where [u_low, u_high] = [u_min + eta, u_max - eta] and eta is the input the
planner reserves for feedback. Both conditions are linear in (a, v) for each of
the four vertices of the box, which is what makes the time-optimal problem an
LP at fixed duration and the exact solution a pair of exponentials.

With dry friction f_c sgn(v), f_c in [c_min, c_max] (``plant.coulomb_*``), and a
torque-speed curve |u| <= L(|v|) (``input.torque_speed``) the envelope becomes

    tau_h(a, v) = ... + c_max sgn(v) (v > 0; -c_min for v < 0),
    tau_l(a, v) = ... + c_min sgn(v) (v > 0; -c_max for v < 0),
    U_h(v) = min(u_high, L(|v|) - eta),   U_l(v) = max(u_low, eta - L(|v|)),

admissible when U_l(v) <= tau_l and tau_h <= U_h(v), and no speed beyond the
curve's last point. A known-sign constant load L in [L_min, L_max]
(``plant.constant_load_*``, gravity on an inclined axis) adds L_max to tau_h and
L_min to tau_l; a reverse move sees [-L_max, -L_min] (:meth:`PlantBox.mirrored`).
At v = 0 the friction's sign is that of the move
(``direction``: the limit from inside a move, which is how the planners judge
a plan's first and last instant) or, at rest (``direction = 0``), any value in
[-c_max, c_max] (breakaway: the static friction opposes whichever way the
plant is pushed). On a forward move the limit U_h is concave and U_l convex in
v, so every condition is a set of linear inequalities in (a, v), one per piece
of the curve (:meth:`Envelope.edge_lines`), and the edges ridden by the exact
planner are linear in v on each piece (:meth:`Envelope.edge_pieces`).

The terms are written once, in :func:`tau_high` and :func:`tau_low`, over a box
whose fields are floats (:class:`PlantBox`) or arrays (:class:`PlantArrays`,
many boxes or plants at once). Everything else here is read off them at the
breakpoints a = 0, v = 0 (:func:`forward_edge_terms`): the rooms, the bang-bang
edges, the edge pieces under a curve, the LP rows. The closed form, the
planners, the convex certificate, the controller's input limits, the
simulator's input check and the sizing code all call this module; none of them
re-derives it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ballscrew_opt.spec import PlantBox, Problem


@dataclass(frozen=True)
class LinearAcceleration:
    """An acceleration that falls linearly with velocity: ``a(v) = a0 - k v``.

    The boundary of the envelope along a bang-bang phase has this form; the
    exact planner integrates it in closed form.

    Parameters
    ----------
    a0_rad_s2 : float
        Acceleration at v = 0, rad/s^2 (negative for a braking phase).
    k_per_s : float
        Velocity coefficient, 1/s (>= 0): friction over inertia.
    """

    a0_rad_s2: float
    k_per_s: float

    def __call__(self, v: np.ndarray | float) -> np.ndarray | float:
        return self.a0_rad_s2 - self.k_per_s * v


@dataclass(frozen=True)
class SpeedCurve:
    """A torque-speed limit |u| <= limit(|v|) for planning (the margin already applied).

    Piecewise linear through the points, non-increasing and concave (validated
    by :func:`ballscrew_opt.spec.check_torque_speed`), defined on
    [0, end_speed_rad_s]; no speed beyond the last point is admissible.

    Parameters
    ----------
    speeds_rad_s : tuple of float
        0 = s_0 < s_1 < ... , rad/s.
    limits : tuple of float
        L(s_i) - eta, input units (may be <= 0 at high speed when eta is large).
    """

    speeds_rad_s: tuple[float, ...]
    limits: tuple[float, ...]

    @classmethod
    def from_points(cls, points, margin: float = 0.0) -> SpeedCurve:
        """From ``input.torque_speed`` pairs, with the feedback margin eta subtracted."""
        return cls(tuple(float(p[0]) for p in points), tuple(float(p[1]) - margin for p in points))

    @property
    def end_speed_rad_s(self) -> float:
        """The last point's speed: the largest admissible |v|, rad/s."""
        return self.speeds_rad_s[-1]

    def __call__(self, speed) -> np.ndarray:
        """limit(|speed|), input units; -inf beyond the last point."""
        s = np.abs(np.asarray(speed, dtype=float))
        out = np.interp(s, self.speeds_rad_s, self.limits)
        return np.where(s <= self.end_speed_rad_s, out, -np.inf)

    def value(self, speed: float) -> float:
        """limit(speed) for one speed 0 <= speed <= end (plain floats, no numpy)."""
        xs, ys = self.speeds_rad_s, self.limits
        for j in range(1, len(xs)):
            if speed <= xs[j] or j == len(xs) - 1:
                return ys[j - 1] + (ys[j] - ys[j - 1]) * (speed - xs[j - 1]) / (xs[j] - xs[j - 1])
        return ys[-1]

    def lines(self) -> list[tuple[float, float]]:
        """(intercept, slope) of each segment: limit = min over them on [0, end] (concave)."""
        xs, ys = self.speeds_rad_s, self.limits
        out = []
        for j in range(len(xs) - 1):
            slope = (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j])
            out.append((ys[j] - slope * xs[j], slope))
        return out


class EdgePiece(NamedTuple):
    """One linear piece of an envelope edge: the rate of change of |v| on [v_start, v_end].

    Along an accelerating edge ``rate = a``; along a braking edge ``rate = -a``
    (the deceleration). On the piece ``rate(v) = rate_start + slope (v - v_start)``.

    Parameters
    ----------
    v_start_rad_s, v_end_rad_s : float
        The piece's speeds, rad/s (v_end may be the speed where the rate reaches 0).
    rate_start_rad_s2 : float
        Rate at v_start, rad/s^2 (> 0).
    slope_per_s : float
        d rate / d v, 1/s (accelerating: -k <= 0; braking: any sign).
    """

    v_start_rad_s: float
    v_end_rad_s: float
    rate_start_rad_s2: float
    slope_per_s: float

    @property
    def rate_end_rad_s2(self) -> float:
        """Rate at v_end, rad/s^2 (0 at a terminal speed)."""
        return self.rate_start_rad_s2 + self.slope_per_s * (self.v_end_rad_s - self.v_start_rad_s)


# --- the one formula ---------------------------------------------------------
def friction_terms(box, v, direction=0.0):
    """Largest and smallest dry-friction term f_c sgn(v) over the box, input units.

    v > 0: (c_max, c_min); v < 0: (-c_min, -c_max); v = 0: as for the sign of
    ``direction`` when it is non-zero (the limit from inside a move), else at rest
    (c_max, -c_max) (breakaway either way). Operators only, so ``box`` fields, v
    and direction may be floats or arrays (broadcast).
    """
    still = v == 0
    pos = (v > 0) | (still & (direction > 0))
    neg = (v < 0) | (still & (direction < 0))
    rest = still & (direction == 0)
    c_min, c_max = box.coulomb_min, box.coulomb_max
    return pos * c_max - neg * c_min + rest * c_max, pos * c_min - neg * c_max - rest * c_max


def tau_high(box, a, v, direction=0.0):
    """Largest input any plant in the box may need at (a, v), input units (eq 12a).

    ``beta_hat a + dbeta |a| + alpha_hat v + dalpha |v| + D + f_hi + L_max``: the
    one place the plant's terms are written (with :func:`tau_low`).

    Parameters
    ----------
    box : PlantBox or PlantArrays
        Fields floats or arrays of shape (n,).
    a : float or array_like, rad/s^2
    v : float or array_like, rad/s (broadcast against ``a`` and the box)
    direction : float, default 0
        Sign of the move, used for the dry friction where v = 0
        (:func:`friction_terms`); 0 = at rest.
    """
    f_hi, _ = friction_terms(box, v, direction)
    return (box.beta_nominal * a + box.beta_halfwidth * abs(a)
            + box.alpha_nominal * v + box.alpha_halfwidth * abs(v)
            + box.disturbance_max + f_hi + box.constant_load_max)


def tau_low(box, a, v, direction=0.0):
    """Smallest input any plant in the box may need at (a, v), input units (eq 12b).

    ``beta_hat a - dbeta |a| + alpha_hat v - dalpha |v| - D + f_lo + L_min``.
    Arguments as :func:`tau_high`.
    """
    _, f_lo = friction_terms(box, v, direction)
    return (box.beta_nominal * a - box.beta_halfwidth * abs(a)
            + box.alpha_nominal * v - box.alpha_halfwidth * abs(v)
            - box.disturbance_max + f_lo + box.constant_load_min)


def nominal_input(box, a, v, direction=0.0, constant_load=None):
    """The nominal plant's input at (a, v): what a drive's feedforward would send.

    The centre of the envelope without the disturbance, ``(tau_h + tau_l) / 2``:
    beta_hat a + alpha_hat v + c_hat sgn(v) + L_hat (the dry friction's sign as in
    :func:`friction_terms`; 0 at rest). ``constant_load`` replaces L_hat when the
    caller knows the load better than the box's centre (a lifting or lowering
    move of an [axis] file, :func:`ballscrew_opt.axis.feedforward_load`).
    Arguments as :func:`tau_high`; input units.
    """
    f_hi, f_lo = friction_terms(box, v, direction)
    load = box.constant_load_nominal if constant_load is None else constant_load
    return box.beta_nominal * a + box.alpha_nominal * v + 0.5 * (f_hi + f_lo) + load


class EdgeTerms(NamedTuple):
    """The envelope of a forward move (a, v >= 0 or a <= 0 <= v) as straight lines.

    Read off :func:`tau_high` / :func:`tau_low` (:func:`forward_edge_terms`):
    accelerating (a >= 0), tau_h = beta a + alpha_accelerate v + resist_accelerate;
    braking (a <= 0), tau_l = beta a + alpha_brake v + resist_brake. Fields are
    floats or arrays like the box's.

    Parameters
    ----------
    beta : input units * s^2/rad
        beta_max (the largest inertia binds on both edges).
    alpha_accelerate, alpha_brake : input units * s/rad
        alpha_max and alpha_min of the box.
    resist_accelerate : input units
        tau_h at rest, starting forward: D + c_max + L_max.
    resist_brake : input units
        tau_l at rest, stopping forward: -D + c_min + L_min.
    """

    beta: object
    alpha_accelerate: object
    alpha_brake: object
    resist_accelerate: object
    resist_brake: object


def forward_edge_terms(box) -> EdgeTerms:
    """The straight lines of a forward move's envelope, from the one formula.

    tau_h and tau_l are linear in (a, v) on each quadrant of a forward move; their
    values at the breakpoint a = 0, v = 0 (with the move's direction, so that the
    dry friction opposes it) are the offsets, and their slopes are the box's
    extreme inertia and drag. ``box`` is a PlantBox or PlantArrays.
    """
    return EdgeTerms(box.beta_max, box.alpha_max, box.alpha_min,
                     tau_high(box, 0.0, 0.0, 1.0), tau_low(box, 0.0, 0.0, 1.0))


@dataclass(frozen=True)
class Envelope:
    """Input envelope of a plant box against planning limits [u_low, u_high].

    Build it with :meth:`from_problem` so that the feedback margin is applied in
    exactly one place.

    Parameters
    ----------
    plant : PlantBox
        Its ``coulomb_min``/``coulomb_max`` are the dry friction.
    u_low, u_high : float
        Input limits the reference may use, input units (margin already applied).
    curve : SpeedCurve or None, default None
        The torque-speed limit, margin applied (None: no curve).
    """

    plant: PlantBox
    u_low: float
    u_high: float
    curve: SpeedCurve | None = None

    @classmethod
    def from_problem(cls, problem: Problem, feedback_margin: float | None = None) -> Envelope:
        """Envelope of a problem, with the planning margin eta applied.

        Parameters
        ----------
        problem : Problem
        feedback_margin : float, optional
            eta, input units. Defaults to ``problem.input.feedback_margin``.
        """
        eta = problem.input.feedback_margin if feedback_margin is None else feedback_margin
        points = problem.input.torque_speed
        curve = None if points is None else SpeedCurve.from_points(points, eta)
        return cls(problem.plant, problem.input.u_min + eta, problem.input.u_max - eta, curve)

    @classmethod
    def single_plant(
        cls, beta: float, alpha: float, disturbance_max: float, u_low: float, u_high: float,
        coulomb: float = 0.0, curve: SpeedCurve | None = None, constant_load: float = 0.0,
    ) -> Envelope:
        """Envelope of one known plant (a degenerate box) with |d| <= disturbance_max.

        ``coulomb`` is its dry friction, ``constant_load`` its known load (input
        units), ``curve`` its torque-speed limit.
        """
        plant = PlantBox(beta, beta, alpha, alpha, disturbance_max, coulomb, coulomb,
                         constant_load, constant_load)
        return cls(plant, u_low, u_high, curve)

    @property
    def has_curve(self) -> bool:
        return self.curve is not None

    # --- the envelope itself -------------------------------------------------
    def friction_terms(self, v, direction: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Largest and smallest dry-friction term over the box (:func:`friction_terms`)."""
        return friction_terms(self.plant, np.asarray(v, dtype=float), direction)

    def tau_high(self, a, v, direction: float = 0.0) -> np.ndarray:
        """Largest input any plant in the box may need, input units (:func:`tau_high`).

        Parameters
        ----------
        a : array_like, rad/s^2
        v : array_like, rad/s (broadcast against ``a``)
        direction : float, default 0
            Sign of the move, used for the dry friction where v = 0; 0 = at rest.
        """
        return tau_high(self.plant, np.asarray(a, dtype=float), np.asarray(v, dtype=float),
                        direction)

    def tau_low(self, a, v, direction: float = 0.0) -> np.ndarray:
        """Smallest input any plant in the box may need, input units (:func:`tau_low`)."""
        return tau_low(self.plant, np.asarray(a, dtype=float), np.asarray(v, dtype=float),
                       direction)

    @property
    def edges(self) -> EdgeTerms:
        """The forward move's envelope lines (:func:`forward_edge_terms`) of this box."""
        return forward_edge_terms(self.plant)

    def upper_limit(self, v) -> np.ndarray | float:
        """U_h(v) = min(u_high, L(|v|) - eta): the largest input the plan may use at v."""
        if self.curve is None:
            return self.u_high
        return np.minimum(self.u_high, self.curve(v))

    def lower_limit(self, v) -> np.ndarray | float:
        """U_l(v) = max(u_low, eta - L(|v|)): the smallest input the plan may use at v."""
        if self.curve is None:
            return self.u_low
        return np.maximum(self.u_low, -self.curve(v))

    def violation(self, a, v, direction: float = 0.0) -> np.ndarray:
        """How far (a, v) lies outside the envelope, input units (<= 0 inside)."""
        return np.maximum(self.tau_high(a, v, direction) - self.upper_limit(v),
                          self.lower_limit(v) - self.tau_low(a, v, direction))

    def admits(self, a, v, tolerance: float = 0.0, direction: float = 0.0) -> np.ndarray:
        """True where both tau_h <= U_h(v) and tau_l >= U_l(v) (within tolerance)."""
        return self.violation(a, v, direction) <= tolerance

    def acceleration_bounds(self, v, direction: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """The admissible accelerations at velocity v: [a_low(v), a_high(v)], rad/s^2.

        Empty (a_low > a_high) where no acceleration is admissible at that speed
        (also beyond the curve's last point). ``direction`` as in :meth:`tau_high`.
        """
        p = self.plant
        v = np.asarray(v, dtype=float)
        room_up = self.upper_limit(v) - tau_high(p, 0.0, v, direction)  # beta a <= room_up
        room_down = self.lower_limit(v) - tau_low(p, 0.0, v, direction)  # beta a >= room_down
        with np.errstate(invalid="ignore"):
            a_high = np.where(room_up >= 0, room_up / p.beta_max, room_up / p.beta_min)
            a_low = np.where(room_down <= 0, room_down / p.beta_max, room_down / p.beta_min)
        return a_low, a_high

    # --- what the planners need -------------------------------------------
    def mirrored(self) -> Envelope:
        """The envelope seen by a reverse move, written as a forward one.

        The box is symmetric in d, the friction opposes the motion and the curve
        limits |u| against |v|, so theta -> -theta maps [u_low, u_high] to
        [-u_high, -u_low], leaves beta, alpha, D, the friction and the curve
        unchanged and turns the constant load [L_min, L_max] into [-L_max, -L_min]
        (:meth:`PlantBox.mirrored`).
        """
        return Envelope(self.plant.mirrored(), -self.u_high, -self.u_low, self.curve)

    def for_direction(self, direction: float) -> Envelope:
        """This envelope for a forward move (direction > 0), else :meth:`mirrored`."""
        return self if direction > 0 else self.mirrored()

    @property
    def drive_room(self) -> float:
        """U_h(0) - tau_h at rest (D + c_max + L_max): input left to start forward."""
        high = self.u_high if self.curve is None else min(self.u_high, self.curve.limits[0])
        return high - self.edges.resist_accelerate

    @property
    def brake_room(self) -> float:
        """tau_l at rest (-D + c_min + L_min) - U_l(0): input left to stop a forward move."""
        low = self.u_low if self.curve is None else max(self.u_low, -self.curve.limits[0])
        return self.edges.resist_brake - low

    def bang_bang_phases(self) -> tuple[LinearAcceleration, LinearAcceleration]:
        """The envelope's edge along a forward move (v >= 0), as a(v) = a0 - k v.

        Accelerating, tau_h = beta_max a + alpha_max v + D + c_max + L_max reaches
        u_high; braking, tau_l = beta_max a + alpha_min v - D + c_min + L_min reaches
        u_low (the paper's eqs 13, with the dry friction and the load). Without a
        curve only; with one, see :meth:`edge_pieces`.

        Returns
        -------
        accelerate, brake : LinearAcceleration
        """
        if self.curve is not None:
            raise ValueError("bang_bang_phases: the envelope has a torque-speed curve; "
                             "use edge_pieces()")
        a0_acc, k_acc, a0_brk, k_brk = _edge_lines_of(self.edges, self.u_low, self.u_high)
        return LinearAcceleration(float(a0_acc), float(k_acc)), LinearAcceleration(
            float(a0_brk), float(k_brk))

    def _limit_pieces(self, flat: float) -> list[tuple[float, float, float, float]]:
        """min(flat, curve(v)) on a forward move as linear pieces (v0, v1, value_at_v0, slope)."""
        curve = self.curve
        if curve is None:
            return [(0.0, math.inf, flat, 0.0)]
        xs, ys = curve.speeds_rad_s, curve.limits
        pieces: list[tuple[float, float, float, float]] = []
        for j in range(len(xs) - 1):
            x0, x1, y0, y1 = xs[j], xs[j + 1], ys[j], ys[j + 1]
            slope = (y1 - y0) / (x1 - x0)
            if y1 >= flat:  # the flat limit binds over the whole segment
                pieces.append((x0, x1, flat, 0.0))
            elif y0 <= flat:  # the curve binds over the whole segment
                pieces.append((x0, x1, y0, slope))
            else:  # they cross inside the segment
                xc = x0 + (flat - y0) / slope
                pieces.append((x0, xc, flat, 0.0))
                pieces.append((xc, x1, flat, slope))
        merged = [pieces[0]]
        for piece in pieces[1:]:  # join consecutive flat pieces
            last = merged[-1]
            if piece[3] == 0.0 and last[3] == 0.0 and piece[2] == last[2]:
                merged[-1] = (last[0], piece[1], last[2], 0.0)
            else:
                merged.append(piece)
        return merged

    def edge_pieces(self) -> tuple[tuple[EdgePiece, ...], tuple[EdgePiece, ...]]:
        """The edges of a forward move (v >= 0) as linear pieces of the rate |dv/dt|.

        Accelerating: beta_max a = min(u_high, L(v) - eta) - D - c_max - alpha_max v;
        braking: beta_max |a| = min(-u_low, L(v) - eta) - D + c_min + alpha_min v.
        Each edge ends where its rate reaches 0 (a terminal speed, approached but
        never reached) or at the curve's last speed (inf without a curve). Pieces
        start at v = 0 with a positive rate when :meth:`cannot_move_reason` is None.

        Returns
        -------
        accelerate, brake : tuple of EdgePiece
        """
        e = self.edges
        beta = float(e.beta)
        out = []
        for flat, offset, alpha in (
            (float(self.u_high), -float(e.resist_accelerate), -float(e.alpha_accelerate)),
            (-float(self.u_low), float(e.resist_brake), float(e.alpha_brake)),
        ):
            pieces = []
            for v0, v1, value, slope in self._limit_pieces(flat):
                rate0 = (value + offset + alpha * v0) / beta
                rate_slope = (slope + alpha) / beta
                if rate0 <= 0.0:
                    break
                end = v1
                if rate_slope < 0.0 and rate0 + rate_slope * (v1 - v0) <= 0.0:
                    end = v0 + rate0 / -rate_slope  # the terminal speed of this edge
                pieces.append(EdgePiece(v0, end, rate0, rate_slope))
                if end < v1:
                    break
            out.append(tuple(pieces))
        return out[0], out[1]

    def velocity_cap(self, velocity_max_rad_s: float = math.inf) -> float:
        """The speed no admissible rest-to-rest forward move reaches or exceeds, rad/s.

        min(v_max, the curve's last speed, the terminal speeds of both edges):
        above the accelerating edge's terminal speed no plant can speed up, above
        the braking edge's no plant can be slowed down. Without a curve this is
        min(v_max, (u_high - D - c_max - L_max)/alpha_max).
        """
        if self.curve is None:
            room, alpha = self.drive_room, self.plant.alpha_max
            return min(velocity_max_rad_s, room / alpha if alpha > 0 else math.inf)
        acc, brk = self.edge_pieces()
        return min(velocity_max_rad_s, acc[-1].v_end_rad_s, brk[-1].v_end_rad_s)

    def edge_lines(self) -> tuple[np.ndarray, np.ndarray]:
        """The envelope of a forward move (v >= 0) as lines, for the LPs and the NLP.

        For every vertex (beta, alpha) of the box and every row j,
        ``beta a + (alpha - slope_j) v <= bound_j`` (upper rows) and
        ``beta a + (alpha - slope_j) v >= bound_j`` (lower rows), on 0 <= v <= the
        curve's last speed. Without a curve: one row each, (u_high - D - c_max -
        L_max, 0) and (u_low + D - c_min - L_min, 0), the bounds of :meth:`vertex_rows`.

        Returns
        -------
        upper, lower : ndarray, shape (m, 2)
            Columns (bound, slope): bound in input units, slope in input units * s/rad.
        """
        e = self.edges
        upper = [(self.u_high - e.resist_accelerate, 0.0)]
        lower = [(self.u_low - e.resist_brake, 0.0)]
        if self.curve is not None:
            for intercept, slope in self.curve.lines():
                upper.append((intercept - e.resist_accelerate, slope))
                lower.append((-intercept - e.resist_brake, -slope))
        return np.array(upper), np.array(lower)

    def vertex_rows(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """The envelope as linear inequalities for an LP or NLP (no curve).

        Returns
        -------
        betas, alphas : ndarray, shape (4,)
            The box's vertices.
        upper, lower : float
            For every vertex, ``lower <= beta a + alpha v <= upper`` on a forward
            move, i.e. ``upper = u_high - D - c_max`` and ``lower = u_low + D - c_min``.
            With a curve, :meth:`edge_lines` holds every row.
        """
        vertices = np.array(self.plant.vertices())
        upper, lower = self.edge_lines()
        return vertices[:, 0], vertices[:, 1], float(upper[0, 0]), float(lower[0, 0])

    def cannot_move_reason(self, velocity_max_rad_s: float = math.inf) -> str | None:
        """Why no rest-to-rest move is possible (in either direction), or None.

        A move needs input left over the disturbance bound on both sides, one to
        start and one to stop, and a positive velocity limit. With dry friction
        each side must also break away from rest against c_max (the rule is
        kept symmetric: either direction must be able to start, which implies
        it can stop). With a torque-speed curve the curve's value at rest (minus
        the margin) must leave that input too. Call it on the envelope of the
        problem, not on a mirrored one, so the message names the keys the user
        wrote.
        """
        p = self.plant
        d, c, load_up, load_down = (p.disturbance_max, p.coulomb_max, p.constant_load_max,
                                    p.constant_load_min)
        names = "plant.disturbance_max + plant.coulomb_max" if c else "plant.disturbance_max"
        what = "the disturbance and the dry friction" if c else "the disturbance"
        if load_up or load_down:
            what = what.replace(" and ", ", ") + " and the constant load"
            bound = f"{names} + plant.constant_load_max = {d + c + load_up:g}"
            below = f"-({names}) + plant.constant_load_min = {-d - c + load_down:g}"
        elif c:
            bound = f"{names} = {d + c:g}"
            below = f"-({names}) = {-d - c:g}"
        else:
            bound = f"the disturbance bound plant.disturbance_max = {d:g}"
            below = f"-plant.disturbance_max = {-d:g}"
        if self.curve is not None:
            rest = self.curve.limits[0]
            # The first pieces' rates at rest, in edge_pieces' own arithmetic (so
            # that a move declared possible has pieces), for both directions.
            for env, limit in ((self, bound), (self.mirrored(), below)):
                e = env.edges
                if not (min(float(env.u_high), rest) - float(e.resist_accelerate)) / float(
                        e.beta) > 0.0:
                    return (
                        f"input.torque_speed at speed 0 minus feedback_margin = {rest:g} must "
                        f"exceed {limit.lstrip('-')}: the torque-speed curve leaves no torque "
                        "to start the move"
                    )
        if not self.drive_room > 0:
            return (
                f"u_max - feedback_margin = {self.u_high:g} must exceed {bound}: "
                f"the axis cannot overcome {what}"
            )
        if not self.mirrored().drive_room > 0:
            return (
                f"u_min + feedback_margin = {self.u_low:g} must be below {below}: "
                f"the axis cannot overcome {what}"
            )
        if not velocity_max_rad_s > 0:
            return f"limits.velocity_max_rad_s = {velocity_max_rad_s:g} must be > 0 to move"
        return None


def _edge_lines_of(edges: EdgeTerms, u_low, u_high):
    """a0_acc, k_acc, a0_brk, k_brk of a forward move's straight edges (no curve)."""
    beta = edges.beta
    return ((u_high - edges.resist_accelerate) / beta, edges.alpha_accelerate / beta,
            (u_low - edges.resist_brake) / beta, edges.alpha_brake / beta)


def edge_coefficients(box, u_low, u_high):
    """Vectorised edges of a forward move, for many boxes or plants at once (no curve).

    The accelerating edge is ``a = a0_acc - k_acc v`` with a0_acc = (u_high - D -
    c_max - L_max)/beta_max and k_acc = alpha_max/beta_max; the braking edge is
    ``a = a0_brk - k_brk v`` with a0_brk = (u_low + D - c_min - L_min)/beta_max and
    k_brk = alpha_min/beta_max (:func:`forward_edge_terms`: the friction opposes the
    motion, slowing the start and helping the stop; for a known plant min = max).
    :meth:`Envelope.bang_bang_phases` is the same for one box. With a torque-speed
    curve use :func:`edge_piece_arrays`.

    Parameters
    ----------
    box : PlantBox or PlantArrays
        Fields floats or arrays of shape (n,); for a reverse move, ``box.mirrored()``
        with the limits mirrored too.
    u_low, u_high : array_like, input units
        The limits the plan may use (margin applied).

    Returns
    -------
    a0_acc, k_acc, a0_brk, k_brk : ndarray
        rad/s^2, 1/s, rad/s^2, 1/s (broadcast shape).
    """
    out = _edge_lines_of(forward_edge_terms(box), np.asarray(u_low, dtype=float),
                         np.asarray(u_high, dtype=float))
    return tuple(np.asarray(x, dtype=float) for x in out)


def edge_piece_arrays(box, u_low, u_high, curve_speeds_rad_s, curve_limits):
    """Vectorised edges of a forward move under a torque-speed curve, as linear pieces.

    The array form of :meth:`Envelope.edge_pieces` for n boxes (or plants) with
    curves of P points each (pad a shorter curve by repeating its last point
    at a larger speed: equal limits add a flat piece that changes nothing, or
    give the same P to all). Pieces are cut at every curve point and where the
    curve crosses the flat limit, so each edge has 2 (P - 1) pieces (some of
    zero length).

    Parameters
    ----------
    box : PlantBox or PlantArrays
        Fields floats or arrays of shape (n,) (:func:`edge_coefficients`).
    u_low, u_high : array_like, shape (n,) or scalars
        Input units, the margin applied.
    curve_speeds_rad_s : array_like, shape (n, P) or (P,)
        Speeds, increasing, the first 0, rad/s.
    curve_limits : array_like, shape (n, P) or (P,)
        L(s) - eta at those speeds, input units (non-increasing, concave).

    Returns
    -------
    accelerate, brake : dict of ndarray, each of shape (n, 2 (P - 1))
        ``v_start``, ``v_end`` (rad/s), ``rate_start`` (rad/s^2), ``slope`` (1/s):
        on each piece the rate |dv/dt| is rate_start + slope (v - v_start). A
        piece whose start rate is <= 0 lies past the edge's terminal speed
        (``rate_start`` there is <= 0); ``v_end`` of the piece where the rate
        reaches 0 is the terminal speed.
    """
    e = forward_edge_terms(box)
    speeds = np.atleast_2d(np.asarray(curve_speeds_rad_s, dtype=float))
    limits = np.atleast_2d(np.asarray(curve_limits, dtype=float))
    speeds, limits = np.broadcast_arrays(speeds, limits)
    beta = np.asarray(e.beta, dtype=float)[..., None]
    x0, x1, y0, y1 = speeds[:, :-1], speeds[:, 1:], limits[:, :-1], limits[:, 1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        seg_slope = (y1 - y0) / (x1 - x0)
    out = []
    for flat, offset, alpha in (
        (np.asarray(u_high, dtype=float)[..., None],
         -np.asarray(e.resist_accelerate, dtype=float)[..., None],
         -np.asarray(e.alpha_accelerate, dtype=float)[..., None]),
        (-np.asarray(u_low, dtype=float)[..., None],
         np.asarray(e.resist_brake, dtype=float)[..., None],
         np.asarray(e.alpha_brake, dtype=float)[..., None]),
    ):
        # Each segment splits at the crossing x_c with the flat limit (clipped to it).
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = np.where(seg_slope < 0, x0 + (flat - y0) / np.where(seg_slope < 0, seg_slope,
                                                                      -1.0), x1)
        xc = np.clip(np.where(y0 <= flat, x0, np.where(y1 >= flat, x1, xc)), x0, x1)
        # first part [x0, xc]: flat limit; second [xc, x1]: the curve
        v_start = np.stack([x0, xc], axis=-1).reshape(x0.shape[0], -1)
        v_end = np.stack([xc, x1], axis=-1).reshape(x0.shape[0], -1)
        value = np.stack([np.broadcast_to(flat, x0.shape),
                          y0 + seg_slope * (xc - x0)], axis=-1).reshape(x0.shape[0], -1)
        lim_slope = np.stack([np.zeros_like(x0), seg_slope], axis=-1).reshape(x0.shape[0], -1)
        rate0 = (value + offset + alpha * v_start) / beta
        slope = (lim_slope + alpha) / beta
        rate1 = rate0 + slope * (v_end - v_start)
        with np.errstate(divide="ignore", invalid="ignore"):
            terminal = np.where((rate0 > 0) & (rate1 <= 0), v_start + rate0 / -slope, v_end)
        out.append({"v_start": v_start, "v_end": terminal, "rate_start": rate0,
                    "slope": slope})
    return out[0], out[1]
