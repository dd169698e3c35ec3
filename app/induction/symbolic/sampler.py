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

import itertools
import math
import random
import re
import zlib
from collections import Counter
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import replace
from operator import itemgetter
from typing import Generic, TypeVar

from app.belief import to_domain
from app.induction.evidence import Transition, may_be_silent_success
from app.induction.lifting import Literal, binding, candidate_literals, false_before, literal_value
from app.induction.modules import PlannerTally, SamplingContext, Trajectory
from app.induction.symbolic.approach import (
    addable,
    added_atoms,
    deleted_atoms,
    effect_leaves,
    learned_only,
    way_to,
    way_to_test,
)
from app.induction.symbolic.classes import (
    MAX_CLASS_PRIOR,
    MIN_CLASS_PRIOR,
    NO_CLASS,
    REST_HELD,
    ObjectClasses,
    class_marginals,
    is_untyped,
    object_classes,
)
from app.induction.symbolic.kin import kin_of
from app.induction.symbolic.names import (
    name_words,
    named_capabilities,
    result_slots,
    same_verb,
)
from app.induction.symbolic.optimism import (
    Gates,
    fluent_predicates,
    gating_kinds,
    kind_gates,
    plan_optimistically,
)
from app.induction.symbolic.places import (
    KindModel,
    place_classes,
    signature_named,
    stem,
    twins,
)
from app.induction.symbolic.semantics import ActionHypothesis, Capabilities
from app.induction.symbolic.situation import SeenSituations
from app.pddl.evaluation import conjuncts
from app.pddl.grounding import Grounder, ObjectTable
from app.pddl.model import (
    Action,
    Add,
    AndEffect,
    Atom,
    Delete,
    Domain,
    Effect,
    GroundAction,
    Problem,
    TypedName,
)
from app.pddl.simulator import Simulator
from app.planner import plan

MAX_GROUNDINGS = 250  # per action schema and step, sampled with the seed when there are more
RESAMPLES = 3
BEAM_WIDTH = 12  # groundings built by beam search per action schema and step
CHAINED_SAMPLES = 16  # groundings built along true atoms per untried action schema and step
# Failures of an untried action before its groundings are also built along true atoms:
# offered from the first step, they cost grid, childsnack and nomystery their goals (76/90;
# bench/results/explorer-chained.md). After 100 failures every goal is kept, F1 0.835 (and
# masked 0.782, 66/90); after 50, F1 0.841 but masked 0.777, 65/90, driverlog's board-truck
# never working on masked seed 2 (induction-*-seeds012-chained-after*.md, *-5e2d64a.md).
CHAINED_AFTER = 100
ENUMERATED_GROUNDINGS = 3000  # a class assignment's groundings judged one by one at most


class SymbolicSampler:
    def sample(self, context: SamplingContext) -> Trajectory:
        rng = random.Random(context.seed)
        tally = PlannerTally()
        planned = plan_with_belief(context, rng, tally) if context.plan_first else None
        if planned is None and context.optimistic:
            planned = plan_optimistically(context, tally)
        trajectory = planned if planned is not None else explore(context, rng)
        return replace(trajectory, planner_timeouts=tally.timeouts)


def valid_prefix(domain: Domain, problem: Problem, steps: Sequence[GroundAction], k: int) -> int:
    """How many of the first ``k`` steps the domain judges applicable in sequence."""
    simulator = Simulator(domain, problem)
    state = simulator.initial_state
    for i, step in enumerate(steps[:k]):
        if not simulator.is_applicable(state, step):
            return i
        state = simulator.apply(state, step)
    return min(k, len(steps))


def plan_with_belief(
    context: SamplingContext, rng: random.Random, tally: PlannerTally | None = None
) -> Trajectory | None:
    likely = to_domain(context.skeleton, context.belief.most_likely())
    # The partial-goal search costs a planner call per goal conjunct; it pays off once every
    # action has been seen to work, not while the model still lacks whole actions.
    hypotheses = context.proposal.hypotheses if context.proposal else {}
    partial = bool(hypotheses) and all(h.known for h in hypotheses.values())
    walker = Simulator(likely, context.problem)
    # Here every action's failures are compared locally (as the runs measured with the
    # explorer's split were): a believed plan is judged, not which action to try.
    failures = _Failures(context.transitions, local_to=_local_to(context))
    for _ in range(RESAMPLES if context.prospection else 1):
        sampled = to_domain(context.skeleton, context.belief.sample(rng))
        result = plan(
            sampled, context.problem, timeout_s=context.planner_timeout_s, partial=partial
        )
        if tally is not None:
            tally.count(result)
        if result.plan is None or not result.plan.steps:
            if not context.belief.uncertain_nodes(0.0, 1.0):
                return None  # every sample is this domain: resampling cannot help
            continue
        steps = result.plan.steps
        if context.prospection:
            k = min(context.horizon, len(steps))
            if valid_prefix(likely, context.problem, steps, k) < k:
                continue
        if _repeats_a_failure(walker, failures, steps):
            continue
        source = "partial-plan" if result.partial else "planner"
        return Trajectory(tuple(steps), source, result.message)
    return None


def _repeats_a_failure(
    walker: Simulator, failures: _Failures, steps: Sequence[GroundAction]
) -> bool:
    """Whether a step of the plan, followed by the believed domain (``walker``), already
    failed in a state that looked like the one it would start from: executed, it would
    fail there again, and nothing would change. (Masked floortile's plan began with a colour change
    to the colour held, a no-op that may be a silent success, so it taught nothing, and
    the same plan came back 200 times.)"""
    return _walked(walker, walker.initial_state, steps, failures) is None


# --------------------------------------------------------------------------- exploration


RETRIES_UNDER_MASK = 2  # times a grounding that failed in a like-looking state is tried again


def explore(context: SamplingContext, rng: random.Random) -> Trajectory:
    """The exploring walk. Under a partial view a failure is not conclusive: a success whose
    every change was hidden looks like one, and the state it failed in was seen only in
    part. So when nothing is left to try, the groundings that failed in a state that looked
    like this one are tried again, the least tried first, and a literal confirmed as a
    known action's precondition by one failure is doubted again (masked tpp gave up after
    53 steps with its drive, which had worked unseen, ruled out; masked tyreworld, with
    "open needs the jack held" confirmed by an open that had worked unseen)."""
    observed = _nothing_hidden(context)
    local_to = local_constants(context.skeleton) if observed else None
    known = _known(context.proposal.hypotheses if context.proposal else {})
    for tolerance in range(1 if observed else RETRIES_UNDER_MASK + 1):
        failed_here = _Failures(context.transitions, tolerance, local_to, known)
        trajectory = _explore(context, rng, failed_here, observed, trust_confirmed=tolerance == 0)
        if trajectory.actions:
            break
    return trajectory


def _explore(
    context: SamplingContext,
    rng: random.Random,
    failed_here: _Failures,
    observed: bool,
    trust_confirmed: bool,
) -> Trajectory:
    """One walk. ``observed``: no observation so far hid anything."""
    hypotheses = context.proposal.hypotheses if context.proposal else {}
    likely = to_domain(context.skeleton, context.belief.most_likely())
    groundings = _groundings(_well_typed(context.skeleton, context.problem), rng)
    state = frozenset(context.problem.init)
    chosen: list[GroundAction] = []
    simulator = Simulator(likely, context.problem)
    # States already seen: an action believed to lead somewhere new is worth more (a walk
    # that covers ground meets the situations an effect depends on sooner than a random one).
    seen = {s.true_atoms for t in context.transitions for s in (t.before, t.after)}

    # Compiled once per call: the evidence they read does not change while the walk is built.
    schemas = _schemas(context, hypotheses, trust_confirmed)

    blocking = True  # an untried action that failed twice here waits for a new state

    # Under a partial view a past case looks new whenever a fact of it was hidden, so there
    # novelty stays a state never seen (a 20% mask cost grid and gripper their goals).
    situations = _seen_situations(context, hypotheses) if observed else None

    def novel(action: GroundAction) -> bool:
        """Applicable, and in a kind of case not seen before (see situation.py) or, under a
        partial view, leading to a state never seen."""
        if not simulator.is_applicable(state, action):
            return False
        if situations is None:
            return simulator.apply(state, action) not in seen
        return situations.is_new(state, action)

    def best_here() -> tuple[GroundAction, bool, int, float | None] | None:
        return _best_action(
            context, hypotheses, groundings, state, failed_here, chosen, rng, novel, schemas,
            blocking,
        )  # fmt: skip

    for _ in range(context.horizon):
        best = best_here()
        if not chosen and (
            best is None
            or best[2] < TIER_UNKNOWN
            or failed_here.of_schema_here(state, best[0].name) > 0
        ):
            # No untried action is worth trying here, or, once one failed here, one is far
            # likelier to work a few steps away: plan a way to where it may work. (Before a
            # failure here, the try here comes first: a 20% mask cost gripper its goal.)
            here = best[3] if best is not None else None
            way = _approach_untried(
                context, hypotheses, groundings, state, likely, simulator, failed_here, schemas,
                here,
            )  # fmt: skip
            if way:
                return Trajectory(way, "explore", f"to where {way[-1]} may work")
        if best is None:
            break
        action, predictable, tier, _ = best
        if not chosen and predictable and tier == TIER_KNOWN and observed:
            # Nothing untried here, and nothing learned makes the goal: what makes it may be
            # an effect of a learned action where a literal it always had is false (a dish
            # into the pot whose soup is ready, which no longer keeps what is put in). Not
            # under a partial view: there the household's SR fell from 55 to 35.
            way = _approach_test(context, hypotheses, state, likely, simulator, failed_here)
            if way:
                return Trajectory(way, "explore", f"to test {way[-1]} where it was never tried")
        if not chosen and predictable and not novel(action):
            # Nothing to learn next door: walk (by what is known) to the nearest state never
            # seen, where an effect may show that no state seen so far could.
            known = _known(hypotheses)
            # Only the learned actions: an untried one is believed applicable everywhere,
            # and grounding it in every state costs millions of matches in a large task.
            learned = learned_only(likely, known)
            walker = Simulator(learned, context.problem)
            path: tuple[GroundAction, ...] = ()
            why = "to the nearest state never seen"
            # A step that failed in a state like this one is left out of the walk where
            # failures are conclusive; under a partial view a success whose changes were
            # hidden looks like a failure, so there the walk may take that step again.
            avoid = failed_here if observed else None
            if situations is not None:
                new_case: NewStep = lambda here, a, _: situations.is_new(here, a)  # noqa: E731
                path = _path_to_novelty(walker, state, new_case, known, avoid)
                start = context.initial
                if (
                    not path
                    and start is not None
                    and start != state
                    and _path_to_novelty(walker, start, new_case, known, avoid)
                ):
                    # Nothing new within reach, but from the initial state there is (RTFM
                    # after the helmet that beats the dragon was swapped away): reset.
                    return Trajectory((), "explore", "a new case is within reach after a reset")
                why = "to the nearest case never seen" if path else why
            path = path or _path_to_novelty(walker, state, _unseen_state(seen, state), known, avoid)
            if path:
                return Trajectory(path, "explore", why)
            # What is known reaches no new state (within the search's limit), so what is
            # blocked here stays blocked wherever the walk goes: from now on try it anyway
            # (tpp's load after the only buy, two states apart).
            blocking = False
            unblocked = best_here()
            if unblocked is not None and unblocked[2] > TIER_KNOWN:
                action, predictable, _, _ = unblocked
        chosen.append(action)
        if situations is not None:
            situations.mark(state, action)  # once in a walk is enough to learn from it
        if not predictable or not simulator.is_applicable(state, action):
            break
        state = simulator.apply(state, action)
        seen.add(state)
    note = "no informative action" if not chosen else ""
    return Trajectory(tuple(chosen), "explore", note)


APPROACH_TRIES = 3  # planner calls at most, best candidate first


def _approach_untried(
    context: SamplingContext,
    hypotheses: dict[str, ActionHypothesis],
    groundings: dict[str, list[GroundAction]],
    state: frozenset[Atom],
    likely: Domain,
    simulator: Simulator,
    failed_here: _Failures,
    schemas: Mapping[str, _Schema],
    here: float | None = None,
) -> tuple[GroundAction, ...]:
    """The way (by learned actions) to a state where an action never seen to succeed may
    work, and that action: the grounding whose failures' clauses and likely literals the
    learned actions can satisfy best (see :meth:`_Schema.approach`). Empty when none.
    ``here``: the log-chance of the best untried grounding that can be tried at once; a
    way is then taken only if its chance per step is higher (the way's steps and the try),
    since a step here costs one and a failure here teaches little."""
    known = _known(hypotheses)
    untried = [a for a in context.skeleton.actions if a.name not in known]
    if not known or not untried:
        return ()
    can_add = addable(likely, known, state)
    keys = _state_keys(state)
    clash = _never_together(context.transitions)
    table = ObjectTable(context.skeleton, context.problem)
    options: list[tuple[float, str, GroundAction, frozenset[Atom]]] = []
    for action in untried:
        schema = schemas[action.name]
        for g in _candidates(schema, action, groundings, table, keys):
            found = schema.approach(g, keys, can_add, clash)
            if found is not None and (here is None or _per_step(found) > here):
                rank = found[0] + schema.goal_bonus(g, keys)
                options.append((rank, str(g), g, found[1]))
    options.sort(key=lambda o: (-o[0], o[1]))
    for _, _, g, goal in options[:APPROACH_TRIES]:
        way = way_to(likely, context.problem, known, goal)
        if not way:
            continue
        end = _walked(simulator, state, way, failed_here)
        if end is None or failed_here.ruled_out(end, g):
            continue
        if here is not None:
            # Judged again where the way ends: it may undo a fact the try relies on.
            there = schemas[g.name].log_chance(g, _keys_of(end))
            if there is None or there - math.log(1 + len(way)) <= here:
                continue
        return (*way, g)
    return ()


TEST_TRIES = 3  # planner calls at most for a way to a test


def _approach_test(
    context: SamplingContext,
    hypotheses: dict[str, ActionHypothesis],
    state: frozenset[Atom],
    likely: Domain,
    simulator: Simulator,
    failed_here: _Failures,
) -> tuple[GroundAction, ...]:
    """While no learned effect makes some goal atom: the way to a test of a learned action
    with an unconfirmed literal false, one that a learned effect can falsify, the others
    confirmed true, and that test. Empty when none."""
    known = _known(hypotheses)
    learned = learned_only(likely, known).actions
    adds = {atom.predicate for a in learned for atom in added_atoms(a.effect)}
    deletes = {atom.predicate for a in learned for atom in deleted_atoms(a.effect)}
    goal = [
        part
        for part in conjuncts(context.problem.goal)
        if isinstance(part, Atom) and part not in state
    ]
    if not learned or all(part.predicate in adds for part in goal):
        return ()
    fluents = fluent_predicates(context.transitions)
    tries = 0
    for name in sorted(known):
        hypothesis = hypotheses[name]
        confirmed = tuple(lit for lit in hypothesis.kept if lit in hypothesis.confirmed)
        for literal in _testable(hypothesis, confirmed, adds, deletes, fluents):
            tries += 1
            way = way_to_test(likely, context.problem, known, name, confirmed, literal)
            if way:
                end = _walked(simulator, state, way[:-1], failed_here)
                if end is not None and not failed_here.ruled_out(end, way[-1]):
                    return way
            if tries >= TEST_TRIES:
                return ()
    return ()


def _testable(
    hypothesis: ActionHypothesis,
    confirmed: tuple[Literal, ...],
    adds: set[str],
    deletes: set[str],
    fluents: frozenset[str],
) -> list[Literal]:
    """The kept, unconfirmed literals a test can find false: one that a learned effect can
    falsify, then one over a predicate no action was seen to change, which the choice of
    objects makes false (sokoban's move kept (is-nongoal ?to), every move so far having
    been to a cell off the goals; the cells past the goal stayed out of the walks' reach
    for 260 steps)."""
    kept = [lit for lit in hypothesis.kept if not lit.equality and lit not in confirmed]
    falsified = [lit for lit in kept if lit.atom.predicate in (deletes if lit.positive else adds)]
    chosen = [lit for lit in kept if lit.atom.predicate not in fluents and lit not in falsified]
    return falsified + chosen


def _per_step(found: tuple[float, frozenset[Atom]]) -> float:
    """An approach's log-chance of working per step taken, before the way is planned: one
    step per atom to make true, and the try."""
    logp, atoms = found
    return logp - math.log(1 + len(atoms))


def _never_together(transitions: Sequence[Transition]) -> Callable[[_Key, _Key], bool]:
    """Whether two atoms' predicates were each seen but never true together (or, for one
    predicate, never two of its atoms at once, as one ``holding`` per hand): a cheap mutex
    from what was observed, so that a way is not planned to an impossible state."""
    seen: set[str] = set()
    together: set[tuple[str, str]] = set()
    for t in transitions:
        for snapshot in (t.before, t.after):
            counts = Counter(a.predicate for a in snapshot.true_atoms)
            names = sorted(counts)
            seen.update(names)
            together.update((p, p) for p in names if counts[p] > 1)
            together.update(itertools.combinations(names, 2))

    def clash(a: _Key, b: _Key) -> bool:
        p, q = sorted((a[0], b[0]))
        return a != b and p in seen and q in seen and (p, q) not in together

    return clash


def _walked(
    simulator: Simulator,
    state: frozenset[Atom],
    way: Sequence[GroundAction],
    failed_here: _Failures,
) -> frozenset[Atom] | None:
    """Where ``way`` leads by the believed domain, as far as it accepts the steps (beyond,
    it cannot say); None when one of those steps already failed in a state that looked like
    the one it would start from. (Under a mask, masked floortile walked the same way 279
    times: its first move failed each time, the believed state being stale, and nothing
    else changed.)"""
    for step in way:
        if failed_here.ruled_out(state, step):
            return None
        if not simulator.is_applicable(state, step):
            break
        state = simulator.apply(state, step)
    return state


NOVELTY_SEARCH_LIMIT = 400  # states expanded at most in the search for an unseen one
# Steps judged at most: a counted bound, so that a run's result does not depend on the
# machine (childsnack's 400 states, thousands of applicable steps each, once took 470 s
# of a 180 s budget in 13 searches, the wall only checked between the loop's steps).
NOVELTY_CHECK_LIMIT = 40_000


def _known(hypotheses: dict[str, ActionHypothesis]) -> frozenset[str]:
    return frozenset(name for name, h in hypotheses.items() if h.known)


def _seen_situations(
    context: SamplingContext, hypotheses: dict[str, ActionHypothesis]
) -> SeenSituations:
    """The situations tried so far, kin actions (kin.py) counted as one."""
    known = {name: h.effect for name, h in hypotheses.items() if h.known}
    classes = {
        name: min((name, *others)) for name, others in kin_of(context.skeleton, known).items()
    }
    constants = frozenset(c.name for c in context.skeleton.constants)
    return SeenSituations(context.transitions, classes, constants)


NewStep = Callable[[frozenset[Atom], GroundAction, frozenset[Atom]], bool]


def _unseen_state(seen: set[frozenset[Atom]], start: frozenset[Atom]) -> NewStep:
    """A step to a state never seen (a way back to where the walk starts is none)."""
    return lambda _, __, after: after not in seen and after != start


def _path_to_novelty(
    simulator: Simulator,
    start: frozenset[Atom],
    is_new: NewStep,
    known: frozenset[str],
    failed_here: _Failures | None = None,
) -> tuple[GroundAction, ...]:
    """Breadth-first, by the actions seen to succeed as the believed domain has them: the
    shortest path whose last step ``is_new`` (state, action, the state it leads to); empty
    when none is near enough. A step that already failed in a state like the one it would
    start from is not taken (ALFRED's goto with the fridge left open failed for a reason
    the learned goto lacks, and the same walk was planned 40 times over)."""
    parents: dict[frozenset[Atom], tuple[frozenset[Atom], GroundAction] | None] = {start: None}
    frontier = [start]
    expanded = checked = 0
    while frontier and expanded < NOVELTY_SEARCH_LIMIT:
        following: list[frozenset[Atom]] = []
        for state in frontier:
            expanded += 1
            for action in simulator.applicable(state):
                if action.name not in known:
                    continue
                if failed_here is not None and failed_here.ruled_out(state, action):
                    continue
                checked += 1
                if checked > NOVELTY_CHECK_LIMIT:
                    return ()
                after = simulator.apply(state, action)
                if is_new(state, action, after):
                    path: list[GroundAction] = [action]
                    node: frozenset[Atom] = state
                    while (link := parents[node]) is not None:
                        node, step = link
                        path.append(step)
                    return tuple(reversed(path))
                if after in parents:
                    continue
                parents[after] = (state, action)
                following.append(after)
        frontier = following
    return ()


_WELL_TYPED: dict[tuple[Domain, tuple[TypedName, ...]], list[GroundAction]] = {}


def _well_typed(skeleton: Domain, problem: Problem) -> list[GroundAction]:
    """Every well-typed ground action; the objects stay the same over a run, so cached
    (keyed by value: skeleton and objects are frozen and hashable)."""
    key = (skeleton, problem.objects)
    found = _WELL_TYPED.get(key)
    if found is None:
        if len(_WELL_TYPED) > 8:
            _WELL_TYPED.clear()
        found = Grounder(skeleton, problem).well_typed()
        _WELL_TYPED[key] = found
    return found


def _groundings(
    all_ground: list[GroundAction], rng: random.Random
) -> dict[str, list[GroundAction]]:
    by_name = _by_name(all_ground)
    return {
        name: rng.sample(items, MAX_GROUNDINGS) if len(items) > MAX_GROUNDINGS else items
        for name, items in by_name.items()
    }


def _group_by_name(all_ground: list[GroundAction]) -> dict[str, list[GroundAction]]:
    grouped: dict[str, list[GroundAction]] = {}
    for g in all_ground:
        grouped.setdefault(g.name, []).append(g)
    return grouped


class _Failures:
    """Where each ground action failed, to tell whether it failed in a state like this one:
    one that agrees with what was seen then (under a partial view the same state looks
    different each time). Where preconditions can read only the action's arguments and the
    skeleton's constants (no quantifier, no derived predicate), only the atoms over those
    count for an action never seen to work (``local_to``; ``known``: the others): a failure
    of Overcooked's ``(left a1 c3 c2)`` stands wherever the cells and the agent are as they
    were, whatever the onions and the other cook are doing. A learned action's failures
    are still compared whole: read locally for every action, logistics and grid lost their
    goals on two seeds of three (the walks among known actions took other turns)."""

    def __init__(
        self,
        transitions: Sequence[Transition],
        tolerance: int = 0,
        local_to: frozenset[str] | None = None,
        known: Collection[str] = frozenset(),
    ) -> None:
        self.tolerance = tolerance  # failures here that still leave an action worth a try
        self.local_to = local_to  # the constants, where preconditions are local; else None
        self.known = frozenset(known)  # actions seen to work: their failures compared whole
        self._by_action: dict[GroundAction, list[Transition]] = {}
        for t in transitions:
            if not t.succeeded:
                self._by_action.setdefault(t.action, []).append(t)
        self._names = {g.name for g in self._by_action}
        self._views: dict[GroundAction, list[tuple[frozenset[Atom], frozenset[Atom]]]] = {}

    def here(self, state: frozenset[Atom], action: GroundAction, whole: bool = False) -> int:
        """How often ``action`` failed in a state that looked like ``state`` (``whole``:
        like it everywhere, not only where its preconditions can read)."""
        failed = self._by_action.get(action)
        if not failed:
            return 0
        if whole or self.local_to is None or action.name in self.known:
            return sum(t.before.looks_like(state) for t in failed)
        allowed = self.local_to | set(action.args)
        views = self._views.get(action)
        if views is None:
            views = [
                (_over(t.before.true_atoms, allowed), _over(t.before.hidden, allowed))
                for t in failed
            ]
            self._views[action] = views
        now = _over(state, allowed)
        return sum((now ^ true) <= hidden for true, hidden in views)

    def ruled_out(self, state: frozenset[Atom], action: GroundAction) -> bool:
        """Not worth trying again here: it failed in a state that looked like this one
        (even a failure that may have been a silent success is unlikely to go otherwise
        at once; its soft clause still leaves the groundings like it open)."""
        return self.here(state, action) > self.tolerance

    def of_schema_here(self, state: frozenset[Atom], name: str) -> int:
        """How many groundings of ``name`` failed in a state that looked like ``state``
        everywhere: whether this very state blocks the action."""
        if name not in self._names:
            return 0
        return sum(1 for g in self._by_action if g.name == name and self.here(state, g, True))


def _over(atoms: frozenset[Atom], allowed: frozenset[str] | set[str]) -> frozenset[Atom]:
    return frozenset(a for a in atoms if all(x in allowed for x in a.args))


# Requirements under which a precondition may read objects other than the action's
# arguments and the constants.
NONLOCAL = frozenset(
    {
        ":adl",
        ":quantified-preconditions",
        ":universal-preconditions",
        ":existential-preconditions",
        ":derived-predicates",
    }
)


def _local_to(context: SamplingContext) -> frozenset[str] | None:
    """The constants where failures may be compared locally: local preconditions, and
    nothing hidden so far (under a mask, the local view of a failure that was a hidden
    success rules out more: masked grid, floortile and miconic-simpleadl lost their
    goals on seed 0)."""
    return local_constants(context.skeleton) if _nothing_hidden(context) else None


def _nothing_hidden(context: SamplingContext) -> bool:
    """Whether no observation so far hid anything."""
    return not any(s.hidden for t in context.transitions for s in (t.before, t.after))


def local_constants(skeleton: Domain) -> frozenset[str] | None:
    """The skeleton's constants where every precondition can read only its action's
    arguments and them; None where the requirements allow more (see ``_Failures``)."""
    if NONLOCAL & set(skeleton.requirements):
        return None
    return frozenset(c.name for c in skeleton.constants)


UNDO_BONUS = 3.0  # log-odds for trying an untried action as the undoing of the last one


def _undo_tries(
    context: SamplingContext,
    hypotheses: dict[str, ActionHypothesis],
    chosen: Sequence[GroundAction],
) -> dict[str, GroundAction]:
    """Per untried action, the grounding that would undo the action just done: a learned
    action's arguments, right after it worked, given to an untried action of the same
    parameter types. Inverse pairs are common (unstack and stack, pick-up and put-down,
    load and unload, board and disembark), and right after one works the other's
    preconditions are what it just made true. A pair already tried so and failed is
    alike in signature only (up then down on the same cells), and is not tried again."""
    if chosen:
        last: GroundAction | None = chosen[-1]  # a learned action the walk applied
    elif context.transitions and context.transitions[-1].succeeded:
        last = context.transitions[-1].action
    else:
        return {}
    if last is None or not (last.name in hypotheses and hypotheses[last.name].known):
        return {}
    types = {a.name: tuple(p.types for p in a.parameters) for a in context.skeleton.actions}
    refuted = {
        (before.action.name, after.action.name)
        for before, after in itertools.pairwise(context.transitions)
        if before.succeeded and not after.succeeded and before.action.args == after.action.args
    }
    return {
        name: GroundAction(name, last.args)
        for name, signature in types.items()
        if name != last.name
        and signature == types.get(last.name)
        and not (name in hypotheses and hypotheses[name].known)
        and (last.name, name) not in refuted
    }


def _schemas(
    context: SamplingContext,
    hypotheses: dict[str, ActionHypothesis],
    trust_confirmed: bool = True,
) -> dict[str, _Schema]:
    failures = [t for t in context.transitions if not t.succeeded]
    recent = _recently_changed(context.transitions)
    classes = object_classes(context.skeleton, context.problem, context.transitions)
    goal = frozenset(
        (part.predicate, part.args)
        for part in conjuncts(context.problem.goal)
        if isinstance(part, Atom)
    )
    if not trust_confirmed:
        hypotheses = {name: replace(h, confirmed=()) for name, h in hypotheses.items()}
    gates: Gates = {}
    fluents = fluent_predicates(context.transitions)
    # Gates matter only to a confirmed unary literal (see gating_kinds), and finding them
    # reads every state seen (20 ms a call after 600 household steps).
    if Capabilities.of(context.skeleton).disjunctive and any(
        lit.positive and len(lit.atom.args) == 1 for h in hypotheses.values() for lit in h.confirmed
    ):
        gates = kind_gates(context.transitions, fluents)
    placed = place_classes(context.skeleton, context.problem.init, classes) if classes else {}
    return {
        action.name: _Schema(
            context.skeleton,
            action,
            hypotheses.get(action.name),
            failures,
            recent,
            _sibling_literals(context.skeleton, action, hypotheses),
            classes,
            goal,
            gates,
            fluents,
            placed.get(action.name, {}),
            context.seed,
        )
        for action in context.skeleton.actions
    }


def _candidates(
    schema: _Schema,
    action: Action,
    groundings: dict[str, list[GroundAction]],
    table: ObjectTable,
    keys: set[_Key],
) -> list[GroundAction]:
    """The sampled groundings of the action, those the beam builds as most satisfied, those
    built along true atoms once it failed often (``CHAINED_AFTER``), and where the places
    named classes, the likeliest under each likely class assignment."""
    candidates = list(groundings.get(action.name, ()))
    sampled = set(candidates)
    built = schema.beam(action, table, keys)
    if schema.failed >= CHAINED_AFTER:
        built += schema.chained(action, table, keys)
    if schema.kinds is not None:
        for allowed in schema.kinds.object_sets(action, table):
            built += schema.likeliest(action, table, keys, allowed)
    return candidates + [g for g in dict.fromkeys(built) if g not in sampled]


def _best_action(
    context: SamplingContext,
    hypotheses: dict[str, ActionHypothesis],
    groundings: dict[str, list[GroundAction]],
    state: frozenset[Atom],
    failed_here: _Failures,
    chosen: list[GroundAction],
    rng: random.Random,
    novel: Callable[[GroundAction], bool] = lambda _: False,
    schemas: Mapping[str, _Schema] | None = None,
    blocking: bool = True,
) -> tuple[GroundAction, bool, int, float | None] | None:
    """The most informative action here, whether its outcome is predictable, its tier and,
    for an untried action, its log-chance of working (without the bonuses that rank it).
    ``blocking``: a schema two of whose groundings failed here ranks below the known
    actions' believed-applicable groundings (untried groundings, and tests of a known
    action's unconfirmed literals)."""
    best: tuple[tuple[int, float], float, GroundAction, bool] | None = None
    schemas = schemas or _schemas(context, hypotheses)
    keys = _state_keys(state)
    table = ObjectTable(context.skeleton, context.problem)
    undo = _undo_tries(context, hypotheses, chosen)
    for action in context.skeleton.actions:
        schema = schemas[action.name]
        candidates = _candidates(schema, action, groundings, table, keys)
        if action.name in undo and undo[action.name] not in candidates:
            candidates.append(undo[action.name])
        # An action that already failed twice here is likely blocked by something this
        # state lacks: first change the state with what is known.
        blocked = blocking and failed_here.of_schema_here(state, action.name) >= 2
        for g in candidates:
            if g in chosen or failed_here.ruled_out(state, g):
                continue
            scored = schema.score(g, keys)
            if scored is None:
                continue
            score, predictable = scored
            if blocked and score[0] != TIER_KNOWN:
                score = (TIER_BLOCKED, score[1])
            elif score[0] == TIER_UNKNOWN and undo.get(action.name) == g:
                score = (TIER_UNKNOWN, score[1] + UNDO_BONUS)
            elif score[0] == TIER_KNOWN and predictable and novel(g):
                score = (TIER_KNOWN, score[1] + NOVELTY_BONUS)
            key = (score, rng.random(), g, predictable)
            if best is None or key[:2] > best[:2]:
                best = key
    if best is None:
        return None
    g, tier = best[2], best[0][0]
    chance = schemas[g.name].log_chance(g, keys) if tier == TIER_UNKNOWN else None
    return g, best[3], tier, chance


class _Schema:
    """One action's literals, compiled once, to score many of its groundings quickly."""

    def __init__(
        self,
        domain: Domain,
        action: Action,
        hypothesis: ActionHypothesis | None,
        failures: list[Transition],
        recent: frozenset[str],
        siblings: frozenset[Literal] = frozenset(),
        classes: ObjectClasses | None = None,
        goal: frozenset[_Key] = frozenset(),
        gates: Gates | None = None,
        fluents: frozenset[str] | None = None,
        placed: Mapping[str, str] | None = None,
        seed: int = 0,
    ) -> None:
        self.hypothesis = hypothesis
        self.seed = seed
        self.recent = recent
        self.kinds: KindModel | None = None  # where the places named classes (places.py)
        # What the names say the action makes, where the goal asks for it (see names.py).
        self.goal = goal
        self.goal_slots = [
            (predicate, positions)
            for predicate, positions in result_slots(domain, action)
            if any(key[0] == predicate for key in goal)
        ]
        candidates = candidate_literals(domain, action, negative=False, equality=False)
        own = [f for f in failures if f.action.name == action.name]
        self.failed = len(own)
        # Positive literals only: an action that changed nothing may have succeeded with no
        # effect to show (a lift stopping where nobody waits), and "it needed (not p)" read
        # from such a no-op would prune the very groundings that work.
        # A failure that may have been a success with nothing to show (effects over a
        # repeated object cancel; the change was hidden) only makes its clause likely.
        doubtful = [f for f in own if may_be_silent_success(f)]
        certain = [f for f in own if not may_be_silent_success(f)]
        hard = _minimal(_failure_clauses(action, candidates, certain))
        soft = [
            c
            for c in _minimal(_failure_clauses(action, candidates, doubtful))
            if not any(set(h) <= set(c) for h in hard)
        ]
        clauses = hard + soft
        self.clauses = [_compile(action, clause) for clause in clauses]
        self.known = hypothesis is not None and hypothesis.known
        literals = list(hypothesis.kept) if hypothesis is not None and self.known else candidates
        self.literals = literals
        self.compiled = _compile(action, literals)
        index = {p.name: i for i, p in enumerate(action.parameters)}
        self.last_position = [
            max((index[a] for a in lit.atom.args if a in index), default=-1) for lit in literals
        ]
        # The prior of an action never seen to succeed (see ``score``): each candidate
        # literal is a precondition with a small chance, more when the predicate is named
        # like its parameter; every failure says one of the literals false then was one.
        placed, initials = _classes_named(domain, action, classes, placed or {})
        signed = signature_named(domain, action, classes.names if classes else frozenset())
        capabilities = named_capabilities(domain, action)
        prior = [
            NAMED_PRIOR
            if lit in siblings or lit in capabilities
            else INITIAL_PRIOR
            if lit in initials
            else SIGNATURE_PRIOR
            if lit in signed
            else _prior(lit, len(literals), len(action.parameters), action)
            for lit in literals
        ]
        if classes is not None and not self.known:
            self.kinds = _read_classes(
                action, classes, literals, prior, initials | siblings, placed, certain, doubtful
            )
        self.prior = prior
        self.absent = [math.log1p(-p) for p in prior]
        position = {lit: i for i, lit in enumerate(literals)}
        self.clause_index = (
            []
            if self.known
            else [([position[lit] for lit in c], i >= len(hard)) for i, c in enumerate(clauses)]
        )
        self.clauses_of: list[list[int]] = [[] for _ in literals]
        for c, (members, _) in enumerate(self.clause_index):
            for i in members:
                self.clauses_of[i].append(c)
        self.total_absent = sum(self.absent)
        self.reader = _TrueLiterals(action, literals, self.compiled)
        posterior = list(prior)
        for members, is_soft in self.clause_index:
            satisfied = _clause_chance(sum(self.absent[i] for i in members), is_soft)
            for i in members:
                posterior[i] = max(posterior[i], min(MAX_POSTERIOR, prior[i] / satisfied))
        self.posterior = posterior
        # Beam search ranks partial groundings by the posterior cost of their false literals.
        # (For a known action: groundings where its kept literals hold.)
        self.weights = [0.0 for _ in literals]
        self.penalties = [1.0 if self.known else -math.log1p(-p) for p in posterior]
        confirmed = set(hypothesis.confirmed) if hypothesis is not None else set()
        self.confirmed = [lit in confirmed for lit in literals]
        # The parameter a kind literal is about ((heatable ?o), (receptacletype ?r fridgetype):
        # a predicate never seen to change, over one parameter), else None. A test counts an
        # object of another kind once, whatever number of its kind literals are false: a
        # knife picked up where only apples were is one question, not four.
        self.kind_of: list[int | None] = [
            _kind_parameter(lit, index, fluents) if self.known else None for lit in literals
        ]
        # The kinds that gate each confirmed literal (see optimism.kind_gates): a failure
        # confirmed (opened ?r) where (openable ?r) held, so where the kind is false too the
        # literal may not be needed at all, as in (or (not (openable ?r)) (opened ?r)).
        self.gating = [
            frozenset(position[k] for k in gating_kinds(lit, literals, gates or {}))
            if self.confirmed[i]
            else frozenset()
            for i, lit in enumerate(literals)
        ]

    def approach(
        self,
        g: GroundAction,
        keys: set[_Key],
        can_add: Callable[[_Key], bool],
        clash: Callable[[_Key, _Key], bool] = lambda a, b: False,
    ) -> tuple[float, frozenset[Atom]] | None:
        """For an action never seen to succeed: the atoms to make true first so that ``g``
        may work, and the log-chance it then works, less a cost per atom. The atoms: each
        likely literal (named, lent), one literal per failure clause that holds nowhere
        now, then each literal likely enough to be worth the way; all such as a learned
        action can add (``can_add``), none that ``clash`` (never seen together) with one
        chosen before.
        A literal true now that clashes with a chosen one counts as false then. None when
        nothing need change, or a needed atom is out of reach."""
        if self.known:
            return None
        args = g.args
        held = [key(args) for key, _ in self.compiled]
        values = [
            (k in keys) == positive for k, (_, positive) in zip(held, self.compiled, strict=True)
        ]
        goal: list[int] = []

        def open_(i: int) -> bool:
            """Reachable, false now, and compatible with what is chosen."""
            return (
                self.compiled[i][1]
                and not values[i]
                and can_add(held[i])
                and not any(clash(held[i], held[j]) for j in goal)
            )

        for i, p in enumerate(self.prior):
            if p >= NAMED_PRIOR and not values[i]:
                if not open_(i):
                    return None  # a likely precondition the learned actions cannot make
                goal.append(i)
        dead = [
            members
            for members, is_soft in self.clause_index
            if not is_soft and not any(values[i] or i in goal for i in members)
        ]
        while dead:
            # The reachable literal that revives the most clauses, the likelier first.
            count: dict[int, int] = {}
            for members in dead:
                for i in members:
                    if open_(i):
                        count[i] = count.get(i, 0) + 1
            if not count:
                return None
            pick = max(count, key=lambda i: (count[i], self.prior[i], -i))
            goal.append(pick)
            dead = [m for m in dead if pick not in m]
        # Worth the way: a literal whose making raises the chance more than the way costs.
        for i in sorted(range(len(held)), key=lambda i: -self.posterior[i]):
            if -math.log1p(-self.posterior[i]) <= APPROACH_COST:
                break
            if i not in goal and open_(i):
                goal.append(i)
        if not goal:
            return None
        chosen = set(goal)
        after = [
            i in chosen or (v and not any(clash(held[i], held[j]) for j in goal))
            for i, v in enumerate(values)
        ]
        logp = sum(a for a, v in zip(self.absent, after, strict=True) if not v)
        for members, is_soft in self.clause_index:
            alive = sum(self.absent[i] for i in members if after[i])
            if alive == 0.0 and not is_soft:
                return None  # what the way undoes leaves a failure's clause dead
            logp += math.log(_clause_chance(alive, is_soft))
        atoms = frozenset(Atom(held[i][0], held[i][1]) for i in goal)
        repeated = 0.0 if len(set(args)) == len(args) else REPEATED_PENALTY
        return logp - APPROACH_COST * len(goal) - repeated, atoms

    def beam(
        self,
        action: Action,
        table: ObjectTable,
        keys: set[_Key],
        width: int = BEAM_WIDTH,
        allowed: Sequence[Collection[str]] | None = None,
    ) -> list[GroundAction]:
        """The groundings whose literals look most satisfied, built one parameter at a time
        (a literal counts once all its parameters are bound): random sampling rarely hits
        the few bindings that relate the right objects in a large untyped problem."""
        params = action.parameters
        beams: list[tuple[float, tuple[str, ...]]] = [(0.0, ())]
        by_arity = self._by_last_parameter(len(params))
        for position, param in enumerate(params):
            grown: list[tuple[float, tuple[str, ...]]] = []
            for score, partial in beams:
                for obj in table.of_types(param.types):
                    if obj in partial or (allowed is not None and obj not in allowed[position]):
                        continue
                    args = (*partial, obj)
                    gain = 0.0
                    for (key, positive), w, p in by_arity[position]:
                        gain += w if (key(args) in keys) == positive else -p
                    grown.append((score + gain, args))
            grown.sort(key=lambda item: -item[0])
            beams = grown[:width]
        return [GroundAction(action.name, args) for _, args in beams]

    def chained(
        self,
        action: Action,
        table: ObjectTable,
        keys: set[_Key],
        samples: int = CHAINED_SAMPLES,
    ) -> list[GroundAction]:
        """For an action never seen to work, groundings built along true atoms: a literal
        over a parameter bound already (any literal, at first) takes the objects of a true
        atom of its predicate that fits, at random, until every parameter is bound (the
        rest at random). A beam judges a partial grounding by its literals alone and cuts
        it before the relation that would single it out is bound: sokoban's one push of a
        stone into a clear cell was never built in 200 steps, its (move-dir ?from ?to ?dir)
        read last."""
        if self.known:
            return []
        params = action.parameters
        index = {p.name: i for i, p in enumerate(params)}
        allowed = [frozenset(table.of_types(p.types)) for p in params]
        atoms, digest = _atoms_by_argument(keys)
        relations = [
            (lit.atom.predicate, tuple(index.get(a, a) for a in lit.atom.args))
            for lit in self.literals
            if lit.positive
            and not lit.equality
            and (lit.atom.predicate, -1, "") in atoms
            and any(a in index for a in lit.atom.args)
        ]
        over: dict[int, list[int]] = {i: [] for i in range(len(params))}
        for r, (_, slots) in enumerate(relations):
            for slot in {s for s in slots if isinstance(s, int)}:
                over[slot].append(r)
        # Seeded by the loop's seed and the state: the same groundings in the same case.
        rng = random.Random(f"{action.name}/{self.seed}/{digest}")
        out: dict[tuple[str, ...], None] = {}
        for _ in range(samples if relations else 0):
            bound: dict[int, str] = {}
            drawn = [False] * len(relations)
            linked: list[int] = []  # the relations over a parameter bound already
            rest = list(range(len(relations)))
            while len(bound) < len(params):
                pick = _draw(linked, drawn, rng)
                pick = _draw(rest, drawn, rng) if pick is None else pick
                if pick is None:
                    break
                predicate, slots = relations[pick]
                known = [
                    (k, bound[s]) for k, s in enumerate(slots) if isinstance(s, int) and s in bound
                ]
                if len(known) == len({s for s in slots if isinstance(s, int)}):
                    continue  # binds nothing new
                pool = min(
                    (atoms.get((predicate, k, obj), ()) for k, obj in known),
                    key=len,
                    default=atoms[(predicate, -1, "")],
                )
                taken = set(bound.values())
                fits = [args for args in pool if _fits(args, slots, bound, taken, allowed)]
                if fits:
                    for place, obj in zip(slots, rng.choice(fits), strict=True):
                        if isinstance(place, int) and place not in bound:
                            bound[place] = obj
                            linked += over[place]
            used = set(bound.values())
            for i in range(len(params)):
                if i not in bound:
                    free = sorted(allowed[i] - used) or sorted(allowed[i])
                    if not free:
                        break
                    bound[i] = rng.choice(free)
                    used.add(bound[i])
            if len(bound) == len(params):
                out[tuple(bound[i] for i in range(len(params)))] = None
        return [GroundAction(action.name, args) for args in out]

    def likeliest(
        self,
        action: Action,
        table: ObjectTable,
        keys: set[_Key],
        allowed: Sequence[Collection[str]],
    ) -> list[GroundAction]:
        """The groundings over ``allowed`` objects likeliest to work, each judged whole
        (every failure's clause too) when there are few enough, else as the beam builds
        them: a beam ranks partial groundings by their literals alone, so after a few
        failures every grounding it keeps may be one those failures rule out."""
        if math.prod(len(objs) for objs in allowed) > ENUMERATED_GROUNDINGS:
            return self.beam(action, table, keys, allowed=allowed)
        scored = []
        for args in itertools.product(*(sorted(objs) for objs in allowed)):
            if len(set(args)) < len(args):
                continue
            g = GroundAction(action.name, args)
            logp = self.log_chance(g, keys)
            if logp is not None:
                scored.append((-logp, args, g))
        scored.sort(key=itemgetter(0, 1))
        return [g for _, _, g in scored[:BEAM_WIDTH]]

    def _by_last_parameter(self, n: int) -> list[list[tuple[_Compiled, float, float]]]:
        """Literals grouped by the last parameter position they read (-1: none, at 0)."""
        groups: list[list[tuple[_Compiled, float, float]]] = [[] for _ in range(max(n, 1))]
        for c, w, p, last in zip(
            self.compiled, self.weights, self.penalties, self.last_position, strict=True
        ):
            groups[max(last, 0)].append((c, w, p))
        return groups

    def goal_bonus(self, g: GroundAction, keys: set[_Key]) -> float:
        """For an untried action whose name says it makes an unmet goal atom under ``g``
        (coolobject's iscool for the apple the goal wants cool): a reason to try it first."""
        for predicate, positions in self.goal_slots:
            key = (predicate, tuple(g.args[i] for i in positions))
            if key in self.goal and key not in keys:
                return GOAL_BONUS
        return 0.0

    def log_chance(self, g: GroundAction, keys: set[_Key]) -> float | None:
        """For an action never seen to succeed: log P(``g`` works here), literals
        independent a priori (no false literal is a precondition, and each failure's clause
        keeps one true literal), less a penalty for a repeated object; None when an earlier
        failure's clause is all false here. A probability, not a score: a try here and a
        try at the end of a way are compared by it."""
        args = g.args
        # Summed over the few true literals (sorted: the same pattern, the same sum).
        true = sorted(self.reader.true_in(args, keys))
        logp = self.total_absent - sum(self.absent[i] for i in true)
        # Each clause's true literals summed in the order of ``true``, through the clauses
        # each literal is in (a clause holds a few of hundreds of literals).
        alive = [0.0] * len(self.clause_index)
        for i in true:
            for c in self.clauses_of[i]:
                alive[c] += self.absent[i]
        for (_, is_soft), held in zip(self.clause_index, alive, strict=True):
            if held == 0.0 and not is_soft:
                return None  # every literal false at an earlier failure is still false
            logp += math.log(_clause_chance(held, is_soft))
        return logp - (0.0 if len(set(args)) == len(args) else REPEATED_PENALTY)

    def score(
        self, g: GroundAction, keys: set[tuple[str, tuple[str, ...]]]
    ) -> tuple[tuple[int, float], bool] | None:
        args = g.args
        repeated = 0.0 if len(set(args)) == len(args) else REPEATED_PENALTY
        if not self.known:
            logp = self.log_chance(g, keys)
            if logp is None:
                return None
            # Actions tend to chain on the objects the last action just changed.
            focus = RECENT_BONUS * len(self.recent.intersection(args))
            return (TIER_UNKNOWN, logp + focus + self.goal_bonus(g, keys)), False
        values = [(key(args) in keys) == positive for key, positive in self.compiled]
        false = [i for i, v in enumerate(values) if not v]
        assert self.hypothesis is not None
        if not false:
            return (TIER_KNOWN, 2.0 / (1 + self.hypothesis.successes) - repeated), True
        if self._questions(false) > 3 or any(
            self.confirmed[i] and self.gating[i].isdisjoint(false) for i in false
        ):
            return None
        return (TIER_TEST, -float(len(false)) - repeated), False

    def _questions(self, false: list[int]) -> int:
        """What a test asks: each false literal, but the false kind literals of one
        parameter together (see ``kind_of``)."""
        kinds = {self.kind_of[i] for i in false if self.kind_of[i] is not None}
        return sum(1 for i in false if self.kind_of[i] is None) + len(kinds)


def _draw(pool: list[int], drawn: list[bool], rng: random.Random) -> int | None:
    """A random index of ``pool`` not drawn before, marked drawn (and taken out of the
    pool, with those drawn before); None when none is left."""
    while pool:
        k = rng.randrange(len(pool))
        pool[k], pool[-1] = pool[-1], pool[k]
        r = pool.pop()
        if not drawn[r]:
            drawn[r] = True
            return r
    return None


def _index_by_argument(
    keys: set[_Key],
) -> tuple[dict[tuple[str, int, str], list[tuple[str, ...]]], int]:
    """A state's atoms by predicate (at ``(p, -1, "")``) and by predicate, position and
    object, in a fixed order; and a digest of the state, to seed by."""
    ordered = sorted(keys)
    index: dict[tuple[str, int, str], list[tuple[str, ...]]] = {}
    for predicate, args in ordered:
        index.setdefault((predicate, -1, ""), []).append(args)
        for k, obj in enumerate(args):
            index.setdefault((predicate, k, obj), []).append(args)
    return index, zlib.crc32(repr(ordered).encode())


def _fits(
    args: tuple[str, ...],
    slots: tuple[int | str, ...],
    bound: Mapping[int, str],
    taken: Collection[str],
    allowed: Sequence[frozenset[str]],
) -> bool:
    """Whether a true atom's ``args`` can bind a literal's ``slots`` (parameter positions,
    or constants) given what is ``bound`` (``taken``: its objects, passed in since one pick
    judges a whole pool of atoms): each bound one the same object, each new one an object
    of its type not bound elsewhere, a constant itself."""
    new: dict[int, str] = {}
    for s, obj in zip(slots, args, strict=True):
        if isinstance(s, str):
            if obj != s:
                return False
        elif s in bound:
            if bound[s] != obj:
                return False
        elif new.setdefault(s, obj) != obj or obj not in allowed[s] or obj in taken:
            return False
    return len(set(new.values())) == len(new)


def _classes_named(
    domain: Domain, action: Action, classes: ObjectClasses | None, placed: Mapping[str, str]
) -> tuple[dict[str, str], frozenset[Literal]]:
    """The parameters' classes the places say (places.py) where no name says one, and the
    class tests that names or places make likely: a parameter's class as the places named
    like it say, else as its initial does, unless the places gave that class to a
    parameter named otherwise (nomystery's drive takes locations as ?n1 and ?n2, so its
    ?l1 is no location)."""
    kept = {
        param: c
        for param, c in placed.items()
        if classes is None
        or not any(_name_prior(Literal(Atom(u, (param,)))) for u in classes.names)
    }
    claimed = {(c, stem(param)) for param, c in kept.items()}
    initials = frozenset(
        lit
        for lit in _initial_named(domain, action)
        if lit.atom.args[0] not in kept
        and not any(c == lit.atom.predicate and s != stem(lit.atom.args[0]) for c, s in claimed)
    )
    return kept, initials | {Literal(Atom(c, (param,))) for param, c in kept.items()}


def _read_classes(
    action: Action,
    classes: ObjectClasses,
    literals: Sequence[Literal],
    prior: list[float],
    named_literals: frozenset[Literal],
    placed: Mapping[str, str],
    certain: Sequence[Transition],
    doubtful: Sequence[Transition],
) -> KindModel | None:
    """In an untyped skeleton the class tests are one per parameter, not independent
    literals (depots' ?x ?y ?z ?p): their priors, in ``prior``, become each parameter's
    chance of each class given the failures. Where a name says a parameter's class, the
    name is the better prior and stays it. Where the places named some parameters'
    classes, the others' are read from failures too (nomystery's ?l1 ?l2), and the
    likeliest assignments say which groundings to judge (the model returned); where only
    names spoke,
    the other tests stay independent literals (grid and driverlog learn slower otherwise:
    see bench/results/induction-places.md)."""
    index = {p.name: i for i, p in enumerate(action.parameters)}
    tests = [i for i, lit in enumerate(literals) if _is_class_test(lit, classes, index)]
    named: dict[int, dict[str, float]] = {}
    for i in tests:
        lit = literals[i]
        if lit in named_literals or _name_prior(lit):
            named[index[lit.atom.args[0]]] = {lit.atom.predicate: prior[i], NO_CLASS: 1 - prior[i]}
    spoke = bool(placed)
    likely = [
        (lit, p)
        for i, (lit, p) in enumerate(zip(literals, prior, strict=True))
        if p >= SIGNATURE_PRIOR and i not in tests
    ]

    def rest_held(failure: Transition) -> float:
        """A likely relation false at the failure explains it without the classes."""
        where = binding(action, failure.action)
        return REST_HELD * math.prod(
            1 - p
            for lit, p in likely
            if literal_value(lit, where, failure.before.true_atoms, frozenset()) is False
        )

    tied = twins(action) if spoke else ()
    marginals = class_marginals(
        action, classes, certain, doubtful, named, tied, rest_held if spoke else None
    )
    for i in tests if spoke or not named else ():
        slot = index[literals[i].atom.args[0]]
        if slot not in named:
            chance = marginals[slot][literals[i].atom.predicate]
            prior[i] = min(MAX_CLASS_PRIOR, max(MIN_CLASS_PRIOR, chance))
    if not spoke:
        return None
    return KindModel(classes, [named.get(i) or m for i, m in enumerate(marginals)], tied, named)


def _kind_parameter(
    literal: Literal, index: Mapping[str, int], fluents: frozenset[str] | None
) -> int | None:
    if fluents is None or literal.equality or literal.atom.predicate in fluents:
        return None
    params = {index[a] for a in literal.atom.args if a in index}
    return params.pop() if len(params) == 1 else None


# Exploration order: an action never seen to succeed, then a test of unconfirmed
# precondition literals, then more data on an action believed applicable.
TIER_UNKNOWN, TIER_TEST, TIER_KNOWN, TIER_BLOCKED = 2, 1, 0, -1
PRECONDITIONS_PER_PARAMETER = 1.5  # the expected size of a precondition, per parameter
MAX_PRIOR, MAX_POSTERIOR = 0.3, 0.95
NAMED_PRIOR = 0.7  # a unary atom named like its parameter, as (truck ?truck)
RECENT_BONUS = 0.5
GOAL_BONUS = 2.0  # log-odds for an untried action named as making an unmet goal atom
REPEATED_PENALTY = 5.0  # a grounding naming one object twice (rarely what an action needs)
APPROACH_COST = 0.25  # per atom to make true before an untried action (a longer way there)
NOVELTY_BONUS = 1.0  # a known action believed to reach a state never seen (over 2/(1+n))


SILENT_SUCCESS = 0.2  # the chance a doubtful failure was a success that showed nothing


def _clause_chance(alive: float, soft: bool) -> float:
    """The chance a failure's cause is among the clause literals that hold now (``alive``:
    the sum of their log-chances of not being preconditions); a doubtful failure may have
    had no cause at all."""
    chance = -math.expm1(alive)
    return SILENT_SUCCESS + (1 - SILENT_SUCCESS) * chance if soft else chance


def _prior(
    literal: Literal, n_literals: int, n_parameters: int, action: Action | None = None
) -> float:
    """The prior chance that a candidate literal is a precondition of an unknown action."""
    if _name_prior(literal) or (action is not None and _action_named(literal, action)):
        return NAMED_PRIOR
    expected = PRECONDITIONS_PER_PARAMETER * max(n_parameters, 1)
    return min(MAX_PRIOR, expected / max(n_literals, 1))


NAME_BONUS = 4.0


def _name_prior(literal: Literal) -> float:
    """The skeleton's parameter names carry meaning (``?truck``, ``?loc``), as they do for an
    LLM: a unary atom whose predicate is named like its parameter (``(truck ?truck)``,
    ``(location ?loc)``) is likely the parameter's type test, so likely a precondition."""
    if not literal.positive or len(literal.atom.args) != 1:
        return 0.0
    predicate = stem(literal.atom.predicate)
    if len(predicate) < 3:
        return 0.0
    for param in _parameter_stems(literal.atom.args[0]):
        if len(param) >= 3 and (predicate.startswith(param) or param.startswith(predicate)):
            return NAME_BONUS
    return 0.0


def _parameter_stems(name: str) -> tuple[str, ...]:
    """A parameter's name as a whole and, when it has several words, its first
    (``?loc-from``: the location it leaves from, as in logistics' and driverlog's
    drive-truck)."""
    words = [w for w in name_words(name) if stem(w)]
    return (stem(name), stem(words[0])) if len(words) > 1 else (stem(name),)


INITIAL_PRIOR = 0.5  # a one-letter parameter and the one class named from that letter


def _initial_named(domain: Domain, action: Action) -> frozenset[Literal]:
    """A parameter named by one letter, as ``?s``, ``?d_new`` or ``?c1``, is often named
    after its type's initial (satellite's ?s, ?d, ?i, ?m; zenotravel's ?p, ?a, ?c): the
    unary atom over it is a likely type test when exactly one unary predicate starts with
    that letter. (Only single letters: ``?to`` in npuzzle is no tile.)"""
    if not is_untyped(domain):
        return frozenset()  # declared types say more than names
    unary = [p.name for p in domain.predicates if len(p.parameters) == 1]
    out = set()
    for parameter in action.parameters:
        head = re.split(r"[^a-z]", parameter.name.lstrip("?").lower(), maxsplit=1)[0]
        if len(head) != 1:
            continue
        named = [u for u in unary if u.lower().startswith(head)]
        if len(named) == 1:
            out.add(Literal(Atom(named[0], (parameter.name,))))
    return frozenset(out)


def _is_class_test(literal: Literal, classes: ObjectClasses, index_of: Mapping[str, int]) -> bool:
    atom = literal.atom
    return (
        literal.positive
        and len(atom.args) == 1
        and atom.args[0] in index_of
        and atom.predicate in classes.names
    )


def _sibling_literals(
    domain: Domain, action: Action, hypotheses: dict[str, ActionHypothesis]
) -> frozenset[Literal]:
    """The precondition literals of known actions with the same parameter types, renamed by
    position: actions alike in signature (up, down, left, right) tend to need alike facts.
    A relation named like the known action itself is left out: it is that action's own, as
    (up ?from ?to) is up's. So is a fact the known action deletes for good: the action alike
    may well be its inverse, which needs what the first one makes (unload needs the load in
    the truck, not the load at the place), unless the names say another kind of the same
    action (``names.same_verb``: serve_sandwich_no_gluten needs the sandwich on the tray, as
    serve_sandwich does, which takes it off); a fact that moves between parameters, as
    (agent-at ?from) to (agent-at ?to), is lent. Only literals over parameters named alike
    in both are lent: in an untyped skeleton the names are the types (board-truck's
    ?driver is not load-truck's ?obj). The same parameters in another order are alike too,
    matched by name and type: ALFRED's HeatObject(?a ?l ?r ?o) and PutObject(?a ?l ?o ?r)."""
    out: set[Literal] = set()
    for other in domain.actions:
        h = hypotheses.get(other.name)
        if other.name == action.name or h is None or not h.known:
            continue
        rename = _alike_parameters(other, action)
        if rename is None:
            continue
        own = {p.name for p in other.parameters}
        chosen = {str(f) for f in h.precondition}
        deleted, moved = _consumed(h.effect)
        kind = same_verb(other.name, action.name)  # another kind of it, not its inverse
        for lit in h.kept:
            if str(lit.formula()) not in chosen or not lit.positive or _action_named(lit, other):
                continue
            if lit.atom in deleted and lit.atom.predicate not in moved and not kind:
                continue
            if any(a in own and a not in rename for a in lit.atom.args):
                continue  # about a parameter the other action names otherwise: not alike
            args = tuple(rename.get(a, a) for a in lit.atom.args)
            out.add(Literal(Atom(lit.atom.predicate, args)))
    return frozenset(out)


def _alike_parameters(other: Action, action: Action) -> dict[str, str] | None:
    """``other``'s parameters renamed to ``action``'s: by position where the types agree in
    order (the names must agree too), else by name where both have the same parameters,
    name and type, in another order; None when the signatures differ."""
    if tuple(p.types for p in other.parameters) == tuple(p.types for p in action.parameters):
        pairs = zip(other.parameters, action.parameters, strict=True)
        return {p.name: q.name for p, q in pairs if stem(p.name) == stem(q.name)}
    signature = sorted((stem(p.name), p.types) for p in action.parameters)
    if sorted((stem(p.name), p.types) for p in other.parameters) != signature:
        return None
    if len({name for name, _ in signature}) != len(signature):
        return None  # two parameters named alike: which is which is not clear
    by_name = {stem(q.name): q.name for q in action.parameters}
    return {p.name: by_name[stem(p.name)] for p in other.parameters}


def _consumed(effects: Sequence[Effect]) -> tuple[frozenset[Atom], frozenset[str]]:
    """The atoms an effect deletes unconditionally, and the predicates of those it deletes
    and adds over other arguments (a fact that moves)."""
    leaves = effect_leaves(AndEffect(tuple(effects)), conditional=False)
    deleted = {e.atom for e in leaves if isinstance(e, Delete)}
    added = {e.atom for e in leaves if isinstance(e, Add)}
    moved = {a.predicate for a in deleted} & {a.predicate for a in added - deleted}
    return frozenset(deleted), frozenset(moved)


SIGNATURE_PRIOR = 0.5  # a relation over parameters named as the predicate names its own


def _action_named(literal: Literal, action: Action) -> bool:
    """A relation named like the action over all its parameters in order, as ``(up ?from
    ?to)`` for ``up(?from ?to)``: the skeleton names the relation the action needs, as an
    LLM would read it."""
    params = tuple(p.name for p in action.parameters)
    return (
        literal.positive
        and not literal.equality
        and len(params) >= 2
        and literal.atom.args == params
        and len(stem(action.name)) >= 2
        and stem(literal.atom.predicate) == stem(action.name)
    )


def _recently_changed(transitions: Sequence[Transition]) -> frozenset[str]:
    """The objects in the atoms the last successful action changed."""
    for t in reversed(transitions):
        if t.succeeded:
            changed = t.before.true_atoms ^ t.after.true_atoms
            return frozenset(arg for atom in changed for arg in atom.args)
    return frozenset()


# Scoring evaluates many literals on many groundings: literals are compiled to a predicate
# and argument positions, and the state to plain tuples, which hash much faster than atoms.
_Key = tuple[str, tuple[str, ...]]
_Compiled = tuple[Callable[[tuple[str, ...]], _Key], bool]
_In = TypeVar("_In")
_Out = TypeVar("_Out")


def _key_function(predicate: str, spec: tuple[int | str, ...]) -> Callable[[tuple[str, ...]], _Key]:
    if all(isinstance(i, int) for i in spec):
        if len(spec) >= 2:
            pick = itemgetter(*spec)
            return lambda args: (predicate, pick(args))
        if len(spec) == 1:
            i = int(spec[0])
            return lambda args: (predicate, (args[i],))
        return lambda args: (predicate, ())
    if len(spec) == 2:  # a parameter and a constant, as (objecttype ?o knifetype)
        first, second = spec
        if isinstance(first, int):
            return lambda args: (predicate, (args[first], second))  # type: ignore[return-value]
        if isinstance(second, int):
            return lambda args: (predicate, (first, args[second]))
    return lambda args: (predicate, tuple(args[i] if isinstance(i, int) else i for i in spec))


def _compile(action: Action, literals: list[Literal]) -> list[_Compiled]:
    """Each literal as a function from a grounding's arguments to the state key it reads;
    an equality literal reads the key ("=", (a, b)), true exactly when a equals b."""
    index = {p.name: i for i, p in enumerate(action.parameters)}
    out: list[_Compiled] = []
    for lit in literals:
        spec = tuple(index.get(a, a) for a in lit.atom.args)
        if lit.equality:
            out.append((_equality_key(spec), lit.positive))
        else:
            out.append((_key_function(lit.atom.predicate, spec), lit.positive))
    return out


_SAME = ("=", ("same",))
_DIFFERENT = ("=", ("different",))


def _equality_key(spec: tuple[int | str, ...]) -> Callable[[tuple[str, ...]], _Key]:
    terms = _key_function("=", spec)

    def key(args: tuple[str, ...]) -> _Key:
        left, right = terms(args)[1]
        return _SAME if left == right else _DIFFERENT

    return key


class _TrueLiterals:
    """Which of an action's positive literals hold for a grounding, found from the state's
    atoms about the grounding's objects rather than by testing every literal: an untried
    action has hundreds of candidate literals (alfred: a second per exploration step spent
    building their keys), of which a grounding makes a few dozen true."""

    def __init__(
        self, action: Action, literals: Sequence[Literal], compiled: list[_Compiled]
    ) -> None:
        index = {p.name: i for i, p in enumerate(action.parameters)}
        self.at: dict[tuple[str, tuple[int | str, ...]], int] = {}
        self.ground: list[tuple[int, _Key]] = []  # literals over constants only
        self.exact = all(lit.positive and not lit.equality for lit in literals)
        self.compiled = compiled
        for i, lit in enumerate(literals):
            spec = tuple(index.get(a, a) for a in lit.atom.args)
            if any(isinstance(x, int) for x in spec):
                self.at.setdefault((lit.atom.predicate, spec), i)
            else:
                self.ground.append((i, (lit.atom.predicate, lit.atom.args)))
        # What a state atom must share with some literal to be worth matching: most atoms
        # about a grounding's objects relate them to objects outside it (every object at a
        # location), and no literal reads those.
        self.predicates = frozenset(predicate for predicate, _ in self.at)
        self.constants = frozenset(x for _, spec in self.at for x in spec if isinstance(x, str))

    def true_in(self, args: tuple[str, ...], keys: set[_Key]) -> set[int]:
        if not self.exact:  # negative or equality literals: test each
            return {
                i
                for i, (key, positive) in enumerate(self.compiled)
                if (key(args) in keys) == positive
            }
        found = {i for i, key in self.ground if key in keys}
        where: dict[str, list[int | str]] = {}
        for j, a in enumerate(args):
            where.setdefault(a, []).append(j)
        by_object = _by_object(keys)
        predicates, constants = self.predicates, self.constants
        for obj in where:
            for predicate, atom_args in by_object.get(obj, ()):
                if predicate not in predicates:
                    continue
                options: list[Sequence[int | str]] = []
                for x in atom_args:
                    slots = where.get(x)
                    if slots is None:
                        if x not in constants:
                            break  # an object outside the grounding: no literal names it
                        options.append((x,))
                    else:
                        options.append([*slots, x] if x in constants else slots)
                else:
                    for spec in itertools.product(*options):
                        i = self.at.get((predicate, spec))
                        if i is not None:
                            found.add(i)
        return found


def _index_by_object(keys: set[_Key]) -> dict[str, list[_Key]]:
    """The state's atoms (as keys) about each object."""
    index: dict[str, list[_Key]] = {}
    for key in keys:
        for obj in set(key[1]):
            index.setdefault(obj, []).append(key)
    return index


def _keys_of(state: frozenset[Atom]) -> set[_Key]:
    return {(a.predicate, a.args) for a in state} | {_SAME}


class _LastOnly(Generic[_In, _Out]):
    """``compute`` remembered for the last argument, by identity: the explorer asks about
    the same state (or grounding list) many times in a row, and each answer is costly."""

    def __init__(self, compute: Callable[[_In], _Out]) -> None:
        self.compute = compute
        self.last: tuple[_In, _Out] | None = None

    def __call__(self, arg: _In) -> _Out:
        if self.last is None or self.last[0] is not arg:
            self.last = (arg, self.compute(arg))
        return self.last[1]


_state_keys = _LastOnly(_keys_of)
_by_object = _LastOnly(_index_by_object)
_by_name = _LastOnly(_group_by_name)
_atoms_by_argument = _LastOnly(_index_by_argument)


def _value(c: _Compiled, args: tuple[str, ...], keys: set[_Key]) -> bool:
    key_of, positive = c
    return (key_of(args) in keys) == positive


def _minimal(clauses: list[list[Literal]], keep: int = 24) -> list[list[Literal]]:
    """The clauses no smaller clause is contained in, smallest first: when every literal of
    a clause is false, so is every literal of each clause inside it, so those decide."""
    out: list[frozenset[Literal]] = []
    ordered = sorted({frozenset(c) for c in clauses}, key=lambda c: (len(c), sorted(map(str, c))))
    for clause in ordered:
        if not any(kept <= clause for kept in out):
            out.append(clause)
    return [sorted(c, key=str) for c in out[:keep]]


def _failure_clauses(
    action: Action, literals: list[Literal], failures: list[Transition]
) -> list[list[Literal]]:
    """For each failure of the action, the candidate literals false then (one was needed).
    Each failure's clause is computed once (a transition never changes)."""
    out = []
    for f in failures:
        cached = _CLAUSES.get(id(f))
        if cached is None or cached[0] is not f:
            if len(_CLAUSES) > 50_000:
                _CLAUSES.clear()
            cached = (f, false_before(action, literals, f))
            _CLAUSES[id(f)] = cached
        if cached[1]:
            out.append(cached[1])
    return out


_CLAUSES: dict[int, tuple[Transition, list[Literal]]] = {}
