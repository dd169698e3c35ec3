"""The belief update of PSALM-V (section 3, step 4) and applying one proposal to a tree.

For every statement node phi ever proposed, with P the proposal of this step::

    p' = clip( 1[phi in P] - alpha*1[not-phi in P] )                                 if p = 0
    p' = clip( beta*p + (1-beta)*1[phi in P] - alpha*(1-beta)*1[not-phi in P] )      otherwise

clipped to [0, 1]; ``not-phi`` is the node's negation sibling. A node enters the tree when it
is first proposed, with p = 0 before the step: it starts at 1, or at 0.3 when its negation is
proposed in the same step. A node that is not proposed decays by beta. A node whose negation is
proposed but that was never proposed itself is not created.

Hard evidence (symbolic backends in a deterministic world): a ruled-out node is held at 0 by
every later update while ``respect_ruled_out`` is true; with it false the rule above runs
unchanged (the LLM backends' and noisy environments' setting).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

from app.belief.tree import ActionBelief, Node, NodeKey, Statement, Tree, negation_key

ALPHA = 0.7  # contradiction penalty
BETA = 0.8  # forgetting factor


def _clip(value: float) -> float:
    return min(1.0, max(0.0, value))


def updated_belief(
    p: float,
    proposed: bool,
    negation_proposed: bool,
    alpha: float = ALPHA,
    beta: float = BETA,
) -> float:
    """One step of the rule for one statement node, exactly as written above."""
    hit, contra = float(proposed), float(negation_proposed)
    if p == 0.0:
        return _clip(hit - alpha * contra)
    return _clip(beta * p + (1.0 - beta) * hit - alpha * (1.0 - beta) * contra)


def update_tree(
    tree: Tree,
    proposal: Tree | None,
    ruled_out: frozenset[NodeKey] = frozenset(),
    *,
    alpha: float = ALPHA,
    beta: float = BETA,
    respect_ruled_out: bool = True,
) -> Tree:
    """``tree`` after one step with ``proposal`` (None: nothing proposed, everything decays).

    New nodes are appended in the proposal's order, so node order stays first-proposed.
    """
    offered = proposal.nodes if proposal is not None else ()
    proposed = {n.key for n in offered if isinstance(n, Statement)}
    known = {n.key for n in tree.nodes}
    merged: list[Node] = [*tree.nodes, *(n for n in offered if n.key not in known)]
    nodes: list[Node] = []
    for node in merged:
        if isinstance(node, Statement):
            p = node.belief if node.key in known else 0.0
            p = updated_belief(p, node.key in proposed, negation_key(node) in proposed, alpha, beta)
            if respect_ruled_out and node.key in ruled_out:
                p = 0.0
            node = replace(node, belief=p)
        nodes.append(node)
    return Tree(tree.root, tuple(nodes))


def update_action(
    belief: ActionBelief,
    proposal: tuple[Tree, Tree] | None,
    *,
    alpha: float = ALPHA,
    beta: float = BETA,
    respect_ruled_out: bool = True,
) -> ActionBelief:
    """Both trees of one action after one step (``proposal`` from ``build_trees``)."""
    pre, eff = proposal if proposal is not None else (None, None)

    def step(tree: Tree, offered: Tree | None) -> Tree:
        return update_tree(
            tree,
            offered,
            belief.ruled_out,
            alpha=alpha,
            beta=beta,
            respect_ruled_out=respect_ruled_out,
        )

    return replace(
        belief, precondition=step(belief.precondition, pre), effect=step(belief.effect, eff)
    )


def rule_out(belief: ActionBelief, keys: Iterable[NodeKey]) -> ActionBelief:
    """Hard evidence: ``keys`` (known or not yet proposed) are set and held at 0."""
    ruled_out = belief.ruled_out | {tuple(k) for k in keys}

    def zero(tree: Tree) -> Tree:
        nodes = tuple(
            replace(n, belief=0.0) if isinstance(n, Statement) and n.key in ruled_out else n
            for n in tree.nodes
        )
        return Tree(tree.root, nodes)

    return replace(
        belief,
        precondition=zero(belief.precondition),
        effect=zero(belief.effect),
        ruled_out=ruled_out,
    )
