"""The audit trail of induction jobs, as SQLAlchemy 2 typed models (SQLite and Postgres).

A job is a sequence of step runs (one per loop step, numbered ``seq`` from 0); the step runs
of one iteration share its number. What a step produced is stored next to it: executed
actions and the observations around them, belief snapshots, planner runs, and new versions
of the domain and problem files. ``LoopStateRow`` holds the state to resume from, without
its transitions, which are the executed actions' rows.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any, ClassVar

from sqlalchemy import (
    JSON,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column


def utcnow() -> datetime:
    return datetime.now(UTC)


def as_utc(moment: datetime) -> datetime:
    """A stored time, timezone-aware: SQLite hands back naive ones, written in UTC."""
    return moment if moment.tzinfo else moment.replace(tzinfo=UTC)


class Base(DeclarativeBase):
    type_annotation_map: ClassVar[dict[Any, Any]] = {dict[str, Any]: JSON, list[Any]: JSON}


class JobRow(Base):
    __tablename__ = "jobs"

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    status: Mapped[str] = mapped_column(String(16), index=True)
    env_name: Mapped[str] = mapped_column(String(64))
    env_options: Mapped[dict[str, Any]]
    proposer: Mapped[str] = mapped_column(String(32))
    llm: Mapped[dict[str, Any] | None] = mapped_column(JSON)  # LLMConfig; never a key
    seed: Mapped[int] = mapped_column(Integer)
    config: Mapped[dict[str, Any]]  # LoopConfig.to_json()
    phase: Mapped[str] = mapped_column(String(16))
    iteration: Mapped[int] = mapped_column(Integer, default=0)
    next_seq: Mapped[int] = mapped_column(Integer, default=0)  # the step to run next
    # Bumped by cancel and resume: messages of an older epoch are dropped when they arrive.
    epoch: Mapped[int] = mapped_column(Integer, default=0)
    celery_task_id: Mapped[str | None] = mapped_column(String(64))
    metrics: Mapped[dict[str, Any]]
    result: Mapped[dict[str, Any] | None] = mapped_column(JSON)  # plan and notes, when done
    error: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    message: Mapped[str] = mapped_column(Text, default="")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(
        DateTime(timezone=True), default=utcnow, onupdate=utcnow
    )
    finished_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))

    __table_args__ = (Index("ix_jobs_created", "created_at", "id"),)


class LoopStateRow(Base):
    __tablename__ = "loop_states"

    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"), primary_key=True)
    seq: Mapped[int] = mapped_column(Integer)  # the number of steps this state follows
    state: Mapped[str] = mapped_column(Text)  # LoopState JSON without transitions and records


class IterationRow(Base):
    __tablename__ = "iterations"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"))
    number: Mapped[int] = mapped_column(Integer)
    source: Mapped[str] = mapped_column(String(32), default="")  # where its trajectory came from
    started_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)

    __table_args__ = (UniqueConstraint("job_id", "number", name="uq_iterations_job_number"),)


class StepRunRow(Base):
    """One step of the loop. ``seq`` is unique per job: a redelivered task finds its step
    here and does not run it again. (An iteration may run execute/check/predict/update twice,
    once for the sampled trajectory and once for the validated plan, so (iteration, kind) is
    indexed, not unique.)"""

    __tablename__ = "step_runs"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"))
    seq: Mapped[int] = mapped_column(Integer)
    iteration: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(16))
    status: Mapped[str] = mapped_column(String(16))  # running | succeeded | failed
    input: Mapped[dict[str, Any]]
    output: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    attempt: Mapped[int] = mapped_column(Integer, default=1)
    worker: Mapped[str] = mapped_column(String(128), default="")
    started_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    finished_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))
    error: Mapped[str | None] = mapped_column(Text)

    __table_args__ = (
        UniqueConstraint("job_id", "seq", name="uq_step_runs_job_seq"),
        Index("ix_step_runs_job_iteration_kind", "job_id", "iteration", "kind"),
    )


class ObservationRow(Base):
    __tablename__ = "observations"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"), index=True)
    step_run_id: Mapped[int] = mapped_column(ForeignKey("step_runs.id", ondelete="CASCADE"))
    kind: Mapped[str] = mapped_column(String(16))  # reset | step
    true_atoms: Mapped[list[Any]]
    hidden: Mapped[list[Any]]
    image: Mapped[bytes | None] = mapped_column(LargeBinary)


class ExecutedActionRow(Base):
    """One executed action: ``index`` is its position among all the job's transitions."""

    __tablename__ = "executed_actions"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"))
    step_run_id: Mapped[int] = mapped_column(ForeignKey("step_runs.id", ondelete="CASCADE"))
    iteration: Mapped[int] = mapped_column(Integer)
    index: Mapped[int] = mapped_column(Integer)
    action: Mapped[str] = mapped_column(Text)
    succeeded: Mapped[bool] = mapped_column(Boolean)
    transition: Mapped[dict[str, Any]]  # Transition.to_json(): the snapshots around it
    observation_id: Mapped[int | None] = mapped_column(
        ForeignKey("observations.id", ondelete="SET NULL")
    )

    __table_args__ = (UniqueConstraint("job_id", "index", name="uq_executed_actions_job_index"),)


class BeliefSnapshotRow(Base):
    __tablename__ = "belief_snapshots"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"), index=True)
    step_run_id: Mapped[int] = mapped_column(ForeignKey("step_runs.id", ondelete="CASCADE"))
    iteration: Mapped[int] = mapped_column(Integer)
    belief: Mapped[dict[str, Any]]
    uncertain_nodes: Mapped[int] = mapped_column(Integer)
    f1: Mapped[float | None] = mapped_column(Float)  # of the most likely domain, if evaluable


class _VersionColumns:
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"))
    version: Mapped[int] = mapped_column(Integer)
    text: Mapped[str] = mapped_column(Text)
    sha256: Mapped[str] = mapped_column(String(64))
    parent_id: Mapped[int | None] = mapped_column(Integer)
    reason: Mapped[str] = mapped_column(Text)
    iteration: Mapped[int] = mapped_column(Integer)
    step_run_id: Mapped[int | None] = mapped_column(ForeignKey("step_runs.id", ondelete="SET NULL"))
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class DomainVersionRow(_VersionColumns, Base):
    __tablename__ = "domain_versions"
    __table_args__ = (UniqueConstraint("job_id", "version", name="uq_domain_versions_job_version"),)


class ProblemVersionRow(_VersionColumns, Base):
    __tablename__ = "problem_versions"
    __table_args__ = (
        UniqueConstraint("job_id", "version", name="uq_problem_versions_job_version"),
    )


class PlannerRunRow(Base):
    __tablename__ = "planner_runs"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"), index=True)
    step_run_id: Mapped[int] = mapped_column(ForeignKey("step_runs.id", ondelete="CASCADE"))
    iteration: Mapped[int] = mapped_column(Integer)
    status: Mapped[str] = mapped_column(String(32))
    plan: Mapped[list[Any] | None] = mapped_column(JSON)
    time_s: Mapped[float] = mapped_column(Float)
    message: Mapped[str] = mapped_column(Text, default="")


class LLMCallRow(Base):
    __tablename__ = "llm_calls"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    job_id: Mapped[str | None] = mapped_column(
        ForeignKey("jobs.id", ondelete="CASCADE"), index=True
    )
    step_run_id: Mapped[int | None] = mapped_column(ForeignKey("step_runs.id", ondelete="SET NULL"))
    module: Mapped[str] = mapped_column(String(32))
    model: Mapped[str] = mapped_column(String(128))
    template_hash: Mapped[str] = mapped_column(String(64))
    cache_key: Mapped[str] = mapped_column(String(64), index=True)
    prompt: Mapped[list[Any]]  # the rendered chat messages
    response: Mapped[str] = mapped_column(Text)
    tokens_in: Mapped[int] = mapped_column(Integer, default=0)
    tokens_out: Mapped[int] = mapped_column(Integer, default=0)
    latency_s: Mapped[float] = mapped_column(Float, default=0.0)
    cache_hit: Mapped[bool] = mapped_column(Boolean, default=False)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
