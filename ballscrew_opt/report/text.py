"""How the report writes numbers, names and headings (shared by every section).

Every number printed is read from the data tree of one run; these helpers only
format it, or take a difference or a percentage of two such numbers.
"""

from __future__ import annotations

import math
import re

from ballscrew_opt.report.document import Heading

#: The two plans, as the report names them beside the paper and for any other axis.
PLAN_LABELS = {"paper": "paper's plan (eq 8, closed form)", "time-optimal": "time-optimal (exact)"}
OWN_PLAN_LABELS = {"paper": "closed-form plan", "time-optimal": "time-optimal (exact)"}


def finite(x) -> bool:
    return x is not None and isinstance(x, (int, float)) and math.isfinite(x)


def num(x, digits: int = 4) -> str:
    """A number to ``digits`` decimals, '–' when missing."""
    return f"{x:.{digits}f}" if finite(x) else "–"


def sig(x, digits: int = 5) -> str:
    """A number to ``digits`` significant digits, '–' when missing."""
    return f"{x:.{digits}g}" if finite(x) else "–"


def seconds_or_never(x, digits: int = 4) -> str:
    return f"{x:.{digits}f}" if finite(x) else "never"


def seconds_text(x, digits: int = 4) -> str:
    """For prose: "0.4326 s", or "never"."""
    return f"{x:.{digits}f} s" if finite(x) else "never"


def change(reference, value) -> str:
    """value against reference in %, signed (negative = shorter)."""
    if not (finite(reference) and finite(value)) or reference == 0:
        return "–"
    return f"{100.0 * (value - reference) / reference:+.1f} %"


def by_sign(x, more: str, less: str, same: str, digits: int = 1) -> str:
    """A signed percentage in words: "0.8 % {more}" when x > 0, "0.8 % {less}" when x < 0,
    ``same`` when it rounds to 0 at ``digits`` decimals ('–' when missing)."""
    if not finite(x):
        return f"– % {more}"
    size = f"{abs(x):.{digits}f}"
    if float(size) == 0.0:
        return same
    return f"{size} % {more if x > 0 else less}"


def shorter_or_longer(saved_percent, digits: int = 1) -> str:
    """A time against a reference, from how much shorter it is in % of the reference:
    "0.8 % shorter than", "0.8 % longer than" (a negative saving), or "as long as"."""
    return by_sign(saved_percent, "shorter than", "longer than", "as long as", digits)


def above_or_below(above_percent, digits: int = 2) -> str:
    """"0.12 % above", "0.12 % below" or "at" (a time against an optimum)."""
    return by_sign(above_percent, "above", "below", "at", digits)


def percent(x, digits: int = 1) -> str:
    """Signed percentage; a rounding residue (1e-14 %) prints as +0.0 %, not -0.0 %."""
    if not finite(x):
        return "–"
    return f"{0.0 if abs(x) < 1e-9 else x:+.{digits}f} %"


def slug(text: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces -> '-'."""
    text = re.sub(r"[^\w\- ]", "", text.strip().lower())
    return text.replace(" ", "-")


def heading(level: int, text: str) -> Heading:
    """A heading with the anchor GitHub gives it."""
    return Heading(level, text, slug(text))


def section_number(titles: dict, key: str) -> str:
    """The number of a section ("7" of "7. Reproducibility")."""
    return titles[key].split(".")[0]


def paper_shown(data: dict) -> bool:
    """Does this report set the paper beside ours (its problem, or --paper-comparison)?"""
    return bool(data["comparison"]["paper_shown"])


def plan_labels(data: dict) -> dict[str, str]:
    return PLAN_LABELS if paper_shown(data) else OWN_PLAN_LABELS


def closed_form_name(data: dict) -> str:
    return "the paper's closed form (eq 26)" if paper_shown(data) else "the closed form (eq 26)"


def setting_text(s: dict) -> str:
    """A controller setting in one line: η, φ, c and the planner margin."""
    return (f"η = {s['reaching_margin']:g} u, φ = {s['boundary_layer_rad_s']:g} rad/s, "
            f"c = {s['c_per_s']:g} 1/s, planner margin {s['plan_margin']:g} u")
