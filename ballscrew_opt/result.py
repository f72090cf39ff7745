"""The result every planner returns (scipy's OptimizeResult, made frozen)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ballscrew_opt.errors import InfeasibleError, SolverError
from ballscrew_opt.trajectory import Trajectory

STATUS_OPTIMAL = "optimal"
STATUS_INFEASIBLE = "infeasible"
STATUS_SOLVER_FAILURE = "solver_failure"


@dataclass(frozen=True)
class PlanResult:
    """Outcome of one planner on one problem.

    Attributes
    ----------
    method : str
        Registered planner name ("exact", "casadi", "convex", ...).
    status : str
        ``"optimal"``, ``"infeasible"`` (``message`` says why) or ``"solver_failure"``.
    message : str
    distance_rad : float
        Signed move r, rad.
    t_f_s : float
        Arrival time of the plan, s (NaN unless optimal).
    trajectory : Trajectory or None
        The plan, ready for a controller (None unless optimal).
    solve_time_s : float
        Wall time of the solve, s.
    details : dict
        Method-specific numbers, with units in their keys.
    """

    method: str
    status: str
    message: str
    distance_rad: float
    t_f_s: float = math.nan
    trajectory: Trajectory | None = None
    solve_time_s: float = math.nan
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == STATUS_OPTIMAL

    def require(self) -> PlanResult:
        """Return self if optimal; else raise InfeasibleError or SolverError."""
        if self.status == STATUS_INFEASIBLE:
            raise InfeasibleError(f"{self.method}: {self.message}")
        if self.status != STATUS_OPTIMAL:
            raise SolverError(f"{self.method}: {self.message}")
        return self

    def to_dict(self) -> dict[str, Any]:
        out = {
            "method": self.method,
            "status": self.status,
            "message": self.message,
            "t_f_s": self.t_f_s,
            "solve_time_s": self.solve_time_s,
        }
        out.update(self.details)
        return out
