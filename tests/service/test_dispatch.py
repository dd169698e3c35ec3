"""Which queue each step goes to."""

from __future__ import annotations

import pytest

from app.induction.state import Phase
from app.service.dispatch import TASKS, queue_for


@pytest.mark.parametrize(
    ("phase", "symbolic", "llm"),
    [
        (Phase.INIT, "default", "llm"),
        (Phase.SAMPLE, "default", "llm"),
        (Phase.EXECUTE, "env", "env"),
        (Phase.CHECK, "default", "llm"),
        (Phase.PREDICT, "default", "llm"),
        (Phase.UPDATE, "default", "llm"),
        (Phase.VALIDATE, "planner", "planner"),
        (Phase.DONE, "default", "default"),
    ],
)
def test_queues(phase: Phase, symbolic: str, llm: str) -> None:
    assert queue_for(phase, "symbolic") == symbolic
    assert queue_for(phase, "llm") == llm == queue_for(phase, "hybrid")
    assert TASKS[phase].startswith("psalmv.")
