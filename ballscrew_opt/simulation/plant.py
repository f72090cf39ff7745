"""The simulated plants: beta theta'' + alpha theta' + f_c sgn(theta') + L = u + d, many at once.

Dry friction is Coulomb friction with stiction, as friction is (issue 18): a plant
at rest stays at rest while the net drive u + d - L stays inside the breakaway band
[-F, F], and slips with -F sgn(theta') otherwise; F is ``coulomb_level`` (the
plant's own f_c, ``plant.coulomb_*``, plus the "coulomb" disturbance kind's D). The
stick/slip switch is resolved inside every integration step
(:func:`coulomb_direction` before it, :func:`resolve_stops` after it), so the
right-hand side RK4 sees is smooth and only the viscous rate alpha/beta bounds
the step.

A :class:`PlantSet` holds n plants as arrays of shape (n,): the true beta and
alpha (inside or outside the controller's box) and one disturbance per plant,

    d_i(t) = constant_i + amplitude_i sin(2 pi freq_i t + phase_i) + random_i xi_i(k)

where xi_i(k) is uniform in [-1, 1], drawn once per controller sample k (seeded)
and held over the sample, and the dry friction -F_i sgn(theta') with stiction.
Each plant set built here gives every plant one kind, so |d| <= D whenever the
chosen level is <= D (a "coulomb" disturbance of level D is friction of F = D:
at rest it holds any net drive up to D, moving it opposes the motion with D).

Each plant also has its own known-sign constant load L (``constant_load``, input
units, e.g. gravity on a vertical axis; positive opposes positive motion) in the
box's [constant_load_min, constant_load_max]: the vertex set takes both ends
(one value when the interval is degenerate), Monte Carlo draws it uniformly, the
nominal plant takes the centre. The right-hand side of every simulated plant is
:func:`acceleration`, the one place it is written, with the friction's direction
from :func:`coulomb_direction` and its stops from :func:`resolve_stops`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ballscrew_opt.errors import SpecError
from ballscrew_opt.spec import Problem

#: Frequency of the sinusoidal disturbance of the vertex cases: 5 Hz, a few
#: periods within a move of 0.4-0.7 s.
VERTEX_SINUSOID_HZ = 5.0
#: Monte Carlo sinusoid frequencies are drawn in this band, Hz.
MONTE_CARLO_FREQUENCY_BAND_HZ = (0.5, 20.0)

#: The kinds Monte Carlo draws from (uniformly: adding one would change every draw).
DISTURBANCE_KINDS = ("none", "constant", "sinusoid", "random", "coulomb")
#: Every kind a plant may have: also the adversary ``opposing``, d = -D sgn(u) held over
#: each sample (it always works against the input applied: it resists the drive while
#: accelerating and pushes on while braking, and flips when the input does).
ALL_DISTURBANCE_KINDS = DISTURBANCE_KINDS + ("opposing",)

#: Below these arguments phi and psi use their Taylor series (the closed forms
#: cancel catastrophically); the series' first omitted term is then < 1e-16.
_PHI_SERIES_X = 1e-8
_PSI_SERIES_X = 1e-3


def acceleration(drive, theta_dot, alpha, inv_beta, friction=None):
    """theta'' of the plants: the one right-hand side of the simulator.

    beta theta'' = u + d(t) - L - F s - alpha theta', written as
    ``(drive + friction - alpha theta') / beta`` with ``drive = u + d(t) - L`` (the
    part held or known over an RK4 step) and ``friction = -F s``, the dry friction
    in the direction s of :func:`coulomb_direction`, held over the step (None: no
    friction term). Operators only: floats or arrays of shape (n,).

    Parameters
    ----------
    drive : input units
    theta_dot : rad/s
    alpha : input units * s/rad
    inv_beta : 1/beta, rad/(input units * s^2)
    friction : input units, optional
    """
    if friction is None:
        return (drive - alpha * theta_dot) * inv_beta
    return (drive + friction - alpha * theta_dot) * inv_beta


def rk4_coefficients(alpha, inv_beta, h: float) -> dict:
    """Classical RK4 of :func:`acceleration` over one step h, as a linear map, per plant.

    With the drive known at the step's start, middle and end (D_0, D_m, D_e: u + d - L
    - F s, held or sampled) the right-hand side is linear in (theta', D), so RK4's
    four stages collapse to

        theta'_1 = W_w theta'_0 + W_0 D_0 + W_m D_m + W_e D_e
        theta_1  = theta_0 + T_w theta'_0 + T_0 D_0 + T_m D_m + T_e D_e,

    the same arithmetic in exact arithmetic. The coefficients are found by running
    the RK4 stages on :func:`acceleration` with one input at a time set to 1 (so the
    right-hand side stays written once). Arrays of shape (n,).

    Returns
    -------
    dict
        ``W_w, W_0, W_m, W_e`` (1, s/beta) and ``T_w, T_0, T_m, T_e`` (s, s^2/beta).
    """
    alpha = np.asarray(alpha, dtype=float)
    inv_beta = np.asarray(inv_beta, dtype=float)
    zero = np.zeros(np.broadcast_shapes(alpha.shape, inv_beta.shape))
    one = zero + 1.0
    out = {}
    for name, (w0, d0, dm, de) in (("w", (one, zero, zero, zero)), ("0", (zero, one, zero, zero)),
                                   ("m", (zero, zero, one, zero)), ("e", (zero, zero, zero, one))):
        a1 = acceleration(d0, w0, alpha, inv_beta)
        v2 = w0 + 0.5 * h * a1
        a2 = acceleration(dm, v2, alpha, inv_beta)
        v3 = w0 + 0.5 * h * a2
        a3 = acceleration(dm, v3, alpha, inv_beta)
        v4 = w0 + h * a3
        a4 = acceleration(de, v4, alpha, inv_beta)
        out["W_" + name] = w0 + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        out["T_" + name] = h / 6.0 * (w0 + 2.0 * v2 + 2.0 * v3 + v4)
    return out


def sample_coefficients(alpha, inv_beta, h: float, substeps: int, omega_rad_s=None) -> dict:
    """``substeps`` RK4 steps of :func:`rk4_coefficients` over one sample, as one linear map.

    Over a controller sample of ``substeps`` steps h the drive is held (D: u + d - L,
    the zero-order-held input with the constant, random and opposing parts of d), plus
    for a sinusoid plant a unit sinusoid sin(omega (t_k + tau) + phi) at the RK4 nodes
    tau = j h, j h + h/2, (j + 1) h. With sin(omega (t_k + tau) + phi) = S_k cos(omega
    tau) + C_k sin(omega tau), S_k = sin(omega t_k + phi), C_k = cos(omega t_k + phi),
    the substeps compose to

        theta'_N = A theta'_0 + B D + P_w S_k + Q_w C_k
        theta_N  = theta_0 + C theta'_0 + E D + P_t S_k + Q_t C_k,

    the same arithmetic as the substeps one after the other in exact arithmetic (the
    rounding differs in the last bits). Found by running the substeps of
    :func:`rk4_coefficients` on one input at a time set to 1, so the right-hand side
    stays written once (:func:`acceleration`). Without dry friction only: its
    direction and its stops are decided every step (:func:`coulomb_direction`,
    :func:`resolve_stops`).

    Parameters
    ----------
    alpha : ndarray, shape (n,), input units * s/rad
    inv_beta : ndarray, shape (n,), rad/(input units * s^2)
    h : float
        RK4 step, s.
    substeps : int
        Steps per sample.
    omega_rad_s : ndarray, shape (n,), optional
        Angular frequency of the sinusoid, rad/s; None: no P, Q.

    Returns
    -------
    dict
        ``A`` (1), ``B`` (s/beta), ``C`` (s), ``E`` (s^2/beta) and, with
        ``omega_rad_s``, ``P_w``, ``Q_w`` (s/beta) and ``P_t``, ``Q_t`` (s^2/beta) per
        unit amplitude; arrays of shape (n,).
    """
    k = rk4_coefficients(alpha, inv_beta, h)
    zero = np.zeros_like(k["W_w"])
    one = zero + 1.0

    def run(omega0, node_drive):
        omega, theta = omega0, zero
        for j in range(substeps):
            d0, dm, de = node_drive(j)
            theta = theta + k["T_w"] * omega + k["T_0"] * d0 + k["T_m"] * dm + k["T_e"] * de
            omega = k["W_w"] * omega + k["W_0"] * d0 + k["W_m"] * dm + k["W_e"] * de
        return omega, theta

    out = {}
    out["A"], out["C"] = run(one, lambda j: (zero, zero, zero))
    out["B"], out["E"] = run(zero, lambda j: (one, one, one))
    if omega_rad_s is not None:
        w = np.asarray(omega_rad_s, dtype=float)

        def nodes(trig):
            return lambda j: tuple(trig(w * tau) for tau in (j * h, (j + 0.5) * h, (j + 1) * h))

        out["P_w"], out["P_t"] = run(zero, nodes(np.cos))
        out["Q_w"], out["Q_t"] = run(zero, nodes(np.sin))
    return out


def coulomb_direction(theta_dot, drive, coulomb):
    """The direction s of the dry friction -F s over the next step, shape (n,).

    Moving: s = sgn(theta'). At rest (theta' exactly 0, where a stop leaves a
    plant): s = sgn(drive) when |drive| > F (it breaks away), else 0 -- it sticks,
    the friction balancing the drive. Arrays of shape (n,).

    Returns
    -------
    direction : ndarray of -1, 0, 1
    stuck : ndarray of int
        Indices of the plants at rest and held by the friction over the step.
    """
    direction = np.sign(theta_dot)
    rest = np.flatnonzero(direction == 0.0)
    if rest.size == 0:
        return direction, rest
    push = drive[rest]
    breaks = np.abs(push) > coulomb[rest]
    direction[rest] = np.where(breaks, np.sign(push), 0.0)
    return direction, rest[~breaks]


def _phi(x):
    """(1 - e^-x) / x, 1 at 0 (x >= 0): the velocity factor of a step from rest."""
    small = x < _PHI_SERIES_X
    safe = np.where(small, 1.0, x)
    return np.where(small, 1.0 - 0.5 * x, -np.expm1(-safe) / safe)


def _psi(x):
    """(x - 1 + e^-x) / x^2, 1/2 at 0 (x >= 0): the travel factor of a step from rest."""
    small = x < _PSI_SERIES_X
    safe = np.where(small, 1.0, x)
    series = 0.5 - x / 6.0 + x * x / 24.0 - x * x * x / 120.0
    return np.where(small, series, (safe + np.expm1(-safe)) / (safe * safe))


def stop_time_and_travel(theta_dot, rate, damping_per_s):
    """When and where theta'' = rate - k theta' brings theta' to 0 (exactly).

    theta'(t) = w_inf + (theta'_0 - w_inf) e^(-k t) with w_inf = rate / k; it
    reaches 0 at tau = ln(1 - k theta'_0 / rate) / k, having travelled
    theta'_0 tau phi(k tau) + rate tau^2 psi(k tau) (both continuous at k = 0:
    tau = -theta'_0 / rate, travel theta'_0 tau / 2). ``rate`` must oppose
    ``theta_dot`` (the step decelerates). Arrays of shape (m,).

    Returns
    -------
    tau : s
    travel : rad
    """
    y = -damping_per_s * theta_dot / rate  # >= 0 when the step decelerates
    ratio = np.where(np.abs(y) < _PHI_SERIES_X, 1.0 - 0.5 * y,
                     np.log1p(y) / np.where(y == 0.0, 1.0, y))
    tau = (-theta_dot / rate) * ratio
    x = damping_per_s * tau
    return tau, theta_dot * tau * _phi(x) + rate * tau * tau * _psi(x)


def resolve_stops(theta0, omega0, theta1, omega1, direction, stuck, drive, coulomb, alpha,
                  inv_beta, h):
    """Correct an RK4 step of the friction plants for sticking and for stopping in it.

    Over the step the friction was -F s with s from :func:`coulomb_direction`
    (``stuck``: its indices of the plants held at rest). A stuck plant stays where
    it was (theta' = 0). A plant whose velocity reached 0 inside the step
    (s theta'_1 <= 0) stopped: the stop is located exactly on the step's drive
    (``drive``, its mid-step value; exact when the drive is constant over the step,
    as a zero-order-held input with a constant or held random disturbance is), and
    there it sticks if |drive| <= F, else it slips the other way for the rest of the
    step (again exactly). Arrays of shape (n,); ``theta1`` and ``omega1`` are
    corrected in place and returned.
    """
    if stuck.size:
        theta1[stuck] = theta0[stuck]
        omega1[stuck] = 0.0
    stopped = np.flatnonzero(direction * omega1 <= 0.0)
    if stopped.size:
        stopped = stopped[direction[stopped] != 0.0]
    if stopped.size == 0:
        return theta1, omega1
    w0, s, f = omega0[stopped], direction[stopped], coulomb[stopped]
    dr, ib = drive[stopped], inv_beta[stopped]
    k = np.maximum(alpha[stopped] * ib, 0.0)
    rate = (dr - f * s) * ib  # theta'' at theta' = 0 while still slipping in s
    decelerates = rate * s < 0.0
    safe_rate = np.where(decelerates, rate, -s)
    tau, travel = stop_time_and_travel(w0, safe_rate, k)
    # a stop the mid-step drive does not explain (a sinusoid turning inside the
    # step): the step's end is the stop, the RK4 travel kept
    tau = np.where(decelerates, np.clip(tau, 0.0, h), h)
    th_stop = np.where(decelerates, theta0[stopped] + travel, theta1[stopped])
    # at the stop: stick, or slip the other way for the remaining h - tau
    s2 = np.where(np.abs(dr) > f, np.sign(dr), 0.0)
    rate2 = np.where(s2 != 0.0, (dr - f * s2) * ib, 0.0)  # stuck: the friction holds it
    rest = h - tau
    x = k * rest
    theta1[stopped] = th_stop + rate2 * rest * rest * _psi(x)
    omega1[stopped] = rate2 * rest * _phi(x)
    return theta1, omega1


@dataclass(frozen=True)
class PlantSet:
    """n plants with their disturbances, as arrays of shape (n,).

    Attributes
    ----------
    beta : ndarray, shape (n,), input units * s^2/rad
    alpha : ndarray, shape (n,), input units * s/rad
    kind : tuple of str, length n
        Disturbance kind of each plant (one of DISTURBANCE_KINDS).
    constant, sinusoid_amplitude, random_amplitude, coulomb_level : ndarray, shape (n,)
        Input units.
    opposing_amplitude : ndarray, shape (n,), optional
        D of the ``opposing`` adversary (d = -D sgn(u) on each sample's held input),
        input units; default 0 for every plant.
    sinusoid_frequency_hz : ndarray, shape (n,), Hz
    sinusoid_phase_rad : ndarray, shape (n,), rad
    seed : int
        Seed of the random disturbance.
    labels : sequence of str, length n
        Human-readable name of each plant (a tuple, or :class:`NumberedLabels`).
    constant_load : ndarray, shape (n,), optional
        Each plant's known-sign constant load L, input units (positive opposes
        positive motion); default 0 for every plant.
    """

    beta: np.ndarray
    alpha: np.ndarray
    kind: tuple[str, ...]
    constant: np.ndarray
    sinusoid_amplitude: np.ndarray
    sinusoid_frequency_hz: np.ndarray
    sinusoid_phase_rad: np.ndarray
    random_amplitude: np.ndarray
    coulomb_level: np.ndarray
    seed: int = 0
    labels: Sequence[str] = ()
    constant_load: np.ndarray | None = None
    opposing_amplitude: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = self.beta.shape[0]
        object.__setattr__(self, "opposing_amplitude", np.zeros(n) if self.opposing_amplitude
                           is None else np.asarray(self.opposing_amplitude, float).reshape(-1))
        if self.constant_load is None:
            object.__setattr__(self, "constant_load", np.zeros(n))
        else:
            object.__setattr__(self, "constant_load",
                               np.asarray(self.constant_load, dtype=float).reshape(-1))
        for name in (
            "alpha", "constant", "sinusoid_amplitude", "sinusoid_frequency_hz",
            "sinusoid_phase_rad", "random_amplitude", "coulomb_level", "constant_load",
            "opposing_amplitude",
        ):
            if getattr(self, name).shape != (n,):
                raise SpecError(f"plant set `{name}` must have shape ({n},)")
        if n < 1:
            raise SpecError("a plant set needs at least one plant")
        if np.any(~np.isfinite(self.beta)) or np.any(self.beta <= 0):
            raise SpecError("every plant's beta must be finite and > 0")
        for name in (
            "alpha", "constant", "sinusoid_amplitude", "sinusoid_frequency_hz",
            "sinusoid_phase_rad", "random_amplitude", "coulomb_level", "constant_load",
            "opposing_amplitude",
        ):
            # finite everywhere: the simulator skips sin(...) where the amplitude is 0,
            # which is exact only when sin(...) is a number
            if not np.all(np.isfinite(getattr(self, name))):
                raise SpecError(f"plant set `{name}` must be finite for every plant")
        if len(self.kind) != n:
            raise SpecError(f"plant set `kind` must have {n} entries")

    @property
    def size(self) -> int:
        return int(self.beta.shape[0])

    @property
    def has_opposing(self) -> bool:
        return bool(np.any(self.opposing_amplitude != 0))

    @property
    def has_random(self) -> bool:
        return bool(np.any(self.random_amplitude != 0))

    def time_part(self, t_s: float, xi: np.ndarray | None) -> np.ndarray:
        """The disturbance d(t) of every plant (constant, sinusoid, random), shape (n,).

        The dry friction is not part of it: it depends on the motion and, at rest, on
        the drive (:func:`coulomb_direction`); nor is the ``opposing`` adversary, which
        depends on the input.
        """
        d = self.constant + self.sinusoid_amplitude * np.sin(
            2.0 * math.pi * self.sinusoid_frequency_hz * t_s + self.sinusoid_phase_rad
        )
        if xi is not None:
            d = d + self.random_amplitude * xi
        return d

    @property
    def has_constant_load(self) -> bool:
        return bool(np.any(self.constant_load != 0))

    def describe(self, i: int) -> dict:
        """JSON-ready description of plant i's disturbance."""
        kind = self.kind[i]
        out: dict = {"kind": kind}
        if kind == "constant":
            out["value"] = float(self.constant[i])
        elif kind == "sinusoid":
            out["amplitude"] = float(self.sinusoid_amplitude[i])
            out["frequency_hz"] = float(self.sinusoid_frequency_hz[i])
            out["phase_rad"] = float(self.sinusoid_phase_rad[i])
        elif kind == "random":
            out["bound"] = float(self.random_amplitude[i])
            out["seed"] = self.seed
        elif kind == "coulomb":
            out["level"] = float(self.coulomb_level[i])
            out["model"] = "Coulomb friction with stiction"
        elif kind == "opposing":
            out["level"] = float(self.opposing_amplitude[i])
            out["model"] = "d = -level sgn(u), the held input of each sample"
        if self.constant_load[i] != 0:
            out["constant_load"] = float(self.constant_load[i])
        return out

    def subset(self, index) -> PlantSet:
        """Plants ``index`` (array of ints) as a new set (same seed)."""
        idx = np.atleast_1d(np.asarray(index))
        pick = lambda a: np.asarray(a)[idx]  # noqa: E731
        return PlantSet(
            beta=pick(self.beta), alpha=pick(self.alpha),
            kind=tuple(self.kind[i] for i in idx),
            constant=pick(self.constant), sinusoid_amplitude=pick(self.sinusoid_amplitude),
            sinusoid_frequency_hz=pick(self.sinusoid_frequency_hz),
            sinusoid_phase_rad=pick(self.sinusoid_phase_rad),
            random_amplitude=pick(self.random_amplitude), coulomb_level=pick(self.coulomb_level),
            seed=self.seed,
            labels=tuple(self.labels[i] for i in idx) if self.labels else (),
            constant_load=pick(self.constant_load),
            opposing_amplitude=pick(self.opposing_amplitude),
        )


def _disturbance_columns(kinds, levels, frequencies_hz) -> dict:
    """The disturbance columns of plants of ``kinds`` at ``levels`` (arrays, shape (n,)).

    constant: d = level; sinusoid: level sin(2 pi f t) at ``frequencies_hz``; random,
    coulomb and opposing: |level|; none: nothing. Unknown kinds: SpecError.
    """
    kind = np.asarray(kinds, dtype=object).reshape(-1)
    level = np.asarray(levels, dtype=float).reshape(-1)
    unknown = sorted(set(kind.tolist()) - set(ALL_DISTURBANCE_KINDS))
    if unknown:
        valid = ", ".join(ALL_DISTURBANCE_KINDS)
        raise SpecError(f"`disturbance` ({unknown[0]!r}) must be one of: {valid}")

    def where(name, value):
        return np.where(kind == name, value, 0.0)

    return dict(constant=where("constant", level), amp=where("sinusoid", level),
                freq=where("sinusoid", np.asarray(frequencies_hz, dtype=float)),
                rnd=where("random", np.abs(level)), coul=where("coulomb", np.abs(level)),
                opp=where("opposing", np.abs(level)))


def make_plants(
    beta, alpha, kinds, levels, frequencies_hz=None, phases_rad=None, seed: int = 0, labels=(),
    friction=None, constant_load=None,
) -> PlantSet:
    """Build a PlantSet from per-plant lists (beta, alpha, disturbance kind and level).

    ``friction`` (optional, per plant, input units) is the plant's own dry friction
    f_c sgn(theta') (issue 10), simulated with stiction as the Coulomb disturbance
    is: it is added to ``coulomb_level``. ``constant_load``
    (optional, per plant, input units) is its known constant load L.
    """
    n = len(beta)
    frequencies_hz = [VERTEX_SINUSOID_HZ] * n if frequencies_hz is None else frequencies_hz
    phases_rad = [0.0] * n if phases_rad is None else phases_rad
    if not (len(kinds) == len(levels) == len(frequencies_hz) == n):
        raise SpecError(f"plant lists must have {n} entries each (kinds, levels, frequencies)")
    columns = _disturbance_columns(kinds, levels, frequencies_hz)
    col = columns.__getitem__
    coulomb = col("coul")
    if friction is not None:
        coulomb = coulomb + np.asarray(friction, dtype=float)
    return PlantSet(
        beta=np.asarray(beta, dtype=float), alpha=np.asarray(alpha, dtype=float),
        kind=tuple(kinds), constant=col("constant"), sinusoid_amplitude=col("amp"),
        sinusoid_frequency_hz=col("freq"), sinusoid_phase_rad=np.asarray(phases_rad, float),
        random_amplitude=col("rnd"), coulomb_level=coulomb, seed=seed,
        labels=tuple(labels) if labels else tuple(f"plant {i}" for i in range(n)),
        constant_load=None if constant_load is None else np.asarray(constant_load, float),
        opposing_amplitude=col("opp"),
    )


def nominal_plants(
    problem: Problem,
    disturbance: str = "none",
    beta: float | None = None,
    alpha: float | None = None,
    seed: int = 0,
) -> PlantSet:
    """One plant: the box centre (beta_hat, alpha_hat) unless beta/alpha are given.

    ``disturbance`` is one of DISTURBANCE_KINDS at level D (constant: +D). The
    plant's dry friction and constant load are the centres of the box's intervals.
    """
    p = problem.plant
    b = p.beta_nominal if beta is None else beta
    a = p.alpha_nominal if alpha is None else alpha
    label = "nominal" if beta is None and alpha is None else f"beta={b:g}, alpha={a:g}"
    friction = load = None
    if p.coulomb_max:  # the box's centre friction (issue 10)
        label += f", f_c={p.coulomb_nominal:g}"
        friction = [p.coulomb_nominal]
    if p.has_constant_load:
        label += f", L={p.constant_load_nominal:g}"
        load = [p.constant_load_nominal]
    return make_plants([b], [a], [disturbance], [p.disturbance_max], seed=seed,
                       labels=[f"{label}, d: {disturbance}"], friction=friction,
                       constant_load=load)


#: The disturbance cases of the vertex set: (label, kind, sign of the level).
VERTEX_CASES = (
    ("none", "none", 0.0),
    ("+D", "constant", 1.0),
    ("-D", "constant", -1.0),
    ("D sin(2 pi 5 Hz t)", "sinusoid", 1.0),
    ("random |d|<=D", "random", 1.0),
    ("Coulomb D", "coulomb", 1.0),
)


def _interval_ends(low: float, high: float, names: tuple[str, str]):
    """(value, label) at both ends of [low, high]; one value when degenerate."""
    if low == high:
        return [(high, "")]
    return [(low, f", {names[0]}"), (high, f", {names[1]}")]


def vertex_plants(problem: Problem, seed: int = 0) -> PlantSet:
    """The 4 vertices of the box x the 6 disturbance cases of VERTEX_CASES (24 plants).

    With dry friction each vertex also takes f_c at both ends of [coulomb_min,
    coulomb_max], and with a constant load L at both ends of [constant_load_min,
    constant_load_max] (x 2 each; one value when an interval is degenerate).
    """
    p = problem.plant
    loads = _interval_ends(p.constant_load_min, p.constant_load_max,
                           ("constant_load_min", "constant_load_max"))
    # With dry friction (issue 10) each vertex also takes f_c at both ends of
    # [coulomb_min, coulomb_max] (48 plants; 24 when the interval is one value).
    if p.coulomb_max == 0.0:
        frictions = [None]
    elif p.coulomb_min == p.coulomb_max:
        frictions = [p.coulomb_max]
    else:
        frictions = [p.coulomb_min, p.coulomb_max]
    beta, alpha, kinds, levels, labels, friction, load = [], [], [], [], [], [], []
    for b, a in p.vertices():
        bname = "beta_min" if b == p.beta_min else "beta_max"
        aname = "alpha_min" if a == p.alpha_min else "alpha_max"
        for f_c in frictions:
            fname = "" if f_c is None else (
                ", coulomb_min" if f_c == p.coulomb_min else ", coulomb_max")
            for l_value, lname in loads:
                for label, kind, sign in VERTEX_CASES:
                    beta.append(b)
                    alpha.append(a)
                    kinds.append(kind)
                    levels.append(sign * p.disturbance_max)
                    labels.append(f"{bname}, {aname}{fname}{lname}, d: {label}")
                    friction.append(0.0 if f_c is None else f_c)
                    load.append(l_value)
    return make_plants(beta, alpha, kinds, levels, seed=seed, labels=labels,
                       friction=None if frictions == [None] else friction,
                       constant_load=load if p.has_constant_load else None)


def monte_carlo_plants(problem: Problem, n: int, seed: int = 0) -> PlantSet:
    """n plants drawn uniformly in the box, each with a random disturbance kind.

    beta, alpha uniform in their intervals; kind uniform over DISTURBANCE_KINDS;
    level uniform in [0, D] (constant: random sign); sinusoid frequency uniform in
    MONTE_CARLO_FREQUENCY_BAND_HZ and phase in [0, 2 pi); the dry friction and the
    constant load uniform in their intervals (drawn last, in that order, so that a
    box without them draws the same plants). Seeded: the same (n, seed) always
    gives the same plants.
    """
    if int(n) != n or n < 1:
        raise SpecError(f"`n` ({n!r}) must be a whole number >= 1")
    n = int(n)
    p = problem.plant
    rng = np.random.default_rng(seed)
    beta = rng.uniform(p.beta_min, p.beta_max, n)
    alpha = rng.uniform(p.alpha_min, p.alpha_max, n)
    kind = rng.integers(0, len(DISTURBANCE_KINDS), n)
    levels = rng.uniform(0.0, p.disturbance_max, n) * rng.choice([-1.0, 1.0], n)
    freqs = rng.uniform(*MONTE_CARLO_FREQUENCY_BAND_HZ, n)
    phases = rng.uniform(0.0, 2.0 * math.pi, n)
    # the columns make_plants builds (_disturbance_columns), drawn here
    is_kind = {name: kind == i for i, name in enumerate(DISTURBANCE_KINDS)}
    zero = np.zeros(n)
    return PlantSet(
        beta=beta, alpha=alpha, kind=tuple(DISTURBANCE_KINDS[i] for i in kind.tolist()),
        constant=np.where(is_kind["constant"], levels, zero),
        sinusoid_amplitude=np.where(is_kind["sinusoid"], levels, zero),
        sinusoid_frequency_hz=np.where(is_kind["sinusoid"], freqs, zero),
        sinusoid_phase_rad=phases,
        random_amplitude=np.where(is_kind["random"], np.abs(levels), zero),
        # + the plant's own dry friction (issue 10), uniform in its interval, drawn
        # after everything else so that a box without friction draws the same plants
        coulomb_level=np.where(is_kind["coulomb"], np.abs(levels), zero) + (
            rng.uniform(p.coulomb_min, p.coulomb_max, n) if p.coulomb_max else 0.0),
        # seed + 1: the disturbance stream is not the stream that drew the plants.
        seed=seed + 1,
        labels=NumberedLabels("MC ", n),
        constant_load=(rng.uniform(p.constant_load_min, p.constant_load_max, n)
                       if p.has_constant_load else None),
    )


class NumberedLabels(Sequence):
    """The labels "<prefix>0", "<prefix>1", ... made when asked (a million plants need no
    million strings)."""

    def __init__(self, prefix: str, n: int) -> None:
        self.prefix, self.n = prefix, int(n)

    def __len__(self) -> int:
        return self.n

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self.n))]
        i = int(i)
        if i < 0:
            i += self.n
        if not 0 <= i < self.n:
            raise IndexError(i)
        return f"{self.prefix}{i}"

    def __eq__(self, other) -> bool:
        return tuple(self) == tuple(other) if isinstance(other, Sequence) else NotImplemented

    def __hash__(self) -> int:
        return hash((self.prefix, self.n))


PLANT_SETS = ("nominal", "vertices", "monte-carlo")
