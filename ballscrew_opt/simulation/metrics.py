"""Metrics of closed-loop runs, computed on sampled signals (vectorised over runs).

Signals have shape (n_t,) or (n_t, n) (time first); every metric returns one
value per run, shape (n,) (a float for 1-D input). A metric that does not exist
is NaN: a run that never arrives has arrival time NaN, one that is outside the
tolerance at the end of the horizon has settling time NaN ("never settles").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ballscrew_opt.errors import SpecError


def tolerance_from_counts(counts: float, encoder_counts_per_rev: float | None) -> float:
    """``counts`` encoder counts in rad; SpecError when the rig gives no encoder."""
    if encoder_counts_per_rev is None:
        raise SpecError(
            "a tolerance in encoder counts needs `rig.encoder_counts_per_rev`; "
            "give `tolerance_rad` instead"
        )
    return counts * 2.0 * math.pi / encoder_counts_per_rev


def _check_tolerance(tolerance_rad: float) -> None:
    if not (math.isfinite(tolerance_rad) and tolerance_rad > 0):
        raise SpecError(f"`tolerance_rad` ({tolerance_rad!r}) must be a finite number > 0")


def _as_2d(x) -> tuple[np.ndarray, bool]:
    x = np.asarray(x, dtype=float)
    return (x[:, None], True) if x.ndim == 1 else (x, False)


def _out(values: np.ndarray, squeeze: bool):
    return float(values[0]) if squeeze else values


def arrival_time_s(t_s, theta_rad, target_rad: float, tolerance_rad: float):
    """First sample time with |theta - r| <= tol, s (NaN if never)."""
    _check_tolerance(tolerance_rad)
    theta, squeeze = _as_2d(theta_rad)
    t = np.asarray(t_s, dtype=float)
    inside = np.abs(theta - target_rad) <= tolerance_rad
    first = np.argmax(inside, axis=0)
    values = np.where(inside.any(axis=0), t[first], np.nan)
    return _out(values, squeeze)


def settling_time_s(t_s, theta_rad, target_rad: float, tolerance_rad: float):
    """Time from which |theta - r| <= tol until the end, s (NaN: never settles).

    0 when the run is inside the tolerance at every sample.
    """
    _check_tolerance(tolerance_rad)
    theta, squeeze = _as_2d(theta_rad)
    t = np.asarray(t_s, dtype=float)
    # `not <=` rather than `>`: a diverged (NaN) sample is outside, never settled
    outside = ~(np.abs(theta - target_rad) <= tolerance_rad)
    n_t = theta.shape[0]
    last_out = n_t - 1 - np.argmax(outside[::-1], axis=0)  # last index outside
    any_out = outside.any(axis=0)
    values = np.where(~any_out, t[0], t[np.minimum(last_out + 1, n_t - 1)])
    values = np.where(any_out & (last_out == n_t - 1), np.nan, values)
    return _out(values, squeeze)


def overshoot_rad(theta_rad, target_rad: float):
    """Largest travel past r in the direction of the move, rad (>= 0)."""
    theta, squeeze = _as_2d(theta_rad)
    direction = 1.0 if target_rad >= 0 else -1.0
    values = np.maximum(np.max(direction * (theta - target_rad), axis=0), 0.0)
    return _out(values, squeeze)


def final_error_rad(theta_rad, target_rad: float):
    """theta - r at the last sample, rad (signed)."""
    theta, squeeze = _as_2d(theta_rad)
    return _out(theta[-1] - target_rad, squeeze)


def max_abs(u):
    """Largest |u| over the run."""
    x, squeeze = _as_2d(u)
    # a diverged run has NaN or inf samples: report inf, never a finite number
    magnitude = np.where(np.isfinite(x), np.abs(x), np.inf)
    return _out(np.max(magnitude, axis=0), squeeze)


def saturated_fraction(u_requested, u_min: float, u_max: float):
    """Fraction of samples whose request lies outside [u_min, u_max]."""
    x, squeeze = _as_2d(u_requested)
    return _out(np.mean((x > u_max) | (x < u_min), axis=0), squeeze)


def total_variation(u):
    """sum_k |u_{k+1} - u_k|, input units: the chattering of the input."""
    x, squeeze = _as_2d(u)
    return _out(np.sum(np.abs(np.diff(x, axis=0)), axis=0), squeeze)


@dataclass(frozen=True)
class RunMetrics:
    """Per-run metrics of a batch, arrays of shape (n,)."""

    tolerance_rad: float
    arrival_time_s: np.ndarray
    settling_time_s: np.ndarray
    overshoot_rad: np.ndarray
    final_error_rad: np.ndarray
    max_abs_u_requested: np.ndarray
    max_abs_u_applied: np.ndarray
    saturated_fraction: np.ndarray
    total_variation_u: np.ndarray

    @property
    def size(self) -> int:
        return int(self.arrival_time_s.shape[0])


def compute_metrics(result, tolerance_rad: float) -> RunMetrics:
    """All metrics of a :class:`~ballscrew_opt.simulation.batch.BatchResult`."""
    r = result.controller.target_rad
    t, theta = result.t_s, result.theta_rad
    c = result.controller
    return RunMetrics(
        tolerance_rad=tolerance_rad,
        arrival_time_s=arrival_time_s(t, theta, r, tolerance_rad),
        settling_time_s=settling_time_s(t, theta, r, tolerance_rad),
        overshoot_rad=overshoot_rad(theta, r),
        final_error_rad=final_error_rad(theta, r),
        max_abs_u_requested=max_abs(result.u_requested),
        max_abs_u_applied=max_abs(result.u_applied),
        saturated_fraction=saturated_fraction(result.u_requested, c.u_min, c.u_max),
        total_variation_u=total_variation(result.u_applied),
    )


class MetricsAccumulator:
    """The metrics of :func:`compute_metrics`, fed block by block (bounded memory).

    The simulator feeds each chunk of plants its sample blocks in time order
    through :meth:`chunk`; every metric is the same operation on the same numbers
    as the whole-history functions above (tested to be equal bit for bit), so a
    run of any length needs memory for one block only.

    Parameters
    ----------
    n : int
        Plants.
    target_rad, tolerance_rad : float
        r and the band, rad.
    u_min, u_max : float
        Input limits (saturated fraction).
    sample_time_s : float
        Ts; instant k is at k Ts.
    """

    def __init__(self, n: int, target_rad: float, tolerance_rad: float, u_min: float,
                 u_max: float, sample_time_s: float) -> None:
        _check_tolerance(tolerance_rad)
        self.n, self.target_rad, self.tolerance_rad = n, target_rad, tolerance_rad
        self.u_min, self.u_max, self.sample_time_s = u_min, u_max, sample_time_s
        self.first_in = np.full(n, -1, dtype=np.int64)
        self.last_out = np.full(n, -1, dtype=np.int64)
        self.overshoot = np.full(n, -np.inf)
        self.final_error = np.full(n, np.nan)
        self.max_req = np.full(n, -np.inf)
        self.max_app = np.full(n, -np.inf)
        self.n_saturated = np.zeros(n, dtype=np.int64)
        self.total_variation = np.zeros(n)
        self.n_instants = 0
        self.n_inputs = 0
        self._fixed: RunMetrics | None = None

    def chunk(self, index: np.ndarray) -> _ChunkMetrics:
        """An accumulator for plants ``index`` (columns of the blocks, in that order)."""
        return _ChunkMetrics(self, np.asarray(index))

    def set_result(self, metrics: RunMetrics) -> None:
        """Use metrics computed elsewhere from whole histories (the single-plant path)."""
        self._fixed = metrics

    def result(self) -> RunMetrics:
        """The metrics of every plant, as :func:`compute_metrics` gives them."""
        if self._fixed is not None:
            return self._fixed
        ts = self.sample_time_s
        last = self.n_instants - 1
        arrival = np.where(self.first_in >= 0, self.first_in * ts, np.nan)
        any_out = self.last_out >= 0
        settling = np.where(any_out, np.minimum(self.last_out + 1, last) * ts, 0.0 * ts)
        settling = np.where(any_out & (self.last_out == last), np.nan, settling)
        return RunMetrics(
            tolerance_rad=self.tolerance_rad,
            arrival_time_s=arrival,
            settling_time_s=settling,
            overshoot_rad=np.maximum(self.overshoot, 0.0),
            final_error_rad=self.final_error,
            max_abs_u_requested=self.max_req,
            max_abs_u_applied=self.max_app,
            saturated_fraction=self.n_saturated / self.n_inputs,
            total_variation_u=self.total_variation,
        )


class _ChunkMetrics:
    """Running metrics of one chunk of plants; :meth:`finish` writes them back."""

    def __init__(self, parent: MetricsAccumulator, index: np.ndarray) -> None:
        self.parent, self.index = parent, index
        n = index.size
        self.direction = 1.0 if parent.target_rad >= 0 else -1.0
        self.first_in = np.full(n, -1, dtype=np.int64)
        self.last_out = np.full(n, -1, dtype=np.int64)
        self.overshoot = np.full(n, -np.inf)
        self.final_error = np.full(n, np.nan)
        self.max_req = np.full(n, -np.inf)
        self.max_app = np.full(n, -np.inf)
        self.n_saturated = np.zeros(n, dtype=np.int64)
        self.total_variation = np.zeros(n)
        self.last_u: np.ndarray | None = None
        self.k_next = 0
        self.n_inputs = 0
        self._buffers: dict = {}

    def _buffer(self, name: str, shape: tuple, dtype=float) -> np.ndarray:
        buf = self._buffers.get(name)
        if buf is None or buf.shape[0] < shape[0]:
            buf = self._buffers[name] = np.empty(shape, dtype=dtype)
        return buf[:shape[0]]

    def add_theta(self, theta_rad: np.ndarray) -> None:
        """Positions at the next instants, shape (m, n_chunk)."""
        p = self.parent
        m = theta_rad.shape[0]
        error = np.subtract(theta_rad, p.target_rad, out=self._buffer("e", theta_rad.shape))
        # max of direction * error: max(e), or -min(e) (negation is exact)
        peak = np.max(error, axis=0) if self.direction > 0 else -np.min(error, axis=0)
        np.maximum(self.overshoot, peak, out=self.overshoot)
        self.final_error = error[-1].copy()
        np.abs(error, out=error)
        inside = np.less_equal(error, p.tolerance_rad, out=self._buffer("in", error.shape, bool))
        new = (self.first_in < 0) & inside.any(axis=0)
        if new.any():
            self.first_in[new] = self.k_next + np.argmax(inside, axis=0)[new]
        outside = np.logical_not(inside, out=inside)  # a NaN sample is outside
        seen = outside.any(axis=0)
        if seen.any():
            last = m - 1 - np.argmax(outside[::-1], axis=0)
            self.last_out[seen] = self.k_next + last[seen]
        self.k_next += m

    def add_u(self, u_requested: np.ndarray, u_applied: np.ndarray) -> None:
        """Inputs of the next samples, shape (m, n_chunk) each."""
        p = self.parent
        m = u_requested.shape[0]
        magnitude = self._buffer("abs", u_requested.shape)
        for x, best in ((u_requested, self.max_req), (u_applied, self.max_app)):
            np.abs(x, out=magnitude)  # NaN propagates through max; inf at the end
            np.maximum(best, np.max(magnitude, axis=0), out=best)
        high = np.greater(u_requested, p.u_max, out=self._buffer("hi", u_requested.shape, bool))
        low = np.less(u_requested, p.u_min, out=self._buffer("lo", u_requested.shape, bool))
        np.logical_or(high, low, out=high)
        self.n_saturated += np.count_nonzero(high, axis=0)
        # |u_k - u_{k-1}| summed row after row: the order of numpy's sum over axis 0
        # of the whole history (for several plants)
        tv = self.total_variation
        steps = magnitude[:m]
        if self.last_u is not None:
            np.subtract(u_applied[0], self.last_u, out=steps[0])
        np.subtract(u_applied[1:], u_applied[:-1], out=steps[1:])
        np.abs(steps, out=steps)
        for row in steps if self.last_u is not None else steps[1:]:
            np.add(tv, row, out=tv)
        self.last_u = u_applied[-1].copy()
        self.n_inputs += m

    def finish(self) -> None:
        p, i = self.parent, self.index
        p.first_in[i], p.last_out[i] = self.first_in, self.last_out
        p.overshoot[i], p.final_error[i] = self.overshoot, self.final_error
        # a NaN input anywhere is reported as inf, as max_abs does
        p.max_req[i] = np.where(np.isnan(self.max_req), np.inf, self.max_req)
        p.max_app[i] = np.where(np.isnan(self.max_app), np.inf, self.max_app)
        p.n_saturated[i], p.total_variation[i] = self.n_saturated, self.total_variation
        p.n_instants, p.n_inputs = self.k_next, self.n_inputs


#: Metrics summarised, and whether larger is worse.
SUMMARY_METRICS = (
    "arrival_time_s",
    "settling_time_s",
    "overshoot_rad",
    "abs_final_error_rad",
    "max_abs_u_requested",
    "max_abs_u_applied",
    "saturated_fraction",
    "total_variation_u",
)


def summarise(metrics: RunMetrics) -> dict:
    """Worst, median and best of each metric over the runs.

    A missing value (never arrives, never settles) counts as +inf, the worst;
    a statistic that lands on one is reported as None with ``never`` counts.
    """
    out: dict = {"n_runs": metrics.size, "tolerance_rad": metrics.tolerance_rad}
    for name in SUMMARY_METRICS:
        if name == "abs_final_error_rad":
            values = np.abs(metrics.final_error_rad)
        else:
            values = getattr(metrics, name)
        ordered = np.sort(np.where(np.isnan(values), np.inf, values))
        stats = {
            "worst": ordered[-1],
            "median": float(np.median(ordered)) if np.isfinite(np.median(ordered)) else np.inf,
            "best": ordered[0],
        }
        out[name] = {k: (float(v) if np.isfinite(v) else None) for k, v in stats.items()}
        out[name]["never"] = int(np.sum(np.isnan(values)))
    return out
