"""Fixtures of the dashboard tests: a migrated database of each kind with finished jobs,
made once per module (running the loop is the slow part), and the API on it."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from dataclasses import dataclass

import pytest
from fastapi.testclient import TestClient

from app.api.main import create_app
from app.db.migrate import upgrade
from app.settings import Settings
from tests.servers import database
from tests.service.conftest import ListDispatcher, drain
from tests.service.test_api import job_body


@dataclass
class Finished:
    api: TestClient
    url: str
    dispatcher: ListDispatcher
    pddl: str  # a succeeded blocksworld job
    pictured: str  # the same task in the environment that renders images

    def run(self, **changes: object) -> str:
        response = self.api.post("/api/v1/jobs", json=job_body(**changes))
        assert response.status_code == 201, response.text
        drain(self.url, self.dispatcher)
        return str(response.json()["id"])


@pytest.fixture(scope="module", params=["sqlite", "postgres"])
def finished(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[Finished]:
    with database(request.param, tmp_path_factory.mktemp("db")) as url:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            upgrade(url)
        dispatcher = ListDispatcher()
        settings = Settings(database_url=url, plugins="tests.dashboard.image_env")
        with TestClient(create_app(settings, dispatcher)) as api:
            jobs = Finished(api, url, dispatcher, "", "")
            jobs.pddl = jobs.run()
            options = job_body()["env"]["options"]  # type: ignore[index]
            jobs.pictured = jobs.run(env={"name": "pictured-pddl", "options": options})
            yield jobs
