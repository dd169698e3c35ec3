"""Belief snapshots drawn as trees: nesting from the node keys, and what changed."""

from __future__ import annotations

from typing import Any

from app.dashboard.belief_tree import action_trees


def snapshot(nodes: dict[tuple[str, ...], float | str]) -> dict[str, Any]:
    pre, eff = [], []
    for key, value in nodes.items():
        node: dict[str, Any] = {"key": list(key)}
        if isinstance(value, str):
            node["connector"] = value
        else:
            node["belief"] = value
        (pre if key[0] == "pre" else eff).append(node)
    action = {"parameters": [{"name": "?x", "types": ["block"]}], "precondition": pre,
              "effect": eff, "ruled_out": [["pre", "(gone ?x)"]]}  # fmt: skip
    return {"actions": {"pick": action}}


def test_nesting_and_changes() -> None:
    before = snapshot({("pre", "(clear ?x)"): 0.5, ("pre", "(old ?x)"): 0.9})
    after = snapshot(
        {
            ("pre", "(clear ?x)"): 0.75,
            ("pre", "or:(or (a ?x) (b ?x))"): "or",
            ("pre", "or:(or (a ?x) (b ?x))", "(a ?x)"): 0.4,
            ("eff", "(holding ?x)"): 1.0,
        }
    )
    (trees,) = action_trees(after, before)
    assert trees.name == "pick" and trees.parameters == "?x - block" and trees.ruled_out == 1
    clear, disjunction = trees.precondition.children
    assert clear.label == "(clear ?x)" and clear.change == 0.25 and not clear.new
    assert disjunction.label == "or" and disjunction.belief is None
    (inner,) = disjunction.children
    assert inner.label == "(a ?x)" and inner.new and inner.percent == 40
    (holding,) = trees.effect.children
    assert holding.new
    assert trees.dropped == ("(old ?x)",)
    assert trees.changed == 4  # one moved, two new, one dropped


def test_a_when_shows_its_condition() -> None:
    belief = snapshot(
        {
            ("eff", "forall:(?q0 - p)"): "forall",
            ("eff", "forall:(?q0 - p)", "when:(and (in ?q0))"): "when",
            ("eff", "forall:(?q0 - p)", "when:(and (in ?q0))", "(out ?q0)"): 0.5,
        }
    )
    belief["actions"]["pick"]["effect"][0]["variables"] = [{"name": "?q0", "types": ["p"]}]
    (trees,) = action_trees(belief, None)
    (forall,) = trees.effect.children
    (when,) = forall.children
    assert forall.label == "forall (?q0)" and when.label == "when (and (in ?q0))"
    assert when.children[0].label == "(out ?q0)"


def test_first_snapshot_has_nothing_to_compare() -> None:
    (trees,) = action_trees(snapshot({("pre", "(clear ?x)"): 0.5}), None)
    (clear,) = trees.precondition.children
    assert not clear.new and clear.change is None and trees.changed == 0
