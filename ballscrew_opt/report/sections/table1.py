"""Section 4 (beside the paper only): the paper's Table 1 beside ours.

Data key ``table1``: :func:`ballscrew_opt.studies.simulate.table1` (``bsopt table1``),
None when the paper is not shown.
"""

from __future__ import annotations

from ballscrew_opt.report.document import Block, Paragraph, Table
from ballscrew_opt.report.section import Run, Section
from ballscrew_opt.report.sections.problem import rig_value
from ballscrew_opt.report.text import finite, heading, num, paper_shown, sig

STEP = "Table 1 (closed form, IGSMC, GSMC, SMC)"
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


def collect(run: Run) -> None:
    from ballscrew_opt.studies import simulate as study

    run.data["table1"] = None
    if run.with_paper:
        run.tick()
        options = run.options
        run.data["table1"] = study.table1(run.problem, substeps=options.substeps,
                                          limit=options.limit,
                                          limit_names={**(options.limit_names or {}),
                                                       "n": "Table 1's nominal plant"})


def blocks(data: dict, titles: dict) -> list[Block]:
    if not paper_shown(data) or not data.get("table1"):
        return []
    t1 = data["table1"]
    rows = []
    for label, ours_i, paper_i in TABLE1_PAIRS:
        ours, paper = t1["ours"][ours_i], t1["paper"][paper_i]
        applied = ours["max_input_applied"]
        u = num(ours["max_input"], 3) + (f" / {num(applied, 3)}" if finite(applied) else "")
        t_f = num(ours["t_f_s"], 4) if finite(ours["t_f_s"]) else (
            f"not within {t1['horizon_s']:g} s")
        rows.append((label, num(paper["t_f_s"], 4), t_f, num(paper["a_rad_s2"], 2),
                     num(ours["a_rad_s2"], 2), num(paper["max_input"], 4), u))
    plant = t1["plant"]
    own = ("" if data["comparison"]["paper_problem"] else
           " This is not the paper's problem (`--paper-comparison`): the paper's numbers "
           "belong to its rig, ours to this axis.")
    return [
        heading(2, titles["table1"]),
        Paragraph(
            f"Plant: the box centre β = {sig(plant['beta'])}, α = {sig(plant['alpha'])} with "
            f"Coulomb friction of level {sig(plant['disturbance']['level'])} u; c = "
            f"{sig(t1['ours'][1]['c_per_s'])} 1/s in every row; saturation on; t_f = first "
            f"time within {t1['tolerance_counts']:g} encoder count ({sig(t1['tolerance_rad'], 4)}"
            f" rad) of r. GSMC λ = {sig(t1['gsmc_lambda_per_s'], 4)} 1/s (the largest that "
            "keeps its reference inside the envelope); its a is ẍ(0). \"sim + quantisation\" "
            f"adds the rig's encoder ({rig_value(data, 'encoder_counts_per_rev')} counts/rev) "
            f"and {rig_value(data, 'dac_bits')}-bit D/A; we set these rows beside the paper's "
            "experiments. docs/simulation.md explains each difference." + own
        ),
        Table(("row", "paper t_f (s)", "ours t_f (s)", "paper a (rad/s²)", "ours a (rad/s²)",
               "paper max u", "ours max u requested / applied"), tuple(rows)),
    ]


SECTION = Section("table1", "The paper's Table 1 beside ours", blocks, needs="paper",
                  collect=collect, steps=lambda run: [STEP] if run.with_paper else [])
