"""A job's steps, run through the service layer on a real database (SQLite and Postgres):
the same result as the in-process loop, whatever order, duplication or interruption the
deliveries suffer, and an audit trail with one step run per step."""

from __future__ import annotations

import functools
import itertools

import pytest
from sqlalchemy import func, select

from app.db.engine import transaction
from app.db.models import (
    BeliefSnapshotRow,
    DomainVersionRow,
    ExecutedActionRow,
    IterationRow,
    JobRow,
    PlannerRunRow,
    ProblemVersionRow,
    StepRunRow,
)
from app.envs import make_environment
from app.induction.runner import induce
from app.pddl.parser import parse_domain
from app.service.jobs import (
    JobStateError,
    cancel_job,
    create_job,
    get_job,
    recover_if_stale,
    resume_job,
    schedule_recovery,
)
from app.service.runs import RunCache
from app.service.steps import MAX_ATTEMPTS, run_step
from tests.service.conftest import ListDispatcher, blocks_spec, drain


@functools.cache
def in_process(seed: int = 0) -> dict[str, object]:
    """What ``psalmv run`` reports for the same job (deterministic, so computed once)."""
    spec = blocks_spec(seed)
    env = make_environment(spec.env_name, spec.env_options)
    return induce(env, spec.config).summary()


def count(url: str, model: type, job_id: str) -> int:
    with transaction(url) as session:
        return session.scalar(select(func.count()).select_from(model).where(model.job_id == job_id))


def step_seqs(url: str, job_id: str) -> list[int]:
    with transaction(url) as session:
        return list(
            session.scalars(
                select(StepRunRow.seq).where(StepRunRow.job_id == job_id).order_by(StepRunRow.seq)
            )
        )


def assert_same_as_in_process(job: JobRow, expected: dict[str, object]) -> None:
    assert job.status == expected["status"]
    for key in ("f1", "precision", "recall", "nes", "nr", "iterations", "goal_reached"):
        assert job.metrics[key] == expected[key], key
    assert job.result is not None
    assert job.result["plan"] == expected["plan"]


def test_a_job_reaches_the_in_process_result_and_stores_its_trail(
    db_url: str, dispatcher: ListDispatcher
) -> None:
    job = create_job(db_url, blocks_spec(), dispatcher)
    assert job.status == "queued" and job.celery_task_id == "local-1"
    drain(db_url, dispatcher)
    job = get_job(db_url, job.id)
    expected = in_process()
    assert_same_as_in_process(job, expected)
    # One step run per step, numbered without gaps, all succeeded.
    assert step_seqs(db_url, job.id) == list(range(job.next_seq))
    with transaction(db_url) as session:
        statuses = set(
            session.scalars(select(StepRunRow.status).where(StepRunRow.job_id == job.id))
        )
        assert statuses == {"succeeded"}
        kinds = set(session.scalars(select(StepRunRow.kind).where(StepRunRow.job_id == job.id)))
        assert {
            "init",
            "sample",
            "execute",
            "check",
            "predict",
            "update",
            "validate",
            "done",
        } <= kinds
        domains = list(
            session.scalars(
                select(DomainVersionRow)
                .where(DomainVersionRow.job_id == job.id)
                .order_by(DomainVersionRow.version)
            )
        )
    assert count(db_url, ExecutedActionRow, job.id) == expected["nes"]
    assert count(db_url, IterationRow, job.id) == expected["iterations"]
    assert count(db_url, BeliefSnapshotRow, job.id) >= 1
    assert count(db_url, ProblemVersionRow, job.id) >= 1
    assert count(db_url, PlannerRunRow, job.id) >= 1
    # Versions chain to their parents, and the last is the learned domain.
    assert [d.version for d in domains] == list(range(1, len(domains) + 1))
    assert all(d.parent_id == p.id for p, d in itertools.pairwise(domains))
    assert domains[-1].text == expected["domain_pddl"]
    parse_domain(domains[-1].text)


def test_every_message_delivered_twice_changes_nothing(
    db_url: str, dispatcher: ListDispatcher
) -> None:
    job = create_job(db_url, blocks_spec(), dispatcher)
    cache = RunCache()
    notes = []
    while dispatcher.sent:
        message = dispatcher.sent.pop(0)
        first = run_step(db_url, message, cache, "a")
        second = run_step(db_url, message, RunCache(), "b")  # a redelivery, elsewhere
        notes.append(second.note)
        for outcome in (first, second):
            if outcome.next is not None and outcome.next not in dispatcher.sent:
                dispatcher.send(outcome.next, outcome.proposer)
    job = get_job(db_url, job.id)
    assert_same_as_in_process(job, in_process())
    assert step_seqs(db_url, job.id) == list(range(job.next_seq))
    assert all(note.startswith("skipped") for note in notes)


def test_a_fresh_process_for_every_step_gives_the_same_result(
    db_url: str, dispatcher: ListDispatcher
) -> None:
    """Every step on a new worker process: the environment is replayed from the stored
    actions each time, the transitions are read back from their rows."""
    job = create_job(db_url, blocks_spec(seed=3), dispatcher)
    drain(db_url, dispatcher, fresh_cache=True)
    assert_same_as_in_process(get_job(db_url, job.id), in_process(seed=3))


def test_a_cancelled_job_drops_its_messages_and_resumes_to_the_same_result(
    db_url: str, dispatcher: ListDispatcher
) -> None:
    job = create_job(db_url, blocks_spec(), dispatcher)
    drain(db_url, dispatcher, limit=9)
    pending = list(dispatcher.sent)
    assert pending, "the job should still be going"
    cancelled = cancel_job(db_url, job.id)
    assert cancelled.status == "cancelled"
    with pytest.raises(JobStateError):
        cancel_job(db_url, job.id)
    outcomes = drain(db_url, dispatcher)
    assert [o.note for o in outcomes] == ["skipped: the job was cancelled or resumed since"]
    steps_before = get_job(db_url, job.id).next_seq
    resumed = resume_job(db_url, job.id, dispatcher)
    assert resumed.status == "running" and resumed.next_seq == steps_before
    drain(db_url, dispatcher)
    job = get_job(db_url, job.id)
    assert_same_as_in_process(job, in_process())
    assert step_seqs(db_url, job.id) == list(range(job.next_seq))
    with pytest.raises(JobStateError, match="nothing to resume"):
        resume_job(db_url, job.id, dispatcher)


def test_a_failing_step_fails_the_job_with_its_reason_and_resume_retries_it(
    db_url: str, dispatcher: ListDispatcher, monkeypatch: pytest.MonkeyPatch
) -> None:
    import app.induction.loop as loop

    real_plan = loop.plan

    def broken_plan(*args: object, **kwargs: object) -> object:
        raise RuntimeError("planner exploded")

    monkeypatch.setattr(loop, "plan", broken_plan)
    job = create_job(db_url, blocks_spec(), dispatcher)
    drain(db_url, dispatcher)
    job = get_job(db_url, job.id)
    assert job.status == "failed"
    assert job.error == {
        "step": "validate",
        "seq": job.next_seq,
        "type": "RuntimeError",
        "message": "planner exploded",
    }
    assert "planner exploded" in job.message
    with transaction(db_url) as session:
        failed = session.scalars(
            select(StepRunRow).where(StepRunRow.job_id == job.id, StepRunRow.status == "failed")
        ).one()
        assert failed.seq == job.next_seq and "RuntimeError" in (failed.error or "")
    monkeypatch.setattr(loop, "plan", real_plan)
    resume_job(db_url, job.id, dispatcher)
    drain(db_url, dispatcher)
    job = get_job(db_url, job.id)
    assert_same_as_in_process(job, in_process())
    assert step_seqs(db_url, job.id) == list(range(job.next_seq))
    with transaction(db_url) as session:
        retried = session.scalars(
            select(StepRunRow).where(StepRunRow.job_id == job.id, StepRunRow.seq == failed.seq)
        ).one()
        assert retried.status == "succeeded" and retried.attempt == 2


def test_a_step_whose_worker_keeps_dying_fails_the_job_after_max_attempts(
    db_url: str, dispatcher: ListDispatcher
) -> None:
    from app.db.repositories import StepRuns

    job = create_job(db_url, blocks_spec(), dispatcher)
    message = dispatcher.sent.pop(0)
    # A claim left "running" by workers that died twice in a row already.
    with transaction(db_url) as session:
        StepRuns(session).claim(job.id, 0, 0, "init", {"crashes": MAX_ATTEMPTS - 1}, "dead")
    # Younger than the hard time limit, it may be a live duplicate: not counted, the step runs.
    assert run_step(db_url, message, RunCache(), "test", hard_limit_s=3600).note == "ran"
    job = create_job(db_url, blocks_spec(), dispatcher)
    message = dispatcher.sent.pop()
    with transaction(db_url) as session:
        StepRuns(session).claim(job.id, 0, 0, "init", {"crashes": MAX_ATTEMPTS - 1}, "dead")
    # Older than the limit: the third death in a row.
    outcome = run_step(db_url, message, RunCache(), "test", hard_limit_s=0)
    assert outcome.next is None and "died 3 times in a row" in outcome.note
    job = get_job(db_url, job.id)
    assert job.status == "failed" and "resume the job" in job.error["message"]
    # Resumed, the step gets a fresh count and runs.
    resume_job(db_url, job.id, dispatcher)
    assert run_step(db_url, dispatcher.sent.pop(), RunCache(), "test", hard_limit_s=0).note == "ran"


def test_recovery_resumes_only_jobs_that_made_no_progress(
    db_url: str, dispatcher: ListDispatcher
) -> None:
    job = create_job(db_url, blocks_spec(), dispatcher)
    drain(db_url, dispatcher, limit=5)
    lost = dispatcher.sent.pop(0)  # the message a killed worker took with it
    assert schedule_recovery(db_url, dispatcher, stale_after_s=60.0) == 1
    ((job_id, seen, countdown),) = dispatcher.recoveries
    assert job_id == job.id and seen == lost.seq and 0 < countdown <= 60
    # Not stale yet: the check is put off again, nothing is re-sent.
    assert not recover_if_stale(db_url, job.id, seen, 60.0, dispatcher)
    assert not dispatcher.sent and len(dispatcher.recoveries) == 2
    # Stale: resumed under a new epoch; the lost message would now be dropped.
    assert recover_if_stale(db_url, job.id, seen, 0.0, dispatcher)
    assert dispatcher.sent[0].seq == lost.seq and dispatcher.sent[0].epoch == lost.epoch + 1
    assert run_step(db_url, lost, RunCache(), "old").note.startswith("skipped")
    drain(db_url, dispatcher)
    assert_same_as_in_process(get_job(db_url, job.id), in_process())
    # A job that moved on is left alone.
    assert not recover_if_stale(db_url, job.id, seen, 0.0, dispatcher)


@pytest.mark.parametrize(
    ("env_name", "options", "config"),
    [
        # A survey at problem init: its actions are stored and replayed like any others.
        ("household", {"seed": 1}, {"max_steps": 60, "max_iterations": 20}),
        # Reset-free, with slips and the step-wise check.
        (
            "blocksworld",
            {"task": 1, "failure_rate": 0.2, "reset_free": True},
            {"hard_evidence": False},
        ),
    ],
)
def test_surveys_and_reset_free_runs_give_the_in_process_result_step_by_step(
    db_url: str, dispatcher: ListDispatcher, env_name: str, options: dict, config: dict
) -> None:
    from app.induction.state import LoopConfig
    from app.service.jobs import JobSpec

    spec = JobSpec(env_name, options, "symbolic", LoopConfig(seed=0, **config))
    expected = induce(make_environment(env_name, options), spec.config).summary()
    job = create_job(db_url, spec, dispatcher)
    drain(db_url, dispatcher, fresh_cache=True)
    assert_same_as_in_process(get_job(db_url, job.id), expected)
    assert count(db_url, ExecutedActionRow, job.id) == expected["nes"]
