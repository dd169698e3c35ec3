"""The remote pair end to end: ``psalmv env-serve`` serves an environment over HTTP, the
``remote`` environment acts in it, and a run gives what the local environment gives; a
remote that goes away ends the run as failed, with what was recorded kept."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from app.envs import make_environment
from app.envs.base import EnvSpecError
from app.envs.remote import described_horizon
from app.induction.runner import induce
from app.induction.state import LoopConfig, LoopState, Status

ROOT = Path(__file__).resolve().parents[2]


def _port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@pytest.fixture
def served() -> Iterator[tuple[str, subprocess.Popen[bytes]]]:
    port = _port()
    server = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "app",
            "env-serve",
            "blocksworld",
            "--opt",
            "task=1",
            "--port",
            str(port),
        ],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            httpx.get(f"{url}/describe", timeout=1).raise_for_status()
            break
        except httpx.HTTPError:
            time.sleep(0.1)
    try:
        yield url, server
    finally:
        if server.poll() is None:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait()


def test_a_run_through_the_remote_pair_equals_the_local_run(
    served: tuple[str, subprocess.Popen[bytes]],
) -> None:
    url, _ = served
    remote = make_environment("remote", {"url": url, "retries": 0})
    local = make_environment("blocksworld", {"task": 1})
    assert remote.task_text == local.task_text
    assert remote.skeleton() == local.skeleton()
    assert remote.reset_free is False and remote.episode_horizon is None
    got = induce(remote, LoopConfig(seed=0)).summary()
    want = induce(local, LoopConfig(seed=0)).summary()
    for key in ("status", "f1", "nes", "nr", "iterations", "plan", "domain_pddl"):
        assert got[key] == want[key], key
    picture = remote.render()
    assert picture is not None and picture.startswith(b"\x89PNG")


def test_a_remote_that_goes_away_fails_the_run_and_keeps_what_was_recorded(
    served: tuple[str, subprocess.Popen[bytes]],
) -> None:
    url, server = served
    remote = make_environment("remote", {"url": url, "retries": 1, "timeout_s": 2})
    seen: list[LoopState] = []

    def kill_after_some_steps(state: LoopState, record: object, world: object) -> None:
        seen.append(state)
        if state.nes >= 5 and server.poll() is None:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait()

    result = induce(remote, LoopConfig(seed=0), on_step=kill_after_some_steps)
    state = result.state
    assert state.status is Status.FAILED
    assert "remote environment" in state.message and "unreachable" in state.message
    before = [s for s in seen if s.status is Status.RUNNING][-1]
    assert state.transitions == before.transitions and state.nes == before.nes >= 5


def test_a_reset_free_environment_says_so_in_its_description() -> None:
    from app.envs.remote import describe_json

    env = make_environment("blocksworld", {"reset_free": True})
    assert describe_json(env)["reset_free"] is True
    assert describe_json(make_environment("blocksworld", {}))["reset_free"] is False


def test_an_episode_horizon_is_described_where_the_measure_has_one() -> None:
    from app.envs.remote import describe_json

    pytest.importorskip("overcooked_ai_py")
    assert describe_json(make_environment("overcooked", {}))["episode_horizon"] == 100
    assert describe_json(make_environment("blocksworld", {}))["episode_horizon"] is None


def test_the_survey_of_a_partially_seen_environment_is_described_and_passed_on() -> None:
    from app.envs.remote import describe_json
    from app.envs.wrappers import DelegatingEnvironment

    home = make_environment("household", {"seed": 1})
    survey = describe_json(home)["survey"]
    assert survey and survey == [str(a) for a in home.survey()]
    assert DelegatingEnvironment(home).survey() == home.survey()


def test_a_remote_nobody_serves_is_a_clear_error() -> None:
    with pytest.raises(EnvSpecError, match="unreachable"):
        make_environment("remote", {"url": "http://127.0.0.1:9", "retries": 0})
    with pytest.raises(EnvSpecError, match="needs option 'url'"):
        make_environment("remote", {})


@pytest.mark.parametrize("bad", [0, -5, 2.5, "100", True])
def test_an_episode_horizon_that_is_no_positive_step_count_is_refused(bad: object) -> None:
    with pytest.raises(ValueError, match="episode_horizon must be null or a positive integer"):
        described_horizon(bad)
    assert described_horizon(None) is None and described_horizon(100) == 100
