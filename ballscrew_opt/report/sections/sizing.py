"""Section 7, sizing (with ``--sizing SPEC``), and Appendix B (the sizing spec).

Data key ``sizing`` (:func:`sizing_data`: every motor x screw of the catalogues
checked, the best ranked, why the others fail, the design answers and the best
candidate's calculation sheet, :mod:`.sheet`), None without a spec; the figure of
the worst-case time against lead.
"""

from __future__ import annotations

import math
from pathlib import Path

from ballscrew_opt.errors import SpecError
from ballscrew_opt.report.document import Block, BulletList, Figure, Paragraph, Table
from ballscrew_opt.report.section import Run, Section
from ballscrew_opt.report.sections.reproducibility import display_path
from ballscrew_opt.report.sections.sheet import sheet_data, sheet_summary
from ballscrew_opt.report.text import heading, num, paper_shown, section_number, sig, slug

STEP = "sizing"
#: Ranked sizing candidates listed in the report.
SIZING_TOP = 10
APPENDIX_TITLE = "Appendix B. The sizing spec"


def _read_sizing(sizing_path: Path, catalogue_paths=()):
    """The sizing spec and the (motors, screws) catalogues, read before any work."""
    from ballscrew_opt.sizing.catalogue import load_catalogues
    from ballscrew_opt.sizing.spec import load_sizing_spec

    spec = load_sizing_spec(sizing_path)
    return spec, load_catalogues(list(catalogue_paths))


def sizing_data(sizing_path: Path, spec, motors, screws):
    from ballscrew_opt.sizing.result import MARGIN_CHECKS
    from ballscrew_opt.sizing.run import size_axis

    result = size_axis(spec, motors, screws)
    summary = result.to_dict(top=SIZING_TOP)
    best = []
    for c in summary["best"]:
        checks = c["checks"]
        worst = max(MARGIN_CHECKS, key=lambda k: checks[k]["utilisation"])
        best.append({
            "name": c["name"],
            "rated_power_w": c["motor"]["rated_power_w"],
            "worst_case_time_s": c["worst_case_time_s"],
            "closed_form_time_s": c["closed_form_time_s"],
            "peak_torque_utilisation": checks["peak_torque"]["utilisation"],
            "rms_torque_utilisation": checks["rms_torque"]["utilisation"],
            "speed_utilisation": max(checks[k]["utilisation"] for k in (
                "motor_speed", "critical_speed", "dn_value", "linear_speed")),
            "life_h": c["life_h"],
            "inertia_ratio": c["inertia_ratio"],
            "worst_other_check": worst,
            "worst_other_utilisation": checks[worst]["utilisation"],
        })
    data = {
        "spec": {**summary["spec"], "source": display_path(sizing_path)},
        "assumptions": summary.get("assumptions", []),
        "required_sources": summary.get("required_sources", {}),
        "candidates": summary["candidates"],
        "feasible": summary["feasible"],
        "objective": summary["objective"],
        "best": best,
        "failure_summary": summary["failure_summary"],
        "infeasible_reason": summary["infeasible_reason"],
        "design": summary.get("design", {}),
        "checks": summary["checks"],
        "sheet": sheet_data(result),
    }
    catalogues = [("motor catalogue", Path(motors.path)), ("screw catalogue", Path(screws.path))]
    return data, result, catalogues




def _lead_curves(result) -> list:
    from ballscrew_opt.sizing.design import lead_curves

    return lead_curves(result)


def _lead_marks(sizing: dict | None) -> dict:
    """The catalogue lead and the optimum of the best candidate's motor, for the plot."""
    lead = ((sizing or {}).get("design") or {}).get("optimal_lead") or {}
    if "lead_m" not in lead:
        return {}
    return {
        "motor": lead["motor"],
        "catalogue": (lead["catalogue_lead_m"], lead["catalogue_worst_case_time_s"]),
        "optimum": (lead["lead_m"], lead["worst_case_time_s"]),
    }


def _check_sizing_file(path: Path) -> None:
    """``--sizing SPEC`` names a regular file (a FIFO, a folder, a device: one line each)."""
    import os
    import stat

    from ballscrew_opt.files import file_kind

    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise SpecError(f"--sizing {str(path)!r}: file does not exist") from None
    except OSError as exc:
        raise SpecError(f"--sizing {str(path)!r}: cannot be read ({exc.strerror or exc})"
                        ) from None
    if not stat.S_ISREG(mode):
        raise SpecError(f"--sizing {str(path)!r}: is {file_kind(mode)}; a sizing spec must be "
                        "a regular file")


def prepare(run: Run) -> None:
    """Read the spec and the catalogues before any work."""
    options = run.options
    if run.sizing_path is not None:
        run.sizing_path = Path(run.sizing_path)
        _check_sizing_file(run.sizing_path)
        run.sizing_inputs = _read_sizing(run.sizing_path, options.catalogues)
    elif options.catalogues:
        raise SpecError("`catalogues` are used by the sizing section; give a sizing spec too")


def collect(run: Run) -> None:
    run.data["sizing"] = None
    if run.sizing_path is None:
        return
    run.tick()
    spec, (motors, screws) = run.sizing_inputs
    run.data["sizing"], run.sizing_result, run.catalogues = sizing_data(
        run.sizing_path, spec, motors, screws)


def figures(run: Run) -> None:
    result = run.sizing_result
    if result is None or not len(result.ranking):
        return
    from ballscrew_opt.report.figures_report import figure_png
    from ballscrew_opt.report.figures_sizing import lead_sweep_figure

    run.images["sizing_lead.png"] = figure_png(lead_sweep_figure(
        _lead_curves(result), result.spec.move.move_time_s, result.spec.title,
        marks=_lead_marks(run.data["sizing"])))


# --- the text ---------------------------------------------------------------------------
def blocks(data: dict, titles: dict) -> list[Block]:
    sizing = data.get("sizing")
    out: list[Block] = [heading(2, titles["sizing"])]
    if not sizing:
        out.append(Paragraph("No sizing spec was given (`--sizing SPEC`)."))
        return out
    paper = paper_shown(data)
    spec = sizing["spec"]
    out += [
        Paragraph(
            f"Spec: {spec['title']} (`{spec['source']}`; every value in [Appendix B]"
            f"(#{slug(titles['sizing_spec'])})). Every motor × screw of the catalogues "
            "(section " + section_number(titles, "reproducibility") + " names them) is "
            "checked with the uncertainty box and the exact robust time-optimal plan "
            "(docs/sizing.md)."
        ),
    ]
    assumed = [a for a in sizing.get("assumptions", []) if a["source"] == "default"]
    if assumed:
        listed = "; ".join(f"`{a['key']}` = {_assumed(a)}" for a in assumed)
        out.append(Paragraph(
            f"**Assumptions**: the spec leaves {len(assumed)} values to their defaults, "
            f"which this sizing assumes: {listed}."))
    else:
        out.append(Paragraph("**Assumptions**: none; the spec gives every optional value."))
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
        out.append(Table(
            ("#", "motor + screw", "W", "t_wc (s)", "t_cf (s)", "T_need/T_peak",
             "RMS/rated", "speed", "life (h)", "J ratio", "worst other check"), tuple(rows),
            caption=f"{sizing['feasible']} of {sizing['candidates']} candidates pass; ranked by "
                    f"{sizing['objective']}. t_wc = worst-case time of the exact robust plan, "
                    f"t_cf = {closed} on the same axis; utilisations ≤ 1 pass "
                    "(a speed of 1.000 means the plan cruises at its limit).",
            align=("r", "l") + ("r",) * 8 + ("l",)))
    else:
        out.append(Paragraph(f"No candidate passes: {sizing['infeasible_reason']}."))
    out += duty_cycle(sizing) + sheet_summary(sizing, titles)
    fails = sizing["failure_summary"]
    if fails:
        out.append(Table(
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
        out.append(BulletList(tuple(items)))
    if "sizing_lead.png" in data["figures"]:
        out.append(Figure(
            "sizing_lead.png", "Worst-case robust move time against lead for the motors of "
            "the best-ranked candidates (each on its screw's diameter); dashed: the required "
            "time; circle: the best candidate's catalogue lead; star: its optimal lead.",
            "worst-case time against lead"))
    return out


def duty_cycle(sizing: dict) -> list[Block]:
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




def _assumed(item: dict) -> str:
    """An assumed value with its unit: "0.8", "131072 counts/rev", "no limit"."""
    value = item["value"]
    if value is None and item["key"] == "drive.lead_m":
        return "none (every catalogue lead)"
    if value is None and item["key"] == "load.guide_friction_force_n":
        return "none (friction_coefficient × m g)"
    if value is None and item["key"] == "load.guide_friction_force_min_n":
        return "none (= guide_friction_force_n, a known force)"
    text = spec_value(value)
    numeric = isinstance(value, (int, float)) and math.isfinite(value)
    return f"{text} {item['unit']}" if numeric and item["unit"] else text


def spec_value(value) -> str:
    if value is None:
        return "none"
    if isinstance(value, float):
        return "no limit" if math.isinf(value) else sig(value, 6)
    return str(value)




def appendix_blocks(data: dict, titles: dict) -> list[Block]:
    """Appendix B: every value of the sizing spec and where it comes from."""
    sizing = data.get("sizing")
    if not sizing:
        return []
    spec = sizing["spec"]
    source = {**sizing.get("required_sources", {}),
              **{a["key"]: a["source"] for a in sizing.get("assumptions", [])}}
    rows = []
    for section in ("move", "load", "drive", "margins"):
        for key, value in spec[section].items():
            rows.append((section, key, spec_value(value),
                         source.get(f"{section}.{key}", "spec (required)")))
    return [
        heading(2, titles["sizing_spec"]),
        Paragraph(f"Every value of `{spec['source']}` as the sizing used it; \"from\" "
                  "says whether the spec gave it, a command-line option did, the first "
                  "move of its `[[cycle]]` did, or the default was assumed. Units are in "
                  "the key names."),
        Table(("section", "key", "value", "from"), tuple(rows),
              align=("l", "l", "r", "l")),
    ]


SECTION = Section("sizing", "Sizing", blocks, prepare=prepare, collect=collect,
                  figures=figures, steps=lambda run: [STEP] if run.sizing_path else [])
APPENDIX = Section("sizing_spec", APPENDIX_TITLE, appendix_blocks, appendix=True,
                   listed=lambda data: bool(data.get("sizing")))
