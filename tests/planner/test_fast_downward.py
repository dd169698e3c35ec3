"""The text-level runner against the real Fast Downward binary (no mocks)."""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import pytest

from app.pddl.model import GroundAction, Plan
from app.planner import PlannerStatus, known_aliases, run_fast_downward
from app.planner.fast_downward import run_in_process_group, search_arguments
from app.planner.fd_output import find_plan_file, meaningful_lines, parse_sas_plan, status_for


def _read(benchmarks: Path, domain: str, problem: str) -> tuple[str, str]:
    folder = benchmarks / domain
    return (folder / "domain.pddl").read_text(), (folder / problem).read_text()


def _tower_problem(n: int) -> str:
    """Blocksworld: reverse a tower of ``n`` blocks (easy for lama, hopeless for blind A*)."""
    blocks = " ".join(f"b{i}" for i in range(n))
    init = ["(handempty)", "(ontable b0)", f"(clear b{n - 1})"]
    init += [f"(on b{i + 1} b{i})" for i in range(n - 1)]
    goal = [f"(ontable b{n - 1})", "(clear b0)"] + [f"(on b{i} b{i + 1})" for i in range(n - 1)]
    return (
        f"(define (problem tower{n}) (:domain blocks) (:objects {blocks})"
        f" (:init {' '.join(init)}) (:goal (and {' '.join(goal)})))"
    )


@pytest.fixture
def private_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Point tempfile at an empty folder, so we can see that the planner leaves nothing."""
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    return tmp_path


def test_solves_blocksworld_p01(benchmarks: Path, private_tmp: Path) -> None:
    before = sorted((benchmarks / "blocksworld").iterdir())
    result = run_fast_downward(*_read(benchmarks, "blocksworld", "p01.pddl"))
    assert result.status is PlannerStatus.SOLVED and result.solved
    assert result.exit_code == 0
    assert isinstance(result.plan, Plan) and len(result.plan) > 0
    assert all(isinstance(step, GroundAction) for step in result.plan)
    assert result.plan.steps[0] == GroundAction("unstack", ("b", "c"))
    assert not result.partial and result.time_s > 0
    assert list(private_tmp.iterdir()) == []  # temporary directory removed
    assert sorted((benchmarks / "blocksworld").iterdir()) == before  # nothing written there


def test_conditional_effects_and_quantifiers_with_lama_first(benchmarks: Path) -> None:
    briefcase = run_fast_downward(*_read(benchmarks, "briefcaseworld", "p03.pddl"))
    assert briefcase.status is PlannerStatus.SOLVED and briefcase.plan
    fulladl = run_fast_downward(*_read(benchmarks, "miconic-fulladl", "p01.pddl"))
    assert fulladl.status is PlannerStatus.SOLVED and fulladl.plan


def test_anytime_alias_takes_the_last_plan(benchmarks: Path) -> None:
    result = run_fast_downward(
        *_read(benchmarks, "blocksworld", "p03.pddl"), search="seq-sat-lama-2011", timeout_s=5
    )
    assert result.status is PlannerStatus.SOLVED and result.plan
    assert len(result.plan) < 20  # sas_plan.1 has 20 steps, the better sas_plan.2 has 16


def test_search_string(benchmarks: Path) -> None:
    result = run_fast_downward(
        *_read(benchmarks, "blocksworld", "p01.pddl"), search="lazy_greedy([ff()])"
    )
    assert result.status is PlannerStatus.SOLVED and result.plan


def test_timeout(benchmarks: Path, private_tmp: Path) -> None:
    domain = (benchmarks / "blocksworld" / "domain.pddl").read_text()
    started = time.monotonic()
    result = run_fast_downward(domain, _tower_problem(12), search="astar(blind())", timeout_s=1)
    assert result.status is PlannerStatus.TIMEOUT, result.message
    assert result.plan is None
    assert time.monotonic() - started < 4
    assert list(private_tmp.iterdir()) == []


def test_bad_input_carries_the_translators_message() -> None:
    domain = """(define (domain costly) (:requirements :strips :action-costs)
      (:predicates (at ?x)) (:functions (totalCost) - number)
      (:action go :parameters (?a ?b) :precondition (at ?a)
        :effect (and (at ?b) (not (at ?a)) (increase (totalCost) 1))))"""
    problem = """(define (problem p) (:domain costly) (:objects x y)
      (:init (at x) (= (totalCost) 0)) (:goal (at y)))"""
    result = run_fast_downward(domain, problem)
    assert result.status is PlannerStatus.BAD_INPUT
    assert result.exit_code == 31
    assert "Syntax: (increase (total-cost) ASSIGNMENT)" in result.message
    assert "Got: (increase (totalcost) 1)" in result.message
    assert "INFO" not in result.message and "Parsing" not in result.message


def test_syntax_error_is_bad_input() -> None:
    domain = "(define (domain d) (:predicates (p)) (:action a :parameters () :effect (p)))"
    result = run_fast_downward(domain, "(define (problem q) (:domain d) (:init) (:goal (p))")
    assert result.status is PlannerStatus.BAD_INPUT
    assert "Missing ')'" in result.message


def test_unsupported_conditional_effects_with_lmcut(benchmarks: Path) -> None:
    result = run_fast_downward(
        *_read(benchmarks, "briefcaseworld", "p01.pddl"), search="astar(lmcut())"
    )
    assert result.status is PlannerStatus.UNSUPPORTED
    assert result.exit_code == 34
    assert "does not support conditional effects" in result.message


def test_unsolvable() -> None:
    domain = """(define (domain d) (:predicates (p ?x) (q ?x))
      (:action a :parameters (?x) :precondition (p ?x) :effect (q ?x)))"""
    problem = "(define (problem u) (:domain d) (:objects o k) (:init (p o)) (:goal (q k)))"
    result = run_fast_downward(domain, problem)
    assert result.status is PlannerStatus.UNSOLVABLE
    assert result.exit_code in (10, 11) and result.plan is None


def test_unknown_alias_and_bad_search_string(benchmarks: Path) -> None:
    texts = _read(benchmarks, "blocksworld", "p01.pddl")
    unknown = run_fast_downward(*texts, search="lama-last")
    assert unknown.status is PlannerStatus.BAD_INPUT and "lama-first" in unknown.message
    bad = run_fast_downward(*texts, search="foo()")
    assert bad.status is PlannerStatus.BAD_INPUT and bad.exit_code == 33
    assert "Plugin 'foo' is not defined." in bad.message


def test_aliases_and_search_arguments() -> None:
    assert {"lama-first", "seq-sat-lama-2011", "seq-opt-lmcut"} <= known_aliases()
    assert search_arguments("lama-first") == (["--alias", "lama-first"], [])
    assert search_arguments("astar(lmcut())") == ([], ["--search", "astar(lmcut())"])


def test_exit_code_mapping() -> None:
    expected = {
        PlannerStatus.SOLVED: (0, 1, 2, 3),
        PlannerStatus.UNSOLVABLE: (10, 11, 12),
        PlannerStatus.OUT_OF_MEMORY: (20, 22, 24),
        PlannerStatus.TIMEOUT: (21, 23),
        PlannerStatus.ERROR: (30, 32, 35, 99, 256 - 11),
        PlannerStatus.BAD_INPUT: (31, 33, 36),
        PlannerStatus.UNSUPPORTED: (34, 37),
    }
    for status, codes in expected.items():
        for code in codes:
            assert status_for(code)[0] is status, code
    assert "incomplete" in status_for(12)[1]


def test_plan_files(tmp_path: Path) -> None:
    assert find_plan_file(tmp_path) is None
    for name in ("sas_plan.1", "sas_plan.2", "sas_plan.10", "output.sas"):
        (tmp_path / name).write_text("")
    assert find_plan_file(tmp_path) == tmp_path / "sas_plan.10"
    plan = parse_sas_plan("(unstack b c)\n(PUT-DOWN b)\n; cost = 2 (unit cost)\n")
    assert plan == Plan((GroundAction("unstack", ("b", "c")), GroundAction("put-down", ("b",))))
    with pytest.raises(ValueError):
        parse_sas_plan("unstack b c\n")


def test_meaningful_lines_drop_chatter() -> None:
    log = "INFO     Running translator.\nParsing...\n\t->Parsing goal\nUndefined object\nGot: z\n"
    assert meaningful_lines(log + "translate exit code: 31\n") == ["Undefined object", "Got: z"]


def test_wall_clock_safety_net_kills_the_process_group(tmp_path: Path) -> None:
    script = "import subprocess, sys, time\n"
    script += "child = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'])\n"
    script += "open('child.pid', 'w').write(str(child.pid)); time.sleep(60)\n"
    started = time.monotonic()
    code = run_in_process_group([sys.executable, "-c", script], tmp_path, 1.0)
    assert code is None and time.monotonic() - started < 5
    child = int((tmp_path / "child.pid").read_text())
    time.sleep(0.2)
    assert not _alive(child)


def _alive(pid: int) -> bool:
    """Running, not a zombie waiting for its reaper (``/proc/PID/stat`` field 3 is the state)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"
