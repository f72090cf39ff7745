"""Size an axis from Python: the library side of ``bsopt size``.

>>> from ballscrew_opt.sizing import size
>>> result = size("problems/sizing_choi_son_rig.toml")
>>> result.name(result.ranking[0])
'HG-KR053 + 1520'
>>> round(float(result.columns["worst_case_time_s"][result.ranking[0]]), 4)
0.2553

``result.to_dict(top=10)`` is the object ``bsopt size SPEC --json`` prints, and
:func:`ballscrew_opt.sizing.problem.candidate_problem` turns a ranked candidate
into a problem (``--write-problem``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from ballscrew_opt.errors import SpecError
from ballscrew_opt.sizing.catalogue import Catalogue, rows_of_model, screws_of_lead
from ballscrew_opt.sizing.design import design_summary
from ballscrew_opt.sizing.evaluate import candidate_grid, evaluate_candidates
from ballscrew_opt.sizing.result import SizingResult
from ballscrew_opt.sizing.spec import (
    OBJECTIVES,
    SizingSpec,
    default_sizing_spec_path,
    is_sizing_document,
    read_toml,
    sizing_spec_from_dict,
)


def read_sizing_spec(path: str | Path | None = None) -> SizingSpec:
    """Read a sizing file (None: the paper's rig); errors start with the file name.

    Raises
    ------
    SpecError
        Missing or bad file, or a plant problem file (no ``[load]`` section).
    """
    file = default_sizing_spec_path() if path is None else Path(path)
    data = read_toml(file)
    if not is_sizing_document(data):
        raise SpecError(f"{file}: not a sizing file (no [load] section)")
    try:
        return sizing_spec_from_dict(data, source=str(file))
    except SpecError as exc:
        raise SpecError(f"{file}: {exc}") from None


def size(
    spec: SizingSpec | str | Path | None = None,
    catalogues: Sequence[str | Path] = (),
    objective: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SizingResult:
    """Check every motor x screw of the catalogues against a sizing spec and rank them.

    Parameters
    ----------
    spec : SizingSpec, path or None
        The spec, or a sizing file to read; None is the paper's rig
        (problems/sizing_choi_son_rig.toml).
    catalogues : sequence of path
        Zero, one or two catalogue files (motor and/or screw CSV); the shipped
        catalogue fills in the kind not given.
    objective : str, optional
        Rank by ``power``, ``time`` or ``margin`` instead of ``margins.objective``.
    progress : callable(done, total), optional
        Called after each block of candidates.

    Returns
    -------
    SizingResult
        Never raises for an infeasible requirement: ``result.require_feasible()``
        does. ``result.to_dict(top)`` equals ``bsopt size --json --top TOP``.

    Raises
    ------
    SpecError
        Bad spec, catalogue, objective, or a ``drive.lead_m`` no screw has.
    """
    from ballscrew_opt.sizing.catalogue import load_catalogues

    if not isinstance(spec, SizingSpec):
        spec = read_sizing_spec(spec)
    if objective is not None:
        if objective not in OBJECTIVES:
            raise SpecError(
                f"`objective` ({objective!r}) must be one of: " + ", ".join(OBJECTIVES)
            )
        spec = spec.with_objective(objective)
    motors, screws = load_catalogues(list(catalogues))
    return size_axis(spec, motors, screws, progress)


def size_axis(spec: SizingSpec, motors: Catalogue, screws: Catalogue,
              progress: Callable[[int, int], None] | None = None,
              design: bool = True) -> SizingResult:
    """Every motor with every screw of the catalogues, checked and ranked.

    With ``drive.lead_m`` in the spec only the screws of that lead take part
    (:func:`~ballscrew_opt.sizing.catalogue.screws_of_lead`; SpecError if none has it),
    with ``drive.motor_model`` / ``screw_model`` only that motor / screw
    (:func:`~ballscrew_opt.sizing.catalogue.rows_of_model`).
    With ``design`` the result carries the continuous design of its best candidate
    (:func:`~ballscrew_opt.sizing.design.design_summary`), computed here so that
    ``to_dict`` only serialises.
    """
    import dataclasses

    screws = screws_of_lead(screws, spec.drive.lead_m)
    motors = rows_of_model(motors, spec.drive.motor_model, "drive.motor_model")
    screws = rows_of_model(screws, spec.drive.screw_model, "drive.screw_model")
    result = evaluate_candidates(spec, candidate_grid(motors, screws), motors, screws, progress)
    if design:
        result = dataclasses.replace(result, design=design_summary(result))
    return result
