"""A job's iterations as the job page shows them: each with its steps, the actions it
executed, where the first failure happened, its images, the predicted error and the
planner's outcome. Built from the stored step runs, actions and observations."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from app.db.models import ExecutedActionRow, IterationRow, StepRunRow


@dataclass(frozen=True)
class StepLine:
    seq: int
    kind: str
    status: str
    attempt: int
    worker: str
    seconds: float | None
    summary: str
    error: str  # the last line of a failed step's traceback


@dataclass(frozen=True)
class ActionLine:
    index: int
    action: str
    succeeded: bool
    image_url: str | None


@dataclass
class IterationView:
    number: int
    source: str = ""
    steps: list[StepLine] = field(default_factory=list)
    actions: list[ActionLine] = field(default_factory=list)
    images: list[str] = field(default_factory=list)  # every observation image, in order
    first_failure: ActionLine | None = None
    predicted_error: dict[str, Any] | None = None
    planner: list[dict[str, Any]] = field(default_factory=list)


def build_timeline(
    job_link: str,
    iterations: Sequence[IterationRow],
    steps: Sequence[StepRunRow],
    actions: Sequence[ExecutedActionRow],
    observations: Sequence[tuple[int, int, str, bool]],
) -> list[IterationView]:
    """Oldest first; ``observations`` as repositories.observation_index gives them."""
    views: dict[int, IterationView] = {}

    def view(number: int) -> IterationView:
        return views.setdefault(number, IterationView(number))

    for row in iterations:
        view(row.number).source = row.source
    image_of = {
        obs_id: f"{job_link}/observations/{obs_id}/image"
        for obs_id, _, _, has in observations
        if has
    }
    iteration_of_step = {step.id: step.iteration for step in steps}
    for obs_id, step_id, _kind, has_image in observations:
        if has_image and step_id in iteration_of_step:
            view(iteration_of_step[step_id]).images.append(image_of[obs_id])
    for step in steps:
        target = view(step.iteration)
        target.steps.append(_step_line(step))
        output = step.output or {}
        if step.kind == "predict" and "kind" in output:
            target.predicted_error = {
                "kind": output.get("kind"),
                "unsatisfied": list(output.get("unsatisfied", [])),
                "why": output.get("why", ""),
            }
        if step.kind == "validate" and output.get("planner"):
            target.planner.append(
                {
                    "outcome": output["planner"],
                    "time_s": output.get("time_s"),
                    "plan": list(output.get("plan", [])),
                }
            )
    for action in actions:
        target = view(action.iteration)
        line = ActionLine(
            action.index,
            action.action,
            action.succeeded,
            image_of.get(action.observation_id) if action.observation_id else None,
        )
        target.actions.append(line)
        if not action.succeeded and target.first_failure is None:
            target.first_failure = line
    return [views[n] for n in sorted(views)]


def _step_line(step: StepRunRow) -> StepLine:
    error = (step.error or "").strip().splitlines()
    return StepLine(
        step.seq,
        step.kind,
        step.status,
        step.attempt,
        step.worker,
        _seconds(step.started_at, step.finished_at),
        summarise(step.kind, step.output or {}),
        error[-1] if error else "",
    )


def _seconds(start: datetime | None, end: datetime | None) -> float | None:
    if start is None or end is None:
        return None
    return round((end - start).total_seconds(), 3)


def summarise(kind: str, output: dict[str, Any]) -> str:
    """One line saying what the step did, from its stored record."""
    if "skipped" in output:
        return f"skipped ({output['skipped']})"
    match kind:
        case "init":
            return (
                f"{output.get('objects', '?')} objects, {output.get('init_atoms', '?')} "
                f"initial atoms, goal from {output.get('goal_source', '?')}"
            )
        case "sample":
            planned = output.get("actions", [])
            reset = ", then reset" if output.get("reset") else ""
            return f"{output.get('source', '?')}: {len(planned)} actions{reset}"
        case "execute":
            failed = output.get("failed_at")
            where = "no failure" if failed is None else f"first failure at action {failed + 1}"
            return f"executed {output.get('executed', 0)}, {where}"
        case "check":
            if output.get("problem_ok"):
                return "problem file agrees with the observation"
            return "problem corrected: " + "; ".join(output.get("differences", []))
        case "predict":
            return f"{output.get('kind', '?')}: {output.get('why', '')}"
        case "update":
            learned = ", ".join(output.get("learned_actions", [])) or "none"
            return f"learned from: {learned}; {output.get('ruled_out', 0)} nodes ruled out"
        case "validate":
            plan = output.get("plan")
            found = f", plan of {len(plan)} actions" if plan else ""
            return f"planner: {output.get('planner', '?')}{found}"
        case "done":
            return str(output.get("status", "finished"))
    return ", ".join(f"{k}={v}" for k, v in output.items() if k not in ("phase", "iteration"))
