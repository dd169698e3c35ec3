"""How stored rows look in the API's JSON."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from app.db.models import (
    ExecutedActionRow,
    IterationRow,
    JobRow,
    ObservationRow,
    PlannerRunRow,
    StepRunRow,
    as_utc,
)

METRIC_KEYS = ("f1", "precision", "recall", "nr", "nes", "goal_reached")


def iso(moment: datetime | None) -> str | None:
    """ISO 8601 in UTC (SQLite hands back naive datetimes; they were written in UTC)."""
    if moment is None:
        return None
    return as_utc(moment).isoformat()


def job_view(job: JobRow, base: str) -> dict[str, Any]:
    link = f"{base}/api/v1/jobs/{job.id}"
    metrics = {key: job.metrics.get(key) for key in METRIC_KEYS}
    return {
        "id": job.id,
        "status": job.status,
        "env": {"name": job.env_name},
        "proposer": job.proposer,
        "seed": job.seed,
        "phase": job.phase,
        "iteration": job.iteration,
        "steps": job.next_seq,
        "metrics": metrics,
        "message": job.message,
        "result": job.result,
        "error": job.error,
        "celery_task_id": job.celery_task_id,
        "created_at": iso(job.created_at),
        "updated_at": iso(job.updated_at),
        "finished_at": iso(job.finished_at),
        "links": {
            "self": link,
            "iterations": f"{link}/iterations",
            "domain": f"{link}/domain",
            "problem": f"{link}/problem",
            "belief": f"{link}/belief",
            "cancel": f"{link}/cancel",
            "resume": f"{link}/resume",
            "dashboard": f"{base}/jobs/{job.id}",
        },
    }


def iteration_view(row: IterationRow) -> dict[str, Any]:
    return {"number": row.number, "source": row.source, "started_at": iso(row.started_at)}


def step_view(row: StepRunRow) -> dict[str, Any]:
    return {
        "seq": row.seq,
        "iteration": row.iteration,
        "kind": row.kind,
        "status": row.status,
        "attempt": row.attempt,
        "worker": row.worker,
        "input": row.input,
        "output": row.output,
        "error": row.error,
        "started_at": iso(row.started_at),
        "finished_at": iso(row.finished_at),
    }


def action_view(row: ExecutedActionRow) -> dict[str, Any]:
    return {
        "index": row.index,
        "action": row.action,
        "succeeded": row.succeeded,
        "observation_id": row.observation_id,
        "step_run_id": row.step_run_id,
    }


def observation_view(row: ObservationRow, job_link: str) -> dict[str, Any]:
    return {
        "id": row.id,
        "kind": row.kind,
        "true_atoms": row.true_atoms,
        "hidden": row.hidden,
        "image": f"{job_link}/observations/{row.id}/image" if row.image else None,
    }


def planner_view(row: PlannerRunRow) -> dict[str, Any]:
    return {"status": row.status, "plan": row.plan, "time_s": row.time_s, "message": row.message}
