"""Which task runs which step of the loop, and on which queue.

One iteration is a chain of these tasks; each enqueues its successor once its own result is
committed. The successor depends on the state (a corrected problem file goes back to
sampling; a plan found by validation is executed), so the chain is built a link at a time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from app.induction.state import Phase

TASKS: dict[Phase, str] = {
    Phase.INIT: "psalmv.init",
    Phase.SAMPLE: "psalmv.sample",
    Phase.EXECUTE: "psalmv.execute",
    Phase.CHECK: "psalmv.check",
    Phase.PREDICT: "psalmv.predict_error",
    Phase.UPDATE: "psalmv.update_belief",
    Phase.VALIDATE: "psalmv.validate",
    Phase.DONE: "psalmv.finish",
}
RECOVER_TASK = "psalmv.recover"
QUEUES = ("default", "env", "planner", "llm")
# Steps that call the semantics, sampling, checking or error-prediction modules: an LLM
# backend makes them LLM calls.
_LLM_STEPS = frozenset({Phase.INIT, Phase.SAMPLE, Phase.CHECK, Phase.PREDICT, Phase.UPDATE})


def queue_for(phase: Phase, proposer: str) -> str:
    if phase is Phase.EXECUTE:
        return "env"
    if phase is Phase.VALIDATE:
        return "planner"
    if proposer != "symbolic" and phase in _LLM_STEPS:
        return "llm"
    return "default"


@dataclass(frozen=True)
class StepMessage:
    """What a step task is sent: ids only; everything else is loaded from the database."""

    job_id: str
    seq: int
    epoch: int
    phase: Phase

    @property
    def task(self) -> str:
        return TASKS[self.phase]


class Dispatcher(Protocol):
    def send(self, message: StepMessage, proposer: str) -> str:
        """Enqueue the step; returns the broker's task id."""

    def send_recover(self, job_id: str, seen_seq: int, countdown_s: float) -> None:
        """Enqueue a check, after ``countdown_s``, that the job moved past ``seen_seq``."""

    def unreachable(self) -> str | None:
        """Why the broker cannot be reached, or None when it can."""
