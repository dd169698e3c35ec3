"""The six PSALM-V modules as interfaces, and what they exchange.

Each has a symbolic backend (``app.induction.symbolic``) that needs no network; the LLM
backends implement the same protocols.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

from app.belief import Belief
from app.envs.base import Observation, OracleGoal
from app.induction.evidence import Snapshot, Transition
from app.induction.symbolic.semantics import SemanticsProposal
from app.pddl.model import Atom, Domain, Formula, GroundAction, Problem
from app.planner.result import PlannerResult, PlannerStatus


class ModuleError(Exception):
    """A module could not do its part (an LLM that cannot be reached or whose answers stay
    unusable): the loop ends the run as failed with this message instead of crashing."""


@dataclass(frozen=True)
class Goal:
    formula: Formula
    source: str  # e.g. "oracle goal: ..." — how the goal was obtained, shown in every result


@dataclass(frozen=True)
class Trajectory:
    actions: tuple[GroundAction, ...]
    source: str  # "planner", "partial-plan", "optimistic-plan", "explore", "validation"
    note: str = ""
    planner_timeouts: int = 0  # planner calls made for it that ran out of time (not stored)


# Sources whose plan the planner found on the believed domain: such a plan restores the
# planner's full limit (an optimistic plan, on a more general domain, says nothing of how
# hard the believed one is).
PLANNED = ("planner", "partial-plan")


@dataclass
class PlannerTally:
    """The planner calls a sampler made that timed out, for the loop's planner limit."""

    timeouts: int = 0

    def count(self, result: PlannerResult) -> PlannerResult:
        self.timeouts += result.status is PlannerStatus.TIMEOUT
        return result


@dataclass(frozen=True)
class ProblemCheck:
    corrected: Problem | None  # the corrected problem file, None when it was right
    differences: tuple[str, ...] = ()


@dataclass(frozen=True)
class PredictedError:
    kind: str  # "precondition", "unexplained", "goal", "none"
    action: GroundAction | None
    unsatisfied: tuple[str, ...] = ()  # literals (PDDL text) predicted false / goal atoms unmet
    explanation: str = ""


@dataclass(frozen=True)
class SamplingContext:
    """What the trajectory sampler may look at."""

    skeleton: Domain
    problem: Problem  # objects, the current estimated state as init, the goal
    belief: Belief
    transitions: Sequence[Transition]
    proposal: SemanticsProposal | None
    seed: int
    prospection: bool
    planner_timeout_s: float
    horizon: int = 5
    plan_first: bool = True  # False when the planner just failed on this belief and state
    # False once optimistic planning was tried on this belief and state (it may still be
    # worth trying when validation's planner just failed on the believed domain)
    optimistic: bool = True
    # The problem file's initial state, where a reset leads (None: the environment has no
    # resets): a walk may find more from there than from where the agent is.
    initial: frozenset[Atom] | None = None


class ProblemInitializer(Protocol):
    def initial_problem(
        self, skeleton: Domain, observation: Observation, goal: Goal
    ) -> Problem: ...


class GoalGenerator(Protocol):
    def generate(self, task_text: str, skeleton: Domain, oracle: OracleGoal | None) -> Goal: ...


class TrajectorySampler(Protocol):
    def sample(self, context: SamplingContext) -> Trajectory: ...


class ProblemChecker(Protocol):
    def check(
        self,
        problem: Problem,
        initial: Snapshot,
        since_reset: Sequence[Transition],
        observed: Snapshot,
    ) -> ProblemCheck: ...


class ErrorPredictor(Protocol):
    def predict(
        self,
        failure: Transition | None,
        problem: Problem,
        proposal: SemanticsProposal | None,
        state: frozenset[Atom],
    ) -> PredictedError: ...


class SemanticsGenerator(Protocol):
    def propose(
        self,
        skeleton: Domain,
        transitions: Sequence[Transition],
        objects: Mapping[str, tuple[str, ...]],
        error: PredictedError | None,
    ) -> SemanticsProposal: ...
