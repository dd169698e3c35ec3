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

import functools
from collections.abc import Callable, Collection
from dataclasses import replace

from app.induction.lifting import Literal
from app.pddl.evaluation import conjuncts
from app.pddl.model import (
    Action,
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    Domain,
    Effect,
    ForallEffect,
    Formula,
    GroundAction,
    Predicate,
    Problem,
    When,
)
from app.planner import plan

APPROACH_TIMEOUT_S = 3.0  # planner time for one way there
APPROACH_MAX_STEPS = 16  # a longer way costs more than the untried action is worth


Key = tuple[str, tuple[str, ...]]  # an atom as (predicate, arguments)


def addable(
    likely: Domain, known: Collection[str], state: frozenset[Atom]
) -> Callable[[Key], bool]:
    """Whether some learned action could add an atom: one of its add effects has the atom's
    predicate, and each object meets the action's static one-place preconditions on that
    parameter (as ``(driver ?d)``: in an untyped skeleton, the types). A coarse
    over-estimate, computed in no time where a relaxed reachability analysis can ground
    millions of actions; the planner is the judge of the rest."""
    learned = learned_only(likely, known).actions
    changed = {
        atom.predicate for a in learned for atom in added_atoms(a.effect) + deleted_atoms(a.effect)
    }
    patterns: dict[str, list[tuple[tuple[str | None, frozenset[str]], ...]]] = {}
    for action in learned:
        params = {p.name for p in action.parameters}
        tests: dict[str, set[str]] = {p: set() for p in params}
        for part in conjuncts(action.precondition):
            if not isinstance(part, Atom) or part.predicate in changed:
                continue
            if len(part.args) == 1 and part.args[0] in params:
                tests[part.args[0]].add(part.predicate)
        for atom in added_atoms(action.effect):
            # An argument is a parameter (with its tests), a quantified variable, or a constant.
            patterns.setdefault(atom.predicate, []).append(
                tuple(
                    (None, frozenset(tests.get(a, ()))) if a.startswith("?") else (a, frozenset())
                    for a in atom.args
                )
            )
    true = {(a.predicate, a.args) for a in state}

    def can_add(key: Key) -> bool:
        predicate, args = key
        for pattern in patterns.get(predicate, ()):
            if len(pattern) == len(args) and all(
                obj == const if const is not None else all((t, (obj,)) in true for t in needs)
                for obj, (const, needs) in zip(args, pattern, strict=True)
            ):
                return True
        return False

    return can_add


def learned_only(domain: Domain, known: Collection[str]) -> Domain:
    """The domain with only the learned actions: an untried one has no precondition, so it
    is believed applicable everywhere (and grounding it everywhere is costly)."""
    return replace(domain, actions=tuple(a for a in domain.actions if a.name in known))


def precondition_parts(precondition: Formula) -> tuple[Formula, ...]:
    """A precondition's top-level conjuncts (one formula that is no ``and`` is its own)."""
    return precondition.parts if isinstance(precondition, And) else (precondition,)


def effect_leaves(effect: Effect, *, conditional: bool = True) -> list[Add | Delete]:
    """The adds and deletes of an effect, through ``and`` (and, if ``conditional``, through
    ``when`` and ``forall``)."""
    if isinstance(effect, Add | Delete):
        return [effect]
    if isinstance(effect, AndEffect):
        return [e for part in effect.parts for e in effect_leaves(part, conditional=conditional)]
    if conditional and isinstance(effect, When | ForallEffect):
        return effect_leaves(effect.effect)
    return []


def added_atoms(effect: Effect, *, conditional: bool = True) -> list[Atom]:
    return [e.atom for e in effect_leaves(effect, conditional=conditional) if isinstance(e, Add)]


def deleted_atoms(effect: Effect) -> list[Atom]:
    return [e.atom for e in effect_leaves(effect) if isinstance(e, Delete)]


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
    return _way_to(likely, problem, frozenset(known), goal, timeout_s)


@functools.lru_cache(maxsize=256)
def _way_to(
    likely: Domain, problem: Problem, known: frozenset[str], goal: frozenset[Atom], timeout_s: float
) -> tuple[GroundAction, ...] | None:
    # Cached: while the explorer stays blocked, it asks the same question again and again.
    domain = learned_only(likely, known)
    task = replace(problem, goal=And(tuple(sorted(goal, key=str))))
    result = plan(domain, task, timeout_s=timeout_s, partial=False)
    if result.plan is None or not result.plan.steps:
        return None
    steps = tuple(result.plan.steps)
    return steps if len(steps) <= APPROACH_MAX_STEPS else None


TEST_MARK = "--test"  # the compiled test action is named <action>--test
TESTED = "tested--"  # and makes this fresh nullary atom true


def way_to_test(
    likely: Domain,
    problem: Problem,
    known: Collection[str],
    action: str,
    confirmed: tuple[Literal, ...],
    tested: Literal,
    timeout_s: float = APPROACH_TIMEOUT_S,
) -> tuple[GroundAction, ...] | None:
    """A way, by the learned actions, to a state where ``action`` can be tried with its
    ``confirmed`` literals true and the unconfirmed ``tested`` literal false, and that try
    (the grounding the planner chose): so a test happens where the agent has to go for it,
    not only where it happens to stand. None when the planner finds none (or a longer one
    than worth walking)."""
    return _way_to_test(likely, problem, frozenset(known), action, confirmed, tested, timeout_s)


@functools.lru_cache(maxsize=256)
def _way_to_test(
    likely: Domain,
    problem: Problem,
    known: frozenset[str],
    action: str,
    confirmed: tuple[Literal, ...],
    tested: Literal,
    timeout_s: float,
) -> tuple[GroundAction, ...] | None:
    # The test as an action of its own, whose one effect is the goal: the plan's last step
    # names the grounding (an existential goal would not).
    learned = learned_only(likely, known)
    signature = likely.action(action)
    # Fresh names: a skeleton may already use the marked ones.
    flag = Atom(_fresh(TESTED, {p.name for p in likely.predicates}), ())
    test = Action(
        _fresh(f"{action}{TEST_MARK}", {a.name for a in likely.actions}),
        signature.parameters,
        And(tuple(lit.formula() for lit in (*confirmed, tested.negated()))),
        Add(flag),
    )
    needs = (":negative-preconditions",) if tested.positive else ()
    requirements = tuple(dict.fromkeys((*likely.requirements, *needs)))
    domain = replace(
        learned,
        requirements=requirements,
        predicates=(*learned.predicates, Predicate(flag.predicate)),
        actions=(*learned.actions, test),
    )
    result = plan(domain, replace(problem, goal=flag), timeout_s=timeout_s, partial=False)
    if result.plan is None or not result.plan.steps:
        return None
    *way, last = result.plan.steps
    if len(way) > APPROACH_MAX_STEPS:
        return None
    return (*way, GroundAction(action, last.args))


def _fresh(name: str, taken: Collection[str]) -> str:
    """``name``, or it with the fewest dashes appended that no name in ``taken`` has."""
    while name in taken:
        name += "-"
    return name
