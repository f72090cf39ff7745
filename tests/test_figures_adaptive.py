"""The adaptive figure's zoom does not cover the prior panel's labels or plant
(issue 18 item 9.8): the zoom is a panel of its own beside the prior's."""

from __future__ import annotations

import numpy as np

from ballscrew_opt.report.figures_adaptive import adaptive_figure


def _square(cx: float, cy: float, hx: float, hy: float) -> list[list[float]]:
    return [[cx - hx, cy - hy], [cx + hx, cy - hy], [cx + hx, cy + hy], [cx - hx, cy + hy]]


#: The shape of `bsopt adapt`'s figure data on the paper's rig (5 moves, the sets a
#: few % of the prior box, the true plant at the box centre).
DATA = {
    "prior": [6.9e-4, 2.33e-3, 5.9e-3, 2.0e-2],
    "boxes": [[6.9e-4, 2.33e-3, 5.9e-3, 2.0e-2]] + [[1.49e-3, 1.53e-3, 1.279e-2, 1.310e-2]] * 4,
    "polygons": [_square(1.511e-3, 1.2945e-2, 1.8e-5 / (k + 1), 1.5e-4 / (k + 1))
                 for k in range(5)],
    "planned_t_f_s": [0.418, 0.315, 0.3148, 0.3148, 0.3148],
    "settling_time_s": [0.41, 0.309, 0.3085, 0.3085, 0.3085],
    "own_optimum_s": 0.3134, "fixed_robust_t_f_s": 0.4148,
    "true": [1.511e-3, 1.2945e-2], "label": "nominal, d: none",
}


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_the_zoom_is_beside_the_prior_panel_not_over_it():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = adaptive_figure(DATA)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    prior, zoom, times = fig.axes  # no inset axes: three panels
    assert not prior.child_axes
    assert prior.get_title().startswith("consistent set") and zoom.get_title().startswith("zoom")
    # nothing of the prior panel (its ticks, labels, offset texts) lies under the zoom
    assert not _overlap(prior.get_tightbbox(renderer), zoom.get_window_extent(renderer))
    assert not _overlap(zoom.get_tightbbox(renderer), times.get_window_extent(renderer))
    # the true plant is drawn in both, inside each panel's limits
    for ax in (prior, zoom):
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert x0 < DATA["true"][0] < x1 and y0 < DATA["true"][1] < y1
    # the zoom shows the first set with a margin and has its own axis labels
    first = np.asarray(DATA["polygons"][0])
    assert zoom.get_xlim()[0] < first[:, 0].min() and zoom.get_xlim()[1] > first[:, 0].max()
    assert zoom.get_xlabel().startswith("beta") and zoom.get_ylabel().startswith("alpha")


def test_without_identified_sets_there_is_no_zoom():
    data = {**DATA, "polygons": [[] for _ in DATA["polygons"]]}
    fig = adaptive_figure(data)
    assert len(fig.axes) == 2
