"""Belief snapshots (app/belief/serialize.py's JSON) as trees to draw, with each statement
node's change since the previous snapshot."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

Json = dict[str, Any]


@dataclass
class TreeNode:
    label: str
    belief: float | None = None  # statements only; connectors carry none
    change: float | None = None  # since the previous snapshot; None: unchanged or no previous
    new: bool = False  # not in the previous snapshot
    children: list[TreeNode] = field(default_factory=list)

    @property
    def percent(self) -> int:
        return round(100 * (self.belief or 0.0))


@dataclass(frozen=True)
class ActionTrees:
    name: str
    parameters: str
    precondition: TreeNode
    effect: TreeNode
    ruled_out: int
    dropped: tuple[str, ...]  # statements the previous snapshot had and this one has not
    changed: int  # statements new or with another belief than before


def action_trees(belief: Json, previous: Json | None) -> list[ActionTrees]:
    actions: Json = belief.get("actions", {})
    before: Json = (previous or {}).get("actions", {})
    return [
        _trees(name, data, before.get(name), previous is not None) for name, data in actions.items()
    ]


def _trees(name: str, data: Json, before: Json | None, compare: bool) -> ActionTrees:
    old = _beliefs(before) if before else {}
    trees = {}
    changed = 0
    for part, root_label in (("precondition", "pre"), ("effect", "eff")):
        root = TreeNode(f"{root_label}: and")
        index: dict[tuple[str, ...], TreeNode] = {(root_label,): root}
        for node in data.get(part, []):
            key = tuple(str(k) for k in node["key"])
            label = _label(node, key)
            item = TreeNode(label)
            if "belief" in node:
                item.belief = float(node["belief"])
                if compare:
                    if key not in old:
                        item.new = True
                        changed += 1
                    elif abs(old[key] - item.belief) > 1e-9:
                        item.change = item.belief - old[key]
                        changed += 1
            index[key] = item
            parent = index.get(key[:-1], root)
            parent.children.append(item)
        trees[part] = root
    now = {tuple(str(k) for k in n["key"]) for p in ("precondition", "effect") for n in data[p]}
    dropped = tuple(sorted(key[-1] for key in old if key not in now))
    parameters = " ".join(
        f"{p['name']} - {' '.join(p.get('types', [])) or 'object'}"
        for p in data.get("parameters", [])
    )
    return ActionTrees(
        name,
        parameters,
        trees["precondition"],
        trees["effect"],
        len(data.get("ruled_out", [])),
        dropped,
        changed + len(dropped),
    )


def _label(node: Json, key: tuple[str, ...]) -> str:
    if "connector" in node:
        variables = node.get("variables")
        suffix = ""
        if variables:
            suffix = " (" + " ".join(str(v.get("name", v)) for v in variables) + ")"
        if node["connector"] == "when" and ":" in key[-1]:
            return "when " + key[-1].split(":", 1)[1]  # the condition, as the key writes it
        return f"{node['connector']}{suffix}"
    return key[-1]


def _beliefs(data: Json) -> dict[tuple[str, ...], float]:
    return {
        tuple(str(k) for k in node["key"]): float(node["belief"])
        for part in ("precondition", "effect")
        for node in data.get(part, [])
        if "belief" in node
    }
