"""Section 5, closed-loop verification: each setting on the vertex and Monte Carlo sets,
and each figure's controller run.

Data keys ``closed_loop`` (the band, the horizon, the sets, the tuner's result,
each setting's comparison of both plans, the Monte Carlo settling times) and
``controller_runs`` (one row per closed-loop figure). Which settings, and over
which horizons: :mod:`ballscrew_opt.report.settings`.
"""

from __future__ import annotations

import math

import numpy as np

from ballscrew_opt.report.document import Block, Figure, Heading, Paragraph, Table
from ballscrew_opt.report.section import Run, Section
from ballscrew_opt.report.settings import (
    COMPARISON_HORIZON_S,
    SETTING_NAMES,
    closed_loop_settings,
    horizons,
    setting_dict,
    setting_keys,
    setting_name,
)
from ballscrew_opt.report.text import (
    change,
    finite,
    heading,
    num,
    paper_shown,
    plan_labels,
    seconds_or_never,
    seconds_text,
    setting_text,
    sig,
)
from ballscrew_opt.simulation.batch import SimulationOptions
from ballscrew_opt.simulation.metrics import summarise
from ballscrew_opt.simulation.plant import (
    VERTEX_SINUSOID_HZ,
    monte_carlo_plants,
    nominal_plants,
    vertex_plants,
)
from ballscrew_opt.studies import simulate as study

TUNING_STEP = "tuning the controller (bsopt tune)"
FIGURES_STEP = "closed-loop figures"


def _plan_summary(metrics, planned_s: float) -> dict:
    summary = summarise(metrics)
    return {
        "planned_t_f_s": planned_s,
        "n_runs": summary["n_runs"],
        "settling_time_s": summary["settling_time_s"],
        "arrival_time_s": summary["arrival_time_s"],
        "max_abs_u_requested": summary["max_abs_u_requested"]["worst"],
        "max_abs_u_applied": summary["max_abs_u_applied"]["worst"],
        "saturated_fraction_max": summary["saturated_fraction"]["worst"],
        "overshoot_rad_max": summary["overshoot_rad"]["worst"],
    }


def _comparison(problem, setting: study.Setting, plants, horizon_s: float, options
                ) -> tuple[dict, dict]:
    cmp = study.compare_plans(problem, setting, plants, horizon_s=horizon_s,
                              substeps=options.substeps, limit=options.limit)
    out = {kind: _plan_summary(cmp[kind], cmp["t_f"][kind]) for kind in study.TRAJECTORIES}
    out["sooner_everywhere"] = cmp["sooner_everywhere"]
    fast = np.nan_to_num(cmp["time-optimal"].settling_time_s, nan=np.inf)
    slow = np.nan_to_num(cmp["paper"].settling_time_s, nan=np.inf)
    out["sooner_count"] = int(np.sum(fast < slow))  # never-settling = +inf, as compare_plans
    settling = {kind: cmp[kind].settling_time_s for kind in study.TRAJECTORIES}
    return out, settling


def _overrides(setting: study.Setting) -> dict:
    return {"c_per_s": setting.c_per_s, "reaching_margin": setting.reaching_margin,
            "boundary_layer_rad_s": setting.boundary_layer_rad_s}


def _figure_cases(problem, settings, with_paper: bool, vertex_set, names: dict[str, str]
                  ) -> list[tuple]:
    """(file, label, controller, plan, setting, plants, plant label) of each figure;
    ``names``: what each setting key is called (:func:`setting_name`).

    With the paper: its Figs 3-5 analogues (each controller, the first setting,
    the closed-form plan) and the time-optimal plan with the last setting. Else:
    both plans with the last setting (the one the report recommends for the axis).
    """
    nominal = nominal_plants(problem, disturbance="coulomb")
    nominal_label = "nominal (Coulomb D)"
    vertex_label = f"vertex × disturbance ({vertex_set.size})"
    first_key, first = settings[0]
    last_key, last = settings[-1]
    fast_plan = study.plan_trajectory(problem, "time-optimal", last.plan_margin)
    last_name = names[last_key]
    fast = [
        ("closed_loop_igsmc_time_optimal.png", f"improved GSMC, time-optimal plan ({last_name})",
         "improved-gsmc", fast_plan, last, nominal, nominal_label),
        ("closed_loop_vertices_time_optimal.png",
         f"improved GSMC, time-optimal plan ({last_name})", "improved-gsmc", fast_plan, last,
         vertex_set, vertex_label),
    ]
    if with_paper:
        name = names[first_key].replace("problem file's", "problem")
        paper_plan = study.plan_trajectory(problem, "paper", first.plan_margin)
        return [
            ("closed_loop_igsmc_paper.png", f"improved GSMC, paper's plan ({name})",
             "improved-gsmc", paper_plan, first, nominal, nominal_label),
            ("closed_loop_gsmc.png", f"GSMC of Lu & Chen ({name})", "gsmc", None, first,
             nominal, nominal_label),
            ("closed_loop_smc.png", f"conventional SMC, eq 28 ({name})", "smc", None, first,
             nominal, nominal_label),
        ] + fast
    closed_plan = study.plan_trajectory(problem, "paper", last.plan_margin)
    return [
        ("closed_loop_igsmc_closed_form.png", f"improved GSMC, closed-form plan ({last_name})",
         "improved-gsmc", closed_plan, last, nominal, nominal_label),
    ] + fast


def _nominal_runs(problem, tolerance_rad: float, cases, figure_horizon_s: dict,
                  report_options) -> tuple[list[dict], list]:
    """Each figure's run: its controller on its plants (the Table 1 plant = box centre
    with Coulomb friction D, or the vertex set)."""
    rows, batches = [], []
    for file, label, name, plan, setting, plants, plant_label in cases:
        controller = study.build_controller(name, problem, plan, **_overrides(setting))
        options = SimulationOptions(figure_horizon_s[name], substeps=report_options.substeps)
        report = study.run(controller, plants, options, tolerance_rad,
                           limit=report_options.limit)
        summary = report.summary
        rows.append({
            "file": file, "label": label, "controller": name, "plants": plant_label,
            "n_runs": plants.size, "horizon_s": options.horizon_s,
            "planned_t_f_s": report.planned_arrival_s,
            "c_per_s": controller.c_per_s, "reaching_margin": controller.reaching_margin,
            "boundary_layer_rad_s": controller.boundary_layer_rad_s,
            "arrival_time_s": summary["arrival_time_s"],
            "settling_time_s": summary["settling_time_s"],
            "max_abs_u_requested": summary["max_abs_u_requested"]["worst"],
            "max_abs_u_applied": summary["max_abs_u_applied"]["worst"],
        })
        batches.append(report)
    return rows, batches


def _check_requests(run: Run, horizon_s: float, horizon: str, vertex_set=None,
                    vertex_horizon_s: float | None = None) -> None:
    """The section's largest batches against the request caps, before their plants are
    drawn, named as the command's flags (``options.request_names``) through the one
    pre-run check (:func:`ballscrew_opt.studies.simulate.check_run`): the Monte Carlo
    set, which runs once per plan and setting (:func:`collect`: their compute adds up),
    and, when drawn, the vertex set at the longest horizon it runs (its figures')."""
    options = run.options
    ts = run.problem.controller.sample_time_s
    plans, settings = len(study.TRAJECTORIES), len(run.setting_keys)
    study.check_run(options.monte_carlo, horizon_s, ts, options.substeps, 0,
                    options.request_names(horizon), limit=options.limit,
                    runs=(plans * settings, f"{plans} plans x {settings} settings"))
    if vertex_set is not None:
        study.check_run(vertex_set.size, vertex_horizon_s or horizon_s, ts, options.substeps,
                        vertex_set.size,
                        options.request_names("the report's horizon", n="the vertex set"),
                        plants=vertex_set, limit=options.limit)


def _horizon_name(run: Run) -> str:
    """The horizon of the closed-loop runs, as the messages name it (the report chooses it)."""
    return "the report's horizon" + ("" if run.paper_problem else ", max(1.5 s, 3 t_f)")


def prepare(run: Run) -> None:
    run.setting_keys = setting_keys(run.problem, run.paper_problem, run.options.tune)
    # before any work, over the shortest horizon the report simulates; collect checks
    # again over its own
    _check_requests(run, COMPARISON_HORIZON_S,
                    f"the report's horizon, at least {COMPARISON_HORIZON_S:g} s")


def steps(run: Run) -> list[str]:
    out = [TUNING_STEP] if "tuned" in run.setting_keys else []
    for key in run.setting_keys:
        out += [f"closed loop: {SETTING_NAMES[key]}, vertex set",
                f"closed loop: {SETTING_NAMES[key]}, Monte Carlo set"]
    return out + [FIGURES_STEP]


def _tune(run: Run) -> dict:
    from ballscrew_opt.studies.tune import tune

    run.tick()
    at = run.step_index(TUNING_STEP)

    def tune_progress(done: int, total: int) -> None:
        if run.progress is not None:
            run.progress(f"{TUNING_STEP}: {done} of ~{total} settings", at, len(run.names))

    options = run.options
    return dict(tune(run.problem, plants=run.vertex_set, progress=tune_progress,
                     horizon_s=run.horizon_s, tolerance_rad=run.tolerance_rad,
                     substeps=options.substeps, limit=options.limit,
                     limit_names=options.request_names(_horizon_name(run), n="the vertex set")
                     ).to_dict())


def collect(run: Run) -> None:
    problem, options = run.problem, run.options
    plan_s = (math.nan if run.paper_problem  # the paper's rig keeps its fixed horizons
              else study.plan_trajectory(problem, "time-optimal", 0.0).duration_s)
    run.horizon_s, figure_horizon_s = horizons(
        run.paper_problem, plan_s, run.solved.results["closed_form"].t_min_s)
    run.vertex_set = vertex_plants(problem, seed=options.seed)
    # every batch of this section before any runs (and before the Monte Carlo plants
    # are drawn): the Monte Carlo set at its horizon, the vertex set at its longest
    _check_requests(run, run.horizon_s, _horizon_name(run), run.vertex_set,
                    max([run.horizon_s, *figure_horizon_s.values()]))
    tuned = _tune(run) if "tuned" in run.setting_keys else None
    run.settings = closed_loop_settings(problem, run.setting_keys, tuned)
    names = {key: setting_name(key, tuned) for key in run.setting_keys}

    mc_set = monte_carlo_plants(problem, options.monte_carlo, seed=options.seed)
    closed_loop, mc_settling = [], {}
    for key, setting in run.settings:
        entry = {"key": key, "name": names[key], "setting": setting_dict(setting)}
        for set_key, plants in (("vertices", run.vertex_set), ("monte_carlo", mc_set)):
            run.tick()
            entry[set_key], settling = _comparison(problem, setting, plants, run.horizon_s,
                                                   options)
            if set_key == "monte_carlo":
                mc_settling[key] = settling
        closed_loop.append(entry)

    run.tick()
    cases = _figure_cases(problem, run.settings, run.with_paper, run.vertex_set, names)
    runs, batches = _nominal_runs(problem, run.tolerance_rad, cases, figure_horizon_s, options)
    run.state["closed_loop"] = {"batches": batches, "mc_settling": mc_settling}
    run.data["closed_loop"] = {
        "tolerance_rad": run.tolerance_rad,
        "band": run.band.to_dict(),
        "horizon_s": run.horizon_s,
        "monte_carlo": options.monte_carlo,
        "seed": options.seed,
        "vertex_sinusoid_hz": VERTEX_SINUSOID_HZ,
        "tuning": tuned,
        "settings": closed_loop,
        "monte_carlo_settling_s": {
            key: {kind: values[kind] for kind in study.TRAJECTORIES}
            for key, values in mc_settling.items()
        },
    }
    run.data["controller_runs"] = runs


def figures(run: Run) -> None:
    from ballscrew_opt.report.figures_report import figure_png, settling_distribution_figure
    from ballscrew_opt.report.figures_simulation import closed_loop_figure

    state = run.state["closed_loop"]
    for row, batch in zip(run.data["controller_runs"], state["batches"], strict=True):
        run.images[row["file"]] = figure_png(closed_loop_figure(
            batch.result, row["label"], tolerance_rad=run.tolerance_rad,
            planned_t_f_s=batch.planned_arrival_s))
    last_key = run.settings[-1][0]
    shown = state["mc_settling"][last_key]
    plan_names = ({"paper": "paper's plan", "time-optimal": "time-optimal plan"}
                  if run.with_paper else
                  {"paper": "closed-form plan", "time-optimal": "time-optimal plan"})
    last = run.data["closed_loop"]["settings"][-1]
    planned_s = {kind: last["monte_carlo"][kind]["planned_t_f_s"] for kind in study.TRAJECTORIES}
    run.images["settling_monte_carlo.png"] = figure_png(settling_distribution_figure(
        {plan_names[kind]: shown[kind] for kind in study.TRAJECTORIES},
        {plan_names[kind]: planned_s[kind] for kind in study.TRAJECTORIES},
        f"Settling time over {run.options.monte_carlo} Monte Carlo plants "
        f"({last['name']})",
        resolution_s=run.problem.controller.sample_time_s))


# --- the text ---------------------------------------------------------------------------
def setting_origin(data: dict, entry: dict) -> str:
    """Where a setting comes from, in one sentence."""
    loop = data["closed_loop"]
    key = entry["key"]
    if key == "problem":
        return ("The **problem file's setting**: η, φ and c from its [controller] section, "
                "the planner margin from `input.feedback_margin`"
                + (" (for the paper's rig: eq 4 as printed, η = 0 and sgn switching)."
                   if data["comparison"]["paper_problem"] else "."))
    if key == "recommended":
        return ("The **recommended setting** is the one docs/simulation.md selects for the "
                "time-optimal comparison from a 132-setting sweep (reaching margin η > 0, "
                "boundary layer φ, a steeper c, and a planner margin that leaves room for η): "
                "eq 4 has zero reaching margin at the box's vertices, so some vertex plants can "
                "stop short of the band for ever without η.")
    tuned = loop.get("tuning") or {}
    why = ("the problem file has no [controller] section"
           if data["problem"].get("controller_defaulted") else "`--tune` was given")
    never = tuned.get("never_settled")
    found = (f"worst settling {seconds_text(tuned.get('worst_settling_s'))} on the "
             f"vertex plants, max |u| requested {num(tuned.get('max_abs_input'), 3)} u")
    if finite(never) and never:
        found += f", {never} plants never settling"
    searched = (f"{why}, so `bsopt tune` (`ballscrew_opt.studies.tune.tune`) searched c, η, φ "
                "and the planner margin on the vertex × disturbance plants for the smallest "
                "worst-case settling of the time-optimal plan with the input inside its limits")
    if tuned.get("admissible", True):
        if tuned.get("is_baseline"):
            found += "; no searched setting beat the problem's own, which it keeps"
        return f"The **tuned setting**: {searched}; it found {found}."
    kept = ("no searched setting came closer than the "
            + ("defaults, which it keeps" if data["problem"].get("controller_defaulted")
               else "problem file's own setting, which it keeps")
            if tuned.get("is_baseline") else "this is the closest it found")
    return (f"The **{entry['name']}**: {searched}. **No setting it tried is admissible** "
            "(every vertex plant settled, every request inside the input limits); "
            f"{kept}: {found}.")


def _plan_rows(data: dict, set_label: str, block: dict) -> list[tuple[str, ...]]:
    rows = []
    labels = plan_labels(data)
    for kind in ("paper", "time-optimal"):
        r = block[kind]
        st = r["settling_time_s"]
        rows.append((
            set_label, labels[kind], num(r["planned_t_f_s"]), seconds_or_never(st["worst"]),
            seconds_or_never(st["median"]), seconds_or_never(st["best"]), str(st["never"]),
            num(r["max_abs_u_requested"], 3), num(r["saturated_fraction_max"], 3),
        ))
    return rows


def _setting_blocks(data: dict, entry: dict, slow: str) -> list[Block]:
    """One setting: its table of both plans on both sets, and the verdict."""
    v, m = entry["vertices"], entry["monte_carlo"]
    rows = _plan_rows(data, f"vertices ({v['paper']['n_runs']})", v)
    rows += _plan_rows(data, f"Monte Carlo ({m['paper']['n_runs']})", m)
    verdict = (
        f"Plant by plant, the time-optimal plan settles sooner than {slow} on "
        f"{v['sooner_count']} of {v['paper']['n_runs']} vertex plants and on "
        f"{m['sooner_count']} of {m['paper']['n_runs']} Monte Carlo plants (a run that "
        "never settles counts as infinitely late)"
    )
    if v["sooner_everywhere"] and m["sooner_everywhere"]:
        v_change = change(v["paper"]["settling_time_s"]["worst"],
                          v["time-optimal"]["settling_time_s"]["worst"])
        m_change = change(m["paper"]["settling_time_s"]["worst"],
                          m["time-optimal"]["settling_time_s"]["worst"])
        verdict += (f"; its worst case is {v_change} on the vertices and {m_change} over "
                    "the Monte Carlo set")
    name = entry["name"][0].upper() + entry["name"][1:]
    return [
        Heading(3, f"{name}: {setting_text(entry['setting'])}"),
        Table(("set", "plan", "planned t_f (s)", "worst settling (s)", "median (s)",
               "best (s)", "never", "max |u| requested", "max fraction saturated"),
              tuple(rows), align=("l", "l") + ("r",) * 7),
        Paragraph(verdict + "."),
    ]


def _runs_blocks(data: dict) -> list[Block]:
    """The figures' controller runs: one table, then one figure each."""
    loop = data["closed_loop"]
    runs = data["controller_runs"]
    rows = []
    for r in runs:
        rows.append((
            r["label"], r["plants"], f"{r['horizon_s']:g}", num(r["planned_t_f_s"]),
            f"{sig(r['c_per_s'])} / {sig(r['reaching_margin'])} / "
            f"{sig(r['boundary_layer_rad_s'])}",
            seconds_or_never(r["arrival_time_s"]["worst"]),
            seconds_or_never(r["settling_time_s"]["worst"]), str(r["settling_time_s"]["never"]),
            num(r["max_abs_u_requested"], 3), num(r["max_abs_u_applied"], 3),
        ))
    if paper_shown(data):
        title = "Tracking and input of each controller (the paper's Figs 3–7)"
        what = ("Each controller on the Table 1 plant (box centre, Coulomb friction D), and "
                "the time-optimal plan on the vertex set")
    else:
        title = "Tracking error and input of each plan"
        what = ("The improved GSMC with each plan on the box-centre plant with Coulomb "
                "friction D, and the time-optimal plan on the vertex set")
    out: list[Block] = [
        Heading(3, title),
        Paragraph(
            f"{what}; band {loop['band']['text']}. Worst values over the runs of "
            "each figure. The figures show the tracking error θ − θ_ref (θ_ref = r once the "
            "plan has ended) with the settling band (green), and the input the law requested "
            "(dashed, where it differs) beside the one applied (solid) against the limits "
            "u_min and u_max (red)."
        ),
        Table(("run", "plants", "horizon (s)", "planned t_f (s)", "c / η / φ",
               "worst arrival (s)", "worst settling (s)", "never", "max |u| requested",
               "max |u| applied"),
              tuple(rows), align=("l", "l") + ("r",) * 8),
    ]
    for r in runs:
        out.append(Figure(
            r["file"], f"{r['label']}, {r['plants']}: tracking error θ − θ_ref with the "
            "settling band (green; a second panel zooms onto it when the error is much "
            "larger), input requested and applied against the limits (bottom); dotted: "
            "planned arrival.", r["label"]))
    return out


def blocks(data: dict, titles: dict) -> list[Block]:
    loop = data["closed_loop"]
    slow = "the paper's" if paper_shown(data) else "the closed-form plan"
    settings = loop["settings"]
    count = {1: "One setting", 2: "Two settings"}.get(len(settings), f"{len(settings)} settings")
    out: list[Block] = [
        heading(2, titles["closed_loop"]),
        Paragraph(
            "The improved GSMC (eq 4) follows each plan on two plant sets: the 4 box vertices "
            f"× 6 disturbances (none, +D, −D, a {loop['vertex_sinusoid_hz']:g} Hz sinusoid of "
            "amplitude D, random |d| ≤ D, Coulomb D; "
            f"{settings[0]['vertices']['paper']['n_runs']} plants) and "
            f"{loop['monte_carlo']} Monte Carlo plants (seed "
            f"{loop['seed']}; β, α uniform in the box, one disturbance kind per plant, level "
            "uniform in [0, D]). Settling = from the last exit from the band "
            f"|θ − r| ≤ {loop['band']['text']} to the end of the {loop['horizon_s']:g} s "
            "horizon; a run outside the band at "
            "the end never settles and counts as the worst. RK4 with a zero-order hold at the "
            "controller's sample time, no quantisation. Computed with "
            "`ballscrew_opt.studies.simulate.compare_plans`."
        ),
        Paragraph(f"{count}. " + " ".join(setting_origin(data, e) for e in settings)),
    ]
    for entry in settings:
        out += _setting_blocks(data, entry, slow)
    out.append(Figure(
        "settling_monte_carlo.png",
        f"Settling times of both plans over the {loop['monte_carlo']} Monte Carlo plants, "
        f"{settings[-1]['name']}; dashed: planned arrival of each plan.",
        "settling time distribution"))
    return out + _runs_blocks(data)


SECTION = Section("closed_loop", "Closed-loop verification", blocks, prepare=prepare,
                  collect=collect, figures=figures, steps=steps)
