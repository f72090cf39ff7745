"""Appendix C: the calculation sheet of the best sizing candidate.

Its data is ``sizing.sheet`` of the data tree, exactly
:func:`ballscrew_opt.sizing.sheet.calculation_sheet` (``bsopt size SPEC --sheet 1``),
set by :mod:`.sizing`; the sizing section prints its summary (:func:`sheet_summary`).
"""

from __future__ import annotations

import math

from ballscrew_opt.report.document import Block, Paragraph, Table
from ballscrew_opt.report.section import Section
from ballscrew_opt.report.text import heading, sig, slug

TITLE = "Appendix C. Calculation sheet of the best candidate"


def sheet_data(result) -> dict | None:
    """The calculation sheet of the best candidate (rank 1), None when none passes.

    Exactly :func:`ballscrew_opt.sizing.sheet.calculation_sheet` (``bsopt size
    --sheet 1``); the report prints it in Appendix C.
    """
    from ballscrew_opt.sizing.sheet import calculation_sheet

    if not len(result.ranking):
        return None
    return calculation_sheet(result, 1)


def _check(sheet: dict, name: str) -> dict:
    return next(c for c in sheet["checks"] if c["check"] == name)


def _against(value, unit: str, what: str) -> str:
    """"against a <what> of 6 J", or that none is given."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return f"not checked: neither the spec nor the motor row gives a {what}"
    return f"against a {what} of {sig(value, 6)} {unit}"


def sheet_summary(sizing: dict, titles: dict) -> list[Block]:
    """Where the torques come from, the regeneration, and a link to the sheet."""
    sheet = sizing.get("sheet")
    if not sheet:
        return []
    energy, power = _check(sheet, "regen_energy"), _check(sheet, "regen_power")
    per_cycle = next(i["value"] for i in power["inputs"] if i["name"] == "E per cycle")
    return [Paragraph(
        f"**Calculation sheet** of the best candidate, {sheet['name']}: "
        f"[Appendix C](#{slug(titles['sheet'])}) shows every check with its formula, its "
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


def blocks(data: dict, titles: dict) -> list[Block]:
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
        heading(2, titles["sheet"]),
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



SECTION = Section("sheet", TITLE, blocks, appendix=True,
                  listed=lambda data: bool((data.get("sizing") or {}).get("sheet")))
