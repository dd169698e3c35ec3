"""Hidden atoms read from the views around them, where no action between could change them.

Under a partial view an atom hidden now was often seen a step before or after. An action
changes only atoms over its own arguments and the domain's constants: that is the shape
of every effect a skeleton without ``:conditional-effects`` allows (a quantified effect
needs that requirement). So an atom hidden at one observation has the value it was seen
with at a neighbouring one, if no action in between names all of its arguments.

The learner reads its transitions through this view. A success whose changes were all
hidden (a walk with the driver's old and new place both masked) then shows them, seen one
step later, and an atom hidden before a failure is known for the failure's explanation.
Only the transitions as observed are stored; this view is recomputed from them, so a
resumed run reads the same.
"""

from __future__ import annotations

from collections.abc import Sequence

from app.induction.evidence import Snapshot, Transition
from app.pddl.model import Atom, Domain, GroundAction

WINDOW = 3  # observations looked at on each side: a masked atom is mostly seen within one
QUANTIFIED = frozenset({":conditional-effects", ":adl"})


def reads_persistence(skeleton: Domain) -> bool:
    """Whether the skeleton's effects are bound to their actions' arguments (no quantified
    effect can reach an object the action does not name)."""
    return not (QUANTIFIED & set(skeleton.requirements))


def persistent_views(skeleton: Domain) -> PersistentViews | None:
    """The view for a run on ``skeleton``, or None where its effects may be quantified."""
    if not reads_persistence(skeleton):
        return None
    return PersistentViews(frozenset(c.name for c in skeleton.constants))


class PersistentViews:
    """The transitions with filled views, for one run. Transitions only grow within a
    run, so the views of all but the last few observations are kept between calls."""

    def __init__(self, constants: frozenset[str] = frozenset(), window: int = WINDOW) -> None:
        self.constants = constants
        self.window = window
        self._raw: tuple[Transition, ...] = ()
        self._filled: list[Snapshot] = []
        self._count = 0  # observations in _raw
        self._read: tuple[Transition, ...] = ()  # what ``of`` returned for _raw

    def of(self, transitions: Sequence[Transition]) -> tuple[Transition, ...]:
        transitions = tuple(transitions)
        same_start = bool(self._raw) and transitions[: len(self._raw)] == self._raw
        if same_start and len(transitions) == len(self._raw):
            return self._read  # asked again in the same step (sampler, semantics, record)
        observations, actions, slots = _chain(transitions)
        keep = 0
        if same_start:
            # Views more than a window before the old end saw all they will ever see.
            keep = max(0, self._count - self.window - 1)
        filled = self._filled[:keep] + [
            self._fill(observations, actions, k) for k in range(keep, len(observations))
        ]
        self._raw, self._filled, self._count = transitions, filled, len(observations)
        self._read = tuple(
            t
            if filled[b] is t.before and filled[a] is t.after
            else Transition(t.action, filled[b], filled[a])
            for t, (b, a) in zip(transitions, slots, strict=True)
        )
        return self._read

    def _fill(
        self, observations: list[Snapshot], actions: list[GroundAction | None], k: int
    ) -> Snapshot:
        view = observations[k]
        if not view.hidden:
            return view
        known_true: set[Atom] = set()
        known: set[Atom] = set()
        for atom in view.hidden:
            value = self._neighbour_value(atom, observations, actions, k)
            if value is not None:
                known.add(atom)
                if value:
                    known_true.add(atom)
        if not known:
            return view
        return Snapshot(view.true_atoms | known_true, view.hidden - known)

    def _neighbour_value(
        self,
        atom: Atom,
        observations: list[Snapshot],
        actions: list[GroundAction | None],
        k: int,
    ) -> bool | None:
        """The atom's value seen nearest before and after ``k`` with no action between that
        may change it; None if neither is seen so, or if the two disagree (something the
        frame rule does not explain happened)."""
        found: set[bool] = set()
        for step in (-1, 1):
            j = k
            for _ in range(self.window):
                if step < 0:
                    between = actions[j - 1] if j > 0 else None
                else:
                    between = actions[j] if j < len(actions) else None
                if between is None or self._may_change(between, atom):
                    break
                j += step
                value = observations[j].value(atom)
                if value is not None:
                    found.add(value)
                    break
        return found.pop() if len(found) == 1 else None

    def _may_change(self, action: GroundAction, atom: Atom) -> bool:
        return set(atom.args) <= set(action.args) | self.constants


def _chain(
    transitions: tuple[Transition, ...],
) -> tuple[list[Snapshot], list[GroundAction | None], list[tuple[int, int]]]:
    """The observations in order, the action between each two (None where a reset or a
    gap breaks the chain, or at either end), and each transition's (before, after)
    indices. A transition continues the chain when its view before equals the last one
    after (a reset brings a new view)."""
    observations: list[Snapshot] = []
    actions: list[GroundAction | None] = []
    slots: list[tuple[int, int]] = []
    for t in transitions:
        if not observations or observations[-1] != t.before:
            if observations:
                actions.append(None)
            observations.append(t.before)
        before = len(observations) - 1
        actions.append(t.action)
        observations.append(t.after)
        slots.append((before, before + 1))
    return observations, actions, slots
