"""The thin tasks: one per step of the loop, plus recovery. Each takes ids, runs the step
through ``app.service.steps`` (which loads, computes and commits), then enqueues the next."""

from __future__ import annotations

import logging
import os
import socket
from typing import Any

from celery.signals import worker_process_init, worker_ready
from sqlalchemy.exc import SQLAlchemyError

from app.db.engine import dispose_engines
from app.induction.state import Phase
from app.plugins import load_plugins
from app.service.dispatch import RECOVER_TASK, TASKS, StepMessage
from app.service.jobs import recover_if_stale, schedule_recovery
from app.service.runs import RunCache
from app.service.steps import run_step
from app.settings import get_settings
from workers.celery_app import app, dispatcher

log = logging.getLogger(__name__)
load_plugins(get_settings())  # environments of one's own, before any task arrives
RUNS = RunCache()  # this process's jobs: worlds and environments, so replay is rare


def _step(task: Any, phase: Phase, job_id: str, seq: int, epoch: int) -> str:
    settings = get_settings()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    message = StepMessage(job_id, seq, epoch, phase)
    try:
        outcome = run_step(settings.resolved_database_url, message, RUNS, worker)
        if outcome.next is not None:
            dispatcher.send(outcome.next, outcome.proposer)
    except Exception as exc:  # the database or broker, not the step: try again later
        RUNS.drop(job_id)
        log.warning("job %s step %d (%s): %s; retrying", job_id, seq, phase, exc)
        raise task.retry(exc=exc, countdown=RETRY_S, max_retries=RETRIES) from exc
    log.info("job %s step %d (%s): %s", job_id, seq, phase, outcome.note)
    return outcome.note


RETRY_S, RETRIES = 5, 12  # about a minute of database or broker trouble


@app.task(name=TASKS[Phase.INIT], bind=True)
def init(self: Any, job_id: str, seq: int, epoch: int) -> str:
    return _step(self, Phase.INIT, job_id, seq, epoch)


@app.task(name=TASKS[Phase.SAMPLE], bind=True)
def sample(self: Any, job_id: str, seq: int, epoch: int) -> str:
    return _step(self, Phase.SAMPLE, job_id, seq, epoch)


@app.task(name=TASKS[Phase.EXECUTE], bind=True)
def execute(self: Any, job_id: str, seq: int, epoch: int) -> str:
    return _step(self, Phase.EXECUTE, job_id, seq, epoch)


@app.task(name=TASKS[Phase.CHECK], bind=True)
def check(self: Any, job_id: str, seq: int, epoch: int) -> str:
    return _step(self, Phase.CHECK, job_id, seq, epoch)


@app.task(name=TASKS[Phase.PREDICT], bind=True)
def predict_error(self: Any, job_id: str, seq: int, epoch: int) -> str:
    return _step(self, Phase.PREDICT, job_id, seq, epoch)


@app.task(name=TASKS[Phase.UPDATE], bind=True)
def update_belief(self: Any, job_id: str, seq: int, epoch: int) -> str:
    return _step(self, Phase.UPDATE, job_id, seq, epoch)


@app.task(name=TASKS[Phase.VALIDATE], bind=True)
def validate(self: Any, job_id: str, seq: int, epoch: int) -> str:
    return _step(self, Phase.VALIDATE, job_id, seq, epoch)


@app.task(name=TASKS[Phase.DONE], bind=True)
def finish(self: Any, job_id: str, seq: int, epoch: int) -> str:
    return _step(self, Phase.DONE, job_id, seq, epoch)


@app.task(name=RECOVER_TASK)
def recover(job_id: str, seen_seq: int) -> bool:
    settings = get_settings()
    return recover_if_stale(
        settings.resolved_database_url, job_id, seen_seq, settings.stale_after_s, dispatcher
    )


@worker_process_init.connect
def _fresh_connections(**_: Any) -> None:
    dispose_engines()  # pooled connections must not cross a fork


@worker_ready.connect
def _recover_stale_jobs(**_: Any) -> None:
    settings = get_settings()
    try:
        count = schedule_recovery(
            settings.resolved_database_url, dispatcher, settings.stale_after_s
        )
    except SQLAlchemyError as exc:  # e.g. the schema is not migrated yet: work goes on
        log.warning("no recovery check at start: %s", exc)
        return
    log.info("recovery checks scheduled for %d active jobs", count)
