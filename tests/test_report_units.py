"""Every key of a problem's sections has a unit (or is listed as unitless) in
ballscrew_opt/units.py, the table the report's parameter tables print."""

from __future__ import annotations

import dataclasses
import typing

import pytest

from ballscrew_opt import spec
from ballscrew_opt.report.sections.problem import problem_parameters
from ballscrew_opt.units import MEANINGS, NO_UNIT, UNITLESS, UNITS, meaning_of, unit_of


def _section_classes() -> list[type]:
    hints = typing.get_type_hints(spec.Problem, vars(spec))
    out = []
    for field in dataclasses.fields(spec.Problem):
        for kind in typing.get_args(hints[field.name]) or (hints[field.name],):
            if dataclasses.is_dataclass(kind):
                out.append(kind)
    return out


@pytest.mark.parametrize("section", _section_classes(), ids=lambda c: c.SECTION)
def test_every_key_of_the_spec_has_a_unit(section):
    for field in dataclasses.fields(section):
        assert unit_of(field.name) != NO_UNIT or field.name in UNITLESS, (
            f"[{section.SECTION}] {field.name}: give it a unit in ballscrew_opt/units.py "
            "(UNITS) or list it in UNITLESS")


def test_the_tables_name_only_keys_of_the_spec():
    keys = {f.name for c in _section_classes() for f in dataclasses.fields(c)}
    assert set(UNITS) <= keys and set(MEANINGS) <= keys and UNITLESS <= keys


def test_units_by_table_by_name_and_none():
    assert unit_of("beta_min") == "u·s²/rad"  # the table
    assert unit_of("guide_damping_min_ns_m") == "N·s/m"  # the name's ending
    assert unit_of("screw_efficiency") == NO_UNIT and meaning_of("lead_m") == "screw lead"


def test_optional_ranges_are_left_out_only_when_the_file_gives_none():
    from ballscrew_opt import default_problem_path, load_problem

    problem = load_problem(default_problem_path())
    keys = [row["key"] for row in problem_parameters(problem)]
    assert not {"coulomb_min", "coulomb_max", "constant_load_min", "constant_load_max"} & set(keys)
    loaded = dataclasses.replace(problem, plant=dataclasses.replace(
        problem.plant, coulomb_max=0.02, constant_load_max=0.1))
    rows = {row["key"]: row for row in problem_parameters(loaded)}
    assert rows["coulomb_min"]["value"] == 0.0 and rows["constant_load_max"]["value"] == 0.1
    assert rows["constant_load_min"]["unit"] == "u" and rows["coulomb_max"]["meaning"]
