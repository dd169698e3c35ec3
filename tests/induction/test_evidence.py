"""Reading an outcome from two observations, with and without hidden atoms."""

from __future__ import annotations

import json

from app.induction.evidence import Snapshot, Transition, may_be_silent_success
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


def test_a_failure_is_in_doubt_only_where_a_hidden_atom_could_be_its_effect() -> None:
    seen = frozenset({CLEAR})
    # Nothing hidden: a failure.
    assert not may_be_silent_success(Transition(PICK, Snapshot(seen), Snapshot(seen)))
    # A hidden fact about an object the action does not name is no effect of it.
    elsewhere = Snapshot(seen, frozenset({OTHER}))
    assert not may_be_silent_success(Transition(PICK, elsewhere, elsewhere))
    # A hidden fact over its arguments may have been its effect, as may a nullary one.
    about_a = Snapshot(seen, frozenset({HOLD}))
    assert may_be_silent_success(Transition(PICK, Snapshot(seen), about_a))
    nullary = Snapshot(seen, frozenset({Atom("handempty", ())}))
    assert may_be_silent_success(Transition(PICK, nullary, nullary))
    # An object named twice: an add and a delete of one atom cancel.
    twice = GroundAction("stack", ("a", "a"))
    assert may_be_silent_success(Transition(twice, Snapshot(seen), Snapshot(seen)))


def test_a_failure_is_certain_where_a_sure_effect_was_seen_not_to_happen() -> None:
    # Whether the apple is clean is hidden (it could be an effect), but a pick-up would
    # surely have left it held, and it is seen not held: the pick-up failed.
    seen = frozenset({CLEAR})
    about_a = Snapshot(seen, frozenset({Atom("clean", ("a",))}))
    failed = Transition(PICK, about_a, about_a)
    assert may_be_silent_success(failed)
    assert not may_be_silent_success(failed, frozenset({(HOLD, True)}))
    assert not may_be_silent_success(failed, frozenset({(CLEAR, False)}))
    # A sure effect that is hidden, or that already held, says nothing.
    hidden = Snapshot(seen, frozenset({HOLD}))
    assert may_be_silent_success(Transition(PICK, hidden, hidden), frozenset({(HOLD, True)}))
    assert may_be_silent_success(failed, frozenset({(CLEAR, True)}))
