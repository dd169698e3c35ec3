"""Symbolic trajectory sampler: the planner on the current belief, else active exploration.

1. Sample a domain from the belief and plan from the estimated current state to the goal
   (the planner's partial trajectory when the goal is out of reach). With prospection,
   the first ``horizon`` actions must be valid under the most likely domain; an invalid
   prefix is re-sampled (a new domain sample) a few times before exploring instead.
2. Otherwise explore: score every well-typed ground action by what executing it would
   teach — an action never seen to succeed (its effects are unknown), a test of one
   unconfirmed precondition literal (success rules it out, failure confirms it), or more
   data on an action seen to succeed only a few times — and chain the best ones while the
   next state stays predictable.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import replace

from app.induction.evidence import Transition
from app.induction.lifting import Literal, binding, candidate_literals, literal_value
from app.induction.modules import SamplingContext, Trajectory
from app.induction.symbolic.semantics import ActionHypothesis
from app.pddl.grounding import Grounder
from app.pddl.model import Action, Atom, Domain, GroundAction, Problem
from app.pddl.simulator import Simulator
from app.planner import PlannerStatus, plan

MAX_GROUNDINGS = 3000  # per action schema, sampled with the seed when there are more
RESAMPLES = 3


def domain_with(skeleton: Domain, actions: dict[str, Action]) -> Domain:
    return replace(skeleton, actions=tuple(actions.get(a.name, a) for a in skeleton.actions))


class SymbolicSampler:
    def sample(self, context: SamplingContext) -> Trajectory:
        rng = random.Random(context.seed)
        planned = plan_with_belief(context, rng) if context.plan_first else None
        if planned is not None:
            return planned
        return explore(context, rng)


def valid_prefix(domain: Domain, problem: Problem, steps: Sequence[GroundAction], k: int) -> int:
    """How many of the first ``k`` steps the domain judges applicable in sequence."""
    simulator = Simulator(domain, problem)
    state = simulator.initial_state
    for i, step in enumerate(steps[:k]):
        if not simulator.is_applicable(state, step):
            return i
        state = simulator.apply(state, step)
    return min(k, len(steps))


def plan_with_belief(context: SamplingContext, rng: random.Random) -> Trajectory | None:
    likely = domain_with(context.skeleton, context.belief.most_likely())
    for attempt in range(RESAMPLES if context.prospection else 1):
        sampled = domain_with(context.skeleton, context.belief.sample(rng))
        result = plan(sampled, context.problem, timeout_s=context.planner_timeout_s)
        if result.plan is None or not result.plan.steps:
            if result.status is PlannerStatus.UNSOLVABLE and attempt == 0:
                # A resample rarely helps a proof of unsolvability; the same domain would.
                sampled_again = domain_with(context.skeleton, context.belief.sample(rng))
                if sampled_again == sampled:
                    return None
            continue
        steps = result.plan.steps
        if context.prospection:
            k = min(context.horizon, len(steps))
            if valid_prefix(likely, context.problem, steps, k) < k:
                continue
        source = "partial-plan" if result.partial else "planner"
        return Trajectory(tuple(steps), source, result.message)
    return None


# --------------------------------------------------------------------------- exploration


def explore(context: SamplingContext, rng: random.Random) -> Trajectory:
    hypotheses = context.proposal.hypotheses if context.proposal else {}
    likely = domain_with(context.skeleton, context.belief.most_likely())
    failed_here = _failed_pairs(context.transitions)
    grounder = Grounder(context.skeleton, context.problem)
    groundings = _groundings(grounder.well_typed(), rng)
    state = frozenset(context.problem.init)
    chosen: list[GroundAction] = []
    simulator = Simulator(likely, context.problem)
    for _ in range(context.horizon):
        best = _best_action(context, hypotheses, groundings, state, failed_here, chosen, rng)
        if best is None:
            break
        action, predictable = best
        chosen.append(action)
        if not predictable or not simulator.is_applicable(state, action):
            break
        state = simulator.apply(state, action)
    note = "no informative action" if not chosen else ""
    return Trajectory(tuple(chosen), "explore", note)


def _groundings(
    all_ground: list[GroundAction], rng: random.Random
) -> dict[str, list[GroundAction]]:
    by_name: dict[str, list[GroundAction]] = {}
    for g in all_ground:
        by_name.setdefault(g.name, []).append(g)
    for name, items in by_name.items():
        if len(items) > MAX_GROUNDINGS:
            by_name[name] = rng.sample(items, MAX_GROUNDINGS)
    return by_name


def _failed_pairs(transitions: Sequence[Transition]) -> set[tuple[frozenset[Atom], GroundAction]]:
    return {(t.before.true_atoms, t.action) for t in transitions if not t.succeeded}


def _best_action(
    context: SamplingContext,
    hypotheses: dict[str, ActionHypothesis],
    groundings: dict[str, list[GroundAction]],
    state: frozenset[Atom],
    failed_here: set[tuple[frozenset[Atom], GroundAction]],
    chosen: list[GroundAction],
    rng: random.Random,
) -> tuple[GroundAction, bool] | None:
    best: tuple[tuple[int, float], float, GroundAction, bool] | None = None
    failures = [t for t in context.transitions if not t.succeeded]
    for action in context.skeleton.actions:
        h = hypotheses.get(action.name)
        schema = candidate_literals(context.skeleton, action, negative=False, equality=False)
        literals = list(h.kept) if h is not None and h.known else schema
        own_failures = [f for f in failures if f.action.name == action.name]
        clauses = _failure_clauses(action, schema, own_failures)
        suspicion = _suspicion(clauses)
        for g in groundings.get(action.name, ()):
            if (state, g) in failed_here or g in chosen:
                continue
            scored = _score(action, h, literals, g, state, clauses, suspicion)
            if scored is None:
                continue
            score, predictable = scored
            key = (score, rng.random(), g, predictable)
            if best is None or key[:2] > best[:2]:
                best = key
    if best is None:
        return None
    return best[2], best[3]


def _score(
    action: Action,
    hypothesis: ActionHypothesis | None,
    literals: list[Literal],
    g: GroundAction,
    state: frozenset[Atom],
    clauses: list[list[Literal]],
    suspicion: dict[Literal, float],
) -> tuple[tuple[int, float], bool] | None:
    b = binding(action, g)
    values = [literal_value(lit, b, state, frozenset()) for lit in literals]
    false = [lit for lit, v in zip(literals, values, strict=True) if v is False]
    repeated = 0.0 if len(set(g.args)) == len(g.args) else 5.0
    if hypothesis is None or not hypothesis.known:
        if _repeats_a_failure(action, g, state, clauses):
            return None
        # A prior with no LLM: preconditions are mostly atoms that relate the parameters,
        # so true atoms count by how many parameters they tie together, and false ones
        # count against, more once failures have made them suspects.
        support = sum(_weight(lit) for lit, v in zip(literals, values, strict=True) if v)
        against = sum(_weight(lit) * (PRIOR + 0.5 * suspicion.get(lit, 0.0)) for lit in false)
        return (TIER_UNKNOWN, support - against - repeated), False
    if not false:
        return (TIER_KNOWN, 2.0 / (1 + hypothesis.successes) - repeated), True
    if any(lit in hypothesis.confirmed for lit in false):
        return None
    if len(false) <= 3:
        return (TIER_TEST, -float(len(false)) - repeated), False
    return None


# Exploration order: an action never seen to succeed, then a test of unconfirmed
# precondition literals, then more data on an action believed applicable.
TIER_UNKNOWN, TIER_TEST, TIER_KNOWN = 2, 1, 0
PRIOR = 0.2  # the prior chance that a candidate literal is a precondition


def _weight(literal: Literal) -> float:
    return 1.0 + len({a for a in literal.atom.args if a.startswith("?")})


def _suspicion(clauses: list[list[Literal]]) -> dict[Literal, float]:
    """How likely each literal is the missing precondition of some failure, in [0, 1):
    each failure blames its false literals equally (one of them was needed)."""
    spared: dict[Literal, float] = {}
    for clause in clauses:
        for lit in clause:
            spared[lit] = spared.get(lit, 1.0) * (1.0 - 1.0 / (len(clause) + 1))
    return {lit: 1.0 - p for lit, p in spared.items()}


def _failure_clauses(
    action: Action, literals: list[Literal], failures: list[Transition]
) -> list[list[Literal]]:
    """For each failure of the action, the candidate literals false then (one was needed)."""
    clauses = []
    for f in failures:
        fb = binding(action, f.action)
        clause = [
            lit
            for lit in literals
            if literal_value(lit, fb, f.before.true_atoms, f.before.hidden) is False
        ]
        if clause:
            clauses.append(clause)
    return clauses


def _repeats_a_failure(
    action: Action, g: GroundAction, state: frozenset[Atom], clauses: list[list[Literal]]
) -> bool:
    """Whether every literal false at some earlier failure is still false here (under this
    binding), so the same missing precondition likely blocks it again."""
    b = binding(action, g)
    return any(
        all(literal_value(lit, b, state, frozenset()) is False for lit in clause)
        for clause in clauses
    )
