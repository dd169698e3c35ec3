"""The symbolic semantics generator on hand-made transitions with known answers."""

from __future__ import annotations

import pytest

from app.induction.evidence import Snapshot, Transition
from app.induction.symbolic.semantics import (
    Capabilities,
    one_object_parameters,
    propose_semantics,
)
from app.pddl.model import (
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    ForallEffect,
    GroundAction,
    Not,
    Or,
    TypedName,
    When,
)
from app.pddl.parser import parse_domain

DOMAIN = parse_domain(
    """
    (define (domain toy)
      (:requirements :typing :negative-preconditions :conditional-effects
                     :disjunctive-preconditions)
      (:types thing)
      (:predicates (p ?x - thing) (q ?x - thing) (r ?x - thing) (s ?x - thing) (in ?x - thing))
      (:action a :parameters (?x - thing)))
    """
)
OBJECTS = {"thing": ("t1", "t2", "t3"), "object": ("t1", "t2", "t3")}


def atoms(*texts: str) -> frozenset[Atom]:
    out = []
    for text in texts:
        name, arg = text.split()
        out.append(Atom(name, (arg,)))
    return frozenset(out)


def step(arg: str, before: frozenset[Atom], after: frozenset[Atom]) -> Transition:
    from app.pddl.model import GroundAction

    return Transition(GroundAction("a", (arg,)), Snapshot(before), Snapshot(after))


def learned(transitions: list[Transition], caps: Capabilities | None = None):  # type: ignore[no-untyped-def]
    proposal = propose_semantics(DOMAIN, transitions, OBJECTS, capabilities=caps)
    return proposal.actions["a"], proposal.hypotheses["a"]


def test_preconditions_are_what_held_before_every_success_and_effects_the_deltas() -> None:
    action, hypothesis = learned(
        [
            step("t1", atoms("q t1", "r t1", "q t2"), atoms("q t1", "r t1", "s t1", "q t2")),
            step("t2", atoms("q t2", "p t1"), atoms("q t2", "s t2", "p t1")),
        ]
    )
    # (q ?x) held both times; (r ?x) was false before the second success: ruled out.
    assert action.precondition == And((Atom("q", ("?x",)),))
    assert action.effect == AndEffect((Add(Atom("s", ("?x",))),))
    assert hypothesis.successes == 2 and any(
        lit.atom.predicate == "r" for lit in hypothesis.ruled_out
    )


def test_negative_precondition_proposed_when_a_failure_blames_it() -> None:
    transitions = [
        step("t1", atoms("q t1"), atoms("q t1", "s t1")),
        step("t2", atoms("q t2"), atoms("q t2", "s t2")),
        step("t3", atoms("q t3", "p t3"), atoms("q t3", "p t3")),  # fails: (p t3) held
    ]
    action, hypothesis = learned(transitions)
    assert Not(Atom("p", ("?x",))) in action.precondition.parts  # type: ignore[union-attr]
    # (not (r ?x)) also held before every success, but no failure blames it: not proposed.
    assert Not(Atom("r", ("?x",))) not in action.precondition.parts  # type: ignore[union-attr]
    assert hypothesis.confirmed and str(hypothesis.confirmed[0]) == "(not (p ?x))"


def test_a_failure_a_positive_precondition_explains_blames_no_negative_literal() -> None:
    transitions = [
        step("t1", atoms("q t1"), atoms("q t1", "s t1")),
        step("t2", atoms("q t2"), atoms("q t2", "s t2")),
        # fails where (q ?x), needed by every success so far, is false: that says why,
        # and (in t3) being true there is no reason to require (not (in ?x)).
        step("t3", atoms("in t3"), atoms("in t3")),
    ]
    action, _ = learned(transitions)
    parts = action.precondition.parts  # type: ignore[union-attr]
    assert Atom("q", ("?x",)) in parts
    assert Not(Atom("in", ("?x",))) not in parts


def test_without_the_requirement_no_negative_literal_is_proposed() -> None:
    transitions = [
        step("t1", atoms("q t1"), atoms("q t1", "s t1")),
        step("t3", atoms("q t3", "p t3"), atoms("q t3", "p t3")),
    ]
    action, _ = learned(transitions, Capabilities())
    assert all(not isinstance(part, Not) for part in action.precondition.parts)  # type: ignore[union-attr]


def test_conditional_effect_from_differing_deltas() -> None:
    transitions = [
        step("t1", atoms("q t1", "r t1"), atoms("r t1", "s t1")),  # r held: s added
        step("t2", atoms("q t2"), atoms()),  # r did not: s stayed false
    ]
    action, _ = learned(transitions)
    effect = action.effect
    assert isinstance(effect, AndEffect)
    assert Delete(Atom("q", ("?x",))) in effect.parts
    assert When(Atom("r", ("?x",)), Add(Atom("s", ("?x",)))) in effect.parts


def test_disjunctive_precondition_where_the_data_shows_one() -> None:
    transitions = [
        step("t1", atoms("p t1", "r t1"), atoms("p t1", "r t1", "s t1")),
        step("t2", atoms("q t2", "r t2"), atoms("q t2", "r t2", "s t2")),
        step("t3", atoms("r t3"), atoms("r t3")),  # neither p nor q: fails
    ]
    action, hypothesis = learned(transitions)
    parts = action.precondition.parts  # type: ignore[union-attr]
    assert Atom("r", ("?x",)) in parts
    assert Or((Atom("p", ("?x",)), Atom("q", ("?x",)))) in parts
    assert hypothesis.unexplained_failures == 0


def test_universal_conditional_effect_on_objects_that_are_no_parameter() -> None:
    # Moving t1 carries what is in it (t2), not what is not (t3): forall ?q0 when (in ?q0).
    before = atoms("p t1", "in t2", "q t2", "q t3")
    after = atoms("r t1", "in t2", "r t2", "q t3")
    action, _ = learned([step("t1", before, after)])
    effect = action.effect
    assert isinstance(effect, AndEffect)
    quantified = [e for e in effect.parts if isinstance(e, ForallEffect)]
    q = TypedName("?q0", ("thing",))
    assert ForallEffect((q,), When(Atom("in", ("?q0",)), Add(Atom("r", ("?q0",))))) in quantified
    assert any(
        isinstance(e.effect, When) and e.effect.effect == Delete(Atom("q", ("?q0",)))
        for e in quantified
    )


def test_an_action_never_seen_to_succeed_gets_no_semantics() -> None:
    proposal = propose_semantics(DOMAIN, [step("t1", atoms("q t1"), atoms("q t1"))], OBJECTS)
    assert "a" not in proposal.actions
    assert proposal.hypotheses["a"].failures == 1


MAP = parse_domain(
    """
    (define (domain roads)
      (:requirements :typing)
      (:types place)
      (:predicates (at ?x - place) (road ?x ?y - place) (up ?x ?y - place)
                   (down ?x ?y - place))
      (:action go :parameters (?from ?to - place)))
    """
)


def test_a_mirrored_literal_is_proposed_once_in_parameter_order() -> None:
    from app.pddl.model import GroundAction

    # road is symmetric and down is the converse of up in every state seen, so
    # (road ?to ?from) and (down ?to ?from) say nothing that (road ?from ?to), (up ?from ?to)
    # do not: no observation could tell them apart.
    static = {
        Atom("road", ("a", "b")),
        Atom("road", ("b", "a")),
        Atom("road", ("b", "c")),
        Atom("road", ("c", "b")),
        Atom("up", ("a", "b")),
        Atom("down", ("b", "a")),
        Atom("up", ("b", "c")),
        Atom("down", ("c", "b")),
    }

    def go(src: str, dst: str) -> Transition:
        before = frozenset({*static, Atom("at", (src,))})
        after = frozenset({*static, Atom("at", (dst,))})
        return Transition(GroundAction("go", (src, dst)), Snapshot(before), Snapshot(after))

    objects = {"place": ("a", "b", "c"), "object": ("a", "b", "c")}
    proposal = propose_semantics(MAP, [go("a", "b"), go("b", "c")], objects)
    parts = set(proposal.actions["go"].precondition.parts)  # type: ignore[attr-defined]
    assert Atom("road", ("?from", "?to")) in parts and Atom("up", ("?from", "?to")) in parts
    assert Atom("road", ("?to", "?from")) not in parts
    assert Atom("down", ("?to", "?from")) not in parts
    # Still kept as consistent: only the proposal leaves them out.
    kept = {str(lit) for lit in proposal.hypotheses["go"].kept}
    assert "(road ?to ?from)" in kept and "(down ?to ?from)" in kept


def test_a_relation_seen_asymmetric_is_not_mirrored() -> None:
    from app.induction.symbolic.semantics import mirrored_predicates
    from app.pddl.model import GroundAction

    state = frozenset({Atom("road", ("a", "b")), Atom("at", ("a",))})
    after = frozenset({Atom("road", ("a", "b")), Atom("at", ("b",))})
    step_ = Transition(GroundAction("go", ("a", "b")), Snapshot(state), Snapshot(after))
    assert ("road", "road") not in mirrored_predicates(MAP, [step_])


def test_an_effect_with_a_few_unexplained_exceptions_is_kept_as_noise() -> None:
    # Four successes add (s ?x); a fifth, otherwise alike, did not (a robot's slip): no
    # condition separates it, so the effect stays, unconditional, and the note says so.
    transitions = [step(t, atoms(f"q {t}"), atoms(f"q {t}", f"s {t}")) for t in ("t1", "t2", "t3")]
    transitions += [step("t1", atoms("q t1", "p t1"), atoms("q t1", "p t1", "s t1"))]
    transitions += [step("t2", atoms("q t2"), atoms("q t2", "r t2"))]
    action, hypothesis = learned(transitions, Capabilities())
    assert Add(Atom("s", ("?x",))) in action.effect.parts  # type: ignore[union-attr]
    assert any("kept though 1 of 5" in note for note in hypothesis.notes)


def test_an_effect_that_fails_often_is_not_kept() -> None:
    transitions = [step(t, atoms(f"q {t}"), atoms(f"q {t}", f"s {t}")) for t in ("t1", "t2", "t3")]
    transitions += [step(t, atoms(f"q {t}"), atoms(f"q {t}", f"r {t}")) for t in ("t1", "t2")]
    action, hypothesis = learned(transitions, Capabilities())
    assert Add(Atom("s", ("?x",))) not in action.effect.parts  # type: ignore[union-attr]
    assert any("only sometimes" in note for note in hypothesis.notes)


_PARKING = parse_domain(
    """
    (define (domain park) (:requirements :typing) (:types car)
      (:predicates (behind ?c ?d - car) (clear ?c - car))
      (:action park :parameters (?car ?dest - car)))
    """
)


def test_calls_that_bind_two_parameters_to_one_object_are_no_noise_tolerance_for_an_effect() -> (
    None
):
    # (park c c) adds (behind c c): as much (behind ?dest ?car) as (behind ?car ?dest). Four
    # such calls and one (park c1 c2), which added only (behind c1 c2), leave one reading:
    # the exception is not a slip to tolerate, since no call unlike it ever showed it.
    def park(car: str, dest: str) -> Transition:
        before = frozenset({Atom("clear", (car,)), Atom("clear", (dest,))})
        after = frozenset({Atom("behind", (car, dest))})
        return Transition(GroundAction("park", (car, dest)), Snapshot(before), Snapshot(after))

    transitions = [park(c, c) for c in ("c3", "c4", "c5", "c6")] + [park("c1", "c2")]
    objects = {"car": ("c1", "c2", "c3", "c4", "c5", "c6")}
    objects["object"] = objects["car"]
    proposal = propose_semantics(_PARKING, transitions, objects, capabilities=Capabilities())
    effects = proposal.actions["park"].effect.parts  # type: ignore[union-attr]
    assert Add(Atom("behind", ("?car", "?dest"))) in effects
    assert Add(Atom("behind", ("?dest", "?car"))) not in effects
    assert Delete(Atom("clear", ("?car",))) in effects
    assert Delete(Atom("clear", ("?dest",))) in effects


def test_a_literal_hidden_before_every_success_is_not_proposed() -> None:
    # Under a partial view (r ?x) was never seen at a success: nothing says it held.
    hidden = atoms("r t1")
    seen = Transition(
        GroundAction("a", ("t1",)),
        Snapshot(atoms("q t1"), hidden),
        Snapshot(atoms("q t1", "s t1"), hidden),
    )
    action, hypothesis = learned([seen], Capabilities())
    assert action.precondition == And((Atom("q", ("?x",)),))
    assert all(lit.atom.predicate != "r" for lit in hypothesis.kept + hypothesis.ruled_out)


def test_a_sure_failure_that_no_kept_literal_explains_blames_what_was_never_seen() -> None:
    # (r ?x) was hidden at the only success. At t2, (q t2) held and (s t2) was seen not to
    # come (a sure failure): of what it may have lacked, only (r ?x) is left, false there.
    seen = Transition(
        GroundAction("a", ("t1",)),
        Snapshot(atoms("q t1"), atoms("r t1")),
        Snapshot(atoms("q t1", "s t1"), atoms("r t1")),
    )
    hide_r1 = atoms("r t1")
    failed = Transition(
        GroundAction("a", ("t2",)),
        Snapshot(atoms("q t2"), hide_r1),
        Snapshot(atoms("q t2"), hide_r1),
    )
    action, hypothesis = learned([seen, failed], Capabilities())
    assert set(action.precondition.parts) == {Atom("q", ("?x",)), Atom("r", ("?x",))}  # type: ignore[union-attr]
    assert hypothesis.unexplained_failures == 0
    # Nor where an unseen literal was hidden at the failure: that one may be what it lacked.
    r_hidden = Transition(
        GroundAction("a", ("t2",)),
        Snapshot(atoms("q t2"), hide_r1 | atoms("r t2")),
        Snapshot(atoms("q t2"), hide_r1),
    )
    action, _ = learned([seen, r_hidden], Capabilities())
    assert action.precondition == And((Atom("q", ("?x",)),))
    # Not where another view saw (r t1) false, and r never changed: likely false at the
    # success too, so no precondition (the airport that is no airplane).
    action, _ = learned([seen, step("t2", atoms("q t2"), atoms("q t2"))], Capabilities())
    assert action.precondition == And((Atom("q", ("?x",)),))
    # A failure that may have been a success whose change was hidden blames nothing.
    doubtful = Transition(
        GroundAction("a", ("t2",)),
        Snapshot(atoms("q t2"), hide_r1),
        Snapshot(atoms("q t2"), hide_r1 | atoms("s t2")),
    )
    action, _ = learned([seen, doubtful], Capabilities())
    assert action.precondition == And((Atom("q", ("?x",)),))
    # Nor does one where a kept literal was hidden: that one may be what it lacked.
    hidden_kept = Transition(
        GroundAction("a", ("t2",)),
        Snapshot(frozenset(), hide_r1 | atoms("q t2")),
        Snapshot(frozenset(), hide_r1),
    )
    action, _ = learned([seen, hidden_kept], Capabilities())
    assert action.precondition == And((Atom("q", ("?x",)),))


def test_a_constant_atom_is_no_effect_where_the_parameter_atom_explains_the_change() -> None:
    """(held ?x) and (held gem) are one ground atom when ?x is gem: the delete seen then is
    the parameter atom's, not a second unconditional (not (held gem))."""
    from app.pddl.model import GroundAction

    domain = parse_domain(
        """
        (define (domain gems)
          (:requirements :typing :conditional-effects)
          (:types thing)
          (:constants gem - thing)
          (:predicates (held ?x - thing) (shiny ?x - thing))
          (:action drop :parameters (?x - thing)))
        """
    )

    def drop(arg: str, before: list[str], after: list[str]) -> Transition:
        parse = [Atom(t.split()[0], (t.split()[1],)) for t in (*before, *after)]
        b, a = frozenset(parse[: len(before)]), frozenset(parse[len(before) :])
        return Transition(GroundAction("drop", (arg,)), Snapshot(b), Snapshot(a))

    transitions = [
        drop("gem", ["held gem"], ["shiny gem"]),
        drop("t1", ["held t1"], ["shiny gem"]),  # dropping anything makes the gem shine
        drop("t2", ["held t2", "shiny gem"], ["shiny gem"]),
    ]
    objects = {"thing": ("gem", "t1", "t2"), "object": ("gem", "t1", "t2")}
    action = propose_semantics(domain, transitions, objects).actions["drop"]
    effects = set(action.effect.parts)  # type: ignore[union-attr]
    assert Delete(Atom("held", ("?x",))) in effects
    assert not any(Atom("held", ("gem",)) in (getattr(e, "atom", None), e) for e in effects)
    assert not any(isinstance(e, When) and "held" in str(e.effect) for e in effects), effects
    # A change of the constant atom that no parameter atom explains is still learned.
    assert Add(Atom("shiny", ("gem",))) in effects, effects


def test_the_sure_outcome_of_a_learned_action_is_its_unconditional_effects_grounded() -> None:
    move = parse_domain(
        """
        (define (domain rooms)
          (:requirements :typing :conditional-effects)
          (:types room)
          (:predicates (at ?r - room) (lit ?r - room) (seen ?r - room))
          (:action go :parameters (?from - room ?to - room)))
        """
    )
    kitchen = frozenset({Atom("at", ("hall",))})
    went = Transition(
        GroundAction("go", ("hall", "kitchen")),
        Snapshot(kitchen),
        Snapshot(frozenset({Atom("at", ("kitchen",)), Atom("seen", ("kitchen",))})),
    )
    proposal = propose_semantics(move, [went], {"room": ("hall", "kitchen")})
    hypothesis = proposal.hypotheses["go"]
    action = move.action("go")
    assert hypothesis.sure_outcome(action, GroundAction("go", ("kitchen", "hall"))) == {
        (Atom("at", ("hall",)), True),
        (Atom("at", ("kitchen",)), False),
        (Atom("seen", ("hall",)), True),
    }
    # A room to itself: the add wins over the delete of the same atom, as in PDDL.
    assert hypothesis.sure_outcome(action, GroundAction("go", ("hall", "hall"))) == {
        (Atom("at", ("hall",)), True),
        (Atom("seen", ("hall",)), True),
    }


def test_a_hypothesis_is_learned_again_only_when_its_inputs_change(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from app.induction.symbolic import semantics

    first = step("t1", atoms("q t1", "r t1"), atoms("q t1", "r t1", "s t1"))
    second = step("t2", atoms("q t2"), atoms("q t2", "s t2"))
    calls: list[int] = []
    learn = semantics.learn_action

    def counting(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(len(args[2]))
        return learn(*args, **kwargs)

    memo = semantics._LastLearned()
    monkeypatch.setattr(semantics, "learn_action", counting)
    caps = Capabilities.of(DOMAIN)
    action = DOMAIN.action("a")
    once = memo.learn(DOMAIN, action, [first], OBJECTS, caps, frozenset())
    again = memo.learn(DOMAIN, action, [first], OBJECTS, caps, frozenset())
    # Equal transitions read back (new objects) are the same input.
    copy = Transition.from_json(first.to_json())
    assert copy is not first and copy == first
    read_back = memo.learn(DOMAIN, action, [copy], OBJECTS, caps, frozenset())
    assert calls == [1] and once is again is read_back
    two = memo.learn(DOMAIN, action, [first, second], OBJECTS, caps, frozenset())
    other_objects = {**OBJECTS, "thing": ("t1", "t2")}
    memo.learn(DOMAIN, action, [first], other_objects, caps, frozenset())
    assert calls == [1, 2, 1]
    assert two == learn(DOMAIN, action, [first, second], OBJECTS, caps, frozenset())
    assert two.precondition != once.precondition  # (r ?x) ruled out by the second


def test_parameters_that_named_one_object_in_every_success_are_reported() -> None:
    # Boarding at floor n0 with the load n0: nothing told ?f from ?n1 until a board at
    # floor n2 with the load still n0. A failure tells nothing of it.
    lift = parse_domain(
        """
        (define (domain lift)
          (:requirements :strips)
          (:predicates (at ?f) (load ?n) (inside ?p))
          (:action board :parameters (?p ?f ?n1))
          (:action stop :parameters (?f)))
        """
    )

    def board(p: str, f: str, n1: str, worked: bool = True) -> Transition:
        before = Snapshot(frozenset({Atom("at", (f,)), Atom("load", (n1,))}))
        after = before.true_atoms | ({Atom("inside", (p,))} if worked else set())
        return Transition(GroundAction("board", (p, f, n1)), before, Snapshot(after))

    first = [board("p1", "n0", "n0"), board("p2", "n2", "n2", worked=False)]
    assert one_object_parameters(lift, first) == {"board": [["?f", "?n1"]]}
    assert one_object_parameters(lift, [*first, board("p2", "n2", "n0")]) == {}
