"""The paper's three sliding-mode controllers, as one law with three references.

With e = theta - r, a reference x(t) and its forcing function f = x' + c (x - r),
f' = x'' + c x' (eq 9, :meth:`Trajectory.forcing`), every controller here is

    s = e' + c e - f                                                      (eq 5)
    w = f' - c theta'             (the acceleration wanted on the surface, eq 11)
    u = centre(w, theta') - gain(w, theta') sw(s) - K_d s                 (eq 4, 28)

where centre and gain are the centre and half-width of the input envelope of
the controller's box at (w, theta') (:func:`ballscrew_opt.envelope.tau_high` /
``tau_low``, eq 10-12), the half-width widened by the reaching margin eta:

    centre = beta_hat w + alpha_hat theta' + L_hat + c_hat sgn(theta')
    gain   = max(dbeta |w| + dalpha |theta'| + eta, g) + D + dL + dc   (moving)

with sw(s) = sgn(s) (+1 for s > 0; the paper misprints it) or sat(s/phi) inside
a boundary layer phi, and g a floor of the model-error part (0: eq (4) as
written). For the true plant beta theta'' + alpha theta' + f_c sgn(theta') + L = u + d,

    beta s' = (beta_hat - beta) w + (alpha_hat - alpha) theta' + (c_hat - f_c) sgn(theta')
              + (L_hat - L) + d - K sw(s) - K_d s,

so with K = the gain above, s s' <= -(eta/beta) |s| for every plant in the box:
eta is the reaching margin eq (4) lacks (at a vertex, with eta = 0, s s' can be
exactly 0 and s stays wherever it is).

Dry friction f_c sgn(theta'), f_c in [c_min, c_max]: the centre adds the known part
c_hat sgn(theta') (compensation) and the gain the uncertain part dc; at rest (theta'
= 0, or |theta'| below ``friction_rest_speed_rad_s``) the envelope's breakaway view
gives no compensation and c_max in the gain. A known-sign constant load L in
[L_min, L_max] (gravity on a vertical axis) is a known term like the inertia: the
centre adds L_hat (feedforward), the gain its half-width dL. With a torque-speed
curve the applied input is clipped to +-L(|theta'|) (:meth:`SlidingModeController.limit`,
the envelope's :meth:`~ballscrew_opt.envelope.Envelope.upper_limit` / ``lower_limit``).

The terms are never re-derived here: :class:`LawTerms` reads them off the
envelope's functions once per controller (their values at a = 0, +-1 and v = 0,
+-1), and the law evaluates them with a few array operations per sample.

* :class:`ImprovedGSMC` -- eq (4) following the paper's profile (eq 8/9) or any
  planner trajectory.
* :class:`LuChenGSMC` -- eq (4) following f = f(0) e^(-lambda t)
  (:class:`~ballscrew_opt.control.forcing.ExponentialForcingReference`).
* :class:`ConventionalSMC` -- eq (28): f = 0 and the extra linear term -K_d s.

One controller may also drive many plants with a value of its own for each
(tuning's settings, adapt's identified boxes): every parameter below may be an
array of shape (n,), the box a :class:`~ballscrew_opt.spec.PlantArrays`. The
controllers use only the box estimates they are given, never the true plant.

The controller contract
-----------------------
What the batch simulator (:mod:`ballscrew_opt.simulation.batch`) asks of a
controller, and what a controller of one's own (any object with these
attributes; it then runs on the simulator's generic path) must provide:

``sample_time_s`` (float, s), ``u_min``, ``u_max`` (floats, input units, u_min < u_max)
    The zero-order-hold period and the limits the D/A and the metrics use.
``target_rad`` (float, rad) and ``reference`` (a :class:`~ballscrew_opt.trajectory.Trajectory`)
    The move's end r and the reference recorded in histories (``reference.sample``).
``reference_table(t_s) -> (f, f_dot)``
    Given the sample instants t_k = k T_s, shape (N + 1,), s: the forcing
    function (rad/s) and its derivative (rad/s^2) at them, each of shape (N + 1,)
    (one reference for every plant) or (N + 1, n) (one per plant). Called once.
``law(f, f_dot, theta, theta_dot) -> (u, s)``
    At one sample instant: f, f_dot a float or shape (n,) (row k of the table);
    theta (rad) and theta_dot (rad/s) the *measured* state, shape (n,) (floats
    when the simulator runs a few plants in Python; the stock law accepts both).
    Returns the requested input u (input units, before any limit) and the
    sliding variable s (rad/s), shape (n,). It may assume the plants are in
    the order of the plant set, that it is called once per sample in time order
    and that theta, theta_dot are finite until a run diverges (NaN must then
    propagate, not raise); it may not keep references to its arguments (the
    simulator reuses the arrays) or assume the true plant.
``limit(u, theta_dot=None) -> u_applied``
    The input that reaches the plant (e.g. clipped to the limits or a
    torque-speed curve at the measured speed), same shape as u.

The stock :class:`SlidingModeController` also offers :meth:`~SlidingModeController.bind`,
the same law bound to a subset of the plants with its coefficients gathered
once, which the simulator uses for speed; a subclass that overrides ``law`` or
``limit`` is run through those methods instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ballscrew_opt.control.forcing import (
    ExponentialForcingReference,
    StepReference,
    largest_admissible_lambda,
)
from ballscrew_opt.envelope import Envelope
from ballscrew_opt.errors import SpecError
from ballscrew_opt.spec import Problem
from ballscrew_opt.trajectory import Trajectory


def switching_function(s, boundary_layer_rad_s):
    """sgn(s) (phi = 0) or sat(s/phi) (phi > 0); +1 for s > 0, 0 at s = 0.

    Parameters
    ----------
    s : ndarray, shape (n,), rad/s
    boundary_layer_rad_s : float or ndarray, shape (n,)
        phi, rad/s (>= 0); per plant, a phi of 0 switches by sgn.
    """
    return _ARRAY.switch(np.asarray(s, dtype=float), boundary_layer_rad_s)


class _ArrayOps:
    """The few non-operator steps of the law, on arrays (numpy)."""

    @staticmethod
    def switch(s, phi):
        if np.ndim(phi) == 0:
            if phi > 0:
                return np.minimum(np.maximum(s / phi, -1.0), 1.0)  # NaN stays NaN
            return np.sign(s)
        phi = np.asarray(phi)
        layer = phi > 0
        if layer.all():
            return np.minimum(np.maximum(s / phi, -1.0), 1.0)
        if not layer.any():
            return np.sign(s)
        with np.errstate(divide="ignore", invalid="ignore"):
            sat = np.minimum(np.maximum(s / np.where(layer, phi, 1.0), -1.0), 1.0)
        return np.where(layer, sat, np.sign(s))

    maximum = staticmethod(np.maximum)
    logical_not = staticmethod(np.logical_not)

    @staticmethod
    def clip(u, lo, hi):
        return np.minimum(np.maximum(u, lo), hi)  # = np.clip, NaN kept, without its wrapper


class _FloatOps:
    """The same steps on Python floats (the simulator's one-to-four-plant path)."""

    @staticmethod
    def switch(s, phi):
        if phi > 0:
            x = s / phi
            return 1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)  # NaN stays NaN
        return 1.0 if s > 0 else (-1.0 if s < 0 else (0.0 if s == 0 else s))

    @staticmethod
    def maximum(x, y):
        return y if y > x else x  # NaN in x stays NaN

    @staticmethod
    def logical_not(x):
        return not x

    @staticmethod
    def clip(u, lo, hi):
        return hi if u > hi else (lo if u < lo else u)


_ARRAY, _FLOAT = _ArrayOps(), _FloatOps()


@dataclass(frozen=True)
class LawTerms:
    """The envelope of a box as the law's coefficients, read off :mod:`ballscrew_opt.envelope`.

    tau_h and tau_l (:func:`~ballscrew_opt.envelope.tau_high`, ``tau_low``) are, on
    each side of a = 0 and v = 0, linear in (a, |a|, v, |v|) plus a constant and
    the dry friction's term, which depends on the sign of v only
    (:func:`~ballscrew_opt.envelope.friction_terms`). Their centre and half-width
    are therefore fixed by their values at a = 0, 1 and v = 0, 1 and the friction
    terms at v > 0, v < 0 and at rest. Fields are floats or arrays like the box's.

    Attributes
    ----------
    centre_w, gain_w : beta_hat and dbeta, input units * s^2/rad
    centre_v, gain_v : alpha_hat and dalpha, input units * s/rad
    centre_0, gain_0 : L_hat and D + dL, input units
    friction : tuple of (centre, gain) or None
        Of the dry friction moving forward (c_hat, dc), backward (-c_hat, dc) and
        at rest (0, c_max), input units; None without friction.
    """

    centre_w: object
    gain_w: object
    centre_v: object
    gain_v: object
    centre_0: object
    gain_0: object
    friction: tuple | None = None

    @classmethod
    def from_box(cls, box) -> LawTerms:
        """Read off the envelope of ``box`` (PlantBox or PlantArrays)."""
        from ballscrew_opt.envelope import friction_terms, tau_high, tau_low

        def split(high, low):
            return 0.5 * (high + low), 0.5 * (high - low)

        rest = friction_terms(box, 0.0, 0.0)
        forward = friction_terms(box, 1.0, 0.0)
        backward = friction_terms(box, -1.0, 0.0)
        # at rest: the constant and the breakaway friction
        h0, l0 = tau_high(box, 0.0, 0.0, 0.0), tau_low(box, 0.0, 0.0, 0.0)
        const_h, const_l = h0 - rest[0], l0 - rest[1]
        # a = 1 at rest: the inertia's terms; v = 1: the drag's and the friction moving
        a_h, a_l = tau_high(box, 1.0, 0.0, 0.0) - h0, tau_low(box, 1.0, 0.0, 0.0) - l0
        v_h = tau_high(box, 0.0, 1.0, 0.0) - forward[0] - const_h
        v_l = tau_low(box, 0.0, 1.0, 0.0) - forward[1] - const_l
        centre_w, gain_w = split(a_h, a_l)
        centre_v, gain_v = split(v_h, v_l)
        centre_0, gain_0 = split(const_h, const_l)
        friction = None
        if np.any(np.asarray(box.coulomb_max) != 0):
            friction = (split(*forward), split(*backward), split(*rest))
        return cls(centre_w, gain_w, centre_v, gain_v, centre_0, gain_0, friction)

    def take(self, index=None):
        """The terms of plants ``index`` (arrays gathered; floats kept), or of plant
        ``index`` as Python floats when it is an int."""
        pick = _picker(index)
        friction = None if self.friction is None else tuple(
            (pick(c), pick(g)) for c, g in self.friction)
        return LawTerms(pick(self.centre_w), pick(self.gain_w), pick(self.centre_v),
                        pick(self.gain_v), pick(self.centre_0), pick(self.gain_0), friction)


def _picker(index):
    """Gather a float-or-array parameter at ``index`` (None: all; int: one Python float)."""
    def pick(x):
        if np.ndim(x) == 0:
            return float(x)
        if index is None:
            return np.asarray(x, dtype=float)
        if isinstance(index, (int, np.integer)):
            return float(np.asarray(x)[index])
        return np.ascontiguousarray(np.asarray(x, dtype=float)[index])
    return pick


#: Parameters that may be one value per plant (shape (n,)).
PER_PLANT = ("c_per_s", "linear_gain_kd", "reaching_margin", "boundary_layer_rad_s",
             "gain_floor", "plan_margin")


@dataclass(frozen=True, eq=False)
class SlidingModeController:
    """Eq (4)/(28) following ``reference``; vectorised over plants.

    Every numeric parameter may be a float (the same for every plant) or an
    array of shape (n,), one value per plant of the batch it drives (then the
    box may be a :class:`~ballscrew_opt.spec.PlantArrays` of shape (n,) too).
    Meets the controller contract of the module docstring.

    Parameters
    ----------
    plant : PlantBox or PlantArrays
        The box the controller believes in (estimates beta_hat, dbeta, ...).
    reference : Trajectory
        x(t); its forcing function sets the surface (the recorded reference
        when ``forcing_table`` is given).
    c_per_s : float or ndarray
        Slope of the sliding line, 1/s.
    sample_time_s : float
        Zero-order-hold period, s.
    u_min, u_max : float
        Input limits, input units.
    linear_gain_kd : float or ndarray, default 0
        K_d of eq (28), input units * s/rad (0 for the GSMCs).
    reaching_margin : float or ndarray, default 0
        eta, input units, added to the switching gain.
    boundary_layer_rad_s : float or ndarray, default 0
        phi, rad/s; 0 = sgn.
    saturate : bool, default True
        Clip the request to [u_min, u_max] (the rig's D/A does) and, with a
        torque-speed curve, to +-L(|theta'|) at the measured speed (a drive's
        current limit).
    torque_speed : tuple of (speed_rad_s, max_abs_u) pairs or None, default None
        The motor's torque-speed curve (``input.torque_speed``, no margin).
    gain_floor : float or ndarray, default 0
        Floor g of the gain's model-error part: max(dbeta |w| + dalpha |theta'|
        + eta, g) (adapt's zero-order-hold floor; 0: eq (4) as written).
    friction_rest_speed_rad_s : float, default 0
        Below this |theta'| the dry friction is taken at rest (no compensation,
        c_max in the gain), as at theta' = 0 (adapt uses 1 rad/s: a real friction
        and the simulator's smoothed one are smaller there than f_c).
    forcing_table : (ndarray, ndarray) or None, default None
        (f, f') already tabulated on the simulation's sample grid, each of shape
        (N + 1,) or (N + 1, n) (one reference per plant, e.g. one plan per plan
        margin); None: from ``reference`` with c.
    plan_margin : float or ndarray or None, default None
        The plan margin of each plant's reference (recorded, not used by the law).
    """

    plant: object
    reference: Trajectory
    c_per_s: object
    sample_time_s: float
    u_min: float
    u_max: float
    linear_gain_kd: object = 0.0
    reaching_margin: object = 0.0
    boundary_layer_rad_s: object = 0.0
    saturate: bool = True
    torque_speed: tuple | None = None
    gain_floor: object = 0.0
    friction_rest_speed_rad_s: float = 0.0
    forcing_table: tuple | None = None
    plan_margin: object = None

    #: Registry name; subclasses override.
    name = "sliding-mode"

    def __post_init__(self) -> None:
        def bad(value, positive):
            x = np.asarray(value, dtype=float)
            return not (np.all(np.isfinite(x)) and (np.all(x > 0) if positive else np.all(x >= 0)))

        for key in ("c_per_s", "sample_time_s"):
            value = getattr(self, key)
            if bad(value, True):
                raise SpecError(f"controller `{key}` ({value!r}) must be a finite number > 0")
        for key in ("linear_gain_kd", "reaching_margin", "boundary_layer_rad_s", "gain_floor",
                    "friction_rest_speed_rad_s"):
            value = getattr(self, key)
            if bad(value, False):
                raise SpecError(f"controller `{key}` ({value!r}) must be a finite number >= 0")
        if not self.u_min < self.u_max:
            raise SpecError(f"controller u_min ({self.u_min!r}) must be < u_max ({self.u_max!r})")
        sizes = {np.size(getattr(self, k)) for k in PER_PLANT
                 if getattr(self, k) is not None and np.ndim(getattr(self, k)) > 0}
        if len(sizes) > 1:
            raise SpecError(f"controller: per-plant parameters differ in length ({sorted(sizes)})")
        if self.forcing_table is not None:
            f, f_dot = (np.asarray(x, dtype=float) for x in self.forcing_table)
            if f.shape != f_dot.shape or f.ndim not in (1, 2):
                raise SpecError("controller `forcing_table`: f and f' must have one shape, "
                                "(N + 1,) or (N + 1, n)")
            object.__setattr__(self, "forcing_table", (f, f_dot))
        object.__setattr__(self, "_terms", LawTerms.from_box(self.plant))

    @property
    def target_rad(self) -> float:
        """r, rad."""
        return self.reference.distance_rad

    @property
    def terms(self) -> LawTerms:
        """The envelope's terms the law uses (:class:`LawTerms`)."""
        return self._terms

    def reference_table(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(f, f') at times ``t_s`` (shape (n_t,)): rad/s and rad/s^2.

        Shape (n_t,), or (n_t, n) when c or the table is per plant.
        """
        if self.forcing_table is not None:
            f, f_dot = self.forcing_table
            if f.shape[0] != np.asarray(t_s).shape[0]:
                raise SpecError("controller `forcing_table` and the sample grid differ in "
                                f"length ({f.shape[0]} and {np.asarray(t_s).shape[0]})")
            return f, f_dot
        c = self.c_per_s
        if np.ndim(c) == 0:
            return self.reference.forcing(t_s, c)
        x = self.reference.sample(t_s)  # one reference, one c per plant
        c = np.asarray(c, dtype=float)[None, :]
        f = x.velocity_rad_s[:, None] + c * (x.position_rad - self.target_rad)[:, None]
        return f, x.acceleration_rad_s2[:, None] + c * x.velocity_rad_s[:, None]

    def bind(self, index=None) -> BoundLaw:
        """The law and limit of plants ``index`` with their parameters gathered once.

        Parameters
        ----------
        index : None, int or ndarray of int
            None: every plant (arrays as given); an array: those plants, in that
            order (the simulator's chunk); an int: that plant, on Python floats.
        """
        return BoundLaw(self, index)

    def law(self, f, f_dot, theta, theta_dot):
        """The requested input and the sliding variable, given the forcing function.

        Parameters
        ----------
        f, f_dot : float or ndarray, shape (n,)
            Forcing function (rad/s) and its derivative (rad/s^2) at this instant.
        theta, theta_dot : ndarray, shape (n,)
            Measured position (rad) and velocity (rad/s) of each plant.

        Returns
        -------
        u : ndarray, shape (n,)
            Requested input, input units (before saturation).
        s : ndarray, shape (n,)
            Sliding variable, rad/s.
        """
        bound = self.__dict__.get("_bound")
        if bound is None:
            bound = self.bind()
            object.__setattr__(self, "_bound", bound)
        return bound.request(f, f_dot, np.asarray(theta, dtype=float),
                             np.asarray(theta_dot, dtype=float))

    def limit(self, u: np.ndarray, theta_dot: np.ndarray | None = None) -> np.ndarray:
        """The input actually applied: clipped to [u_min, u_max] when ``saturate``.

        With a torque-speed curve and the speed ``theta_dot`` (rad/s, shape (n,))
        also to +-L(|theta'|) (past the curve's last point, its last value).
        """
        if not self.saturate:
            return u
        if self.torque_speed is None or theta_dot is None:
            return np.clip(u, self.u_min, self.u_max)
        return np.clip(u, *self.curve_limits(theta_dot))

    def curve_limits(self, theta_dot):
        """[max(u_min, -L(|theta'|)), min(u_max, L(|theta'|))], input units, shape (n,).

        The envelope's :meth:`~Envelope.lower_limit` / :meth:`~Envelope.upper_limit`
        at the measured speed (no margin: the drive's own limit), the speed held at
        the curve's last point beyond it (a drive keeps its last value there; the
        planner admits no speed beyond it).
        """
        envelope = self.__dict__.get("_limits")
        if envelope is None:
            from ballscrew_opt.envelope import SpeedCurve

            envelope = Envelope(self.plant, self.u_min, self.u_max,
                                SpeedCurve.from_points(self.torque_speed))
            object.__setattr__(self, "_limits", envelope)
        speed = np.minimum(np.abs(theta_dot), envelope.curve.end_speed_rad_s)
        return envelope.lower_limit(speed), envelope.upper_limit(speed)

    def sliding_variable(self, t_s: float, theta, theta_dot) -> np.ndarray:
        """s = e' + c e - f at time ``t_s``, rad/s, shape (n,)."""
        f, f_dot = self._forcing_at(t_s)
        return self.law(f, f_dot, np.asarray(theta), np.asarray(theta_dot))[1]

    def request(self, t_s: float, theta, theta_dot) -> np.ndarray:
        """Requested input at time ``t_s`` (before saturation), shape (n,)."""
        f, f_dot = self._forcing_at(t_s)
        return self.law(f, f_dot, np.asarray(theta), np.asarray(theta_dot))[0]

    def _forcing_at(self, t_s: float):
        if self.forcing_table is not None:
            raise SpecError("a controller with a forcing table is evaluated on its sample "
                            "grid only (call law with a row of the table)")
        f, f_dot = self.reference_table(np.array([float(t_s)]))
        return f[0], f_dot[0]

    def __call__(self, t_s: float, theta, theta_dot) -> np.ndarray:
        """u = law(t, theta, theta') as applied (saturated when ``saturate``), shape (n,)."""
        return self.limit(self.request(t_s, theta, theta_dot), np.asarray(theta_dot))

    def describe(self) -> dict:
        """Settings for reports and JSON."""
        def plain(x):
            return x.tolist() if isinstance(x, np.ndarray) else x

        out = {
            "controller": self.name,
            # what the reference is, never its repr (which holds a memory address)
            "reference": {"kind": type(self.reference).__name__,
                          "duration_s": float(getattr(self.reference, "duration_s", "nan"))},
            "c_per_s": plain(self.c_per_s),
            "sample_time_s": self.sample_time_s,
            "u_min": self.u_min,
            "u_max": self.u_max,
            "linear_gain_kd": plain(self.linear_gain_kd),
            "reaching_margin": plain(self.reaching_margin),
            "boundary_layer_rad_s": plain(self.boundary_layer_rad_s),
            "saturate": self.saturate,
            **({"torque_speed": [list(p) for p in self.torque_speed]}
               if self.torque_speed is not None else {}),
        }
        if np.any(np.asarray(self.gain_floor) != 0):
            out["gain_floor"] = plain(self.gain_floor)
        if self.friction_rest_speed_rad_s:
            out["friction_rest_speed_rad_s"] = self.friction_rest_speed_rad_s
        if self.plan_margin is not None:
            out["plan_margin"] = plain(self.plan_margin)
        return out


class BoundLaw:
    """:meth:`SlidingModeController.law` and ``limit`` for a set of plants, parameters gathered.

    The one place the law is evaluated: with arrays (``index`` None or an array)
    or Python floats (``index`` an int), by operators and the few steps of an
    ops kit, so both give the same numbers up to the last bits of numpy's
    and Python's arithmetic (which are IEEE-identical for + - * /).
    """

    def __init__(self, controller: SlidingModeController, index=None) -> None:
        pick = _picker(index)
        self.ops = _FLOAT if isinstance(index, (int, np.integer)) else _ARRAY
        self.controller = controller
        self.terms = controller.terms.take(index)
        self.r = float(controller.target_rad)
        self.c = pick(controller.c_per_s)
        self.eta = pick(controller.reaching_margin)
        self.phi = pick(controller.boundary_layer_rad_s)
        self.kd = pick(controller.linear_gain_kd)
        self.floor = pick(controller.gain_floor)
        self.use_kd = bool(np.any(np.asarray(self.kd) != 0))
        self.use_floor = bool(np.any(np.asarray(self.floor) != 0))
        self.rest_speed = float(controller.friction_rest_speed_rad_s)
        self.u_min, self.u_max = float(controller.u_min), float(controller.u_max)
        self.saturate = controller.saturate
        self.curve = controller.saturate and controller.torque_speed is not None

    def request(self, f, f_dot, theta, theta_dot):
        """(u requested, s) for measured theta (rad) and theta' (rad/s), given f, f'."""
        ops, k = self.ops, self.terms
        c = self.c
        s = theta_dot + c * (theta - self.r) - f
        w = f_dot - c * theta_dot  # the acceleration asked of the plant on s = 0 (eq 11)
        centre = k.centre_w * w + k.centre_v * theta_dot + k.centre_0
        model = k.gain_w * abs(w) + k.gain_v * abs(theta_dot) + self.eta
        if self.use_floor:
            model = ops.maximum(model, self.floor)
        gain = model + k.gain_0
        if k.friction is not None:
            (c_fwd, g_fwd), (c_bwd, g_bwd), (c_rest, g_rest) = k.friction
            if self.rest_speed > 0:
                moving = abs(theta_dot) >= self.rest_speed
                fwd, bwd = moving & (theta_dot > 0), moving & (theta_dot < 0)
            else:
                fwd, bwd = theta_dot > 0, theta_dot < 0
            rest = ops.logical_not(fwd | bwd)
            centre = centre + (fwd * c_fwd + bwd * c_bwd + rest * c_rest)
            gain = gain + (fwd * g_fwd + bwd * g_bwd + rest * g_rest)
        u = centre - gain * ops.switch(s, self.phi)
        if self.use_kd:
            u = u - self.kd * s
        return u, s

    def limit(self, u, theta_dot=None):
        """The applied input (the controller's :meth:`~SlidingModeController.limit`)."""
        if not self.saturate:
            return u
        if self.curve and theta_dot is not None:
            lo, hi = self.controller.curve_limits(theta_dot)
            if self.ops is _FLOAT:
                lo, hi = float(lo), float(hi)
            return self.ops.clip(u, lo, hi)
        return self.ops.clip(u, self.u_min, self.u_max)


def _common(problem: Problem, overrides: dict) -> dict:
    cs = problem.controller
    values = {
        "plant": problem.plant,
        "c_per_s": cs.c,
        "sample_time_s": cs.sample_time_s,
        "u_min": problem.input.u_min,
        "u_max": problem.input.u_max,
        "reaching_margin": cs.reaching_margin,
        "boundary_layer_rad_s": cs.boundary_layer_rad_s,
        "saturate": True,
        "torque_speed": problem.input.torque_speed,
    }
    values.update({k: v for k, v in overrides.items() if v is not None})
    return values


@dataclass(frozen=True, eq=False)
class ImprovedGSMC(SlidingModeController):
    """The paper's improved GSMC: eq (4) following a planned trajectory (eq 8/9 or a planner's)."""

    name = "improved-gsmc"

    @classmethod
    def from_problem(
        cls, problem: Problem, trajectory: Trajectory, **overrides
    ) -> ImprovedGSMC:
        """Eq (4) with the problem's box and settings, following ``trajectory``.

        ``overrides`` replace any field (``c_per_s``, ``reaching_margin``,
        ``boundary_layer_rad_s``, ``saturate``, ...); None values are ignored.
        """
        return cls(reference=trajectory, **_common(problem, overrides))


@dataclass(frozen=True, eq=False)
class LuChenGSMC(SlidingModeController):
    """Lu & Chen's GSMC: eq (4) with f(t) = f(0) e^(-lambda t)."""

    name = "gsmc"

    @property
    def lambda_per_s(self) -> float:
        return self.reference.lambda_per_s  # type: ignore[attr-defined]

    @classmethod
    def from_problem(
        cls, problem: Problem, lambda_per_s: float | None = None, **overrides
    ) -> LuChenGSMC:
        """GSMC with the given lambda, else the problem's, else the largest admissible one.

        The admissible lambda is judged against the planning envelope (margin
        ``input.feedback_margin`` applied) with this controller's c.
        """
        values = _common(problem, overrides)
        lam = lambda_per_s if lambda_per_s is not None else problem.controller.gsmc_lambda_per_s
        r = problem.move.distance_rad
        if lam is None:
            lam = largest_admissible_lambda(Envelope.from_problem(problem), r, values["c_per_s"])
        reference = ExponentialForcingReference(r, values["c_per_s"], lam)
        return cls(reference=reference, **values)

    def describe(self) -> dict:
        out = super().describe()
        out["lambda_per_s"] = self.lambda_per_s
        return out


@dataclass(frozen=True, eq=False)
class ConventionalSMC(SlidingModeController):
    """The paper's conventional SMC, eq (28): s = e' + c e and an extra -K_d s.

    With e(0) = -r the -K_d s term alone asks K_d c r (about 23 V on the paper's
    rig) at t = 0; with ``saturate`` (the default, as on the rig's +-5 V D/A) the
    applied input is clipped.
    """

    name = "smc"

    @classmethod
    def from_problem(cls, problem: Problem, **overrides) -> ConventionalSMC:
        values = _common(problem, overrides)
        if overrides.get("linear_gain_kd") is None:
            values["linear_gain_kd"] = problem.controller.smc_gain_kd
        return cls(reference=StepReference(problem.move.distance_rad), **values)


#: Registry: CLI name -> controller class.
CONTROLLERS: dict[str, type[SlidingModeController]] = {
    ImprovedGSMC.name: ImprovedGSMC,
    LuChenGSMC.name: LuChenGSMC,
    ConventionalSMC.name: ConventionalSMC,
}


def controller_class(name: str) -> type[SlidingModeController]:
    """The controller class registered as ``name``; SpecError naming the valid ones."""
    try:
        return CONTROLLERS[name]
    except KeyError:
        valid = ", ".join(CONTROLLERS)
        raise SpecError(f"`controller` ({name!r}) must be one of: {valid}") from None
