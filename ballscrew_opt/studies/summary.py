"""Aggregates of a study's results over its plants: the numbers `bsopt adapt` shows.

The command line formats; it derives no number (issue 17, item 7). What it prints
about an adapt run beyond ``AdaptResult.to_dict()`` -- per move: containment,
settling, largest input, widths of the boxes planned on -- is computed here, and
:func:`ballscrew_opt.api.adapt` returns it beside the result (:class:`AdaptReport`).
Values already in ``AdaptResult.summary()`` (the JSON's ``summary``) are taken
from there, not computed twice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - types only
    from ballscrew_opt.spec import Problem
    from ballscrew_opt.studies.adapt import AdaptResult


@dataclass(frozen=True)
class AdaptMoves:
    """Per-move aggregates of an adapt run over its plants.

    Attributes (shape (K,) unless said; K moves, n plants)
    ----------
    mean_planned_t_f_s : ndarray
        Mean planned duration, s.
    time_saved_percent : ndarray
        Of the fixed robust plan, by the mean planned duration (> 0: faster).
    mean_above_own_optimum_percent, max_above_own_optimum_percent : ndarray
        Planned duration above each plant's own robust optimum, % (mean, largest).
    true_plant_inside_percent : ndarray
        Plants whose true (beta, alpha) -- and f_c, with dry friction -- lay in the
        box planned on, %.
    never_settled : ndarray of int
        Plants that did not settle within the horizon.
    worst_settling_s : ndarray
        Largest settling time of the plants that settled, s (NaN: none settled).
    max_abs_input : ndarray
        Largest |u| requested over the plants.
    beta_box_percent, alpha_box_percent : ndarray, shape (K, n)
        Width of the box each plant's move was planned on, % of the prior's width
        (NaN when the prior has no width in that parameter).
    mean_coulomb_width : ndarray or None
        Mean width of the dry-friction interval planned on, input units (None: the
        problem has no dry friction).
    """

    mean_planned_t_f_s: np.ndarray
    time_saved_percent: np.ndarray
    mean_above_own_optimum_percent: np.ndarray
    max_above_own_optimum_percent: np.ndarray
    true_plant_inside_percent: np.ndarray
    never_settled: np.ndarray
    worst_settling_s: np.ndarray
    max_abs_input: np.ndarray
    beta_box_percent: np.ndarray = field(repr=False)
    alpha_box_percent: np.ndarray = field(repr=False)
    mean_coulomb_width: np.ndarray | None = None

    def to_dict(self) -> dict:
        """JSON-ready lists (NaN stays NaN; :func:`ballscrew_opt.jsonout.dumps` writes null)."""
        out = {name: getattr(self, name).tolist() for name in (
            "mean_planned_t_f_s", "time_saved_percent", "mean_above_own_optimum_percent",
            "max_above_own_optimum_percent", "true_plant_inside_percent", "never_settled",
            "worst_settling_s", "max_abs_input", "beta_box_percent", "alpha_box_percent")}
        out["mean_coulomb_width"] = (None if self.mean_coulomb_width is None
                                     else self.mean_coulomb_width.tolist())
        return out


def _width_percent(low: np.ndarray, high: np.ndarray, prior_low: float,
                   prior_high: float) -> np.ndarray:
    if not prior_high > prior_low:
        return np.full(low.shape, math.nan)
    return 100.0 * (high - low) / (prior_high - prior_low)


def adapt_moves(result: AdaptResult) -> AdaptMoves:
    """The per-move aggregates of ``result`` over its plants (:class:`AdaptMoves`)."""
    summary = result.summary()
    settle = result.settling_time_s
    finite = np.isfinite(settle)
    any_settled = finite.any(axis=1)
    worst = np.where(any_settled, np.max(np.where(finite, settle, -np.inf), axis=1), math.nan)
    b0, b1, a0, a1 = result.prior
    boxes = result.boxes
    coulomb = None
    if result.coulomb_boxes is not None:
        coulomb = np.mean(result.coulomb_boxes[..., 1] - result.coulomb_boxes[..., 0], axis=1)
    return AdaptMoves(
        mean_planned_t_f_s=np.asarray(summary["mean_planned_t_f_s"]),
        time_saved_percent=np.asarray(summary["mean_time_saved_percent"]),
        mean_above_own_optimum_percent=np.asarray(summary["mean_above_own_optimum_percent"]),
        max_above_own_optimum_percent=np.asarray(summary["max_above_own_optimum_percent"]),
        true_plant_inside_percent=100.0 * np.mean(result.true_plant_inside, axis=1),
        never_settled=np.sum(~finite, axis=1),
        worst_settling_s=worst,
        max_abs_input=np.max(result.max_abs_input, axis=1),
        beta_box_percent=_width_percent(boxes[..., 0], boxes[..., 1], b0, b1),
        alpha_box_percent=_width_percent(boxes[..., 2], boxes[..., 3], a0, a1),
        mean_coulomb_width=coulomb,
    )


@dataclass(frozen=True)
class AdaptReport:
    """An adapt run (:func:`ballscrew_opt.api.adapt`): the result and its aggregates.

    Attributes
    ----------
    result : AdaptResult
        Per move and plant (``ballscrew_opt.studies.adapt``).
    moves : AdaptMoves
        Per-move aggregates over the plants.
    inconsistent_logs : int
        Move logs no plant under the assumptions explains (their prior boxes were kept).
    disturbance_bound : float
        The bound on |d| the identification assumed, input units: D, or D + the dry
        friction's ``coulomb_max`` when friction was counted in d (``friction="in-d"``).
    """

    result: AdaptResult = field(repr=False)
    moves: AdaptMoves
    inconsistent_logs: int
    disturbance_bound: float

    def to_dict(self) -> dict:
        """The ``bsopt adapt --json`` object (``AdaptResult.to_dict()``)."""
        return self.result.to_dict()


def adapt_report(problem: Problem, result: AdaptResult) -> AdaptReport:
    """``result`` with its aggregates (:class:`AdaptReport`)."""
    plant = problem.plant
    bound = plant.disturbance_max
    if result.friction is not None and result.friction != "separate":
        bound = plant.disturbance_max + plant.coulomb_max
    return AdaptReport(result=result, moves=adapt_moves(result),
                       inconsistent_logs=int(result.summary()["inconsistent_logs"]),
                       disturbance_bound=float(bound))
