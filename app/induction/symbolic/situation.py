"""Situations: what a state looks like from where one grounding of an action stands, so that
"never seen" can mean a new kind of case, not merely a new state.

In an 8 x 8 RTFM room nearly every state is new (the agent somewhere else, a helmet worn or
not), so a walk to the nearest unseen state wanders. What a move can teach depends on what
it steps onto: an empty cell, a helmet, the dragon with this helmet worn or that. A
situation is the state lifted around the grounding: the atoms over its arguments and the
domain's constants (arguments renamed by position, so kin actions share situations), and,
for each other object tied to those by some atom, the set of its atoms over them and itself
(its *profile*, the object renamed ``?q``). A worn helmet that beats the dragon has the
profile ``{(wearing ?q), (beats ?q g)}``; stepping onto the dragon with it is a situation
no loss has shown. Profiles of static atoms only (a neighbouring cell's adjacency, a helmet
lying elsewhere and what it beats) are left out: they tell where the grounding stands on
the map, and every corner of the map would otherwise be a new situation. A helmet worn
that beats nothing here has no tie to the move: wearing it or none is one case (counting
such objects too, RTFM's mean NES on seeds 0-6 was 210, not 132).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from app.induction.evidence import Transition
from app.pddl.model import Atom, GroundAction

__all__ = ["SeenSituations", "Situation", "StateIndex", "situation"]

# The lifted atoms and the profiles. A repeated argument is renamed once, so (c1, c1) may
# look like (c1, c2): kept so, as repeated objects are rarely what an action needs (with
# the repetition made part of a situation, alfred walked to such groundings and missed its
# goal in 500 steps, reached at NES 80 without).
Situation = tuple[frozenset[Atom], frozenset[frozenset[Atom]]]
WITNESS = "?q"


class StateIndex:
    """A state's atoms by the objects they name (built once per state)."""

    def __init__(
        self, state: Iterable[Atom], constants: frozenset[str], fluents: frozenset[str]
    ) -> None:
        self.constants = constants
        self.fluents = fluents
        self.by_object: dict[str, list[Atom]] = {}
        self.nullary: list[Atom] = []
        for atom in state:
            if not atom.args:
                self.nullary.append(atom)
            for obj in set(atom.args):
                self.by_object.setdefault(obj, []).append(atom)


def situation(index: StateIndex, args: tuple[str, ...]) -> Situation:
    """The situation of the grounding with ``args`` in the indexed state."""
    names: dict[str, str] = {}
    for i, arg in enumerate(args):
        names.setdefault(arg, f"?x{i}")
    for c in index.constants:
        names.setdefault(c, c)
    local: set[Atom] = set(index.nullary)
    others: set[str] = set()
    for anchor in names:
        for atom in index.by_object.get(anchor, ()):
            outside = {a for a in atom.args if a not in names}
            if not outside:
                local.add(_lift(atom, names))
            elif len(outside) == 1:
                others |= outside
    profiles = set()
    for obj in others:
        around = [
            atom
            for atom in index.by_object.get(obj, ())
            if all(a in names or a == obj for a in atom.args)
        ]
        if any(atom.predicate in index.fluents for atom in around):
            profiles.add(frozenset(_lift(atom, {**names, obj: WITNESS}) for atom in around))
    return frozenset(local), frozenset(profiles)


def _lift(atom: Atom, names: dict[str, str]) -> Atom:
    return Atom(atom.predicate, tuple(names.get(a, a) for a in atom.args))


class SeenSituations:
    """The situations in which each action (or its kin: one class per kin group) was tried,
    and whether a grounding stands in a new one."""

    def __init__(
        self,
        transitions: Sequence[Transition],
        classes: Mapping[str, str],
        constants: frozenset[str],
    ) -> None:
        self.classes = classes
        self.constants = constants
        self.fluents = frozenset(
            a.predicate for t in transitions for a in t.before.true_atoms ^ t.after.true_atoms
        )
        self._indexes: dict[frozenset[Atom], StateIndex] = {}
        self.seen = {self._of(t.before.true_atoms, t.action) for t in transitions}

    def is_new(self, state: frozenset[Atom], action: GroundAction) -> bool:
        return self._of(state, action) not in self.seen

    def mark(self, state: frozenset[Atom], action: GroundAction) -> None:
        """Count the grounding in ``state`` as seen (a step already planned)."""
        self.seen.add(self._of(state, action))

    def _of(self, state: frozenset[Atom], action: GroundAction) -> tuple[str, Situation]:
        key = (state, action, self.fluents, self.constants)
        found = _SITUATIONS.get(key)
        if found is None:
            index = self._indexes.get(state)
            if index is None:
                index = self._indexes[state] = StateIndex(state, self.constants, self.fluents)
            found = situation(index, action.args)
            if len(_SITUATIONS) > SITUATION_CACHE:
                _SITUATIONS.clear()
            _SITUATIONS[key] = found
        return self.classes.get(action.name, action.name), found


# Situations computed so far (past transitions, which every exploration call reads again,
# and the searches' queries), until the cache is full and starts over.
SITUATION_CACHE = 50_000
_SITUATIONS: dict[
    tuple[frozenset[Atom], GroundAction, frozenset[str], frozenset[str]], Situation
] = {}
