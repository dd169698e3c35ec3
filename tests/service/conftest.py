"""Fixtures of the service tests: a migrated database of each kind, a job spec, and a
dispatcher that keeps messages in a list so a test decides when and how they are delivered
(the Celery end-to-end tests use the real broker and workers)."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.db.migrate import upgrade
from app.induction.state import LoopConfig
from app.service.dispatch import StepMessage
from app.service.jobs import JobSpec
from app.service.runs import RunCache
from app.service.steps import StepOutcome, run_step
from tests.conftest import BENCHMARKS
from tests.servers import database


class ListDispatcher:
    """Holds sent messages instead of a broker (the end-to-end tests use a real one)."""

    def __init__(self) -> None:
        self.sent: list[StepMessage] = []
        self.recoveries: list[tuple[str, int, float]] = []

    def send(self, message: StepMessage, proposer: str) -> str:
        self.sent.append(message)
        return f"local-{len(self.sent)}"

    def send_recover(self, job_id: str, seen_seq: int, countdown_s: float) -> None:
        self.recoveries.append((job_id, seen_seq, countdown_s))

    def unreachable(self) -> str | None:
        return None


def drain(
    url: str,
    dispatcher: ListDispatcher,
    cache: RunCache | None = None,
    *,
    fresh_cache: bool = False,
    limit: int = 10_000,
) -> list[StepOutcome]:
    """Deliver every message, and those the steps send, until none is left."""
    cache = cache or RunCache()
    outcomes = []
    while dispatcher.sent and len(outcomes) < limit:
        message = dispatcher.sent.pop(0)
        outcome = run_step(url, message, RunCache() if fresh_cache else cache, "test")
        outcomes.append(outcome)
        if outcome.next is not None:
            dispatcher.send(outcome.next, outcome.proposer)
    return outcomes


def blocks_spec(seed: int = 0, **config: object) -> JobSpec:
    folder = BENCHMARKS / "blocksworld"
    options = {
        "domain": (folder / "domain.pddl").read_text(),
        "problem": (folder / "p01.pddl").read_text(),
    }
    return JobSpec("pddl", options, "symbolic", LoopConfig(seed=seed, **config))  # type: ignore[arg-type]


@pytest.fixture(params=["sqlite", "postgres"])
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    with database(request.param, tmp_path) as url:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            upgrade(url)
        yield url


@pytest.fixture
def dispatcher() -> ListDispatcher:
    return ListDispatcher()
