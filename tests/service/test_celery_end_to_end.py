"""The service end to end with real processes: the API under uvicorn, Celery workers per
queue group (docker-compose.yml's topology: default+llm, env, planner), on both setups:
SQLite with the filesystem broker, and Postgres with Redis. Jobs are submitted and read
over HTTP; a worker is killed with SIGKILL mid-job and the job still ends as it should."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest
from sqlalchemy import select

from app.db.engine import transaction
from app.db.migrate import upgrade
from app.db.models import StepRunRow
from app.pddl.parser import parse_domain
from app.serve import WORKER_GROUPS, start_api, start_workers, stop_workers
from app.settings import Settings
from tests.servers import database, redis_broker
from tests.service.test_api import job_body
from tests.service.test_steps import in_process

TERMINAL = {"succeeded", "exhausted", "failed", "cancelled"}


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@dataclass
class Stack:
    settings: Settings
    env: dict[str, str]
    base: str
    api: subprocess.Popen[bytes]
    workers: dict[str, subprocess.Popen[bytes]] = field(default_factory=dict)

    @property
    def url(self) -> str:
        return self.settings.resolved_database_url

    def start_worker(self, name: str) -> None:
        (group,) = [g for g in WORKER_GROUPS if g[0] == name]
        (self.workers[name],) = start_workers(self.settings, [group], self.env)

    def kill_worker(self, name: str) -> None:
        """SIGKILL to the worker and its pool processes: no shutdown, no acks, no requeue."""
        os.killpg(self.workers[name].pid, signal.SIGKILL)
        self.workers[name].wait()

    def kill_pool_process(self, name: str) -> None:
        """SIGKILL to the process running the worker's tasks; its parent sees it die."""
        main = self.workers[name].pid
        children = Path(f"/proc/{main}/task/{main}/children").read_text().split()
        assert children, f"worker {name} has no pool process"
        os.kill(int(children[0]), signal.SIGKILL)

    def logs(self) -> str:
        folder = self.settings.data_dir / "logs"
        return "\n".join(f"== {p.name}\n{p.read_text()[-3000:]}" for p in folder.glob("*.log"))

    def wait_for(self, job_id: str, timeout_s: float = 180.0) -> dict[str, object]:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            job = httpx.get(f"{self.base}/api/v1/jobs/{job_id}", timeout=10).json()
            if job["status"] in TERMINAL:
                return job
            time.sleep(0.2)
        pytest.fail(f"job {job_id} not finished after {timeout_s} s\n{self.logs()}")


@pytest.fixture(params=["sqlite+filesystem", "postgres+redis"])
def stack(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Stack]:
    kind = str(request.param)
    with database(kind.split("+")[0], tmp_path) as url, _broker(kind, tmp_path) as broker:
        env = {
            "PSALMV_DATA_DIR": str(tmp_path),
            "PSALMV_DATABASE_URL": url,
            "PSALMV_BROKER_URL": broker,
            # A killed worker's job counts as stale after 3 s of no progress.
            "PSALMV_STALE_AFTER_S": "3",
            "PSALMV_TASK_SOFT_TIME_LIMIT_S": "60",
            "PSALMV_TASK_TIME_LIMIT_S": "90",
            "PSALMV_PLUGINS": "tests.service.slow_env",
        }
        settings = Settings(data_dir=tmp_path, database_url=url, broker_url=broker, stale_after_s=3)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            upgrade(url)
        port = free_port()
        api = start_api(settings, "127.0.0.1", port, env)
        running = Stack(settings, env, f"http://127.0.0.1:{port}", api)
        try:
            for name, _ in WORKER_GROUPS:
                running.start_worker(name)
            _wait_ready(running)
            yield running
        finally:
            stop_workers([*running.workers.values(), api])


def _broker(kind: str, folder: Path) -> contextlib.AbstractContextManager[str]:
    if kind.endswith("redis"):
        return redis_broker()
    return contextlib.nullcontext("filesystem://")


def _wait_ready(stack: Stack) -> None:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"{stack.base}/readyz", timeout=2).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        if stack.api.poll() is not None:
            break
        time.sleep(0.2)
    pytest.fail(f"the API did not get ready\n{stack.logs()}")


def step_runs(url: str, job_id: str) -> list[StepRunRow]:
    with transaction(url) as session:
        return list(
            session.scalars(
                select(StepRunRow).where(StepRunRow.job_id == job_id).order_by(StepRunRow.seq)
            )
        )


def assert_matches_psalmv_run(job: dict[str, object], stack: Stack) -> None:
    expected = in_process()
    assert job["status"] == expected["status"], stack.logs()
    metrics = job["metrics"]
    assert isinstance(metrics, dict)
    for key in ("f1", "precision", "recall", "nes", "nr", "goal_reached"):
        assert metrics[key] == expected[key], key
    result = job["result"]
    assert isinstance(result, dict) and result["plan"] == expected["plan"]


def test_a_job_submitted_over_http_is_run_by_the_workers(stack: Stack) -> None:
    response = httpx.post(f"{stack.base}/api/v1/jobs", json=job_body(), timeout=30)
    assert response.status_code == 201, response.text
    job = stack.wait_for(response.json()["id"])
    assert_matches_psalmv_run(job, stack)
    job_id = str(job["id"])
    iterations = httpx.get(f"{stack.base}/api/v1/jobs/{job_id}/iterations").json()["items"]
    assert iterations
    for it in iterations:
        detail = httpx.get(f"{stack.base}/api/v1/jobs/{job_id}/iterations/{it['number']}").json()
        assert detail["steps"] and all(s["status"] == "succeeded" for s in detail["steps"])
    runs = step_runs(stack.url, job_id)
    assert [r.seq for r in runs] == list(range(len(runs)))
    # The steps ran on the queues' own workers.
    workers = {r.kind: r.worker for r in runs}
    assert workers["execute"] != workers["validate"] != workers["sample"]
    parse_domain(httpx.get(f"{stack.base}/api/v1/jobs/{job_id}/domain").text)


def wait_for_running_step(stack: Stack, job_id: str, kind: str, after_seq: int = -1) -> int:
    """The seq of a step of ``kind`` caught while a worker runs it."""
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        for run in step_runs(stack.url, job_id):
            if run.kind == kind and run.status == "running" and run.seq > after_seq:
                return run.seq
        time.sleep(0.01)
    pytest.fail(f"no {kind} step seen running\n{stack.logs()}")


def test_workers_killed_mid_step_lose_nothing_and_do_nothing_twice(stack: Stack) -> None:
    """Two faults while the environment is executing actions (0.2 s each): first the pool
    process dies (its worker requeues the message: acks_late, reject_on_worker_lost), then the
    whole worker is killed and restarted (the message is gone with it; the new worker finds
    the job stale and resumes it)."""
    body = job_body()
    body["env"] = {"name": "slow-pddl", "options": {**body["env"]["options"], "delay_s": 0.2}}  # type: ignore[index]
    job_id = httpx.post(f"{stack.base}/api/v1/jobs", json=body, timeout=30).json()["id"]

    first = wait_for_running_step(stack, job_id, "execute")
    stack.kill_pool_process("env")
    second = wait_for_running_step(stack, job_id, "execute", after_seq=first)
    stack.kill_worker("env")
    stack.start_worker("env")

    job = stack.wait_for(job_id)
    assert_matches_psalmv_run(job, stack)
    runs = step_runs(stack.url, job_id)
    assert [r.seq for r in runs] == list(range(len(runs))), "a step run is missing or doubled"
    assert all(r.status == "succeeded" for r in runs)
    attempts = {r.seq: r.attempt for r in runs}
    assert attempts[first] >= 2 and attempts[second] >= 2, attempts
    with transaction(stack.url) as session:
        from app.db.models import ExecutedActionRow, JobRow

        epoch = session.get(JobRow, job_id).epoch  # type: ignore[union-attr]
        indices = list(
            session.scalars(
                select(ExecutedActionRow.index).where(ExecutedActionRow.job_id == job_id)
            )
        )
    assert epoch >= 1, "the restarted worker should have resumed the stale job"
    assert sorted(indices) == list(range(len(indices))) and len(indices) == job["metrics"]["nes"]  # type: ignore[index]


def test_an_llm_job_runs_through_the_llm_queue(stack: Stack) -> None:
    from tests.llm.fake_llm import serve
    from tests.llm.test_llm_loop import perfect

    with serve(perfect()) as fake:
        body = job_body(proposer="llm", llm={"base_url": fake.url, "model": "double"})
        job_id = httpx.post(f"{stack.base}/api/v1/jobs", json=body, timeout=30).json()["id"]
        job = stack.wait_for(job_id)
    assert job["status"] == "succeeded", stack.logs()
    assert job["metrics"]["f1"] == 1.0  # type: ignore[index]
    runs = step_runs(stack.url, job_id)
    default_worker = {r.worker for r in runs if r.kind == "check"}
    # LLM-calling steps went to queue llm, which the default worker group serves.
    assert {r.worker for r in runs if r.kind == "sample"} == default_worker
