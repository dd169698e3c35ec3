"""Every query of the service. Each repository wraps a session; the caller owns the
transaction (``with transaction(url) as session``) and commits by leaving the block."""

from __future__ import annotations

import base64
import hashlib
from collections.abc import Sequence
from datetime import datetime
from typing import Any, TypeVar

from sqlalchemy import case, func, select, update
from sqlalchemy.orm import Session

from app.db.models import (
    BeliefSnapshotRow,
    DomainVersionRow,
    ExecutedActionRow,
    IterationRow,
    JobRow,
    LLMCallRow,
    LoopStateRow,
    ObservationRow,
    PlannerRunRow,
    ProblemVersionRow,
    StepRunRow,
    utcnow,
)

ACTIVE = ("queued", "running")
V = TypeVar("V", DomainVersionRow, ProblemVersionRow)
TERMINAL = ("succeeded", "exhausted", "failed", "cancelled")


class Repository:
    """Queries over one session; the caller owns the transaction."""

    def __init__(self, session: Session) -> None:
        self.session = session


class Jobs(Repository):
    def add(self, job: JobRow) -> JobRow:
        self.session.add(job)
        self.session.flush()
        return job

    def get(self, job_id: str) -> JobRow | None:
        return self.session.get(JobRow, job_id)

    def locked(self, job_id: str) -> JobRow | None:
        """The job, locked against concurrent writers until the transaction ends (Postgres;
        SQLite transactions here begin IMMEDIATE, which locks the whole file)."""
        return self.session.scalars(
            select(JobRow).where(JobRow.id == job_id).with_for_update()
        ).one_or_none()

    def page(
        self, status: str | None, cursor: str | None, limit: int
    ) -> tuple[list[JobRow], str | None]:
        """Newest first; ``cursor`` continues after the last job of the previous page."""
        query = select(JobRow).order_by(JobRow.created_at.desc(), JobRow.id.desc())
        if status:
            query = query.where(JobRow.status == status)
        if cursor:
            created, job_id = decode_cursor(cursor)
            query = query.where(
                (JobRow.created_at < created)
                | ((JobRow.created_at == created) & (JobRow.id < job_id))
            )
        rows = list(self.session.scalars(query.limit(limit + 1)))
        more = len(rows) > limit
        rows = rows[:limit]
        return rows, encode_cursor(rows[-1]) if more and rows else None

    def active(self) -> list[JobRow]:
        return list(self.session.scalars(select(JobRow).where(JobRow.status.in_(ACTIVE))))

    def advance(self, job_id: str, seq: int, epoch: int, **values: Any) -> bool:
        """Record that step ``seq`` is done, unless another delivery did it first or the job
        was cancelled or resumed meanwhile (its epoch changed). True when this one won."""
        result = self.session.execute(
            update(JobRow)
            .where(
                JobRow.id == job_id,
                JobRow.next_seq == seq,
                JobRow.epoch == epoch,
                JobRow.status.in_(ACTIVE),
            )
            .values(next_seq=seq + 1, updated_at=utcnow(), **values)
            .execution_options(synchronize_session=False)
        )
        return bool(getattr(result, "rowcount", 0))


def encode_cursor(job: JobRow) -> str:
    raw = f"{job.created_at.isoformat()}|{job.id}"
    return base64.urlsafe_b64encode(raw.encode()).decode()


def decode_cursor(cursor: str) -> tuple[datetime, str]:
    """Raises ValueError for a cursor this service did not make."""
    try:
        created, job_id = base64.urlsafe_b64decode(cursor.encode()).decode().split("|", 1)
        return datetime.fromisoformat(created), job_id
    except (ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"not a cursor of this service: {cursor!r}") from exc


class LoopStates(Repository):
    def get(self, job_id: str) -> LoopStateRow | None:
        return self.session.get(LoopStateRow, job_id)

    def put(self, job_id: str, seq: int, state: str) -> None:
        row = self.session.get(LoopStateRow, job_id)
        if row is None:
            self.session.add(LoopStateRow(job_id=job_id, seq=seq, state=state))
        else:
            row.seq, row.state = seq, state


class StepRuns(Repository):
    def get(self, job_id: str, seq: int) -> StepRunRow | None:
        return self.session.scalars(
            select(StepRunRow).where(StepRunRow.job_id == job_id, StepRunRow.seq == seq)
        ).one_or_none()

    def claim(
        self, job_id: str, seq: int, iteration: int, kind: str, input: dict[str, Any], worker: str
    ) -> StepRunRow:
        """The step run, marked running; a step tried before gets its attempt counted."""
        row = self.get(job_id, seq)
        if row is None:
            row = StepRunRow(
                job_id=job_id,
                seq=seq,
                iteration=iteration,
                kind=kind,
                status="running",
                input=input,
                attempt=1,
                worker=worker,
            )
            self.session.add(row)
        else:
            row.attempt += 1
            row.status, row.worker, row.error, row.input = "running", worker, None, input
            row.started_at, row.finished_at = utcnow(), None
        self.session.flush()
        return row

    def for_job(self, job_id: str, iteration: int | None = None) -> list[StepRunRow]:
        query = select(StepRunRow).where(StepRunRow.job_id == job_id)
        if iteration is not None:
            query = query.where(StepRunRow.iteration == iteration)
        return list(self.session.scalars(query.order_by(StepRunRow.seq)))

    def count(self, job_id: str) -> int:
        return (
            self.session.scalar(
                select(func.count()).select_from(StepRunRow).where(StepRunRow.job_id == job_id)
            )
            or 0
        )


class Iterations(Repository):
    def add(self, job_id: str, number: int, source: str) -> None:
        self.session.add(IterationRow(job_id=job_id, number=number, source=source))

    def for_job(self, job_id: str) -> list[IterationRow]:
        return list(
            self.session.scalars(
                select(IterationRow)
                .where(IterationRow.job_id == job_id)
                .order_by(IterationRow.number)
            )
        )

    def get(self, job_id: str, number: int) -> IterationRow | None:
        return self.session.scalars(
            select(IterationRow).where(IterationRow.job_id == job_id, IterationRow.number == number)
        ).one_or_none()


class Trajectories(Repository):
    """Executed actions and the observations around them."""

    def add_observation(
        self,
        job_id: str,
        step_run_id: int,
        kind: str,
        true_atoms: list[str],
        hidden: list[str],
        image: bytes | None,
    ) -> ObservationRow:
        row = ObservationRow(
            job_id=job_id,
            step_run_id=step_run_id,
            kind=kind,
            true_atoms=true_atoms,
            hidden=hidden,
            image=image,
        )
        self.session.add(row)
        self.session.flush()
        return row

    def add_action(
        self,
        job_id: str,
        step_run_id: int,
        iteration: int,
        index: int,
        transition: dict[str, Any],
        succeeded: bool,
        observation_id: int | None,
    ) -> None:
        self.session.add(
            ExecutedActionRow(
                job_id=job_id,
                step_run_id=step_run_id,
                iteration=iteration,
                index=index,
                action=transition["action"],
                succeeded=succeeded,
                transition=transition,
                observation_id=observation_id,
            )
        )

    def transitions(self, job_id: str, start: int, stop: int) -> list[dict[str, Any]]:
        """The stored transitions ``start <= index < stop``, in order."""
        return list(
            self.session.scalars(
                select(ExecutedActionRow.transition)
                .where(
                    ExecutedActionRow.job_id == job_id,
                    ExecutedActionRow.index >= start,
                    ExecutedActionRow.index < stop,
                )
                .order_by(ExecutedActionRow.index)
            )
        )

    def actions(self, job_id: str, iteration: int | None = None) -> list[ExecutedActionRow]:
        query = select(ExecutedActionRow).where(ExecutedActionRow.job_id == job_id)
        if iteration is not None:
            query = query.where(ExecutedActionRow.iteration == iteration)
        return list(self.session.scalars(query.order_by(ExecutedActionRow.index)))

    def observations(self, step_run_ids: Sequence[int]) -> list[ObservationRow]:
        if not step_run_ids:
            return []
        return list(
            self.session.scalars(
                select(ObservationRow)
                .where(ObservationRow.step_run_id.in_(step_run_ids))
                .order_by(ObservationRow.id)
            )
        )

    def observation(self, job_id: str, observation_id: int) -> ObservationRow | None:
        row = self.session.get(ObservationRow, observation_id)
        return row if row is not None and row.job_id == job_id else None


class Versions(Repository):
    """Domain and problem files, stored when their text changes."""

    def record(
        self,
        model: type[V],
        job_id: str,
        text: str,
        reason: str,
        iteration: int,
        step_run_id: int | None,
    ) -> V | None:
        """A new version if ``text`` differs from the latest one; else None."""
        digest = hashlib.sha256(text.encode()).hexdigest()
        latest = self.latest(model, job_id)
        if latest is not None and latest.sha256 == digest:
            return None
        row = model(
            job_id=job_id,
            version=(latest.version + 1) if latest else 1,
            text=text,
            sha256=digest,
            parent_id=latest.id if latest else None,
            reason=reason,
            iteration=iteration,
            step_run_id=step_run_id,
        )
        self.session.add(row)
        self.session.flush()
        return row

    def latest(self, model: type[V], job_id: str) -> V | None:
        return self.session.scalars(
            select(model).where(model.job_id == job_id).order_by(model.version.desc()).limit(1)
        ).one_or_none()

    def get(self, model: type[V], job_id: str, version: int) -> V | None:
        return self.session.scalars(
            select(model).where(model.job_id == job_id, model.version == version)
        ).one_or_none()

    def all(self, model: type[V], job_id: str) -> list[V]:
        return list(
            self.session.scalars(
                select(model).where(model.job_id == job_id).order_by(model.version)
            )
        )


class Beliefs(Repository):
    def add(
        self,
        job_id: str,
        step_run_id: int,
        iteration: int,
        belief: dict[str, Any],
        uncertain: int,
        f1: float | None,
    ) -> None:
        self.session.add(
            BeliefSnapshotRow(
                job_id=job_id,
                step_run_id=step_run_id,
                iteration=iteration,
                belief=belief,
                uncertain_nodes=uncertain,
                f1=f1,
            )
        )

    def latest(self, job_id: str, iteration: int | None = None) -> BeliefSnapshotRow | None:
        query = select(BeliefSnapshotRow).where(BeliefSnapshotRow.job_id == job_id)
        if iteration is not None:
            query = query.where(BeliefSnapshotRow.iteration == iteration)
        return self.session.scalars(
            query.order_by(BeliefSnapshotRow.id.desc()).limit(1)
        ).one_or_none()


class PlannerRuns(Repository):
    def add(
        self,
        job_id: str,
        step_run_id: int,
        iteration: int,
        status: str,
        plan: list[str] | None,
        time_s: float,
        message: str,
    ) -> None:
        self.session.add(
            PlannerRunRow(
                job_id=job_id,
                step_run_id=step_run_id,
                iteration=iteration,
                status=status,
                plan=plan,
                time_s=time_s,
                message=message,
            )
        )

    def for_iteration(self, job_id: str, iteration: int) -> list[PlannerRunRow]:
        return list(
            self.session.scalars(
                select(PlannerRunRow)
                .where(PlannerRunRow.job_id == job_id, PlannerRunRow.iteration == iteration)
                .order_by(PlannerRunRow.id)
            )
        )


class LLMCalls(Repository):
    def add(self, job_id: str, step_run_id: int | None, call: dict[str, Any]) -> None:
        self.session.add(
            LLMCallRow(
                job_id=job_id,
                step_run_id=step_run_id,
                module=call["module"],
                model=call["model"],
                template_hash=call["template_hash"],
                cache_key=call["cache_key"],
                prompt=call["messages"],
                response=call["response"],
                tokens_in=call["tokens_in"],
                tokens_out=call["tokens_out"],
                latency_s=call["latency_s"],
                cache_hit=call["cache_hit"],
            )
        )

    def response_for(self, cache_key: str) -> str | None:
        """A stored answer to exactly this call (any job's): a resumed or repeated job
        does not pay twice."""
        return self.session.scalars(
            select(LLMCallRow.response)
            .where(LLMCallRow.cache_key == cache_key, LLMCallRow.cache_hit.is_(False))
            .order_by(LLMCallRow.id)
            .limit(1)
        ).first()

    def totals(self, job_id: str) -> dict[str, Any]:
        row = self.session.execute(
            select(
                func.count(),
                func.coalesce(func.sum(LLMCallRow.tokens_in), 0),
                func.coalesce(func.sum(LLMCallRow.tokens_out), 0),
                func.coalesce(func.sum(LLMCallRow.latency_s), 0.0),
            ).where(LLMCallRow.job_id == job_id)
        ).one()
        hits = self.session.scalar(
            select(func.count()).where(LLMCallRow.job_id == job_id, LLMCallRow.cache_hit)
        )
        by_module: dict[str, dict[str, float]] = {}
        for module, calls, hit, t_in, t_out, latency in self.session.execute(
            select(
                LLMCallRow.module,
                func.count(),
                func.sum(case((LLMCallRow.cache_hit, 1), else_=0)),
                func.coalesce(func.sum(LLMCallRow.tokens_in), 0),
                func.coalesce(func.sum(LLMCallRow.tokens_out), 0),
                func.coalesce(func.sum(LLMCallRow.latency_s), 0.0),
            )
            .where(LLMCallRow.job_id == job_id)
            .group_by(LLMCallRow.module)
        ):
            by_module[module] = {
                "calls": int(calls),
                "cache_hits": int(hit or 0),
                "tokens_in": int(t_in),
                "tokens_out": int(t_out),
                "latency_s": round(float(latency), 3),
            }
        return {
            "llm_by_module": by_module,
            "llm_calls": int(row[0]),
            "llm_cache_hits": int(hits or 0),
            "tokens_in": int(row[1]),
            "tokens_out": int(row[2]),
            "llm_latency_s": round(float(row[3]), 3),
        }

    def count(self, job_id: str) -> int:
        return (
            self.session.scalar(
                select(func.count()).select_from(LLMCallRow).where(LLMCallRow.job_id == job_id)
            )
            or 0
        )


# --------------------------------------------------------------------------- dashboard reads


def filtered_jobs(
    session: Session,
    status: str | None = None,
    env_name: str | None = None,
    proposer: str | None = None,
    limit: int = 100,
) -> list[JobRow]:
    """Newest first, narrowed by any of status, environment and proposer."""
    query = select(JobRow).order_by(JobRow.created_at.desc(), JobRow.id.desc())
    if status:
        query = query.where(JobRow.status == status)
    if env_name:
        query = query.where(JobRow.env_name == env_name)
    if proposer:
        query = query.where(JobRow.proposer == proposer)
    return list(session.scalars(query.limit(limit)))


def belief_series(session: Session, job_id: str) -> list[tuple[int, int, float | None]]:
    """(iteration, uncertain nodes, F1) of every belief snapshot, oldest first."""
    rows = session.execute(
        select(BeliefSnapshotRow.iteration, BeliefSnapshotRow.uncertain_nodes, BeliefSnapshotRow.f1)
        .where(BeliefSnapshotRow.job_id == job_id)
        .order_by(BeliefSnapshotRow.id)
    )
    return [(int(i), int(u), None if f is None else float(f)) for i, u, f in rows]


def beliefs_by_iteration(session: Session, job_id: str) -> dict[int, dict[str, Any]]:
    """The last belief snapshot of each iteration."""
    rows = session.execute(
        select(BeliefSnapshotRow.iteration, BeliefSnapshotRow.belief)
        .where(BeliefSnapshotRow.job_id == job_id)
        .order_by(BeliefSnapshotRow.id)
    )
    return {int(iteration): dict(belief) for iteration, belief in rows}


def actions_per_iteration(session: Session, job_id: str) -> dict[int, int]:
    """How many actions were executed in each iteration."""
    rows = session.execute(
        select(ExecutedActionRow.iteration, func.count())
        .where(ExecutedActionRow.job_id == job_id)
        .group_by(ExecutedActionRow.iteration)
    )
    return {int(iteration): int(count) for iteration, count in rows}


def observation_index(session: Session, job_id: str) -> list[tuple[int, int, str, bool]]:
    """(id, step run id, kind, has an image) of the job's observations, without the images."""
    rows = session.execute(
        select(
            ObservationRow.id,
            ObservationRow.step_run_id,
            ObservationRow.kind,
            ObservationRow.image.is_not(None),
        )
        .where(ObservationRow.job_id == job_id)
        .order_by(ObservationRow.id)
    )
    return [(int(i), int(s), str(k), bool(has)) for i, s, k, has in rows]


def last_plan(session: Session, job_id: str) -> list[Any] | None:
    """The plan of the job's last planner run that found one."""
    plan: list[Any] | None = session.scalars(
        select(PlannerRunRow.plan)
        .where(PlannerRunRow.job_id == job_id, PlannerRunRow.plan.is_not(None))
        .order_by(PlannerRunRow.id.desc())
        .limit(1)
    ).one_or_none()
    return plan
