"""Depth-first traversal of formulas and effects, with the variables each node sees."""

from __future__ import annotations

from collections.abc import Iterator

from app.pddl.model import (
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    Effect,
    Equals,
    Exists,
    Forall,
    ForallEffect,
    Formula,
    Imply,
    Increase,
    Not,
    Or,
    When,
)

Scope = frozenset[str]
Node = Formula | Effect


def formula_nodes(formula: Formula, scope: Scope = frozenset()) -> Iterator[tuple[Formula, Scope]]:
    """Every sub-formula with the quantified variables in scope at it."""
    yield formula, scope
    match formula:
        case And(parts) | Or(parts):
            for part in parts:
                yield from formula_nodes(part, scope)
        case Not(arg):
            yield from formula_nodes(arg, scope)
        case Imply(a, b):
            yield from formula_nodes(a, scope)
            yield from formula_nodes(b, scope)
        case Exists(variables, body) | Forall(variables, body):
            yield from formula_nodes(body, scope | {v.name for v in variables})
        case Atom() | Equals():
            pass


def effect_nodes(effect: Effect, scope: Scope = frozenset()) -> Iterator[tuple[Node, Scope]]:
    """Every sub-effect, and every sub-formula of its conditions, with the variables in scope."""
    yield effect, scope
    match effect:
        case AndEffect(parts):
            for part in parts:
                yield from effect_nodes(part, scope)
        case When(condition, inner):
            yield from formula_nodes(condition, scope)
            yield from effect_nodes(inner, scope)
        case ForallEffect(variables, inner):
            yield from effect_nodes(inner, scope | {v.name for v in variables})
        case Add(atom) | Delete(atom):
            yield atom, scope
        case Increase():
            pass
