"""JSON form of a belief: lossless, stable key order, plain JSON types only.

Layout::

    {"format": "psalmv-belief", "version": 1,
     "actions": {"<name>": {"parameters": [{"name": "?x", "types": ["block"]}],
                            "precondition": [<node>, ...], "effect": [<node>, ...],
                            "ruled_out": [[<segment>, ...], ...]}}}

A node is ``{"key": [...], "literal": <formula>, "belief": p}`` (statement) or
``{"key": [...], "connector": "or", "variables": [...], "condition": <formula>}`` (connector;
``variables`` only for forall/exists, ``condition`` only for when). Nodes keep tree order;
actions keep the belief's order; ``ruled_out`` is sorted. Formulas are tagged objects:
``{"op": "atom", "predicate": "on", "args": ["?x", "?y"]}``, ``{"op": "=", "left", "right"}``,
``{"op": "not", "arg"}``, ``{"op": "and"|"or", "parts"}``, ``{"op": "imply", "if", "then"}``,
``{"op": "exists"|"forall", "variables", "body"}``, ``{"op": "add"|"delete", "atom"}``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from app.belief.tree import (
    CONNECTORS,
    EFF,
    PRE,
    ActionBelief,
    Connector,
    Literal,
    Node,
    Statement,
    Tree,
)
from app.pddl.model import (
    Add,
    And,
    Atom,
    Delete,
    Equals,
    Exists,
    Forall,
    Formula,
    Imply,
    Not,
    Or,
    TypedName,
)

FORMAT = "psalmv-belief"
VERSION = 1

Json = dict[str, Any]


def _typed(names: tuple[TypedName, ...]) -> list[Json]:
    return [{"name": n.name, "types": list(n.types)} for n in names]


def _untyped(data: list[Json]) -> tuple[TypedName, ...]:
    return tuple(TypedName(str(d["name"]), tuple(str(t) for t in d["types"])) for d in data)


def formula_to_json(f: Formula | Add | Delete) -> Json:
    match f:
        case Atom(predicate, args):
            return {"op": "atom", "predicate": predicate, "args": list(args)}
        case Equals(left, right):
            return {"op": "=", "left": left, "right": right}
        case Not(arg):
            return {"op": "not", "arg": formula_to_json(arg)}
        case And(parts) | Or(parts):
            op = "and" if isinstance(f, And) else "or"
            return {"op": op, "parts": [formula_to_json(p) for p in parts]}
        case Imply(a, b):
            return {"op": "imply", "if": formula_to_json(a), "then": formula_to_json(b)}
        case Exists(variables, body) | Forall(variables, body):
            op = "exists" if isinstance(f, Exists) else "forall"
            return {"op": op, "variables": _typed(variables), "body": formula_to_json(body)}
        case Add(atom) | Delete(atom):
            op = "add" if isinstance(f, Add) else "delete"
            return {"op": op, "atom": formula_to_json(atom)}
    raise TypeError(f"cannot serialise {f!r}")


def formula_from_json(data: Json) -> Formula | Add | Delete:
    op = data.get("op")
    if op == "atom":
        return Atom(str(data["predicate"]), tuple(str(a) for a in data["args"]))
    if op == "=":
        return Equals(str(data["left"]), str(data["right"]))
    if op == "not":
        return Not(_formula(data["arg"]))
    if op in ("and", "or"):
        parts = tuple(_formula(p) for p in data["parts"])
        return And(parts) if op == "and" else Or(parts)
    if op == "imply":
        return Imply(_formula(data["if"]), _formula(data["then"]))
    if op in ("exists", "forall"):
        kind = Exists if op == "exists" else Forall
        return kind(_untyped(data["variables"]), _formula(data["body"]))
    if op in ("add", "delete"):
        atom = _formula(data["atom"])
        if not isinstance(atom, Atom):
            raise ValueError(f"{op} needs an atom, got {data['atom']!r}")
        return Add(atom) if op == "add" else Delete(atom)
    raise ValueError(f"unknown formula op {op!r}")


def _formula(data: Json) -> Formula:
    f = formula_from_json(data)
    if isinstance(f, Add | Delete):
        raise ValueError(f"an effect where a formula belongs: {data!r}")
    return f


def _node_to_json(node: Node) -> Json:
    if isinstance(node, Statement):
        return {
            "key": list(node.key),
            "literal": formula_to_json(node.literal),
            "belief": node.belief,
        }
    out: Json = {"key": list(node.key), "connector": node.kind}
    if node.variables:
        out["variables"] = _typed(node.variables)
    if node.condition is not None:
        out["condition"] = formula_to_json(node.condition)
    return out


def _node_from_json(data: Json) -> Node:
    key = tuple(str(s) for s in data["key"])
    if "connector" not in data:
        literal = formula_from_json(data["literal"])
        if not isinstance(literal, Atom | Equals | Not | Add | Delete):
            raise ValueError(f"a statement must be a literal: {data['literal']!r}")
        belief = float(data["belief"])
        if not 0.0 <= belief <= 1.0:
            raise ValueError(f"belief {belief} outside [0, 1] at {key}")
        lit: Literal = literal
        return Statement(key, lit, belief)
    kind = str(data["connector"])
    if kind not in CONNECTORS:
        raise ValueError(f"unknown connector {kind!r} at {key}")
    condition = _formula(data["condition"]) if "condition" in data else None
    return Connector(key, kind, _untyped(data.get("variables", [])), condition)


def _tree_to_json(tree: Tree) -> list[Json]:
    return [_node_to_json(n) for n in tree.nodes]


def _tree_from_json(root: str, data: list[Json]) -> Tree:
    nodes = tuple(_node_from_json(d) for d in data)
    for node in nodes:
        if not node.key or node.key[0] != root:
            raise ValueError(f"node {node.key} outside the {root!r} tree")
    return Tree(root, nodes)


def belief_to_json(actions: Mapping[str, ActionBelief]) -> Json:
    return {
        "format": FORMAT,
        "version": VERSION,
        "actions": {
            name: {
                "parameters": _typed(a.parameters),
                "precondition": _tree_to_json(a.precondition),
                "effect": _tree_to_json(a.effect),
                "ruled_out": [list(k) for k in sorted(a.ruled_out)],
            }
            for name, a in actions.items()
        },
    }


def belief_from_json(data: Mapping[str, Any]) -> dict[str, ActionBelief]:
    if data.get("format") != FORMAT or data.get("version") != VERSION:
        raise ValueError(f"not a {FORMAT} v{VERSION} document")
    out: dict[str, ActionBelief] = {}
    for name, a in data["actions"].items():
        out[str(name)] = ActionBelief(
            str(name),
            _untyped(a["parameters"]),
            _tree_from_json(PRE, a["precondition"]),
            _tree_from_json(EFF, a["effect"]),
            frozenset(tuple(str(s) for s in k) for k in a["ruled_out"]),
        )
    return out
