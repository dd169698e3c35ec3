"""Run one step of a job: check the message, claim the step, run the loop's pure step
function, and commit its result with everything it produced, in one transaction.

Delivery is at least once (``acks_late``), so a step may arrive twice or after the job was
cancelled or resumed. The commit is conditional on the job still waiting for this step in
this epoch; whichever delivery commits first wins, the other's work is thrown away and
nothing is recorded twice.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

from sqlalchemy.orm import Session

from app.db.engine import reading, transaction
from app.db.models import (
    DomainVersionRow,
    JobRow,
    ProblemVersionRow,
    StepRunRow,
    as_utc,
    utcnow,
)
from app.db.repositories import (
    ACTIVE,
    Beliefs,
    Iterations,
    Jobs,
    LLMCalls,
    LoopStates,
    PlannerRuns,
    StepRuns,
    Trajectories,
    Versions,
)
from app.induction.evidence import Transition
from app.induction.loop import Record, Reported, advance, reported_domain, start
from app.induction.runner import evaluate, summarise
from app.induction.state import LoopConfig, LoopState, Phase, Status
from app.llm.client import LLMConfig
from app.metrics import F1Report
from app.pddl.writer import write_domain, write_problem
from app.service.dispatch import StepMessage
from app.service.llm_cache import StoredCallCache
from app.service.runs import (
    Run,
    RunCache,
    after_step,
    load_state,
    prepare_env,
    state_text,
    transition_count,
)
from app.settings import get_settings

RESEND_AFTER_S = 2.0
# A step whose worker died this many times in a row (a crash, or the hard time limit) is
# not tried again automatically: the job fails with a message and can be resumed by hand.
MAX_ATTEMPTS = 3


@dataclass(frozen=True)
class StepOutcome:
    next: StepMessage | None  # the step to enqueue now, if any
    note: str
    proposer: str = "symbolic"  # routes the next step's queue


log = logging.getLogger(__name__)


class _Superseded(Exception):
    """Another delivery committed this step first, or the job's epoch moved on."""


def run_step(
    url: str,
    message: StepMessage,
    cache: RunCache,
    worker: str,
    hard_limit_s: float | None = None,
) -> StepOutcome:
    """Run the step ``message`` names, if the job still waits for it; what to send next."""
    hard_limit_s = get_settings().task_time_limit_s if hard_limit_s is None else hard_limit_s
    with transaction(url) as session:
        verdict = _admit(session, message)
        if isinstance(verdict, StepOutcome):
            return verdict
        job = verdict
        proposer = job.proposer
        spec = (job.env_name, dict(job.env_options), job.proposer, job.config, job.llm)
        # A claim still "running" after the hard time limit was a worker that died (or was
        # killed by the limit); a younger one may be a live duplicate, which is not counted.
        died = StepRuns(session).get(job.id, message.seq)
        crashed_before = (
            died is not None
            and died.status == "running"
            and (utcnow() - as_utc(died.started_at)).total_seconds() >= hard_limit_s
        )
        # Deaths in a row: a failure recorded or a resume in between starts the count again.
        crashes = int(died.input.get("crashes", 0)) + 1 if died and crashed_before else 0
        step = StepRuns(session).claim(
            job.id,
            message.seq,
            job.iteration,
            str(message.phase),
            {
                "seq": message.seq,
                "epoch": message.epoch,
                "phase": str(message.phase),
                "crashes": crashes,
            },
            worker,
        )
        if job.status == "queued":
            job.status = "running"
        step_id = step.id

    if crashes >= MAX_ATTEMPTS:
        cache.drop(message.job_id)
        reason = RuntimeError(
            f"the worker running this step died {crashes} times in a row (a crash, or the "
            "hard time limit); resume the job to try again"
        )
        _record_failure(url, message, step_id, reason)
        return StepOutcome(None, f"failed: {reason}")

    try:  # the world is built outside any transaction: a remote environment may be slow
        run, state = _prepare(url, message.job_id, cache, *spec)
    except Exception as exc:  # an environment that cannot be built or reached
        cache.drop(message.job_id)
        _record_failure(url, message, step_id, exc)
        return StepOutcome(None, f"failed: {type(exc).__name__}: {exc}")

    run.env.captured.clear()
    try:
        prepare_env(run, state)
        if message.phase is Phase.DONE:
            new_state, record = state, _final_summary(state, run)
        else:
            new_state, record = advance(state, run.world)
    except Exception as exc:  # the step's own failure: recorded on the job, never raised
        cache.drop(message.job_id)  # (its LLM calls are lost with it; the cache is not)
        _record_failure(url, message, step_id, exc)
        return StepOutcome(None, f"failed: {type(exc).__name__}: {exc}")

    try:
        with transaction(url) as session:
            _commit(session, message, step_id, run, state, new_state, record)
    except _Superseded:
        cache.drop(message.job_id)
        return StepOutcome(None, "skipped: another delivery recorded this step first")
    after_step(run, state, new_state)
    if message.phase is Phase.DONE:
        return StepOutcome(None, f"finished: {new_state.status}")
    successor = StepMessage(message.job_id, message.seq + 1, message.epoch, new_state.phase)
    return StepOutcome(successor, "ran", proposer)


# --------------------------------------------------------------------------- admission


def _admit(session: Session, message: StepMessage) -> JobRow | StepOutcome:
    """The job, if this message is the step it waits for; else what to do instead."""
    job = Jobs(session).get(message.job_id)
    if job is None:
        return StepOutcome(None, "skipped: no such job")
    if job.epoch != message.epoch:
        return StepOutcome(None, "skipped: the job was cancelled or resumed since")
    if job.status not in ACTIVE:
        return StepOutcome(None, f"skipped: the job is {job.status}")
    if job.next_seq > message.seq:
        # Done already. A redelivery after a crash between commit and enqueue must enqueue
        # the successor; if anyone claimed that one already, it is on its way.
        successor_claimed = StepRuns(session).get(job.id, job.next_seq) is not None
        # The delivery that committed sent the successor at once; only a redelivery well
        # after that (a crash between commit and send) must send it again.
        quiet = (utcnow() - as_utc(job.updated_at)).total_seconds() > RESEND_AFTER_S
        if job.next_seq == message.seq + 1 and not successor_claimed and quiet:
            successor = StepMessage(job.id, job.next_seq, job.epoch, Phase(job.phase))
            note = "skipped: already recorded; successor re-sent"
            return StepOutcome(successor, note, job.proposer)
        return StepOutcome(None, "skipped: already recorded")
    if job.next_seq < message.seq or job.phase != message.phase:
        return StepOutcome(None, f"skipped: the job waits for step {job.next_seq} ({job.phase})")
    return job


def _prepare(
    url: str,
    job_id: str,
    cache: RunCache,
    env_name: str,
    env_options: dict[str, Any],
    proposer: str,
    config_json: dict[str, Any],
    llm_json: dict[str, Any] | None,
) -> tuple[Run, LoopState]:
    """This process's run of the job, and the state the step starts from."""
    config = LoopConfig.from_json(config_json)
    llm = LLMConfig.from_json(llm_json) if llm_json else None
    cached = StoredCallCache(url) if llm else None
    run = cache.get(job_id, env_name, env_options, proposer, config, llm, cached)
    with reading(url) as session:
        return run, _load(session, job_id, run, config)


def _load(session: Session, job_id: str, run: Run, config: LoopConfig) -> LoopState:
    row = LoopStates(session).get(job_id)
    if row is None:
        return start(config)
    count = transition_count(row.state)
    if len(run.transitions) > count:
        run.transitions = ()
    missing = Trajectories(session).transitions(job_id, len(run.transitions), count)
    run.transitions = (*run.transitions, *map(Transition.from_json, missing))
    return load_state(row.state, run.world.skeleton, run.transitions)


# --------------------------------------------------------------------------- commit


def _commit(
    session: Session,
    message: StepMessage,
    step_id: int,
    run: Run,
    before: LoopState,
    after: LoopState,
    record: Record,
) -> None:
    job_id, phase = message.job_id, message.phase
    # The reported domain, once: its F1 against the ground truth (evaluation only, never
    # the learner's) and its stored version.
    reported = reported_domain(after, run.world) if phase in (Phase.INIT, Phase.UPDATE) else None
    report = evaluate(run.env, reported.domain) if reported else None
    f1 = report.f1 if report else None
    values: dict[str, Any] = {
        "phase": str(after.phase),
        "iteration": after.iteration,
        "message": after.message,
        "metrics": _metrics(after, report, session, job_id),
    }
    if phase is Phase.DONE:
        llm_totals = LLMCalls(session).totals(job_id)  # every process's calls, not just ours
        record = {**record, **llm_totals}
        values.update(
            status=str(after.status),
            finished_at=utcnow(),
            metrics={**values["metrics"], **_summary_metrics(record), **llm_totals},
            result={k: v for k, v in record.items() if k not in ("domain_pddl", "problem_pddl")},
        )
    if not Jobs(session).advance(job_id, message.seq, message.epoch, **values):
        raise _Superseded
    LoopStates(session).put(job_id, message.seq + 1, state_text(after))
    step = session.get(StepRunRow, step_id)
    assert step is not None
    step.status, step.output, step.finished_at = "succeeded", record, utcnow()
    _store_trajectory(session, job_id, step_id, run, before, after)
    if run.world.caller is not None:
        for call in run.world.caller.drain():
            LLMCalls(session).add(job_id, step_id, call.to_json())
    _store_artifacts(session, job_id, step_id, phase, before, after, record, f1, reported)


def _store_trajectory(
    session: Session, job_id: str, step_id: int, run: Run, before: LoopState, after: LoopState
) -> None:
    """The observations the step made and the actions it executed, linked to each other."""
    trajectories = Trajectories(session)
    new = after.transitions[len(before.transitions) :]
    stepped = []
    for captured in run.env.captured:
        row = trajectories.add_observation(
            job_id,
            step_id,
            captured.kind,
            sorted(map(str, captured.observation.true_atoms)),
            sorted(map(str, captured.observation.hidden)),
            captured.image,
        )
        if captured.kind == "step":
            stepped.append(row.id)
    for offset, transition in enumerate(new):
        trajectories.add_action(
            job_id,
            step_id,
            after.iteration,
            len(before.transitions) + offset,
            transition.to_json(),
            transition.succeeded,
            stepped[offset] if offset < len(stepped) else None,
        )


def _store_artifacts(
    session: Session,
    job_id: str,
    step_id: int,
    phase: Phase,
    before: LoopState,
    after: LoopState,
    record: Record,
    f1: float | None,
    reported: Reported | None,
) -> None:
    versions = Versions(session)
    if phase is Phase.SAMPLE and after.iteration > before.iteration:
        Iterations(session).add(job_id, after.iteration, str(record.get("source", "")))
    if phase in (Phase.INIT, Phase.UPDATE) and after.belief is not None:
        Beliefs(session).add(
            job_id,
            step_id,
            after.iteration,
            after.belief.to_json(),
            len(after.belief.uncertain_nodes()),
            f1,
        )
        reason = (
            "the empty belief"
            if phase is Phase.INIT
            else f"belief update after {len(after.transitions)} executed actions"
        )
        assert reported is not None  # made for every INIT and UPDATE step
        if reported.guessed:
            reason += "; guessed, never seen to work: " + ", ".join(reported.guessed)
        if reported.dropped:
            reason += "; dropped as coincidences: " + ", ".join(
                f"{lit} of {name}" for name, lits in reported.dropped.items() for lit in lits
            )
        text = write_domain(reported.domain)
        versions.record(DomainVersionRow, job_id, text, reason, after.iteration, step_id)
    if after.problem is not None and after.problem != before.problem:
        reason = {
            Phase.INIT: "problem file from the first observation",
            Phase.CHECK: "problem check: " + "; ".join(record.get("differences", [])),
        }.get(phase, "initial state re-observed after a reset")
        text = write_problem(after.problem)
        versions.record(ProblemVersionRow, job_id, text, reason, after.iteration, step_id)
    planner = str(record.get("planner", ""))
    if phase is Phase.VALIDATE and planner and not planner.startswith("skipped"):
        PlannerRuns(session).add(
            job_id,
            step_id,
            after.iteration,
            planner,
            record.get("plan"),
            float(record.get("time_s", 0.0)),
            "answered from the planner cache" if record.get("cached") else "",
        )


def _metrics(
    state: LoopState, report: F1Report | None, session: Session, job_id: str
) -> dict[str, Any]:
    job = Jobs(session).get(job_id)
    previous = dict(job.metrics) if job else {}
    scores = (
        {"f1": report.f1, "precision": report.precision, "recall": report.recall} if report else {}
    )
    return {
        **previous,
        **scores,
        "nes": state.nes,
        "nr": state.nr,
        "goal_reached": state.status is Status.SUCCEEDED,
    }


def _final_summary(state: LoopState, run: Run) -> Record:
    return summarise(state, run.world, run.env).summary()


def _summary_metrics(summary: Record) -> dict[str, Any]:
    keys = (
        "f1",
        "precision",
        "recall",
        "learned_f1",
        "nr",
        "nes",
        "goal_reached",
        "iterations",
        "wall_s",
    )
    return {key: summary[key] for key in keys}


def _record_failure(url: str, message: StepMessage, step_id: int, exc: BaseException) -> None:
    # The traceback is for the log; users see the error's type and message.
    log.error("job %s step %d failed", message.job_id, message.seq, exc_info=exc)
    detail = f"{type(exc).__name__}: {exc}"
    with transaction(url) as session:
        step = session.get(StepRunRow, step_id)
        if step is not None and step.status == "running":  # not a sibling's success
            step.status, step.error, step.finished_at = "failed", detail, utcnow()
        job = Jobs(session).get(message.job_id)
        if job is not None and job.epoch == message.epoch and job.next_seq == message.seq:
            job.status = "failed"
            job.finished_at = utcnow()
            job.error = {
                "step": str(message.phase),
                "seq": message.seq,
                "type": type(exc).__name__,
                "message": str(exc) or type(exc).__name__,
            }
            job.message = f"step {message.seq} ({message.phase}) failed: {job.error['message']}"
