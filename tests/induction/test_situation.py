"""Situations: a state lifted around one grounding, so that a new kind of case, not merely a
new state, counts as never seen."""

from __future__ import annotations

from app.induction.evidence import Snapshot, Transition
from app.induction.symbolic.situation import SeenSituations, StateIndex, situation
from app.pddl.model import Atom, GroundAction

# A corridor c1..c5 (right moves), helmets h1 (beats the dragon g) and h2, the dragon on c5.
GRID = [f"(right c{i} c{i + 1})" for i in range(1, 5)] + ["(beats h1 g)", "(dragon-at g c5)"]
FLUENTS = frozenset({"at", "wearing", "helmet-at"})


def atom(text: str) -> Atom:
    name, *args = text.strip("()").split()
    return Atom(name, tuple(args))


def state(*texts: str) -> frozenset[Atom]:
    return frozenset(atom(t) for t in (*GRID, *texts))


def of(s: frozenset[Atom], *args: str):  # type: ignore[no-untyped-def]
    return situation(StateIndex(s, frozenset({"g"}), FLUENTS), args)


def test_a_plain_step_looks_the_same_anywhere_on_the_map() -> None:
    # c1 -> c2 and c2 -> c3: other cells next to them, a helmet lying elsewhere: same case.
    here = of(state("(at c1)", "(helmet-at h2 c4)"), "c1", "c2")
    there = of(state("(at c2)", "(helmet-at h2 c5)"), "c2", "c3")
    assert here == there


def test_stepping_onto_a_helmet_is_a_new_case() -> None:
    plain = of(state("(at c1)"), "c1", "c2")
    onto_helmet = of(state("(at c1)", "(helmet-at h2 c2)"), "c1", "c2")
    assert plain != onto_helmet


def test_which_helmet_is_worn_at_the_dragon_matters_by_what_it_beats() -> None:
    with_h1 = of(state("(at c4)", "(wearing h1)"), "c4", "c5")
    with_h2 = of(state("(at c4)", "(wearing h2)"), "c4", "c5")
    bare = of(state("(at c4)"), "c4", "c5")
    assert with_h1 != with_h2 and with_h1 != bare
    # h2 beats nothing here: nothing ties it to the move, so wearing it is as wearing none.
    assert with_h2 == bare
    # The helmet that beats the dragon, worn: its profile names both facts.
    assert frozenset({atom("(wearing ?q)"), atom("(beats ?q g)")}) in with_h1[1]


def test_kin_share_what_they_have_seen() -> None:
    before = state("(at c1)")
    after = state("(at c2)")
    moved = Transition(GroundAction("right", ("c1", "c2")), Snapshot(before), Snapshot(after))
    as_kin = SeenSituations([moved], {"right": "left", "left": "left"}, frozenset({"g"}))
    alone = SeenSituations([moved], {}, frozenset({"g"}))
    left = GroundAction("left", ("c1", "c2"))  # the same lifted case, by a kin action
    assert not as_kin.is_new(before, left)
    assert alone.is_new(before, left)
    assert not alone.is_new(state("(at c2)"), GroundAction("right", ("c2", "c3")))
