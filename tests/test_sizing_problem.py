"""From a sizing result to a problem file (`bsopt size --write-problem`), and the library API.

For every shipped sizing spec the written file loads, `bsopt solve FILE` gives the
exact worst-case time that sizing reported for the candidate, and `bsopt simulate
FILE` runs. The box, the limits and the move are also checked against a hand
calculation from the catalogue rows (an independent route to the same numbers).
"""

from __future__ import annotations

import dataclasses
import doctest
import glob
import json
import math
import tomllib

import pytest
from typer.testing import CliRunner

import ballscrew_opt.sizing.run
from ballscrew_opt import load_problem
from ballscrew_opt.errors import InfeasibleError, SpecError
from ballscrew_opt.jsonout import dumps
from ballscrew_opt.sizing import candidate_problem, problem_document, problem_text, size
from bsopt.app import app

SPECS = sorted(glob.glob("problems/sizing_*.toml"))
RIG = "problems/sizing_choi_son_rig.toml"
runner = CliRunner()

#: The exact robust time of `solve` and of sizing are the same phase-plane
#: solution for the same box, limits and velocity cap, found by two root solvers
#: (scalar in planning/exact.bang_bang_move, vectorised in bang_bang_move_times),
#: each converged to machine precision. On the shipped specs they agree to the
#: last bit; 1e-9 relative leaves room for the solvers' stopping rules only.
EXACT_RTOL = 1e-9


@pytest.fixture(scope="module")
def results():
    return {spec: size(spec) for spec in SPECS}


def test_three_shipped_specs():
    assert len(SPECS) >= 3


@pytest.mark.parametrize("spec", SPECS)
def test_written_problem_solves_to_the_sizing_time(spec, results, tmp_path):
    result = results[spec]
    path = tmp_path / "p.toml"
    out = runner.invoke(app, ["size", spec, "--write-problem", str(path), "--json"])
    assert out.exit_code == 0, out.stderr
    assert path.exists()
    problem = load_problem(path)
    assert problem == dataclasses.replace(candidate_problem(result), source=str(path))
    best = int(result.ranking[0])
    t_sizing = float(result.columns["worst_case_time_s"][best])
    assert json.loads(out.stdout)["best"][0]["worst_case_time_s"] == t_sizing

    solved = runner.invoke(app, ["solve", str(path), "--json"])
    assert solved.exit_code == 0, solved.stderr
    t_solve = json.loads(solved.stdout)["time_optimal"]["exact_t_f_s"]
    assert t_solve == pytest.approx(t_sizing, rel=EXACT_RTOL)

    simulated = runner.invoke(app, ["simulate", str(path), "--json"])
    assert simulated.exit_code == 0, simulated.stderr
    assert json.loads(simulated.stdout)


def test_rig_problem_against_hand_calculation(results):
    """HG-KR053 + 1520 on the paper's rig, every number from the catalogue rows by hand."""
    result = results[RIG]
    doc = problem_document(result, 1)
    assert result.name(result.ranking[0]) == "HG-KR053 + 1520"
    motor = result.motors.row(result.motors.model.index("HG-KR053"))
    screw = result.screws.row(result.screws.model.index("1520"))
    lead, d, d_r, length = 0.02, 0.015, screw["root_diameter_m"], 0.82
    j_screw = math.pi * 7850.0 * length * d**4 / 32.0
    rotating = motor["rotor_inertia_kgm2"] + j_screw + 2.0e-6
    reflect = (lead / (2 * math.pi)) ** 2
    j_min = rotating * 0.8 + 0.45 * reflect
    j_max = rotating * 1.2 + 0.55 * reflect
    b_min, b_max = 4.0e-4 + 1.0e-4, 6.0e-4 + 1.6e-4
    # Guide Coulomb friction mu m g (mu = 0.01) is the plant's dry friction, not D:
    # the largest, mu m_max g l / (2 pi eta g_min) = 0.01 x 0.55 x 9.80665 x 0.02 /
    # (2 pi 0.9 x 0.8) = 2.3845e-4 N m; the smallest, eta mu m_min g l / (2 pi g_max)
    # = 0.9 x 0.01 x 0.45 x 9.80665 x 0.02 / (2 pi 1.2) = 1.0535e-4 N m; D holds the
    # rest (no external force, preload or disturbance torque on the rig): 0.
    f_c_max = 0.01 * 0.55 * 9.80665 * lead / (2 * math.pi * 0.9) / 0.8
    f_c_min = 0.9 * 0.01 * 0.45 * 9.80665 * lead / (2 * math.pi) / 1.2
    assert (f_c_max, f_c_min) == (pytest.approx(2.3845e-4, rel=1e-4),
                                  pytest.approx(1.0535e-4, rel=1e-4))
    plant = doc["plant"]
    assert plant["beta_min"] == pytest.approx(j_min / 1.2, rel=1e-12)
    assert plant["beta_max"] == pytest.approx(j_max / 0.8, rel=1e-12)
    assert plant["alpha_min"] == pytest.approx(b_min / 1.2, rel=1e-12)
    assert plant["alpha_max"] == pytest.approx(b_max / 0.8, rel=1e-12)
    assert plant["disturbance_max"] == 0.0
    assert plant["coulomb_max"] == pytest.approx(f_c_max, rel=1e-12)
    assert plant["coulomb_min"] == pytest.approx(f_c_min, rel=1e-12)
    # The curve: HG-KR053's row has none confirmed, so the default (issue 10): the peak
    # 0.56 N m to the rated 3000 rpm, falling linearly to the rated 0.16 N m at 6000 rpm.
    w = 2 * math.pi / 60
    assert doc["input"] == {"u_min": -0.56, "u_max": 0.56, "feedback_margin": 0.05 * 0.56,
                            "torque_speed": [[0.0, 0.56], [3000 * w, 0.56], [6000 * w, 0.16]]}
    # Binding: 0.8 of the first bending mode, lambda = 3.927 (fixed-supported).
    omega_c = 3.927**2 / length**2 * math.sqrt(2.06e11 / 7850.0) * d_r / 4.0
    assert doc["limits"]["velocity_max_rad_s"] == pytest.approx(0.8 * omega_c, rel=1e-12)
    assert doc["limits"]["velocity_max_rad_s"] == pytest.approx(289.49, abs=0.01)
    assert doc["move"]["distance_rad"] == pytest.approx(0.2 * 2 * math.pi / lead, rel=1e-15)
    # The loader's defaults (ballscrew_opt.spec.default_controller), written out: phi =
    # c x band, the band the larger of 10 counts of the 17-bit encoder (0.96 um at the
    # 20 mm lead) and 10 um of travel, so 10 um = 2 pi 1e-5 / 0.02 rad.
    assert 10 * 2 * math.pi / 2**17 < 2 * math.pi * 1e-5 / lead
    assert doc["controller"] == {"c": 30.0, "sample_time_s": 0.001,
                                 "reaching_margin": pytest.approx(0.02 * 0.56, rel=1e-15),
                                 "boundary_layer_rad_s": pytest.approx(
                                     30.0 * 2 * math.pi * 1e-5 / lead, rel=1e-15)}
    rig = doc["rig"]
    assert rig["lead_m"] == lead and rig["motor_power_w"] == 50.0
    assert rig["inertia_min_kgm2"] == pytest.approx(j_min, rel=1e-12)
    assert rig["damping_max_nms_rad"] == pytest.approx(b_max, rel=1e-12)
    assert rig["encoder_counts_per_rev"] == 2**17


def test_text_reads_back_to_the_document_and_names_the_candidate(results):
    result = results[RIG]
    text = problem_text(result, 2)
    assert tomllib.loads(text) == problem_document(result, 2)
    header = [line for line in text.splitlines() if line.startswith("#")]
    second = result.name(result.ranking[1])
    assert second == "SGM7J-01A + 1520"
    assert any("rank 2 of 146" in line for line in header)
    assert any("motor SGM7J-01A (Yaskawa)" in line for line in header)
    assert any("screw 1520 (HIWIN)" in line and "lead 20 mm" in line for line in header)
    assert any("sizing_choi_son_rig.toml" in line for line in header)
    assert "bsopt tune FILE --write" in text
    assert "/work/" not in text  # the spec is named, not where it lies on this machine


def test_ranks_beyond_and_infeasible(results):
    result = results[RIG]
    with pytest.raises(SpecError, match=r"`rank` \(147\) is beyond the 146 candidates"):
        problem_document(result, 147)
    with pytest.raises(SpecError, match=r"`rank` \(0\) must be a whole number >= 1"):
        problem_document(result, 0)
    fast = ballscrew_opt.sizing.run.read_sizing_spec(RIG)
    impossible = dataclasses.replace(fast, move=dataclasses.replace(fast.move, move_time_s=0.02))
    with pytest.raises(InfeasibleError, match="no candidate passes every check"):
        candidate_problem(size(impossible))


def test_library_to_dict_equals_cli_json(results):
    out = runner.invoke(app, ["size", RIG, "--json", "--top", "4"])
    assert out.exit_code == 0, out.stderr
    assert json.loads(dumps(results[RIG].to_dict(top=4))) == json.loads(out.stdout)


def test_library_objective_and_errors():
    by_time = size(RIG, objective="time")
    times = by_time.columns["worst_case_time_s"][by_time.ranking[:5]]
    assert list(times) == sorted(times)
    with pytest.raises(SpecError, match=r"`objective` \('cost'\) must be one of"):
        size(RIG, objective="cost")
    with pytest.raises(SpecError, match="not a sizing file"):
        size("problems/choi_son_experiment.toml")


def test_run_module_doctest():
    failures, tried = doctest.testmod(ballscrew_opt.sizing.run)
    assert tried >= 3 and failures == 0


def test_written_problem_of_a_vertical_spec_carries_the_gravity_sizing_used(results):
    # Issue 17: the problem `size --write-problem` writes for a vertical spec has
    # the constant load sizing planned with, and it is gravity through the screw
    # by hand: 5-8 kg, lead of the candidate, screw efficiency 0.9, gain 1 +- 0.1.
    spec = "problems/sizing_vertical_lift.toml"
    result = results[spec]
    best = int(result.ranking[0])
    problem = candidate_problem(result)
    lead = float(result.candidates["lead_m"][best])
    g, eta, g_min, g_max = 9.80665, 0.9, 0.9, 1.1
    lifting = 8.0 * g * lead / (2 * math.pi * eta * g_min)
    lowering = eta * 5.0 * g * lead / (2 * math.pi * g_max)
    assert problem.plant.constant_load_max == pytest.approx(lifting, rel=1e-12)
    assert problem.plant.constant_load_min == pytest.approx(lowering, rel=1e-12)
    assert problem.plant.constant_load_max == float(result.columns["constant_load_max_nm"][best])
    assert problem.plant.constant_load_min == float(result.columns["constant_load_min_nm"][best])
    # gravity is no longer inside D: D is the friction and drag alone, below the load
    assert problem.plant.disturbance_max < lowering
    assert problem.move.distance_rad > 0  # the up stroke, the one that lifts


def test_geared_candidate_problem_is_at_the_motor_shaft_and_solves_to_the_sizing_time():
    # issue 20 item 4: the written problem is a [plant] box at the motor shaft, so a gear
    # stage (R = 1.5 motor turns per screw turn on the vertical Z axis) enters the box,
    # the move and the limits; `solve` gives sizing's exact time again.
    from ballscrew_opt.planning.exact import solve_exact
    from ballscrew_opt.sizing.spec import read_toml, sizing_spec_from_dict

    doc = read_toml("problems/sizing_vertical_z.toml")
    doc["drive"] = {**doc["drive"], "gear_ratio": 1.5, "gear_inertia_kgm2": 2.0e-6}
    result = size(sizing_spec_from_dict(doc))
    i = int(result.ranking[0])
    problem = candidate_problem(result)
    written = problem_document(result)
    lead = float(result.candidates["lead_m"][i])
    assert written["move"]["distance_rad"] == pytest.approx(2 * math.pi * 0.2 * 1.5 / lead,
                                                            rel=1e-15)
    assert written["rig"]["lead_m"] == pytest.approx(lead / 1.5, rel=1e-15)
    # at the motor the screw's DN limit (4167 rpm of the screw, binding without the gear)
    # is x R = 6250 rpm, so the motor's own 6000 rpm binds now
    w = 2 * math.pi / 60
    dn_motor = 1.5 * float(result.columns["dn_speed_limit_rpm"][i]) * w
    assert dn_motor == pytest.approx(1.5 * 4166.67 * w, rel=1e-5)
    assert written["limits"]["velocity_max_rad_s"] == pytest.approx(6000 * w, rel=1e-12)
    assert str(result.columns["binding_speed_limit"][i]) == "motor_speed"
    assert solve_exact(problem).t_f_s == pytest.approx(
        float(result.columns["worst_case_time_s"][i]), rel=EXACT_RTOL)
    assert "gear stage R = 1.5" in problem_text(result)
