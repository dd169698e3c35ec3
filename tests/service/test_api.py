"""The jobs API over HTTP (FastAPI's test client), on SQLite and Postgres: what a user
submits, what they read back, and the clear errors bad input gets."""

from __future__ import annotations

import json
from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from app.api.main import create_app
from app.pddl.parser import parse_domain, parse_problem
from app.settings import Settings
from tests.service.conftest import ListDispatcher, blocks_spec, drain


@pytest.fixture
def api(db_url: str, dispatcher: ListDispatcher) -> Iterator[TestClient]:
    settings = Settings(database_url=db_url, max_request_bytes=200_000, limit_max_steps=5000)
    with TestClient(create_app(settings, dispatcher)) as client:
        yield client


def job_body(**changes: object) -> dict[str, object]:
    spec = blocks_spec()
    body: dict[str, object] = {
        "env": {"name": "pddl", "options": dict(spec.env_options)},
        "proposer": "symbolic",
        "seed": 0,
        "budget": {"max_iterations": 100, "max_steps": 1000, "planner_timeout_s": 30},
        "ablations": {"prospection": True, "error_prediction": True, "problem_check": True},
    }
    body.update(changes)
    return body


def job_count(api: TestClient) -> int:
    return len(api.get("/api/v1/jobs", params={"limit": 200}).json()["items"])


def test_submit_run_and_read_back_everything(
    api: TestClient, db_url: str, dispatcher: ListDispatcher
) -> None:
    response = api.post("/api/v1/jobs", json=job_body())
    assert response.status_code == 201, response.text
    job = response.json()
    assert job["status"] == "queued" and job["celery_task_id"] == "local-1"
    assert job["links"]["self"].endswith(f"/api/v1/jobs/{job['id']}")
    drain(db_url, dispatcher)

    done = api.get(f"/api/v1/jobs/{job['id']}").json()
    assert done["status"] == "succeeded"
    assert set(done["metrics"]) == {"f1", "precision", "recall", "nr", "nes", "goal_reached"}
    assert done["metrics"]["f1"] == 1.0 and done["metrics"]["goal_reached"] is True
    assert done["error"] is None and done["result"]["plan"]

    iterations = api.get(f"/api/v1/jobs/{job['id']}/iterations").json()["items"]
    assert [it["number"] for it in iterations] == list(range(1, len(iterations) + 1))
    kinds_seen = set()
    for it in iterations:
        detail = api.get(f"/api/v1/jobs/{job['id']}/iterations/{it['number']}").json()
        assert detail["steps"], f"iteration {it['number']} has no step runs"
        kinds_seen |= {step["kind"] for step in detail["steps"]}
        for action in detail["actions"]:
            assert action["observation_id"] in {o["id"] for o in detail["observations"]}
    assert {"sample", "execute", "check", "predict", "update", "validate"} <= kinds_seen
    planned = [
        api.get(f"/api/v1/jobs/{job['id']}/iterations/{it['number']}").json()["planner_runs"]
        for it in iterations
    ]
    assert any(runs for runs in planned)

    domain = api.get(f"/api/v1/jobs/{job['id']}/domain")
    assert domain.headers["content-type"].startswith("text/plain")
    learned = parse_domain(domain.text)
    first = api.get(f"/api/v1/jobs/{job['id']}/domain", params={"version": 1})
    assert first.status_code == 200 and first.headers["x-version"] == "1"
    assert first.text != domain.text
    parse_problem(api.get(f"/api/v1/jobs/{job['id']}/problem").text, learned)
    versions = api.get(f"/api/v1/jobs/{job['id']}/versions").json()
    assert versions["domain"][-1]["version"] == int(domain.headers["x-version"])

    belief = api.get(f"/api/v1/jobs/{job['id']}/belief").json()
    assert belief["f1"] == 1.0 and belief["belief"]
    # The pddl environment renders no images: each observation says so.
    detail = api.get(f"/api/v1/jobs/{job['id']}/iterations/1").json()
    observation = detail["observations"][0]
    assert observation["image"] is None
    image = api.get(f"/api/v1/jobs/{job['id']}/observations/{observation['id']}/image")
    assert image.status_code == 404 and "image" in image.json()["detail"]

    assert api.post(f"/api/v1/jobs/{job['id']}/cancel").status_code == 409
    assert api.post(f"/api/v1/jobs/{job['id']}/resume").status_code == 409


def _error(response: object) -> dict[str, object]:
    assert response.status_code == 422, response.text  # type: ignore[attr-defined]
    (detail,) = response.json()["detail"]  # type: ignore[attr-defined]
    return detail


@pytest.mark.parametrize(
    ("change", "loc", "words"),
    [
        ({"env": {"name": "nowhere", "options": {}}}, ["body", "env"], "unknown environment"),
        ({"proposer": "oracle"}, ["body", "proposer"], "unknown proposer"),
        ({"budget": {"max_steps": 0}}, ["body", "budget", "max_steps"], "greater than"),
        ({"budget": {"max_steps": 10**6}}, ["body", "budget", "max_steps"], "at most 5000"),
        ({"seed": -1}, ["body", "seed"], "greater than"),
        (
            {"learning": {"explore_after_goal": "maybe"}},
            ["body", "learning", "explore_after_goal"],
            "valid boolean",
        ),
        ({"colour": "red"}, ["body", "colour"], "extra"),
        (
            {"env": {"name": "pddl", "options": {"domain_path": "/etc/passwd", "problem": "x"}}},
            ["body", "env", "options", "domain_path"],
            "file paths are not accepted",
        ),
    ],
)
def test_bad_input_is_a_422_naming_the_field(
    api: TestClient, change: dict[str, object], loc: list[str], words: str
) -> None:
    before = job_count(api)
    detail = _error(api.post("/api/v1/jobs", json=job_body(**change)))
    assert detail["loc"] == loc
    assert words in str(detail["msg"]).lower()
    assert job_count(api) == before  # nothing half-created


def test_pddl_that_does_not_parse_is_reported_with_line_and_column(api: TestClient) -> None:
    body = job_body()
    body["env"]["options"]["domain"] = "(define (domain d)\n  (:predicates (p ?x)\n  (:action"  # type: ignore[index]
    detail = _error(api.post("/api/v1/jobs", json=body))
    assert detail["loc"] == ["body", "env", "options", "domain"]
    assert detail["type"] == "pddl_syntax" and detail["line"] == 3
    assert str(detail["msg"]).startswith("line 3, column")


def test_a_problem_whose_objects_do_not_match_names_the_problem(api: TestClient) -> None:
    body = job_body()
    body["env"]["options"]["problem"] = (  # type: ignore[index]
        "(define (problem p) (:domain blocks) (:objects a) (:init (on a zz)) (:goal (on a a)))"
    )
    detail = _error(api.post("/api/v1/jobs", json=body))
    assert detail["loc"] == ["body", "env", "options", "problem"]
    assert "zz" in str(detail["msg"])


def test_bodies_over_the_limit_and_malformed_json_are_refused(api: TestClient) -> None:
    before = job_count(api)
    big = job_body()
    big["env"]["options"]["problem"] += " " * 300_000  # type: ignore[index]
    detail = _error(api.post("/api/v1/jobs", json=big))
    assert detail["type"] == "too_large" and "200000 bytes" in str(detail["msg"])
    broken = api.post(
        "/api/v1/jobs", content=b"{not json", headers={"content-type": "application/json"}
    )
    assert broken.status_code == 422 and broken.json()["detail"][0]["type"] == "json_invalid"
    assert job_count(api) == before


def test_learning_options_reach_the_loop_config() -> None:
    from app.api.routes import _spec
    from app.api.schemas import JobRequest

    body = JobRequest.model_validate(
        job_body(learning={"explore_after_goal": True, "stepwise_check": True})
    )
    config = _spec(body, Settings()).config
    assert config.explore_after_goal and config.stepwise_check
    default = _spec(JobRequest.model_validate(job_body()), Settings()).config
    assert not default.stepwise_check and default.guess_from_names
    no_guess = JobRequest.model_validate(job_body(learning={"guess_from_names": False}))
    assert not _spec(no_guess, Settings()).config.guess_from_names


def test_unknown_ids_are_404(api: TestClient) -> None:
    for path in ("", "/iterations", "/iterations/1", "/domain", "/belief", "/observations/1/image"):
        response = api.get(f"/api/v1/jobs/nope{path}")
        assert response.status_code == 404, path
        assert "not found" in response.json()["detail"]
    assert api.post("/api/v1/jobs/nope/cancel").status_code == 404
    assert api.post("/api/v1/jobs/nope/resume").status_code == 404


def test_listing_filters_by_status_and_pages_with_a_cursor(api: TestClient) -> None:
    ids = [api.post("/api/v1/jobs", json=job_body(seed=s)).json()["id"] for s in range(5)]
    api.post(f"/api/v1/jobs/{ids[0]}/cancel")
    seen, cursor = [], None
    while True:
        params = {"limit": 2, **({"cursor": cursor} if cursor else {})}
        page = api.get("/api/v1/jobs", params=params).json()
        seen += [item["id"] for item in page["items"]]
        cursor = page["next_cursor"]
        if cursor is None:
            break
    assert sorted(seen) == sorted(ids) and len(seen) == len(set(seen))
    cancelled = api.get("/api/v1/jobs", params={"status": "cancelled"}).json()["items"]
    assert [item["id"] for item in cancelled] == [ids[0]]
    assert api.get("/api/v1/jobs", params={"status": "sleeping"}).status_code == 422
    bad = api.get("/api/v1/jobs", params={"cursor": "garbage"})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["query", "cursor"]


def test_resume_continues_a_running_job_under_a_new_epoch(
    api: TestClient, db_url: str, dispatcher: ListDispatcher
) -> None:
    job = api.post("/api/v1/jobs", json=job_body()).json()
    drain(db_url, dispatcher, limit=4)
    resumed = api.post(f"/api/v1/jobs/{job['id']}/resume").json()
    assert resumed["status"] == "running"
    drain(db_url, dispatcher)  # the old epoch's message is dropped, the new one runs
    assert api.get(f"/api/v1/jobs/{job['id']}").json()["status"] == "succeeded"


def test_health_and_readiness(api: TestClient) -> None:
    assert api.get("/healthz").json() == {"status": "ok"}
    ready = api.get("/readyz")
    assert ready.status_code == 200 and ready.json()["checks"] == {"database": "ok", "broker": "ok"}


def test_readiness_reports_an_unreachable_broker(db_url: str) -> None:
    from workers.celery_app import CeleryDispatcher, create_celery

    settings = Settings(database_url=db_url, broker_url="redis://127.0.0.1:1/0")
    with TestClient(create_app(settings, CeleryDispatcher(create_celery(settings)))) as client:
        ready = client.get("/readyz")
    assert ready.status_code == 503
    assert ready.json()["checks"]["broker"].startswith("unreachable")


def test_openapi_documents_the_job_body(api: TestClient) -> None:
    spec = api.get("/openapi.json").json()
    body = spec["paths"]["/api/v1/jobs"]["post"]["requestBody"]
    assert "env" in json.dumps(body)
