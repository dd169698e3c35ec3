"""``psalmv run``: build the environment, run the induction, report and write results."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from app.envs import make_environment
from app.envs.base import Environment
from app.induction.backends import Examples, check_proposer
from app.induction.loop import Record, World, reported_domain
from app.induction.runner import InductionResult, evaluate, induce
from app.induction.state import LoopConfig, LoopState, Phase
from app.llm.client import LLMConfig
from app.llm.retrieval import GoalRetriever, load_examples
from app.pddl.model import Plan
from app.pddl.writer import write_domain, write_plan, write_problem


@dataclass(frozen=True)
class RunRequest:
    env: str
    options: dict[str, object] = field(default_factory=dict)
    proposer: str = "symbolic"
    config: LoopConfig = field(default_factory=LoopConfig)
    llm: LLMConfig | None = None
    goal_examples: Path | None = None  # (instruction, goal) pairs for retrieval


@dataclass(frozen=True)
class PreparedRun:
    """A request whose inputs were all checked: environment built, output folder usable."""

    env: Environment
    config: LoopConfig
    proposer: str
    out: Path | None
    llm: LLMConfig | None = None
    goal_examples: Examples | None = None


def prepare_run(request: RunRequest, out: Path | None = None) -> PreparedRun:
    """Everything that can be wrong with the input fails here, before any step is taken."""
    config = request.config.checked()
    check_proposer(request.proposer, request.llm)
    llm = request.llm.checked() if request.llm else None
    retriever = None
    if request.goal_examples is not None:
        if llm is None:
            raise ValueError("--goal-examples is for the llm and hybrid proposers")
        try:
            examples = load_examples(request.goal_examples)
        except OSError as exc:
            raise ValueError(f"--goal-examples {request.goal_examples}: {exc.strerror}") from None
        retriever = GoalRetriever(examples)
    env = make_environment(request.env, request.options)
    if out is not None:
        try:
            out.mkdir(parents=True, exist_ok=True)
            probe = out / ".psalmv-write-test"
            probe.write_text("")
            probe.unlink()
        except OSError as exc:
            raise ValueError(f"--out {out}: cannot write there ({exc.strerror})") from None
    return PreparedRun(env, config, request.proposer, out, llm, retriever)


def execute_run(
    prepared: PreparedRun, *, progress: Callable[[str], None] | None = None
) -> dict[str, Any]:
    env = prepared.env
    reporter = _Progress(env, progress) if progress else None
    result = induce(
        env,
        prepared.config,
        proposer=prepared.proposer,
        llm=prepared.llm,
        goal_examples=prepared.goal_examples,
        on_step=reporter,
    )
    summary = result.summary()
    if prepared.out is not None:
        write_outputs(prepared.out, result, summary)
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
        report = evaluate(self.env, reported_domain(state, world).domain)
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
    if summary["guessed"]:
        echo(
            "guessed from the names and the learned actions, never seen to work: "
            + ", ".join(summary["guessed"])
        )
    for name, literals in summary["dropped"].items():
        echo(
            f"dropped as coincidences (another action's capability) from {name}: "
            + ", ".join(literals)
        )
    if summary["guessed"] or summary["dropped"]:
        learned = summary["learned_f1"]
        if learned is not None:
            echo(f"F1 of the domain as learned, without reading names: {learned:.3f}")
    # What the data could not decide, so that a reader of the domain knows what to doubt.
    for name, literals in summary["never_seen_false"].items():
        echo(f"never seen false before {name}: {', '.join(literals)}")
    for name, pairs in summary["one_object_parameters"].items():
        same = ", ".join(" = ".join(pair) for pair in pairs)
        echo(f"one object in every success of {name}: {same}")
