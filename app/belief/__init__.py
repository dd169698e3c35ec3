"""The domain belief of PSALM-V: per action a precondition tree and an effect tree.

``Belief`` is immutable: ``update`` and ``with_evidence`` return a new belief. See
``tree`` for the node design and keys, ``update`` for the rule, ``sampling`` for how a
concrete domain is drawn, ``serialize`` for the JSON form.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from app.belief.sampling import most_likely, sample, to_domain
from app.belief.serialize import belief_from_json, belief_to_json
from app.belief.tree import (
    EFF,
    PRE,
    ActionBelief,
    Connector,
    NodeKey,
    Statement,
    Tree,
    build_trees,
    literal_key,
    negation_key,
)
from app.belief.update import ALPHA, BETA, rule_out, update_action, updated_belief
from app.pddl.model import Action, Domain


def _lookup(proposal: Mapping[str, Action], name: str) -> Action | None:
    if name in proposal:
        return proposal[name]
    lowered = {k.lower(): v for k, v in proposal.items()}
    return lowered.get(name.lower())


@dataclass(frozen=True)
class Belief:
    """The whole domain belief, one ``ActionBelief`` per skeleton action, in skeleton order."""

    actions: Mapping[str, ActionBelief]

    @classmethod
    def empty(cls, skeleton: Domain) -> Belief:
        return cls({a.name: ActionBelief(a.name, a.parameters) for a in skeleton.actions})

    def update(
        self,
        proposal: Mapping[str, Action],
        *,
        alpha: float = ALPHA,
        beta: float = BETA,
        respect_ruled_out: bool = True,
    ) -> Belief:
        """The belief after one proposal (the proposed ``Action`` per action name).

        An action missing from ``proposal`` has nothing proposed: its nodes decay. Names are
        matched exactly, else case-insensitively; proposed actions unknown to the skeleton are
        ignored. Proposed parameters are renamed by position to the skeleton's.
        """
        out: dict[str, ActionBelief] = {}
        for name, belief in self.actions.items():
            proposed = _lookup(proposal, name)
            trees = build_trees(proposed, belief.parameters) if proposed is not None else None
            out[name] = update_action(
                belief, trees, alpha=alpha, beta=beta, respect_ruled_out=respect_ruled_out
            )
        return Belief(out)

    def with_evidence(self, action: str, ruled_out: Iterable[NodeKey]) -> Belief:
        """Hard evidence: the statement nodes ``ruled_out`` of ``action`` are set to 0 and held
        there by later updates (unless ``update(respect_ruled_out=False)``). Keys not yet in the
        tree are remembered and applied when they are proposed."""
        if action not in self.actions:
            raise KeyError(action)
        return Belief({**self.actions, action: rule_out(self.actions[action], ruled_out)})

    def sample(self, rng: random.Random) -> dict[str, Action]:
        """One Bernoulli draw per statement node, in a stable order (see ``sampling``)."""
        return sample(self.actions.values(), rng)

    def most_likely(self) -> dict[str, Action]:
        """Every statement node with belief >= 0.5."""
        return most_likely(self.actions.values())

    def uncertain_nodes(
        self, low: float = 0.2, high: float = 0.8
    ) -> list[tuple[str, NodeKey, float]]:
        """(action, node, belief) with ``low < belief < high`` (float noise of 1e-9 counts as
        equal, so 0.8 computed as 0.8000000000000002 is not uncertain), in action and tree
        order."""
        eps = 1e-9
        return [
            (name, s.key, s.belief)
            for name, a in self.actions.items()
            for s in a.statements()
            if low + eps < s.belief < high - eps
        ]

    def node_beliefs(self, action: str) -> dict[NodeKey, float]:
        """The belief of every statement node of ``action`` (precondition, then effect)."""
        return {s.key: s.belief for s in self.actions[action].statements()}

    def to_json(self) -> dict[str, Any]:
        return belief_to_json(self.actions)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Belief:
        return cls(belief_from_json(data))


__all__ = [
    "ALPHA",
    "BETA",
    "EFF",
    "PRE",
    "ActionBelief",
    "Belief",
    "Connector",
    "NodeKey",
    "Statement",
    "Tree",
    "build_trees",
    "literal_key",
    "negation_key",
    "to_domain",
    "updated_belief",
]
