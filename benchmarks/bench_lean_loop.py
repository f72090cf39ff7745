"""The closed loop against a lean reference loop of the same size (issue 18 item 8).

The reference is what a careful engineer writes in an afternoon: numpy arrays of
shape (n,), a zero-order hold, classical RK4 with two substeps, and a clipped
linear law u = clip(K_p e + K_d e', u_min, u_max) with e = theta_ref - theta. No
disturbance classes, no friction, no metrics beyond the final error, no chunking.
bsopt's simulator does much more per step (the sliding-mode law with its forcing
function, the disturbance classes, dry friction with stiction, streamed metrics of
every plant), so the figure is the ratio, with the target of bsopt <= 3 x lean on
10,000 plants x 1.2 s (1,200 samples) at the paper's 1 ms sample time.

Run:  .venv/bin/python benchmarks/bench_lean_loop.py [--quick]
(``benchmarks/run_all.py`` runs it with the others; each figure is the minimum of
several interleaved repeats.)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

# the same batch as bench_simulation's batch_10000 (problem, law, plants, band, horizon)
from bench_simulation import HORIZON_S, _min_time, _setup  # noqa: E402

from ballscrew_opt.simulation.batch import SimulationOptions, simulate  # noqa: E402

PLANTS = 10_000
SUBSTEPS = 2
#: bsopt's closed loop may take at most this many times the lean loop.
TARGET_RATIO = 3.0


def lean_loop(beta, alpha, reference, sample_time_s: float, u_min: float, u_max: float,
              kp: float, kd: float, substeps: int = SUBSTEPS) -> np.ndarray:
    """theta of n plants beta theta'' + alpha theta' = u under a clipped PD law (ZOH, RK4).

    ``reference`` is (theta_ref, theta_ref') per sample, shape (N, 2). Returns the
    final positions, shape (n,).
    """
    n = beta.shape[0]
    th, om = np.zeros(n), np.zeros(n)
    inv_beta = 1.0 / beta
    h = sample_time_s / substeps
    for ref, ref_v in reference:
        u = np.clip(kp * (ref - th) + kd * (ref_v - om), u_min, u_max)
        for _ in range(substeps):
            a1 = (u - alpha * om) * inv_beta
            v2 = om + 0.5 * h * a1
            a2 = (u - alpha * v2) * inv_beta
            v3 = om + 0.5 * h * a2
            a3 = (u - alpha * v3) * inv_beta
            v4 = om + h * a3
            a4 = (u - alpha * v4) * inv_beta
            th = th + h / 6.0 * (om + 2.0 * v2 + 2.0 * v3 + v4)
            om = om + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return th


def run(quick: bool = False) -> dict:
    """bsopt's 10,000-plant closed loop and the lean loop, interleaved; their ratio."""
    repeats = 2 if quick else 5
    problem, law, plants, tol = _setup(PLANTS)
    trajectory = law.reference
    options = SimulationOptions(HORIZON_S, substeps=SUBSTEPS)
    ts = problem.controller.sample_time_s
    samples = options.n_samples(ts)
    ref = trajectory.sample(np.arange(samples) * ts)
    reference = np.column_stack([ref.position_rad, ref.velocity_rad_s])
    u = problem.input
    # a stiff PD of the same bandwidth as the sliding line: e' + c e = 0
    c = problem.controller.c
    kd = 20.0 * problem.plant.beta_max * c
    kp = kd * c
    simulate(law, plants.subset(np.arange(10)), options, tol)  # warm-up
    lean_loop(plants.beta[:10], plants.alpha[:10], reference[:5], ts, u.u_min, u.u_max, kp, kd)
    best_bsopt, best_lean = float("inf"), float("inf")
    for _ in range(repeats):  # interleaved: the same machine load for both
        best_bsopt = min(best_bsopt, _min_time(lambda: simulate(law, plants, options, tol), 1))
        best_lean = min(best_lean, _min_time(lambda: lean_loop(
            plants.beta, plants.alpha, reference, ts, u.u_min, u.u_max, kp, kd), 1))
    final = lean_loop(plants.beta[:100], plants.alpha[:100], reference, ts, u.u_min, u.u_max,
                      kp, kd)
    return {
        "plants": PLANTS, "horizon_s": HORIZON_S, "samples": samples, "substeps": SUBSTEPS,
        "bsopt_min_s": best_bsopt, "lean_min_s": best_lean,
        "ratio": best_bsopt / best_lean, "target_ratio": TARGET_RATIO,
        "met": best_bsopt / best_lean <= TARGET_RATIO, "repeats": repeats,
        # the lean loop does move the plants (a sanity check, not a benchmark figure)
        "lean_final_error_rad_max": float(np.max(np.abs(final - problem.move.distance_rad))),
    }


if __name__ == "__main__":
    print(json.dumps(run(quick="--quick" in sys.argv), indent=2))
