"""The translate server (app.planner.forked) against the driver, on the real Fast Downward."""

from __future__ import annotations

import multiprocessing
import os
import shutil
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.planner import PlannerStatus, fast_downward, run_fast_downward
from app.planner.fast_downward import locate
from app.planner.forked import ForkServer, ServerBusy, ServerUnavailable, server_for
from app.settings import get_settings

CASES = [
    ("blocksworld", "p01.pddl", "lama-first"),
    ("blocksworld", "p03.pddl", "seq-sat-lama-2011"),
    ("briefcaseworld", "p03.pddl", "lama-first"),  # conditional effects, quantifiers
    ("miconic-fulladl", "p01.pddl", "lama-first"),
    ("logistics", "p01.pddl", "astar(lmcut())"),
    ("briefcaseworld", "p01.pddl", "astar(lmcut())"),  # unsupported: exit 34
    ("blocksworld", "p01.pddl", "foo()"),  # the search rejects it: exit 33
]


@pytest.fixture(autouse=True)
def private_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    return tmp_path


@pytest.fixture
def driver_only(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setattr(get_settings(), "planner_fork_server", False)
    yield


def _texts(benchmarks: Path, domain: str, problem: str) -> tuple[str, str]:
    folder = benchmarks / domain
    return (folder / "domain.pddl").read_text(), (folder / problem).read_text()


def _task_dir(benchmarks: Path, domain: str, problem: str) -> Path:
    workdir = Path(tempfile.mkdtemp(prefix="psalmv-test-fd-"))
    shutil.copy(benchmarks / domain / "domain.pddl", workdir / "domain.pddl")
    shutil.copy(benchmarks / domain / problem, workdir / "problem.pddl")
    return workdir


def _lama(server: ForkServer, workdir: Path) -> int | None:
    return server.try_run(
        workdir,
        alias="lama-first",
        search=None,
        time_limit_s=10,
        memory_limit_mb=None,
        wall_timeout_s=10,
    )


def _hard_task_dir(benchmarks: Path) -> Path:
    """Reversing a tower of 12 blocks: seconds of blind A*."""
    workdir = _task_dir(benchmarks, "blocksworld", "p01.pddl")
    blocks = [f"b{i}" for i in range(12)]
    init = ["(handempty)", "(ontable b0)", "(clear b11)"]
    init += [f"(on b{i + 1} b{i})" for i in range(11)]
    goal = ["(ontable b11)", "(clear b0)"] + [f"(on b{i} b{i + 1})" for i in range(11)]
    (workdir / "problem.pddl").write_text(
        f"(define (problem tower) (:domain blocks) (:objects {' '.join(blocks)})"
        f" (:init {' '.join(init)}) (:goal (and {' '.join(goal)})))"
    )
    return workdir


@pytest.mark.parametrize(("domain", "problem", "search"), CASES)
def test_the_server_answers_as_the_driver_does(
    benchmarks: Path, domain: str, problem: str, search: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    texts = _texts(benchmarks, domain, problem)
    forked = run_fast_downward(*texts, search=search, timeout_s=10, cache=None)
    monkeypatch.setattr(get_settings(), "planner_fork_server", False)
    driver = run_fast_downward(*texts, search=search, timeout_s=10, cache=None)
    assert (forked.status, forked.exit_code, forked.plan) == (
        driver.status,
        driver.exit_code,
        driver.plan,
    )
    assert forked.message == driver.message


def test_a_translator_error_is_the_drivers_exit_code(benchmarks: Path) -> None:
    problem = "(define (problem x) (:domain blocksworld) (:objects a) (:init) (:goal (foo a)))"
    domain = (benchmarks / "blocksworld" / "domain.pddl").read_text()
    result = run_fast_downward(domain, problem, cache=None)
    assert result.status is PlannerStatus.BAD_INPUT and result.exit_code == 31
    assert "foo" in result.message


def test_a_wall_clock_timeout_kills_the_server_and_the_next_call_starts_one(
    benchmarks: Path,
) -> None:
    server = ForkServer(locate().root)
    try:
        assert _lama(server, _task_dir(benchmarks, "blocksworld", "p01.pddl")) == 0
        assert server._process is not None
        group = server._process.pid
        workdir = _hard_task_dir(benchmarks)
        started = time.monotonic()
        code = server.try_run(
            workdir,
            alias=None,
            search=["--search", "astar(blind())"],
            time_limit_s=60,
            memory_limit_mb=None,
            wall_timeout_s=0.3,
        )
        assert code is None and time.monotonic() - started < 3
        assert server._process is None
        assert _group_gone(group)  # the server and the search it forked
        assert _lama(server, _task_dir(benchmarks, "blocksworld", "p01.pddl")) == 0
    finally:
        server.stop()


def _group_gone(group: int, wait_s: float = 5.0) -> bool:
    """No process left in the group (a killed child is a zombie until it is reaped)."""
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline:
        try:
            os.killpg(group, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def test_a_busy_server_sends_the_caller_to_the_driver(
    benchmarks: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    server = server_for(locate().root)
    driver_calls: list[int] = []
    run_driver = fast_downward.run_in_process_group

    def counted(*args, **kwargs):  # type: ignore[no-untyped-def]
        driver_calls.append(1)
        return run_driver(*args, **kwargs)

    monkeypatch.setattr(fast_downward, "run_in_process_group", counted)
    taken, release = threading.Event(), threading.Event()

    def hold() -> None:
        with server._lock:
            taken.set()
            release.wait(5)

    holder = threading.Thread(target=hold)
    holder.start()
    taken.wait(5)
    try:
        with pytest.raises(ServerBusy):
            _lama(server, _task_dir(benchmarks, "blocksworld", "p01.pddl"))
        texts = _texts(benchmarks, "blocksworld", "p01.pddl")
        assert run_fast_downward(*texts, cache=None).solved and driver_calls == [1]
    finally:
        release.set()
        holder.join()
    assert run_fast_downward(*texts, cache=None).solved and driver_calls == [1]  # the server


def test_a_server_that_died_is_replaced(benchmarks: Path) -> None:
    texts = _texts(benchmarks, "blocksworld", "p01.pddl")
    assert run_fast_downward(*texts, cache=None).solved
    server = server_for(locate().root)
    first = server._process
    assert first is not None and first.poll() is None
    first.kill()
    first.wait()
    assert run_fast_downward(*texts, cache=None).solved
    assert server._process is not None and server._process.pid != first.pid


def test_a_server_that_fails_mid_call_is_unavailable(benchmarks: Path) -> None:
    server = ForkServer(locate().root)
    try:
        workdir = _task_dir(benchmarks, "blocksworld", "p01.pddl")
        shutil.rmtree(workdir)  # the server cannot enter it: it answers with an error
        with pytest.raises(ServerUnavailable, match="FileNotFoundError"):
            _lama(server, workdir)
    finally:
        server.stop()


def _plan_in_child(texts: tuple[str, str], queue: multiprocessing.Queue) -> None:
    server = server_for(locate().root)
    inherited = server._process.pid if server._process is not None else None
    result = run_fast_downward(*texts, cache=None)
    mine = server._process.pid if server._process is not None else None
    queue.put((result.solved, inherited, mine, os.getpid()))


def test_a_forked_child_starts_its_own_server(benchmarks: Path) -> None:
    """A Celery prefork worker inherits its parent's server: it must not write to it."""
    texts = _texts(benchmarks, "blocksworld", "p01.pddl")
    assert run_fast_downward(*texts, cache=None).solved
    parent_server = server_for(locate().root)._process
    assert parent_server is not None
    queue: multiprocessing.Queue = multiprocessing.get_context("fork").Queue()
    child = multiprocessing.get_context("fork").Process(target=_plan_in_child, args=(texts, queue))
    child.start()
    solved, inherited, mine, _ = queue.get(timeout=30)
    child.join(10)
    assert solved and inherited == parent_server.pid and mine != parent_server.pid
    assert parent_server.poll() is None  # the parent's server is untouched and usable
    assert run_fast_downward(*texts, cache=None).solved


def test_switched_off_the_driver_runs(benchmarks: Path, driver_only: None) -> None:
    texts = _texts(benchmarks, "blocksworld", "p01.pddl")
    server = server_for(locate().root)
    server.stop()
    assert run_fast_downward(*texts, cache=None).solved
    assert server._process is None


def test_a_call_interrupted_while_waiting_stops_the_server(
    benchmarks: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A Celery soft time limit raises inside the wait: the task's late reply must not be
    read as the next call's."""
    server = ForkServer(locate().root)
    try:
        assert _lama(server, _task_dir(benchmarks, "blocksworld", "p01.pddl")) == 0
        first = server._process
        assert first is not None

        def interrupted(*args: object) -> bytes | None:
            raise KeyboardInterrupt

        with monkeypatch.context() as patch:
            patch.setattr(ForkServer, "_read_line", staticmethod(interrupted))
            with pytest.raises(KeyboardInterrupt):
                _lama(server, _hard_task_dir(benchmarks))
        assert server._process is None and first.poll() is not None
        assert _lama(server, _task_dir(benchmarks, "blocksworld", "p01.pddl")) == 0
    finally:
        server.stop()
