"""An English rendering of a PDDL goal: the task text an environment shows the learner.

Deterministic and deliberately plain. Each top-level conjunct of the goal is one sentence:

- ``(clear a)`` -> "a should be clear."; ``(on-table a)`` -> "a should be on table."
- ``(on a b)`` -> "a should be on b." (a binary predicate whose name is one word)
- anything else: ``(at-robby r1 room2)`` -> "at robby: r1, room2 should hold."
- negations say "should not"; ``or``, ``imply``, ``exists`` and ``forall`` read as
  "at least one of: (...) or (...)", "if ..., then ...", "for some ?x of type t: ...",
  "for every ?x of type t: ...".
"""

from __future__ import annotations

import re

from app.pddl.grounding import conjuncts
from app.pddl.model import (
    OBJECT,
    And,
    Atom,
    Equals,
    Exists,
    Forall,
    Formula,
    Imply,
    Not,
    Or,
    TypedName,
)

__all__ = ["goal_to_text", "predicate_words"]

PREFIX = "Your goal: "

_CAMEL = re.compile(r"(?<=[a-z0-9])(?=[A-Z])")
_SEPARATORS = re.compile(r"[-_\s]+")


def predicate_words(name: str) -> str:
    """``on-table``, ``on_table`` and ``onTable`` all read "on table"."""
    spaced = _CAMEL.sub(" ", name)
    return " ".join(w for w in _SEPARATORS.split(spaced) if w).lower()


def _atom(atom: Atom, positive: bool) -> str:
    words = predicate_words(atom.predicate)
    should = "should" if positive else "should not"
    if len(atom.args) == 1:
        return f"{atom.args[0]} {should} be {words}"
    if len(atom.args) == 2 and " " not in words:
        return f"{atom.args[0]} {should} be {words} {atom.args[1]}"
    if not atom.args:
        return f"{words} {should} hold"
    return f"{words}: {', '.join(atom.args)} {should} hold"


def _variables(variables: tuple[TypedName, ...]) -> str:
    parts = []
    for v in variables:
        types = [t for t in v.types if t != OBJECT]
        parts.append(f"{v.name} of type {' or '.join(types)}" if types else v.name)
    return " and ".join(parts)


def _grouped(f: Formula) -> str:
    text = _clause(f)
    return text if isinstance(f, Atom | Equals) else f"({text})"


def _clause(f: Formula) -> str:
    if isinstance(f, Atom):
        return _atom(f, True)
    if isinstance(f, Equals):
        return f"{f.left} should be the same as {f.right}"
    if isinstance(f, Not):
        inner = f.arg
        if isinstance(inner, Atom):
            return _atom(inner, False)
        if isinstance(inner, Equals):
            return f"{inner.left} should not be the same as {inner.right}"
        return f"it should not be that {_grouped(inner)}"
    if isinstance(f, And):
        if not f.parts:
            return "nothing is required"
        return "all of: " + " and ".join(_grouped(p) for p in f.parts)
    if isinstance(f, Or):
        if not f.parts:
            return "the impossible should hold"
        return "at least one of: " + " or ".join(_grouped(p) for p in f.parts)
    if isinstance(f, Imply):
        return f"if {_grouped(f.antecedent)}, then {_grouped(f.consequent)}"
    quantifier = "some" if isinstance(f, Exists) else "every"
    assert isinstance(f, Exists | Forall)
    return f"for {quantifier} {_variables(f.variables)}: {_grouped(f.body)}"


def goal_to_text(goal: Formula) -> str:
    """The goal in English, one sentence per top-level conjunct, starting "Your goal: "."""
    parts = [p for p in conjuncts(goal) if p != And(())]
    if not parts:
        return PREFIX + "nothing: the goal is already true."
    return PREFIX + " ".join(_clause(p) + "." for p in parts)
