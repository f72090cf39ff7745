"""Section 1, the problem (its core keys), and Appendix A (every parameter).

Data key ``problem``: title, source, digest, whether the controller was defaulted,
the input kind of a physical ``[axis]`` and every parameter with its unit and
meaning (the tables of :mod:`ballscrew_opt.units`). Also how the report knows the
paper's problem: by the digest of its content (:func:`is_paper_problem`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from dataclasses import asdict, fields, is_dataclass

from ballscrew_opt.problem_io import controller_defaults_note, default_problem_path, load_problem
from ballscrew_opt.report.document import Block, Paragraph, Table
from ballscrew_opt.report.section import Run, Section
from ballscrew_opt.report.sections.reproducibility import display_path
from ballscrew_opt.report.text import heading, sig, slug
from ballscrew_opt.units import meaning_of, unit_of

#: Section 1 shows these keys; Appendix A every parameter.
CORE_KEYS = ("distance_rad", "beta_min", "beta_max", "alpha_min", "alpha_max", "disturbance_max",
             "u_min", "u_max", "feedback_margin", "sample_time_s", "velocity_max_rad_s",
             "jerk_max_rad_s3")
PARAMETER_HEADERS = ("section", "key", "value", "unit", "meaning")
APPENDIX_TITLE = "Appendix A. Every parameter of the problem"
#: Optional ranges of [plant] left out of the tables when both bounds are 0 (the
#: file did not give them): dry friction, the constant load.
OPTIONAL_PAIRS = {key: pair for pair in (("coulomb_min", "coulomb_max"),
                                         ("constant_load_min", "constant_load_max"))
                  for key in pair}


def problem_parameters(problem) -> list[dict]:
    """Every parameter of the problem, section by section, with its unit.

    Every dataclass section of the problem ([move], [plant], [input], [controller],
    [limits], [rig] and any other, such as a physical description); optional
    values left out (None) are omitted except where None has a meaning.
    """
    rows = []
    for part in fields(problem):
        obj = getattr(problem, part.name)
        if not is_dataclass(obj):
            continue
        section = getattr(obj, "SECTION", part.name)
        for f in fields(obj):
            value = getattr(obj, f.name)
            if value is None and f.name != "gsmc_lambda_per_s" and section != "limits":
                continue
            pair = OPTIONAL_PAIRS.get(f.name)
            if pair is not None and all(getattr(obj, key) == 0.0 for key in pair):
                continue  # no dry friction (issue 10), no constant load: the file gave none
            text = None  # how a value that is not a number reads
            if value is None:
                text = "automatic" if f.name == "gsmc_lambda_per_s" else "none"
            elif isinstance(value, float) and math.isinf(value):
                value, text = None, "no limit"
            elif isinstance(value, str):
                value, text = None, value
            rows.append({"section": section, "key": f.name, "value": value, "text": text,
                         "unit": unit_of(f.name), "meaning": meaning_of(f.name)})
    return rows


def problem_digest(problem) -> str:
    """SHA-256 of what a problem says: every section's values, not its file.

    A copy of a problem file with other comments, layout, title or file name has
    the same digest; a changed number does not.
    """
    content = {f.name: asdict(getattr(problem, f.name)) for f in fields(problem)
               if is_dataclass(getattr(problem, f.name))}
    text = json.dumps(content, sort_keys=True, allow_nan=True, default=repr)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@functools.cache
def paper_problem_digest() -> str:
    """:func:`problem_digest` of the shipped default problem (the paper's rig)."""
    return problem_digest(load_problem(default_problem_path()))


def is_paper_problem(problem) -> bool:
    """Is this the paper's problem (by content, not by file name)?"""
    return problem_digest(problem) == paper_problem_digest()


def axis_input(problem) -> dict | None:
    """For a physical problem ([axis]): its input kind and the unit of u, else None."""
    axis = getattr(problem, "axis", None)
    if axis is None:
        return None
    from ballscrew_opt.axis import INPUT_UNITS

    unit = INPUT_UNITS.get(axis.input, ("",))[0].replace("*", "·")
    return {"kind": axis.input, "unit": unit}


def collect(run: Run) -> None:
    problem = run.problem
    run.data["problem"] = {
        "title": problem.title, "source": display_path(run.problem_path),
        "digest": problem_digest(problem),
        "controller_defaulted": problem.controller_defaulted,
        "controller_keys_defaulted": list(problem.controller_keys_defaulted),
        "plan_margin_defaulted": problem.plan_margin_defaulted,
        "controller_note": controller_defaults_note(problem),
        "axis_input": axis_input(problem),
        "parameters": problem_parameters(problem),
    }


def parameter_rows(data: dict, keys=None) -> tuple[tuple[str, ...], ...]:
    rows = []
    for p in data["problem"]["parameters"]:
        if keys is not None and p["key"] not in keys:
            continue
        value = p["value"]
        text = p["text"] if value is None else (
            sig(value, 8) if isinstance(value, float) else str(value))
        rows.append((p["section"], p["key"], text, p["unit"], p["meaning"]))
    return tuple(rows)


def rig_value(data: dict, key: str) -> str:
    """A [rig] value of the problem, as printed in its parameter table."""
    for p in data["problem"]["parameters"]:
        if p["section"] == "rig" and p["key"] == key:
            return sig(p["value"], 8)
    return "–"


def blocks(data: dict, titles: dict) -> list[Block]:
    rig = " (volts on the paper's rig)" if data["comparison"]["paper_problem"] else ""
    axis = data["problem"].get("axis_input")
    derived = ""
    if axis:
        rig = f" ({axis['unit']}: a {axis['kind']} command)"
        derived = (" The box is derived from the file's physical description [axis] "
                   "(`ballscrew_opt.axis.axis_box`, the physics sizing uses; Appendix A "
                   "lists it).")
    note = data["problem"].get("controller_note")
    if data["problem"].get("controller_defaulted"):
        defaulted = (" The file has no [controller] section: the controller values are "
                     "bsopt's defaults.")
    elif note:  # a [controller] (or [input]) that leaves keys to their defaults
        defaulted = f" Defaults used: the file's {note}."
    else:
        defaulted = ""
    return [
        heading(2, titles["problem"]),
        Paragraph(
            "The axis β θ̈ + α θ̇ = u + d with β ∈ [β_min, β_max], α ∈ [α_min, α_max], "
            f"|d| ≤ D and u ∈ [u_min, u_max]; u is the problem's input unit{rig}. The box, "
            f"the limits and the move of `{data['problem']['source']}`, with their units; "
            "[Appendix A](#" + slug(titles["parameters"]) + ") lists every parameter of "
            "the file." + derived + defaulted
        ),
        Table(PARAMETER_HEADERS, parameter_rows(data, CORE_KEYS),
              align=("l", "l", "r", "l", "l")),
    ]


def appendix_blocks(data: dict, titles: dict) -> list[Block]:
    return [
        heading(2, titles["parameters"]),
        Paragraph(f"Every parameter of `{data['problem']['source']}`, section by section, with "
                  "its unit (u = the problem's input unit)."),
        Table(PARAMETER_HEADERS, parameter_rows(data), align=("l", "l", "r", "l", "l")),
    ]


SECTION = Section("problem", "The problem", blocks, collect=collect)
APPENDIX = Section("parameters", APPENDIX_TITLE, appendix_blocks, appendix=True,
                   listed=lambda data: True)
