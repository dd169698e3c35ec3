"""The dashboard's HTML routes: ``/`` (jobs), ``/jobs/{id}`` and the fragment its script
refreshes. Writes (submit, cancel, resume) go from the page's script to the JSON API."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from fastapi import APIRouter, Query, Request
from fastapi.responses import HTMLResponse
from fastapi.templating import Jinja2Templates

from app.api.routes import STATUSES, SettingsDep
from app.api.views import job_view
from app.dashboard.job_page import age, load_job_page, task_label
from app.db.engine import reading
from app.db.repositories import ACTIVE, filtered_jobs
from app.envs.registry import available_environments
from app.induction.backends import PROPOSERS

HERE = Path(__file__).resolve().parent
STATIC = HERE / "static"
templates = Jinja2Templates(directory=HERE / "templates")
templates.env.globals["age"] = age

pages = APIRouter(include_in_schema=False)


def _base(request: Request) -> str:
    return str(request.base_url).rstrip("/")


@pages.get("/", response_class=HTMLResponse)
def job_list(
    request: Request,
    settings: SettingsDep,
    status: Annotated[str | None, Query()] = None,
    env: Annotated[str | None, Query()] = None,
    backend: Annotated[str | None, Query()] = None,
    fragment: Annotated[bool, Query()] = False,
) -> HTMLResponse:
    problems = []
    if status and status not in STATUSES:
        problems.append(f"status: one of {', '.join(STATUSES)}, got {status!r}")
        status = None
    with reading(settings.resolved_database_url) as session:
        rows = filtered_jobs(session, status or None, env or None, backend or None, limit=200)
        jobs = [{**job_view(row, _base(request)), "task": task_label(row)} for row in rows]
    context = {
        "jobs": jobs,
        "any_active": any(j["status"] in ACTIVE for j in jobs),
        "filters": {"status": status or "", "env": env or "", "backend": backend or ""},
        "statuses": STATUSES,
        "environments": available_environments(),
        "proposers": PROPOSERS,
        "problems": problems,
        "defaults": {
            "max_iterations": settings.default_max_iterations,
            "max_steps": settings.default_max_steps,
            "planner_timeout_s": settings.default_planner_timeout_s,
            "max_wall_s": settings.default_max_wall_s,
        },
    }
    name = "_job_rows.html" if fragment else "jobs.html"
    return templates.TemplateResponse(request, name, context, status_code=422 if problems else 200)


def _job(
    request: Request,
    settings: SettingsDep,
    job_id: str,
    template: str,
    belief: int | None,
    old: int | None,
    new: int | None,
) -> HTMLResponse:
    page = load_job_page(settings.resolved_database_url, job_id, _base(request), belief, old, new)
    if page is None:
        return templates.TemplateResponse(
            request, "not_found.html", {"what": f"job {job_id}"}, status_code=404
        )
    return templates.TemplateResponse(request, template, {"page": page, "job": page.job})


@pages.get("/jobs/{job_id}", response_class=HTMLResponse)
def job_detail(
    request: Request,
    settings: SettingsDep,
    job_id: str,
    belief: Annotated[int | None, Query(ge=0)] = None,
    old: Annotated[int | None, Query(alias="from", ge=1)] = None,
    new: Annotated[int | None, Query(alias="to", ge=1)] = None,
) -> HTMLResponse:
    return _job(request, settings, job_id, "job.html", belief, old, new)


@pages.get("/jobs/{job_id}/body", response_class=HTMLResponse)
def job_body(
    request: Request,
    settings: SettingsDep,
    job_id: str,
    belief: Annotated[int | None, Query(ge=0)] = None,
    old: Annotated[int | None, Query(alias="from", ge=1)] = None,
    new: Annotated[int | None, Query(alias="to", ge=1)] = None,
) -> HTMLResponse:
    """The job page without its frame: what the script swaps in while the job runs."""
    return _job(request, settings, job_id, "_job_body.html", belief, old, new)
