"""What a planner call returns: a status, maybe a plan, and why.

Planner failures are values, not exceptions: every outcome of Fast Downward (a plan, a proof
of unsolvability, a time or memory limit, a rejected input, an unsupported feature, a crash)
is a :class:`PlannerResult`. The one exception is :class:`PlannerUnavailableError`, raised when
the planner itself is not installed, because no caller can recover from that by changing input.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from app.pddl.model import Plan


class PlannerStatus(StrEnum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"  # proven unsolvable, or an incomplete search gave up (see message)
    TIMEOUT = "timeout"
    BAD_INPUT = "bad_input"  # the translator or search rejected the PDDL or the search string
    UNSUPPORTED = "unsupported"  # e.g. astar(lmcut()) on conditional effects
    OUT_OF_MEMORY = "out_of_memory"
    ERROR = "error"  # a crash or an exit code we do not know


class PlannerUnavailableError(RuntimeError):
    """Fast Downward (the ``up-fast-downward`` wheel) is missing or cannot be started."""


@dataclass(frozen=True)
class PlannerResult:
    """One planner outcome.

    ``plan`` is set when ``status`` is solved, and for an unsolvable goal when a partial
    trajectory was found (``partial`` is then true and the plan reaches
    ``goal_atoms_reached`` of the ``goal_atoms_total`` top-level goal conjuncts, namely those
    listed in ``reached_goals`` by index). ``message`` is the planner's own explanation for
    bad input and unsupported features, a short explanation otherwise. ``exit_code`` is the
    driver's exit code, ``None`` when the process was killed by the wall-clock safety net or
    never started. ``cached``: the same input was answered before, and that answer is
    returned (``time_s`` is then 0).
    """

    status: PlannerStatus
    plan: Plan | None = None
    partial: bool = False
    time_s: float = 0.0
    message: str = ""
    exit_code: int | None = None
    goal_atoms_reached: int | None = None
    goal_atoms_total: int | None = None
    reached_goals: tuple[int, ...] = ()
    cached: bool = False  # answered from the planner cache (app.planner.cache), not re-run

    @property
    def solved(self) -> bool:
        return self.status is PlannerStatus.SOLVED
