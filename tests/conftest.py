"""Shared fixtures: the paper's problem and small builders for variants."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from ballscrew_opt import load_problem
from ballscrew_opt.spec import Problem

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def paper_problem() -> Problem:
    return load_problem()


def vary(problem: Problem, **sections) -> Problem:
    """A copy of ``problem`` with fields replaced, e.g. vary(p, plant={"disturbance_max": 0})."""
    changes = {
        name: dataclasses.replace(getattr(problem, name), **values)
        for name, values in sections.items()
    }
    return dataclasses.replace(problem, **changes)


def write_problem(tmp_path: Path, text: str, name: str = "p.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


PAPER_TOML = (ROOT / "problems" / "choi_son_experiment.toml").read_text(encoding="utf-8")

MINIMAL_TOML = """
[move]
distance_rad = 62.83185307179586
[plant]
beta_min = 6.9095e-4
beta_max = 2.3320e-3
alpha_min = 5.9174e-3
alpha_max = 1.9971e-2
disturbance_max = 0.03
[input]
u_min = -5.0
u_max = 5.0
[controller]
c = 7.3787
sample_time_s = 0.905e-3
"""


def exact_held_positions(beta, alpha, drive, ts, theta0=0.0, omega0=0.0):
    """theta at the samples of beta theta'' + alpha theta' = drive_k, each held over a
    sample of ts s, from (theta0, omega0): the exact solution (alpha > 0), shape (N + 1,).

    The independent reference of the simulator's RK4 in tests that feed it the
    simulator's own applied inputs.
    """
    import math

    k = alpha / beta
    e = math.exp(-k * ts)
    th, om, out = float(theta0), float(omega0), [float(theta0)]
    for dk in drive:
        v_inf = dk / alpha
        th = th + v_inf * ts + (om - v_inf) * (1.0 - e) / k
        om = v_inf + (om - v_inf) * e
        out.append(th)
    return np.array(out)
