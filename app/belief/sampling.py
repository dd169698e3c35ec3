"""Concrete domains from a belief: a Bernoulli sample, or the most likely domain.

Each statement node is kept or dropped on its own (``keep``); connectors are rebuilt from
what survives below them: a connector with no surviving child disappears, an ``and`` / ``or``
with one surviving child collapses to it, an ``imply`` with an empty ``then`` disappears and
with an empty ``if`` becomes its ``then``, a ``when`` or ``forall`` keeps its condition and
variables over the surviving effects. The rebuilt precondition is always an ``And`` and the
effect an ``AndEffect``, children in first-proposed order.

Sampling draws ``rng.random()`` once per statement node, in the stable order of
``Belief.actions``, then precondition nodes before effect nodes, each tree in node order; a
node is kept when the draw is below its belief. The same seed therefore gives the same domain.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterable, Mapping
from dataclasses import replace

from app.belief.tree import ActionBelief, Node, NodeKey, Statement, Tree
from app.pddl.checks import used_requirements
from app.pddl.model import (
    Action,
    Add,
    And,
    AndEffect,
    Delete,
    Domain,
    Effect,
    Exists,
    Forall,
    ForallEffect,
    Formula,
    Imply,
    Not,
    Or,
    When,
)

THRESHOLD = 0.5  # most likely: statement nodes with belief >= 0.5
EPS = 1e-9  # tolerance for float noise of the update (0.5 may arrive as 0.49999999999999994)

Keep = Callable[[Statement], bool]


def _formula(
    node: Node, children: dict[NodeKey, list[Node]], chosen: set[NodeKey]
) -> Formula | None:
    if isinstance(node, Statement):
        literal = node.literal
        return None if node.key not in chosen or isinstance(literal, Add | Delete) else literal
    if node.kind == "imply":  # children: the "if" and "then" conjunctions
        kids = {c.key[-1]: _formula(c, children, chosen) for c in children.get(node.key, [])}
        cond, then = kids.get("if"), kids.get("then")
        return then if then is None or cond is None else Imply(cond, then)
    parts = [
        f for c in children.get(node.key, []) if (f := _formula(c, children, chosen)) is not None
    ]
    if not parts:
        return None
    body: Formula = parts[0] if len(parts) == 1 else And(tuple(parts))
    match node.kind:
        case "or":
            return parts[0] if len(parts) == 1 else Or(tuple(parts))
        case "not":
            return body.arg if isinstance(body, Not) else Not(body)
        case "forall":
            return Forall(node.variables, body)
        case "exists":
            return Exists(node.variables, body)
    return body


def _effect(node: Node, children: dict[NodeKey, list[Node]], chosen: set[NodeKey]) -> Effect | None:
    if isinstance(node, Statement):
        literal = node.literal
        return literal if node.key in chosen and isinstance(literal, Add | Delete) else None
    parts = [
        e for c in children.get(node.key, []) if (e := _effect(c, children, chosen)) is not None
    ]
    if not parts:
        return None
    body = parts[0] if len(parts) == 1 else AndEffect(tuple(parts))
    if node.kind == "when":
        assert node.condition is not None
        return When(node.condition, body)
    return ForallEffect(node.variables, body)


def _roots(tree: Tree) -> tuple[dict[NodeKey, list[Node]], list[Node]]:
    children = tree.children()
    return children, children.get((tree.root,), [])


def rebuild(belief: ActionBelief, chosen: set[NodeKey]) -> Action:
    """The action whose statement nodes are exactly those in ``chosen``."""
    children, top = _roots(belief.precondition)
    pre = [f for n in top if (f := _formula(n, children, chosen)) is not None]
    children, top = _roots(belief.effect)
    eff = [e for n in top if (e := _effect(n, children, chosen)) is not None]
    return Action(belief.name, belief.parameters, And(tuple(pre)), AndEffect(tuple(eff)))


def select(actions: Iterable[ActionBelief], keep: Keep) -> dict[str, Action]:
    """Every action rebuilt from the statements ``keep`` accepts, called in the stable order."""
    out: dict[str, Action] = {}
    for belief in actions:
        chosen = {s.key for s in belief.statements() if keep(s)}
        out[belief.name] = rebuild(belief, chosen)
    return out


def sample(actions: Iterable[ActionBelief], rng: random.Random) -> dict[str, Action]:
    return select(actions, lambda s: rng.random() < s.belief)


def most_likely(actions: Iterable[ActionBelief], threshold: float = THRESHOLD) -> dict[str, Action]:
    return select(actions, lambda s: s.belief >= threshold - EPS)


def to_domain(skeleton: Domain, actions: Mapping[str, Action]) -> Domain:
    """``skeleton`` with its actions replaced by ``actions`` (by name; others kept as they are).

    Requirements the new semantics use (negative or disjunctive preconditions, quantifiers,
    conditional effects, ...) are added to the skeleton's.
    """
    domain = replace(skeleton, actions=tuple(actions.get(a.name, a) for a in skeleton.actions))
    requirements = tuple(dict.fromkeys((*skeleton.requirements, *used_requirements(domain))))
    return replace(domain, requirements=requirements)
