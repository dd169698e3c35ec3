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

Where preconditions may be disjunctions, the plan relaxes as little as it can instead. Each
learned action comes in copies: as believed (cost 1), without one unconfirmed literal each
(``RELAX_COST``), and most general, keeping only the state literals a plan can make true
(``RELAX_COST`` per literal dropped, and one more); the planner minimises cost, so a plan
drops a literal only where the goal needs it dropped, and walks to where the rest hold.
(Dropping everything at once made plans such as "put the tomato in the drawer from the
other room", which test nothing the goal is waiting on.) A copy that drops a literal some
failure proved needed also needs, instead, one of the fluent atoms false at that failure:
the other half of the ``or`` (put into a closed drawer failed, so the copy without
``(not (openable ?r))`` needs ``(opened ?r)``, and the plan opens the drawer first; and
pick-up from the closed fridge failed, so the copy without ``(opened ?r)`` needs
``(not (openable ?r))`` in its place, where "opened" was only seen of openable things).
Elsewhere the copies cost the 30-domain sweep two goals and gained none (see README).

Actions never seen to succeed are left out: nothing says what they do.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from app.belief import to_domain
from app.induction.evidence import Transition, may_be_silent_success
from app.induction.lifting import (
    Literal,
    binding,
    candidate_literals,
    false_before,
    ground_atom,
    literal_value,
)
from app.induction.modules import PlannerTally, SamplingContext, Trajectory
from app.induction.symbolic.approach import added_atoms, precondition_parts
from app.induction.symbolic.names import result_slots
from app.induction.symbolic.semantics import ActionHypothesis, Capabilities, in_doubt
from app.pddl.checks import TOTAL_COST
from app.pddl.evaluation import conjuncts
from app.pddl.model import (
    Action,
    Add,
    And,
    AndEffect,
    Atom,
    Domain,
    Formula,
    Function,
    FunctionTerm,
    GroundAction,
    Increase,
    Metric,
    Number,
    Or,
    Problem,
)
from app.pddl.simulator import Simulator
from app.planner import DEFAULT_SEARCH, plan

# FD's translator multiplies out disjunctions: the number of conjunctive variants an action's
# precondition may have (the product of its disjunctions' sizes).
MAX_VARIANTS = 64
RELAX_COST = 10  # a step that relies on one unconfirmed literal not being needed
# Lama's first search ignores action costs (on ferry its plans cost 360-560 where 60-90
# would do). Weighted A* on FF follows them and is as fast; A* itself (w=1) ran out of time
# on ferry's compiled task where this takes a second, and LM-cut takes no axioms, which the
# translator makes of disjunctive preconditions. Eager, not lazy: lazy search's plans cost
# three or four times the cheapest (the household's put into the cabinet from the hall).
# At most OPTIMISTIC_TIMEOUT_S of the budget.
OPTIMISTIC_SEARCH = "let(h, ff(), eager_wastar([h], w=2, preferred=[h]))"
OPTIMISTIC_TIMEOUT_S = 10.0
GATE_OBJECTS = 2  # objects a state must be seen of before a kind common to them gates it
COPY_MARK = "--relax"  # copies are named <action>--relax<k>, unless the skeleton has the name


# A unary state predicate -> the kinds every object it was seen of had (see kind_gates).
Gates = Mapping[str, frozenset[str]]


@dataclass(frozen=True)
class OptimisticTask:
    """The believed domain compiled into relaxed copies with costs (see the module doc)."""

    domain: Domain
    problem: Problem
    original: Mapping[str, str]  # compiled action name -> the skeleton's action name

    def named(self, steps: Sequence[GroundAction]) -> tuple[GroundAction, ...]:
        return tuple(GroundAction(self.original[s.name.lower()], s.args) for s in steps)


def optimistic_domain(
    skeleton: Domain,
    likely: Domain,
    hypotheses: Mapping[str, ActionHypothesis],
    transitions: Sequence[Transition],
    gates: Gates | None = None,
    wanted: frozenset[str] = frozenset(),
) -> Domain | None:
    """The believed domain with each learned action's unconfirmed precondition literals
    replaced by what its failures require; the actions never seen to succeed left out.
    None when it is the believed domain itself (nothing to be optimistic about).
    ``gates``: :func:`kind_gates` of ``transitions``, when the caller has it already.
    ``wanted``: goal predicates no learned action makes; an action that may have made one
    unseen (see :func:`unseen_adds`) makes it here."""
    actions: dict[str, Action] = {}
    relaxed = False
    disjunctive = Capabilities.of(skeleton).disjunctive
    if not disjunctive:
        gates = {}
    elif gates is None:
        gates = kind_gates(transitions, fluent_predicates(transitions))
    for action in skeleton.actions:
        h = hypotheses.get(action.name)
        if h is None or not h.known:
            continue
        believed = likely.action(action.name)
        clauses = _clauses(action, h.kept, transitions)
        general, changed = _most_general(believed, h, clauses, disjunctive, gates)
        made = unseen_adds(skeleton, action, h, transitions, wanted)
        if made:
            parts = (general.effect, *(Add(atom) for atom in made))
            general, changed = replace(general, effect=AndEffect(parts)), True
        actions[action.name] = general
        relaxed = relaxed or changed
    if not relaxed:
        return None
    domain = to_domain(skeleton, actions)
    return replace(domain, actions=tuple(a for a in domain.actions if a.name in actions))


def unseen_adds(
    skeleton: Domain,
    action: Action,
    h: ActionHypothesis,
    transitions: Sequence[Transition],
    wanted: frozenset[str],
) -> tuple[Atom, ...]:
    """The ``wanted`` facts over the action's arguments that its successes may have made
    unseen, where its name says it makes them (names.py): hidden before a success and
    true after it, and never seen false after one. Masked childsnack's first serve hid
    ``(served child3)`` before it, and the next ones served that child again: "served"
    looked needed and never made, and the goal stayed out of reach for 400 steps. A plan
    that counts on the effect tests it. Without the name, any fact that merely stayed
    true counted (newspapers' moves "made" a place satisfied), and the optimistic plans
    it allowed cost masked newspapers its goal. (Under a full view nothing is hidden, so
    nothing is added.)"""
    if not wanted:
        return ()
    named = set(result_slots(skeleton, action))
    if not named:
        return ()
    index = {p.name: i for i, p in enumerate(action.parameters)}
    successes = [t for t in transitions if t.succeeded and t.action.name == action.name]
    made = set(added_atoms(AndEffect(h.effect), conditional=False))
    out = []
    for lit in candidate_literals(skeleton, action, negative=False, equality=False):
        atom = lit.atom
        if atom.predicate not in wanted or atom in made or not all(a in index for a in atom.args):
            continue
        if (atom.predicate, tuple(index[a] for a in atom.args)) not in named:
            continue
        seen = [  # (before, after) at each success: True, False or None (hidden)
            (t.before.value(g), t.after.value(g))
            for t in successes
            for g in (ground_atom(atom, binding(action, t.action)),)
        ]
        if all(after is not False for _, after in seen) and (None, True) in seen:
            out.append(atom)
    return tuple(out)


def unmade_goal_predicates(
    problem: Problem, hypotheses: Mapping[str, ActionHypothesis]
) -> frozenset[str]:
    """The predicates of the goal's atoms that no learned action makes."""
    made = {
        atom.predicate
        for h in hypotheses.values()
        if h.known
        for atom in added_atoms(AndEffect(h.effect), conditional=False)
    }
    goal = {part.predicate for part in conjuncts(problem.goal) if isinstance(part, Atom)}
    return frozenset(goal - made)


def _clauses(
    action: Action,
    literals: Sequence[Literal],
    transitions: Sequence[Transition],
    h: ActionHypothesis | None = None,
) -> list[list[Literal]]:
    """For each certain failure of the action, the ``literals`` false then (one of them was
    needed, if they include every true precondition). Two questions: which literal a
    failure proves needed (no ``h``), where a fact hidden over the action's arguments may
    have been the missing one, so such a failure proves nothing; and whether a plan would
    fail as an earlier one did (with ``h``), where a failure counts if a success would
    surely have shown (the mug seen not held after the pick-up from the closed cabinet).
    Counting those as proofs cost masked logistics 0.5 of F1."""
    out = []
    for t in transitions:
        if t.succeeded or t.action.name != action.name:
            continue
        if may_be_silent_success(t) if h is None else in_doubt(t, action, h):
            continue
        clause = false_before(action, literals, t)
        if clause:
            out.append(clause)
    return out


def _most_general(
    believed: Action,
    h: ActionHypothesis,
    clauses: list[list[Literal]],
    disjunctive: bool,
    gates: Gates,
) -> tuple[Action, bool]:
    """The believed action without its unconfirmed kept literals, with an ``or`` per failure
    that several kept literals explain (as many as the variant cap allows); and whether
    anything was dropped."""
    kept = {str(lit.formula()): lit for lit in h.kept}
    required = _required(h, clauses, disjunctive, gates)
    parts = precondition_parts(believed.precondition)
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


def optimistic_task(
    skeleton: Domain,
    likely: Domain,
    problem: Problem,
    hypotheses: Mapping[str, ActionHypothesis],
    transitions: Sequence[Transition],
) -> OptimisticTask | None:
    """The believed domain with relaxed copies of each learned action that has unconfirmed
    literals, and action costs that make the planner relax as little as it can; None when
    nothing is unconfirmed."""
    fluents = fluent_predicates(transitions)
    gates = kind_gates(transitions, fluents)  # one pass over every state seen, for both uses
    general = optimistic_domain(skeleton, likely, hypotheses, transitions, gates)
    if general is None:
        return None
    caps = Capabilities.of(skeleton)
    taken = {a.name for a in skeleton.actions}
    compiled: list[Action] = []
    original: dict[str, str] = {}

    def emit(action: Action, name: str, cost: int) -> None:
        effect = AndEffect((action.effect, Increase(FunctionTerm(TOTAL_COST), Number(cost))))
        compiled.append(replace(action, name=name, effect=effect))
        original[name.lower()] = action.name  # the planner's plan is in lower case

    for action in general.actions:
        believed = likely.action(action.name)
        emit(believed, action.name, 1)
        if action == believed:
            continue
        h = hypotheses[action.name]
        clauses = _clauses(action, h.kept, transitions)
        # A failure that may have been a silent success proves nothing needed, but it still
        # says where a copy would likely fail again (the pick-up from the closed fridge,
        # whose insides were hidden).
        every = [t for t in transitions if t.action.name == action.name and not t.succeeded]
        candidates = candidate_literals(
            skeleton, action, negative=caps.negative, equality=caps.equality
        )
        droppable = _droppable(believed, h, clauses, caps.disjunctive, gates)
        views = _FailureViews(believed, h, candidates, fluents)  # `every` outlives them
        for k, lit in enumerate(droppable):
            copy = _without(believed, [lit], h, every, views, caps.disjunctive, gates)
            name = f"{action.name}{COPY_MARK}{k}"
            if copy is not None and name not in taken:
                emit(copy, name, RELAX_COST)
        # The most general copy needs partners as the single ones do (the mug in the closed
        # cabinet, not sliceable: no copy without one literal picks it up there, and this
        # one must open the cabinet first). It keeps the state literals, which a plan can
        # make true (a single copy drops one): without them, once a plan needed it, being
        # there came free, and the apple was "picked up" from the fridge across the house.
        general_drops = [
            lit for lit in droppable if not (lit.positive and lit.atom.predicate in fluents)
        ]
        general_copy = _without(believed, general_drops, h, every, views, caps.disjunctive, gates)
        if (
            len(general_drops) > 1
            and general_copy is not None
            and f"{action.name}{COPY_MARK}" not in taken
        ):
            # As dear as dropping its literals one by one, and one more: at a flat price, a
            # put from the hall with empty hands (every unconfirmed literal dropped at once)
            # undercut fetching the cup first, and tested nothing the goal waits on.
            general_cost = RELAX_COST * (len(general_drops) + 1)
            emit(general_copy, f"{action.name}{COPY_MARK}", general_cost)
    cost = Function(TOTAL_COST)
    domain = replace(
        general,
        actions=tuple(compiled),
        functions=(*general.functions, cost)
        if cost not in general.functions
        else general.functions,
        requirements=tuple(dict.fromkeys((*general.requirements, ":action-costs"))),
    )
    costed = replace(
        problem,
        numeric_init=(
            *(v for v in problem.numeric_init if v[0] != FunctionTerm(TOTAL_COST)),
            (FunctionTerm(TOTAL_COST), 0.0),
        ),
        metric=Metric("minimize", FunctionTerm(TOTAL_COST)),
    )
    return OptimisticTask(domain, costed, original)


def fluent_predicates(transitions: Sequence[Transition]) -> frozenset[str]:
    """The predicates some action was seen to change."""
    return frozenset(a.predicate for t in transitions for a in t.shown_changes)


def _required(
    h: ActionHypothesis, clauses: list[list[Literal]], disjunctive: bool, gates: Gates
) -> set[Literal]:
    """The kept literals a failure proved needed (the only one false then)."""
    required = set(h.confirmed) | {c[0] for c in clauses if len(c) == 1}
    if disjunctive:
        # Where preconditions may be disjunctions, a literal "proved" by a failure is often
        # one half of an `or` whose other half the most specific hypothesis never kept:
        # (or (not (openable ?r)) (opened ?r)). A negative one (put worked only on tables,
        # failed in the closed cabinet); a positive one too when a kind it always had may
        # be the other half, negated (pick-up worked only from open fridges and cabinets,
        # failed from the closed fridge). The plan may test the other half.
        required = {
            lit for lit in required if lit.positive and not gating_kinds(lit, h.kept, gates)
        }
    return required


def gating_kinds(literal: Literal, kept: Sequence[Literal], gates: Gates) -> list[Literal]:
    """The kept kinds that gate ``literal`` (see :func:`kind_gates`): ``(openable ?r)`` for
    ``(opened ?r)``; each negated may be its partner in an ``or``."""
    atom = literal.atom
    if not literal.positive or len(atom.args) != 1 or atom.predicate not in gates:
        return []
    return [
        k
        for k in kept
        if k.positive and k.atom.args == atom.args and k.atom.predicate in gates[atom.predicate]
    ]


def kind_gates(transitions: Sequence[Transition], fluents: frozenset[str]) -> Gates:
    """For each unary predicate seen to change and seen to hold of at least ``GATE_OBJECTS``
    objects, the unary predicates never seen to change that held of every one of them:
    ``opened`` only ever of ``openable`` receptacles. (A binary state such as ``(holds ?a
    ?o)`` has no such kind, nor one seen of a single object: pairing "held" with the one
    potato held so far, ``(heatable ?o)``, planned putting down a cup never picked up.)
    ``fluents``: :func:`fluent_predicates` of ``transitions``."""
    common: dict[str, set[str]] = {}
    objects: dict[str, set[str]] = {}
    seen: set[frozenset[Atom]] = set()
    for t in transitions:
        for state in (t.before.true_atoms, t.after.true_atoms):
            if state in seen:
                continue
            seen.add(state)
            kinds: dict[str, set[str]] = {}
            for a in state:
                if len(a.args) == 1 and a.predicate not in fluents:
                    kinds.setdefault(a.args[0], set()).add(a.predicate)
            for a in state:
                if len(a.args) == 1 and a.predicate in fluents:
                    held = kinds.get(a.args[0], set())
                    common[a.predicate] = common.get(a.predicate, held) & held
                    objects.setdefault(a.predicate, set()).add(a.args[0])
    return {q: frozenset(k) for q, k in common.items() if k and len(objects[q]) >= GATE_OBJECTS}


def _droppable(
    believed: Action,
    h: ActionHypothesis,
    clauses: list[list[Literal]],
    disjunctive: bool,
    gates: Gates,
) -> list[Literal]:
    """The believed precondition's kept literals that no failure proved needed."""
    parts = {str(p) for p in precondition_parts(believed.precondition)}
    required = _required(h, clauses, disjunctive, gates)
    return [lit for lit in h.kept if str(lit.formula()) in parts and lit not in required]


class _FailureViews:
    """What each failure of an action showed false, read once for all of its copies: the
    believed action's kept literals, and its positive fluent candidates (the partners)."""

    def __init__(
        self,
        believed: Action,
        h: ActionHypothesis,
        candidates: Sequence[Literal],
        fluents: frozenset[str],
    ) -> None:
        self.believed, self.h, self.candidates, self.fluents = believed, h, candidates, fluents
        self._kept: dict[int, list[Literal]] = {}
        self._partners: dict[int, list[Literal]] = {}

    def false_kept(self, t: Transition) -> list[Literal]:
        if id(t) not in self._kept:
            self._kept[id(t)] = false_before(self.believed, self.h.kept, t)
        return self._kept[id(t)]

    def partners(self, t: Transition) -> list[Literal]:
        if id(t) not in self._partners:
            self._partners[id(t)] = [
                lit
                for lit in false_before(self.believed, self.candidates, t)
                if lit.positive and not lit.equality and lit.atom.predicate in self.fluents
            ]
        return self._partners[id(t)]


def _without(
    believed: Action,
    dropped: Sequence[Literal],
    h: ActionHypothesis,
    failures: Sequence[Transition],
    views: _FailureViews,
    disjunctive: bool,
    gates: Gates,
) -> Action | None:
    """``believed`` without the literals ``dropped``. A failure that no literal the copy
    still needs explains (every kept literal false then is dropped, or was never needed)
    needs, in their place, one of those kept literals not dropped, one of the positive
    fluent literals false then (a partner in an ``or``: something to make true), whose
    negations the copy drops too, or, for a dropped fluent literal, the negation of a kind
    it always had (see :func:`gating_kinds`), which the copy drops too. None when a certain
    failure leaves no such option: the copy would fail as it did. Without disjunctions
    there is no partner to need: a certain failure would have proved a dropped literal
    needed, and a doubtful one may have been a success."""
    gone = {str(lit.formula()) for lit in dropped}
    still = {str(p) for p in precondition_parts(believed.precondition)} - gone
    options: list[frozenset[Literal]] = []
    kinds: set[Literal] = set()
    for t in failures if disjunctive else ():
        false_kept = views.false_kept(t)
        if not false_kept or any(str(lit.formula()) in still for lit in false_kept):
            continue  # unexplained, or explained by a literal the copy keeps
        partners = views.partners(t)
        kinds_here = {k for lit in false_kept for k in gating_kinds(lit, h.kept, gates)}
        kinds |= kinds_here
        choice = frozenset(lit for lit in false_kept if str(lit.formula()) not in gone)
        choice |= frozenset(partners) | {k.negated() for k in kinds_here}
        if choice:
            options.append(choice)
        elif not in_doubt(t, believed, h):
            return None
    gone |= {str(p.negated().formula()) for c in options for p in c if p.positive}
    gone |= {str(k.formula()) for k in kinds}
    keep: list[Formula] = [
        p for p in precondition_parts(believed.precondition) if str(p) not in gone
    ]
    variants = 1
    for clause in sorted(set(options), key=lambda c: (len(c), sorted(map(str, c)))):
        if variants * len(clause) > MAX_VARIANTS:
            break
        variants *= len(clause)
        keep.append(Or(tuple(lit.formula() for lit in sorted(clause, key=str))))
    return replace(believed, precondition=And(tuple(keep)))


def informative(
    skeleton: Domain,
    likely: Domain,
    task: OptimisticTask,
    problem: Problem,
    compiled_steps: Sequence[GroundAction],
    hypotheses: Mapping[str, ActionHypothesis],
    transitions: Sequence[Transition],
) -> bool:
    """Whether executing the plan can teach something: the first step the believed domain
    rejects did not fail before in a state that looked the same, and the literals false
    then (see :func:`_tested_literals`) are not all false at an earlier failure of the
    action, for then it would fail as that one did. A plan the believed domain accepts
    throughout is informative too (it reaches the goal)."""
    believed, optimistic = Simulator(likely, problem), Simulator(task.domain, problem)
    state = optimistic.initial_state
    for compiled, step in zip(compiled_steps, task.named(compiled_steps), strict=True):
        if not believed.is_applicable(state, step):
            if _failed_here(step, state, transitions):
                return False
            action = skeleton.action(step.name)
            literals = _tested_literals(skeleton, action, hypotheses[step.name])
            b = binding(action, step)
            false_now = {
                lit for lit in literals if literal_value(lit, b, state, frozenset()) is False
            }
            clauses = _clauses(action, literals, transitions, hypotheses[step.name])
            return not any(set(c) <= false_now for c in clauses)
        state = optimistic.apply(state, compiled)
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
    """A plan for the goal on the most general domain, or, where preconditions may be
    disjunctions, one that relaxes the believed domain as little as it can (see the module
    doc), when executing it can teach something (see :func:`informative`); None otherwise."""
    hypotheses = context.proposal.hypotheses if context.proposal else {}
    likely = to_domain(context.skeleton, context.belief.most_likely())
    task: OptimisticTask | None
    if Capabilities.of(context.skeleton).disjunctive:
        task = optimistic_task(
            context.skeleton, likely, context.problem, hypotheses, context.transitions
        )
        search, timeout_s = OPTIMISTIC_SEARCH, min(context.planner_timeout_s, OPTIMISTIC_TIMEOUT_S)
        note = "planned relaxing as few unconfirmed literals as it could"
    else:
        # Elsewhere the relaxed copies cost the 30-domain sweep two goals (parking ran into
        # its wall on the slower planner calls; childsnack took another path), gaining none.
        wanted = unmade_goal_predicates(context.problem, hypotheses)
        general = optimistic_domain(
            context.skeleton, likely, hypotheses, context.transitions, wanted=wanted
        )
        task = None if general is None else OptimisticTask(general, context.problem, _same(general))
        search, timeout_s = DEFAULT_SEARCH, context.planner_timeout_s
        note = "planned with only the preconditions failures proved"
    if task is None:
        return None
    result = plan(task.domain, task.problem, timeout_s=timeout_s, search=search, partial=False)
    if tally is not None:
        tally.count(result)
    if result.plan is None or not result.plan.steps:
        return None
    compiled = tuple(result.plan.steps)
    if not informative(
        context.skeleton, likely, task, context.problem, compiled, hypotheses, context.transitions
    ):
        return None
    return Trajectory(task.named(compiled), "optimistic-plan", note)


def _same(domain: Domain) -> dict[str, str]:
    """Each action's name as the planner writes it, to the name itself."""
    return {a.name.lower(): a.name for a in domain.actions}
