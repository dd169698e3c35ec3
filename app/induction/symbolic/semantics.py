"""Symbolic action-semantics generator: learning from observed transitions.

Safe action model learning (SAM) style, extended to what PSALM-V's connectors allow:

- **Preconditions** are the most specific hypothesis: every candidate literal that held
  before every success (a literal seen false before a success is ruled out: hard evidence
  in a deterministic world). Negative literals and (dis)equalities are candidates only
  when the skeleton's requirements declare them.
- **Failures** each say that some precondition was false. A failure the conjunctive
  hypothesis cannot explain (every kept literal held) is explained, where
  ``:disjunctive-preconditions`` allows it, by an ``or`` of two ruled-out literals that
  covers every success.
- **Effects** come from state deltas: an atom added (deleted) in some success and never
  left false (true) after a success is an unconditional effect. One added in some
  successes and left false in others is a conditional effect (``when``), its condition
  the smallest set of literals true in every positive case that excludes every negative
  case (greedy set cover). Changes to objects that are not parameters give universal
  effects (``forall ?q0``, with ``when``), if ``:conditional-effects`` is declared.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

from app.induction.evidence import Snapshot, Transition, may_be_silent_success
from app.induction.lifting import (
    Literal,
    action_terms,
    binding,
    candidate_literals,
    false_before,
    ground_atom,
    lifted_atoms,
    literal_value,
    literals_of,
)
from app.induction.symbolic.approach import effect_leaves
from app.induction.symbolic.kin import distinctive, kin_of
from app.induction.symbolic.witness import witnessed_condition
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
    Not,
    Or,
    TypedName,
    When,
    is_variable,
)

QVAR = "?q0"


@dataclass(frozen=True)
class Capabilities:
    """What the skeleton's :requirements let the learner propose."""

    negative: bool = False
    disjunctive: bool = False
    conditional: bool = False
    equality: bool = False

    @classmethod
    def of(cls, domain: Domain) -> Capabilities:
        reqs = set(domain.requirements)
        adl = ":adl" in reqs
        return cls(
            negative=adl or bool(reqs & {":negative-preconditions", ":negation"}),
            disjunctive=adl or ":disjunctive-preconditions" in reqs,
            conditional=adl or ":conditional-effects" in reqs,
            equality=adl or ":equality" in reqs,
        )


@dataclass(frozen=True)
class ActionHypothesis:
    """What the evidence says about one action."""

    name: str
    successes: int
    failures: int
    precondition: tuple[Formula, ...] = ()
    effect: tuple[Effect, ...] = ()
    kept: tuple[Literal, ...] = ()  # precondition literals still consistent
    ruled_out: tuple[Literal, ...] = ()  # seen false before a success
    confirmed: tuple[Literal, ...] = ()  # the only kept literal (and mirror) false at a failure
    unexplained_failures: int = 0
    notes: tuple[str, ...] = ()

    @property
    def known(self) -> bool:
        return self.successes > 0

    def sure_outcome(self, action: Action, ground: GroundAction) -> frozenset[tuple[Atom, bool]]:
        """What a success of ``ground`` would surely leave: the learned unconditional
        effects, grounded, each with its value after (an add wins over a delete of the same
        atom, as in PDDL). Empty for an action never seen to succeed."""
        adds, deletes = grounded_effects(AndEffect(self.effect), action, ground)
        return frozenset({(a, True) for a in adds} | {(d, False) for d in deletes - adds})


def grounded_effects(
    effect: Effect, action: Action, ground: GroundAction
) -> tuple[frozenset[Atom], frozenset[Atom]]:
    """The unconditional adds and deletes of ``effect`` (``action``'s), grounded."""
    b = binding(action, ground)
    leaves = effect_leaves(effect, conditional=False)
    adds = frozenset(ground_atom(e.atom, b) for e in leaves if isinstance(e, Add))
    deletes = frozenset(ground_atom(e.atom, b) for e in leaves if isinstance(e, Delete))
    return adds, deletes


def in_doubt(failure: Transition, action: Action, hypothesis: ActionHypothesis | None) -> bool:
    """Whether a failure may have been a success that showed nothing (see
    :func:`may_be_silent_success`), judged also by what a success of the learned action
    would surely have left."""
    if hypothesis is None or not hypothesis.known:
        return may_be_silent_success(failure)
    return may_be_silent_success(failure, hypothesis.sure_outcome(action, failure.action))


@dataclass(frozen=True)
class SemanticsProposal:
    actions: dict[str, Action]  # proposed semantics of the actions seen to succeed
    hypotheses: dict[str, ActionHypothesis] = field(default_factory=dict)


class SymbolicSemantics:
    """The module. Failures are used only with error prediction on: without it (the paper's
    "without error message" ablation) the learner cannot tell why an action failed, so it
    learns from successes alone."""

    reads_error = False  # what a failure lacked is read from the transitions themselves
    # Its report is read with the skeleton's names where the data leaves a choice (guess.py);
    # an LLM proposer's semantics already carry its commonsense.
    reads_names = True

    def __init__(self, *, use_failures: bool = True) -> None:
        self.use_failures = use_failures

    def propose(
        self,
        skeleton: Domain,
        transitions: Sequence[Transition],
        objects: Mapping[str, tuple[str, ...]],
        error: object | None,
    ) -> SemanticsProposal:
        if not self.use_failures:
            transitions = [t for t in transitions if t.succeeded]
        return propose_semantics(skeleton, transitions, objects)


def propose_semantics(
    skeleton: Domain,
    transitions: Sequence[Transition],
    objects: Mapping[str, tuple[str, ...]],
    *,
    capabilities: Capabilities | None = None,
) -> SemanticsProposal:
    """Propose every action's semantics from all transitions seen so far."""
    caps = capabilities or Capabilities.of(skeleton)
    by_action: dict[str, list[Transition]] = {a.name: [] for a in skeleton.actions}
    for t in transitions:
        if t.action.name in by_action:
            by_action[t.action.name].append(t)
    mirrors = mirrored_predicates(skeleton, transitions)
    hypotheses = {
        a.name: _LEARNED.learn(skeleton, a, by_action[a.name], objects, caps, mirrors)
        for a in skeleton.actions
    }
    known = {name: h.effect for name, h in hypotheses.items() if h.known}
    for name, others in kin_of(skeleton, known).items():
        if others:
            # What a kin action was seen to do, this one does too (see kin.py).
            pooled = [t for n in (name, *others) for t in by_action[n] if t.succeeded]
            action = skeleton.action(name)
            # What tells the kin apart (up's (up ?from ?to)) tells nothing about an effect.
            group = {n: (hypotheses[n].kept, hypotheses[n].ruled_out) for n in (name, *others)}
            avoid = distinctive(skeleton, name, group)
            effects, notes = _learn_effects(skeleton, action, pooled, objects, caps, avoid)
            hypotheses[name] = replace(hypotheses[name], effect=tuple(effects), notes=tuple(notes))
    actions = {
        name: Action(
            name,
            skeleton.action(name).parameters,
            And(h.precondition),
            AndEffect(h.effect),
        )
        for name, h in hypotheses.items()
        if h.known
    }
    return SemanticsProposal(actions, hypotheses)


class _LastLearned:
    """The last hypothesis learned per action, with what it was learned from. Each
    iteration relearns every action from all transitions, but only the actions just tried
    have new ones (household: 2330 learnings in a run of 233 iterations, 16% of its time);
    the same inputs give the same hypothesis. Inputs are compared by identity first, then
    by value (a state read back from the database has new, equal transitions)."""

    MAX_ENTRIES = 256

    def __init__(self) -> None:
        self._entries: dict[tuple[str, int], tuple[tuple[object, ...], ActionHypothesis]] = {}

    def learn(
        self,
        domain: Domain,
        action: Action,
        transitions: Sequence[Transition],
        objects: Mapping[str, tuple[str, ...]],
        caps: Capabilities,
        mirrors: frozenset[tuple[str, str]],
    ) -> ActionHypothesis:
        key = (action.name, len(transitions))
        inputs = (domain, action, tuple(transitions), dict(objects), caps, mirrors)
        entry = self._entries.get(key)
        if entry is not None and all(_same(a, b) for a, b in zip(entry[0], inputs, strict=True)):
            return entry[1]
        learned = learn_action(domain, action, transitions, objects, caps, mirrors)
        if len(self._entries) >= self.MAX_ENTRIES:
            self._entries.pop(next(iter(self._entries)))  # the oldest
        self._entries[key] = (inputs, learned)
        return learned


def _same(a: object, b: object) -> bool:
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(x is y or x == y for x, y in zip(a, b, strict=True))
    return a is b or a == b


_LEARNED = _LastLearned()


def learn_action(
    domain: Domain,
    action: Action,
    transitions: Sequence[Transition],
    objects: Mapping[str, tuple[str, ...]],
    caps: Capabilities,
    mirrors: frozenset[tuple[str, str]] = frozenset(),
) -> ActionHypothesis:
    successes = [t for t in transitions if t.succeeded]
    failures = [t for t in transitions if not t.succeeded]
    if not successes:
        return ActionHypothesis(action.name, 0, len(failures))
    candidates = candidate_literals(domain, action, negative=caps.negative, equality=caps.equality)
    kept, ruled_out = _split_by_successes(action, candidates, successes)
    effects, notes = _learn_effects(domain, action, successes, objects, caps)
    kept += _unseen_blamed(action, candidates, kept, ruled_out, successes, failures, effects)
    mirrored = _mirror_images(action, kept, mirrors)
    # A failure a positive literal already explains (put, with the object not held) blames
    # no negative one: (not (inreceptacle ?o ?r)) was false there only because the object
    # lay in the receptacle, which is what not holding it means.
    positive = [lit for lit in kept if lit.positive and not lit.equality and lit not in mirrored]
    unexplained_by_positive = [f for f in failures if not false_before(action, positive, f)]
    precondition: list[Formula] = [
        lit.formula()
        for lit in kept
        if (lit.positive or _blamed(action, lit, unexplained_by_positive)) and lit not in mirrored
    ]
    confirmed: list[Literal] = []
    unexplained = 0
    for failure in failures:
        false_kept = false_before(action, kept, failure)
        # A literal and its mirror image are false together: one fact, so confirmed as one.
        if len([lit for lit in false_kept if lit not in mirrored]) == 1:
            confirmed += [lit for lit in false_kept if lit not in confirmed]
        if false_kept:
            continue
        clause = _disjunction(action, ruled_out, successes, failure) if caps.disjunctive else None
        if clause is None:
            unexplained += 1
        elif clause not in precondition:
            precondition.append(clause)
    return ActionHypothesis(
        name=action.name,
        successes=len(successes),
        failures=len(failures),
        precondition=tuple(precondition),
        effect=tuple(effects),
        kept=tuple(kept),
        ruled_out=tuple(ruled_out),
        confirmed=tuple(confirmed),
        unexplained_failures=unexplained,
        notes=tuple(notes),
    )


# --------------------------------------------------------------------------- preconditions


def _split_by_successes(
    action: Action, candidates: list[Literal], successes: list[Transition]
) -> tuple[list[Literal], list[Literal]]:
    """The literals never seen false before a success (kept) and those seen false (ruled
    out). A literal hidden before every success is neither: nothing was seen of it, so it
    is not proposed (under a partial view, proposing every unseen literal would make most
    of a precondition out of what was not looked at); a later sight decides it."""
    kept: list[Literal] = []
    ruled_out: list[Literal] = []
    for lit in candidates:
        values = [
            literal_value(lit, binding(action, t.action), t.before.true_atoms, t.before.hidden)
            for t in successes
        ]
        if False in values:
            ruled_out.append(lit)
        elif True in values:
            kept.append(lit)
    return kept, ruled_out


def _unseen_blamed(
    action: Action,
    candidates: list[Literal],
    kept: list[Literal],
    ruled_out: list[Literal],
    successes: list[Transition],
    failures: list[Transition],
    effects: Sequence[Effect],
) -> list[Literal]:
    """Literals hidden before every success that a sure failure blames. A failure where
    every kept literal was seen to hold, and what a success would surely have left was
    seen not to be, lacked something; only the literals never seen before a success are
    left to have been it. Where each of those was seen at the failure (none hidden that
    might be the one), the ones seen false are kept: masked logistics learned
    fly-airplane from one success with ``(airplane ?airplane)`` hidden, then flew a truck
    289 times. Not one likely false at a success: its atom, hidden there, was seen
    otherwise in another view of this action, and its predicate never changed in them
    (``(airplane ?loc-to)``: the airport is no airplane). Under a full view no literal is
    unseen: nothing to do."""
    decided = set(kept) | set(ruled_out)
    unseen = [lit for lit in candidates if lit not in decided]
    if not unseen or not failures:
        return []
    sure = ActionHypothesis(action.name, 1, 0, effect=tuple(effects))
    blamed: set[Literal] = set()
    for failure in failures:
        b = binding(action, failure.action)
        before = failure.before
        if any(literal_value(lit, b, before.true_atoms, before.hidden) is not True for lit in kept):
            continue  # a kept literal false, or hidden, may be what it lacked
        values = [literal_value(lit, b, before.true_atoms, before.hidden) for lit in unseen]
        if None in values or in_doubt(failure, action, sure):
            continue  # what it lacked may be hidden, or it may have worked unseen
        blamed.update(lit for lit, value in zip(unseen, values, strict=True) if value is False)
    if not blamed:
        return []
    views = [v for t in (*successes, *failures) for v in (t.before, t.after)]
    changing = {a.predicate for t in (*successes, *failures) for a in t.shown_changes}
    at_successes = [binding(action, s.action) for s in successes]
    return [
        lit
        for lit in unseen
        if lit in blamed and not any(_likely_false(lit, b, views, changing) for b in at_successes)
    ]


def _likely_false(
    literal: Literal, bindings: Mapping[str, str], views: Sequence[Snapshot], changing: set[str]
) -> bool:
    """Whether a literal hidden at a success was likely false there: its atom's predicate
    never changed in ``views``, and some view saw the atom with the other value."""
    if literal.equality or literal.atom.predicate in changing:
        return False
    atom = ground_atom(literal.atom, bindings)
    for view in views:
        value = view.value(atom)
        if value is not None:
            return value != literal.positive
    return False


def mirrored_predicates(
    domain: Domain, transitions: Sequence[Transition]
) -> frozenset[tuple[str, str]]:
    """Pairs (p, q) of binary predicates with p(a, b) exactly when q(b, a) in every state
    seen: a symmetric relation (p = q, as a road map's connected) or a relation and its
    converse (up and down). (p, q) is listed with p <= q, and only if some p atom was seen."""
    binary = [p.name for p in domain.predicates if p.arity == 2]
    if not binary or not transitions:
        return frozenset()
    states = {id(s): s for t in transitions for s in (t.before, t.after)}.values()
    possible = {(p, q) for p in binary for q in binary if p <= q}
    seen: set[str] = set()
    for state in states:
        if state.hidden:
            continue  # what was hidden may break the pattern: decide on full views only
        pairs: dict[str, set[tuple[str, ...]]] = {name: set() for name in binary}
        for atom in state.true_atoms:
            if atom.predicate in pairs:
                pairs[atom.predicate].add(atom.args)
                seen.add(atom.predicate)
        possible = {(p, q) for p, q in possible if pairs[p] == {(b, a) for a, b in pairs[q]}}
        if not possible:
            break
    return frozenset((p, q) for p, q in possible if p in seen)


def _mirror_images(
    action: Action, kept: list[Literal], mirrors: frozenset[tuple[str, str]]
) -> set[Literal]:
    """Kept positive literals that say again what another kept literal says, by a mirrored
    pair of predicates: (connected ?to ?from) beside (connected ?from ?to), (down ?b ?a)
    beside (up ?a ?b). No observation can tell them apart; the one whose arguments follow
    the parameter order is kept, the way domains are usually written."""
    if not mirrors:
        return set()
    order = {p.name: i for i, p in enumerate(action.parameters)}
    positive = {lit for lit in kept if lit.positive and not lit.equality}

    def rank(lit: Literal) -> tuple[bool, str]:
        a, b = (order.get(x, len(order)) for x in lit.atom.args)
        return (a > b, lit.atom.predicate)

    out: set[Literal] = set()
    for lit in sorted(positive, key=str):
        if len(lit.atom.args) != 2 or lit in out:
            continue
        a, b = lit.atom.args
        name = lit.atom.predicate
        for p, q in sorted(mirrors):
            if name not in (p, q):
                continue
            twin = Literal(Atom(q if name == p else p, (b, a)))
            if twin != lit and twin in positive and twin not in out:
                out.add(max(lit, twin, key=rank))
    return out


def _blamed(action: Action, literal: Literal, failures: list[Transition]) -> bool:
    """Whether some failure had this literal false, so it may be what that failure lacked.

    Negative literals and disequalities are proposed only then: almost every atom is false
    in almost every state, so "held before every success" keeps hundreds of them that no
    observation distinguishes from chance (they stay in ``kept``, and in the report).
    """
    return any(
        literal_value(literal, binding(action, f.action), f.before.true_atoms, f.before.hidden)
        is False
        for f in failures
    )


def _disjunction(
    action: Action, ruled_out: list[Literal], successes: list[Transition], failure: Transition
) -> Formula | None:
    """Two ruled-out literals, false at the failure, one of which held at every success."""
    options = false_before(action, ruled_out, failure)
    for i, first in enumerate(options):
        for second in options[i + 1 :]:
            if all(
                any(
                    literal_value(
                        lit, binding(action, s.action), s.before.true_atoms, s.before.hidden
                    )
                    is not False
                    for lit in (first, second)
                )
                for s in successes
            ):
                return Or((first.formula(), second.formula()))
    return None


def never_seen_false(
    skeleton: Domain, proposal: SemanticsProposal, transitions: Sequence[Transition]
) -> dict[str, list[str]]:
    """Per action, the proposed precondition literals that no state seen around its own
    executions made false under any of its executed bindings: facts that held throughout
    what was observed, which no observation so far could rule out (reported, not hidden)."""
    out: dict[str, list[str]] = {}
    for name, hypothesis in proposal.hypotheses.items():
        if not hypothesis.known:
            continue
        action = skeleton.action(name)
        own = [t for t in transitions if t.action.name == name]
        bindings = {tuple(sorted(binding(action, t.action).items())) for t in own}
        states = [s for t in own for s in (t.before, t.after)]
        proposed = set(hypothesis.precondition)
        untested = [
            str(lit)
            for lit in hypothesis.kept
            if lit.formula() in proposed
            and not any(
                literal_value(lit, dict(b), s.true_atoms, s.hidden) is False
                for b in bindings
                for s in states
            )
        ]
        if untested:
            out[name] = untested
    return out


def one_object_parameters(
    skeleton: Domain, transitions: Sequence[Transition]
) -> dict[str, list[list[str]]]:
    """Per action seen to succeed, the pairs of its parameters that named one object in
    every success. Nothing seen told such a pair apart, so each literal learned over one
    is learned again over the other (tpp's four levels over two, elevators' floor and
    count both n0 at the one board seen): reported, not hidden."""
    signatures = {a.name: [p.name for p in a.parameters] for a in skeleton.actions}
    worked: dict[str, list[GroundAction]] = {}
    for t in transitions:
        params = signatures.get(t.action.name)
        if t.succeeded and params is not None and len(t.action.args) == len(params):
            worked.setdefault(t.action.name, []).append(t.action)
    out: dict[str, list[list[str]]] = {}
    for name, grounds in worked.items():
        params = signatures[name]
        pairs = [
            [params[i], params[j]]
            for i in range(len(params))
            for j in range(i + 1, len(params))
            if all(g.args[i] == g.args[j] for g in grounds)
        ]
        if pairs:
            out[name] = pairs
    return out


# --------------------------------------------------------------------------- effects


@dataclass(frozen=True)
class _Scope:
    """What effect conditions may be built from: the objects a quantified variable ranges
    over, and literals none may use."""

    objects: Mapping[str, tuple[str, ...]]
    avoid: frozenset[Literal] = frozenset()


@dataclass
class _Cases:
    """Instances of one lifted effect atom: where it became true/false or stayed."""

    became_true: list[tuple[Transition, dict[str, str]]] = field(default_factory=list)
    stayed_false: list[tuple[Transition, dict[str, str]]] = field(default_factory=list)
    became_false: list[tuple[Transition, dict[str, str]]] = field(default_factory=list)
    stayed_true: list[tuple[Transition, dict[str, str]]] = field(default_factory=list)


def _learn_effects(
    domain: Domain,
    action: Action,
    successes: list[Transition],
    objects: Mapping[str, tuple[str, ...]],
    caps: Capabilities,
    avoid: frozenset[Literal] = frozenset(),
) -> tuple[list[Effect], list[str]]:
    """``avoid``: literals no effect condition may use."""
    scope = _Scope(objects, avoid)
    terms = action_terms(domain, action)
    effects: list[Effect] = []
    notes: list[str] = []
    constants = {c.name for c in domain.constants}
    atoms = lifted_atoms(domain, terms)
    # Atoms over parameters first: an atom naming a constant the action was called with is,
    # in that call, the same ground atom as the one over the parameter, so a change the
    # parameter atom's effect already explains says nothing about the constant atom.
    learned: dict[Atom, list[Effect]] = {}
    for atom in sorted(atoms, key=lambda a: any(x in constants for x in a.args)):
        cases = _cases(atom, action, successes, {})
        if learned and constants.intersection(atom.args):
            cases = _unexplained(atom, action, cases, learned)
        found = _effects_for(domain, action, atom, cases, caps, terms, (), notes, scope)
        learned[atom] = found
    effects += [e for atom in atoms for e in learned[atom]]
    if caps.conditional:
        for qtype, atom in _quantified_atoms(domain, action, successes):
            qvar = TypedName(QVAR, (qtype,))
            cases = _Cases()
            for obj in objects.get(qtype, ()):
                c = _cases(atom, action, successes, {QVAR: obj})
                for name in ("became_true", "stayed_false", "became_false", "stayed_true"):
                    getattr(cases, name).extend(getattr(c, name))
            effects += _effects_for(
                domain, action, atom, cases, caps, (*terms, qvar), (qvar,), notes, scope
            )
    return effects, notes


def _cases(
    atom: Atom, action: Action, successes: list[Transition], extra: dict[str, str]
) -> _Cases:
    cases = _Cases()
    for t in successes:
        b = {**binding(action, t.action), **extra}
        if extra and set(extra.values()) & set(t.action.args):
            continue  # the quantified object is a parameter here: ambiguous, skip
        g = ground_atom(atom, b)
        before, after = t.before.value(g), t.after.value(g)
        if before is None or after is None:
            continue
        key = {
            (False, True): "became_true",
            (False, False): "stayed_false",
            (True, False): "became_false",
            (True, True): "stayed_true",
        }[before, after]
        getattr(cases, key).append((t, b))
    return cases


def _unexplained(
    atom: Atom, action: Action, cases: _Cases, learned: Mapping[Atom, list[Effect]]
) -> _Cases:
    """``cases`` of a lifted atom naming constants, less the changes that the effect learned
    for the same atom over a parameter (bound to that constant in the call) explains."""
    params = [p.name for p in action.parameters]

    def explained(case: tuple[Transition, dict[str, str]], make: type[Add | Delete]) -> bool:
        t, b = case
        for i, arg in enumerate(atom.args):
            for p in params:
                if b.get(p) != arg:
                    continue
                twin = Atom(atom.predicate, (*atom.args[:i], p, *atom.args[i + 1 :]))
                for effect in learned.get(twin, ()):
                    if _fires(effect, make, twin, b, t):
                        return True
        return False

    return _Cases(
        became_true=[c for c in cases.became_true if not explained(c, Add)],
        stayed_false=cases.stayed_false,
        became_false=[c for c in cases.became_false if not explained(c, Delete)],
        stayed_true=cases.stayed_true,
    )


def _fires(
    effect: Effect, make: type[Add | Delete], atom: Atom, b: dict[str, str], t: Transition
) -> bool:
    """Whether ``effect`` is ``make(atom)``, unconditional or with a condition that held
    before ``t``."""
    condition: Formula | None = None
    if isinstance(effect, When):
        condition, effect = effect.condition, effect.effect
    if not isinstance(effect, make) or effect.atom != atom:
        return False
    if condition is None:
        return True
    parts = condition.parts if isinstance(condition, And) else (condition,)
    for part in parts:
        positive = not isinstance(part, Not)
        inner = part.arg if isinstance(part, Not) else part
        if not isinstance(inner, Atom):
            return False
        seen = literal_value(Literal(inner, positive), b, t.before.true_atoms, t.before.hidden)
        if seen is not True:
            return False
    return True


def _effects_for(
    domain: Domain,
    action: Action,
    atom: Atom,
    cases: _Cases,
    caps: Capabilities,
    terms: tuple[TypedName, ...],
    qvars: tuple[TypedName, ...],
    notes: list[str],
    scope: _Scope,
) -> list[Effect]:
    out: list[Effect] = []
    for positive, negative, make in (
        # An atom that went the other way in some success is no unconditional effect either.
        (cases.became_true, cases.stayed_false + cases.became_false, Add),
        (cases.became_false, cases.stayed_true + cases.became_true, Delete),
    ):
        if not positive:
            continue
        effect: Effect = make(atom)
        kind = make.__name__.lower()
        if negative or qvars:
            condition = (
                _condition(domain, terms, positive, negative, caps, scope.avoid)
                if caps.conditional
                else None
            )
            if condition == [] and qvars:
                # Nothing seen the effect spare any object: "every object" would claim more
                # than was seen, so condition it on what held for each object it reached.
                condition = _shared_facts(domain, terms, positive, qvars[0].name)
            if condition is None and not qvars and _mostly(_unaliased(atom, positive), negative):
                # No condition explains the few exceptions: an outcome gone wrong (a robot's
                # slip) in a noisy world, not the action's doing. Kept, and said. Calls that
                # bound two of the atom's parameters to one object do not count for it: the
                # change was as much another atom's (parking's move-curb-to-car c1 s c1
                # adds (behind-car c1 c1), which is (behind-car ?car ?cardest) too).
                notes.append(
                    f"{kind} {atom}: kept though {len(negative)} of "
                    f"{len(positive) + len(negative)} successes went otherwise"
                )
                condition = []
            if condition is None and caps.conditional and not qvars:
                # Perhaps some other object decides it (RTFM's helmet for the win).
                found = witnessed_condition(
                    domain,
                    terms,
                    QVAR,
                    positive,
                    negative,
                    scope.objects,
                    negated=caps.negative,
                    avoid=scope.avoid,
                )
                if found is not None:
                    qvar, literals = found
                    out.append(ForallEffect((qvar,), When(_conjunction(literals), effect)))
                    continue
            if condition is None:
                why = "no condition separates the cases" if caps.conditional else "needs a when"
                notes.append(f"{kind} {atom} only sometimes: {why}")
                continue
            if condition:
                effect = When(_conjunction(condition), effect)
        if qvars:
            effect = ForallEffect(qvars, effect)
        out.append(effect)
    return out


NOISE_SHARE = 0.25  # at most this share of an effect's cases may go the other way
NOISE_MIN_CASES = 3  # and only once it was seen this often


def _unaliased(
    atom: Atom, cases: list[tuple[Transition, dict[str, str]]]
) -> list[tuple[Transition, dict[str, str]]]:
    """The cases where no parameter of ``atom`` is bound to the object of another
    parameter: where the ground change is this lifted atom's alone."""

    def aliased(b: dict[str, str]) -> bool:
        return any(b[p] == b[q] for p in atom.args if p in b for q in b if q != p)

    return [case for case in cases if not aliased(case[1])]


def _mostly(positive: Sequence[object], negative: Sequence[object]) -> bool:
    """Whether an effect held in all but a few of its cases."""
    total = len(positive) + len(negative)
    return len(positive) >= NOISE_MIN_CASES and len(negative) <= NOISE_SHARE * total


def _condition(
    domain: Domain,
    terms: tuple[TypedName, ...],
    positive: list[tuple[Transition, dict[str, str]]],
    negative: list[tuple[Transition, dict[str, str]]],
    caps: Capabilities,
    avoid: frozenset[Literal] = frozenset(),
) -> list[Literal] | None:
    """Greedy set cover: literals true in every positive case excluding every negative."""
    literals = literals_of(lifted_atoms(domain, terms), negative=caps.negative)
    literals = [lit for lit in literals if lit not in avoid]

    def value(lit: Literal, case: tuple[Transition, dict[str, str]]) -> bool | None:
        t, b = case
        return literal_value(lit, b, t.before.true_atoms, t.before.hidden)

    usable = [lit for lit in literals if all(value(lit, c) is not False for c in positive)]
    remaining = list(range(len(negative)))
    chosen: list[Literal] = []
    while remaining:
        best: Literal | None = None
        best_cover: list[int] = []
        for lit in usable:
            cover = [i for i in remaining if value(lit, negative[i]) is False]
            if len(cover) > len(best_cover):
                best, best_cover = lit, cover
        if best is None:
            return None
        chosen.append(best)
        remaining = [i for i in remaining if i not in best_cover]
    return chosen


def _shared_facts(
    domain: Domain,
    terms: tuple[TypedName, ...],
    positive: list[tuple[Transition, dict[str, str]]],
    qvar: str,
) -> list[Literal]:
    """Positive atoms about ``qvar`` that held before every case the effect reached."""
    return [
        Literal(atom)
        for atom in lifted_atoms(domain, terms, must_use=frozenset({qvar}))
        if all(
            literal_value(Literal(atom), b, t.before.true_atoms, t.before.hidden) is not False
            for t, b in positive
        )
    ]


def _conjunction(literals: list[Literal]) -> Formula:
    if len(literals) == 1:
        return literals[0].formula()
    return And(tuple(lit.formula() for lit in literals))


def _quantified_atoms(
    domain: Domain, action: Action, successes: list[Transition]
) -> list[tuple[str, Atom]]:
    """Lifted atoms with one extra variable, for changes to objects that are no parameter."""
    constants = {c.name for c in domain.constants}
    found: dict[Atom, str] = {}
    for t in successes:
        b = binding(action, t.action)
        inverse: dict[str, str] = {}
        for var, obj in b.items():
            inverse.setdefault(obj, var)
        for g in sorted(t.before.true_atoms ^ t.after.true_atoms, key=str):
            extra = [a for a in g.args if a not in inverse and a not in constants]
            if len(set(extra)) != 1:
                continue
            args = tuple(inverse.get(a, QVAR if a in extra else a) for a in g.args)
            lifted = Atom(g.predicate, args)
            if lifted in found:
                continue
            slot = domain.predicate(g.predicate).parameters[g.args.index(extra[0])]
            found[lifted] = slot.types[0]
    return [(qtype, atom) for atom, qtype in found.items() if not _has_unbound(atom, action)]


def _has_unbound(atom: Atom, action: Action) -> bool:
    names = {p.name for p in action.parameters} | {QVAR}
    return any(is_variable(a) and a not in names for a in atom.args)
