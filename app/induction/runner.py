"""Run an induction to its end and summarise it; evaluation stays outside the learner.

The learner sees only the environment's skeleton, task text, observations and (labelled)
oracle goal. ``evaluate`` reads the environment's ground truth afterwards, for the metrics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from app.envs.base import Environment
from app.induction.backends import Examples, build_world
from app.induction.loop import (
    Record,
    Reported,
    World,
    proposal_of,
    reported_domain,
    run,
    start,
)
from app.induction.state import LoopConfig, LoopState, Status
from app.induction.symbolic.semantics import never_seen_false, one_object_parameters
from app.llm.calls import totals
from app.llm.client import LLMConfig
from app.metrics import F1Report, f1_score
from app.pddl.model import TRUE, Domain, GroundAction, Problem
from app.pddl.writer import write_domain, write_problem


@dataclass(frozen=True)
class InductionResult:
    state: LoopState
    domain: Domain  # the most likely learned domain
    problem: Problem  # the inferred problem file
    plan: tuple[GroundAction, ...]  # the actions that took the initial state to the goal
    f1: F1Report | None  # against the ground truth, where the environment has one
    never_seen_false: dict[str, list[str]]  # preconditions no observation could rule out
    one_object: dict[str, list[list[str]]] = field(default_factory=dict)  # never told apart
    llm: dict[str, Any] = field(default_factory=lambda: totals(()))  # calls, tokens, latency
    measures: dict[str, float] = field(default_factory=dict)  # the environment's own (GC ...)
    guessed: tuple[str, ...] = ()  # actions never seen to work, reported as guessed (guess.py)
    dropped: dict[str, tuple[str, ...]] = field(default_factory=dict)  # literals read as needless
    learned_f1: F1Report | None = None  # the believed domain's, as learned (no name reading)

    @property
    def goal_reached(self) -> bool:
        return self.state.status is Status.SUCCEEDED

    def summary(self) -> dict[str, Any]:
        s = self.state
        return {
            "status": str(s.status),
            "goal_reached": self.goal_reached,
            "f1": self.f1.f1 if self.f1 else None,
            "learned_f1": self.learned_f1.f1 if self.learned_f1 else None,
            "guessed": list(self.guessed),
            "dropped": {name: list(literals) for name, literals in self.dropped.items()},
            "precision": self.f1.precision if self.f1 else None,
            "recall": self.f1.recall if self.f1 else None,
            "nr": s.nr,
            "nes": s.nes,
            "goal_nes": s.goal_nes,
            "iterations": s.iteration,
            "plan": [str(a) for a in self.plan],
            "domain_pddl": write_domain(self.domain),
            "problem_pddl": write_problem(self.problem),
            "wall_s": round(s.wall_s, 3),
            **{k: v for k, v in self.llm.items() if k != "by_module"},
            "llm_by_module": self.llm["by_module"],
            "message": s.message,
            "goal_source": s.goal.source if s.goal else None,
            "never_seen_false": self.never_seen_false,
            "one_object_parameters": self.one_object,
            "measures": self.measures,
        }


def induce(
    env: Environment,
    config: LoopConfig,
    *,
    proposer: str = "symbolic",
    llm: LLMConfig | None = None,
    goal_examples: Examples | None = None,
    on_step: Callable[[LoopState, Record, World], None] | None = None,
) -> InductionResult:
    world = build_world(env, config, proposer, llm, goal_examples=goal_examples)
    callback = (lambda state, record: on_step(state, record, world)) if on_step else None
    state = run(start(config), world, callback)
    return summarise(state, world, env)


def summarise(state: LoopState, world: World, env: Environment) -> InductionResult:
    started = state.belief is not None and state.problem is not None
    # A run that failed in its first step (say, no usable goal) has learned nothing.
    skeleton = world.skeleton
    reported = reported_domain(state, world) if started else Reported(skeleton, skeleton)
    domain = reported.domain
    problem = state.problem or Problem("inferred", world.skeleton.name, (), frozenset(), TRUE)
    f1 = evaluate(env, domain)
    return InductionResult(
        state=state,
        domain=domain,
        problem=problem,
        plan=successful_since_reset(state),
        f1=f1,
        guessed=reported.guessed,
        dropped=reported.dropped,
        learned_f1=evaluate(env, reported.learned) if reported.domain != reported.learned else f1,
        never_seen_false=never_seen_false(
            world.skeleton, proposal_of(state, world), state.transitions
        )
        if started
        else {},
        one_object=one_object_parameters(world.skeleton, state.transitions),
        llm=totals(world.caller.calls if world.caller else ()),
        measures=env.measures(),
    )


def successful_since_reset(state: LoopState) -> tuple[GroundAction, ...]:
    """The plan that reached the goal, or else the executed actions since the last reset
    that changed the state: a plan from the initial state (a failed action changed nothing,
    so leaving it out changes nothing)."""
    if state.solution is not None:
        return state.solution
    return tuple(t.action for t in state.transitions_since_reset if t.succeeded)


def evaluate(env: Environment, learned: Domain) -> F1Report | None:
    """F1 against the environment's ground truth: evaluation only, after the fact."""
    try:
        truth = env.ground_truth().domain
    except NotImplementedError:
        return None
    return f1_score(truth, replace(learned, name=truth.name))
