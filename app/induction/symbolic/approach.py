"""Goal-directed exploration: plan, with the actions already learned, a way to a state where
an action never seen to succeed may work, then try it there.

An untried action that keeps failing where the agent is (a driver cannot board a truck
standing elsewhere) is rarely unblocked by a random walk: the failures say which facts were
missing, and the learned actions can often make one of them true. The explorer picks the
grounding and the facts (:meth:`app.induction.symbolic.sampler._Schema.approach`); this
module says which facts the learned actions can reach at all and plans the way there with
Fast Downward.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import replace

from app.pddl.model import And, Atom, Domain, GroundAction, Problem
from app.pddl.simulator import Simulator
from app.planner import plan

RELAXED_LAYERS = 8  # how far (in relaxed steps) a fact may lie to count as reachable
APPROACH_TIMEOUT_S = 3.0  # planner time for one way there
APPROACH_MAX_STEPS = 16  # a longer way costs more than the untried action is worth


def reachable_atoms(
    simulator: Simulator, state: frozenset[Atom], known: Collection[str]
) -> frozenset[Atom]:
    """The atoms the learned actions can make true from ``state``, ignoring deletes (the
    delete relaxation: an over-estimate, which only costs a planner call that fails)."""
    reached = set(state)
    for _ in range(RELAXED_LAYERS):
        current = frozenset(reached)
        new: set[Atom] = set()
        for action in simulator.applicable(current):
            if action.name in known:
                new |= simulator.apply(current, action) - current
        if not new:
            break
        reached |= new
    return frozenset(reached)


def way_to(
    likely: Domain,
    problem: Problem,
    known: Collection[str],
    goal: frozenset[Atom],
    timeout_s: float = APPROACH_TIMEOUT_S,
) -> tuple[GroundAction, ...] | None:
    """A plan, by the learned actions as the believed domain has them, from the problem's
    init (the current state) to a state where every atom of ``goal`` holds; None when the
    planner finds none (or only a longer one than worth walking)."""
    domain = replace(likely, actions=tuple(a for a in likely.actions if a.name in known))
    task = replace(problem, goal=And(tuple(sorted(goal, key=str))))
    result = plan(domain, task, timeout_s=timeout_s, partial=False)
    if result.plan is None or not result.plan.steps:
        return None
    steps = tuple(result.plan.steps)
    return steps if len(steps) <= APPROACH_MAX_STEPS else None
