"""What the reported domain reads from the skeleton's names where the data leaves a choice.

Two guesses, both for the domain a run reports, neither planned with:

**Actions never seen to work.**

A run stops at the goal, so the actions its plan did not need are never seen to succeed,
and learning from transitions says nothing about them: left empty, each would be reported
as an action that applies anywhere and does nothing, which is wrong. An LLM proposer fills
them in from commonsense; this reads what the skeleton and the learned actions say:

- the action's names (see names.py): ``CleanObject`` needs something ``cleanable``
  (a precondition) and makes it ``isClean`` (an add effect, and, where the skeleton allows
  negative preconditions, ``(not (isClean ?o))`` as a precondition: making what already
  holds is rarely what an action is for);
- the situation every learned action shares: a precondition pattern over parameter types,
  as ``(atLocation agent location)``, that every learned action able to state it states,
  with at least two of them, is lent where it fits the untried action's parameters in
  exactly one way. A predicate named as some action's capability or result is lent only by
  its name (a learned pickup's coincidental ``(heatable ?o)`` says nothing about cleaning);
  the same for unconditional effects that no learned action undoes (schedule's machines
  all add ``(scheduled ?x)``). A constant the action's name reads is a place of its own:
  ``do-polish`` makes ``(busy polisher)``, ``do-roll`` ``(busy roller)``, so ``do-lathe``
  likely makes ``(busy lathe)``;
- a learned twin, of the same parameter types in the same order (and, untyped, the same
  parameter names): what every twin needs, but its named, constant or own results, and
  the effects two twins or more share (Overcooked's up and down lend left and right),
  and for a move whose name says a direction, the relation read by the compass from the
  twins' (up's ``(north ?from ?to)`` makes left's ``(east ?to ?from)``).

Untyped skeletons yield little: a pattern must fit one way.

**Coincidental capabilities.** A capability another action's name reads (``cleanable``,
``heatable`` for CleanObject, HeatObject) in a learned action's precondition held before
each of its successes, which were few: pick-up, seen on fruit only, keeps ``(cleanable
?o)``, ``(heatable ?o)``, ``(coolable ?o)``. Nothing the run saw tells a need from a
coincidence, and an action's capability is read from its own name; so the report drops it,
unless a failure confirmed it (it alone was false there) or the action undoes what the
naming action makes (close undoes open's ``opened``, so may need ``openable``).

**Not needed to undo.** What an action does, the action its name says undoes it is read
as able to undo right after (``names.undoes``): so a state just after a learned twin
worked is read as one where its undoing applies, and a literal of the undoing action seen
false there as no precondition of it, unless a failure confirmed it. A reading, not
evidence: an undoing that needs what its twin neither needed and kept nor made (a put-down
onto tables only, after a pick-up from anywhere) would lose that literal in the report.
Stack, seen to work only onto blocks on the table, keeps ``(ontable ?y)``; every unstack
from a block that stood on another left ``?y`` off the table. Only the twin's successes
that went as learned count (every change one of its learned unconditional effects, none
missing): a block that slipped off the robot's gripper is no undoable outcome.

The loop plans with what it learned (see ``reported_domain``).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import dataclass, replace
from itertools import product

from app.induction.evidence import Snapshot, Transition
from app.induction.lifting import Literal, binding, ground_atom
from app.induction.symbolic.approach import effect_leaves, precondition_parts
from app.induction.symbolic.names import (
    direction,
    name_words,
    named_predicates,
    named_slots,
    undoes,
    unique_slots,
)
from app.induction.symbolic.semantics import Capabilities, grounded_effects
from app.pddl.model import (
    Action,
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    Domain,
    Not,
    is_variable,
)

MIN_SHARERS = 2  # learned actions stating a pattern before it counts as shared


@dataclass(frozen=True)
class OwnConstant:
    """A pattern's place filled by the constant the action's name reads, whichever it is:
    schedule's ``do-polish`` adds ``(busy polisher)``, ``do-roll`` ``(busy roller)``."""

    types: tuple[str, ...]


# A literal's shape over types: its sign, predicate, and per place a parameter's types, a
# constant's name, or the action's own constant.
Slot = tuple[str, ...] | str | OwnConstant
Pattern = tuple[bool, str, tuple[Slot, ...]]


def learned_nothing(action: Action) -> bool:
    """Whether the believed action is still the skeleton's: no precondition, no effect."""
    return not precondition_parts(action.precondition) and not effect_leaves(action.effect)


def guessed_actions(domain: Domain) -> dict[str, Action]:
    """The guessed semantics of each action of ``domain`` (a believed domain) that learned
    nothing, where there is anything to guess."""
    learned = [a for a in domain.actions if not learned_nothing(a)]
    named = named_predicates(domain)
    constants = {c.name: c.types for c in domain.constants}
    shared = [p for p in _shared_patterns(learned, _preconditions, constants) if p[1] not in named]
    # An effect some learned action undoes goes both ways: which way an untried one goes
    # is no pattern's to say (blocksworld's moves all make some block clear, stack makes
    # one not clear). Schedule's time step frees the polisher and the roller by name, not
    # each machine its own: that undoes no machine's own (busy ...).
    undone = {_pattern(lit.negated(), a, constants) for a in learned for lit in _effect_literals(a)}
    shared_effects = [
        p
        for p in _shared_patterns(learned, _effect_literals, constants)
        if p[1] not in named and p not in undone
    ]
    changed = {a.name: {leaf.atom.predicate for leaf in effect_leaves(a.effect)} for a in learned}
    negative = Capabilities.of(domain).negative
    out: dict[str, Action] = {}
    for action in domain.actions:
        if not learned_nothing(action):
            continue
        precondition: set[Literal] = set()
        effect: list[Add | Delete] = []
        for predicate, fit in unique_slots(domain, action, capability=True, prefer_declared=True):
            precondition.add(Literal(Atom(predicate, _names(action, fit))))
        for predicate, fit in unique_slots(domain, action, capability=False, prefer_declared=True):
            atom = Atom(predicate, _names(action, fit))
            effect.append(Add(atom))
            if negative:
                precondition.add(Literal(atom, positive=False))
        for pattern in shared:
            literal = _fitted(pattern, action, constants)
            if literal is not None:
                precondition.add(literal)
        twins = _twins(action, learned)
        inverse = next((t for t in twins if undoes(t.name, action.name)), None)
        if inverse is not None:
            needs, reversal = _undoing(inverse, action)
            precondition |= needs
            effect += [leaf for leaf in reversal if leaf not in effect]
            twins = [t for t in twins if t is not inverse]
        from_twins = _from_twins(twins, action, named, changed)
        compass = _compass_relations(domain, twins, action)
        if compass is not None:
            # Which way a relation runs is the names' to say, not a twin's (up's
            # (north ?from ?to) is down's (north ?to ?from)).
            from_twins = {p for p in from_twins if direction(p.atom.predicate) is None}
            from_twins |= compass
        precondition |= from_twins
        lent = [_fitted(pattern, action, constants) for pattern in shared_effects]
        for literal in [*lent, *sorted(_twin_effects(twins, action), key=str)]:
            if literal is not None:
                leaf = Add(literal.atom) if literal.positive else Delete(literal.atom)
                if leaf not in effect:
                    effect.append(leaf)
        if precondition or effect:
            ordered = sorted(precondition, key=str)
            parts = tuple(lit.formula() for lit in ordered)
            out[action.name] = Action(
                action.name, action.parameters, And(parts), AndEffect(tuple(effect))
            )
    return out


def coincidences(
    domain: Domain, confirmed: Mapping[str, Collection[Literal]]
) -> dict[str, tuple[Literal, ...]]:
    """Per learned action, the precondition literals over another action's named capability
    that the report drops (see above); ``confirmed`` holds each action's literals a failure
    confirmed."""
    capability = {a.name: _named_by(domain, a, capability=True) for a in domain.actions}
    result = {a.name: _named_by(domain, a, capability=False) for a in domain.actions}
    out: dict[str, tuple[Literal, ...]] = {}
    for action in domain.actions:
        if learned_nothing(action):
            continue
        changed = {leaf.atom.predicate for leaf in effect_leaves(action.effect)}
        own = set(capability[action.name])
        for other in domain.actions:
            if result[other.name] & changed:
                own |= capability[other.name]
        foreign = set().union(*capability.values()) - own
        dropped = tuple(
            lit
            for lit in _preconditions(action)
            if lit.positive
            and lit.atom.predicate in foreign
            and lit not in confirmed.get(action.name, ())
        )
        if dropped:
            out[action.name] = dropped
    return out


def not_needed_to_undo(
    domain: Domain,
    transitions: Iterable[Transition],
    confirmed: Mapping[str, Collection[Literal]],
) -> dict[str, tuple[Literal, ...]]:
    """Per learned action, the precondition literals seen false just after a learned twin
    it undoes worked as learned (see above); ``confirmed`` as for ``coincidences``."""
    learned = [a for a in domain.actions if not learned_nothing(a)]
    done = [t for t in transitions if t.succeeded]
    out: dict[str, tuple[Literal, ...]] = {}
    for action in learned:
        inverses = [twin for twin in _twins(action, learned) if undoes(twin.name, action.name)]
        kept = confirmed.get(action.name, ())
        open_ = [lit for lit in _preconditions(action) if lit not in kept and not lit.equality]
        dropped = set()
        for inverse in inverses:
            unconditional = effect_leaves(inverse.effect, conditional=False)
            if len(unconditional) != len(effect_leaves(inverse.effect)):
                continue  # a conditional outcome: which changes were the twin's is unclear
            for t in done:
                if t.action.name == inverse.name and _went_as_learned(inverse, t):
                    # The twin's arguments, in this action's parameters (twins: by position).
                    names = binding(action, t.action)
                    dropped |= {lit for lit in open_ if _seen_false(lit, names, t.after)}
        if dropped:
            out[action.name] = tuple(lit for lit in open_ if lit in dropped)
    return out


def _went_as_learned(action: Action, t: Transition) -> bool:
    """Whether every change seen was one of the action's learned (unconditional) effects
    and no learned effect was seen not to happen."""
    adds, deletes = grounded_effects(action.effect, action, t.action)
    leaves = {(atom, True) for atom in adds} | {(atom, False) for atom in deletes}
    changed = {(atom, atom in t.after.true_atoms) for atom in t.shown_changes}
    missed = any(t.after.value(atom) == (not made) for atom, made in leaves)
    return changed <= leaves and not missed


def _seen_false(literal: Literal, names: Mapping[str, str], seen: Snapshot) -> bool:
    value = seen.value(ground_atom(literal.atom, names))
    return value is not None and value != literal.positive


def without(domain: Domain, dropped: Mapping[str, Collection[Literal]]) -> dict[str, Action]:
    """The actions of ``domain`` with the ``dropped`` literals out of their preconditions."""
    out = {}
    for name, literals in dropped.items():
        action = domain.action(name)
        gone = {lit.formula() for lit in literals}
        parts = tuple(p for p in precondition_parts(action.precondition) if p not in gone)
        out[name] = replace(action, precondition=And(parts))
    return out


def _named_by(domain: Domain, action: Action, *, capability: bool) -> frozenset[str]:
    return frozenset(p for p, _ in named_slots(domain, action, capability=capability))


def _names(action: Action, fit: tuple[int, ...]) -> tuple[str, ...]:
    return tuple(action.parameters[i].name for i in fit)


def _from_twins(
    twins: list[Action], action: Action, named: frozenset[str], changed: Mapping[str, set[str]]
) -> set[Literal]:
    """The precondition literals every learned twin states (renamed to this action's
    parameters), but those over a named predicate, a constant, or a predicate the twin
    alone changes (its own result; ``changed``: what each learned action changes), and
    those a lone twin consumes: heat, learned, lends clean ``(holds ?a ?o)``, not ``(not
    (isHot ?o))`` or ``(receptacleType ?r microwavetype)``; depots' lift and drop lend load
    the ``(at ?x ?p)`` both need."""
    lent = []
    for twin in twins:
        by_others = {p for name, preds in changed.items() if name != twin.name for p in preds}
        own = named | (changed[twin.name] - by_others)
        # What a lone twin consumes, its inverse would need the opposite of (put-down needs
        # the block held, pick-up makes it held): not lent. Two twins are alike (up and
        # down both move from ``?from``), and so, likely, is a third.
        consumed = {lit.negated() for lit in _effect_literals(twin)} if len(twins) == 1 else set()
        literals = [
            lit
            for lit in _preconditions(twin)
            if lit.atom.predicate not in own and lit not in consumed
        ]
        lent.append(_renamed(literals, twin, action))
    return set.intersection(*lent) if lent else set()


def _twin_effects(twins: list[Action], action: Action) -> set[Literal]:
    """The unconditional effects two learned twins or more all have, renamed (Overcooked's
    up and down both move the chef from ``?from`` to ``?to``: so, likely, do left and
    right, never seen to work). One twin is not enough: heat's ``(isHot ?o)`` is its own."""
    if len(twins) < MIN_SHARERS:
        return set()
    return set.intersection(*(_renamed(_effect_literals(t), t, action) for t in twins))


def _undoing(inverse: Action, action: Action) -> tuple[set[Literal], list[Add | Delete]]:
    """What an action needs and does whose name says it undoes a learned twin (unstack
    undoes stack): it needs what the twin makes and what the twin needed and kept, and it
    makes what the twin used up and undoes what the twin made. Stack needs ``(holding ?x)``
    and ``(clear ?y)``, uses both up and makes ``(on ?x ?y)``, ``(clear ?x)``,
    ``(handempty)``: so unstack needs those three and makes the first two again."""
    effects = list(_effect_literals(inverse))
    made = [lit for lit in effects if lit.positive]
    used = {lit.negated() for lit in effects if not lit.positive}
    kept = [lit for lit in _preconditions(inverse) if lit.positive and lit not in used]
    needs = _renamed([*made, *kept], inverse, action)
    leaves: list[Add | Delete] = []
    for lit in sorted(_renamed(used, inverse, action), key=str):
        leaves.append(Add(lit.atom))
    for lit in sorted(_renamed(made, inverse, action), key=str):
        leaves.append(Delete(lit.atom))
    return needs, leaves


def _compass_relations(domain: Domain, twins: list[Action], action: Action) -> set[Literal] | None:
    """For an action whose name says a direction, the relation it likely needs, read from
    learned twins that say directions too: Overcooked's up needs ``(north ?from ?to)`` and
    down ``(north ?to ?from)``, so a relation names where ``?to`` lies from ``?from``, and
    left, never seen to work, needs ``(east ?to ?from)``. The relation is the one of the
    same types along the action's axis (the one named the action's way, if several are).
    None when the name says no direction; empty when the twins say nothing or disagree."""
    own = direction(action.name)
    if own is None:
        return None
    read: set[Literal] = set()
    for twin in twins:
        theirs = direction(twin.name)
        if theirs is None:
            continue
        for lit in _preconditions(twin):
            said = direction(lit.atom.predicate)
            if not lit.positive or len(lit.atom.args) != 2 or said is None:
                continue
            renamed = _renamed([lit], twin, action)
            if not renamed or said[0] != theirs[0]:
                continue
            args = next(iter(renamed)).atom.args
            forward = args if theirs[1] * said[1] == 1 else args[::-1]
            types = tuple(p.types for p in domain.predicate(lit.atom.predicate).parameters)
            relation = _relation_along(domain, own, types)
            if relation is not None:
                name, way = relation
                read.add(Literal(Atom(name, forward if way == own[1] else forward[::-1])))
    return read if len({lit.atom.predicate for lit in read}) == len(read) else set()


def _relation_along(
    domain: Domain, heading: tuple[str, int], types: tuple[tuple[str, ...], ...]
) -> tuple[str, int] | None:
    """The relation over ``types`` whose name says a direction along the heading's axis:
    the only one, or the only one named the heading's way (floortile's left and right)."""
    along = []
    for predicate in domain.predicates:
        said = direction(predicate.name)
        typed = tuple(p.types for p in predicate.parameters) == types
        if said is not None and said[0] == heading[0] and typed:
            along.append((predicate.name, said[1]))
    if len(along) > 1:
        along = [(name, way) for name, way in along if way == heading[1]]
    return along[0] if len(along) == 1 else None


def _twins(action: Action, learned: list[Action]) -> list[Action]:
    return [a for a in learned if _signature(a, action) == _signature(action, action)]


def _renamed(literals: Iterable[Literal], twin: Action, action: Action) -> set[Literal]:
    """The twin's literals over its parameters only, in the action's parameter names."""
    names = {p.name: q.name for p, q in zip(twin.parameters, action.parameters, strict=True)}
    return {
        Literal(ground_atom(lit.atom, names), lit.positive)
        for lit in literals
        if all(a in names for a in lit.atom.args)
    }


def _signature(a: Action, untried: Action) -> tuple[object, ...]:
    """What makes two actions twins: the parameter types in order; where the untried
    action's parameters are all of one type (untyped), which says little, their names too
    (depots' lift and load both take ?x ?y ?z ?p: hoist, crate, surface or truck, place)."""
    types = tuple(p.types for p in a.parameters)
    if len({p.types for p in untried.parameters}) < 2:
        return (*types, *(p.name for p in a.parameters))
    return types


def _preconditions(action: Action) -> Iterable[Literal]:
    """The plain literals among a precondition's conjuncts (clauses are not lent)."""
    for part in precondition_parts(action.precondition):
        if isinstance(part, Atom):
            yield Literal(part)
        elif isinstance(part, Not) and isinstance(part.arg, Atom):
            yield Literal(part.arg, positive=False)


def _pattern(literal: Literal, action: Action, constants: Mapping[str, tuple[str, ...]]) -> Pattern:
    types = {p.name: p.types for p in action.parameters}
    slots: list[Slot] = []
    for arg in literal.atom.args:
        if is_variable(arg):
            slots.append(types.get(arg, arg))
        elif arg in constants and _reads(action.name, arg):
            slots.append(OwnConstant(constants[arg]))
        else:
            slots.append(arg)
    return (literal.positive, literal.atom.predicate, tuple(slots))


def _reads(action: str, constant: str) -> bool:
    """Whether the action's name reads the constant: each of its words begins a word of the
    name, or one begins the other over four letters at least (polisher, do-polish)."""
    words = name_words(action)
    own = name_words(constant)
    return bool(own) and all(
        any(min(len(w), len(o)) >= 4 and (w.startswith(o) or o.startswith(w)) for w in words)
        for o in own
    )


def _effect_literals(action: Action) -> Iterable[Literal]:
    """The unconditional effects, an add as a positive literal, a delete as a negative one."""
    for leaf in effect_leaves(action.effect, conditional=False):
        yield Literal(leaf.atom, positive=isinstance(leaf, Add))


def _shared_patterns(
    learned: list[Action],
    read: Callable[[Action], Iterable[Literal]],
    constants: Mapping[str, tuple[str, ...]],
) -> list[Pattern]:
    """The patterns stated by every learned action that could state them (at least two)."""
    stated: Counter[Pattern] = Counter()
    for action in learned:
        stated.update({_pattern(lit, action, constants) for lit in read(action)})
    shared = []
    for pattern, count in stated.items():
        able = sum(1 for action in learned if _fillings(pattern, action, constants))
        if count >= MIN_SHARERS and count == able:
            shared.append(pattern)
    return sorted(shared, key=repr)


def _fillings(
    pattern: Pattern, action: Action, constants: Mapping[str, tuple[str, ...]]
) -> list[tuple[str, ...]]:
    """Each way to fill the pattern's typed places with distinct parameters of exactly
    those types (constants stay; an own constant's place takes the constant of its types
    the action's name reads)."""
    options = [_options(slot, action, constants) for slot in pattern[2]]
    variables = [isinstance(slot, tuple) for slot in pattern[2]]
    found = []
    for combo in product(*options):
        chosen = [name for name, variable in zip(combo, variables, strict=True) if variable]
        if len(set(chosen)) == len(chosen):
            found.append(combo)
    return found


def _options(slot: Slot, action: Action, constants: Mapping[str, tuple[str, ...]]) -> list[str]:
    if isinstance(slot, tuple):
        return [p.name for p in action.parameters if p.types == slot]
    if isinstance(slot, OwnConstant):
        own = [c for c, t in constants.items() if t == slot.types and _reads(action.name, c)]
        return own if len(own) == 1 else []
    return [slot]


def _fitted(
    pattern: Pattern, action: Action, constants: Mapping[str, tuple[str, ...]]
) -> Literal | None:
    fills = _fillings(pattern, action, constants)
    if len(fills) != 1:
        return None
    return Literal(Atom(pattern[1], fills[0]), positive=pattern[0])
