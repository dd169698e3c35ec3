"""Belief trees: the nodes of one action's precondition and effect, and building them.

Per action there are two trees, a precondition tree and an effect tree, each rooted in an
``and`` connector (the root key is ``("pre",)`` or ``("eff",)``). Two kinds of node:

* **statement nodes** are literals and carry the belief p(phi|a), a Bernoulli probability.
  A precondition literal is an ``Atom``, ``Not(Atom)``, ``Equals`` or ``Not(Equals)``; an
  effect literal is ``Add(atom)`` or ``Delete(atom)``. The model object is kept so that
  sampling rebuilds real formulas.
* **connector nodes** carry no belief: ``and`` (a conjunction nested in an ``or``/``not``),
  ``or`` (children: disjuncts), ``not`` over a compound (one child connector), ``forall`` /
  ``exists`` (children: the conjuncts of the body), ``imply`` (two ``and`` children keyed
  ``if`` and ``then``; kept rather than rewritten as ``or``, so that the most likely domain
  scores the path F1 of a domain written with ``imply``) and, in effects, ``when`` (children:
  the effects under the condition) and ``forall``.

A node key is a tuple of path segments from the root: the root segment, one segment per
connector, and, for a statement, its literal's canonical text. Connector segments:
``or:<text>``, ``and:<text>``, ``not:<text>``, ``imply:<text>`` with the connector's whole
canonical formula (parts flattened and sorted by text), ``if`` / ``then`` below an ``imply``,
``when:<condition>`` with the condition written as an ``and`` of its sorted parts,
``forall:(<vars>)`` / ``exists:(<vars>)`` with the typed variables only (the second
quantifier over the same variables under one parent of a precondition in one proposal is
``forall#2:(<vars>)``, and so on, so that each keeps its own body; universal effects over the
same variables share one node, their bodies being one conjunction). Examples::

    ("pre", "(clear ?x)")
    ("pre", "or:(or (p ?x) (q ?x))", "(p ?x)")
    ("eff", "when:(and (in ?o))", "(at ?o ?to)")
    ("pre", "forall:(?q0 - block)", "imply:(imply (on ?q0 ?x) (clear ?q0))", "then", "(clear ?q0)")

The **negation sibling** of a statement is the opposite literal under the same parent:
``(p ?x)`` and ``(not (p ?x))`` in preconditions, ``Add(p)`` and ``Delete(p)`` in effects.

Normalisation of a proposal (so that equal ideas give equal keys): parameters renamed by
position to the skeleton's names; quantified variables renamed ``?q0, ?q1, ...`` by how many
are in scope (with ``_`` appended when that clashes with a parameter); nested ``and``/``or``
flattened; double negations removed; equality terms sorted; ``imply true b`` is ``b``;
identical literals deduplicated; empty ``and``/``or`` and action costs (``increase``) dropped;
a ``when`` with an empty condition is unconditional; ``when c (when d e)`` becomes
``when (and c d) e`` and ``when c (forall v e)`` becomes ``forall v (when c e)``. A connector
is identified as above: across proposals, the k-th quantifier of a precondition over the same
variables under one parent, and the universal effect over the same variables under one
parent, is the same node whatever its body, so the literals of its body keep their beliefs
while the body changes.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from app.pddl.model import (
    Action,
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
    Not,
    Or,
    TypedName,
    When,
    is_variable,
)
from app.pddl.writer import effect as effect_text
from app.pddl.writer import formula as formula_text
from app.pddl.writer import typed_list

NodeKey = tuple[str, ...]
Literal = Atom | Equals | Not | Add | Delete
PRE, EFF = "pre", "eff"
CONNECTORS = ("and", "or", "not", "imply", "when", "forall", "exists")
Env = dict[str, str]


@dataclass(frozen=True)
class Statement:
    key: NodeKey
    literal: Literal
    belief: float = 1.0


@dataclass(frozen=True)
class Connector:
    key: NodeKey
    kind: str  # one of CONNECTORS
    variables: tuple[TypedName, ...] = ()  # forall / exists
    condition: Formula | None = None  # when: an And of sorted parts


Node = Statement | Connector


@dataclass(frozen=True)
class Tree:
    """One tree's nodes in first-proposed order; a connector precedes its children."""

    root: str
    nodes: tuple[Node, ...] = ()

    def statements(self) -> Iterator[Statement]:
        return (n for n in self.nodes if isinstance(n, Statement))

    def children(self) -> dict[NodeKey, list[Node]]:
        index: dict[NodeKey, list[Node]] = {}
        for node in self.nodes:
            index.setdefault(node.key[:-1], []).append(node)
        return index


@dataclass(frozen=True)
class ActionBelief:
    name: str
    parameters: tuple[TypedName, ...] = ()
    precondition: Tree = Tree(PRE)
    effect: Tree = Tree(EFF)
    ruled_out: frozenset[NodeKey] = frozenset()  # hard evidence: kept at 0

    def statements(self) -> Iterator[Statement]:
        yield from self.precondition.statements()
        yield from self.effect.statements()


# --------------------------------------------------------------------------- literals


def literal_text(literal: Literal) -> str:
    return effect_text(literal) if isinstance(literal, Add | Delete) else formula_text(literal)


def negation(literal: Literal) -> Literal:
    match literal:
        case Add(atom):
            return Delete(atom)
        case Delete(atom):
            return Add(atom)
        case Not(Atom() | Equals() as arg):
            return arg
        case Atom() | Equals():
            return Not(literal)
    raise TypeError(f"not a literal: {literal!r}")


def negation_key(statement: Statement) -> NodeKey:
    """The key of the statement's negation sibling (same parent, opposite literal)."""
    return (*statement.key[:-1], literal_text(negation(statement.literal)))


def literal_key(literal: Literal, root: str | None = None) -> NodeKey:
    """The key of a top-level literal, e.g. ``("pre", "(clear ?x)")`` (equality sorted)."""
    if isinstance(literal, Add | Delete):
        return (root or EFF, effect_text(literal))
    return (root or PRE, formula_text(_normalize(literal, {}, 0, set())))


def _is_literal(f: Formula) -> bool:
    return isinstance(f, Atom | Equals) or (isinstance(f, Not) and isinstance(f.arg, Atom | Equals))


# --------------------------------------------------------------------------- normalisation


def _term(term: str, env: Env) -> str:
    return env.get(term, term) if is_variable(term) else term


def _atom(atom: Atom, env: Env) -> Atom:
    return Atom(atom.predicate, tuple(_term(a, env) for a in atom.args))


def _bind(variables: tuple[TypedName, ...], env: Env, depth: int, reserved: set[str]) -> Env:
    inner = dict(env)
    for i, var in enumerate(variables):
        name = f"?q{depth + i}"
        while name in reserved:
            name += "_"
        inner[var.name] = name
    return inner


def _bound(variables: tuple[TypedName, ...], env: Env) -> tuple[TypedName, ...]:
    return tuple(TypedName(env[v.name], v.types) for v in variables)


def _normalize(f: Formula, env: Env, depth: int, reserved: set[str]) -> Formula:
    match f:
        case Atom():
            return _atom(f, env)
        case Equals(left, right):
            a, b = sorted((_term(left, env), _term(right, env)))
            return Equals(a, b)
        case Not(arg):
            inner = _normalize(arg, env, depth, reserved)
            return inner.arg if isinstance(inner, Not) else Not(inner)
        case And(parts) | Or(parts):
            kind = type(f)
            flat: list[Formula] = []
            for part in parts:
                p = _normalize(part, env, depth, reserved)
                flat.extend(p.parts if isinstance(p, kind) else (p,))
            return flat[0] if len(flat) == 1 else kind(tuple(flat))
        case Imply(a, b):
            return Imply(_normalize(a, env, depth, reserved), _normalize(b, env, depth, reserved))
        case Exists(variables, body) | Forall(variables, body):
            inner_env = _bind(variables, env, depth, reserved)
            body = _normalize(body, inner_env, depth + len(variables), reserved)
            return type(f)(_bound(variables, inner_env), body)
    raise TypeError(f"not a formula: {f!r}")


def _sorted(f: Formula) -> Formula:
    """Parts of every and/or sorted by text and deduplicated, for identity texts."""
    match f:
        case And(parts) | Or(parts):
            texts = {formula_text(s): s for s in map(_sorted, parts)}
            return type(f)(tuple(texts[t] for t in sorted(texts)))
        case Not(arg):
            return Not(_sorted(arg))
        case Imply(a, b):
            return Imply(_sorted(a), _sorted(b))
        case Exists(variables, body) | Forall(variables, body):
            return type(f)(variables, _sorted(body))
    return f


def _conjuncts(f: Formula) -> Iterator[Formula]:
    if isinstance(f, And):
        for part in f.parts:
            yield from _conjuncts(part)
    else:
        yield f


def _condition(f: Formula) -> And:
    """A ``when`` condition as an ``and`` of its flattened, sorted, deduplicated parts."""
    s = _sorted(And(tuple(_conjuncts(f))))
    assert isinstance(s, And)
    return s


def _effects(e: Effect, env: Env, depth: int, reserved: set[str]) -> list[Effect]:
    """The normalised conjuncts of an effect (see the module docstring)."""
    match e:
        case Add(atom):
            return [Add(_atom(atom, env))]
        case Delete(atom):
            return [Delete(_atom(atom, env))]
        case AndEffect(parts):
            return [x for part in parts for x in _effects(part, env, depth, reserved)]
        case ForallEffect(variables, inner):
            inner_env = _bind(variables, env, depth, reserved)
            body = _effects(inner, inner_env, depth + len(variables), reserved)
            return (
                [ForallEffect(_bound(variables, inner_env), AndEffect(tuple(body)))] if body else []
            )
        case When(condition, inner):
            cond = _normalize(condition, env, depth, reserved)
            return [_under(cond, x) for x in _effects(inner, env, depth, reserved)]
    return []  # Increase: action costs are not learned


def _under(cond: Formula, e: Effect) -> Effect:
    if isinstance(cond, And) and not cond.parts:
        return e
    match e:
        case When(inner_cond, inner):
            return When(_condition(And((cond, inner_cond))), inner)
        case ForallEffect(variables, AndEffect(parts)):
            return ForallEffect(variables, AndEffect(tuple(_under(cond, p) for p in parts)))
    return When(_condition(cond), e)


# --------------------------------------------------------------------------- building


def _add(out: dict[NodeKey, Node], node: Node) -> None:
    out.setdefault(node.key, node)


def _quantifier_key(parent: NodeKey, op: str, variables: str, out: dict[NodeKey, Node]) -> NodeKey:
    """``forall:(vars)`` for the first quantifier over ``vars`` under ``parent`` in this
    proposal, ``forall#2:(vars)`` for the second, ...: each keeps its own body, as written."""
    key, n = (*parent, f"{op}:({variables})"), 1
    while key in out:
        n += 1
        key = (*parent, f"{op}#{n}:({variables})")
    return key


def _emit_formula(f: Formula, parent: NodeKey, kind: str, out: dict[NodeKey, Node]) -> None:
    if _is_literal(f):
        assert isinstance(f, Atom | Equals | Not)
        _add(out, Statement((*parent, formula_text(f)), f))
    elif isinstance(f, Not):
        key = (*parent, f"not:{formula_text(_sorted(f))}")
        _add(out, Connector(key, "not"))
        _emit_formula(f.arg, key, "not", out)
    elif isinstance(f, And | Or):
        op = "and" if isinstance(f, And) else "or"
        if (
            len(f.parts) == 1
            or (op == "and" and kind in ("and", "forall", "exists"))
            or (op == "or" and kind == "or")
        ):
            for part in f.parts:
                _emit_formula(part, parent, kind, out)
        elif f.parts:
            key = (*parent, f"{op}:{formula_text(_sorted(f))}")
            _add(out, Connector(key, op))
            for part in f.parts:
                _emit_formula(part, key, op, out)
    elif isinstance(f, Imply):
        if f.antecedent == And(()):
            _emit_formula(f.consequent, parent, kind, out)
        elif f.consequent != And(()):
            key = (*parent, f"imply:{formula_text(_sorted(f))}")
            _add(out, Connector(key, "imply"))
            for segment, part in (("if", f.antecedent), ("then", f.consequent)):
                _add(out, Connector((*key, segment), "and"))
                _emit_formula(part, (*key, segment), "and", out)
    elif isinstance(f, Exists | Forall):
        op = "exists" if isinstance(f, Exists) else "forall"
        key = _quantifier_key(parent, op, typed_list(f.variables), out)
        _add(out, Connector(key, op, f.variables))
        _emit_formula(f.body, key, op, out)


def _emit_effect(e: Effect, parent: NodeKey, out: dict[NodeKey, Node]) -> None:
    match e:
        case Add() | Delete():
            _add(out, Statement((*parent, effect_text(e)), e))
        case AndEffect(parts):
            for part in parts:
                _emit_effect(part, parent, out)
        case When(condition, inner):
            cond = _condition(condition)
            key = (*parent, f"when:{formula_text(cond)}")
            _add(out, Connector(key, "when", condition=cond))
            _emit_effect(inner, key, out)
        case ForallEffect(variables, inner):
            # One node per variable list: (forall v e1) and (forall v e2) is (forall v (and
            # e1 e2)), and a key by content keeps a node's belief when a proposal gains or
            # loses another universal effect before it (a key by order would not).
            key = (*parent, f"forall:({typed_list(variables)})")
            _add(out, Connector(key, "forall", variables))
            _emit_effect(inner, key, out)


def build_trees(action: Action, parameters: tuple[TypedName, ...]) -> tuple[Tree, Tree]:
    """The precondition and effect trees of a proposed action (every belief 1.0).

    ``parameters`` are the skeleton's: the proposal's parameters are renamed to them by
    position (a proposal with extra parameters keeps the extra names).
    """
    env = {p.name: s.name for p, s in zip(action.parameters, parameters, strict=False)}
    reserved = {p.name for p in parameters}
    pre: dict[NodeKey, Node] = {}
    _emit_formula(_normalize(action.precondition, env, 0, reserved), (PRE,), "and", pre)
    eff: dict[NodeKey, Node] = {}
    for part in _effects(action.effect, env, 0, reserved):
        _emit_effect(part, (EFF,), eff)
    return Tree(PRE, tuple(pre.values())), Tree(EFF, tuple(eff.values()))
