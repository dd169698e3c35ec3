"""What the learner has seen: executed actions with the observations around them.

The environment never says whether an action failed. A transition *succeeded* when some
atom seen both before and after changed value; otherwise it counts as a failure, which is
the paper's rule (stop at the first action that leaves the state unchanged).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Any

from app.envs.base import Observation
from app.pddl.model import Atom, GroundAction


@dataclass(frozen=True)
class Snapshot:
    """The part of an observation the learner keeps: atoms seen true, atoms not seen."""

    true_atoms: frozenset[Atom]
    hidden: frozenset[Atom] = frozenset()

    @classmethod
    def of(cls, observation: Observation) -> Snapshot:
        return cls(observation.true_atoms, observation.hidden)

    def value(self, atom: Atom) -> bool | None:
        return None if atom in self.hidden else atom in self.true_atoms

    def looks_like(self, state: frozenset[Atom]) -> bool:
        """Whether ``state`` agrees with this view wherever it saw."""
        return (state ^ self.true_atoms) <= self.hidden

    def to_json(self) -> dict[str, list[str]]:
        return {"true": sorted(map(str, self.true_atoms)), "hidden": sorted(map(str, self.hidden))}

    @classmethod
    def from_json(cls, data: dict[str, list[str]]) -> Snapshot:
        return cls(_atoms(data["true"]), _atoms(data["hidden"]))


@dataclass(frozen=True)
class Transition:
    action: GroundAction
    before: Snapshot
    after: Snapshot

    @cached_property
    def shown_changes(self) -> frozenset[Atom]:  # cached: asked of every transition often
        """The atoms seen, before and after, to change value."""
        flipped = self.before.true_atoms ^ self.after.true_atoms
        return flipped - self.before.hidden - self.after.hidden

    @property
    def succeeded(self) -> bool:
        return bool(self.shown_changes)

    def to_json(self) -> dict[str, Any]:
        return {
            "action": str(self.action),
            "before": self.before.to_json(),
            "after": self.after.to_json(),
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Transition:
        return cls(
            ground_action(data["action"]),
            Snapshot.from_json(data["before"]),
            Snapshot.from_json(data["after"]),
        )


def atom_from_text(text: str) -> Atom:
    """``(on a b)`` as written by ``str(Atom)``; names hold no spaces or parentheses."""
    name, *args = text.strip().strip("()").split()
    return Atom(name, tuple(args))


def ground_action(text: str) -> GroundAction:
    atom = atom_from_text(text)
    return GroundAction(atom.predicate, atom.args)


def _atoms(texts: list[str]) -> frozenset[Atom]:
    return frozenset(map(atom_from_text, texts))


def may_be_silent_success(
    transition: Transition, outcome: frozenset[tuple[Atom, bool]] = frozenset()
) -> bool:
    """Whether an action that changed nothing visible may still have succeeded: an object
    repeated among its arguments (an add and a delete of the same atom cancel, as moving
    from a room to itself), or an atom hidden before or after that could be one of its
    effects. An action's effects are over its arguments (and the domain's constants): a
    hidden fact about an object it does not name is no effect of it, so under a partial
    view not every failure is in doubt (a pick-up that failed while the apple in the closed
    fridge was hidden is; a move that failed while that apple was hidden is not). Effects
    quantified over other objects, or naming constants only, are not looked for.
    ``outcome``: atoms with the value a success would surely have left them (a learned
    action's unconditional effects); one seen otherwise after makes the failure certain
    (the pick-up from the closed fridge left the apple visibly not held)."""
    if transition.succeeded:
        return False
    if any(transition.after.value(atom) is (not value) for atom, value in outcome):
        return False
    args = transition.action.args
    return len(set(args)) < len(args) or _hides_an_effect(transition)


@lru_cache(maxsize=1 << 16)
def _hides_an_effect(transition: Transition) -> bool:
    args = set(transition.action.args)
    hidden = transition.before.hidden | transition.after.hidden
    return any(args.issuperset(atom.args) for atom in hidden)
