"""Lifted literals: the hypothesis space of the symbolic learner.

For an action, a *lifted atom* is a predicate applied to the action's parameters (distinct,
type-compatible) or to domain constants, optionally with extra variables ``?q0, ?q1`` for
quantified effects. A binding of the parameters (from an executed ground action) turns each
lifted atom into one ground atom, so observations give each lifted literal a value:
true, false, or unknown when the environment hid that atom.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from itertools import permutations, product
from typing import TYPE_CHECKING

from app.pddl.model import (
    Action,
    Atom,
    Domain,
    Equals,
    Formula,
    GroundAction,
    Not,
    Predicate,
    TypedName,
    TypeHierarchy,
    is_variable,
)

if TYPE_CHECKING:
    from app.induction.evidence import Transition


@dataclass(frozen=True)
class Literal:
    """A lifted atom, or its negation, or a (dis)equality of two parameters."""

    atom: Atom
    positive: bool = True
    equality: bool = False  # atom is then ("=", (?a, ?b))

    def formula(self) -> Formula:
        base: Formula = Equals(*self.atom.args) if self.equality else self.atom
        return base if self.positive else Not(base)

    def negated(self) -> Literal:
        return Literal(self.atom, not self.positive, self.equality)

    def __str__(self) -> str:
        text = f"(= {' '.join(self.atom.args)})" if self.equality else str(self.atom)
        return text if self.positive else f"(not {text})"


def compatible(hierarchy: TypeHierarchy, have: tuple[str, ...], slot: tuple[str, ...]) -> bool:
    """Whether a term typed ``have`` may fill ``slot``: one type is a subtype of the other."""
    return any(hierarchy.is_subtype(h, s) or hierarchy.is_subtype(s, h) for h in have for s in slot)


def lifted_atoms(
    domain: Domain, terms: tuple[TypedName, ...], *, must_use: frozenset[str] = frozenset()
) -> list[Atom]:
    """Every predicate over distinct ``terms`` (parameters, constants), type-compatible.

    ``must_use`` names terms of which every returned atom must mention at least one (used
    for the extra variable of a quantified effect).
    """
    hierarchy = domain.type_hierarchy
    out: list[Atom] = []
    for predicate in domain.predicates:
        for combo in fillings(predicate, terms, hierarchy):
            if must_use and must_use.isdisjoint(combo):
                continue
            out.append(Atom(predicate.name, combo))
    return out


def fillings(
    predicate: Predicate, terms: tuple[TypedName, ...], hierarchy: TypeHierarchy
) -> Iterator[tuple[str, ...]]:
    """Each way to fill the predicate's places with distinct, type-compatible ``terms``
    (their names), in the terms' order."""
    if predicate.arity == 0:
        yield ()
        return
    slots = [
        [t.name for t in terms if compatible(hierarchy, t.types, p.types)]
        for p in predicate.parameters
    ]
    for combo in product(*slots):
        if len(set(combo)) == len(combo):
            yield combo


def action_terms(domain: Domain, action: Action) -> tuple[TypedName, ...]:
    """The terms an action's literals may use: its parameters, then the domain constants."""
    return (*action.parameters, *domain.constants)


def literals_of(atoms: Sequence[Atom], *, negative: bool) -> list[Literal]:
    """Each atom as a literal, then (if ``negative``) each atom's negation."""
    found = [Literal(a) for a in atoms]
    return found + [Literal(a, positive=False) for a in atoms] if negative else found


def candidate_literals(
    domain: Domain, action: Action, *, negative: bool, equality: bool
) -> list[Literal]:
    """The precondition hypothesis space of ``action`` allowed by the requirements (a new
    list each call; the space of a skeleton's action is built once, as every module asks
    for it at every step)."""
    key = (id(domain), id(action), negative, equality)
    cached = _CANDIDATES.get(key)
    if cached is None or cached[0] is not domain or cached[1] is not action:
        if len(_CANDIDATES) > 1024:
            _CANDIDATES.clear()
        cached = (domain, action, _candidate_literals(domain, action, negative, equality))
        _CANDIDATES[key] = cached
    return list(cached[2])


_CANDIDATES: dict[tuple[int, int, bool, bool], tuple[Domain, Action, list[Literal]]] = {}


def _candidate_literals(
    domain: Domain, action: Action, negative: bool, equality: bool
) -> list[Literal]:
    literals = literals_of(lifted_atoms(domain, action_terms(domain, action)), negative=negative)
    if equality:
        hierarchy = domain.type_hierarchy
        for a, b in permutations(action.parameters, 2):
            if a.name < b.name and compatible(hierarchy, a.types, b.types):
                literals.append(Literal(Atom("=", (a.name, b.name)), False, True))
    return literals


def binding(action: Action, ground: GroundAction) -> dict[str, str]:
    return dict(zip((p.name for p in action.parameters), ground.args, strict=True))


def ground_atom(atom: Atom, bindings: Mapping[str, str]) -> Atom:
    return Atom(
        atom.predicate, tuple(bindings.get(a, a) if is_variable(a) else a for a in atom.args)
    )


def literal_value(
    literal: Literal,
    bindings: Mapping[str, str],
    true_atoms: frozenset[Atom],
    hidden: frozenset[Atom],
) -> bool | None:
    """The literal's truth in an observation, ``None`` when the environment hid it."""
    if literal.equality:
        left, right = (bindings.get(t, t) for t in literal.atom.args)
        return (left == right) == literal.positive
    ground = ground_atom(literal.atom, bindings)
    if ground in hidden:
        return None
    return (ground in true_atoms) == literal.positive


def false_before(
    action: Action, literals: Iterable[Literal], transition: Transition
) -> list[Literal]:
    """The literals seen false just before ``transition``, under its binding."""
    b = binding(action, transition.action)
    before = transition.before
    return [
        lit for lit in literals if literal_value(lit, b, before.true_atoms, before.hidden) is False
    ]
