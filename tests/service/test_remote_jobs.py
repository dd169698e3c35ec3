"""A job acting in a remote environment whose server goes away mid-run: the job fails with
a clear error, and every step recorded before stays recorded."""

from __future__ import annotations

import os
import signal
import subprocess

from sqlalchemy import func, select

from app.db.engine import reading
from app.db.models import ExecutedActionRow, StepRunRow
from app.induction.state import LoopConfig
from app.service.jobs import JobSpec, create_job, get_job
from app.service.runs import RunCache
from tests.envs.test_remote import served  # noqa: F401 (a fixture)
from tests.service.conftest import ListDispatcher, drain


def test_a_disconnected_remote_fails_the_job_and_loses_no_step(
    db_url: str,
    dispatcher: ListDispatcher,
    served: tuple[str, subprocess.Popen[bytes]],  # noqa: F811
) -> None:
    url, server = served
    spec = JobSpec("remote", {"url": url, "retries": 1, "timeout_s": 2}, "symbolic", LoopConfig())
    job = create_job(db_url, spec, dispatcher)
    cache = RunCache()
    drain(db_url, dispatcher, cache, limit=12)
    before = get_job(db_url, job.id)
    assert before.status == "running" and before.metrics["nes"] > 0
    os.killpg(server.pid, signal.SIGKILL)
    server.wait()
    drain(db_url, dispatcher, cache)
    done = get_job(db_url, job.id)
    assert done.status == "failed"
    assert "remote environment" in done.message and "unreachable" in done.message
    with reading(db_url) as session:
        actions = session.scalar(select(func.count()).where(ExecutedActionRow.job_id == job.id))
        seqs = list(session.scalars(select(StepRunRow.seq).where(StepRunRow.job_id == job.id)))
    assert actions >= before.metrics["nes"]
    assert sorted(seqs) == list(range(len(seqs)))
