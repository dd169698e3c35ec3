"""The protocol every environment speaks, and the errors of the environment layer.

An environment executes ground actions and reports what can be seen. It gives **no error
messages**: an action that fails (inapplicable, unknown, malformed) leaves the state unchanged
and the environment says nothing about it; the learner has to notice that nothing changed.

What the learner may use: :meth:`Environment.reset`, :meth:`Environment.step`,
:meth:`Environment.skeleton` (signatures without semantics), :attr:`Environment.task_text`,
:meth:`Environment.render` and, only where a run is explicitly labelled as using it,
:meth:`Environment.oracle_goal`. :meth:`Environment.ground_truth` is for evaluation only.

Errors::

    EnvSpecError (ValueError)      an environment that cannot be built from a name and options
    └── UnknownEnvironmentError    no environment is registered under that name
    EnvironmentUnavailableError    an environment that stopped answering (remote)
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from enum import StrEnum

from app.pddl.model import Action, Atom, Domain, Formula, GroundAction, Problem, TypedName

__all__ = [
    "EnvSpecError",
    "Environment",
    "EnvironmentUnavailableError",
    "GroundTruth",
    "Observability",
    "Observation",
    "OracleGoal",
    "StepResult",
    "UnknownEnvironmentError",
]


class EnvSpecError(ValueError):
    """An environment specification (name or options) that cannot be built."""


class UnknownEnvironmentError(EnvSpecError):
    """No environment is registered under the requested name."""


class EnvironmentUnavailableError(RuntimeError):
    """An environment that stopped answering (a remote one that disconnected): the run
    ends as failed with this message; no recorded step is lost."""


class Observability(StrEnum):
    FULL = "full"
    MASKED = "masked"


@dataclass(frozen=True)
class Observation:
    """What the agent sees in one state.

    Every ground atom over ``objects`` is either seen true (in ``true_atoms``), unseen (in
    ``hidden``: its truth is unknown, not false) or seen false (everything else).
    """

    objects: tuple[TypedName, ...]
    true_atoms: frozenset[Atom]
    hidden: frozenset[Atom] = frozenset()
    image: bytes | None = None

    def __post_init__(self) -> None:
        if not self.hidden.isdisjoint(self.true_atoms):
            raise ValueError("an observation cannot both show and hide an atom")

    def is_known(self, atom: Atom) -> bool:
        """Whether the truth of ``atom`` was seen."""
        return atom not in self.hidden

    def value(self, atom: Atom) -> bool | None:
        """``True`` or ``False`` as seen, ``None`` when the atom was hidden."""
        if atom in self.hidden:
            return None
        return atom in self.true_atoms


@dataclass(frozen=True)
class StepResult:
    """The outcome of one action. There is deliberately no success flag and no error text."""

    observation: Observation
    done: bool  # the environment's own signal that the task's goal is reached
    reward: float | None = None


@dataclass(frozen=True)
class OracleGoal:
    """The environment's symbolic goal, for runs that are allowed (and labelled) to use it."""

    goal: Formula
    label: str = "oracle goal: the environment's symbolic goal, not inferred"


@dataclass(frozen=True)
class GroundTruth:
    """The hidden semantics of an environment: for evaluation only, never for the learner."""

    domain: Domain
    problem: Problem


class Environment(ABC):
    """An environment to act in. Subclasses implement :meth:`_reset` and :meth:`_step`;
    this class counts steps and resets and rejects what is not a ground action."""

    name: str
    observability: Observability
    # A reset-free environment (a real scene with nobody to restore it) is reset once, at
    # the start; the loop then never resets it and plans from what it sees now.
    reset_free: bool = False
    # Where the environment's success measure counts a goal only if reached within this many
    # steps of the last reset (Overcooked's Win), the loop plans from a reset rather than
    # serve the goal late.
    episode_horizon: int | None = None

    def __init__(self) -> None:
        self._steps_taken = 0
        self._resets = 0

    # -- acting

    def reset(self, seed: int | None = None) -> Observation:
        """Back to the initial state; ``seed`` reseeds the environment's randomness."""
        self._resets += 1
        return self._reset(seed)

    def step(self, action: GroundAction) -> StepResult:
        """Execute ``action``. An action that fails or is not one of the task's (unknown name,
        wrong arity, unknown object) is a silent no-op: same state, no error, no flag."""
        if not isinstance(action, GroundAction):
            raise TypeError(f"step() takes a GroundAction, got {type(action).__name__}")
        self._steps_taken += 1
        return self._step(action)

    @property
    def steps_taken(self) -> int:
        """Every call to :meth:`step`, failed actions included (the NES metric)."""
        return self._steps_taken

    @property
    def resets(self) -> int:
        """Every call to :meth:`reset`, the first one included."""
        return self._resets

    @abstractmethod
    def _reset(self, seed: int | None) -> Observation: ...

    @abstractmethod
    def _step(self, action: GroundAction) -> StepResult: ...

    # -- what the learner is given

    @abstractmethod
    def skeleton(self) -> Domain:
        """Types, constants, predicates and action signatures, with no precondition or effect."""

    def action_signatures(self) -> tuple[Action, ...]:
        """The actions of :meth:`skeleton`: names and typed parameters only."""
        return self.skeleton().actions

    @property
    @abstractmethod
    def task_text(self) -> str:
        """The task in natural language."""

    @abstractmethod
    def oracle_goal(self) -> OracleGoal:
        """The symbolic goal, flagged as the oracle's (not inferred from the task text)."""

    def survey(self) -> tuple[GroundAction, ...]:
        """Actions that look around without touching what the task is about, which an
        agent may run before problem init to build its map (the paper's ALFRED agent explores
        the home first). Most environments are seen at once and have none."""
        return ()

    def render(self) -> bytes | None:
        """A PNG image of the current state, or ``None`` where the environment has none."""
        return None

    def close(self) -> None:  # noqa: B027 (most environments hold nothing)
        """Release what the environment holds (connections, processes); it is not used
        again afterwards."""

    def measures(self) -> dict[str, float]:
        """The environment's own success measures of the current state (GC, Win, ...),
        reported with the results; evaluation only, like :meth:`ground_truth`."""
        return {}

    # -- evaluation only

    @abstractmethod
    def ground_truth(self) -> GroundTruth:
        """FOR EVALUATION ONLY. THE LEARNER MUST NEVER CALL THIS.

        The hidden domain (with its preconditions and effects) and problem, for metrics such
        as F1 against the induced domain. Any induction code that reads it is cheating.
        """
