"""The jobs API under /api/v1. Handlers translate; app.service and the repositories work."""

from __future__ import annotations

import warnings
from typing import Annotated, Any

from fastapi import APIRouter, Depends, HTTPException, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from pydantic import ValidationError
from sqlalchemy import text

from app.api.errors import conflict, invalid, not_found, pddl_invalid
from app.api.schemas import JobRequest
from app.api.views import (
    action_view,
    iso,
    iteration_view,
    job_view,
    observation_view,
    planner_view,
    step_view,
)
from app.db.engine import reading
from app.db.models import DomainVersionRow, ProblemVersionRow
from app.db.repositories import (
    ACTIVE,
    TERMINAL,
    Beliefs,
    Iterations,
    Jobs,
    PlannerRuns,
    StepRuns,
    Trajectories,
    V,
    Versions,
    decode_cursor,
)
from app.envs.base import EnvSpecError
from app.induction.backends import UnknownProposerError
from app.induction.state import LoopConfig
from app.llm.client import LLMConfig, LLMConfigError
from app.pddl.errors import PDDLError
from app.service.dispatch import Dispatcher
from app.service.jobs import (
    BrokerUnavailableError,
    BudgetError,
    JobNotFoundError,
    JobSpec,
    JobStateError,
    cancel_job,
    create_job,
    get_job,
    resume_job,
)
from app.settings import Settings

router = APIRouter(prefix="/api/v1")
TASK_MARGIN_S = 30.0  # what a step needs besides the planner
STATUSES = (*ACTIVE, *TERMINAL)


def settings_of(request: Request) -> Settings:
    settings: Settings = request.app.state.settings
    return settings


def dispatcher_of(request: Request) -> Dispatcher:
    dispatcher: Dispatcher = request.app.state.dispatcher
    return dispatcher


SettingsDep = Annotated[Settings, Depends(settings_of)]
DispatcherDep = Annotated[Dispatcher, Depends(dispatcher_of)]


def _base(request: Request) -> str:
    return str(request.base_url).rstrip("/")


# --------------------------------------------------------------------------- jobs


@router.post(
    "/jobs",
    status_code=201,
    openapi_extra={
        "requestBody": {
            "required": True,
            "content": {"application/json": {"schema": JobRequest.model_json_schema()}},
        }
    },
)
async def submit_job(
    request: Request, settings: SettingsDep, dispatcher: DispatcherDep
) -> dict[str, Any]:
    body = await _bounded_body(request, settings.max_request_bytes)
    try:
        job_request = JobRequest.model_validate_json(body)
    except ValidationError as exc:
        raise _validation_error(exc) from None
    spec = _spec(job_request, settings)
    job = await run_in_threadpool(_create, settings, spec, dispatcher)
    return job_view(job, _base(request))


async def _bounded_body(request: Request, limit: int) -> bytes:
    declared = request.headers.get("content-length", "")
    too_big = invalid(
        ["body"],
        f"request body over the limit of {limit} bytes (PSALMV_MAX_REQUEST_BYTES)",
        "too_large",
    )
    if declared.isdigit() and int(declared) > limit:
        raise too_big
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit:
            raise too_big
        chunks.append(chunk)
    return b"".join(chunks)


def _validation_error(exc: ValidationError) -> Exception:
    detail = [
        {"loc": ["body", *e["loc"]], "msg": e["msg"], "type": e["type"]}
        for e in exc.errors(include_url=False, include_context=False, include_input=False)
    ]
    return HTTPException(status_code=422, detail=detail)


def _spec(body: JobRequest, settings: Settings) -> JobSpec:
    for key in body.env.options:
        if key.endswith("_path"):
            raise invalid(
                ["body", "env", "options", key],
                "file paths are not accepted over HTTP; send the file's text instead "
                f"(option {key.removesuffix('_path')!r})",
                "value_error",
            )
    budget = body.budget
    limits = {
        "max_iterations": (
            budget.max_iterations,
            settings.default_max_iterations,
            settings.limit_max_iterations,
        ),
        "max_steps": (budget.max_steps, settings.default_max_steps, settings.limit_max_steps),
        "planner_timeout_s": (
            budget.planner_timeout_s,
            settings.default_planner_timeout_s,
            settings.limit_planner_timeout_s,
        ),
        "max_wall_s": (budget.max_wall_s, settings.default_max_wall_s, None),
    }
    chosen: dict[str, Any] = {}
    for name, (asked, default, limit) in limits.items():
        value = default if asked is None else asked
        if limit is not None and value > limit:
            raise invalid(
                ["body", "budget", name],
                f"at most {limit} on this service, got {value}",
                "less_than_equal",
            )
        chosen[name] = value
    room = settings.task_soft_time_limit_s - TASK_MARGIN_S
    if chosen["planner_timeout_s"] > room:
        raise invalid(
            ["body", "budget", "planner_timeout_s"],
            f"at most {room:g} s here: a step must finish within the task's soft time limit "
            f"({settings.task_soft_time_limit_s:g} s, PSALMV_TASK_SOFT_TIME_LIMIT_S)",
            "less_than_equal",
        )
    config = LoopConfig(
        seed=body.seed, **chosen, **body.ablations.model_dump(), **body.learning.model_dump()
    )
    llm = LLMConfig(**body.llm.model_dump()) if body.llm else None
    if llm is not None:
        _check_llm_allowed(llm, settings)
    return JobSpec(body.env.name, body.env.options, body.proposer, config, llm)


def _check_llm_allowed(llm: LLMConfig, settings: Settings) -> None:
    """Workers send the key in ``api_key_env`` to ``base_url``: only variables and servers
    the operator allows, so a job cannot make a worker send a secret elsewhere."""
    if llm.api_key_env not in settings.llm_key_envs:
        allowed = ", ".join(settings.llm_key_envs)
        raise invalid(
            ["body", "llm", "api_key_env"],
            f"not a key variable this service allows ({allowed}; PSALMV_LLM_KEY_ENV_NAMES)",
            "value_error",
        )
    prefixes = settings.llm_base_urls
    if prefixes and not any(llm.base_url.startswith(p) for p in prefixes):
        raise invalid(
            ["body", "llm", "base_url"],
            f"not a server this service allows ({', '.join(prefixes)}; "
            "PSALMV_LLM_ALLOWED_BASE_URLS)",
            "value_error",
        )


def _create(settings: Settings, spec: JobSpec, dispatcher: Dispatcher) -> Any:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # parser repairs are accepted input
        try:
            return create_job(
                settings.resolved_database_url, spec, dispatcher, settings.stale_after_s
            )
        except PDDLError as exc:
            raise pddl_invalid(exc, ["env"]) from None
        except EnvSpecError as exc:
            raise invalid(["body", "env"], str(exc), "env_spec") from None
        except UnknownProposerError as exc:
            raise invalid(["body", "proposer"], str(exc), "value_error") from None
        except LLMConfigError as exc:
            raise invalid(["body", "llm"], str(exc), "value_error") from None
        except BudgetError as exc:
            raise invalid(["body", "budget"], str(exc), "value_error") from None
        except (ValueError, TypeError) as exc:  # an environment factory's own complaint
            raise invalid(["body", "env", "options"], str(exc), "value_error") from None
        except BrokerUnavailableError as exc:
            raise HTTPException(
                status_code=503, detail={"message": str(exc), "job_id": exc.job_id}
            ) from None


@router.get("/jobs")
def list_jobs(
    request: Request,
    settings: SettingsDep,
    status: Annotated[str | None, Query()] = None,
    cursor: Annotated[str | None, Query()] = None,
    limit: Annotated[int, Query(ge=1, le=200)] = 50,
) -> dict[str, Any]:
    if status is not None and status not in STATUSES:
        raise invalid(["query", "status"], f"one of {', '.join(STATUSES)}", "enum")
    with reading(settings.resolved_database_url) as session:
        try:
            if cursor:
                decode_cursor(cursor)
            rows, next_cursor = Jobs(session).page(status, cursor, limit)
        except ValueError as exc:
            raise invalid(["query", "cursor"], str(exc), "value_error") from None
        base = _base(request)
        items = [job_view(row, base) for row in rows]
    query = f"&status={status}" if status else ""
    return {
        "items": items,
        "next_cursor": next_cursor,
        "links": {
            "next": f"{base}/api/v1/jobs?cursor={next_cursor}&limit={limit}{query}"
            if next_cursor
            else None
        },
    }


@router.get("/jobs/{job_id}")
def read_job(job_id: str, request: Request, settings: SettingsDep) -> dict[str, Any]:
    try:
        return job_view(get_job(settings.resolved_database_url, job_id), _base(request))
    except JobNotFoundError:
        raise not_found(f"job {job_id}") from None


@router.post("/jobs/{job_id}/cancel")
def cancel(job_id: str, request: Request, settings: SettingsDep) -> dict[str, Any]:
    try:
        return job_view(cancel_job(settings.resolved_database_url, job_id), _base(request))
    except JobNotFoundError:
        raise not_found(f"job {job_id}") from None
    except JobStateError as exc:
        raise conflict(str(exc)) from None


@router.post("/jobs/{job_id}/resume")
def resume(
    job_id: str, request: Request, settings: SettingsDep, dispatcher: DispatcherDep
) -> dict[str, Any]:
    try:
        job = resume_job(settings.resolved_database_url, job_id, dispatcher)
        return job_view(job, _base(request))
    except JobNotFoundError:
        raise not_found(f"job {job_id}") from None
    except JobStateError as exc:
        raise conflict(str(exc)) from None


# --------------------------------------------------------------------------- audit trail


def _require_job(session: Any, job_id: str) -> None:
    if Jobs(session).get(job_id) is None:
        raise not_found(f"job {job_id}")


@router.get("/jobs/{job_id}/iterations")
def list_iterations(job_id: str, settings: SettingsDep) -> dict[str, Any]:
    with reading(settings.resolved_database_url) as session:
        _require_job(session, job_id)
        return {"items": [iteration_view(row) for row in Iterations(session).for_job(job_id)]}


@router.get("/jobs/{job_id}/iterations/{number}")
def read_iteration(
    job_id: str, number: int, request: Request, settings: SettingsDep
) -> dict[str, Any]:
    link = f"{_base(request)}/api/v1/jobs/{job_id}"
    with reading(settings.resolved_database_url) as session:
        _require_job(session, job_id)
        steps = StepRuns(session).for_job(job_id, number)
        if not steps:
            raise not_found(f"iteration {number} of job {job_id}")
        iteration = Iterations(session).get(job_id, number)
        trajectories = Trajectories(session)
        belief = Beliefs(session).latest(job_id, number)
        return {
            "number": number,
            "source": iteration.source if iteration else None,
            "steps": [step_view(step) for step in steps],
            "actions": [action_view(row) for row in trajectories.actions(job_id, number)],
            "observations": [
                observation_view(row, link)
                for row in trajectories.observations([step.id for step in steps])
            ],
            "belief": belief.belief if belief else None,
            "uncertain_nodes": belief.uncertain_nodes if belief else None,
            "f1": belief.f1 if belief else None,
            "planner_runs": [
                planner_view(row) for row in PlannerRuns(session).for_iteration(job_id, number)
            ],
        }


def _version_text(
    settings: Settings,
    model: type[V],
    job_id: str,
    version: int | None,
    what: str,
) -> Response:
    with reading(settings.resolved_database_url) as session:
        _require_job(session, job_id)
        versions = Versions(session)
        row = (
            versions.latest(model, job_id)
            if version is None
            else versions.get(model, job_id, version)
        )
        if row is None:
            label = f"version {version} of the {what}" if version else f"a {what}"
            raise not_found(f"{label} of job {job_id}")
        return Response(
            row.text,
            media_type="text/plain; charset=utf-8",
            headers={"X-Version": str(row.version), "X-SHA256": row.sha256},
        )


@router.get("/jobs/{job_id}/domain", response_class=Response)
def read_domain(
    job_id: str, settings: SettingsDep, version: Annotated[int | None, Query(ge=1)] = None
) -> Response:
    """The most likely domain (its latest version), or any stored version."""
    return _version_text(settings, DomainVersionRow, job_id, version, "domain")


@router.get("/jobs/{job_id}/problem", response_class=Response)
def read_problem(
    job_id: str, settings: SettingsDep, version: Annotated[int | None, Query(ge=1)] = None
) -> Response:
    return _version_text(settings, ProblemVersionRow, job_id, version, "problem")


@router.get("/jobs/{job_id}/versions")
def list_versions(job_id: str, settings: SettingsDep) -> dict[str, Any]:
    """Every stored domain and problem version, without their text."""
    with reading(settings.resolved_database_url) as session:
        _require_job(session, job_id)
        versions = Versions(session)

        def rows(model: type[V]) -> list[Any]:
            return [
                {
                    "version": row.version,
                    "sha256": row.sha256,
                    "reason": row.reason,
                    "iteration": row.iteration,
                    "created_at": iso(row.created_at),
                }
                for row in versions.all(model, job_id)
            ]

        return {"domain": rows(DomainVersionRow), "problem": rows(ProblemVersionRow)}


@router.get("/jobs/{job_id}/belief")
def read_belief(job_id: str, settings: SettingsDep) -> dict[str, Any]:
    with reading(settings.resolved_database_url) as session:
        _require_job(session, job_id)
        row = Beliefs(session).latest(job_id)
        if row is None:
            raise not_found(f"a belief of job {job_id}")
        return {
            "iteration": row.iteration,
            "uncertain_nodes": row.uncertain_nodes,
            "f1": row.f1,
            "belief": row.belief,
        }


@router.get("/jobs/{job_id}/observations/{observation_id}/image", response_class=Response)
def read_image(job_id: str, observation_id: int, settings: SettingsDep) -> Response:
    with reading(settings.resolved_database_url) as session:
        _require_job(session, job_id)
        row = Trajectories(session).observation(job_id, observation_id)
        if row is None:
            raise not_found(f"observation {observation_id} of job {job_id}")
        if row.image is None:
            raise not_found(f"an image of observation {observation_id}")
        return Response(row.image, media_type="image/png")


# --------------------------------------------------------------------------- health

health = APIRouter()


@health.get("/healthz")
def healthz() -> dict[str, str]:
    return {"status": "ok"}


@health.get("/readyz")
def readyz(settings: SettingsDep, dispatcher: DispatcherDep, response: Response) -> dict[str, Any]:
    checks: dict[str, str] = {}
    try:
        with reading(settings.resolved_database_url) as session:
            session.execute(text("SELECT 1"))
        checks["database"] = "ok"
    except Exception as exc:  # readiness reports, it does not raise
        checks["database"] = f"unreachable: {type(exc).__name__}: {exc}"
    problem = dispatcher.unreachable()
    checks["broker"] = problem or "ok"
    ready = all(value == "ok" for value in checks.values())
    response.status_code = 200 if ready else 503
    return {"status": "ready" if ready else "not ready", "checks": checks}
