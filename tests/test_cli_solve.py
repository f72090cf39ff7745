"""`bsopt solve` end to end with typer's CliRunner: output, JSON, errors and exit codes."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import MINIMAL_TOML, ROOT, write_problem
from test_problem_io import BAD_FILES
from typer.testing import CliRunner

from bsopt.app import app

runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, list(args))


def test_solve_default_prints_the_closed_form():
    result = invoke("solve", "--method", "closed_form")
    assert result.exit_code == 0, result.output
    assert "t_hmin (eq 24)" in result.stdout
    assert "0.678708" in result.stdout


def test_solve_json_has_the_closed_form_keys():
    result = invoke("solve", "--json", "--method", "closed_form")
    assert result.exit_code == 0
    data = json.loads(result.stdout)
    cf = data["closed_form"]
    assert cf["t_min_s"] == pytest.approx(0.6787075253599076, rel=1e-12)
    assert cf["t_hmin_s"] == pytest.approx(0.6787075253599076, rel=1e-12)
    assert cf["t_lmin_s"] == pytest.approx(0.3434045210553142, rel=1e-12)
    assert cf["acceleration_rad_s2"] == pytest.approx(545.6002121595485, rel=1e-12)
    assert data["problem"]["distance_rad"] == pytest.approx(62.83185307179586)


@pytest.mark.parametrize("case, edit, fragment", BAD_FILES, ids=[c[0] for c in BAD_FILES])
def test_bad_file_one_line_exit_2(tmp_path, case, edit, fragment):
    path = write_problem(tmp_path, edit(MINIMAL_TOML))
    result = invoke("solve", str(path))
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert fragment in lines[0]
    assert "Traceback" not in result.output


def test_missing_file_exit_2(tmp_path):
    result = invoke("solve", str(tmp_path / "absent.toml"))
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == [
        f"bsopt: error: {tmp_path / 'absent.toml'}: problem file does not exist"]


def test_unknown_option_is_one_line_exit_2():
    result = invoke("solve", "--no-such-option")
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == ["bsopt: error: No such option: --no-such-option"]


def test_infeasible_problem_exit_3(tmp_path):
    path = write_problem(tmp_path, MINIMAL_TOML.replace("u_max = 5.0", "u_max = 0.02"))
    result = invoke("solve", str(path), "--json")
    assert result.exit_code == 3
    assert json.loads(result.stdout)["closed_form"]["status"] == "infeasible"
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "infeasible" in lines[0] and "disturbance" in lines[0]


def test_help_is_fast_and_imports_nothing_heavy():
    # Heavy libraries must be imported lazily: `bsopt --help` loads none of them.
    code = (
        "import sys\n"
        "from bsopt.app import app\n"
        "from typer.testing import CliRunner\n"
        "r = CliRunner().invoke(app, ['--help'])\n"
        "assert r.exit_code == 0\n"
        "heavy = [m for m in ('casadi', 'cvxpy', 'matplotlib', 'scipy') if m in sys.modules]\n"
        "print(','.join(heavy))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


@pytest.mark.slow
def test_solve_default_runs_all_plans_and_json_keys():
    result = invoke("solve", "--json")
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    to = data["time_optimal"]
    assert to["exact_t_f_s"] == pytest.approx(0.41476, abs=1e-5)
    assert to["exact_t_f_s"] <= to["t_f_s"] <= to["exact_t_f_s"] * 1.005
    assert 0 < to["switch_time_s"] < to["exact_t_f_s"]
    assert to["peak_velocity_rad_s"] == pytest.approx(232.58, abs=0.01)
    assert data["nominal_optimal"]["t_f_s"] < data["lower_bound"]["t_f_s"] <= to["exact_t_f_s"]
    assert "convex" not in data  # opt-in


def test_solve_method_subset_and_convex_bracket():
    result = invoke("solve", "--json", "-m", "exact", "-m", "convex", "-N", "60")
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    lo, hi = data["convex"]["bracket_s"]
    assert lo < data["time_optimal"]["exact_t_f_s"] <= hi
    assert data["time_optimal"]["t_f_s"] is None  # CasADi not run
    assert "closed_form" not in data


def test_solve_table_has_every_plan():
    result = invoke("solve", "-N", "40")
    assert result.exit_code == 0, result.stderr
    for label in ("paper closed form", "robust optimum, exact", "CasADi",
                  "nominal-plant optimum", "lower bound"):
        assert label in result.stdout


def test_plot_png_and_svg_and_no_silent_overwrite(tmp_path):
    png, svg = tmp_path / "p.png", tmp_path / "p.svg"
    assert invoke("solve", "-m", "closed_form", "-m", "exact", "--plot", str(png)).exit_code == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    assert invoke("solve", "-m", "exact", "--plot", str(svg)).exit_code == 0
    assert b"<svg" in svg.read_bytes()[:500]
    again = invoke("solve", "-m", "exact", "--plot", str(png))
    assert again.exit_code == 2 and "--force" in again.stderr
    assert invoke("solve", "-m", "exact", "--plot", str(png), "--force").exit_code == 0


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["-m", "bogus"], "`--method` entry 'bogus' is not known"),
        (["-N", "1"], "`--intervals` (1) must be a whole number in [2, 4000]"),
        (["-N", "100000"], "`--intervals` (100000) must be a whole number in [2, 4000]"),
        (["--plot", "figure.jpg"], "must end in .png, .svg, .pdf"),
    ],
)
def test_bad_options_one_line_exit_2(args, fragment):
    result = invoke("solve", *args)
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0]


def test_velocity_limit_zero_exit_3(tmp_path):
    path = write_problem(tmp_path, MINIMAL_TOML + "[limits]\nvelocity_max_rad_s = 0.0\n")
    result = invoke("solve", str(path), "-m", "exact")
    assert result.exit_code == 3
    assert "velocity_max_rad_s" in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_solver_failure_exit_4(monkeypatch):
    import ballscrew_opt.planning.casadi_ocp as ocp
    from ballscrew_opt.result import PlanResult

    def failing(*args, **kwargs):
        return PlanResult("casadi", "solver_failure", "IPOPT did not converge: Restoration_Failed",
                          62.8)

    monkeypatch.setattr(ocp, "casadi_plan", failing)
    result = invoke("solve", "-m", "casadi", "--json")
    assert result.exit_code == 4
    data = json.loads(result.stdout)
    assert data["status"] == "solver_failure" and data["time_optimal"]["t_f_s"] is None
    assert "solver failure: casadi: IPOPT did not converge" in result.stderr


# --- plans that leave the program, the jerk limit, 80 columns -----------------------
JERK_FILE = str(ROOT / "problems" / "choi_son_jerk_limited.toml")
PLAN_HEADER = ("t_s,position_rad,velocity_rad_s,acceleration_rad_s2,jerk_rad_s3,tau_high,"
               "tau_low,u_feedforward")


def test_json_plan_keys_name_the_plan_the_other_commands_follow():
    paper = json.loads(invoke("solve", "--json", "-m", "exact").stdout)["time_optimal"]
    assert paper["plan_method"] == "exact" and paper["plan_intervals"] is None
    assert paper["plan_t_f_s"] == paper["exact_t_f_s"]
    result = invoke("solve", JERK_FILE, "--json", "-m", "exact", "-m", "casadi")
    assert result.exit_code == 0, result.stderr
    jerk = json.loads(result.stdout)["time_optimal"]
    assert jerk["plan_method"] == "casadi-jerk-limited" and jerk["plan_intervals"] == 200
    # docs/method.md: 0.425409 s at N = 200, 2.6 % above the jerk-free 0.414759 s.
    assert jerk["plan_t_f_s"] == jerk["t_f_s"] == pytest.approx(0.425409, abs=1e-6)
    assert jerk["exact_t_f_s"] == pytest.approx(0.414759, abs=1e-6)
    # With another -N the CasADi row changes but the plan the commands follow does not.
    other = json.loads(invoke("solve", JERK_FILE, "--json", "-m", "casadi", "-N", "50").stdout)
    assert other["time_optimal"]["plan_t_f_s"] == pytest.approx(jerk["plan_t_f_s"], rel=1e-9)
    assert other["time_optimal"]["t_f_s"] != pytest.approx(jerk["plan_t_f_s"], rel=1e-6)


def test_table_says_no_jerk_limit_on_the_exact_row_only_when_there_is_one():
    jerk = invoke("solve", JERK_FILE, "-m", "exact")
    assert jerk.exit_code == 0, jerk.stderr
    exact_row = next(line for line in jerk.stdout.splitlines() if "robust optimum, exact" in line)
    assert "no jerk limit" in exact_row
    assert "follow the jerk-limited CasADi plan (N=200): t_f = 0.425409 s" in " ".join(
        jerk.stdout.split())
    paper = invoke("solve", "-m", "exact")
    assert "no jerk limit" not in paper.stdout
    assert "follow the exact plan: t_f = 0.414759 s" in " ".join(paper.stdout.split())


def _assert_fits_80(text: str, numbers) -> None:
    assert "…" not in text and "..." not in text
    assert max(len(line) for line in text.splitlines()) <= 80
    for number in numbers:
        assert number in text, number


SOLVE_NUMBERS = ("0.678708", "0.414759", "0.425409", "-38.89 %", "0.312623", "0.407326",
                 "232.6", "0.3184", "0.0006909", "0.002332", "62.8319")


def test_table_fits_80_columns_without_cutting_a_number():
    result = runner.invoke(app, ["solve", JERK_FILE], env={"COLUMNS": "80"})
    assert result.exit_code == 0, result.stderr
    _assert_fits_80(result.stdout, SOLVE_NUMBERS)


def test_table_fits_80_columns_in_a_pipe():
    import os

    env = {**os.environ, "COLUMNS": "80"}
    # stdout is a pipe here: the width comes from COLUMNS, not from a terminal.
    out = subprocess.run([sys.executable, "-c", "from bsopt.app import app; app()", "solve",
                          JERK_FILE], capture_output=True, text=True, env=env, check=False)
    assert out.returncode == 0, out.stderr
    _assert_fits_80(out.stdout, SOLVE_NUMBERS)


def test_export_csv_then_simulate_it_settles_as_time_optimal(tmp_path):
    plan = tmp_path / "plan.csv"
    result = invoke("solve", "-m", "exact", "--export", str(plan))
    assert result.exit_code == 0, result.stderr
    assert f"wrote {plan}" in result.stderr
    assert plan.read_text(encoding="utf-8").splitlines()[0] == PLAN_HEADER
    runs = {}
    for kind in ("time-optimal", str(plan)):
        sim = invoke("simulate", "--plants", "vertices", "--trajectory", kind, "--json")
        assert sim.exit_code == 0, sim.stderr
        data = json.loads(sim.stdout)
        assert data["plan_envelope"]["inside"] is True
        runs[kind] = [run["settling_time_s"] for run in data["runs"]]
    assert runs["time-optimal"] == runs[str(plan)]  # same to the sample: here identical
    table = invoke("simulate", "--trajectory", str(plan))
    assert "plan inside the input envelope [-5, 5]" in " ".join(table.stdout.split())


def test_export_json_refuses_to_overwrite_without_force(tmp_path):
    plan = tmp_path / "plan.json"
    assert invoke("solve", "-m", "closed_form", "--export", str(plan)).exit_code == 0
    first = json.loads(plan.read_text(encoding="utf-8"))
    assert first["plan"]["method"] == "exact"  # the plan simulate follows, even with -m
    again = invoke("solve", "-m", "closed_form", "--export", str(plan))
    assert again.exit_code == 2
    assert again.stderr.strip().splitlines() == [
        f"bsopt: error: --export {str(plan)!r} exists; pass --force to replace it"]
    assert invoke("solve", "-m", "closed_form", "--export", str(plan), "--force").exit_code == 0


@pytest.mark.parametrize("name, fragment", [
    ("plan.txt", "must end in .csv or .json"),
    ("missing/plan.csv", "does not exist"),
])
def test_bad_export_name_exit_2_before_work(tmp_path, name, fragment):
    result = invoke("solve", "-m", "exact", "--export", str(tmp_path / name))
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "--export" in lines[0] and fragment in lines[0]


def test_simulate_a_bad_plan_file_is_one_line_naming_row_and_rule(tmp_path):
    plan = tmp_path / "plan.csv"
    plan.write_text("t_s,position_rad,velocity_rad_s,acceleration_rad_s2\n0,0,3.2,0\n"
                    "1,62.83185307179586,0,0\n", encoding="utf-8")
    result = invoke("simulate", "--trajectory", str(plan))
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.output
    assert "row 1: velocity_rad_s (3.2) must be 0 at the start" in lines[0]


def test_simulate_a_plan_outside_the_envelope_says_so(tmp_path):
    # The paper's triangular profile at 0.6 s (its t_min is 0.6787 s) needs more than 5 V.
    import numpy as np

    from ballscrew_opt.trajectory import TriangularProfile

    profile = TriangularProfile(62.83185307179586, 0.6)
    t = np.arange(0, 664) * 0.905e-3
    t = np.append(t[t < 0.6], 0.6)
    s = profile.sample(t)
    rows = np.column_stack([t, s.position_rad, s.velocity_rad_s, s.acceleration_rad_s2])
    plan = tmp_path / "fast.csv"
    plan.write_text("t_s,position_rad,velocity_rad_s,acceleration_rad_s2\n" + "".join(
        ",".join(repr(float(v)) for v in row) + "\n" for row in rows), encoding="utf-8")
    result = invoke("simulate", "--trajectory", str(plan), "--json")
    assert result.exit_code == 0, result.stderr
    check = json.loads(result.stdout)["plan_envelope"]
    assert check["inside"] is False and check["max_violation"] > 0.5
