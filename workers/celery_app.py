"""The Celery application: queues, reliability settings, and the dispatcher the API and the
tasks use to enqueue steps.

Reliability: a task is acknowledged only after it ran (``acks_late``), a worker takes one
message at a time (prefetch 1), and a message whose worker process died is requeued
(``task_reject_on_worker_lost``). Steps are idempotent (see ``app.service.steps``), so a
redelivered message does nothing twice.
"""

from __future__ import annotations

from typing import Any

from celery import Celery

from app.service.dispatch import RECOVER_TASK, StepMessage, queue_for
from app.settings import Settings, get_settings


def broker_options(settings: Settings) -> dict[str, Any]:
    if not settings.uses_filesystem_broker:
        return {}
    folder = settings.broker_folder
    for sub in ("queue", "processed", "control"):
        (folder / sub).mkdir(parents=True, exist_ok=True)
    return {
        "data_folder_in": str(folder / "queue"),
        "data_folder_out": str(folder / "queue"),
        "processed_folder": str(folder / "processed"),
        "control_folder": str(folder / "control"),
        "store_processed": False,
        # Polled folders: the default 1 s between polls would add a second to every step.
        "polling_interval": 0.05,
    }


def create_celery(settings: Settings) -> Celery:
    celery = Celery("psalmv", broker=settings.resolved_broker_url, backend=settings.result_backend)
    celery.conf.update(
        task_acks_late=True,
        task_reject_on_worker_lost=True,
        # A task that failed or hit its hard limit is not acknowledged: it comes back, and
        # the step's attempt counter (app.service.steps) decides when to give up.
        task_acks_on_failure_or_timeout=False,
        task_acks_on_failure=False,
        task_acks_on_timeout=False,
        worker_prefetch_multiplier=1,
        task_ignore_result=settings.result_backend is None,
        task_soft_time_limit=settings.task_soft_time_limit_s,
        task_time_limit=settings.task_time_limit_s,
        task_default_queue="default",
        task_serializer="json",
        accept_content=["json"],
        broker_transport_options=broker_options(settings),
        broker_transport=(
            "workers.filesystem_broker:Transport" if settings.uses_filesystem_broker else None
        ),
        broker_connection_retry_on_startup=True,
        worker_hijack_root_logger=False,
        # The filesystem transport has no fanout for remote control in every kombu release.
        worker_enable_remote_control=not settings.uses_filesystem_broker,
        include=["workers.tasks"],
    )
    return celery


class CeleryDispatcher:
    """Sends step messages by task name, so the API needs none of the task code."""

    def __init__(self, celery: Celery) -> None:
        self.celery = celery

    def send(self, message: StepMessage, proposer: str) -> str:
        result = self.celery.send_task(
            message.task,
            args=(message.job_id, message.seq, message.epoch),
            queue=queue_for(message.phase, proposer),
        )
        return str(result.id)

    def send_recover(self, job_id: str, seen_seq: int, countdown_s: float) -> None:
        self.celery.send_task(
            RECOVER_TASK, args=(job_id, seen_seq), queue="default", countdown=countdown_s
        )

    def unreachable(self) -> str | None:
        try:
            with self.celery.connection_for_write() as connection:
                connection.ensure_connection(max_retries=1, timeout=2)
        except Exception as exc:  # reported by /readyz, not raised
            return f"unreachable: {type(exc).__name__}: {exc}"
        return None


app = create_celery(get_settings())
dispatcher = CeleryDispatcher(app)
