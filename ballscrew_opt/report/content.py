"""The report's text: one run's numbers (:func:`build.collect`) -> blocks.

Every number printed here is read from the data tree of that run; this module
computes only differences and percentages of those numbers.
"""

from __future__ import annotations

import math
import re

from ballscrew_opt.report.document import (
    Block,
    BulletList,
    Code,
    Contents,
    Figure,
    Heading,
    Paragraph,
    Table,
)

#: The sections, in order ("table1" only beside the paper, "adaptive" only with
#: ``--adapt-moves``), and their titles.
SECTION_KEYS = ("summary", "problem", "arrival", "solvers", "table1", "closed_loop", "adaptive",
                "sizing", "reproducibility")
_TITLES = {
    "summary": "Summary",
    "problem": "The problem",
    "arrival": "Arrival time: closed form, time-optimal plan, nominal optimum, lower bound",
    "solvers": "Solver agreement",
    "table1": "The paper's Table 1 beside ours",
    "closed_loop": "Closed-loop verification",
    "adaptive": "Learning the plant: re-planning on the identified box",
    "sizing": "Sizing",
    "reproducibility": "Reproducibility",
}
#: Appendices: the long parameter tables.
APPENDICES = {
    "parameters": "Appendix A. Every parameter of the problem",
    "sizing_spec": "Appendix B. The sizing spec",
    "sheet": "Appendix C. Calculation sheet of the best candidate",
}


def section_titles(paper: bool, adaptive: bool = False) -> dict[str, str]:
    """Title of each section by key, numbered in order (the summary is not numbered)."""
    keys = [k for k in SECTION_KEYS
            if (paper or k != "table1") and (adaptive or k != "adaptive")]
    return {k: _TITLES[k] if i == 0 else f"{i}. {_TITLES[k]}" for i, k in enumerate(keys)}


#: Section titles of the paper's report (without ``--adapt-moves``), in order (tests
#: check that each is present).
SECTIONS = tuple(section_titles(True).values())


def slug(text: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces -> '-'."""
    text = re.sub(r"[^\w\- ]", "", text.strip().lower())
    return text.replace(" ", "-")


def _heading(level: int, text: str) -> Heading:
    return Heading(level, text, slug(text))


#: (our label, index in table1["ours"], index in table1["paper"]) -- the pairing of
#: `bsopt table1`: our quantised simulation sits beside the paper's experiment.
TABLE1_PAIRS = (
    ("closed form", 0, 0),
    ("improved GSMC, simulation", 1, 1),
    ("improved GSMC, sim + quantisation (paper: experiment)", 4, 2),
    ("GSMC, simulation (paper: experiment)", 2, 3),
    ("GSMC, sim + quantisation (paper: experiment)", 5, 3),
    ("SMC, simulation (paper: experiment)", 3, 4),
    ("SMC, sim + quantisation (paper: experiment)", 6, 4),
)

#: The two plans, as the report names them beside the paper and for any other axis.
PLAN_LABELS = {"paper": "paper's plan (eq 8, closed form)", "time-optimal": "time-optimal (exact)"}
OWN_PLAN_LABELS = {"paper": "closed-form plan", "time-optimal": "time-optimal (exact)"}
#: Section 1 shows these keys; Appendix A every parameter.
CORE_KEYS = ("distance_rad", "beta_min", "beta_max", "alpha_min", "alpha_max", "disturbance_max",
             "u_min", "u_max", "feedback_margin", "sample_time_s", "velocity_max_rad_s",
             "jerk_max_rad_s3")


def _finite(x) -> bool:
    return x is not None and isinstance(x, (int, float)) and math.isfinite(x)


def num(x, digits: int = 4) -> str:
    """A number to ``digits`` decimals, '–' when missing."""
    return f"{x:.{digits}f}" if _finite(x) else "–"


def sig(x, digits: int = 5) -> str:
    """A number to ``digits`` significant digits, '–' when missing."""
    return f"{x:.{digits}g}" if _finite(x) else "–"


def seconds_or_never(x, digits: int = 4) -> str:
    return f"{x:.{digits}f}" if _finite(x) else "never"


def seconds_text(x, digits: int = 4) -> str:
    """For prose: "0.4326 s", or "never"."""
    return f"{x:.{digits}f} s" if _finite(x) else "never"


def change(reference, value) -> str:
    """value against reference in %, signed (negative = shorter)."""
    if not (_finite(reference) and _finite(value)) or reference == 0:
        return "–"
    return f"{100.0 * (value - reference) / reference:+.1f} %"


def paper_shown(data: dict) -> bool:
    """Does this report set the paper beside ours (its problem, or --paper-comparison)?"""
    return bool(data["comparison"]["paper_shown"])


def _titles(data: dict) -> dict[str, str]:
    return section_titles(paper_shown(data), bool(data.get("adaptive")))


def _plan_labels(data: dict) -> dict[str, str]:
    return PLAN_LABELS if paper_shown(data) else OWN_PLAN_LABELS


def _closed_form_name(data: dict) -> str:
    return "the paper's closed form (eq 26)" if paper_shown(data) else "the closed form (eq 26)"


def _rig(data: dict, key: str) -> str:
    """A [rig] value of the problem, as printed in its parameter table."""
    for p in data["problem"]["parameters"]:
        if p["section"] == "rig" and p["key"] == key:
            return sig(p["value"], 8)
    return "–"


def _setting_text(s: dict) -> str:
    return (f"η = {s['reaching_margin']:g} u, φ = {s['boundary_layer_rad_s']:g} rad/s, "
            f"c = {s['c_per_s']:g} 1/s, planner margin {s['plan_margin']:g} u")


def _setting_origin(data: dict, entry: dict) -> str:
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
    if _finite(never) and never:
        found += f", {never} plants never settling"
    if tuned.get("is_baseline"):
        found += "; no searched setting beat the problem's own, which it keeps"
    if tuned.get("feasible") is False:
        found += ("; **no setting settles every plant with the input inside its limits**, "
                  "this is the nearest")
    return (f"The **tuned setting**: {why}, so `bsopt tune` "
            "(`ballscrew_opt.studies.tune.tune`) searched c, η, φ and the planner margin on "
            "the vertex × disturbance plants for the smallest worst-case settling of the "
            f"time-optimal plan with the input inside its limits; it found {found}.")


# --- sections -----------------------------------------------------------------------
def _header(data: dict) -> list[Block]:
    meta = data["meta"]
    title = data["problem"]["title"] or "bsopt design report"
    titles = _titles(data)
    entries = [(slug(t), t) for t in titles.values()]
    entries += [(slug(APPENDICES["parameters"]), APPENDICES["parameters"])]
    if data.get("sizing"):
        entries += [(slug(APPENDICES["sizing_spec"]), APPENDICES["sizing_spec"])]
    if (data.get("sizing") or {}).get("sheet"):
        entries += [(slug(APPENDICES["sheet"]), APPENDICES["sheet"])]
    repro = titles["reproducibility"].split(".")[0]
    return [
        Heading(1, f"Design report: {title}"),
        Paragraph(
            f"Generated by bsopt {meta['version']} on {meta['date_utc']} with "
            f"`{meta['command']}`. Every number, table and figure below comes from this one "
            "run; the numbers are also in `report.json` beside this file. Section "
            f"{repro} records the inputs' SHA-256, the software and the machine."
        ),
        Contents(tuple(entries)),
    ]


def _summary(data: dict) -> list[Block]:
    solve = data["solve"]
    paper = paper_shown(data)
    cf = solve["closed_form"]["t_min_s"]
    ex = solve["time_optimal"]["exact_t_f_s"]
    lb = solve["lower_bound"]["t_f_s"]
    nom = solve["nominal_optimal"]["t_f_s"]
    name = _closed_form_name(data)
    items = [
        f"{name[0].upper()}{name[1:]} moves in **{num(cf)} s**; the robust time-optimal "
        f"plan (exact phase plane) in **{num(ex)} s** ({change(cf, ex)}). No controller can "
        f"beat {num(lb)} s on this box (lower bound; the plan is {change(lb, ex)} above it). "
        f"The nominal-plant optimum, {num(nom)} s, is not robust.",
    ]
    to = solve["time_optimal"]
    bracket = solve["convex"]["bracket_s"]
    items.append(
        f"Solvers agree: CasADi/IPOPT with N = {to['casadi']['intervals']} gives "
        f"{num(to['casadi']['t_f_s'], 6)} s ({change(ex, to['casadi']['t_f_s'])} vs exact); "
        f"cvxpy certifies T* ∈ [{num(bracket[0], 6)}, {num(bracket[1], 6)}] s."
    )
    loop = data["closed_loop"]
    slow_plan = "paper's plan" if paper else "closed-form plan"
    for entry in loop["settings"]:
        v, m = entry["vertices"], entry["monte_carlo"]
        p_w = v["paper"]["settling_time_s"]["worst"]
        t_w = v["time-optimal"]["settling_time_s"]["worst"]
        never = (v["paper"]["settling_time_s"]["never"] + v["time-optimal"]["settling_time_s"]
                 ["never"] + m["paper"]["settling_time_s"]["never"]
                 + m["time-optimal"]["settling_time_s"]["never"])
        verdict = (f"settles sooner than the {slow_plan} on every plant"
                   if v["sooner_everywhere"] and m["sooner_everywhere"]
                   else "does **not** settle sooner on every plant")
        items.append(
            f"Closed loop, {entry['name']} ({_setting_text(entry['setting'])}): worst settling "
            f"on the {v['paper']['n_runs']} vertex plants {seconds_text(p_w)} ({slow_plan}) vs "
            f"{seconds_text(t_w)} (time-optimal); over {m['paper']['n_runs']} Monte Carlo "
            f"plants {seconds_text(m['paper']['settling_time_s']['worst'])} vs "
            f"{seconds_text(m['time-optimal']['settling_time_s']['worst'])}. The "
            f"time-optimal plan {verdict}; runs that never settle: {never}."
        )
    if not data["comparison"]["paper_problem"]:
        items.append(_controller_sentence(data))
    adaptive = data.get("adaptive")
    if adaptive:
        last = adaptive["nominal"]["moves"][-1]
        items.append(
            f"Learning the plant ({adaptive['moves']} moves, each re-planned on the box the "
            f"earlier moves identified): the box-centre plant's last move is planned in "
            f"**{num(last['planned_t_f_s'])} s**, {num(last['gain_vs_fixed_percent'], 1)} % "
            f"shorter than the fixed robust plan ({num(adaptive['fixed_robust_t_f_s'])} s) "
            f"and {num(last['above_own_optimum_percent'], 2)} % above its own robust optimum "
            f"({num(adaptive['nominal']['own_optimum_s'])} s).")
    sizing = data.get("sizing")
    if sizing:
        if sizing["best"]:
            best = sizing["best"][0]
            items.append(
                f"Sizing: {sizing['feasible']} of {sizing['candidates']} motor × screw "
                f"candidates pass every check; the best by {sizing['objective']} is "
                f"**{best['name']}** ({sig(best['rated_power_w'], 3)} W, worst-case time "
                f"{num(best['worst_case_time_s'])} s)."
            )
        else:
            items.append(f"Sizing: no candidate passes ({sizing['infeasible_reason']}).")
    return [_heading(2, _titles(data)["summary"]), BulletList(tuple(items))]


def _controller_sentence(data: dict) -> str:
    """Which controller setting the closed loop of this axis uses, and why."""
    keys = [e["key"] for e in data["closed_loop"]["settings"]]
    if "tuned" in keys and data["problem"].get("controller_defaulted"):
        return ("Controller setting: **tuned for this axis** by `bsopt tune`, because the "
                "problem file has no [controller] section.")
    if "tuned" in keys:
        return ("Controller setting: the problem file's [controller], and one **tuned for "
                "this axis** by `bsopt tune` (`--tune`).")
    return ("Controller setting: the **problem file's [controller]** section (η, φ, c) with "
            "its `input.feedback_margin` as the planner margin; `--tune` would tune one.")


def _parameter_rows(data: dict, keys=None) -> tuple[tuple[str, ...], ...]:
    rows = []
    for p in data["problem"]["parameters"]:
        if keys is not None and p["key"] not in keys:
            continue
        value = p["value"]
        text = p["text"] if value is None else (
            sig(value, 8) if isinstance(value, float) else str(value))
        rows.append((p["section"], p["key"], text, p["unit"], p["meaning"]))
    return tuple(rows)


PARAMETER_HEADERS = ("section", "key", "value", "unit", "meaning")


def _problem(data: dict) -> list[Block]:
    rig = " (volts on the paper's rig)" if data["comparison"]["paper_problem"] else ""
    axis = data["problem"].get("axis_input")
    derived = ""
    if axis:
        rig = f" ({axis['unit']}: a {axis['kind']} command)"
        derived = (" The box is derived from the file's physical description [axis] "
                   "(`ballscrew_opt.axis.axis_box`, the physics sizing uses; Appendix A "
                   "lists it).")
    defaulted = (" The file has no [controller] section: the controller values are bsopt's "
                 "defaults." if data["problem"].get("controller_defaulted") else "")
    return [
        _heading(2, _titles(data)["problem"]),
        Paragraph(
            "The axis β θ̈ + α θ̇ = u + d with β ∈ [β_min, β_max], α ∈ [α_min, α_max], "
            f"|d| ≤ D and u ∈ [u_min, u_max]; u is the problem's input unit{rig}. The box, "
            f"the limits and the move of `{data['problem']['source']}`, with their units; "
            "[Appendix A](#" + slug(APPENDICES["parameters"]) + ") lists every parameter of "
            "the file." + derived + defaulted
        ),
        Table(PARAMETER_HEADERS, _parameter_rows(data, CORE_KEYS),
              align=("l", "l", "r", "l", "l")),
    ]


def _arrival(data: dict) -> list[Block]:
    paper = paper_shown(data)
    solve = data["solve"]
    cf = solve["closed_form"]
    to = solve["time_optimal"]
    ex = to["exact"]
    nom = solve["nominal_optimal"]
    lb = solve["lower_bound"]
    ref = cf["t_min_s"]
    closed_label = ("paper's closed form, eq 26 (triangular profile)" if paper
                    else "closed form, eq 26 (triangular profile)")
    rows = (
        (closed_label, num(ref, 6), "ref.",
         f"binding: {cf['binding']}; a = {num(cf['acceleration_rad_s2'], 2)} rad/s², "
         f"peak {num(cf['peak_velocity_rad_s'], 2)} rad/s"),
        ("**robust time-optimal plan (exact phase plane)**", f"**{num(ex['t_f_s'], 6)}**",
         f"**{change(ref, ex['t_f_s'])}**",
         f"{ex['message']}; switch at {num(ex['switch_time_s'], 4)} s, peak "
         f"{num(ex['peak_velocity_rad_s'], 2)} rad/s"),
        ("nominal-plant optimum (not robust)", num(nom["t_f_s"], 6), change(ref, nom["t_f_s"]),
         f"{nom['message']}; only β = {sig(nom['beta'])}, α = {sig(nom['alpha'])}"),
        ("lower bound for any controller", num(lb["t_f_s"], 6), change(ref, lb["t_f_s"]),
         lb["message"]),
    )
    gain = to["gain_over_paper_percent"]
    if paper:
        caption_gain = f"the gain over the paper is {num(gain, 1)} % of its arrival time."
        figure_text = (
            "The figure is the paper's Fig. 2 (position, velocity, acceleration and the input "
            "envelope τ_h, τ_l the robust controller may need) with the time-optimal plan "
            "drawn on the same axes; dashed lines are the input limits.")
        caption = ("Fig. 2 of the paper beside the time-optimal plan: profiles and input "
                   "envelope τ_h (solid), τ_l (dotted) against the limits (dashed).")
    else:
        caption_gain = f"the gain over the closed form is {num(gain, 1)} % of its arrival time."
        figure_text = (
            "The figure shows both plans' position, velocity and acceleration and the input "
            "envelope τ_h, τ_l the robust controller may need to follow each; dashed lines "
            "are the input limits.")
        caption = ("The closed-form and the time-optimal plans: profiles and input envelope "
                   "τ_h (solid), τ_l (dotted) against the limits (dashed).")
    return [
        _heading(2, _titles(data)["arrival"]),
        Table(("plan", "t_f (s)", "vs the closed form", "notes"), rows,
              caption="robust = every plant in the box follows the plan within the input "
                      "limits; " + caption_gain,
              align=("l", "r", "r", "l")),
        Paragraph(
            f"The robust plan is {num(lb['robust_excess_percent'], 2)} % above the lower bound, "
            "so little is left for any other controller or plan on this box. " + figure_text
        ),
        Figure("profiles.png", caption, "profiles and input envelope"),
    ]


def _solvers(data: dict) -> list[Block]:
    solve = data["solve"]
    to = solve["time_optimal"]
    ex, ca, cv = to["exact"], to["casadi"], solve["convex"]
    lo, hi = cv["bracket_s"]
    exact_t = ex["t_f_s"]
    inside = _finite(lo) and _finite(hi) and lo - 1e-9 <= exact_t <= hi + 1e-9
    start = "the paper's profile" if paper_shown(data) else "the closed-form profile"
    rows = (
        ("exact (phase plane)", num(exact_t, 6), "ref.", "–", sig(ex["solve_time_s"], 3),
         ex["message"]),
        ("CasADi / IPOPT", num(ca["t_f_s"], 6), change(exact_t, ca["t_f_s"]),
         str(ca["intervals"]), sig(ca["solve_time_s"], 3),
         f"{ca['ipopt_status']}, {ca['iterations']} iterations, max violation "
         f"{sig(ca['max_violation'], 2)}"),
        ("cvxpy restriction (upper end of the bracket)", num(hi, 6), change(exact_t, hi),
         str(cv["intervals"]), sig(cv["solve_time_s"], 3),
         f"{cv['lp_solves']} LP solves ({cv['solver']}), both ends"),
        ("cvxpy relaxation (lower end of the bracket)", num(lo, 6), change(exact_t, lo),
         str(cv["intervals"]), "(above)",
         f"bracket width {num(cv['bracket_width_percent'], 2)} %"),
    )
    return [
        _heading(2, _titles(data)["solvers"]),
        Paragraph(
            "Three independent methods on the same box: the exact phase-plane solution, the "
            f"free-final-time NLP in CasADi (started from {start}, not from the "
            "exact answer), and the cvxpy certificate, whose relaxation uses only the "
            f"envelope. The exact time lies {'inside' if inside else '**outside**'} the "
            f"certified bracket [{num(lo, 6)}, {num(hi, 6)}] s."
        ),
        Table(("method", "t_f (s)", "vs exact", "N", "solve time (s)", "notes"), rows,
              align=("l", "r", "r", "r", "r", "l")),
    ]


def _table1(data: dict) -> list[Block]:
    if not paper_shown(data) or not data.get("table1"):
        return []
    t1 = data["table1"]
    rows = []
    for label, ours_i, paper_i in TABLE1_PAIRS:
        ours, paper = t1["ours"][ours_i], t1["paper"][paper_i]
        applied = ours["max_input_applied"]
        u = num(ours["max_input"], 3) + (f" / {num(applied, 3)}" if _finite(applied) else "")
        t_f = num(ours["t_f_s"], 4) if _finite(ours["t_f_s"]) else (
            f"not within {t1['horizon_s']:g} s")
        rows.append((label, num(paper["t_f_s"], 4), t_f, num(paper["a_rad_s2"], 2),
                     num(ours["a_rad_s2"], 2), num(paper["max_input"], 4), u))
    plant = t1["plant"]
    own = ("" if data["comparison"]["paper_problem"] else
           " This is not the paper's problem (`--paper-comparison`): the paper's numbers "
           "belong to its rig, ours to this axis.")
    return [
        _heading(2, _titles(data)["table1"]),
        Paragraph(
            f"Plant: the box centre β = {sig(plant['beta'])}, α = {sig(plant['alpha'])} with "
            f"Coulomb friction of level {sig(plant['disturbance']['level'])} u; c = "
            f"{sig(t1['ours'][1]['c_per_s'])} 1/s in every row; saturation on; t_f = first "
            f"time within {t1['tolerance_counts']:g} encoder count ({sig(t1['tolerance_rad'], 4)}"
            f" rad) of r. GSMC λ = {sig(t1['gsmc_lambda_per_s'], 4)} 1/s (the largest that "
            "keeps its reference inside the envelope); its a is ẍ(0). \"sim + quantisation\" "
            f"adds the rig's encoder ({_rig(data, 'encoder_counts_per_rev')} counts/rev) and "
            f"{_rig(data, 'dac_bits')}-bit D/A; we set these rows beside the paper's "
            "experiments. docs/simulation.md explains each difference." + own
        ),
        Table(("row", "paper t_f (s)", "ours t_f (s)", "paper a (rad/s²)", "ours a (rad/s²)",
               "paper max u", "ours max u requested / applied"), tuple(rows)),
    ]


def _plan_rows(data: dict, set_label: str, block: dict) -> list[tuple[str, ...]]:
    rows = []
    labels = _plan_labels(data)
    for kind in ("paper", "time-optimal"):
        r = block[kind]
        st = r["settling_time_s"]
        rows.append((
            set_label, labels[kind], num(r["planned_t_f_s"]), seconds_or_never(st["worst"]),
            seconds_or_never(st["median"]), seconds_or_never(st["best"]), str(st["never"]),
            num(r["max_abs_u_requested"], 3), num(r["saturated_fraction_max"], 3),
        ))
    return rows


def _closed_loop(data: dict) -> list[Block]:
    loop = data["closed_loop"]
    paper = paper_shown(data)
    slow = "the paper's" if paper else "the closed-form plan"
    settings = loop["settings"]
    count = {1: "One setting", 2: "Two settings"}.get(len(settings), f"{len(settings)} settings")
    blocks: list[Block] = [
        _heading(2, _titles(data)["closed_loop"]),
        Paragraph(
            "The improved GSMC (eq 4) follows each plan on two plant sets: the 4 box vertices "
            f"× 6 disturbances (none, +D, −D, a {loop['vertex_sinusoid_hz']:g} Hz sinusoid of "
            "amplitude D, random |d| ≤ D, Coulomb D; "
            f"{settings[0]['vertices']['paper']['n_runs']} plants) and "
            f"{loop['monte_carlo']} Monte Carlo plants (seed "
            f"{loop['seed']}; β, α uniform in the box, one disturbance kind per plant, level "
            "uniform in [0, D]). Settling = from the last exit from the band "
            f"|θ − r| ≤ {loop['tolerance_counts']:g} encoder counts "
            f"({sig(loop['tolerance_rad'], 4)} rad) to the end of the {loop['horizon_s']:g} s "
            "horizon; a run outside the band at "
            "the end never settles and counts as the worst. RK4 with a zero-order hold at the "
            "controller's sample time, no quantisation. Computed with "
            "`ballscrew_opt.studies.simulate.compare_plans`."
        ),
        Paragraph(f"{count}. " + " ".join(_setting_origin(data, e) for e in settings)),
    ]
    for entry in settings:
        v, m = entry["vertices"], entry["monte_carlo"]
        rows = _plan_rows(data, f"vertices ({v['paper']['n_runs']})", v)
        rows += _plan_rows(data, f"Monte Carlo ({m['paper']['n_runs']})", m)
        ok = v["sooner_everywhere"] and m["sooner_everywhere"]
        verdict = (
            f"Plant by plant, the time-optimal plan settles sooner than {slow} on "
            f"{v['sooner_count']} of {v['paper']['n_runs']} vertex plants and on "
            f"{m['sooner_count']} of {m['paper']['n_runs']} Monte Carlo plants (a run that "
            "never settles counts as infinitely late)"
        )
        if ok:
            v_change = change(v["paper"]["settling_time_s"]["worst"],
                              v["time-optimal"]["settling_time_s"]["worst"])
            m_change = change(m["paper"]["settling_time_s"]["worst"],
                              m["time-optimal"]["settling_time_s"]["worst"])
            verdict += (f"; its worst case is {v_change} on the vertices and {m_change} over "
                        "the Monte Carlo set")
        name = entry["name"][0].upper() + entry["name"][1:]
        blocks += [
            Heading(3, f"{name}: {_setting_text(entry['setting'])}"),
            Table(("set", "plan", "planned t_f (s)", "worst settling (s)", "median (s)",
                   "best (s)", "never", "max |u| requested", "max fraction saturated"),
                  tuple(rows), align=("l", "l") + ("r",) * 7),
            Paragraph(verdict + "."),
        ]
    blocks.append(Figure(
        "settling_monte_carlo.png",
        f"Settling times of both plans over the {loop['monte_carlo']} Monte Carlo plants, "
        f"{settings[-1]['name']}; dashed: planned arrival of each plan.",
        "settling time distribution"))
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
    if paper:
        heading = "Tracking and input of each controller (the paper's Figs 3–7)"
        what = ("Each controller on the Table 1 plant (box centre, Coulomb friction D), and "
                "the time-optimal plan on the vertex set")
    else:
        heading = "Tracking error and input of each plan"
        what = ("The improved GSMC with each plan on the box-centre plant with Coulomb "
                "friction D, and the time-optimal plan on the vertex set")
    blocks += [
        Heading(3, heading),
        Paragraph(
            f"{what}; band {loop['tolerance_counts']:g} counts. Worst values over the runs of "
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
        blocks.append(Figure(
            r["file"], f"{r['label']}, {r['plants']}: tracking error θ − θ_ref with the "
            "settling band (green; a second panel zooms onto it when the error is much "
            "larger), input requested and applied against the limits (bottom); dotted: "
            "planned arrival.", r["label"]))
    return blocks


def _percent(x, digits: int = 1) -> str:
    """Signed percentage; a rounding residue (1e-14 %) prints as +0.0 %, not -0.0 %."""
    if not _finite(x):
        return "–"
    return f"{0.0 if abs(x) < 1e-9 else x:+.{digits}f} %"


def _margin_text(move: dict, base: float) -> str:
    """The planner margin a move ran with, "(raised)" when the certificate raised it."""
    margin = move.get("plan_margin")
    if margin is None:
        return "–"
    return num(margin, 3) + (" (raised)" if margin > base else "")


def _adapt_options(ad: dict) -> str:
    """What `adapt` did beyond the plain eq (4) loop (its defaults, docs/adaptive.md)."""
    parts = []
    if ad.get("certified_plans"):
        parts.append("each plan's margin is raised until the plan is certified on its box's "
                     "vertex × disturbance plants (inputs within the limits, settled)")
    if ad.get("sample_average"):
        parts.append("the law is fed f′ averaged over each hold")
    floor = ad.get("gain_floor") or []
    if any(f > 0 for f in floor):
        parts.append(f"its switching gain is floored at {sig(max(floor), 3)} u")
    if not parts:
        return ""
    text = "; ".join(parts)
    return text[0].upper() + text[1:] + "."


def _inside_sentence(ad: dict, boxes: int) -> str:
    """Whether every true plant lay inside the boxes it was planned on, and if not by how much."""
    n = ad["vertices"]["n_plants"]
    outside = sum(not m["true_plant_inside"] for m in ad["nominal"]["moves"]) + sum(
        n - m["true_plant_inside"] for m in ad["vertices"]["moves"])
    if not outside:
        return f"The true plant lies inside every box it was planned on (all {boxes} boxes)."
    excess = max([ad["nominal_outside_max_rel"]]
                 + [m["outside_max_rel"] for m in ad["vertices"]["moves"]])
    why = (" (floating-point rounding of a box edge that lies on the prior's edge, where "
           "the vertex plants sit)" if excess < 1e-12 else "")
    return (f"**The true plant lies outside {outside} of the {boxes} boxes it was planned on**, "
            f"by at most {sig(excess, 2)} of the prior box's width{why}.")


#: The adaptive section's figure (``build.adaptive_section``: the box-centre plant).
ADAPTIVE_FIGURE = "adaptive_nominal.png"
#: ... and the beta and alpha intervals of each move (``figures_report.box_intervals_figure``).
ADAPTIVE_BOX_FIGURE = "adaptive_box_intervals.png"


def _adaptive(data: dict) -> list[Block]:
    """Issue 14: the box shrinking move by move and the planned times (``--adapt-moves``)."""
    ad = data.get("adaptive")
    if not ad:
        return []
    prior = ad["prior_box"]
    nominal = ad["nominal"]
    fixed, own = ad["fixed_robust_t_f_s"], nominal["own_optimum_s"]
    u_min, u_max = ad["input_limits"]
    beta_w = prior["beta_max"] - prior["beta_min"]
    alpha_w = prior["alpha_max"] - prior["alpha_min"]

    def width(lo, hi, prior_width):
        return f"{100.0 * (hi - lo) / prior_width:.3g}" if prior_width > 0 else "–"

    rows = []
    for m in nominal["moves"]:
        box = m["box"]
        rows.append((
            str(m["move"]), "+" if m["direction"] > 0 else "−",
            f"[{sig(box['beta_min'], 6)}, {sig(box['beta_max'], 6)}]",
            f"[{sig(box['alpha_min'], 6)}, {sig(box['alpha_max'], 6)}]",
            width(box["beta_min"], box["beta_max"], beta_w),
            width(box["alpha_min"], box["alpha_max"], alpha_w),
            _margin_text(m, ad["setting"]["plan_margin"]), num(m["planned_t_f_s"], 5),
            _percent(-m["gain_vs_fixed_percent"]),
            _percent(m["above_own_optimum_percent"], 2),
            seconds_or_never(m["settling_time_s"], 5), num(m["max_abs_input"], 3),
            "yes" if m["true_plant_inside"] else "**NO**",
        ))
    vert = ad["vertices"]
    n = vert["n_plants"]
    vrows = []
    for m in vert["moves"]:
        vrows.append((
            str(m["move"]), num(m["mean_planned_t_f_s"], 5),
            _percent(-m["mean_time_saved_percent"]),
            f"{_percent(m['mean_above_own_optimum_percent'], 2)} / "
            f"{_percent(m['max_above_own_optimum_percent'], 2)}",
            f"{m['true_plant_inside']} of {n}", str(m["inconsistent_logs"]),
            str(m["never_settled"]), seconds_or_never(m["worst_settling_s"], 4),
            num(m["max_abs_input"], 3), str(m["beyond_limits"]),
            "–" if m.get("uncertified") is None else str(m["uncertified"]),
        ))
    moves = ad["moves"]
    last = nominal["moves"][-1]
    beyond = sum(m["beyond_limits"] for m in vert["moves"]) + sum(
        not m["within_limits"] for m in nominal["moves"])
    worst_u = max([m["max_abs_input"] for m in vert["moves"]]
                  + [m["max_abs_input"] for m in nominal["moves"]])
    findings = [
        f"The box-centre plant's last move (move {moves}) is planned in "
        f"{seconds_text(last['planned_t_f_s'], 5)}: {num(last['gain_vs_fixed_percent'], 1)} % "
        f"shorter than the fixed robust plan ({seconds_text(fixed, 5)}) and "
        f"{num(last['above_own_optimum_percent'], 2)} % above its own robust optimum "
        f"({seconds_text(own, 5)}: its true β and α, the same D and planner margin).",
        _inside_sentence(ad, moves * (n + 1)),
        (f"Every move's request stays within [{u_min:g}, {u_max:g}] u."
         if beyond == 0 else
         f"**{beyond} of {moves * (n + 1)} moves ask for more than the input limits** "
         f"[{u_min:g}, {u_max:g}] u (at most {num(worst_u, 3)} u; the applied input is "
         "clipped, so the sliding guarantee is lost for those samples; docs/adaptive.md "
         "explains why and what would fix it)."),
    ]
    if moves >= 3:
        third = [m for m in vert["moves"] if m["move"] == 3][0]
        findings.append(
            "Issue 14's target, move 3 within 3 % of the own optimum: box centre "
            f"{_percent(nominal['moves'][2]['above_own_optimum_percent'], 2)}, vertex plants "
            f"at most {_percent(third['max_above_own_optimum_percent'], 2)}.")
    setting = ad["setting"]
    return [
        _heading(2, _titles(data)["adaptive"]),
        Paragraph(
            f"{moves} moves back and forth (`--adapt-moves {moves}`; `bsopt adapt`, "
            "`ballscrew_opt.studies.adapt.adapt`, docs/adaptive.md). Move 1 is "
            "planned on the problem's box; the encoder log of each move (counts floored, the "
            "input held per sample) gives the set of (β, α) consistent with |d| ≤ D, which "
            "never excludes the true plant while the assumptions hold; move k + 1 is planned "
            "by the exact robust planner, with the same D, on the bounding box of that set, "
            "and the improved GSMC uses that box's estimates. " + _adapt_options(ad)
            + " Setting: the "
            f"{ad['setting_name']} ({_setting_text(setting)}), horizon {ad['horizon_s']:g} s, "
            f"band {sig(ad['tolerance_rad'], 4)} rad. Plants: the box centre without "
            f"disturbance, and the {n} vertex × disturbance plants of the closed-loop "
            "verification. The fixed robust plan (every move on the prior box) takes "
            f"{seconds_text(fixed, 5)}."),
        BulletList(tuple(findings)),
        Figure(
            ADAPTIVE_FIGURE,
            "Box-centre plant: left, the prior box (grey), the consistent set after each move "
            "(filled, zoomed in the inset) and the box the next move is planned on (dashed), "
            "the true plant (+); right, the planned time of each move and its settling time "
            "against the plant's own robust optimum and the fixed robust plan.",
            "consistent sets and planned times"),
        Figure(
            ADAPTIVE_BOX_FIGURE,
            "Box-centre plant: the β and α interval each move is planned on (move 1: the "
            "prior, off scale), the true value dotted (top), and the interval's width in % of the "
            "prior's, log scale (bottom).", "box shrinking move by move"),
        Table(("move", "dir.", "β box (u·s²/rad)", "α box (u·s/rad)", "β width %",
               "α width %", "planner margin (u)", "planned t_f (s)", "vs fixed",
               "vs own optimum", "settled (s)", "max |u| requested", "true plant inside"),
              tuple(rows),
              caption="Box-centre plant, move by move: the box the move was planned on "
                      "(width in % of the prior's), the planner margin it ran with (raised "
                      "when the setting's did not certify the plan), its planned time "
                      "against the fixed robust plan and the own optimum, when it settled, "
                      "the largest input asked.",
              align=("r", "l", "l", "l") + ("r",) * 8 + ("l",)),
        Table(("move", "mean planned t_f (s)", "vs fixed", "vs own optimum, mean / max",
               "true plant inside", "inconsistent logs", "never settled",
               "worst settling (s)", "max |u| requested", "moves beyond the limits",
               "plans not certified"),
              tuple(vrows),
              caption=f"The {n} vertex × disturbance plants, move by move (an inconsistent "
                      "log, one no plant of the set explains, keeps the box: none should "
                      "occur while |d| ≤ D).",
              align=("r",) * 11),
    ]


def _sizing(data: dict) -> list[Block]:
    sizing = data.get("sizing")
    blocks: list[Block] = [_heading(2, _titles(data)["sizing"])]
    if not sizing:
        blocks.append(Paragraph("No sizing spec was given (`--sizing SPEC`)."))
        return blocks
    paper = paper_shown(data)
    spec = sizing["spec"]
    blocks += [
        Paragraph(
            f"Spec: {spec['title']} (`{spec['source']}`; every value in [Appendix B]"
            f"(#{slug(APPENDICES['sizing_spec'])})). Every motor × screw of the catalogues "
            "(section " + _titles(data)["reproducibility"].split(".")[0] + " names them) is "
            "checked with the uncertainty box and the exact robust time-optimal plan "
            "(docs/sizing.md)."
        ),
    ]
    assumed = [a for a in sizing.get("assumptions", []) if a["source"] == "default"]
    if assumed:
        listed = "; ".join(f"`{a['key']}` = {_assumed(a)}" for a in assumed)
        blocks.append(Paragraph(
            f"**Assumptions**: the spec leaves {len(assumed)} values to their defaults, "
            f"which this sizing assumes: {listed}."))
    else:
        blocks.append(Paragraph("**Assumptions**: none; the spec gives every optional value."))
    best = sizing["best"]
    closed = "the paper's closed form" if paper else "the closed form (eq 26)"
    if best:
        rows = []
        for i, c in enumerate(best, 1):
            rows.append((
                str(i), c["name"], sig(c["rated_power_w"], 3), num(c["worst_case_time_s"]),
                num(c["closed_form_time_s"]), num(c["peak_torque_utilisation"], 3),
                num(c["rms_torque_utilisation"], 3), num(c["speed_utilisation"], 3),
                sig(c["life_h"], 3), num(c["inertia_ratio"], 2),
                f"{c['worst_other_check']} {num(c['worst_other_utilisation'], 3)}",
            ))
        blocks.append(Table(
            ("#", "motor + screw", "W", "t_wc (s)", "t_cf (s)", "T_need/T_peak",
             "RMS/rated", "speed", "life (h)", "J ratio", "worst other check"), tuple(rows),
            caption=f"{sizing['feasible']} of {sizing['candidates']} candidates pass; ranked by "
                    f"{sizing['objective']}. t_wc = worst-case time of the exact robust plan, "
                    f"t_cf = {closed} on the same axis; utilisations ≤ 1 pass "
                    "(a speed of 1.000 means the plan cruises at its limit).",
            align=("r", "l") + ("r",) * 8 + ("l",)))
    else:
        blocks.append(Paragraph(f"No candidate passes: {sizing['infeasible_reason']}."))
    blocks += _duty_cycle(sizing) + _sheet_summary(sizing)
    fails = sizing["failure_summary"]
    if fails:
        blocks.append(Table(
            ("check", "candidates failing", "nearest miss (utilisation)"),
            tuple((f["check"], str(f["failed"]), num(f["nearest_miss_utilisation"], 3))
                  for f in fails),
            caption="Why the others are rejected."))
    design = sizing.get("design", {})
    items = []
    for method, label in (("closed_form", closed), ("time_optimal", "the time-optimal plan")):
        small = design.get("smallest_motor", {}).get(method)
        if small:
            items.append(
                f"Smallest motor by {label}: {small['name']} "
                f"({sig(small['rated_power_w'], 3)} W; needs "
                f"{sig(small['required_torque_nm'], 4)} of {sig(small['peak_torque_nm'], 4)} N·m)."
            )
    lead = design.get("optimal_lead")
    if lead and "lead_m" in lead:
        bound = " (at the end of the range searched)" if lead["at_bound"] else ""
        items.append(
            f"Best lead for {lead['motor']} on a {lead['screw_diameter_m'] * 1e3:g} mm screw: "
            f"{lead['lead_m'] * 1e3:.2f} mm → {num(lead['worst_case_time_s'])} s{bound} "
            f"(catalogue lead {lead['catalogue_lead_m'] * 1e3:g} mm: "
            f"{num(lead['catalogue_worst_case_time_s'])} s)."
        )
    if items:
        blocks.append(BulletList(tuple(items)))
    if "sizing_lead.png" in data["figures"]:
        blocks.append(Figure(
            "sizing_lead.png", "Worst-case robust move time against lead for the motors of "
            "the best-ranked candidates (each on its screw's diameter); dashed: the required "
            "time; circle: the best candidate's catalogue lead; star: its optimal lead.",
            "worst-case time against lead"))
    return blocks


def _duty_cycle(sizing: dict) -> list[Block]:
    """The duty cycle the spec gives (a table), or one sentence on the default cycle."""
    spec = sizing["spec"]
    cycle = spec.get("cycle") or []
    if not cycle:
        return []
    load = spec["load"]
    if not spec.get("cycle_given"):
        move = spec["move"]
        return [Paragraph(
            f"**Duty cycle**: the spec gives none (`[[cycle]]`), so the sizing checks the "
            f"default: {move['stroke_m']:g} m in {move['move_time_s']:g} s, a dwell of "
            f"{move['dwell_s']:g} s held by the servo, the same move back and the dwell again "
            f"({len(cycle)} segments), every move with the load's "
            f"{load['mass_min_kg']:g}–{load['mass_max_kg']:g} kg.")]
    rows = []
    for i, seg in enumerate(cycle):
        move = seg["type"] == "move"
        if move:
            lo, hi = seg["mass_min_kg"], seg["mass_max_kg"]
            mass = (f"{lo:g}–{hi:g}" if lo is not None and hi is not None else
                    f"{load['mass_min_kg']:g}–{load['mass_max_kg']:g} (load)")
            way = ("forward" if seg["direction"] > 0 else "back") + (
                "" if load["orientation"] != "vertical" else
                (" (up)" if seg["direction"] > 0 else " (down)"))
        rows.append((str(i), seg["type"], sig(seg["time_s"], 6),
                     sig(seg["stroke_m"], 6) if move else "–", way if move else "–",
                     mass if move else "–", "–" if move else seg["hold"]))
    return [Table(
        ("segment", "type", "time (s)", "stroke (m)", "direction", "mass (kg)", "hold"),
        tuple(rows),
        caption="The duty cycle the spec gives (`[[cycle]]`), in order: gravity and guide "
                "resistance take their signs per move, the RMS torque runs over the whole "
                "cycle, and a dwell held by the servo holds the static load (one held by the "
                "brake needs no torque).",
        align=("r", "l", "r", "r", "l", "r", "l"))]


def _check(sheet: dict, name: str) -> dict:
    return next(c for c in sheet["checks"] if c["check"] == name)


def _against(value, unit: str, what: str) -> str:
    """"against a <what> of 6 J", or that none is given."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return f"not checked: neither the spec nor the motor row gives a {what}"
    return f"against a {what} of {sig(value, 6)} {unit}"


def _sheet_summary(sizing: dict) -> list[Block]:
    """Where the torques come from, the regeneration, and a link to the sheet."""
    sheet = sizing.get("sheet")
    if not sheet:
        return []
    energy, power = _check(sheet, "regen_energy"), _check(sheet, "regen_power")
    per_cycle = next(i["value"] for i in power["inputs"] if i["name"] == "E per cycle")
    return [Paragraph(
        f"**Calculation sheet** of the best candidate, {sheet['name']}: "
        f"[Appendix C](#{slug(APPENDICES['sheet'])}) shows every check with its formula, its "
        "inputs (value, unit and source), the result, the limit, the utilisation and the "
        "convention, as `bsopt size SPEC --sheet 1` prints it. **Profile** "
        f"`{sheet['profile']}` (`move.profile`): {sheet['profile_note']}. "
        f"**Regeneration**: {sig(energy['result'], 6)} J returned per braking (the worst "
        f"move), {_against(energy['limit'], 'J', 'drive absorption capacity')}; "
        f"{sig(per_cycle, 6)} J per cycle, on average {sig(power['result'], 6)} W, "
        f"{_against(power['limit'], 'W', 'braking-resistor rating')}. Peak mechanical "
        f"power {sig(sheet['peak_power_w'], 6)} W.")]


def _sheet_value(value) -> str:
    """A value of the sheet: a number to 6 significant digits, text as it is."""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "yes" if value else "no"
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, float) and math.isinf(value):
        return "no limit" if value > 0 else "−no limit"
    return sig(value, 6)


def _sheet_appendix(data: dict) -> list[Block]:
    """Appendix C: the calculation sheet of the best candidate, as three tables."""
    sheet = (data.get("sizing") or {}).get("sheet")
    if not sheet:
        return []
    motor, screw = sheet["motor"], sheet["screw"]
    phases = tuple(
        (str(p["segment"]), p["phase"], _sheet_value(p["duration_s"]),
         _sheet_value(p["speed_rpm"]), _sheet_value(p["axial_force_n"]),
         _sheet_value(p["torque_nm"]), _sheet_value(p["regen_energy_j"]))
        for p in sheet["cycle"])
    checks, inputs = [], []
    for k, c in enumerate(sheet["checks"], 1):
        limit = c["limit"]
        limit_text = ("none given" if limit is None or (isinstance(limit, float)
                                                        and math.isnan(limit))
                      else _sheet_value(limit))
        checks.append((str(k), c["check"], c["formula"], _sheet_value(c["result"]),
                       limit_text, c["unit"] or "–", _sheet_value(c["utilisation"]),
                       "pass" if c["passes"] else "**FAIL**", c["convention"],
                       c["note"] or "–"))
        for item in c["inputs"]:
            inputs.append((str(k), c["check"], item["name"], _sheet_value(item["value"]),
                           item["unit"] or "–", item["source"]))

    def row_source(row: dict) -> str:
        return f" (source: {row['source']})" if row.get("source") else ""

    return [
        _heading(2, APPENDICES["sheet"]),
        Paragraph(
            f"Rank {sheet['rank']}, **{sheet['name']}**: motor {motor.get('vendor', '')} "
            f"{motor.get('model', '')}{row_source(motor)}; screw {screw.get('vendor', '')} "
            f"{screw.get('model', '')}{row_source(screw)}. This is "
            "`ballscrew_opt.sizing.sheet.calculation_sheet(result, 1)`, the sheet `bsopt size "
            "SPEC --sheet 1` prints (report.json: `sizing.sheet`), numbers to 6 significant "
            f"digits. Profile `{sheet['profile']}`: {sheet['profile_note']}. Peak mechanical "
            f"power {_sheet_value(sheet['peak_power_w'])} W. Sources: `spec` a key the spec "
            "gives, `default` a key it leaves out, `catalogue` a column of the named row, "
            "`derived` computed from those."),
        Table(("segment", "phase", "t (s)", "peak n (rpm)", "F_a (N)", "T (N m)", "regen (J)"),
              phases,
              caption="Duty cycle, phase by phase: the move's peak speed, the axial load and "
                      "the torque at the motor (signed: + pushes forward or up), the energy "
                      "returned on braking.",
              align=("r", "l") + ("r",) * 5),
        Table(("#", "check", "formula", "result", "limit", "unit", "utilisation", "verdict",
               "convention", "note"), tuple(checks),
              caption="Every check: utilisation = result / limit (life: limit / result); "
                      "≤ 1 passes.",
              align=("r", "l", "l", "r", "r", "l", "r", "l", "l", "l")),
        Table(("#", "check", "input", "value", "unit", "source"), tuple(inputs),
              caption="The inputs of each check with their units and sources.",
              align=("r", "l", "l", "r", "l", "l")),
    ]


def _reproducibility(data: dict) -> list[Block]:
    meta = data["meta"]
    opts = meta["options"]
    rows = [
        ("package", f"{meta['package']} {meta['version']}"),
        ("date", meta["date_utc"]),
        ("Python", meta["python"]),
    ]
    rows += [(name, version) for name, version in meta["packages"].items()]
    rows += [
        ("platform", meta["platform"]),
        ("machine", f"{meta['machine']}, {meta['processor']}, {meta['cpu_count']} CPUs"),
        ("options", f"Monte Carlo {opts['monte_carlo']}, seed {opts['seed']}, N = "
                    f"{opts['intervals']}, comparison horizon {opts['comparison_horizon_s']:g} s,"
                    f" band {opts['tolerance_counts']:g} counts"),
    ]
    inputs = tuple((i["role"], f"`{i['path']}`", f"`{i['sha256']}`") for i in meta["inputs"])
    return [
        _heading(2, _titles(data)["reproducibility"]),
        Paragraph("The command that made this report:"),
        Code(meta["command"]),
        Table(("input", "path", "SHA-256"), inputs, align=("l", "l", "l")),
        Table(("item", "value"), tuple(rows), align=("l", "l")),
    ]


def _appendices(data: dict) -> list[Block]:
    blocks: list[Block] = [
        _heading(2, APPENDICES["parameters"]),
        Paragraph(f"Every parameter of `{data['problem']['source']}`, section by section, with "
                  "its unit (u = the problem's input unit)."),
        Table(PARAMETER_HEADERS, _parameter_rows(data), align=("l", "l", "r", "l", "l")),
    ]
    sizing = data.get("sizing")
    if sizing:
        spec = sizing["spec"]
        source = {a["key"]: a["source"] for a in sizing.get("assumptions", [])}
        rows = []
        for section in ("move", "load", "drive", "margins"):
            for key, value in spec[section].items():
                rows.append((section, key, _spec_value(value),
                             source.get(f"{section}.{key}", "spec (required)")))
        blocks += [
            _heading(2, APPENDICES["sizing_spec"]),
            Paragraph(f"Every value of `{spec['source']}` as the sizing used it; \"from\" "
                      "says whether the spec gave it, a command-line option did, or the "
                      "default was assumed. Units are in the key names."),
            Table(("section", "key", "value", "from"), tuple(rows),
                  align=("l", "l", "r", "l")),
        ]
    return blocks + _sheet_appendix(data)


def _assumed(item: dict) -> str:
    """An assumed value with its unit: "0.8", "131072 counts/rev", "no limit"."""
    value = item["value"]
    if value is None and item["key"] == "drive.lead_m":
        return "none (every catalogue lead)"
    text = _spec_value(value)
    numeric = isinstance(value, (int, float)) and math.isfinite(value)
    return f"{text} {item['unit']}" if numeric and item["unit"] else text


def _spec_value(value) -> str:
    if value is None:
        return "none"
    if isinstance(value, float):
        return "no limit" if math.isinf(value) else sig(value, 6)
    return str(value)


def report_blocks(data: dict) -> list[Block]:
    """Every section of the report, in order, then the appendices."""
    return (
        _header(data) + _summary(data) + _problem(data) + _arrival(data) + _solvers(data)
        + _table1(data) + _closed_loop(data) + _adaptive(data) + _sizing(data)
        + _reproducibility(data)
        + _appendices(data)
    )


def report_title(data: dict) -> str:
    return f"bsopt report: {data['problem']['title'] or 'design'}"
