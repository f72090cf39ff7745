"""Figure of `bsopt adapt` (issue 14): the box shrinking move by move, planned times.

Input: :meth:`ballscrew_opt.studies.adapt.AdaptResult.figure_data`
(plain lists), so the report can draw it from ``report.json`` too. matplotlib
is imported inside the function; the figure is returned.
"""

from __future__ import annotations


def adaptive_figure(data: dict):
    """Left: the prior box, the polygon and box after each move, the true plant.
    Middle: a zoom onto the sets after move 1 on (its own panel with its own axis
    labels, beside the prior's: an inset inside the prior's panel covered its tick
    labels and the true plant); the zoomed region is outlined on the left panel.
    Right: planned t_f per move against the plant's own robust optimum and the
    fixed robust plan.

    Parameters
    ----------
    data : dict
        ``prior`` (beta_min, beta_max, alpha_min, alpha_max), ``boxes`` (K x 4,
        the box each move was planned on), ``polygons`` (K vertex lists, the set
        after each move), ``planned_t_f_s`` (K), ``own_optimum_s``,
        ``fixed_robust_t_f_s``, ``true`` (beta, alpha), ``label``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon as Patch
    from matplotlib.patches import Rectangle

    polys = [poly for poly in data["polygons"] if poly]
    if polys:
        fig = Figure(figsize=(14, 4.4), layout="constrained")
        ax, zoom, bx = fig.subplots(1, 3, width_ratios=[1.0, 0.85, 1.0])
    else:
        fig = Figure(figsize=(10, 4.2), layout="constrained")
        (ax, bx), zoom = fig.subplots(1, 2), None
    b0, b1, a0, a1 = data["prior"]
    ax.add_patch(Rectangle((b0, a0), b1 - b0, a1 - a0, fill=False, color="0.5", lw=1.5,
                           label="prior box"))
    moves = len(data["planned_t_f_s"])
    cmap = matplotlib.colormaps["viridis"]
    for k, poly in enumerate(data["polygons"]):
        colour = cmap(k / max(1, moves - 1))
        if poly:
            ax.add_patch(Patch(poly, closed=True, fill=True, alpha=0.25, color=colour,
                               label=f"after move {k + 1}"))
    for k, box in enumerate(data["boxes"][1:], start=1):
        colour = cmap((k - 1) / max(1, moves - 1))
        ax.add_patch(Rectangle((box[0], box[2]), box[1] - box[0], box[3] - box[2], fill=False,
                               color=colour, lw=1.0, ls="--"))
    ax.plot(*data["true"], "r+", ms=10, mew=2, label="true plant")
    if zoom is not None:  # the identified sets are a few % of the prior: zoom onto the first
        import numpy as np

        first = np.asarray(polys[0])
        lo, hi = first.min(axis=0), first.max(axis=0)
        span = np.maximum(hi - lo, 1e-12 * np.abs(hi))
        for k, poly in enumerate(data["polygons"]):
            if poly:
                zoom.add_patch(Patch(poly, closed=True, fill=True, alpha=0.3,
                                     color=cmap(k / max(1, moves - 1))))
        zoom.plot(*data["true"], "r+", ms=10, mew=2)
        x0, x1 = lo[0] - 0.15 * span[0], hi[0] + 0.15 * span[0]
        y0, y1 = lo[1] - 0.15 * span[1], hi[1] + 0.15 * span[1]
        zoom.set_xlim(x0, x1)
        zoom.set_ylim(y0, y1)
        zoom.ticklabel_format(style="sci", scilimits=(-2, 2))
        zoom.set_xlabel("beta (input units s^2/rad)")
        zoom.set_ylabel("alpha (input units s/rad)")
        zoom.set_title("zoom: the sets after move 1 on", fontsize=10)
        # where the zoom lies in the prior box (a small square: the sets are tiny)
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, color="k", lw=0.8))
    ax.ticklabel_format(style="sci", scilimits=(-2, 2))
    pad_b, pad_a = 0.05 * (b1 - b0), 0.05 * (a1 - a0)
    ax.set_xlim(b0 - pad_b, b1 + pad_b)
    ax.set_ylim(a0 - pad_a, a1 + pad_a)
    ax.set_xlabel("beta (input units s^2/rad)")
    ax.set_ylabel("alpha (input units s/rad)")
    ax.set_title(f"consistent set, {data.get('label', '')}")
    ax.legend(fontsize=7, loc="upper left")
    k = list(range(1, moves + 1))
    bx.plot(k, data["planned_t_f_s"], "o-", label="planned t_f")
    if data.get("settling_time_s"):
        bx.plot(k, data["settling_time_s"], "s--", ms=4, label="settled (10 counts)")
    bx.axhline(data["own_optimum_s"], color="g", ls=":", label="own robust optimum")
    bx.axhline(data["fixed_robust_t_f_s"], color="0.4", ls="--", label="fixed robust plan")
    bx.set_xlabel("move")
    bx.set_ylabel("time (s)")
    bx.set_xticks(k)
    bx.set_title("planned time per move")
    bx.legend(fontsize=7)
    return fig
