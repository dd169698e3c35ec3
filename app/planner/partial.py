"""Partial trajectories: when the whole goal is unreachable, plan for as much of it as we can.

PSALM-V learns from what happens when a plan is executed, so a plan that reaches part of the
goal is worth more than none. The goal is split into its top-level conjuncts ``g_0 .. g_n-1``
(a conjunct may be an atom, a negation or a quantified formula; each counts as one "goal
atom"), and we look for a large subset ``S`` whose conjunction is solvable.

**Why greedy.** The largest solvable subset is a search over 2^n subsets, each test a planner
call (and deciding one subset is itself PSPACE-complete), so it is out of reach beyond a
handful of conjuncts. Greedy growth needs at most n calls: start from ``S = {}`` and, for
``i`` in goal order, keep ``i`` if ``S + {i}`` is solvable. Solvability is monotone under
removal (a plan for a set of conjuncts also achieves every subset of it), so a conjunct that
is unreachable on its own is rejected wherever it is tried; a pre-pass of single-conjunct
calls would therefore not change the result of a fixed-order greedy, only add n calls, and is
not done. Goal order is used because it is deterministic and usually the author's order of
subgoals.

**Limits.** The result is maximal (by monotonicity no rejected conjunct can be added to the
final subset), not maximum: an early conjunct that conflicts with several later ones is kept
at their expense, e.g. ``(holding a)`` before ``(handempty)`` and ``(on a b)`` keeps one
conjunct where two were possible. The count is the conjuncts the plan is *guaranteed* to
reach; it may reach others by accident (we do not simulate here). Proof of unsolvability
relies on the search being complete; an incomplete search (exit 12) counts as unsolvable.

**Budget.** One time budget covers every call; each call gets what is left. The search stops
when less than ``min_call_s`` remains, or at the first call that does not end in solved or
unsolvable (a timeout has spent the budget; bad input or an unsupported feature would recur
for every subset), and returns the best subset found so far.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from app.planner.result import PlannerResult, PlannerStatus

# plans the conjunction of the given goal conjuncts (indices, ascending) within the time limit
SubsetPlanner = Callable[[tuple[int, ...], float], PlannerResult]

MIN_CALL_S = 0.5


@dataclass(frozen=True)
class PartialOutcome:
    subset: tuple[int, ...]  # the conjuncts the plan reaches, ascending
    result: PlannerResult | None  # the solved result for ``subset``; None if nothing reached
    calls: int
    stopped: str  # "" when every conjunct was tried, otherwise why the search stopped


def greedy_partial(
    total: int,
    plan_subset: SubsetPlanner,
    budget_s: float,
    *,
    min_call_s: float = MIN_CALL_S,
) -> PartialOutcome:
    """Grow a solvable subset of ``total`` goal conjuncts in goal order (see the module doc)."""
    deadline = time.monotonic() + budget_s
    chosen: list[int] = []
    best: PlannerResult | None = None
    calls = 0
    stopped = ""
    for index in range(total):
        remaining = deadline - time.monotonic()
        if remaining < min_call_s:
            stopped = "time budget exhausted"
            break
        result = plan_subset((*chosen, index), remaining)
        calls += 1
        if result.status is PlannerStatus.SOLVED:
            chosen.append(index)
            best = result
        elif result.status is not PlannerStatus.UNSOLVABLE:
            stopped = f"stopped at a {result.status.value} result: {result.message}"
            break
    return PartialOutcome(tuple(chosen), best, calls, stopped)


def partial_result(
    full: PlannerResult, outcome: PartialOutcome, total: int, elapsed_s: float
) -> PlannerResult:
    """The unsolvable result for the whole goal, carrying the partial trajectory if any."""
    reached = len(outcome.subset)
    message = (
        f"{full.message}; partial plan reaches {reached} of {total} goal conjuncts "
        f"(greedy, {outcome.calls} extra planner calls)"
    )
    if outcome.stopped:
        message += f"; {outcome.stopped}"
    return PlannerResult(
        PlannerStatus.UNSOLVABLE,
        plan=outcome.result.plan if outcome.result else None,
        partial=outcome.result is not None,
        time_s=elapsed_s,
        message=message,
        exit_code=full.exit_code,
        goal_atoms_reached=reached,
        goal_atoms_total=total,
        reached_goals=outcome.subset,
    )
