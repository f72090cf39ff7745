"""`bsopt report`: solve, simulate and size into one reproducible report folder."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Annotated

import typer

from bsopt.common import (
    BandOption,
    NoLimitOption,
    ProblemArgument,
    SubstepsOption,
    check_band,
    limit_names,
)

SizingOption = Annotated[
    Path | None,
    typer.Option(
        "--sizing", metavar="SPEC", show_default=False,
        help="Sizing spec (problems/sizing_*.toml) for the sizing section; none: no sizing.",
    ),
]
OutputOption = Annotated[
    Path,
    typer.Option("--output", "-o", metavar="DIR",
                 help="Report folder (absent or empty; --force replaces it)."),
]
CatalogueOption = Annotated[
    list[Path] | None,
    typer.Option(
        "--catalogue", metavar="CSV", show_default=False,
        help="Motor or screw catalogue (CSV) for the sizing; give twice for both. "
        "Default: the shipped ones.",
    ),
]
PaperOption = Annotated[
    bool,
    typer.Option(
        "--paper-comparison", metavar="",
        help="Set the paper's Table 1, plan and controllers beside ours for any problem "
        "(always there for the paper's own problem).",
    ),
]
TuneOption = Annotated[
    bool,
    typer.Option(
        "--tune", metavar="",
        help="Tune the controller (bsopt tune) and verify that setting too, even when the "
        "problem file has a controller section (without one it is always tuned).",
    ),
]
AdaptOption = Annotated[
    int,
    typer.Option(
        "--adapt-moves", metavar="K",
        help="Add the adaptive section: K moves, each re-planned on the box the earlier "
        "moves identified (bsopt adapt); 0: none.",
    ),
]


def command_line(problem_path: Path | None, sizing: Path | None, output: Path, force: bool,
                 monte_carlo: int, seed: int, intervals: int, catalogues=(),
                 paper_comparison: bool = False, tune: bool = False,
                 adapt_moves: int = 0, band: str | None = None, substeps: int | None = None,
                 no_limit: bool = False) -> str:
    """The command that reproduces this report, every option spelled out."""
    words = ["bsopt", "report"]
    if problem_path is not None:
        words.append(str(problem_path))
    if sizing is not None:
        words += ["--sizing", str(sizing)]
    for path in catalogues:
        words += ["--catalogue", str(path)]
    words += ["-o", str(output), "--monte-carlo", str(monte_carlo), "--seed", str(seed),
              "--intervals", str(intervals)]
    if paper_comparison:
        words.append("--paper-comparison")
    if tune:
        words.append("--tune")
    if adapt_moves:
        words += ["--adapt-moves", str(adapt_moves)]
    if band is not None:
        words += ["--band", band]
    if substeps is not None:
        words += ["--substeps", str(substeps)]
    if no_limit:
        words.append("--no-limit")
    if force:
        words.append("--force")
    return shlex.join(words)


def report(
    problem_path: ProblemArgument = None,
    sizing: SizingOption = None,
    output: OutputOption = ...,
    force: Annotated[
        bool, typer.Option("--force", metavar="",
                           help="Replace a non-empty DIR (atomically, when done).")
    ] = False,
    monte_carlo: Annotated[
        int, typer.Option("--n", "--monte-carlo", help="Monte Carlo plants of the verification.")
    ] = 1000,
    seed: Annotated[int, typer.Option(help="Seed of the Monte Carlo plants and random d.")] = 0,
    intervals: Annotated[
        int, typer.Option("--intervals", "-N", help="Intervals N of the CasADi and cvxpy plans.")
    ] = 200,
    catalogue: CatalogueOption = None,
    paper_comparison: PaperOption = False,
    tune: TuneOption = False,
    adapt_moves: AdaptOption = 0,
    band: BandOption = None,
    substeps: SubstepsOption = None,
    no_limit: NoLimitOption = False,
) -> None:
    """Write DIR/report.md, DIR/report.html (self-contained), report.json and the figures."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from ballscrew_opt.errors import SpecError
    from ballscrew_opt.report.build import ReportOptions
    from ballscrew_opt.report.writer import build_report, check_output_dir

    check_band(band)
    catalogues = tuple(catalogue or ())
    if catalogues and sizing is None:
        raise SpecError("--catalogue is used by the sizing section; give --sizing SPEC too")
    options = ReportOptions(
        monte_carlo=monte_carlo, seed=seed, intervals=intervals,
        command=command_line(problem_path, sizing, output, force, monte_carlo, seed, intervals,
                             catalogues, paper_comparison, tune, adapt_moves, band,
                             substeps, no_limit),
        paper_comparison=paper_comparison, tune=tune, catalogues=catalogues,
        adapt_moves=adapt_moves, band=band, substeps=substeps, limit=not no_limit,
        # the Monte Carlo count has two spellings; the report names its own horizons
        limit_names=limit_names("monte-carlo", substeps, n="--n or --monte-carlo",
                                moves="--adapt-moves"),
    )
    check_output_dir(output, force)
    console = Console(stderr=True)
    # Off when stderr is not a terminal: a pipe or log gets no bar residue, and an
    # error stays one line.
    with Progress(TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                  console=console, transient=True, disable=not console.is_terminal) as bar:
        task = bar.add_task("report", total=None)

        def progress(description: str, done: int, total: int) -> None:
            bar.update(task, description=description, completed=done, total=total)

        written = build_report(output, problem_path, sizing, options, force, progress)
    typer.echo(f"wrote {written / 'report.md'}, report.html, report.json and the figures")
