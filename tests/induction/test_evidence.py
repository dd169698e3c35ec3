"""Reading an outcome from two observations, with and without hidden atoms."""

from __future__ import annotations

import json

from app.induction.evidence import Snapshot, Transition
from app.pddl.model import Atom, GroundAction

HOLD = Atom("holding", ("a",))
CLEAR = Atom("clear", ("a",))
OTHER = Atom("clear", ("b",))
PICK = GroundAction("pick-up", ("a",))


def test_a_visible_change_is_a_success() -> None:
    t = Transition(PICK, Snapshot(frozenset({CLEAR})), Snapshot(frozenset({HOLD})))
    assert t.succeeded


def test_no_visible_change_is_not_a_success() -> None:
    assert not Transition(
        PICK, Snapshot(frozenset({CLEAR})), Snapshot(frozenset({CLEAR}))
    ).succeeded
    # A change seen only on one side (hidden on the other) is not seen to happen.
    hidden_after = Snapshot(frozenset({CLEAR}) - {CLEAR}, frozenset({CLEAR}))
    assert not Transition(PICK, Snapshot(frozenset({CLEAR})), hidden_after).succeeded


def test_transitions_round_trip_through_json() -> None:
    t = Transition(
        PICK, Snapshot(frozenset({CLEAR}), frozenset({OTHER})), Snapshot(frozenset({HOLD}))
    )
    assert Transition.from_json(json.loads(json.dumps(t.to_json()))) == t
