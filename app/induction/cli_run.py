"""``psalmv run``: build the environment, run the induction, report and write results."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from app.envs import make_environment
from app.envs.base import Environment
from app.induction.loop import Record, World, believed_domain
from app.induction.runner import InductionResult, evaluate, induce
from app.induction.state import LoopConfig, LoopState, Phase
from app.pddl.model import Plan
from app.pddl.writer import write_domain, write_plan, write_problem


@dataclass(frozen=True)
class RunRequest:
    env: str
    options: dict[str, object] = field(default_factory=dict)
    proposer: str = "symbolic"
    seed: int = 0
    max_iterations: int = 100
    max_steps: int = 1000
    max_wall_s: float = 600.0
    planner_timeout_s: float = 30.0
    prospection: bool = True
    error_prediction: bool = True
    problem_check: bool = True
    hard_evidence: bool = True

    def config(self) -> LoopConfig:
        for name in ("max_iterations", "max_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name.replace('_', '-')} must be at least 1")
        if self.planner_timeout_s <= 0 or self.max_wall_s <= 0:
            raise ValueError("time limits must be positive")
        return LoopConfig(
            seed=self.seed,
            max_iterations=self.max_iterations,
            max_steps=self.max_steps,
            max_wall_s=self.max_wall_s,
            planner_timeout_s=self.planner_timeout_s,
            prospection=self.prospection,
            error_prediction=self.error_prediction,
            problem_check=self.problem_check,
            hard_evidence=self.hard_evidence,
        )


def execute_run(
    request: RunRequest,
    *,
    out: Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    config = request.config()
    env = make_environment(request.env, request.options)
    reporter = _Progress(env, progress) if progress else None
    result = induce(env, config, proposer=request.proposer, on_step=reporter)
    summary = result.summary()
    if out is not None:
        write_outputs(out, result, summary)
    if progress is not None:
        _final(progress, result, summary)
    return summary


def write_outputs(out: Path, result: InductionResult, summary: dict[str, Any]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "domain.pddl").write_text(write_domain(result.domain))
    (out / "problem.pddl").write_text(write_problem(result.problem))
    (out / "plan.txt").write_text(write_plan(Plan(result.plan)))
    trace = {"summary": summary, "state": result.state.to_json()}
    (out / "trace.json").write_text(json.dumps(trace, indent=1))


class _Progress:
    """One line per iteration: NES, NR and the F1 of the current belief (evaluation only)."""

    def __init__(self, env: Environment, echo: Callable[[str], None]) -> None:
        self.env, self.echo = env, echo

    def __call__(self, state: LoopState, record: Record, world: World) -> None:
        if record.get("phase") != str(Phase.UPDATE):
            return
        report = evaluate(self.env, believed_domain(state, world))
        f1 = f"  F1 {report.f1:.3f}" if report else ""
        self.echo(f"iteration {state.iteration:3d}  NES {state.nes:4d}  NR {state.nr:2d}{f1}")


def _final(echo: Callable[[str], None], result: InductionResult, summary: dict[str, Any]) -> None:
    echo("")
    echo(write_domain(result.domain))
    f1 = summary["f1"]
    echo(
        f"{summary['status']}: {summary['message']}; goal reached: {summary['goal_reached']}; "
        f"NES {summary['nes']}, NR {summary['nr']}, iterations {summary['iterations']}"
        + (
            f"; F1 {f1:.3f} (precision {summary['precision']:.3f}, recall {summary['recall']:.3f})"
            if f1 is not None
            else ""
        )
        + f"; {summary['wall_s']:.1f} s"
    )
    echo(f"goal: {summary['goal_source']}")
