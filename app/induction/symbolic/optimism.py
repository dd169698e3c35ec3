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
from app.induction.lifting import Literal, binding, false_before, literal_value
from app.induction.modules import SamplingContext, Trajectory
from app.induction.symbolic.semantics import ActionHypothesis
from app.pddl.model import Action, And, Domain, Formula, GroundAction, Or, Problem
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
    for action in skeleton.actions:
        h = hypotheses.get(action.name)
        if h is None or not h.known:
            continue
        believed = likely.action(action.name)
        general, changed = _most_general(believed, h, _clauses(action, h, transitions))
        actions[action.name] = general
        relaxed = relaxed or changed
    if not relaxed:
        return None
    domain = to_domain(skeleton, actions)
    return replace(domain, actions=tuple(a for a in domain.actions if a.name in actions))


def _clauses(
    action: Action, h: ActionHypothesis, transitions: Sequence[Transition]
) -> list[list[Literal]]:
    """For each certain failure of the action, the kept literals false then (one of them
    was needed: the kept literals include every true precondition)."""
    out = []
    for t in transitions:
        if t.succeeded or t.action.name != action.name or may_be_silent_success(t):
            continue
        clause = false_before(action, h.kept, t)
        if clause:
            out.append(clause)
    return out


def _most_general(
    believed: Action, h: ActionHypothesis, clauses: list[list[Literal]]
) -> tuple[Action, bool]:
    kept = {str(lit.formula()): lit for lit in h.kept}
    required = set(h.confirmed) | {c[0] for c in clauses if len(c) == 1}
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
    for clause in sorted({frozenset(c) for c in clauses if len(c) > 1}, key=len):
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
    """Whether executing ``steps`` can teach something: at the first step the believed
    domain rejects, the kept literals false are not those of an earlier failure of the
    action (or more), for then it would fail as that one did. A plan the believed domain
    accepts throughout is informative too (it reaches the goal)."""
    believed, optimistic = Simulator(likely, problem), Simulator(general, problem)
    state = optimistic.initial_state
    for step in steps:
        if not believed.is_applicable(state, step):
            action = skeleton.action(step.name)
            h = hypotheses[step.name]
            b = binding(action, step)
            false_now = {
                lit for lit in h.kept if literal_value(lit, b, state, frozenset()) is False
            }
            return not any(set(c) <= false_now for c in _clauses(action, h, transitions))
        state = optimistic.apply(state, step)
    return True


def plan_optimistically(context: SamplingContext) -> Trajectory | None:
    """A plan for the goal on the most general domain the evidence allows, when executing
    it can teach something (see :func:`informative`); None otherwise."""
    hypotheses = context.proposal.hypotheses if context.proposal else {}
    likely = to_domain(context.skeleton, context.belief.most_likely())
    general = optimistic_domain(context.skeleton, likely, hypotheses, context.transitions)
    if general is None:
        return None
    result = plan(general, context.problem, timeout_s=context.planner_timeout_s, partial=False)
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
