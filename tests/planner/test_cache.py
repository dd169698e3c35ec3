"""The planner cache: a definite answer to the same input is given again without a run."""

from __future__ import annotations

from pathlib import Path

import pytest

import app.planner.fast_downward as fast_downward
from app.pddl.model import GroundAction, Plan
from app.planner import PlannerResult, PlannerStatus, run_fast_downward
from app.planner.cache import PLANNER_CACHE, PlannerCache, input_key


def _blocksworld(benchmarks: Path) -> tuple[str, str]:
    folder = benchmarks / "blocksworld"
    return (folder / "domain.pddl").read_text(), (folder / "p01.pddl").read_text()


def _counting_runs(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    runs: list[str] = []
    real = fast_downward._run

    def counted(*args: object) -> PlannerResult:
        runs.append(str(args[2]))
        return real(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(fast_downward, "_run", counted)
    return runs


def test_the_same_input_is_planned_once_and_answered_alike(
    benchmarks: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    runs = _counting_runs(monkeypatch)
    domain, problem = _blocksworld(benchmarks)
    first = run_fast_downward(domain, problem)
    # The default search finds the same plan whatever its time: the limit is no part of
    # the key, so the validation's shorter limit finds the answer too.
    again = run_fast_downward(domain, problem, timeout_s=5.0)
    assert len(runs) == 1 and PLANNER_CACHE.hits == 1
    assert first.solved and not first.cached and first.time_s > 0
    assert again.cached and again.time_s == 0.0 and again.plan == first.plan
    assert again.status is first.status and again.exit_code == first.exit_code
    # Another problem is another input; no cache means a run every time.
    other = problem.replace("(ON D C) (ON C A) (ON A B)", "(ON D C)")
    assert other != problem
    assert run_fast_downward(domain, other).solved and len(runs) == 2
    run_fast_downward(domain, problem, cache=None)
    assert len(runs) == 3


def test_an_unsolvable_goal_is_remembered_but_a_time_limit_is_not(
    benchmarks: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    runs = _counting_runs(monkeypatch)
    domain, problem = _blocksworld(benchmarks)
    impossible = problem.replace("(ON D C)", "(ON D D)")
    assert run_fast_downward(domain, impossible).status is PlannerStatus.UNSOLVABLE
    assert run_fast_downward(domain, impossible).cached and len(runs) == 1
    cache = PlannerCache()
    for status in (PlannerStatus.TIMEOUT, PlannerStatus.OUT_OF_MEMORY, PlannerStatus.ERROR):
        cache.put(status.value, PlannerResult(status))
        assert cache.get(status.value) is None  # the machine's doing, not the input's
    assert len(cache) == 0


def test_an_anytime_search_keys_on_its_time_limit() -> None:
    base = ("(define (domain d))", "(define (problem p))")
    assert input_key(*base, "lama-first", 2, None) == input_key(*base, "lama-first", 30, None)
    anytime = "seq-sat-lama-2011"
    assert input_key(*base, anytime, 2, None) != input_key(*base, anytime, 30, None)
    assert input_key(*base, "lama-first", 2, None) != input_key(*base, "lama-first", 2, 512)


def test_the_least_recently_used_answer_leaves_first() -> None:
    cache = PlannerCache(max_entries=2)
    plan = Plan((GroundAction("a", ()),))
    for key in ("x", "y"):
        cache.put(key, PlannerResult(PlannerStatus.SOLVED, plan=plan))
    assert cache.get("x") is not None  # x is now the more recent
    cache.put("z", PlannerResult(PlannerStatus.UNSOLVABLE))
    assert cache.get("y") is None and cache.get("x") is not None and cache.get("z") is not None
    assert len(cache) == 2


def test_a_model_level_plan_says_it_was_answered_from_the_cache(benchmarks: Path) -> None:
    from app.pddl.parser import parse_domain, parse_problem
    from app.planner import plan

    domain_text, problem_text = _blocksworld(benchmarks)
    domain = parse_domain(domain_text)
    problem = parse_problem(problem_text, domain)
    first, again = plan(domain, problem), plan(domain, problem)
    assert first.solved and not first.cached
    assert again.cached and again.plan == first.plan and again.goal_atoms_reached == 3
