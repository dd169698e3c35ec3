"""Everything the job page shows, read in one read-only session through the repositories."""

from __future__ import annotations

import re
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from app.api.views import job_view
from app.dashboard.belief_tree import ActionTrees, action_trees
from app.dashboard.plots import Series, line_plot
from app.dashboard.timeline import IterationView, build_timeline
from app.db.engine import reading
from app.db.models import DomainVersionRow, JobRow, ProblemVersionRow, as_utc
from app.db.repositories import (
    ACTIVE,
    Iterations,
    Jobs,
    StepRuns,
    Trajectories,
    Versions,
    beliefs_by_iteration,
    observation_index,
)
from app.service.history import VersionMissingError, domain_diff, metric_series, plan_of


@dataclass(frozen=True)
class VersionLine:
    version: int
    iteration: int
    reason: str
    sha256: str


TASK_NAME = re.compile(r"\(\s*(?:domain|problem)\s+([^\s()]+)", re.IGNORECASE)
ABLATIONS = ("prospection", "error_prediction", "problem_check", "hard_evidence", "persistence")


def task_label(job: JobRow) -> str:
    """What the job works on: the PDDL domain and problem names where it has them."""
    names = []
    for option in ("domain", "problem"):
        text = job.env_options.get(option)
        found = TASK_NAME.search(text[:2000]) if isinstance(text, str) else None
        if found:
            names.append(found.group(1))
    return " / ".join(names)


def settings_line(job: JobRow) -> str:
    """The job's budget and the ablations switched off, from its stored loop config."""
    config = job.config
    budget = ", ".join(
        f"{key.replace('_', ' ')} {config[key]}"
        for key in ("max_iterations", "max_steps", "planner_timeout_s", "max_wall_s")
        if key in config
    )
    off = [name.replace("_", " ") for name in ABLATIONS if config.get(name) is False]
    return budget + (f"; without {', '.join(off)}" if off else "; no ablation")


@dataclass(frozen=True)
class JobPage:
    job: dict[str, Any]  # as the JSON API shows it
    task: str
    settings: str
    active: bool
    timeline: list[IterationView]
    plots: list[str]  # inline SVG
    belief_iterations: list[int]
    belief_iteration: int | None
    belief_previous: int | None
    trees: list[ActionTrees]
    domain_versions: list[VersionLine]
    problem_versions: list[VersionLine]
    diff_from: int | None
    diff_to: int | None
    diff: list[str]
    plan: list[str] | None


def load_job_page(
    url: str,
    job_id: str,
    base: str,
    belief_iteration: int | None = None,
    diff_from: int | None = None,
    diff_to: int | None = None,
) -> JobPage | None:
    with reading(url) as session:
        job = Jobs(session).get(job_id)
        if job is None:
            return None
        link = f"{base}/api/v1/jobs/{job_id}"
        timeline = build_timeline(
            link,
            Iterations(session).for_job(job_id),
            StepRuns(session).for_job(job_id),
            Trajectories(session).actions(job_id),
            observation_index(session, job_id),
        )
        series = metric_series(session, job_id)
        beliefs = beliefs_by_iteration(session, job_id)
        chosen, previous, trees = _choose_belief(beliefs, belief_iteration)
        versions = Versions(session)
        domains = [_line(row) for row in versions.all(DomainVersionRow, job_id)]
        problems = [_line(row) for row in versions.all(ProblemVersionRow, job_id)]
        diff_from, diff_to = _diff_pair(domains, diff_from, diff_to)
        diff: list[str] = []
        if diff_from is not None and diff_to is not None:
            try:
                diff = domain_diff(session, job_id, diff_from, diff_to)
            except VersionMissingError as exc:
                diff = [f"! {exc} not found"]
        return JobPage(
            job=job_view(job, base),
            task=task_label(job),
            settings=settings_line(job),
            active=job.status in ACTIVE,
            timeline=timeline,
            plots=_plots(series),
            belief_iterations=sorted(beliefs),
            belief_iteration=chosen,
            belief_previous=previous,
            trees=trees,
            domain_versions=domains,
            problem_versions=problems,
            diff_from=diff_from,
            diff_to=diff_to,
            diff=diff,
            plan=plan_of(session, job),
        )


def _choose_belief(
    beliefs: dict[int, dict[str, Any]], wanted: int | None
) -> tuple[int | None, int | None, list[ActionTrees]]:
    if not beliefs:
        return None, None, []
    numbers = sorted(beliefs)
    chosen = wanted if wanted in beliefs else numbers[-1]
    earlier = [n for n in numbers if n < chosen]
    previous = earlier[-1] if earlier else None
    trees = action_trees(beliefs[chosen], beliefs[previous] if previous is not None else None)
    return chosen, previous, trees


def _diff_pair(
    versions: list[VersionLine], old: int | None, new: int | None
) -> tuple[int | None, int | None]:
    """The asked pair, or by default the last two versions."""
    if old is not None and new is not None:
        return old, new
    if len(versions) < 2:
        return None, None
    return versions[-2].version, versions[-1].version


def _line(row: DomainVersionRow | ProblemVersionRow) -> VersionLine:
    return VersionLine(row.version, row.iteration, row.reason, row.sha256[:12])


def _plots(series: list[Any]) -> list[str]:
    f1 = [(p.iteration, p.f1) for p in series if p.f1 is not None]
    return [
        line_plot(Series("F1 of the most likely domain", f1, 1.0, "#3b7dd8", "plot-f1")),
        line_plot(
            Series(
                "NES (actions executed)",
                [(p.iteration, p.nes) for p in series],
                None,
                "#d8873b",
                "plot-nes",
            )
        ),
        line_plot(
            Series(
                "uncertain belief nodes",
                [(p.iteration, p.uncertain_nodes) for p in series],
                None,
                "#7a4fd8",
                "plot-uncertain",
            )
        ),
    ]


def age(job: JobRow | dict[str, Any], now: datetime | None = None) -> str:
    """'12 s', '5 min', '3 h', '2 d' since the job was created."""
    created = job["created_at"] if isinstance(job, dict) else job.created_at.isoformat()
    moment = as_utc(datetime.fromisoformat(str(created)))
    seconds = max(0, int(((now or datetime.now(UTC)) - moment).total_seconds()))
    for unit, size in (("d", 86400), ("h", 3600), ("min", 60)):
        if seconds >= size:
            return f"{seconds // size} {unit}"
    return f"{seconds} s"
