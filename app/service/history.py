"""A job's history read back for people: metric series over iterations, the diff between
two domain versions, the plan. Shared by the JSON API and the dashboard."""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Any

from sqlalchemy.orm import Session

from app.db.models import DomainVersionRow, JobRow
from app.db.repositories import Versions, actions_per_iteration, belief_series, last_plan


@dataclass(frozen=True)
class SeriesPoint:
    iteration: int
    f1: float | None  # of the most likely domain after the iteration's last belief update
    uncertain_nodes: int
    nes: int  # actions executed up to the end of the iteration

    def to_json(self) -> dict[str, Any]:
        return {
            "iteration": self.iteration,
            "f1": self.f1,
            "uncertain_nodes": self.uncertain_nodes,
            "nes": self.nes,
        }


def metric_series(session: Session, job_id: str) -> list[SeriesPoint]:
    """One point per iteration that updated the belief (iteration 0: the empty belief)."""
    last: dict[int, tuple[int, float | None]] = {}
    for iteration, uncertain, f1 in belief_series(session, job_id):
        last[iteration] = (uncertain, f1)
    executed = actions_per_iteration(session, job_id)
    points, total = [], 0
    for iteration in sorted(set(last) | set(executed)):
        total += executed.get(iteration, 0)
        if iteration in last:
            uncertain, f1 = last[iteration]
            points.append(SeriesPoint(iteration, f1, uncertain, total))
    return points


class VersionMissingError(LookupError):
    pass


def domain_diff(session: Session, job_id: str, old: int, new: int) -> list[str]:
    """The unified diff from domain version ``old`` to ``new`` (an empty list: equal)."""
    versions = Versions(session)
    texts = []
    for number in (old, new):
        row = versions.get(DomainVersionRow, job_id, number)
        if row is None:
            raise VersionMissingError(f"version {number} of the domain of job {job_id}")
        texts.append(row.text)
    return list(
        difflib.unified_diff(
            texts[0].splitlines(),
            texts[1].splitlines(),
            f"domain v{old}",
            f"domain v{new}",
            lineterm="",
        )
    )


def plan_of(session: Session, job: JobRow) -> list[str] | None:
    """The job's final plan, or else the last plan the planner found."""
    if job.result and job.result.get("plan"):
        return [str(step) for step in job.result["plan"]]
    plan = last_plan(session, job.id)
    return [str(step) for step in plan] if plan else None
