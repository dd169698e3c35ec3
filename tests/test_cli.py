"""The psalmv command line, run as users run it: a subprocess, JSON on stdout."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from app.pddl.model import TRUE
from app.pddl.parser import parse_domain
from tests.conftest import BENCHMARKS

BLOCKS = BENCHMARKS / "blocksworld"


def psalmv(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "app", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def test_plan_json_solves_and_validate_accepts_it(tmp_path: Path) -> None:
    run = psalmv("plan", BLOCKS / "domain.pddl", BLOCKS / "p01.pddl", "--json")
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["status"] == "solved" and out["partial"] is False
    assert len(out["plan"]) == 10 and out["plan"][0].startswith("(")
    assert set(out) == {"status", "plan", "partial", "time_s", "message"}
    plan_file = tmp_path / "plan.txt"
    plan_file.write_text("\n".join(out["plan"]) + "\n")
    check = psalmv("validate", BLOCKS / "domain.pddl", BLOCKS / "p01.pddl", plan_file, "--json")
    assert check.returncode == 0, check.stderr
    assert json.loads(check.stdout) == {
        "valid": True,
        "goal_reached": True,
        "failed_step": None,
        "reason": "plan valid",
    }


def test_validate_reports_the_failed_step(tmp_path: Path) -> None:
    plan_file = tmp_path / "plan.txt"
    plan_file.write_text("(unstack b c)\n(unstack c a)\n")  # the hand still holds b
    check = psalmv("validate", BLOCKS / "domain.pddl", BLOCKS / "p01.pddl", plan_file, "--json")
    assert check.returncode == 1
    out = json.loads(check.stdout)
    assert out["valid"] is False and out["goal_reached"] is False
    assert out["failed_step"] == 1


def test_plan_that_misses_the_goal_is_invalid(tmp_path: Path) -> None:
    plan_file = tmp_path / "plan.txt"
    plan_file.write_text("(unstack b c)\n(put-down b)\n")
    check = psalmv("validate", BLOCKS / "domain.pddl", BLOCKS / "p01.pddl", plan_file, "--json")
    out = json.loads(check.stdout)
    assert check.returncode == 1
    assert (out["valid"], out["goal_reached"], out["failed_step"]) == (False, False, None)


def test_f1_json_against_a_domain_missing_a_precondition(tmp_path: Path) -> None:
    truth = (BLOCKS / "domain.pddl").read_text()
    # pick-up loses (handempty): 6 of its 3 + 4 true paths are predicted, nothing extra.
    predicted = truth.replace(
        "(and (clear ?x) (ontable ?x) (handempty))", "(and (clear ?x) (ontable ?x))"
    )
    assert predicted != truth
    path = tmp_path / "predicted.pddl"
    path.write_text(predicted)
    run = psalmv("f1", BLOCKS / "domain.pddl", path, "--json")
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["precision"] == 1.0 and out["recall"] < 1.0
    assert out["per_action"]["stack"]["f1"] == 1.0
    assert out["per_action"]["pick-up"]["recall"] == pytest.approx(6 / 7)


@pytest.mark.parametrize(
    ("domain_text", "expected"),
    [
        ("(define (domain x", "1:18: unexpected end of domain"),
        ("(define (domain x) (:predicates (p)) (:action a :precondition (q)))", "undeclared"),
    ],
)
def test_bad_files_exit_2_without_traceback(
    tmp_path: Path, domain_text: str, expected: str
) -> None:
    path = tmp_path / "domain.pddl"
    path.write_text(domain_text)
    for args in (
        ("plan", path, BLOCKS / "p01.pddl", "--json"),
        ("validate", path, BLOCKS / "p01.pddl", path),
        ("f1", BLOCKS / "domain.pddl", path),
    ):
        run = psalmv(*args)
        assert run.returncode == 2
        assert expected in run.stderr
        assert "Traceback" not in run.stderr and run.stdout == ""


def test_missing_and_binary_files_are_clear_errors(tmp_path: Path) -> None:
    run = psalmv("plan", tmp_path / "nope.pddl", BLOCKS / "p01.pddl")
    assert run.returncode == 2 and "no such file" in run.stderr
    binary = tmp_path / "bin.pddl"
    binary.write_bytes(b"\xff\xfe\x00(define")
    run = psalmv("plan", binary, BLOCKS / "p01.pddl")
    assert run.returncode == 2 and "not UTF-8" in run.stderr and "Traceback" not in run.stderr


def test_problem_with_undeclared_object_is_exit_2(tmp_path: Path) -> None:
    problem = tmp_path / "p.pddl"
    problem.write_text(
        "(define (problem p) (:domain blocks) (:objects a) (:init (clear z)) (:goal (clear a)))"
    )
    run = psalmv("plan", BLOCKS / "domain.pddl", problem)
    assert run.returncode == 2 and "undeclared object 'z'" in run.stderr


def test_repairs_are_warned_on_stderr() -> None:
    tyre = BENCHMARKS / "tyreworld"
    run = psalmv("plan", tyre / "domain.pddl", tyre / "p01.pddl", "--json")
    assert run.returncode == 0
    assert "warning:" in run.stderr and "wrench" in run.stderr
    assert json.loads(run.stdout)["status"] == "solved"


def test_unsolvable_exits_1_with_partial_plan(tmp_path: Path) -> None:
    problem = tmp_path / "p.pddl"
    # (on a b) and (on b a) cannot hold together; each alone can.
    problem.write_text(
        "(define (problem p) (:domain blocks) (:objects a b c)"
        " (:init (clear a) (clear b) (clear c) (ontable a) (ontable b) (ontable c) (handempty))"
        " (:goal (and (on a b) (on b a) (on c a))))"
    )
    run = psalmv("plan", BLOCKS / "domain.pddl", problem, "--json", "--timeout", "20")
    assert run.returncode == 1
    out = json.loads(run.stdout)
    assert out["status"] == "unsolvable" and out["partial"] is True and out["plan"]


def test_run_learns_blocksworld_and_writes_outputs(tmp_path: Path) -> None:
    out = tmp_path / "out"
    run = psalmv(
        "run",
        "--domain",
        BLOCKS / "domain.pddl",
        "--problem",
        BLOCKS / "p01.pddl",
        "--json",
        "--out",
        out,
    )
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout)
    assert summary["status"] == "succeeded" and summary["goal_reached"] is True
    assert summary["f1"] == 1.0 and summary["llm_calls"] == 0
    for key in ("nr", "nes", "iterations", "plan", "domain_pddl", "problem_pddl", "wall_s"):
        assert key in summary
    assert sorted(p.name for p in out.iterdir()) == [
        "domain.pddl",
        "plan.txt",
        "problem.pddl",
        "trace.json",
    ]
    check = psalmv("validate", BLOCKS / "domain.pddl", BLOCKS / "p01.pddl", out / "plan.txt")
    assert check.returncode == 0, check.stdout
    learned = psalmv("f1", BLOCKS / "domain.pddl", out / "domain.pddl", "--json")
    assert json.loads(learned.stdout)["f1"] == 1.0


def test_run_progress_without_json() -> None:
    run = psalmv("run", "--domain", BLOCKS / "domain.pddl", "--problem", BLOCKS / "p01.pddl")
    assert run.returncode == 0
    assert "iteration" in run.stdout and "NES" in run.stdout and "F1 1.000" in run.stdout


def test_run_says_what_the_data_could_not_decide() -> None:
    tpp = BENCHMARKS / "tpp"
    run = psalmv("run", "--domain", tpp / "domain.pddl", "--problem", tpp / "p01.pddl")
    assert run.returncode == 0, run.stderr
    assert "one object in every success of load: ?l1 = ?l3, ?l2 = ?l4" in run.stdout


def test_run_reports_its_guesses_apart_and_no_guess_leaves_them_out() -> None:
    home = ("run", "--env", "household", "--opt", "seed=0", "--max-steps", "200", "--json")
    guessing, plain = psalmv(*home), psalmv(*home, "--no-guess")
    assert guessing.returncode == 0 and plain.returncode == 0, guessing.stderr + plain.stderr
    guessed, learned = json.loads(guessing.stdout), json.loads(plain.stdout)
    assert "cleanobject" in guessed["guessed"] and learned["guessed"] == []
    assert guessed["learned_f1"] == learned["f1"] == learned["learned_f1"] < guessed["f1"]
    assert guessed["plan"] == learned["plan"] and guessed["nes"] == learned["nes"]
    clean = [parse_domain(out["domain_pddl"]).action("cleanobject") for out in (guessed, learned)]
    assert clean[0].precondition != TRUE and clean[1] == clean[1].skeleton()


def test_run_bad_inputs_are_clear_errors(tmp_path: Path) -> None:
    run = psalmv("run", "--env", "nowhere")
    assert run.returncode == 2 and "nowhere" in run.stderr and "pddl" in run.stderr
    no_actions = tmp_path / "d.pddl"
    no_actions.write_text(
        "(define (domain blocks) (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty)"
        " (holding ?x)))"
    )
    run = psalmv("run", "--domain", no_actions, "--problem", BLOCKS / "p01.pddl")
    assert run.returncode == 2 and "no actions" in run.stderr
    mismatch = tmp_path / "p.pddl"
    mismatch.write_text(
        "(define (problem p) (:domain blocks) (:objects a) (:init (on a zz)) (:goal (clear a)))"
    )
    run = psalmv("run", "--domain", BLOCKS / "domain.pddl", "--problem", mismatch)
    assert run.returncode == 2 and "undeclared object 'zz'" in run.stderr
    for option, value, named in (
        ("--observability", "sideways", "observability"),
        ("--proposer", "oracle", "proposer"),
        ("--max-steps", "0", "max-steps"),
        ("--planner-timeout", "nan", "planner_timeout_s"),
    ):
        run = psalmv(
            "run",
            "--domain",
            BLOCKS / "domain.pddl",
            "--problem",
            BLOCKS / "p01.pddl",
            option,
            value,
        )
        assert run.returncode == 2 and named in run.stderr, (option, run.stderr)
        assert "Traceback" not in run.stderr


def test_worker_and_serve_refuse_bad_options_clearly(tmp_path: Path) -> None:
    run = psalmv("worker", "--queues", "env,gpu")
    assert run.returncode == 2 and "gpu" in run.stderr and "planner" in run.stderr
    assert "Traceback" not in run.stderr
    plugged = subprocess.run(
        [sys.executable, "-m", "app", "serve", "--no-workers"],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "PSALMV_PLUGINS": "no_such_plugin_module"},
    )
    assert plugged.returncode == 2 and "cannot import 'no_such_plugin_module'" in plugged.stderr
    assert "Traceback" not in plugged.stderr
    run = psalmv("serve", "--demo", tmp_path / "missing", "--no-workers")
    assert run.returncode == 2 and "neither an environment (blocksworld, " in run.stderr
    (tmp_path / "empty").mkdir()
    run = psalmv("serve", "--demo", tmp_path / "empty", "--no-workers")
    assert run.returncode == 2 and "no such file" in run.stderr
    assert "Traceback" not in run.stderr
