"""The serialisable state of one induction run, between any two steps of the loop.

Everything the next step needs is here, so a run can be stored after every step and
resumed in another process (the environment is rebuilt by replaying ``since_reset``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

from app.belief import Belief
from app.induction.evidence import Snapshot, Transition, atom_from_text, ground_action
from app.induction.modules import Goal, PredictedError, Trajectory
from app.pddl.model import Atom, Domain, GroundAction, Problem
from app.pddl.parser import parse_formula, parse_problem
from app.pddl.writer import formula, write_problem

MIN_PLANNER_LIMIT_S = 2.0  # Fast Downward's own floor (its translator needs that much)


def luby(i: int) -> int:
    """The i-th term (from 1) of Luby, Sinclair and Zuckerman's restart sequence
    1, 1, 2, 1, 1, 2, 4, 1, 1, 2, 1, 1, 2, 4, 8, ...: the universal strategy for repeating
    a run of unknown length (1993)."""
    if i < 1:
        raise ValueError(f"Luby's sequence starts at 1, not {i}")
    k = i.bit_length()  # 2**(k-1) <= i < 2**k
    if i == (1 << k) - 1:
        return 1 << (k - 1)
    return luby(i - (1 << (k - 1)) + 1)


class Phase(StrEnum):
    INIT = "init"
    SAMPLE = "sample"
    EXECUTE = "execute"
    CHECK = "check"
    PREDICT = "predict"
    UPDATE = "update"
    VALIDATE = "validate"
    DONE = "done"


class Status(StrEnum):
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    EXHAUSTED = "exhausted"
    FAILED = "failed"


@dataclass(frozen=True)
class LoopConfig:
    seed: int = 0
    max_iterations: int = 100
    max_steps: int = 1000
    max_wall_s: float = 600.0
    planner_timeout_s: float = 30.0
    horizon: int = 5  # prospection's k
    prospection: bool = True
    error_prediction: bool = True
    problem_check: bool = True
    hard_evidence: bool = True
    # Keep exploring once the goal is reached, until nothing informative is left or a
    # budget ends it (the paper stops at the goal; a tiny goal leaves actions untried).
    explore_after_goal: bool = False
    # Stop a trajectory at the first action whose outcome differs from what the believed
    # domain predicts (always on in a reset-free environment, the paper's appendix A).
    stepwise_check: bool = False
    # Read an atom hidden in one view from the views around it, where no action between
    # names all its arguments (persistence.py); off for skeletons with quantified effects.
    persistence: bool = True
    # Read the reported domain with the skeleton's names where the data leaves a choice:
    # a guess for each action never seen to work, coincidental capabilities dropped
    # (guess.py); never planned with.
    guess_from_names: bool = True

    def checked(self) -> LoopConfig:
        """This config, if its budgets make sense; else a ValueError naming the option."""
        for name in ("max_iterations", "max_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name.replace('_', '-')} must be at least 1")
        for name in ("planner_timeout_s", "max_wall_s"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a positive number of seconds, got {value}")
        return self

    def to_json(self) -> dict[str, Any]:
        return dict(self.__dict__)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> LoopConfig:
        return cls(**data)  # fields added later take their defaults in older records


@dataclass(frozen=True)
class LoopState:
    config: LoopConfig
    phase: Phase = Phase.INIT
    status: Status = Status.RUNNING
    message: str = ""
    iteration: int = 0
    goal: Goal | None = None
    problem: Problem | None = None  # the problem file: objects, init at the last reset, goal
    initial: Snapshot | None = None  # the observation at the last reset
    current: Snapshot | None = None
    estimate: frozenset[Atom] = frozenset()  # the believed current state
    since_reset: tuple[GroundAction, ...] = ()
    transitions: tuple[Transition, ...] = ()
    belief: Belief | None = None
    trajectory: Trajectory | None = None
    validating: bool = False
    failed_model: str = ""  # the most likely domain the planner last failed with
    optimism_tried: str = ""  # the model optimistic planning was last tried on
    last_failure: Transition | None = None
    error: PredictedError | None = None
    nes: int = 0
    nr: int = 0
    stuck: int = 0  # consecutive samples that found nothing to do
    planner_timeouts: int = 0  # planner calls timed out since the last plan (see below)
    solution: tuple[GroundAction, ...] | None = None  # the actions that first reached the goal
    goal_nes: int | None = None  # NES when the goal was first reached
    wall_s: float = 0.0
    records: tuple[dict[str, Any], ...] = field(default_factory=tuple)

    def evolve(self, **changes: Any) -> LoopState:
        return replace(self, **changes)

    @property
    def finished(self) -> bool:
        return self.phase is Phase.DONE

    @property
    def planner_limit_s(self) -> float:
        """The planner's time limit now: W, halved after each planner call (validation's or
        the sampler's) that timed out since one last found a plan on the believed domain,
        down to MIN_PLANNER_LIMIT_S. While the model is still wrong, a sampled domain is
        often unsolvable without the planner being able to prove it (parking spent its
        whole wall budget in six 30 s calls); once such a plan is found the full W is given
        again.

        At the floor the limits follow Luby's sequence (1, 1, 2, 1, 1, 2, 4, ... times the
        floor, at most W): a right model whose plan takes a little longer than the floor
        is found within a small factor of the time the floor alone would spend on calls
        that could never succeed (parking's learned domain needs 2.7 s; at 2 s it ran to
        the wall)."""
        limit = self.config.planner_timeout_s
        halvings = 0
        while halvings < self.planner_timeouts and limit * 0.5 > MIN_PLANNER_LIMIT_S:
            limit *= 0.5
            halvings += 1
        if halvings == self.planner_timeouts:
            return limit
        at_floor = self.planner_timeouts - halvings  # 1 for the first call at the floor
        return min(self.config.planner_timeout_s, MIN_PLANNER_LIMIT_S * luby(at_floor))

    @property
    def transitions_since_reset(self) -> tuple[Transition, ...]:
        return self.transitions[len(self.transitions) - len(self.since_reset) :]

    # ------------------------------------------------------------------ JSON

    def to_json(self) -> dict[str, Any]:
        return {
            "config": self.config.to_json(),
            "phase": str(self.phase),
            "status": str(self.status),
            "message": self.message,
            "iteration": self.iteration,
            "goal": _goal_json(self.goal),
            "problem": write_problem(self.problem) if self.problem else None,
            "initial": self.initial.to_json() if self.initial else None,
            "current": self.current.to_json() if self.current else None,
            "estimate": sorted(map(str, self.estimate)),
            "since_reset": [str(a) for a in self.since_reset],
            "transitions": [t.to_json() for t in self.transitions],
            "belief": self.belief.to_json() if self.belief else None,
            "trajectory": _trajectory_json(self.trajectory),
            "validating": self.validating,
            "failed_model": self.failed_model,
            "optimism_tried": self.optimism_tried,
            "last_failure": self.last_failure.to_json() if self.last_failure else None,
            "error": dict(self.error.__dict__, action=_text(self.error.action))
            if self.error
            else None,
            "nes": self.nes,
            "nr": self.nr,
            "stuck": self.stuck,
            "planner_timeouts": self.planner_timeouts,
            "solution": [str(a) for a in self.solution] if self.solution is not None else None,
            "goal_nes": self.goal_nes,
            "wall_s": self.wall_s,
            "records": list(self.records),
        }

    @classmethod
    def from_json(cls, data: dict[str, Any], skeleton: Domain) -> LoopState:
        goal = data["goal"]
        error = data["error"]
        trajectory = data["trajectory"]
        return cls(
            config=LoopConfig.from_json(data["config"]),
            phase=Phase(data["phase"]),
            status=Status(data["status"]),
            message=data["message"],
            iteration=data["iteration"],
            goal=Goal(parse_formula(goal["formula"]), goal["source"]) if goal else None,
            problem=parse_problem(data["problem"], skeleton) if data["problem"] else None,
            initial=Snapshot.from_json(data["initial"]) if data["initial"] else None,
            current=Snapshot.from_json(data["current"]) if data["current"] else None,
            estimate=frozenset(map(atom_from_text, data["estimate"])),
            since_reset=tuple(map(ground_action, data["since_reset"])),
            transitions=tuple(Transition.from_json(t) for t in data["transitions"]),
            belief=Belief.from_json(data["belief"]) if data["belief"] else None,
            trajectory=Trajectory(
                tuple(map(ground_action, trajectory["actions"])),
                trajectory["source"],
                trajectory["note"],
            )
            if trajectory
            else None,
            validating=data["validating"],
            failed_model=data["failed_model"],
            optimism_tried=data.get("optimism_tried", ""),
            last_failure=Transition.from_json(data["last_failure"])
            if data["last_failure"]
            else None,
            error=PredictedError(
                error["kind"],
                ground_action(error["action"]) if error["action"] else None,
                tuple(error["unsatisfied"]),
                error["explanation"],
            )
            if error
            else None,
            nes=data["nes"],
            nr=data["nr"],
            stuck=data["stuck"],
            planner_timeouts=data.get("planner_timeouts", 0),
            solution=tuple(map(ground_action, data["solution"]))
            if data.get("solution") is not None
            else None,
            goal_nes=data.get("goal_nes"),
            wall_s=data["wall_s"],
            records=tuple(data["records"]),
        )


def _text(action: GroundAction | None) -> str | None:
    return str(action) if action else None


def _goal_json(goal: Goal | None) -> dict[str, str] | None:
    return {"formula": formula(goal.formula), "source": goal.source} if goal else None


def _trajectory_json(trajectory: Trajectory | None) -> dict[str, Any] | None:
    if trajectory is None:
        return None
    return {
        "actions": [str(a) for a in trajectory.actions],
        "source": trajectory.source,
        "note": trajectory.note,
    }
