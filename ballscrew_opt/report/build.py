"""`bsopt report`: one run of solve, simulate and size, collected into one data tree.

:func:`collect` runs everything once and returns the numbers (a JSON-ready dict,
written as ``report.json``) and the figures (PNG bytes). :mod:`.content` turns
those numbers into blocks; :mod:`.markdown` and :mod:`.html` render the blocks;
:mod:`.writer` writes them atomically. No number is computed twice, so the
Markdown, the HTML and the JSON of one report agree by construction.

The report speaks of the paper (its Table 1, "the paper's plan", the recommended
setting of docs/simulation.md) only for the paper's problem, recognised by the
digest of its content (:func:`is_paper_problem`), or when asked
(``paper_comparison``). Any other axis is described in its own terms, with its own
controller setting or one tuned for it (:func:`closed_loop_settings`).

matplotlib is imported only inside the figure functions (Agg backend).
"""

from __future__ import annotations

import datetime
import functools
import hashlib
import json
import math
import os
import platform
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields, is_dataclass
from importlib import metadata
from pathlib import Path

import numpy as np

import ballscrew_opt
from ballscrew_opt.errors import InfeasibleError, SolverError, SpecError
from ballscrew_opt.problem_io import default_problem_path, load_problem
from ballscrew_opt.report.content import ADAPTIVE_BOX_FIGURE, ADAPTIVE_FIGURE
from ballscrew_opt.simulation.batch import SimulationOptions
from ballscrew_opt.simulation.metrics import DEFAULT_TOLERANCE_COUNTS, summarise
from ballscrew_opt.simulation.plant import (
    VERTEX_SINUSOID_HZ,
    PlantSet,
    monte_carlo_plants,
    nominal_plants,
    vertex_plants,
)
from ballscrew_opt.studies import simulate as study

#: The closed-loop setting docs/simulation.md recommends for the time-optimal plan
#: (item 7): reaching margin eta (input units), boundary layer phi (rad/s), slope
#: c (1/s) and the input the planner reserves (input units). The best worst case
#: of its 132-setting sweep with no vertex plant left unsettled and no request
#: beyond the limits.
RECOMMENDED_SETTING = study.Setting(
    reaching_margin=0.1, boundary_layer_rad_s=2.0, c_per_s=30.0, plan_margin=0.2
)
#: Horizon of the plan comparison, s (the one docs/simulation.md uses).
COMPARISON_HORIZON_S = 1.5
#: Horizons of the closed-loop figures, s: the improved GSMC's moves end by 0.7 s;
#: the GSMC's exponential reference and the SMC's e^(-ct) tail need longer.
FIGURE_HORIZON_S = {"improved-gsmc": 1.0, "gsmc": 2.5, "smc": 2.5}
#: Monte Carlo plants of the committed report (``--monte-carlo``).
DEFAULT_MONTE_CARLO = 1000
#: Ranked sizing candidates listed in the report.
SIZING_TOP = 10
#: Motors drawn in the lead sweep, and the leads swept (m).
#: Packages whose versions the report records.
RECORDED_PACKAGES = ("numpy", "scipy", "casadi", "cvxpy", "clarabel", "matplotlib")

#: Steps shown by the progress bar (those a run needs, in this order; see :func:`steps`).
STEPS = (
    "solving (closed form, exact, CasADi, cvxpy, bounds)",
    "Table 1 (closed form, IGSMC, GSMC, SMC)",
    "tuning the controller (bsopt tune)",
    "closed loop: problem setting, vertex set",
    "closed loop: problem setting, Monte Carlo set",
    "closed loop: recommended setting, vertex set",
    "closed loop: recommended setting, Monte Carlo set",
    "closed-loop figures",
    "sizing",
    "adaptive re-planning (identification, K moves)",
    "drawing figures",
)
#: Largest ``--adapt-moves`` (as ``bsopt adapt --moves``).
ADAPT_MOVES_MAX = 100

Progress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class ReportOptions:
    """What one report runs.

    Parameters
    ----------
    monte_carlo : int
        Monte Carlo plants (>= 1).
    seed : int
        Seed of the Monte Carlo plants and of the random disturbances.
    intervals : int
        N of the CasADi and cvxpy plans (>= 2).
    command : str or None
        The command line recorded in the report (None: ``sys.argv`` joined).
    paper_comparison : bool
        Set the paper's Table 1 and its plan, controllers and recommended setting
        beside ours even when the problem is not the paper's (for the paper's
        problem they are always there).
    tune : bool
        Run :func:`ballscrew_opt.studies.tune.tune` even when the problem file
        gives a ``[controller]`` (without one it always runs).
    catalogues : tuple of path
        Motor and/or screw catalogue files for the sizing (the shipped ones for
        the rest), as ``bsopt size --catalogue``.
    adapt_moves : int
        K moves of the adaptive section (issue 14: each move re-planned on the box
        the earlier moves identified, :func:`ballscrew_opt.studies.adapt.adapt`);
        0 (default): no adaptive section.
    """

    monte_carlo: int = DEFAULT_MONTE_CARLO
    seed: int = 0
    intervals: int = 200
    command: str | None = None
    paper_comparison: bool = False
    tune: bool = False
    catalogues: tuple = ()
    adapt_moves: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.monte_carlo, bool) or not (
            isinstance(self.monte_carlo, int) and self.monte_carlo >= 1
        ):
            raise SpecError(f"`--monte-carlo` ({self.monte_carlo!r}) must be a whole number >= 1")
        if isinstance(self.seed, bool) or not (isinstance(self.seed, int) and self.seed >= 0):
            raise SpecError(f"`--seed` ({self.seed!r}) must be a whole number >= 0")
        if isinstance(self.intervals, bool) or not (
            isinstance(self.intervals, int) and self.intervals >= 2
        ):
            raise SpecError(f"`--intervals` ({self.intervals!r}) must be a whole number >= 2")
        if isinstance(self.adapt_moves, bool) or not (
            isinstance(self.adapt_moves, int) and 0 <= self.adapt_moves <= ADAPT_MOVES_MAX
        ):
            raise SpecError(f"`--adapt-moves` ({self.adapt_moves!r}) must be a whole number "
                            f"from 0 (no adaptive section) to {ADAPT_MOVES_MAX}")


@dataclass(frozen=True)
class ReportData:
    """One run: ``data`` (JSON-ready numbers) and ``images`` (PNG bytes by file name)."""

    data: dict
    images: dict[str, bytes]


# --- metadata -----------------------------------------------------------------------
def sha256_of(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _package_data_folders() -> tuple[Path, ...]:
    """Folders of the files shipped with bsopt (problems, catalogues, the package)."""
    from importlib import resources

    folders = [Path(ballscrew_opt.__file__).resolve().parent]
    for package in ("ballscrew_opt.problems", "ballscrew_opt.sizing.catalogues"):
        try:
            folders.append(Path(str(resources.files(package))).resolve())
        except (ModuleNotFoundError, TypeError):  # pragma: no cover - broken install
            pass
    return tuple(folders)


def display_path(path: Path) -> str:
    """How the report names an input file; never an absolute path (item 9 of issue 9).

    Relative to the working folder when the file lies inside it; the bare file name
    for a file shipped with bsopt (package data, e.g. the default problem in
    site-packages); else the relative path from the working folder (``../x.toml``).
    """
    path = Path(path).resolve()
    cwd = Path.cwd().resolve()
    if path.is_relative_to(cwd):
        return path.relative_to(cwd).as_posix()
    if any(path.is_relative_to(folder) for folder in _package_data_folders()):
        return path.name
    try:
        return Path(os.path.relpath(path, cwd)).as_posix()
    except ValueError:  # another drive (Windows): no relative path exists
        return path.name


def _version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "not installed"


def _processor() -> str:
    """The CPU model (Linux: /proc/cpuinfo), else platform.processor()."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def metadata_block(problem_path: Path, sizing_path: Path | None, catalogue_paths,
                   options: ReportOptions, comparison_horizon_s: float) -> dict:
    """Version, inputs' SHA-256, command line, UTC date, software and machine."""
    command = options.command or " ".join(sys.argv)
    inputs = [{"role": "problem", "path": display_path(problem_path),
               "sha256": sha256_of(problem_path)}]
    if sizing_path is not None:
        inputs.append({"role": "sizing spec", "path": display_path(sizing_path),
                       "sha256": sha256_of(sizing_path)})
    for role, path in catalogue_paths:
        inputs.append({"role": role, "path": display_path(path), "sha256": sha256_of(path)})
    return {
        "package": "ballscrew-opt (bsopt)",
        "version": ballscrew_opt.__version__,
        "command": command,
        "date_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "inputs": inputs,
        "python": platform.python_version(),
        "packages": {name: _version(name) for name in RECORDED_PACKAGES},
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": _processor(),
        "cpu_count": os.cpu_count(),
        "options": {
            "monte_carlo": options.monte_carlo,
            "seed": options.seed,
            "intervals": options.intervals,
            "comparison_horizon_s": comparison_horizon_s,
            "paper_comparison": options.paper_comparison,
            "tune": options.tune,
            "adapt_moves": options.adapt_moves,
            "tolerance_counts": DEFAULT_TOLERANCE_COUNTS,
        },
    }


# --- the problem --------------------------------------------------------------------
#: Units of the problem's parameters ("u" = the problem's input unit, V on the rig).
UNITS = {
    "distance_rad": "rad",
    "beta_min": "u·s²/rad", "beta_max": "u·s²/rad",
    "alpha_min": "u·s/rad", "alpha_max": "u·s/rad",
    "disturbance_max": "u",
    "u_min": "u", "u_max": "u", "feedback_margin": "u",
    "c": "1/s", "sample_time_s": "s", "smc_gain_kd": "u·s/rad", "gsmc_lambda_per_s": "1/s",
    "reaching_margin": "u", "boundary_layer_rad_s": "rad/s",
    "velocity_max_rad_s": "rad/s", "jerk_max_rad_s3": "rad/s³",
    "inertia_min_kgm2": "kg·m²", "inertia_max_kgm2": "kg·m²",
    "damping_min_nms_rad": "N·m·s/rad", "damping_max_nms_rad": "N·m·s/rad",
    "torque_constant_min_nm_a": "N·m/A", "torque_constant_max_nm_a": "N·m/A",
    "current_gain_min_a_v": "A/V", "current_gain_max_a_v": "A/V",
    "motor_power_w": "W", "lead_m": "m/rev", "screw_length_m": "m", "screw_diameter_m": "m",
    "nut_mass_kg": "kg", "encoder_counts_per_rev": "counts/rev", "dac_bits": "bits",
}
#: What a parameter means, where the name does not say it.
MEANINGS = {
    "distance_rad": "move r (motor angle)",
    # g = torque per unit input: K_t K_c for a voltage input (the paper's rig), the torque
    # gain for a torque command; "u" is the problem's input unit (V, A or N·m)
    "beta_min": "β = J/g, lower bound (g: torque per unit input)", "beta_max": "β, upper bound",
    "alpha_min": "α = B/g, lower bound", "alpha_max": "α, upper bound",
    "disturbance_max": "D, bound on |d|",
    "u_min": "input limit, low", "u_max": "input limit, high",
    "feedback_margin": "input the planners leave to feedback",
    "c": "slope of the sliding line", "sample_time_s": "controller sample time (ZOH)",
    "smc_gain_kd": "K_d of the conventional SMC (eq 28)",
    "reaching_margin": "η added to the switching gain",
    "boundary_layer_rad_s": "φ of sat(s/φ); 0 = sgn",
    "velocity_max_rad_s": "|θ̇| limit", "jerk_max_rad_s3": "|θ⃛| limit (CasADi jerk plan)",
    "gsmc_lambda_per_s": "λ of Lu & Chen's f(t) = f(0)e^(−λt); automatic = largest that fits",
    "inertia_min_kgm2": "J, lower bound", "inertia_max_kgm2": "J, upper bound",
    "damping_min_nms_rad": "B, lower bound", "damping_max_nms_rad": "B, upper bound",
    "torque_constant_min_nm_a": "K_t, lower bound", "torque_constant_max_nm_a": "K_t, upper bound",
    "current_gain_min_a_v": "K_c (inverter), lower bound",
    "current_gain_max_a_v": "K_c (inverter), upper bound",
    "motor_power_w": "rated motor power", "lead_m": "screw lead",
    "screw_length_m": "screw length", "screw_diameter_m": "screw diameter",
    "nut_mass_kg": "nut (load) mass", "encoder_counts_per_rev": "encoder resolution",
    "dac_bits": "D/A resolution over [u_min, u_max]",
}


#: Units read off a key's name when UNITS does not list it (longest suffix first).
UNIT_SUFFIXES = (
    ("_nms_rad", "N·m·s/rad"), ("_ns_m", "N·s/m"), ("_rad_s3", "rad/s³"), ("_rad_s2", "rad/s²"),
    ("_rad_s", "rad/s"), ("_kgm2", "kg·m²"), ("_kg_m3", "kg/m³"), ("_nm_a", "N·m/A"),
    ("_a_v", "A/V"), ("_per_s", "1/s"), ("_nm", "N·m"), ("_kg", "kg"), ("_rad", "rad"),
    ("_m", "m"), ("_s", "s"), ("_w", "W"),
)


def _unit(name: str) -> str:
    if name in UNITS:
        return UNITS[name]
    for suffix, unit in UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    return "–"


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
            if f.name in ("coulomb_min", "coulomb_max") and value == 0.0:
                continue  # no dry friction (issue 10): the file did not give it
            text = None  # how a value that is not a number reads
            if value is None:
                text = "automatic" if f.name == "gsmc_lambda_per_s" else "none"
            elif isinstance(value, float) and math.isinf(value):
                value, text = None, "no limit"
            elif isinstance(value, str):
                value, text = None, value
            rows.append({"section": section, "key": f.name, "value": value, "text": text,
                         "unit": _unit(f.name), "meaning": MEANINGS.get(f.name, "")})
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


# --- closed loop --------------------------------------------------------------------
#: What each setting is called in the report.
SETTING_NAMES = {"problem": "problem file's setting", "recommended": "recommended setting",
                 "tuned": "tuned setting"}
#: Horizon of the GSMC's and SMC's figures on an axis other than the paper's, as a
#: multiple of its closed-form time (2.5 s = 3.7 x 0.6787 s on the paper's rig).
SLOW_HORIZON_FACTOR = 3.7


def _setting_dict(setting: study.Setting) -> dict:
    return asdict(setting)


def problem_setting(problem) -> study.Setting:
    """The controller setting the problem file gives (the paper's, for the default)."""
    c = problem.controller
    return study.Setting(c.reaching_margin, c.boundary_layer_rad_s, c.c,
                         problem.input.feedback_margin)


def _round_up(x: float, digits: int = 2) -> float:
    """``x`` rounded up to ``digits`` significant digits (1.4932 -> 1.5)."""
    scale = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    return round(math.ceil(x / scale - 1e-9) * scale, 12)


def _plan_horizon_s(plan_t_f_s: float) -> float:
    """The horizon `bsopt tune` simulates: max(1.5 s, 3 t_f), 2 significant digits."""
    from ballscrew_opt.studies.tune import default_horizon_s

    return default_horizon_s(plan_t_f_s)


def horizons(paper_problem: bool, plan_t_f_s: float, closed_form_s: float
             ) -> tuple[float, dict[str, float]]:
    """Horizon of the plan comparison and of each controller's figure, s.

    The paper's rig keeps the horizons of docs/simulation.md. Another axis gets
    the horizon `bsopt tune` uses (max(1.5 s, 3 t_f) with t_f of the time-optimal
    plan), so the tuned worst case is the one the report verifies; the GSMC and
    SMC figures (``--paper-comparison``) 3.7 times the closed-form time, as on
    the paper's rig.
    """
    if paper_problem:
        return COMPARISON_HORIZON_S, dict(FIGURE_HORIZON_S)
    fast = _plan_horizon_s(plan_t_f_s)
    slow = max(fast, _round_up(SLOW_HORIZON_FACTOR * closed_form_s))
    return fast, {"improved-gsmc": fast, "gsmc": slow, "smc": slow}


def setting_keys(problem, paper_problem: bool, tune_first: bool) -> list[str]:
    """Which settings the report verifies, the one to look at last.

    * ``"problem"``: the problem file's own [controller] (with its planner margin
      ``input.feedback_margin``), unless the file has none;
    * ``"tuned"``: if the file has no [controller], or ``tune_first``;
    * else ``"recommended"`` for the paper's problem (docs/simulation.md).
    """
    defaulted = problem.controller_defaulted
    keys = [] if defaulted else ["problem"]
    if defaulted or tune_first:
        keys.append("tuned")
    elif paper_problem:
        keys.append("recommended")
    return keys


def closed_loop_settings(problem, keys, tuned: dict | None = None
                         ) -> list[tuple[str, study.Setting]]:
    """(key, setting) for each of ``keys``; ``tuned`` is the tuner's ``to_dict()``."""
    out = []
    for key in keys:
        if key == "problem":
            out.append((key, problem_setting(problem)))
        elif key == "recommended":
            out.append((key, RECOMMENDED_SETTING))
        else:
            out.append((key, study.Setting(
                reaching_margin=tuned["reaching_margin"],
                boundary_layer_rad_s=tuned["boundary_layer_rad_s"],
                c_per_s=tuned["c_per_s"], plan_margin=tuned["plan_margin"])))
    return out


def _plan_summary(metrics, planned_s: float) -> dict:
    summary = summarise(metrics)
    return {
        "planned_t_f_s": planned_s,
        "n_runs": summary["n_runs"],
        "settling_time_s": summary["settling_time_s"],
        "arrival_time_s": summary["arrival_time_s"],
        "max_abs_u_requested": summary["max_abs_u_requested"]["worst"],
        "max_abs_u_applied": summary["max_abs_u_applied"]["worst"],
        "saturated_fraction_max": summary["saturated_fraction"]["worst"],
        "overshoot_rad_max": summary["overshoot_rad"]["worst"],
    }


def _comparison(problem, setting: study.Setting, plants, horizon_s: float) -> tuple[dict, dict]:
    cmp = study.compare_plans(problem, setting, plants, horizon_s=horizon_s)
    out = {kind: _plan_summary(cmp[kind], cmp["t_f"][kind]) for kind in study.TRAJECTORIES}
    out["sooner_everywhere"] = cmp["sooner_everywhere"]
    fast = np.nan_to_num(cmp["time-optimal"].settling_time_s, nan=np.inf)
    slow = np.nan_to_num(cmp["paper"].settling_time_s, nan=np.inf)
    out["sooner_count"] = int(np.sum(fast < slow))  # never-settling = +inf, as compare_plans
    settling = {kind: cmp[kind].settling_time_s for kind in study.TRAJECTORIES}
    return out, settling


def _overrides(setting: study.Setting) -> dict:
    return {"c_per_s": setting.c_per_s, "reaching_margin": setting.reaching_margin,
            "boundary_layer_rad_s": setting.boundary_layer_rad_s}


def _figure_cases(problem, settings, with_paper: bool, vertex_set) -> list[tuple]:
    """(file, label, controller, plan, setting, plants, plant label) of each figure.

    With the paper: its Figs 3-5 analogues (each controller, the first setting,
    the closed-form plan) and the time-optimal plan with the last setting. Else:
    both plans with the last setting (the one the report recommends for the axis).
    """
    nominal = nominal_plants(problem, disturbance="coulomb")
    nominal_label = "nominal (Coulomb D)"
    vertex_label = f"vertex × disturbance ({vertex_set.size})"
    first_key, first = settings[0]
    last_key, last = settings[-1]
    fast_plan = study.plan_trajectory(problem, "time-optimal", last.plan_margin)
    last_name = SETTING_NAMES[last_key]
    fast = [
        ("closed_loop_igsmc_time_optimal.png", f"improved GSMC, time-optimal plan ({last_name})",
         "improved-gsmc", fast_plan, last, nominal, nominal_label),
        ("closed_loop_vertices_time_optimal.png",
         f"improved GSMC, time-optimal plan ({last_name})", "improved-gsmc", fast_plan, last,
         vertex_set, vertex_label),
    ]
    if with_paper:
        name = SETTING_NAMES[first_key].replace("problem file's", "problem")
        paper_plan = study.plan_trajectory(problem, "paper", first.plan_margin)
        return [
            ("closed_loop_igsmc_paper.png", f"improved GSMC, paper's plan ({name})",
             "improved-gsmc", paper_plan, first, nominal, nominal_label),
            ("closed_loop_gsmc.png", f"GSMC of Lu & Chen ({name})", "gsmc", None, first,
             nominal, nominal_label),
            ("closed_loop_smc.png", f"conventional SMC, eq 28 ({name})", "smc", None, first,
             nominal, nominal_label),
        ] + fast
    closed_plan = study.plan_trajectory(problem, "paper", last.plan_margin)
    return [
        ("closed_loop_igsmc_closed_form.png", f"improved GSMC, closed-form plan ({last_name})",
         "improved-gsmc", closed_plan, last, nominal, nominal_label),
    ] + fast


def _nominal_runs(problem, tolerance_rad: float, cases, figure_horizon_s: dict
                  ) -> tuple[list[dict], list]:
    """Each figure's run: its controller on its plants (the Table 1 plant = box centre
    with Coulomb friction D, or the vertex set)."""
    rows, batches = [], []
    for file, label, name, plan, setting, plants, plant_label in cases:
        controller = study.build_controller(name, problem, plan, **_overrides(setting))
        options = SimulationOptions(figure_horizon_s[name])
        report = study.run(controller, plants, options, tolerance_rad)
        summary = report.summary
        rows.append({
            "file": file, "label": label, "controller": name, "plants": plant_label,
            "n_runs": plants.size, "horizon_s": options.horizon_s,
            "planned_t_f_s": report.planned_arrival_s,
            "c_per_s": controller.c_per_s, "reaching_margin": controller.reaching_margin,
            "boundary_layer_rad_s": controller.boundary_layer_rad_s,
            "arrival_time_s": summary["arrival_time_s"],
            "settling_time_s": summary["settling_time_s"],
            "max_abs_u_requested": summary["max_abs_u_requested"]["worst"],
            "max_abs_u_applied": summary["max_abs_u_applied"]["worst"],
        })
        batches.append(report)
    return rows, batches


# --- sizing -------------------------------------------------------------------------
def _read_sizing(sizing_path: Path, catalogue_paths=()):
    """The sizing spec and the (motors, screws) catalogues, read before any work."""
    from ballscrew_opt.sizing.catalogue import load_catalogues
    from ballscrew_opt.sizing.spec import load_sizing_spec

    spec = load_sizing_spec(sizing_path)
    return spec, load_catalogues(list(catalogue_paths))


def _sizing(sizing_path: Path, spec, motors, screws):
    from ballscrew_opt.sizing.evaluate import MARGIN_CHECKS, size_axis
    from ballscrew_opt.sizing.summary import sizing_summary

    result = size_axis(spec, motors, screws)
    summary = sizing_summary(result, top=SIZING_TOP)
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
        "candidates": summary["candidates"],
        "feasible": summary["feasible"],
        "objective": summary["objective"],
        "best": best,
        "failure_summary": summary["failure_summary"],
        "infeasible_reason": summary["infeasible_reason"],
        "design": summary.get("design", {}),
        "checks": summary["checks"],
        "sheet": _sheet(result),
    }
    catalogues = [("motor catalogue", Path(motors.path)), ("screw catalogue", Path(screws.path))]
    return data, result, catalogues


def _sheet(result) -> dict | None:
    """The calculation sheet of the best candidate (rank 1), None when none passes.

    Exactly :func:`ballscrew_opt.sizing.sheet.calculation_sheet` (``bsopt size
    --sheet 1``); the report prints it in Appendix C.
    """
    from ballscrew_opt.sizing.sheet import calculation_sheet

    if not len(result.ranking):
        return None
    return calculation_sheet(result, 1)


def _lead_curves(result) -> list:
    from ballscrew_opt.sizing.design import lead_curves

    return lead_curves(result)


# --- adaptive re-planning (issue 14) ---------------------------------------------------
def _join_plants(first: PlantSet, second: PlantSet) -> PlantSet:
    """The plants of ``first`` then those of ``second`` (``second``'s seed)."""
    arrays = {f.name: np.concatenate([getattr(first, f.name), getattr(second, f.name)])
              for f in fields(PlantSet) if isinstance(getattr(first, f.name), np.ndarray)}
    return PlantSet(**arrays, kind=first.kind + second.kind, seed=second.seed,
                    labels=first.labels + second.labels)


def _outside_rel(result) -> np.ndarray:
    """How far each true plant lies outside the box its move was planned on, shape (K, n):
    the larger distance over beta and alpha in fractions of the prior box's width (0
    inside)."""
    b0, b1, a0, a1 = result.prior
    box = result.boxes
    beta, alpha = result.plants.beta[None, :], result.plants.alpha[None, :]
    out_b = np.maximum(np.maximum(box[..., 0] - beta, beta - box[..., 1]), 0.0)
    out_a = np.maximum(np.maximum(box[..., 2] - alpha, alpha - box[..., 3]), 0.0)
    return np.maximum(out_b / (b1 - b0 or 1.0), out_a / (a1 - a0 or 1.0))


def adaptive_section(problem, setting_key: str, setting: study.Setting, moves: int,
                     vertex_set: PlantSet, horizon_s: float, tolerance_rad: float
                     ) -> tuple[dict, dict]:
    """K moves back and forth, each planned on the box the earlier moves identified.

    Runs :func:`ballscrew_opt.studies.adapt.adapt` (``bsopt adapt``) once
    on the box-centre plant without disturbance followed by the vertex x disturbance
    set of the closed-loop verification, with the setting the report verifies last,
    its horizon and its settling band.

    Returns
    -------
    data : dict
        ``moves, setting_key, setting_name, setting, horizon_s, tolerance_rad,
        prior_box, fixed_robust_t_f_s, input_limits``; ``nominal``: the box-centre
        plant's :meth:`AdaptResult.plant_dict` (per move: the box planned on,
        planned t_f, settling, max |u|, true plant inside); ``vertices``: per move
        over the vertex set (mean planned t_f, time saved against the fixed robust
        plan, above each plant's own optimum mean and max, plants inside their box and
        how far outside the farthest lies (``outside_max_rel``, in fractions of the
        prior's width), inconsistent logs, never settled, worst settling, max |u|, moves asking
        beyond the limits); ``figure``: :meth:`AdaptResult.figure_data` of the
        box-centre plant.
    figure_data : dict
        The same ``figure``, for :func:`ballscrew_opt.report.figures_adaptive.adaptive_figure`.
    """
    from ballscrew_opt.studies.adapt import BOX_KEYS, adapt

    plants = _join_plants(nominal_plants(problem), vertex_set)
    result = adapt(problem, plants, moves, setting, horizon_s=horizon_s,
                   tolerance_rad=tolerance_rad, setting_source=setting_key)
    fixed = result.fixed_robust_t_f_s
    outside = _outside_rel(result)
    planned, settle = result.planned_t_f_s[:, 1:], result.settling_time_s[:, 1:]
    own = result.own_optimum_s[1:]
    per_move = []
    for k in range(result.n_moves):
        above = 100.0 * (planned[k] / own - 1.0)
        settled = settle[k][np.isfinite(settle[k])]
        mean = float(np.mean(planned[k]))
        per_move.append({
            "move": k + 1,
            "direction": 1 if k % 2 == 0 else -1,
            "mean_planned_t_f_s": mean,
            "mean_time_saved_percent": 100.0 * (1.0 - mean / fixed),
            "mean_above_own_optimum_percent": float(np.mean(above)),
            "max_above_own_optimum_percent": float(np.max(above)),
            "true_plant_inside": int(np.sum(result.true_plant_inside[k, 1:])),
            "outside_max_rel": float(np.max(outside[k, 1:])),
            "inconsistent_logs": int(np.sum(~result.consistent[k, 1:])),
            "never_settled": int(np.sum(~np.isfinite(settle[k]))),
            "worst_settling_s": float(np.max(settled)) if settled.size else None,
            "max_abs_input": float(np.max(result.max_abs_input[k, 1:])),
            "beyond_limits": int(np.sum(~result.within_limits[k, 1:])),
            "max_plan_margin": (None if result.plan_margin is None
                                else float(np.max(result.plan_margin[k, 1:]))),
            "uncertified": (None if result.certified is None
                            else int(np.sum(~result.certified[k, 1:]))),
        })
    figure = result.figure_data(0)
    data = {
        "moves": result.n_moves,
        "setting_key": setting_key,
        "setting_name": SETTING_NAMES[setting_key],
        "setting": _setting_dict(setting),
        "horizon_s": result.horizon_s,
        "tolerance_rad": result.tolerance_rad,
        "prior_box": dict(zip(BOX_KEYS, result.prior, strict=True)),
        "fixed_robust_t_f_s": fixed,
        "certified_plans": result.certified is not None,
        "sample_average": result.sample_average,
        "gain_floor": None if result.gain_floor is None else result.gain_floor.tolist(),
        "input_limits": [problem.input.u_min, problem.input.u_max],
        "nominal": result.plant_dict(0),
        "nominal_outside_max_rel": float(np.max(outside[:, 0])),
        "vertices": {"n_plants": vertex_set.size, "moves": per_move},
        "figure": figure,
    }
    return data, figure


# --- the run ------------------------------------------------------------------------
def steps(with_table1: bool, keys, sizing: bool, adaptive: bool = False) -> list[str]:
    """The progress bar's steps of one run, in order."""
    tuning = "tuned" in keys
    out = [STEPS[0]] + ([STEPS[1]] if with_table1 else []) + ([STEPS[2]] if tuning else [])
    for key in keys:
        out += [f"closed loop: {SETTING_NAMES[key]}, vertex set",
                f"closed loop: {SETTING_NAMES[key]}, Monte Carlo set"]
    return (out + [STEPS[7]] + ([STEPS[8]] if sizing else []) + ([STEPS[9]] if adaptive else [])
            + [STEPS[10]])


def _with_convex(solved, convex):
    """``solved`` with the convex certificate among its results, in METHODS order (as
    ``solve_problem(problem, ["all"], N)`` returns them)."""
    import dataclasses

    from ballscrew_opt.solving import METHODS

    results = dict(solved.results, convex=convex)
    return dataclasses.replace(
        solved, results={name: results[name] for name in METHODS if name in results})


def collect(problem_path: Path | None = None, sizing_path: Path | None = None,
            options: ReportOptions | None = None, progress: Progress | None = None) -> ReportData:
    """Run solve, Table 1, the closed-loop verification and sizing once.

    The convex certificate runs in a second process meanwhile (report/convex_job.py:
    the same call on the same problem, so the same numbers); it is ended however
    this returns.

    Parameters, Raises: as :func:`_collect`.
    """
    jobs: list = []
    try:
        return _collect(problem_path, sizing_path, options, progress, jobs)
    finally:
        for job in jobs:
            job.close()


def _collect(problem_path: Path | None, sizing_path: Path | None,
             options: ReportOptions | None, progress: Progress | None,
             jobs: list) -> ReportData:
    """Run solve, Table 1, the closed-loop verification and sizing once.

    Parameters
    ----------
    problem_path : path, optional
        Problem file (default: the paper's rig).
    sizing_path : path, optional
        Sizing spec; without it the report has no sizing section.
    options : ReportOptions, optional
    progress : callable(description, done, total), optional
        Called before each step (:func:`steps`) and once at the end.

    Raises
    ------
    SpecError
        Bad input, or a problem without ``rig.encoder_counts_per_rev`` (the
        settling band is in encoder counts).
    InfeasibleError, SolverError
        The problem cannot be moved, or a solver failed; no report is made.
    """
    from ballscrew_opt.envelope import Envelope
    from ballscrew_opt.report.figures_report import figure_png, settling_distribution_figure
    from ballscrew_opt.report.figures_simulation import closed_loop_figure
    from ballscrew_opt.report.figures_sizing import lead_sweep_figure
    from ballscrew_opt.report.figures_solve import plot_profiles
    from ballscrew_opt.solving import solve_problem

    options = options or ReportOptions()
    problem_path = Path(problem_path) if problem_path is not None else default_problem_path()
    problem = load_problem(problem_path)
    if sizing_path is not None:
        sizing_path = Path(sizing_path)
        if not sizing_path.is_file():
            raise SpecError(f"--sizing {str(sizing_path)!r}: file does not exist")
        sizing_inputs = _read_sizing(sizing_path, options.catalogues)
    elif options.catalogues:
        raise SpecError("`catalogues` are used by the sizing section; give a sizing spec too")
    if problem.rig.encoder_counts_per_rev is None:
        raise SpecError(
            f"{problem_path}: `rig.encoder_counts_per_rev` is needed by the report (the "
            f"settling band is {DEFAULT_TOLERANCE_COUNTS:g} encoder counts); add it to [rig]"
        )
    tolerance_rad = study.default_tolerance_rad(problem)
    paper_problem = is_paper_problem(problem)
    with_paper = paper_problem or options.paper_comparison
    keys = setting_keys(problem, paper_problem, options.tune)
    names = steps(with_paper, keys, sizing_path is not None, options.adapt_moves > 0)
    step = iter(range(len(names)))

    def tick() -> None:
        if progress is not None:
            i = next(step)
            progress(names[i], i, len(names))

    tick()
    from ballscrew_opt.report import convex_job
    from ballscrew_opt.solving import METHODS

    job = convex_job.start(problem, options.intervals)  # all methods, convex beside
    jobs.append(job)
    solved = solve_problem(problem, [name for name in METHODS if name != "convex"],
                           options.intervals)
    if solved.infeasible_reason is not None:
        raise InfeasibleError(solved.infeasible_reason)
    if solved.solver_failure is not None:
        raise SolverError(solved.solver_failure)
    plan_s = (math.nan if paper_problem  # the paper's rig keeps its fixed horizons
              else study.plan_trajectory(problem, "time-optimal", 0.0).duration_s)
    horizon_s, figure_horizon_s = horizons(
        paper_problem, plan_s, solved.results["closed_form"].t_min_s)
    vertex_set = vertex_plants(problem, seed=options.seed)

    table1 = None
    if with_paper:
        tick()
        table1 = study.table1(problem)

    tuned = None
    if "tuned" in keys:
        from ballscrew_opt.studies.tune import tune

        tick()
        at = names.index(STEPS[2])

        def tune_progress(done: int, total: int) -> None:
            if progress is not None:
                progress(f"{STEPS[2]}: {done} of ~{total} settings", at, len(names))

        tuned = dict(tune(problem, plants=vertex_set, progress=tune_progress,
                          horizon_s=horizon_s, tolerance_rad=tolerance_rad).to_dict())
    settings = closed_loop_settings(problem, keys, tuned)

    mc_set = monte_carlo_plants(problem, options.monte_carlo, seed=options.seed)
    closed_loop, mc_settling = [], {}
    for key, setting in settings:
        entry = {"key": key, "name": SETTING_NAMES[key], "setting": _setting_dict(setting)}
        for set_key, plants in (("vertices", vertex_set), ("monte_carlo", mc_set)):
            tick()
            entry[set_key], settling = _comparison(problem, setting, plants, horizon_s)
            if set_key == "monte_carlo":
                mc_settling[key] = settling
        closed_loop.append(entry)

    tick()
    cases = _figure_cases(problem, settings, with_paper, vertex_set)
    runs, batches = _nominal_runs(problem, tolerance_rad, cases, figure_horizon_s)

    sizing, sizing_result, catalogues = None, None, []
    if sizing_path is not None:
        tick()
        spec, (motors, screws) = sizing_inputs
        sizing, sizing_result, catalogues = _sizing(sizing_path, spec, motors, screws)

    adaptive, adaptive_figure_data = None, None
    if options.adapt_moves:
        tick()
        last_key, last_setting = settings[-1]
        adaptive, adaptive_figure_data = adaptive_section(
            problem, last_key, last_setting, options.adapt_moves, vertex_set, horizon_s,
            tolerance_rad)

    tick()
    images: dict[str, bytes] = {}
    exact = solved.results["exact"]
    closed = solved.results["closed_form"]
    if with_paper:
        plans = {"paper (closed form)": closed.trajectory(),
                 "time-optimal (exact)": exact.trajectory}
        title = "Fig. 2 of the paper with the time-optimal plan: profiles and input envelope"
    else:
        plans = {"closed form": closed.trajectory(), "time-optimal (exact)": exact.trajectory}
        title = "Closed-form and time-optimal plans: profiles and input envelope"
    images["profiles.png"] = figure_png(plot_profiles(
        plans, Envelope.from_problem(problem), title))
    for row, run in zip(runs, batches, strict=True):
        images[row["file"]] = figure_png(closed_loop_figure(
            run.result, row["label"], tolerance_rad=tolerance_rad,
            planned_t_f_s=run.planned_arrival_s))
    last_key = settings[-1][0]
    shown = mc_settling[last_key]
    plan_names = ({"paper": "paper's plan", "time-optimal": "time-optimal plan"} if with_paper
                  else {"paper": "closed-form plan", "time-optimal": "time-optimal plan"})
    planned_s = {kind: closed_loop[-1]["monte_carlo"][kind]["planned_t_f_s"]
                 for kind in study.TRAJECTORIES}
    images["settling_monte_carlo.png"] = figure_png(settling_distribution_figure(
        {plan_names[kind]: shown[kind] for kind in study.TRAJECTORIES},
        {plan_names[kind]: planned_s[kind] for kind in study.TRAJECTORIES},
        f"Settling time over {options.monte_carlo} Monte Carlo plants "
        f"({SETTING_NAMES[last_key]})",
        resolution_s=problem.controller.sample_time_s))
    if sizing_result is not None and len(sizing_result.ranking):
        curves = _lead_curves(sizing_result)
        images["sizing_lead.png"] = figure_png(lead_sweep_figure(
            curves, sizing_result.spec.move.move_time_s, sizing_result.spec.title,
            marks=_lead_marks(sizing)))
    if adaptive_figure_data is not None:
        from ballscrew_opt.report.figures_adaptive import adaptive_figure
        from ballscrew_opt.report.figures_report import box_intervals_figure

        images[ADAPTIVE_FIGURE] = figure_png(adaptive_figure(adaptive_figure_data))
        images[ADAPTIVE_BOX_FIGURE] = figure_png(box_intervals_figure(
            adaptive_figure_data["boxes"], adaptive_figure_data["prior"],
            adaptive_figure_data["true"],
            f"Box-centre plant: the box each move is planned on ({adaptive['moves']} moves)"))
    if progress is not None:
        progress("done", len(names), len(names))

    solved = _with_convex(solved, job.result())
    if solved.infeasible_reason is not None:
        raise InfeasibleError(solved.infeasible_reason)
    if solved.solver_failure is not None:
        raise SolverError(solved.solver_failure)
    solve_data = solved.to_dict()
    if isinstance(solve_data.get("problem"), dict) and "source" in solve_data["problem"]:
        solve_data["problem"]["source"] = display_path(problem_path)
    data = {
        "meta": metadata_block(problem_path, sizing_path, catalogues, options, horizon_s),
        "problem": {"title": problem.title, "source": display_path(problem_path),
                    "digest": problem_digest(problem),
                    "controller_defaulted": problem.controller_defaulted,
                    "axis_input": _axis_input(problem),
                    "parameters": problem_parameters(problem)},
        "comparison": {"paper_problem": paper_problem, "paper_shown": with_paper},
        "solve": solve_data,
        "table1": table1,
        "closed_loop": {
            "tolerance_rad": tolerance_rad,
            "tolerance_counts": DEFAULT_TOLERANCE_COUNTS,
            "horizon_s": horizon_s,
            "monte_carlo": options.monte_carlo,
            "seed": options.seed,
            "vertex_sinusoid_hz": VERTEX_SINUSOID_HZ,
            "tuning": tuned,
            "settings": closed_loop,
            "monte_carlo_settling_s": {
                key: {kind: values[kind] for kind in study.TRAJECTORIES}
                for key, values in mc_settling.items()
            },
        },
        "controller_runs": runs,
        "sizing": sizing,
        "adaptive": adaptive,
        "figures": sorted(images),
    }
    return ReportData(data, images)


def _axis_input(problem) -> dict | None:
    """For a physical problem ([axis]): its input kind and the unit of u, else None."""
    axis = getattr(problem, "axis", None)
    if axis is None:
        return None
    from ballscrew_opt.axis import INPUT_UNITS

    unit = INPUT_UNITS.get(axis.input, ("",))[0].replace("*", "·")
    return {"kind": axis.input, "unit": unit}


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
