"""Run a suite against the API: at most ``concurrency`` jobs in flight, polled until each
ends; the state file is written after every change, so a second start resumes."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from app.evaluation.client import TERMINAL, ApiClient, ApiError
from app.evaluation.progress import ProgressBar
from app.evaluation.report import write_reports
from app.evaluation.state import EvaluationState, RunState
from app.evaluation.suites import Run, Suite


@dataclass(frozen=True)
class EvalOptions:
    api: str
    out: Path
    repeat: int | None = None
    concurrency: int = 2
    poll_s: float = 1.0
    timeout_s: float | None = None  # per evaluation; None waits as long as the jobs take


def evaluate(
    suite: Suite,
    options: EvalOptions,
    stream: TextIO = sys.stderr,
    clock: Callable[[], float] = time.monotonic,
) -> EvaluationState:
    runs = suite.runs(options.repeat)
    state = EvaluationState.open(options.out, suite.name, suite.digest, options.api)
    for run in runs:
        state.runs.setdefault(run.key, RunState())
    client = ApiClient(options.api)
    try:
        client.check()
        _drive(client, runs, state, options, ProgressBar(len(runs), stream), clock)
    finally:
        client.close()
        state.save(options.out)
    write_reports(suite, runs, state, options.out)
    return state


def _drive(
    client: ApiClient,
    runs: list[Run],
    state: EvaluationState,
    options: EvalOptions,
    bar: ProgressBar,
    clock: Callable[[], float],
) -> None:
    started = clock()
    resumed = sum(1 for r in runs if _finished(state.runs[r.key]))
    if resumed:
        bar.note(f"resuming: {resumed} of {len(runs)} runs already finished")
    while True:
        active = [r for r in runs if state.runs[r.key].status in ("submitted", "queued", "running")]
        pending = [r for r in runs if state.runs[r.key].status == "pending"]
        for run in pending[: max(0, options.concurrency - len(active))]:
            _submit(client, run, state.runs[run.key], bar)
            state.save(options.out)
        for run in active:
            _poll(client, run, state.runs[run.key], bar)
        state.save(options.out)
        bar.show(_counts(state, runs), clock() - started)
        if all(_finished(state.runs[r.key]) for r in runs):
            bar.done()
            return
        if options.timeout_s is not None and clock() - started > options.timeout_s:
            bar.done()
            raise ApiError(
                f"evaluation timed out after {options.timeout_s:.0f} s; run it again to resume"
            )
        time.sleep(options.poll_s)


def _submit(client: ApiClient, run: Run, record: RunState, bar: ProgressBar) -> None:
    try:
        job = client.submit(run.request)
    except ApiError as exc:
        if exc.status == 422:  # the request itself is wrong: report it, do not retry
            record.status, record.error = "rejected", str(exc)
            bar.note(f"{run.key}: rejected: {exc}")
            return
        raise
    record.job_id, record.status, record.error = job["id"], "submitted", ""


def _poll(client: ApiClient, run: Run, record: RunState, bar: ProgressBar) -> None:
    assert record.job_id is not None
    job = client.job(record.job_id)
    if job is None:  # the service lost it (a new database): submit it again
        bar.note(f"{run.key}: job {record.job_id} unknown to the service; submitting again")
        record.job_id, record.status = None, "pending"
        return
    record.status = str(job["status"])
    if record.status in TERMINAL:
        record.job = job
        if job.get("error"):
            record.error = str(job["error"].get("message", job["error"]))


def _finished(record: RunState) -> bool:
    return record.status in TERMINAL or record.status == "rejected"


def _counts(state: EvaluationState, runs: list[Run]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for run in runs:
        status = state.runs[run.key].status
        counts[status] = counts.get(status, 0) + 1
    return counts
