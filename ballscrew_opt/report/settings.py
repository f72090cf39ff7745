"""Which controller settings the report verifies, and over which horizons.

The report speaks of the paper (its Table 1, "the paper's plan", the recommended
setting of docs/simulation.md) only for the paper's problem, recognised by the
digest of its content (:func:`ballscrew_opt.report.sections.problem.is_paper_problem`),
or when asked (``paper_comparison``). Any other axis is described in its own terms,
with its own controller setting or one tuned for it (:func:`closed_loop_settings`).
Used by the closed-loop and the adaptive sections.
"""

from __future__ import annotations

import math
from dataclasses import asdict

from ballscrew_opt.studies import simulate as study

#: The closed-loop setting docs/simulation.md recommends for the time-optimal plan
#: (item 7): reaching margin eta (input units), boundary layer phi (rad/s), slope
#: c (1/s) and the input the planner reserves (input units). The best worst case
#: of its 132-setting sweep with no vertex plant left unsettled and no request
#: beyond the limits.
RECOMMENDED_SETTING = study.Setting(
    reaching_margin=0.1, boundary_layer_rad_s=2.0, c_per_s=30.0, plan_margin=0.2
)
#: Horizon of the plan comparison, s (the one docs/simulation.md uses).
COMPARISON_HORIZON_S = 1.5
#: Horizons of the closed-loop figures, s: the improved GSMC's moves end by 0.7 s;
#: the GSMC's exponential reference and the SMC's e^(-ct) tail need longer.
FIGURE_HORIZON_S = {"improved-gsmc": 1.0, "gsmc": 2.5, "smc": 2.5}
#: What each setting is called in the report.
SETTING_NAMES = {"problem": "problem file's setting", "recommended": "recommended setting",
                 "tuned": "tuned setting"}
#: What the tuner's best is called when it is not admissible (some vertex plant never
#: settles, or a request leaves the input limits): the closest setting it found, or,
#: when no searched setting beat it, the problem's own (or the defaults) it kept.
NOT_ADMISSIBLE_NAMES = {"searched": "closest setting found by the tuner, not admissible",
                        "problem": "problem file's setting, kept by the tuner, not admissible",
                        "defaults": "default setting, kept by the tuner, not admissible"}
#: Horizon of the GSMC's and SMC's figures on an axis other than the paper's, as a
#: multiple of its closed-form time (2.5 s = 3.7 x 0.6787 s on the paper's rig).
SLOW_HORIZON_FACTOR = 3.7


def setting_name(key: str, tuning: dict | None = None) -> str:
    """What the report calls the setting ``key``; ``tuning`` is the tuner's ``to_dict()``.

    The tuner's best is the "tuned setting" only when it is admissible (every vertex
    plant settles, every request inside the input limits); else it is named for what
    it is (:data:`NOT_ADMISSIBLE_NAMES`).
    """
    if key != "tuned" or not tuning or tuning.get("admissible", True):
        return SETTING_NAMES[key]
    if not tuning.get("is_baseline"):
        return NOT_ADMISSIBLE_NAMES["searched"]
    return NOT_ADMISSIBLE_NAMES["defaults" if tuning.get("controller_defaulted") else "problem"]


def setting_dict(setting: study.Setting) -> dict:
    return asdict(setting)


def problem_setting(problem) -> study.Setting:
    """The controller setting the problem file gives (the paper's, for the default)."""
    c = problem.controller
    return study.Setting(c.reaching_margin, c.boundary_layer_rad_s, c.c,
                         problem.input.feedback_margin)


def _round_up(x: float, digits: int = 2) -> float:
    """``x`` rounded up to ``digits`` significant digits (1.4932 -> 1.5)."""
    scale = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    return round(math.ceil(x / scale - 1e-9) * scale, 12)


def _plan_horizon_s(plan_t_f_s: float) -> float:
    """The horizon `bsopt tune` simulates: max(1.5 s, 3 t_f), 2 significant digits."""
    from ballscrew_opt.studies.tune import default_horizon_s

    return default_horizon_s(plan_t_f_s)


def horizons(paper_problem: bool, plan_t_f_s: float, closed_form_s: float
             ) -> tuple[float, dict[str, float]]:
    """Horizon of the plan comparison and of each controller's figure, s.

    The paper's rig keeps the horizons of docs/simulation.md. Another axis gets
    the horizon `bsopt tune` uses (max(1.5 s, 3 t_f) with t_f of the time-optimal
    plan), so the tuned worst case is the one the report verifies; the GSMC and
    SMC figures (``--paper-comparison``) 3.7 times the closed-form time, as on
    the paper's rig.
    """
    if paper_problem:
        return COMPARISON_HORIZON_S, dict(FIGURE_HORIZON_S)
    fast = _plan_horizon_s(plan_t_f_s)
    slow = max(fast, _round_up(SLOW_HORIZON_FACTOR * closed_form_s))
    return fast, {"improved-gsmc": fast, "gsmc": slow, "smc": slow}


def setting_keys(problem, paper_problem: bool, tune_first: bool) -> list[str]:
    """Which settings the report verifies, the one to look at last.

    * ``"problem"``: the problem file's own [controller] (with its planner margin
      ``input.feedback_margin``), unless the file has none;
    * ``"tuned"``: if the file has no [controller], or ``tune_first``;
    * else ``"recommended"`` for the paper's problem (docs/simulation.md).
    """
    defaulted = problem.controller_defaulted
    keys = [] if defaulted else ["problem"]
    if defaulted or tune_first:
        keys.append("tuned")
    elif paper_problem:
        keys.append("recommended")
    return keys


def closed_loop_settings(problem, keys, tuned: dict | None = None
                         ) -> list[tuple[str, study.Setting]]:
    """(key, setting) for each of ``keys``; ``tuned`` is the tuner's ``to_dict()``."""
    out = []
    for key in keys:
        if key == "problem":
            out.append((key, problem_setting(problem)))
        elif key == "recommended":
            out.append((key, RECOMMENDED_SETTING))
        else:
            out.append((key, study.Setting(
                reaching_margin=tuned["reaching_margin"],
                boundary_layer_rad_s=tuned["boundary_layer_rad_s"],
                c_per_s=tuned["c_per_s"], plan_margin=tuned["plan_margin"])))
    return out
