"""Creating, cancelling, resuming and recovering jobs.

Every input is checked before anything is stored (a rejected request leaves nothing
behind). A job's row is committed before its first task is enqueued, so a worker always
finds what it is sent; the task id is chosen first and stored with the row.
"""

from __future__ import annotations

import uuid
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

from app.db.engine import reading, transaction
from app.db.models import JobRow, as_utc, utcnow
from app.db.repositories import ACTIVE, Jobs
from app.envs import make_environment
from app.induction.backends import check_proposer
from app.induction.state import LoopConfig, Phase
from app.llm.client import LLMConfig
from app.service.dispatch import Dispatcher, StepMessage


class JobNotFoundError(LookupError):
    pass


class JobStateError(Exception):
    """The job is not in a state where the request makes sense (409)."""


class BrokerUnavailableError(RuntimeError):
    """The job is stored but its step could not be enqueued (503); resume it later."""

    def __init__(self, job_id: str, reason: str) -> None:
        super().__init__(f"job {job_id} is stored but could not be enqueued: {reason}")
        self.job_id = job_id


class BudgetError(ValueError):
    """A budget that cannot work (the message names it)."""


@dataclass(frozen=True)
class JobSpec:
    env_name: str
    env_options: dict[str, Any] = field(default_factory=dict)
    proposer: str = "symbolic"
    config: LoopConfig = field(default_factory=LoopConfig)
    llm: LLMConfig | None = None

    def checked(self) -> JobSpec:
        """This spec, if a run can be built from it; else the environment's, the proposer's
        or the budget's own error (EnvSpecError, PDDLError, UnknownProposerError, ValueError)."""
        try:
            self.config.checked()
        except ValueError as exc:
            raise BudgetError(str(exc)) from None
        check_proposer(self.proposer, self.llm)
        if self.llm is not None:
            self.llm.checked()
        make_environment(self.env_name, self.env_options).close()
        return self


def create_job(
    url: str, spec: JobSpec, dispatcher: Dispatcher, stale_after_s: float | None = None
) -> JobRow:
    spec = spec.checked()
    job_id = uuid.uuid4().hex
    with transaction(url) as session:
        job = Jobs(session).add(
            JobRow(
                id=job_id,
                status="queued",
                env_name=spec.env_name,
                env_options=spec.env_options,
                proposer=spec.proposer,
                llm=spec.llm.to_json() if spec.llm else None,
                seed=spec.config.seed,
                config=spec.config.to_json(),
                phase=str(Phase.INIT),
                iteration=0,
                next_seq=0,
                epoch=0,
                metrics={"nes": 0, "nr": 0, "goal_reached": False},
                message="",
            )
        )
    _send(url, dispatcher, job, StepMessage(job_id, 0, 0, Phase.INIT))
    if stale_after_s is not None:  # watched from the start, not only after a worker restart
        dispatcher.send_recover(job_id, 0, stale_after_s)
    return get_job(url, job_id)


def get_job(url: str, job_id: str) -> JobRow:
    with reading(url) as session:
        job = Jobs(session).get(job_id)
        if job is None:
            raise JobNotFoundError(job_id)
        return job


def cancel_job(url: str, job_id: str) -> JobRow:
    with transaction(url) as session:
        job = Jobs(session).locked(job_id)
        if job is None:
            raise JobNotFoundError(job_id)
        if job.status not in ACTIVE:
            raise JobStateError(
                f"job {job_id} is {job.status}; only a queued or running job can be cancelled"
            )
        job.status, job.epoch = "cancelled", job.epoch + 1
        job.finished_at, job.message = utcnow(), "cancelled on request"
    return get_job(url, job_id)


def resume_job(url: str, job_id: str, dispatcher: Dispatcher) -> JobRow:
    """Continue from the first step not recorded. A running job is re-sent its step (its
    worker may have died); a failed or cancelled one runs again from where it stopped."""
    with transaction(url) as session:
        job = Jobs(session).locked(job_id)
        if job is None:
            raise JobNotFoundError(job_id)
        if job.status in ("succeeded", "exhausted"):
            raise JobStateError(f"job {job_id} is {job.status}; there is nothing to resume")
        job.status = "queued" if job.next_seq == 0 else "running"
        job.epoch += 1
        job.error, job.finished_at = None, None
        message = StepMessage(job.id, job.next_seq, job.epoch, Phase(job.phase))
    _send(url, dispatcher, job, message)
    return get_job(url, job_id)


def schedule_recovery(url: str, dispatcher: Dispatcher, stale_after_s: float) -> int:
    """At worker start: for every active job, a check once it would be stale. Returns how
    many were scheduled."""
    now = datetime.now(UTC)
    with transaction(url) as session:
        jobs = [(j.id, j.next_seq, as_utc(j.updated_at)) for j in Jobs(session).active()]
    for job_id, seq, updated in jobs:
        age = (now - updated).total_seconds()
        dispatcher.send_recover(job_id, seq, max(0.0, stale_after_s - age))
    return len(jobs)


def recover_if_stale(
    url: str, job_id: str, seen_seq: int, stale_after_s: float, dispatcher: Dispatcher
) -> bool:
    """Resume the job if it has not moved past ``seen_seq`` for ``stale_after_s``; while it
    is active, the check re-arms itself, so every active job stays watched."""
    with transaction(url) as session:
        job = Jobs(session).locked(job_id)
        if job is None or job.status not in ACTIVE:
            return False
        age = (datetime.now(UTC) - as_utc(job.updated_at)).total_seconds()
        if job.next_seq != seen_seq or age < stale_after_s:
            later = job.next_seq, max(stale_after_s - age, 1.0)
            stale = False
        else:
            job.epoch += 1  # in the same locked transaction: a cancel cannot slip in between
            job.error = None
            message = StepMessage(job.id, job.next_seq, job.epoch, Phase(job.phase))
            later, stale = (job.next_seq, stale_after_s), True
    if stale:
        _send(url, dispatcher, job, message)
    dispatcher.send_recover(job_id, later[0], later[1])
    return stale


def _send(url: str, dispatcher: Dispatcher, job: JobRow, message: StepMessage) -> None:
    try:
        task_id = dispatcher.send(message, job.proposer)
    except Exception as exc:  # the broker: the job stays stored, resumable
        with transaction(url) as session:
            row = Jobs(session).get(job.id)
            if row is not None:
                row.error = {"step": str(message.phase), "message": f"not enqueued: {exc}"}
        raise BrokerUnavailableError(job.id, str(exc)) from exc
    with transaction(url) as session:
        row = Jobs(session).get(job.id)
        if row is not None:
            row.celery_task_id = task_id
