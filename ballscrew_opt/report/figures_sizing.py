"""Sizing figures (matplotlib imported lazily, Agg backend; figures returned)."""

from __future__ import annotations

import numpy as np


def lead_sweep_figure(curves, required_time_s: float, title: str = "",
                      marks: dict | None = None):
    """Worst-case robust move time against lead, one curve per motor.

    Parameters
    ----------
    curves : list of (label, leads_m, times_s)
        ``leads_m`` and ``times_s`` are arrays of the same shape (n,), m and s.
    required_time_s : float
        Drawn as a horizontal line.
    title : str
    marks : dict, optional
        ``{"motor": str, "catalogue": (lead_m, time_s), "optimum": (lead_m, time_s)}``:
        the best candidate's catalogue lead and the lead that minimises its time,
        drawn as points (from ``SizingResult.to_dict()["design"]["optimal_lead"]``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.5), constrained_layout=True)
    ax = fig.add_subplot(1, 1, 1)
    for label, leads, times in curves:
        times = np.asarray(times, dtype=float)
        shown = np.where(np.isfinite(times), times, np.nan)
        ax.plot(np.asarray(leads) * 1e3, shown, label=label)
    ax.axhline(required_time_s, color="k", linestyle="--", linewidth=1, label="required time")
    marks = marks or {}
    motor = marks.get("motor", "best candidate")
    if "catalogue" in marks:
        lead, time = marks["catalogue"]
        ax.plot([lead * 1e3], [time], "o", mfc="none", mec="k", ms=9, mew=1.5,
                label=f"{motor}: catalogue lead {lead * 1e3:g} mm, {time:.4f} s")
    if "optimum" in marks:
        lead, time = marks["optimum"]
        ax.plot([lead * 1e3], [time], "*", color="r", ms=12,
                label=f"{motor}: optimal lead {lead * 1e3:.2f} mm, {time:.4f} s")
    ax.set_xlabel("lead (mm/rev)")
    ax.set_ylabel("worst-case robust move time (s)")
    ax.set_xscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or "Worst-case move time against lead (feasible motors)")
    return fig
