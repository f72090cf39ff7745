"""Studies built on the batch simulator: plans, runs, Table 1, plan comparison.

* :func:`plan_trajectory` -- the paper's profile, the time-optimal plan (exact, or
  jerk-limited CasADi with a jerk limit) with the planner's input margin, or a plan file.
* :func:`build_controller` -- a controller by registry name.
* :func:`run` -- one batch and its metrics, as a :class:`RunReport`.
* :func:`table1` -- the paper's Table 1 beside ours.
* :func:`compare_plans` / :func:`sweep` -- item 7 of issue 4: does the
  time-optimal plan settle sooner than the paper's on every plant?

Run ``python -m ballscrew_opt.studies.simulate`` to print the sweep behind
docs/simulation.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ballscrew_opt.closed_form import closed_form_arrival
from ballscrew_opt.control.sliding import (
    ConventionalSMC,
    ImprovedGSMC,
    LuChenGSMC,
    SlidingModeController,
    controller_class,
)
from ballscrew_opt.errors import SpecError
from ballscrew_opt.simulation.batch import (
    LIMIT_NAMES,
    BatchResult,
    SimulationOptions,
    SimulationRun,
    simulate,
)
from ballscrew_opt.simulation.metrics import (
    RunMetrics,
    summarise,
)
from ballscrew_opt.simulation.plant import (
    PLANT_SETS,
    PlantSet,
    monte_carlo_plants,
    nominal_plants,
    vertex_plants,
)
from ballscrew_opt.spec import Problem
from ballscrew_opt.trajectory import Trajectory

TRAJECTORIES = ("paper", "time-optimal")


def plan_trajectory(problem: Problem, kind: str, feedback_margin: float | None = None):
    """The reference to follow: ``"paper"``, ``"time-optimal"`` or a plan file.

    Parameters
    ----------
    problem : Problem
    kind : str
        ``"paper"``: eq (8) at the closed form's t_min. ``"time-optimal"``: the
        plan of :func:`ballscrew_opt.solving.time_optimal_plan` -- the exact
        phase-plane solution, or the jerk-limited CasADi plan when the problem
        has ``limits.jerk_max_rad_s3`` (a jerk limit is never silently dropped).
        A name ending in ``.csv`` or ``.json``: a plan table read and checked by
        :func:`ballscrew_opt.plan_io.read_plan` (boundary conditions against the
        problem's move).
    feedback_margin : float, optional
        Input the planner reserves, input units (default: the problem's). A plan
        file is followed as written; the margin does not change it.

    Returns
    -------
    Trajectory

    Raises
    ------
    SpecError
        An unknown ``kind`` or a bad plan file (one line naming row and rule).
    InfeasibleError, SolverError
        The planner's outcome when it has no plan.
    """
    if kind == "paper":
        return closed_form_arrival(problem, feedback_margin).trajectory()
    if kind == "time-optimal":
        from ballscrew_opt.solving import time_optimal_plan

        return time_optimal_plan(problem, feedback_margin).require().trajectory
    if str(kind).lower().endswith((".csv", ".json")):
        from ballscrew_opt.plan_io import read_plan

        return read_plan(kind, problem)
    valid = ", ".join(TRAJECTORIES)
    raise SpecError(
        f"`trajectory` ({kind!r}) must be one of: {valid}, or a plan file (.csv or .json)"
    )


def build_controller(
    name: str,
    problem: Problem,
    trajectory: Trajectory | None = None,
    **overrides,
) -> SlidingModeController:
    """Controller ``name`` (improved-gsmc, gsmc, smc) with the problem's settings.

    ``overrides``: c_per_s, reaching_margin, boundary_layer_rad_s, saturate,
    linear_gain_kd (SMC), lambda_per_s (GSMC); None leaves the problem's value.
    """
    cls = controller_class(name)
    lam = overrides.pop("lambda_per_s", None)
    if cls is ImprovedGSMC:
        if trajectory is None:
            trajectory = plan_trajectory(problem, "paper")
        overrides.pop("linear_gain_kd", None)
        return ImprovedGSMC.from_problem(problem, trajectory, **overrides)
    if cls is LuChenGSMC:
        overrides.pop("linear_gain_kd", None)
        return LuChenGSMC.from_problem(problem, lam, **overrides)
    return ConventionalSMC.from_problem(problem, **overrides)


def plant_set(problem: Problem, name: str, n: int = 1000, seed: int = 0, **nominal) -> PlantSet:
    """Plant set by name: nominal, vertices (4 x 6 disturbance cases), monte-carlo (n)."""
    if name == "nominal":
        return nominal_plants(problem, seed=seed, **nominal)
    if name == "vertices":
        return vertex_plants(problem, seed=seed)
    if name == "monte-carlo":
        return monte_carlo_plants(problem, n, seed=seed)
    valid = ", ".join(PLANT_SETS)
    raise SpecError(f"`plants` ({name!r}) must be one of: {valid}")


def settling_band(problem: Problem, band=None, tolerance_rad: float | None = None,
                  tolerance_counts: float | None = None):
    """The settling band of a closed-loop run (a :class:`~ballscrew_opt.spec.SettlingBand`).

    ``band`` is text with a unit (``"10um"``, ``"5counts"``, ``"0.001rad"``:
    :func:`~ballscrew_opt.spec.parse_band`) or a number in rad; ``tolerance_rad`` and
    ``tolerance_counts`` are the older spellings of the same. None of them: the
    problem's ``controller.settle_band_m`` / ``settle_band_rad``, else the default
    (:func:`ballscrew_opt.spec.default_band_rad`: the larger of 10 encoder counts and
    10 um of nut travel).
    """
    from ballscrew_opt.spec import parse_band

    for name, value in (("tolerance_rad", tolerance_rad), ("tolerance_counts", tolerance_counts)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise SpecError(f"`{name}` ({value!r}) must be a finite number > 0")
    given = {}
    if band is not None:
        given.update(parse_band(band))
    if tolerance_rad is not None:
        given["band_rad"] = tolerance_rad
    if tolerance_counts is not None:
        given["band_counts"] = tolerance_counts
    return problem.settling_band(**given)


def default_tolerance_rad(problem: Problem, counts: float | None = None) -> float:
    """The settling band, rad: ``counts`` encoder counts, or the problem's band
    (:func:`settling_band`). Counts given without an encoder: SpecError."""
    return settling_band(problem, tolerance_counts=counts).rad


#: Plants whose histories :func:`run` keeps by default: the most a closed-loop
#: figure draws (``report/figures_simulation.MAX_RUNS_DRAWN``).
HISTORY_PLANTS = 24
#: ``RunReport.to_dict`` lists at most this many runs one by one (the summary
#: covers all); a million runs would be half a gigabyte of JSON.
RUNS_LISTED_MAX = 10_000


@dataclass(frozen=True)
class RunReport:
    """One batch: its metrics, summary and the histories kept, ready for JSON.

    Attributes
    ----------
    simulation : SimulationRun
    planned_arrival_s : float
    extra : dict
        Added to :meth:`to_dict`.
    """

    simulation: SimulationRun
    planned_arrival_s: float
    extra: dict = field(default_factory=dict)

    @property
    def result(self) -> BatchResult | None:
        """Histories of the plants kept (``simulation.history_index``), or None."""
        return self.simulation.history

    @property
    def metrics(self) -> RunMetrics:
        return self.simulation.metrics

    @property
    def plants(self) -> PlantSet:
        return self.simulation.plants

    @property
    def summary(self) -> dict:
        return summarise(self.metrics)

    def runs(self, limit: int | None = None) -> list[dict]:
        """Per-run metrics of the first ``limit`` runs (all: None); NaN -> null via jsonout."""
        m, plants = self.metrics, self.plants
        count = m.size if limit is None else min(m.size, limit)
        out = []
        for i in range(count):
            settle = float(m.settling_time_s[i])
            out.append({
                "index": i,
                "label": plants.labels[i] if plants.labels else f"plant {i}",
                "beta": float(plants.beta[i]),
                "alpha": float(plants.alpha[i]),
                "disturbance": plants.describe(i),
                "arrival_time_s": float(m.arrival_time_s[i]),
                "settling_time_s": settle,
                "settled": bool(math.isfinite(settle)),
                "overshoot_rad": float(m.overshoot_rad[i]),
                "final_error_rad": float(m.final_error_rad[i]),
                "max_abs_u_requested": float(m.max_abs_u_requested[i]),
                "max_abs_u_applied": float(m.max_abs_u_applied[i]),
                "saturated_fraction": float(m.saturated_fraction[i]),
                "total_variation_u": float(m.total_variation_u[i]),
            })
        return out

    def to_dict(self) -> dict:
        sim = self.simulation
        out = {
            "controller": sim.controller.describe(),
            "planned_arrival_s": self.planned_arrival_s,
            "simulation": {
                "horizon_s": sim.horizon_s,
                "substeps": sim.options.substeps,
                "encoder_counts_per_rev": sim.options.encoder_counts_per_rev,
                "dac_bits": sim.options.dac_bits,
            },
            **self.extra,
            "summary": self.summary,
            "runs": self.runs(RUNS_LISTED_MAX),
        }
        if self.metrics.size > RUNS_LISTED_MAX:
            out["runs_note"] = (
                f"runs lists the first {RUNS_LISTED_MAX} of {self.metrics.size} runs; the "
                "summary covers all"
            )
        return out


def run(
    controller: SlidingModeController,
    plants: PlantSet,
    options: SimulationOptions,
    tolerance_rad: float,
    progress=None,
    extra: dict | None = None,
    history="first",
    limit: bool = True,
) -> RunReport:
    """Simulate and measure one batch.

    Parameters
    ----------
    history : "first", "all", sequence of int or None
        Plants whose histories are kept: "first" (default) the first
        HISTORY_PLANTS, as a figure draws them; None: none (metrics only).
    limit : bool
        Refuse a request beyond the caps of :func:`~ballscrew_opt.simulation.batch.check_limits`.
    """
    if not (math.isfinite(tolerance_rad) and tolerance_rad > 0):
        raise SpecError(f"`tolerance_rad` ({tolerance_rad!r}) must be a finite number > 0")
    if isinstance(history, str) and history == "first":
        history = np.arange(min(plants.size, HISTORY_PLANTS))
    sim = simulate(controller, plants, options, tolerance_rad, history=history,
                   progress=progress, limit=limit)
    planned = controller.reference.duration_s
    if isinstance(controller, (LuChenGSMC, ConventionalSMC)):
        planned = math.nan  # these references have no planned arrival
    return RunReport(sim, planned, extra or {})


#: How the caps' messages name the inputs when the library is called directly (the
#: parameters of :func:`simulate_problem`, :func:`table1`, ``tune`` and ``adapt``: the
#: simulator's :data:`~ballscrew_opt.simulation.batch.LIMIT_NAMES` with the studies'
#: ``n``, ``quantise`` and ``moves``); the CLI gives the flags of the command run instead
#: (cli/common.limit_names, the one place they are spelled). A name None leaves that
#: input out of the message.
LIBRARY_LIMIT_NAMES = {**LIMIT_NAMES, "n": "n", "quantise": "quantise", "moves": "moves"}


def limit_names_of(names: dict | None) -> dict:
    """:data:`LIBRARY_LIMIT_NAMES` with the caller's names over them."""
    return {**LIBRARY_LIMIT_NAMES, **(names or {})}


def check_quantise(problem: Problem, quantise: bool, names: dict | None = None) -> None:
    """Refuse ``quantise`` on a problem with neither encoder nor D/A: it would change nothing.

    One rule for every closed-loop study (``simulate``, ``tune``, ``adapt``); the
    message names ``names["quantise"]`` (the CLI: ``--quantise``).
    """
    if quantise and problem.rig.encoder_counts_per_rev is None and problem.rig.dac_bits is None:
        raise SpecError(f"`{limit_names_of(names)['quantise']}` needs "
                        "`rig.encoder_counts_per_rev` or `rig.dac_bits`; the problem gives "
                        "neither, so there is nothing to quantise")


def check_run(n_plants: int, horizon_s: float, sample_time_s: float, substeps: int | None,
              history_plants: int = 0, names: dict | None = None, *,
              plants: PlantSet | None = None, runs: tuple[int, str] | None = None,
              limit: bool = True) -> None:
    """Refuse a closed-loop request before any work, naming the inputs as ``names`` does.

    The one pre-run check of every closed-loop study (simulate, table1, tune, adapt,
    report). The sample count is capped whatever ``limit`` says (the sample grid is
    held in memory: :data:`ballscrew_opt.cost.MAX_SAMPLES`); with ``limit``, the cost
    model's estimated time and memory
    (:func:`~ballscrew_opt.simulation.batch.check_request`) and, given ``plants`` and
    ``substeps``, the RK4 step's stability
    (:func:`~ballscrew_opt.simulation.batch.check_step`).

    Parameters
    ----------
    n_plants : int
        Plants of the largest batch the study runs.
    horizon_s, sample_time_s : float, s
    substeps : int or None
        None: estimated at the default (the run chooses them from the plants).
    history_plants : int
        Plants whose histories the batch keeps.
    names : dict, optional
        How the messages name the inputs (:data:`LIBRARY_LIMIT_NAMES` keys).
    plants : PlantSet, optional
        The plants, for the step's stability.
    runs : (int, str), optional
        The batch is run this many times one after the other, and what they are
        (``(3, "--moves")``): the compute adds up, the memory is one run's.
    limit : bool
        False: only the sample count is capped.
    """
    from ballscrew_opt.cost import MAX_SAMPLES, check_samples
    from ballscrew_opt.simulation.batch import check_request, check_step

    names = limit_names_of(names)
    anyway = "" if names["no_limit"] is None else f" (whatever {names['no_limit']} says)"
    check_samples(horizon_s, sample_time_s, MAX_SAMPLES, duration_name=names["horizon"],
                  sample_time_name=names["sample_time"], advice=f"ask for less{anyway}")
    if not limit:
        return
    check_request(n_plants, horizon_s, sample_time_s, substeps, history_plants, names,
                  runs=runs)
    if plants is not None and substeps is not None:
        check_step(plants, sample_time_s, substeps, names)


def simulate_problem(
    problem: Problem,
    *,
    controller: str = "improved-gsmc",
    trajectory: str | Trajectory = "paper",
    plants: str = "nominal",
    n: int = 1000,
    seed: int = 0,
    disturbance: str = "none",
    beta: float | None = None,
    alpha: float | None = None,
    horizon_s: float = 1.5,
    tolerance_rad: float | None = None,
    tolerance_counts: float | None = None,
    band=None,
    c_per_s: float | None = None,
    reaching_margin: float | None = None,
    boundary_layer_rad_s: float | None = None,
    plan_margin: float | None = None,
    smc_gain_kd: float | None = None,
    gsmc_lambda_per_s: float | None = None,
    saturate: bool = True,
    quantise: bool = False,
    substeps: int | None = None,
    history_plants: int = 0,
    limit: bool = True,
    limit_names: dict | None = None,
    progress=None,
) -> RunReport:
    """The whole ``bsopt simulate`` pipeline: plan, controller, plant set, run, metrics.

    One implementation for the command and for :func:`ballscrew_opt.simulate`
    (see there for the parameters). ``history_plants`` keeps the histories of the
    first plants (a figure's or a log's); ``limit`` refuses a request beyond the caps
    of :func:`~ballscrew_opt.simulation.batch.check_request` before any planning;
    ``limit_names`` is how those messages name the inputs (the CLI gives its flags).

    Returns
    -------
    RunReport
    """
    controller_class(controller)  # an unknown name fails before any work
    names = limit_names_of(limit_names)
    check_quantise(problem, quantise, names)
    n_plants = {"nominal": 1, "vertices": 24}.get(plants, n)
    kept = min(n_plants, history_plants)
    # before any planning, and before the plants are drawn
    check_run(n_plants, horizon_s, problem.controller.sample_time_s, substeps, kept, names,
              limit=limit)
    options = SimulationOptions(
        horizon_s,
        substeps=substeps,
        encoder_counts_per_rev=problem.rig.encoder_counts_per_rev if quantise else None,
        dac_bits=problem.rig.dac_bits if quantise else None,
    )
    settle_band = settling_band(problem, band, tolerance_rad, tolerance_counts)
    tolerance_rad = settle_band.rad
    reference = None
    label = trajectory if isinstance(trajectory, str) else "given"
    if controller == "improved-gsmc":
        reference = (trajectory if isinstance(trajectory, Trajectory)
                     else plan_trajectory(problem, str(trajectory), plan_margin))
    elif isinstance(trajectory, str) and trajectory not in TRAJECTORIES:
        plan_trajectory(problem, trajectory)  # the same one-line error for a bad name or file
    plan_envelope = None
    if reference is not None:
        from ballscrew_opt.plan_io import envelope_check

        plan_envelope = envelope_check(problem, reference, plan_margin)
    law = build_controller(
        controller, problem, reference,
        c_per_s=c_per_s, reaching_margin=reaching_margin,
        boundary_layer_rad_s=boundary_layer_rad_s, saturate=saturate,
        linear_gain_kd=smc_gain_kd, lambda_per_s=gsmc_lambda_per_s,
    )
    batch = (
        plant_set(problem, plants, n=n, seed=seed, disturbance=disturbance, beta=beta, alpha=alpha)
        if plants == "nominal"
        else plant_set(problem, plants, n, seed)
    )
    extra = {
        "trajectory": label if controller == "improved-gsmc" else None,
        "plants": plants,
        "plan_margin": plan_margin,
        "plan_envelope": plan_envelope,
        "band": settle_band.to_dict(),
    }
    options = options.resolve(batch, law.sample_time_s)
    # again with the substeps the plants chose, then the step's stability
    check_run(batch.size, horizon_s, law.sample_time_s, options.substeps, kept, names,
              plants=batch, limit=limit)
    history = np.arange(kept) if kept else None
    return run(law, batch, options, tolerance_rad, extra=extra, progress=progress,
               history=history, limit=False)


# --- Table 1 ------------------------------------------------------------------------
#: The paper's Table 1: (method, controller, t_f s, c, a rad/s^2, maximum input V).
PAPER_TABLE1 = (
    ("Closed form estimation", "", 0.6769, 7.3787, 547.3409, 5.0),
    ("Simulation", "Improved GSMC", 0.6776, 7.3787, 547.3409, 5.0173),
    ("Experiment", "Improved GSMC", 0.6879, 7.3787, 547.3409, 5.0237),
    ("Experiment", "GSMC", 0.7110, 7.3787, 547.3409, 3.9716),
    ("Experiment", "SMC", 0.8510, 7.3787, math.nan, 5.6398),
)
#: Table 1 arrival: first time within 1 encoder count of r. The paper's simulated
#: 0.6776 s is 0.04 % from its closed-form 0.6769 s, tighter than a 10-count band
#: allows (the reference itself enters 10 counts 15 ms before t_f).
TABLE1_TOLERANCE_COUNTS = 1.0
TABLE1_HORIZON_S = 3.0


def table1(problem: Problem, horizon_s: float = TABLE1_HORIZON_S,
           substeps: int | None = None, limit: bool = True,
           limit_names: dict | None = None) -> dict:
    """The paper's Table 1 beside ours.

    Our rows: the closed form, and simulations of the improved GSMC, GSMC and SMC
    on the nominal plant (beta_hat, alpha_hat) with Coulomb friction of level D,
    without and with the rig's encoder and D/A quantisation, saturation on,
    arrival = first time within TABLE1_TOLERANCE_COUNTS of r.

    Parameters
    ----------
    problem : Problem
    horizon_s : float, s
        Simulated time of each run.
    substeps : int, optional
        RK4 steps per sample (default: chosen from the plant).
    limit : bool, default True
        Refuse runs beyond the request caps (docs/simulation.md) before any.
    limit_names : dict, optional
        How those messages name the inputs (:data:`LIBRARY_LIMIT_NAMES` keys).
    """
    cf = closed_form_arrival(problem)
    tol = default_tolerance_rad(problem, TABLE1_TOLERANCE_COUNTS)
    plants = nominal_plants(problem, disturbance="coulomb")
    ts = problem.controller.sample_time_s
    chosen = substeps if substeps is not None else SimulationOptions(horizon_s).resolve(
        plants, ts).substeps
    check_run(plants.size, horizon_s, ts, chosen, plants.size,
              {"n": "the nominal plant", **(limit_names or {})}, plants=plants, limit=limit)
    trajectory = cf.trajectory()
    rows = [{
        "method": "Closed form estimation", "controller": "", "t_f_s": cf.t_min_s,
        "c_per_s": problem.controller.c, "a_rad_s2": cf.acceleration_rad_s2,
        "max_input": cf.max_input, "max_input_applied": math.nan,
    }]
    for rig_like in (False, True):
        options = SimulationOptions(
            horizon_s, substeps=substeps,
            encoder_counts_per_rev=problem.rig.encoder_counts_per_rev if rig_like else None,
            dac_bits=problem.rig.dac_bits if rig_like else None,
        )
        method = "Simulation, quantised" if rig_like else "Simulation"
        for name, label in (("improved-gsmc", "Improved GSMC"), ("gsmc", "GSMC"),
                            ("smc", "SMC")):
            controller = build_controller(name, problem, trajectory)
            report = run(controller, plants, options, tol, limit=False)  # checked above
            m = report.metrics
            accel = trajectory.acceleration_rad_s2 if name == "improved-gsmc" else math.nan
            if name == "gsmc":
                accel = float(controller.reference.sample(0.0).acceleration_rad_s2[0])
            rows.append({
                "method": method, "controller": label,
                "t_f_s": float(m.arrival_time_s[0]), "c_per_s": controller.c_per_s,
                "a_rad_s2": accel, "max_input": float(m.max_abs_u_requested[0]),
                "max_input_applied": float(m.max_abs_u_applied[0]),
                "settling_time_s": float(m.settling_time_s[0]),
            })
    paper = [dict(zip(("method", "controller", "t_f_s", "c_per_s", "a_rad_s2", "max_input"),
                      row, strict=True)) for row in PAPER_TABLE1]
    gsmc = LuChenGSMC.from_problem(problem)
    return {
        "paper": paper,
        "ours": rows,
        "plant": {"beta": float(plants.beta[0]), "alpha": float(plants.alpha[0]),
                  "disturbance": plants.describe(0)},
        "tolerance_rad": tol,
        "tolerance_counts": TABLE1_TOLERANCE_COUNTS,
        "gsmc_lambda_per_s": gsmc.lambda_per_s,
        "horizon_s": horizon_s,
    }


# --- item 7: does the time-optimal plan settle sooner? ---------------------------------
@dataclass(frozen=True)
class Setting:
    """A controller setting for the plan comparison (input units, rad/s, 1/s)."""

    reaching_margin: float
    boundary_layer_rad_s: float
    c_per_s: float
    plan_margin: float


def compare_plans(
    problem: Problem,
    setting: Setting,
    plants: PlantSet,
    horizon_s: float = 1.5,
    tolerance_rad: float | None = None,
    substeps: int | None = None,
    limit: bool = True,
) -> dict:
    """Both plans under one setting on one plant set: per-plan metrics and the verdict.

    ``limit``: refuse a batch beyond the request caps
    (:func:`~ballscrew_opt.simulation.batch.check_limits`).

    Returns
    -------
    dict
        ``{"paper": RunMetrics, "time-optimal": RunMetrics, "t_f": {...},
        "sooner_everywhere": bool}``; "sooner" compares settling times plant by
        plant (a plant that never settles counts as +inf).
    """
    tol = settling_band(problem, tolerance_rad=tolerance_rad).rad
    options = SimulationOptions(horizon_s, substeps=substeps)
    out: dict = {"t_f": {}}
    for kind in TRAJECTORIES:
        trajectory = plan_trajectory(problem, kind, setting.plan_margin)
        controller = ImprovedGSMC.from_problem(
            problem, trajectory, c_per_s=setting.c_per_s,
            reaching_margin=setting.reaching_margin,
            boundary_layer_rad_s=setting.boundary_layer_rad_s,
        )
        out[kind] = simulate(controller, plants, options, tol, limit=limit).metrics
        out["t_f"][kind] = trajectory.duration_s
    a = np.nan_to_num(out["time-optimal"].settling_time_s, nan=np.inf)
    b = np.nan_to_num(out["paper"].settling_time_s, nan=np.inf)
    out["sooner_everywhere"] = bool(np.all(a < b))
    return out


def _stats(values: np.ndarray) -> tuple[float, float, int]:
    v = np.nan_to_num(values, nan=np.inf)
    return float(np.max(v)), float(np.median(v)), int(np.sum(~np.isfinite(v)))


def sweep(problem: Problem, settings, plants: PlantSet, **kwargs) -> list[dict]:
    """:func:`compare_plans` for each setting; one row of numbers per setting."""
    rows = []
    for setting in settings:
        cmp = compare_plans(problem, setting, plants, **kwargs)
        row = {"setting": setting, "t_f": cmp["t_f"], "sooner_everywhere":
               cmp["sooner_everywhere"]}
        for kind in TRAJECTORIES:
            m = cmp[kind]
            worst, median, never = _stats(m.settling_time_s)
            row[kind] = {
                "worst_settling_s": worst, "median_settling_s": median, "never": never,
                "max_abs_u_requested": float(np.max(m.max_abs_u_requested)),
                "saturated_fraction_max": float(np.max(m.saturated_fraction)),
            }
        rows.append(row)
    return rows


def _print_sweep() -> None:  # pragma: no cover - a script for the docs
    import itertools

    from ballscrew_opt.problem_io import load_problem

    problem = load_problem()
    plants = vertex_plants(problem)
    settings = [
        Setting(eta, phi, c, margin)
        for eta, phi, c in itertools.product((0.0, 0.05, 0.1, 0.2), (0.0, 0.5, 1.0, 2.0),
                                             (7.3787, 15.0, 30.0))
        for margin in sorted({0.0, eta, eta + 0.1})
    ]
    for row in sweep(problem, settings, plants):
        s = row["setting"]
        p, t = row["paper"], row["time-optimal"]
        print(
            f"eta={s.reaching_margin:<5g} phi={s.boundary_layer_rad_s:<4g} c={s.c_per_s:<7g} "
            f"margin={s.plan_margin:<5g} | paper tf={row['t_f']['paper']:.4f} worst="
            f"{p['worst_settling_s']:.4f} med={p['median_settling_s']:.4f} nev={p['never']} "
            f"umax={p['max_abs_u_requested']:.3f} | opt tf={row['t_f']['time-optimal']:.4f} "
            f"worst={t['worst_settling_s']:.4f} med={t['median_settling_s']:.4f} "
            f"nev={t['never']} umax={t['max_abs_u_requested']:.3f} | "
            f"sooner={row['sooner_everywhere']}",
            flush=True,
        )


if __name__ == "__main__":  # pragma: no cover
    _print_sweep()
