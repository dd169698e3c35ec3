"""Optimistic planning: when the believed domain has no plan for the goal, plan on the most
general domain the evidence allows, and execute that plan to find out.

The believed preconditions are the most specific ones: every literal that held before every
success. After one or two successes they carry whatever else happened to hold (the one apple
picked up was sliceable), and the planner finds no plan for another object. Testing those
literals one by one costs steps on literals the goal may never need. Planning instead on the
most general hypothesis (only the literals a failure proved needed, and, for each failure
that several literals could explain, their disjunction) gives a plan toward the goal whose
every step tests exactly the literals in its way: it works, and the spurious ones are ruled
out; or it fails, in a way no failure before could predict, and the error predictor learns.

Actions never seen to succeed are left out: nothing says what they do.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

from app.belief import to_domain
from app.induction.evidence import Transition, may_be_silent_success
from app.induction.lifting import (
    Literal,
    binding,
    candidate_literals,
    false_before,
    literal_value,
)
from app.induction.modules import PlannerTally, SamplingContext, Trajectory
from app.induction.symbolic.semantics import ActionHypothesis, Capabilities
from app.pddl.model import Action, And, Atom, Domain, Formula, GroundAction, Or, Problem
from app.pddl.simulator import Simulator
from app.planner import plan

# FD's translator multiplies out disjunctions: the number of conjunctive variants an action's
# precondition may have (the product of its disjunctions' sizes).
MAX_VARIANTS = 64


def optimistic_domain(
    skeleton: Domain,
    likely: Domain,
    hypotheses: Mapping[str, ActionHypothesis],
    transitions: Sequence[Transition],
) -> Domain | None:
    """The believed domain with each learned action's unconfirmed precondition literals
    replaced by what its failures require; the actions never seen to succeed left out.
    None when it is the believed domain itself (nothing to be optimistic about)."""
    actions: dict[str, Action] = {}
    relaxed = False
    disjunctive = Capabilities.of(skeleton).disjunctive
    for action in skeleton.actions:
        h = hypotheses.get(action.name)
        if h is None or not h.known:
            continue
        believed = likely.action(action.name)
        clauses = _clauses(action, h.kept, transitions)
        general, changed = _most_general(believed, h, clauses, disjunctive)
        actions[action.name] = general
        relaxed = relaxed or changed
    if not relaxed:
        return None
    domain = to_domain(skeleton, actions)
    return replace(domain, actions=tuple(a for a in domain.actions if a.name in actions))


def _clauses(
    action: Action, literals: Sequence[Literal], transitions: Sequence[Transition]
) -> list[list[Literal]]:
    """For each certain failure of the action, the ``literals`` false then (one of them was
    needed, if they include every true precondition)."""
    out = []
    for t in transitions:
        if t.succeeded or t.action.name != action.name or may_be_silent_success(t):
            continue
        clause = false_before(action, literals, t)
        if clause:
            out.append(clause)
    return out


def _most_general(
    believed: Action, h: ActionHypothesis, clauses: list[list[Literal]], disjunctive: bool
) -> tuple[Action, bool]:
    """The believed action without its unconfirmed kept literals, with an ``or`` per failure
    that several kept literals explain (as many as the variant cap allows); and whether
    anything was dropped."""
    kept = {str(lit.formula()): lit for lit in h.kept}
    required = set(h.confirmed) | {c[0] for c in clauses if len(c) == 1}
    if disjunctive:
        # Where preconditions may be disjunctions, a negative literal "proved" by a failure
        # is often one half of an `or` whose other half the most specific hypothesis never
        # kept: (or (not (openable ?r)) (opened ?r)). The plan may test the other half.
        required = {lit for lit in required if lit.positive}
    parts = (
        believed.precondition.parts
        if isinstance(believed.precondition, And)
        else (believed.precondition,)
    )
    keep: list[Formula] = []
    dropped = False
    for part in parts:
        lit = kept.get(str(part))
        if lit is not None and lit not in required:
            dropped = True  # an unconfirmed literal: the plan will test it
            continue
        keep.append(part)
    if not dropped:
        return believed, False
    variants = 1
    chosen = {str(f) for f in keep}
    # Smallest first, ties by text: a set's order differs from one process to the next.
    ordered = sorted(
        {frozenset(c) for c in clauses if len(c) > 1}, key=lambda c: (len(c), sorted(map(str, c)))
    )
    for clause in ordered:
        if any(str(lit.formula()) in chosen for lit in clause):
            continue  # already implied by a literal kept
        if variants * len(clause) > MAX_VARIANTS:
            break
        variants *= len(clause)
        keep.append(Or(tuple(lit.formula() for lit in sorted(clause, key=str))))
    return replace(believed, precondition=And(tuple(keep))), True


def informative(
    skeleton: Domain,
    likely: Domain,
    general: Domain,
    problem: Problem,
    steps: Sequence[GroundAction],
    hypotheses: Mapping[str, ActionHypothesis],
    transitions: Sequence[Transition],
) -> bool:
    """Whether executing ``steps`` can teach something: the first step the believed domain
    rejects did not fail before in a state that looked the same, and the literals false
    then (see :func:`_tested_literals`) are not all false at an earlier failure of the
    action, for then it would fail as that one did. A plan the believed domain accepts
    throughout is informative too (it reaches the goal)."""
    believed, optimistic = Simulator(likely, problem), Simulator(general, problem)
    state = optimistic.initial_state
    for step in steps:
        if not believed.is_applicable(state, step):
            if _failed_here(step, state, transitions):
                return False
            action = skeleton.action(step.name)
            literals = _tested_literals(skeleton, action, hypotheses[step.name])
            b = binding(action, step)
            false_now = {
                lit for lit in literals if literal_value(lit, b, state, frozenset()) is False
            }
            clauses = _clauses(action, literals, transitions)
            return not any(set(c) <= false_now for c in clauses)
        state = optimistic.apply(state, step)
    return True


def _failed_here(
    step: GroundAction, state: frozenset[Atom], transitions: Sequence[Transition]
) -> bool:
    """Whether the step already failed in a state that looked like this one (agreeing
    wherever that view saw)."""
    return any(
        t.action == step and not t.succeeded and t.before.looks_like(state) for t in transitions
    )


def _tested_literals(skeleton: Domain, action: Action, h: ActionHypothesis) -> Sequence[Literal]:
    """What a repeated failure is judged by: the kept literals, which hold every true
    precondition of a conjunctive action; where preconditions may be disjunctions, every
    candidate literal (a disjunct the hypothesis never kept may be what differs now)."""
    caps = Capabilities.of(skeleton)
    if not caps.disjunctive:
        return h.kept
    return candidate_literals(skeleton, action, negative=caps.negative, equality=caps.equality)


def plan_optimistically(
    context: SamplingContext, tally: PlannerTally | None = None
) -> Trajectory | None:
    """A plan for the goal on the most general domain the evidence allows, when executing
    it can teach something (see :func:`informative`); None otherwise."""
    hypotheses = context.proposal.hypotheses if context.proposal else {}
    likely = to_domain(context.skeleton, context.belief.most_likely())
    general = optimistic_domain(context.skeleton, likely, hypotheses, context.transitions)
    if general is None:
        return None
    result = plan(general, context.problem, timeout_s=context.planner_timeout_s, partial=False)
    if tally is not None:
        tally.count(result)
    if result.plan is None or not result.plan.steps:
        return None
    steps = tuple(result.plan.steps)
    if not informative(
        context.skeleton, likely, general, context.problem, steps, hypotheses, context.transitions
    ):
        return None
    return Trajectory(
        steps, "optimistic-plan", "planned with only the preconditions failures proved"
    )
