"""docker-compose.yml cannot run here; this keeps it in step with what the tests run."""

from __future__ import annotations

from pathlib import Path

import yaml

from app.serve import WORKER_GROUPS
from app.service.dispatch import QUEUES
from app.settings import Settings

COMPOSE = Path(__file__).resolve().parents[2] / "docker-compose.yml"


def _option(command: list[str], name: str) -> str:
    return command[command.index(name) + 1]


def test_compose_runs_the_worker_groups_the_tests_run() -> None:
    services = yaml.safe_load(COMPOSE.read_text())["services"]
    workers = {
        _option(s["command"], "--name"): _option(s["command"], "--queues")
        for name, s in services.items()
        if name.startswith("worker-")
    }
    assert workers == dict(WORKER_GROUPS)
    served = {q for queues in workers.values() for q in queues.split(",")}
    assert served == set(QUEUES), "every queue needs a worker"
    assert {"postgres", "redis", "api"} <= set(services)


def test_compose_sets_only_settings_that_exist() -> None:
    services = yaml.safe_load(COMPOSE.read_text())["services"]
    fields = {f"PSALMV_{name.upper()}" for name in Settings.model_fields}
    for name, service in services.items():
        for key in service.get("environment", {}):
            if key.startswith("PSALMV_"):
                assert key in fields, f"{name}: {key} is not a setting"
    api = services["api"]
    assert api["environment"]["PSALMV_DATABASE_URL"].startswith("postgresql://")
    assert api["environment"]["PSALMV_BROKER_URL"].startswith("redis://")
