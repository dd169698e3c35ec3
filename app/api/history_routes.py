"""Read-only views of a job's history under /api/v1: metric series, domain diffs, the plan."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query, Response

from app.api.errors import not_found
from app.api.routes import SettingsDep
from app.db.engine import reading
from app.db.repositories import Jobs
from app.service.history import VersionMissingError, domain_diff, metric_series, plan_of

history = APIRouter(prefix="/api/v1")


@history.get("/jobs/{job_id}/metrics")
def read_metrics(job_id: str, settings: SettingsDep) -> dict[str, Any]:
    """F1, uncertain belief nodes and NES after each iteration that updated the belief."""
    with reading(settings.resolved_database_url) as session:
        if Jobs(session).get(job_id) is None:
            raise not_found(f"job {job_id}")
        return {"items": [point.to_json() for point in metric_series(session, job_id)]}


@history.get("/jobs/{job_id}/domain/diff")
def read_domain_diff(
    job_id: str,
    settings: SettingsDep,
    old: Annotated[int, Query(alias="from", ge=1)],
    new: Annotated[int, Query(alias="to", ge=1)],
) -> dict[str, Any]:
    """The unified diff between two stored domain versions."""
    with reading(settings.resolved_database_url) as session:
        if Jobs(session).get(job_id) is None:
            raise not_found(f"job {job_id}")
        try:
            lines = domain_diff(session, job_id, old, new)
        except VersionMissingError as exc:
            raise not_found(str(exc)) from None
        return {"from": old, "to": new, "lines": lines}


@history.get("/jobs/{job_id}/plan", response_class=Response)
def read_plan(job_id: str, settings: SettingsDep) -> Response:
    """The final plan, or the last plan found, one action a line (a VAL plan file)."""
    with reading(settings.resolved_database_url) as session:
        job = Jobs(session).get(job_id)
        if job is None:
            raise not_found(f"job {job_id}")
        plan = plan_of(session, job)
        if plan is None:
            raise not_found(f"a plan of job {job_id}")
        return Response("\n".join(plan) + "\n", media_type="text/plain; charset=utf-8")
