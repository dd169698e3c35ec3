"""LLM jobs through the service (steps run in-process on a real database, the model is the
chat-completions test double): every call stored with its step, tokens on the job, a
repeated job answered from the stored calls, and bad LLM settings refused at the door."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select

from app.api.main import create_app
from app.db.engine import reading
from app.db.models import LLMCallRow, StepRunRow
from app.llm.prompts import template_hash
from app.settings import Settings
from tests.llm.fake_llm import serve
from tests.llm.test_llm_loop import perfect
from tests.service.conftest import ListDispatcher, drain
from tests.service.test_api import job_body


@pytest.fixture
def api(db_url: str, dispatcher: ListDispatcher) -> Iterator[TestClient]:
    with TestClient(create_app(Settings(database_url=db_url), dispatcher)) as client:
        yield client


def test_llm_calls_are_stored_with_their_steps_and_reused(
    api: TestClient, db_url: str, dispatcher: ListDispatcher
) -> None:
    with serve(perfect()) as fake:
        body = job_body(proposer="llm", llm={"base_url": fake.url, "model": "double"})
        job = api.post("/api/v1/jobs", json=body).json()
        drain(db_url, dispatcher)
        done = api.get(f"/api/v1/jobs/{job['id']}").json()
        asked = len(fake.requests)
        assert done["status"] == "succeeded", done
        assert done["metrics"]["f1"] == 1.0

        with reading(db_url) as session:
            calls = list(session.scalars(select(LLMCallRow).where(LLMCallRow.job_id == job["id"])))
            steps = {s.id: s.kind for s in session.scalars(select(StepRunRow))}
        assert len([c for c in calls if not c.cache_hit]) == asked
        assert all(c.step_run_id in steps for c in calls)
        assert {steps[c.step_run_id] for c in calls if c.module == "goal_generation"} == {"init"}
        assert all(c.template_hash == template_hash(c.module) for c in calls)
        assert all(c.prompt and c.response for c in calls)
        assert sum(c.tokens_in for c in calls) == 100 * asked
        assert done["result"]["llm_calls"] == len(calls)

        # The same job again: every answer comes from the stored calls.
        again = api.post("/api/v1/jobs", json=body).json()
        drain(db_url, dispatcher)
        assert api.get(f"/api/v1/jobs/{again['id']}").json()["status"] == "succeeded"
        assert len(fake.requests) == asked
        with reading(db_url) as session:
            repeat = list(
                session.scalars(select(LLMCallRow).where(LLMCallRow.job_id == again["id"]))
            )
        assert repeat and all(c.cache_hit and c.tokens_in == 0 for c in repeat)


@pytest.mark.parametrize(
    ("change", "loc", "words"),
    [
        ({"proposer": "llm"}, ["body", "proposer"], "needs an llm"),
        (
            {"proposer": "llm", "llm": {"base_url": "ftp://example.org", "model": "m"}},
            ["body", "llm", "base_url"],
            "string should match",
        ),
        (
            {
                "proposer": "llm",
                "llm": {"base_url": "http://x", "model": "m", "api_key_env": "$(id)"},
            },
            ["body", "llm", "api_key_env"],
            "string should match",
        ),
        (
            {
                "proposer": "llm",
                "llm": {"base_url": "http://x", "model": "m", "models": {"plans": "x"}},
            },
            ["body", "llm"],
            "unknown modules",
        ),
    ],
)
def test_bad_llm_settings_are_422(
    api: TestClient, change: dict[str, object], loc: list[str], words: str
) -> None:
    response = api.post("/api/v1/jobs", json=job_body(**change))
    assert response.status_code == 422, response.text
    (detail,) = response.json()["detail"]
    assert detail["loc"] == loc and words in detail["msg"].lower()


def test_only_allowed_key_variables_and_servers(db_url: str, dispatcher: ListDispatcher) -> None:
    settings = Settings(
        database_url=db_url,
        llm_key_env_names="OPENAI_API_KEY,VLLM_KEY",
        llm_allowed_base_urls="http://127.0.0.1:",
    )
    with TestClient(create_app(settings, dispatcher)) as client:
        secret = {"base_url": "http://127.0.0.1:1/v1", "model": "m", "api_key_env": "PATH"}
        response = client.post("/api/v1/jobs", json=job_body(proposer="llm", llm=secret))
        assert response.status_code == 422
        assert response.json()["detail"][0]["loc"] == ["body", "llm", "api_key_env"]
        elsewhere = {"base_url": "http://attacker.example/v1", "model": "m"}
        response = client.post("/api/v1/jobs", json=job_body(proposer="llm", llm=elsewhere))
        assert response.status_code == 422
        assert response.json()["detail"][0]["loc"] == ["body", "llm", "base_url"]


def test_a_broker_that_is_down_is_a_503_and_the_job_stays_resumable(db_url: str) -> None:
    class DownBroker(ListDispatcher):
        def send(self, message: object, proposer: str) -> str:
            raise ConnectionError("broker unreachable")

    with TestClient(create_app(Settings(database_url=db_url), DownBroker())) as client:
        response = client.post("/api/v1/jobs", json=job_body())
        assert response.status_code == 503
        job_id = response.json()["detail"]["job_id"]
        job = client.get(f"/api/v1/jobs/{job_id}").json()
    assert job["status"] == "queued" and "not enqueued" in job["error"]["message"]
