"""The simulator's numbers, pinned, compared with tolerances set by the physics.

``tests/data/simulation_pinned.json`` holds the metrics of the cases below and
of Table 1, written by this module's ``__main__`` (first with the simulator of
commit 6cb4841; regenerated once when the five copies of the sliding-mode law
became one, issue 17, which moved the metrics by at most 3e-10 relative on the
stable cases; and again when dry friction became Coulomb friction with stiction
instead of F tanh(theta'/0.1 rad/s), issue 18: only plants with dry friction moved,
e.g. Table 1's nominal GSMC arrival 2.2598 -> 2.3177 s, its quantised SMC row from
1.5159 s to never within one count in 3 s (the plant sticks short of the band), one
vertex plant of the paper plan from settling at 1.464 s to never). The references
the controllers follow are stored with them,
sampled on the simulation grid (``simulation_pinned_references.npz``), so the
pins test the simulator and the law, not the planners.

The pins do not freeze the order of floating-point operations. Each metric is
compared with the tolerance a real change would exceed and a reordering of the
same arithmetic would not:

* arrival and settling times to one sample T_s (the metrics are sample instants:
  a rounding change can move a crossing of the band by at most one sample);
* inputs (largest |u| requested and applied, total variation) to 1e-9 relative
  (a reordering moves them by ~1e-15 ... 1e-11; a wrong term by 1e-3 or more);
* overshoot and final error to 1e-9 rad absolute (an encoder count is 6.3e-3 rad);
* the saturated fraction to one sample (1/N).

One case is chaotic: with a 0.05 V margin plan and phi = 0.5 rad/s the sampled
loop inside the boundary layer amplifies a difference of 1e-15 by about 2 per
sample (measured: 1e-15 at the first sample, 1e-6 by the 40th), so changing eta
by 1e-15 relative moves single plants' settling by up to 0.026 s and the worst
by 0.016 s. For it the statistics are pinned instead (:data:`CHAOTIC`).

Regenerate (only on purpose, saying why in the commit):
``.venv/bin/python tests/test_simulation_pinned.py --write``.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from ballscrew_opt.closed_form import closed_form_arrival
from ballscrew_opt.control import ConventionalSMC, ImprovedGSMC, LuChenGSMC
from ballscrew_opt.planning.exact import solve_exact
from ballscrew_opt.problem_io import load_problem
from ballscrew_opt.simulation.batch import SimulationOptions, simulate_batch
from ballscrew_opt.simulation.metrics import compute_metrics, tolerance_from_counts
from ballscrew_opt.simulation.plant import (
    make_plants,
    monte_carlo_plants,
    nominal_plants,
    vertex_plants,
)
from ballscrew_opt.trajectory import Trajectory

PINS = Path(__file__).parent / "data" / "simulation_pinned.json"
REFERENCES = Path(__file__).parent / "data" / "simulation_pinned_references.npz"
METRICS = (
    "arrival_time_s", "settling_time_s", "overshoot_rad", "final_error_rad",
    "max_abs_u_requested", "max_abs_u_applied", "saturated_fraction", "total_variation_u",
)
#: Tolerances of the comparison (see the module docstring).
INPUT_RTOL = 1e-9
POSITION_ATOL_RAD = 1e-9
#: The chaotic case and the tolerances of its statistics: worst settling within
#: 0.03 s (twice the spread measured under 1e-15 changes of eta), median settling
#: within one sample, largest |u| requested within 0.2 % and the median total
#: variation within 2 % (measured spreads 0.1 % and 0.7 %).
CHAOTIC = "monte carlo 200 seed 2, time-optimal, eta 0.05, phi 0.5, 1.5 s"
CHAOTIC_WORST_SETTLING_S = 0.03
CHAOTIC_U_RTOL = 2e-3
CHAOTIC_TV_RTOL = 2e-2


def _paper(problem):
    return closed_form_arrival(problem).trajectory()


def _fast(problem, margin):
    return solve_exact(problem, margin).require().trajectory


def _cases(problem):
    """name -> (controller, plants, options, tolerance_rad)."""
    counts = problem.rig.encoder_counts_per_rev
    tol10 = tolerance_from_counts(10, counts)
    tol1 = tolerance_from_counts(1, counts)
    vertices = vertex_plants(problem)
    quantised = dict(encoder_counts_per_rev=counts, dac_bits=problem.rig.dac_bits)
    d = problem.plant.disturbance_max
    return {
        "vertices, paper plan, problem setting, 1.5 s": (
            ImprovedGSMC.from_problem(problem, _paper(problem)), vertices,
            SimulationOptions(1.5), tol10),
        "vertices, time-optimal plan, recommended setting, 1.0 s": (
            ImprovedGSMC.from_problem(problem, _fast(problem, 0.2), c_per_s=30.0,
                                      reaching_margin=0.1, boundary_layer_rad_s=2.0),
            vertices, SimulationOptions(1.0), tol10),
        "monte carlo 300, paper plan, 1.2 s": (
            ImprovedGSMC.from_problem(problem, _paper(problem)),
            monte_carlo_plants(problem, 300, seed=0), SimulationOptions(1.2), tol10),
        "monte carlo 300 seed 5, gsmc, 3 substeps, 1.0 s": (
            LuChenGSMC.from_problem(problem), monte_carlo_plants(problem, 300, seed=5),
            SimulationOptions(1.0, substeps=3), tol10),
        "monte carlo 200 seed 2, time-optimal, eta 0.05, phi 0.5, 1.5 s": (
            ImprovedGSMC.from_problem(problem, _fast(problem, 0.05), reaching_margin=0.05,
                                      boundary_layer_rad_s=0.5),
            monte_carlo_plants(problem, 200, seed=2), SimulationOptions(1.5), tol10),
        "vertices, smc unsaturated, 1 substep, 0.8 s": (
            ConventionalSMC.from_problem(problem, saturate=False), vertices,
            SimulationOptions(0.8, substeps=1), tol10),
        "vertices, paper plan, quantised, 1.2 s": (
            ImprovedGSMC.from_problem(problem, _paper(problem)), vertices,
            SimulationOptions(1.2, **quantised), tol1),
        "nominal coulomb, smc, quantised, 3 s (Table 1)": (
            ConventionalSMC.from_problem(problem), nominal_plants(problem, "coulomb"),
            SimulationOptions(3.0, **quantised), tol1),
        "nominal coulomb, gsmc, 3 s (Table 1)": (
            LuChenGSMC.from_problem(problem), nominal_plants(problem, "coulomb"),
            SimulationOptions(3.0), tol1),
        "nominal sinusoid, paper plan, 1.2 s": (
            ImprovedGSMC.from_problem(problem, _paper(problem)),
            nominal_plants(problem, "sinusoid"), SimulationOptions(1.2), tol1),
        "nominal random, paper plan, 1.2 s": (
            ImprovedGSMC.from_problem(problem, _paper(problem)),
            nominal_plants(problem, "random", seed=7), SimulationOptions(1.2), tol1),
        "off-box plant, constant d, phi 1, 1.2 s": (
            ImprovedGSMC.from_problem(problem, _paper(problem), boundary_layer_rad_s=1.0),
            nominal_plants(problem, "constant", beta=3e-3, alpha=0.03),
            SimulationOptions(1.2), tol10),
        "hand-made mixed disturbances, 4 plants, 1.0 s": (
            ImprovedGSMC.from_problem(problem, _paper(problem), reaching_margin=0.02),
            _mixed(problem, d), SimulationOptions(1.0, substeps=4), tol10),
    }


def _mixed(problem, d):
    """Plants whose disturbances combine kinds (each plant set here has one kind each)."""
    p = problem.plant
    base = make_plants([p.beta_min, p.beta_max, p.beta_nominal, p.beta_min],
                       [p.alpha_max, p.alpha_min, p.alpha_nominal, p.alpha_min],
                       ["coulomb", "sinusoid", "random", "constant"], [d, d, d, -d],
                       [5.0, 3.0, 5.0, 5.0], [0.0, 0.4, 0.0, 0.0], seed=11)
    import dataclasses

    # Coulomb + sinusoid on plant 0, sinusoid + random on plant 1, constant + Coulomb on 3.
    return dataclasses.replace(
        base,
        sinusoid_amplitude=np.array([0.5 * d, d, 0.0, 0.0]),
        sinusoid_frequency_hz=np.array([7.0, 3.0, 0.0, 0.0]),
        random_amplitude=np.array([0.0, 0.5 * d, d, 0.0]),
        coulomb_level=np.array([d, 0.0, 0.0, 0.5 * d]),
    )


class Tabulated(Trajectory):
    """A reference known only on the simulation grid t_k = k Ts (x, x', x'' stored)."""

    def __init__(self, sample_time_s, distance_rad, duration_s, position, velocity, accel):
        self.sample_time_s, self.distance_rad, self.duration_s = (
            float(sample_time_s), float(distance_rad), float(duration_s))
        self.table = (np.asarray(position), np.asarray(velocity), np.asarray(accel))

    def _sample_inside(self, t):
        k = np.clip(np.rint(t / self.sample_time_s).astype(int), 0, self.table[0].size - 1)
        return tuple(column[k] for column in self.table)


def _grid(controller, options):
    ts = controller.sample_time_s
    return np.arange(int(math.ceil(options.horizon_s / ts - 1e-9)) + 1) * ts


def _tabulate(controller, options) -> dict:
    ref = controller.reference
    s = ref.sample(_grid(controller, options))
    return {"distance_duration": np.array([ref.distance_rad, ref.duration_s]),
            "x": s.position_rad, "v": s.velocity_rad_s, "a": s.acceleration_rad_s2}


def _with_table(controller, table: dict):
    import dataclasses

    distance, duration = table["distance_duration"]
    ref = Tabulated(controller.sample_time_s, distance, duration, table["x"], table["v"],
                    table["a"])
    return dataclasses.replace(controller, reference=ref)


def _measure(case, table: dict) -> dict:
    controller, plants, options, tol = case
    controller = _with_table(controller, table)
    m = compute_metrics(simulate_batch(controller, plants, options), tol)
    return {name: [float(v) for v in getattr(m, name)] for name in METRICS}


def _encode(values):  # JSON has no NaN: store NaN as the string "nan"
    return ["nan" if math.isnan(v) else v for v in values]


def _decode(values):
    return np.array([math.nan if v == "nan" else v for v in values], dtype=float)


@pytest.fixture(scope="module")
def pinned():
    return json.loads(PINS.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def cases():
    return _cases(load_problem())


@pytest.fixture(scope="module")
def tables():
    with np.load(REFERENCES) as data:
        return _unflatten(dict(data))


def _flatten(tables: dict) -> dict:
    names = sorted(tables)
    out = {f"{i}/{key}": value for i, name in enumerate(names)
           for key, value in tables[name].items()}
    out["names"] = np.array(names)
    return out


def _unflatten(data: dict) -> dict:
    names = [str(n) for n in data.pop("names")]
    return {name: {key.split("/")[1]: value for key, value in data.items()
                   if key.split("/")[0] == str(i)} for i, name in enumerate(names)}


def test_every_case_is_pinned(pinned, cases):
    assert set(pinned["cases"]) == set(cases)


def _sample_time(name, cases) -> float:
    return cases[name][0].sample_time_s


def _compare(got: dict, want: dict, ts: float, n_samples: int, label: str) -> None:
    for metric in ("arrival_time_s", "settling_time_s"):
        np.testing.assert_allclose(got[metric], _decode(want[metric]), rtol=0,
                                   atol=ts * (1 + 1e-9), err_msg=f"{label}: {metric}")
    for metric in ("max_abs_u_requested", "max_abs_u_applied", "total_variation_u"):
        np.testing.assert_allclose(got[metric], _decode(want[metric]), rtol=INPUT_RTOL,
                                   atol=0, err_msg=f"{label}: {metric}")
    for metric in ("overshoot_rad", "final_error_rad"):
        np.testing.assert_allclose(got[metric], _decode(want[metric]), rtol=0,
                                   atol=POSITION_ATOL_RAD, err_msg=f"{label}: {metric}")
    np.testing.assert_allclose(got["saturated_fraction"], _decode(want["saturated_fraction"]),
                               rtol=0, atol=(1 + 1e-9) / n_samples,
                               err_msg=f"{label}: saturated_fraction")


@pytest.mark.parametrize("name", sorted(set(_cases(load_problem())) - {CHAOTIC}))
def test_metrics_agree_with_the_pinned_values(name, pinned, cases, tables):
    got = _measure(cases[name], tables[name])
    controller, _, options, _ = cases[name]
    ts = controller.sample_time_s
    _compare(got, pinned["cases"][name], ts, options.n_samples(ts), name)


def test_chaotic_case_agrees_in_its_statistics(pinned, cases, tables):
    got = _measure(cases[CHAOTIC], tables[CHAOTIC])
    want = {k: _decode(v) for k, v in pinned["cases"][CHAOTIC].items()}
    ts = cases[CHAOTIC][0].sample_time_s
    settle = np.asarray(got["settling_time_s"])
    assert not np.isnan(settle).any() and not np.isnan(want["settling_time_s"]).any()
    assert abs(settle.max() - want["settling_time_s"].max()) <= CHAOTIC_WORST_SETTLING_S
    assert abs(np.median(settle) - np.median(want["settling_time_s"])) <= ts * (1 + 1e-9)
    assert max(got["max_abs_u_requested"]) == pytest.approx(
        want["max_abs_u_requested"].max(), rel=CHAOTIC_U_RTOL)
    assert np.median(got["total_variation_u"]) == pytest.approx(
        np.median(want["total_variation_u"]), rel=CHAOTIC_TV_RTOL)
    # saturation keeps the applied input at the limits whatever the chattering
    assert max(got["max_abs_u_applied"]) <= 5.0


def _table1_numbers() -> list[dict]:
    from ballscrew_opt.studies.simulate import table1

    rows = table1(load_problem())["ours"]
    return [{k: ("nan" if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}
            for row in rows]


def test_table1_agrees_with_the_pinned_values(pinned):
    ts = load_problem().controller.sample_time_s
    got = _table1_numbers()
    assert len(got) == len(pinned["table1"])
    for row, want in zip(got, pinned["table1"], strict=True):
        assert row.keys() == want.keys()
        for key, value in want.items():
            if isinstance(value, str):
                assert row[key] == value, (want, key)
            elif key in ("t_f_s", "settling_time_s") and row["method"].startswith("Simulation"):
                assert abs(row[key] - value) <= ts * (1 + 1e-9), (want, key)
            else:
                assert row[key] == pytest.approx(value, rel=INPUT_RTOL, abs=1e-12), (want, key)


def _write() -> None:  # pragma: no cover - run by hand, see the docstring
    cases = _cases(load_problem())
    out = {"note": __doc__.splitlines()[0], "cases": {}}
    # the stored references are kept (the pins test the simulator, not today's planners);
    # only a new case is tabulated
    stored = {}
    if REFERENCES.exists():
        with np.load(REFERENCES) as data:
            stored = _unflatten(dict(data))
    tables = {name: stored.get(name) or _tabulate(case[0], case[2])
              for name, case in cases.items()}
    for name, case in cases.items():
        out["cases"][name] = {k: _encode(v) for k, v in _measure(case, tables[name]).items()}
    np.savez_compressed(REFERENCES, **_flatten(tables))
    out["table1"] = _table1_numbers()
    PINS.parent.mkdir(exist_ok=True)
    PINS.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {PINS} ({len(cases)} cases)")


if __name__ == "__main__":  # pragma: no cover
    if "--write" in sys.argv:
        _write()
