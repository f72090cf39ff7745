"""`bsopt table1`: the paper's Table 1 beside our closed form and simulations."""

from __future__ import annotations

from bsopt.common import (
    JsonOption,
    NoLimitOption,
    ProblemArgument,
    SubstepsOption,
    check_run_options,
    fmt,
    horizon_option,
    limit_names,
    print_json,
    read_problem,
    table_console,
)

#: (our row label, index of our row in data["ours"], index of the paper's row or None).
_PAIRS = (
    ("closed form", 0, 0),
    ("IGSMC sim", 1, 1),
    ("IGSMC sim+q", 4, 2),
    ("GSMC sim", 2, 3),
    ("GSMC sim+q", 5, 3),
    ("SMC sim", 3, 4),
    ("SMC sim+q", 6, 4),
)


def table1(problem_path: ProblemArgument = None, json_output: JsonOption = False,
           horizon: horizon_option("Simulated time of each run, s. Default: 3 s.",
                                   default_shown=False) = None,
           substeps: SubstepsOption = None, no_limit: NoLimitOption = False) -> None:
    """Reproduce Table 1: closed form, improved GSMC, GSMC and SMC (paper vs ours).

    The paper's runs: its nominal plant with Coulomb friction, with and without the
    rig's quantisation, the band of one encoder count (not --band).
    """
    from ballscrew_opt.studies.simulate import table1 as build

    check_run_options(horizon=horizon)
    names = limit_names("nominal", substeps, n="the paper's nominal plant")
    given = {} if horizon is None else {"horizon_s": horizon}  # else the library's 3 s
    data = build(read_problem(problem_path), substeps=substeps, limit=not no_limit,
                 limit_names=names, **given)
    if json_output:
        print_json(data)
        return
    from rich.table import Table

    table = Table(title="Table 1, paper | bsopt (c = 7.3787 1/s in every row)")
    # two-line headers and one value per cell keep every number whole in 80 columns
    columns = ("row", "t_f s\npaper", "t_f s\nbsopt", "a rad/s²\npaper", "a rad/s²\nbsopt",
               "max u\npaper", "u req\nbsopt", "u app\nbsopt")
    for column in columns:
        table.add_column(column, justify="left" if column == "row" else "right", no_wrap=True)
    for label, ours_i, paper_i in _PAIRS:
        ours, paper = data["ours"][ours_i], data["paper"][paper_i]
        table.add_row(
            label,
            fmt(paper["t_f_s"], 4),
            fmt(ours["t_f_s"], 4),
            fmt(paper["a_rad_s2"], 4),
            fmt(ours["a_rad_s2"], 4),
            fmt(paper["max_input"], 5),
            fmt(ours["max_input"], 4),
            fmt(ours["max_input_applied"], 4),
        )
    plant = data["plant"]
    table.caption = (
        "IGSMC = improved GSMC; sim+q = with the rig's encoder and D/A quantisation (the "
        "paper's rows there are experiments). "
        f"Plant: beta = {plant['beta']:.5g}, alpha = "
        f"{plant['alpha']:.5g} (box centre), Coulomb friction {plant['disturbance']['level']:g};"
        f" t_f = first time within {data['tolerance_counts']:g} count "
        f"({data['tolerance_rad']:.4g} rad) of r, '-' = not within {data['horizon_s']:g} s; "
        f"saturation on; GSMC lambda = {data['gsmc_lambda_per_s']:.4g} 1/s, its a = x''(0). "
        "Differences: docs/simulation.md."
    )
    table_console().print(table)
