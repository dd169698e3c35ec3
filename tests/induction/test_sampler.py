"""The symbolic explorer on hand-made situations: which ground action it tries next."""

from __future__ import annotations

import random

from app.belief import Belief, to_domain
from app.induction.evidence import Snapshot, Transition
from app.induction.lifting import Literal, binding, candidate_literals, literal_value
from app.induction.modules import SamplingContext
from app.induction.symbolic.approach import way_to_test
from app.induction.symbolic.places import signature_named
from app.induction.symbolic.sampler import (
    CHAINED_AFTER,
    NAMED_PRIOR,
    RETRIES_UNDER_MASK,
    SIGNATURE_PRIOR,
    _approach_test,
    _candidates,
    _compile,
    _Failures,
    _fits,
    _initial_named,
    _local_to,
    _name_prior,
    _path_to_novelty,
    _Schema,
    _schemas,
    _state_keys,
    _TrueLiterals,
    _undo_tries,
    _unseen_state,
    explore,
    local_constants,
)
from app.induction.symbolic.semantics import propose_semantics
from app.pddl.grounding import ObjectTable
from app.pddl.model import Atom, Domain, GroundAction, Problem, TypedName
from app.pddl.parser import parse_domain, parse_problem
from app.pddl.simulator import Simulator
from tests.conftest import BENCHMARKS

# Untyped, parameters named ?x ?y ?z: nothing but the observations says which object is what.
DOMAIN = parse_domain(
    """
    (define (domain depot)
      (:requirements :strips)
      (:predicates (truck ?x) (crate ?x) (place ?x) (at ?x ?y) (on ?x ?y) (clear ?x))
      (:action drive :parameters (?x ?y ?z)))
    """
)
NAMES = ("t1", "c1", "c2", "p1", "p2")
INIT = frozenset(
    {
        Atom("truck", ("t1",)),
        Atom("crate", ("c1",)),
        Atom("crate", ("c2",)),
        Atom("place", ("p1",)),
        Atom("place", ("p2",)),
        Atom("at", ("t1", "p1")),
        Atom("at", ("c1", "p1")),
        Atom("at", ("c2", "p1")),
        Atom("on", ("c1", "c2")),
        Atom("clear", ("c1",)),
    }
)


def untyped_context(
    skeleton: Domain,
    names: tuple[str, ...],
    state: frozenset[Atom],
    goal: Atom,
    transitions: list[Transition],
) -> SamplingContext:
    """What the explorer sees in an untyped skeleton, with semantics proposed from
    ``transitions`` and believed."""
    objects = tuple(TypedName(n, ("object",)) for n in names)
    proposal = propose_semantics(skeleton, transitions, {"object": names})
    return SamplingContext(
        skeleton=skeleton,
        problem=Problem("p", skeleton.name, objects, state, goal),
        # The belief after this one proposal: the walks use what is believed.
        belief=Belief.empty(skeleton).update(proposal.actions),
        transitions=transitions,
        proposal=proposal,
        seed=0,
        prospection=True,
        planner_timeout_s=5.0,
    )


def context(transitions: list[Transition]) -> SamplingContext:
    return untyped_context(DOMAIN, NAMES, INIT, Atom("at", ("t1", "p2")), transitions)


def failed(*args: str) -> Transition:
    return Transition(GroundAction("drive", args), Snapshot(INIT), Snapshot(INIT))


def test_each_failure_pushes_the_explorer_towards_what_it_lacked() -> None:
    # Crates sit on crates and stand at places: the groundings that relate most objects
    # look best at first. Once they have failed, what they lacked is suspected.
    history = [failed("c1", "c2", "p1"), failed("c2", "p1", "p2"), failed("c1", "p1", "p2")]
    trajectory = explore(context(history), random.Random(0))
    first = trajectory.actions[0]
    assert first.name == "drive" and first not in [t.action for t in history]
    # Crates as ?x failed three times, with every relation a crate has: try another kind.
    assert first.args[0] not in {"c1", "c2"}


def test_a_grounding_no_better_than_a_failure_in_the_same_state_is_not_tried() -> None:
    history = [failed("t1", "p1", "p2")]
    for _ in range(3):
        trajectory = explore(context(history), random.Random(1))
        action = trajectory.actions[0]
        # Whatever it tries next makes true some literal that was false at the failure.
        assert action != GroundAction("drive", ("t1", "p1", "p2"))
        history.append(failed(*action.args))


ROOMS = parse_domain(
    """
    (define (domain rooms)
      (:requirements :strips)
      (:predicates (room ?x) (ball ?x) (at-robby ?x))
      (:action move :parameters (?from ?to)))
    """
)
ROOM_INIT = frozenset(
    {Atom("room", ("a",)), Atom("room", ("b",)), Atom("ball", ("c",)), Atom("at-robby", ("a",))}
)


def schema_after(history: list[Transition]) -> _Schema:
    action = ROOMS.action("move")
    return _Schema(ROOMS, action, None, [t for t in history if not t.succeeded], frozenset())


def test_a_no_op_over_a_repeated_object_does_not_rule_out_the_groundings_like_it() -> None:
    # Moving from a room to itself adds and deletes the same atom: nothing shows, yet it
    # succeeded. Read as a failure for sure, it would rule out (move a b), which differs
    # from it only in literals that were false then and are false now.
    same = Transition(GroundAction("move", ("a", "a")), Snapshot(ROOM_INIT), Snapshot(ROOM_INIT))
    other = Transition(GroundAction("move", ("c", "c")), Snapshot(ROOM_INIT), Snapshot(ROOM_INIT))
    keys = _state_keys(ROOM_INIT)
    move_ab = GroundAction("move", ("a", "b"))
    assert schema_after([same]).score(move_ab, keys) is not None
    # The same failure over distinct objects is sure: it rules out what it covers.
    distinct = Transition(
        GroundAction("move", ("a", "c")), Snapshot(ROOM_INIT), Snapshot(ROOM_INIT)
    )
    assert schema_after([distinct]).score(GroundAction("move", ("a", "c")), keys) is None
    assert schema_after([other]).score(move_ab, keys) is not None


def test_under_a_partial_view_a_failure_counts_where_the_state_looked_the_same() -> None:
    hidden = frozenset({Atom("ball", ("c",))})
    seen = Snapshot(ROOM_INIT - hidden, hidden)
    move_ab = GroundAction("move", ("a", "b"))
    once = _Failures([Transition(move_ab, seen, seen)])
    # The state now shows (ball c), which was hidden then: it looked the same.
    assert once.here(ROOM_INIT, move_ab) == 1
    assert once.here(ROOM_INIT - {Atom("room", ("b",))}, move_ab) == 0
    assert once.ruled_out(ROOM_INIT, move_ab)
    full = Snapshot(ROOM_INIT)
    assert _Failures([Transition(move_ab, full, full)]).ruled_out(ROOM_INIT, move_ab)


def test_a_failure_stands_where_only_atoms_over_other_objects_changed() -> None:
    # Without quantifiers a precondition of (move a b) reads atoms over a and b only, so a
    # ball appearing elsewhere cannot make it work; under :adl it might.
    move_ab = GroundAction("move", ("a", "b"))
    before = Snapshot(ROOM_INIT)
    elsewhere = ROOM_INIT | {Atom("ball", ("d",))}
    over_b = ROOM_INIT - {Atom("room", ("b",))}
    local = _Failures([Transition(move_ab, before, before)], local_to=local_constants(ROOMS))
    assert local.ruled_out(elsewhere, move_ab)
    assert not local.ruled_out(over_b, move_ab)
    assert local.of_schema_here(elsewhere, "move") == 0  # this very state is untried
    # Once move is seen to work its failures are compared whole again (read locally for
    # learned actions too, logistics and grid lost their goals on two seeds of three).
    learned = _Failures(
        [Transition(move_ab, before, before)], local_to=local_constants(ROOMS), known={"move"}
    )
    assert not learned.ruled_out(elsewhere, move_ab)
    assert learned.ruled_out(ROOM_INIT, move_ab)
    adl = parse_domain(
        """
        (define (domain rooms)
          (:requirements :adl)
          (:predicates (room ?x) (ball ?x) (at-robby ?x))
          (:action move :parameters (?from ?to)))
        """
    )
    assert local_constants(adl) is None
    whole = _Failures([Transition(move_ab, before, before)], local_to=local_constants(adl))
    assert not whole.ruled_out(elsewhere, move_ab)
    # Under a mask a failure may have been a success whose changes were hidden: the whole
    # view is compared, as before.
    seen = untyped_context(ROOMS, ("a", "b", "c"), ROOM_INIT, Atom("ball", ("a",)), [])
    assert _local_to(seen) == frozenset()
    partly = Snapshot(ROOM_INIT - {Atom("ball", ("c",))}, frozenset({Atom("ball", ("c",))}))
    masked = [Transition(move_ab, partly, partly)]
    hidden = untyped_context(ROOMS, ("a", "b", "c"), ROOM_INIT, Atom("ball", ("a",)), masked)
    assert _local_to(hidden) is None


def test_a_failure_seen_in_a_partial_view_is_not_retried_from_the_estimated_state() -> None:
    # The estimate (the problem's init) says more than the observation showed: here the
    # view hid every atom, so the failure rules out no literal. It is still a failure of
    # this grounding in this very view, and is not tried again right away.
    from itertools import product

    everything = frozenset(
        Atom(p.name, args) for p in DOMAIN.predicates for args in product(NAMES, repeat=p.arity)
    )
    first = explore(context([]), random.Random(0)).actions[0]
    view = Snapshot(frozenset(), everything)
    again = explore(context([Transition(first, view, view)]), random.Random(0)).actions
    assert again and again[0] != first


BLOCKS = parse_domain(
    """
    (define (domain blocks)
      (:requirements :strips)
      (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
      (:action unstack :parameters (?x ?y))
      (:action stack :parameters (?x ?y)))
    """
)
TOWER = frozenset(
    {
        Atom("on", ("a", "b")),
        Atom("on", ("b", "c")),
        Atom("ontable", ("c",)),
        Atom("clear", ("a",)),
        Atom("handempty", ()),
    }
)
UNSTACKED = frozenset(
    {
        Atom("on", ("b", "c")),
        Atom("ontable", ("c",)),
        Atom("holding", ("a",)),
        Atom("clear", ("b",)),
    }
)


def blocks_context(transitions: list[Transition], state: frozenset[Atom]) -> SamplingContext:
    return untyped_context(BLOCKS, ("a", "b", "c"), state, Atom("on", ("c", "a")), transitions)


def test_right_after_an_action_works_its_untried_sibling_undoes_it() -> None:
    unstack = GroundAction("unstack", ("a", "b"))
    history = [Transition(unstack, Snapshot(TOWER), Snapshot(UNSTACKED))]
    trajectory = explore(blocks_context(history, UNSTACKED), random.Random(0))
    assert trajectory.actions[0] == GroundAction("stack", ("a", "b"))
    # Tried so and failed (as up then down on the same cells would): no longer proposed,
    # not even after the next unstack, of other blocks.
    context = blocks_context(history, UNSTACKED)
    hypotheses = context.proposal.hypotheses if context.proposal else {}
    assert _undo_tries(context, hypotheses, []) == {"stack": GroundAction("stack", ("a", "b"))}
    stack = GroundAction("stack", ("a", "b"))
    unstack_bc = GroundAction("unstack", ("b", "c"))
    held_b = frozenset({Atom("ontable", ("c",)), Atom("holding", ("b",)), Atom("clear", ("c",))})
    later = [
        *history,
        Transition(stack, Snapshot(UNSTACKED), Snapshot(UNSTACKED)),
        Transition(unstack_bc, Snapshot(UNSTACKED - {Atom("holding", ("a",))}), Snapshot(held_b)),
    ]
    context = blocks_context(later, held_b)
    hypotheses = context.proposal.hypotheses if context.proposal else {}
    assert _undo_tries(context, hypotheses, []) == {}


SHUTTLE = parse_domain(
    """
    (define (domain shuttle)
      (:requirements :strips)
      (:predicates (at ?x) (link ?x ?y) (done ?x) (lit ?x))
      (:action go :parameters (?from ?to))
      (:action work :parameters (?x)))
    """
)


def shuttle_state(place: str) -> frozenset[Atom]:
    return frozenset(
        {
            Atom("at", (place,)),
            Atom("link", ("a", "b")),
            Atom("link", ("b", "a")),
            Atom("lit", ("a",)),
        }
    )


def test_what_failed_twice_here_is_tried_when_the_known_actions_reach_nothing_new() -> None:
    # Two places and a shuttle between them: both states are seen; at a two groundings of
    # work failed, at b all three ((work b) there for want of (lit b), which nothing makes,
    # so no walk there can help). Waiting for a new state before trying work again waits
    # forever (tpp's load after its only buy): the untried (work a) is tried where it is.
    at_a, at_b = Snapshot(shuttle_state("a")), Snapshot(shuttle_state("b"))
    go_ab, go_ba = GroundAction("go", ("a", "b")), GroundAction("go", ("b", "a"))
    history = [
        Transition(go_ab, at_a, at_b),
        Transition(go_ba, at_b, at_a),
        # Going from where the shuttle is not, or where no link leads, fails: go is known.
        Transition(go_ba, at_a, at_a),
        Transition(go_ab, at_b, at_b),
        Transition(GroundAction("go", ("a", "c")), at_a, at_a),
        Transition(GroundAction("go", ("b", "c")), at_b, at_b),
        *(Transition(GroundAction("work", (x,)), at_a, at_a) for x in ("b", "c")),
        *(Transition(GroundAction("work", (x,)), at_b, at_b) for x in ("a", "b", "c")),
    ]
    context = untyped_context(
        SHUTTLE, ("a", "b", "c"), at_a.true_atoms, Atom("done", ("a",)), history
    )
    trajectory = explore(context, random.Random(0))
    assert trajectory.actions[0] == GroundAction("work", ("a",))


def test_the_walk_to_a_new_state_takes_no_step_that_failed_in_a_state_like_this() -> None:
    # The learned go says the shuttle can go from a to c, but it failed there once for a
    # reason the learned go lacks: planning that same walk again would repeat the failure
    # forever (ALFRED's goto with the fridge left open, 40 times over).
    learned = parse_domain(
        """
        (define (domain shuttle)
          (:requirements :strips)
          (:predicates (at ?x) (link ?x ?y) (done ?x) (lit ?x))
          (:action go :parameters (?from ?to)
            :precondition (and (at ?from) (link ?from ?to))
            :effect (and (not (at ?from)) (at ?to)))
          (:action work :parameters (?x)))
        """
    )
    start = shuttle_state("a") | {Atom("link", ("a", "c"))}
    seen = {start, (start - {Atom("at", ("a",))}) | {Atom("at", ("b",))}}
    objects = tuple(TypedName(n, ("object",)) for n in ("a", "b", "c"))
    simulator = Simulator(learned, Problem("p", "shuttle", objects, start, Atom("done", ("a",))))
    to_c = GroundAction("go", ("a", "c"))
    new = _unseen_state(seen, start)
    assert _path_to_novelty(simulator, start, new, frozenset({"go"})) == (to_c,)
    failed_here = _Failures([Transition(to_c, Snapshot(start), Snapshot(start))])
    assert _path_to_novelty(simulator, start, new, frozenset({"go"}), failed_here) == ()


def test_a_parameter_of_several_words_is_named_by_its_first_as_well() -> None:
    # logistics' drive-truck (?truck ?loc-from ?loc-to ?city): ?loc-from is a location
    # that the truck leaves; as a whole, "locfrom", it names nothing.
    def named(predicate: str, parameter: str) -> bool:
        return _name_prior(Literal(Atom(predicate, (parameter,)))) > 0

    assert named("location", "?loc-from") and named("location", "?loc_to")
    assert named("truck", "?truck") and named("location", "?loc")
    assert not named("location", "?from")  # no word of it names a location
    assert not named("car", "?front-car")  # only the first word says what it is
    assert not named("location", "?x-loc")
    assert not _name_prior(Literal(Atom("location", ("?loc-from",)), positive=False))


def test_a_one_letter_parameter_is_likely_of_the_class_named_from_its_letter() -> None:
    satellite = parse_domain(
        """
        (define (domain satellite)
          (:requirements :strips)
          (:predicates (satellite ?x) (direction ?x) (mode ?x) (instrument ?x) (mine ?x)
                       (pointing ?s ?d))
          (:action turn_to :parameters (?s ?d_new ?d_prev))
          (:action take_image :parameters (?s ?d ?i ?m ?to)))
        """
    )
    turn = satellite.action("turn_to")
    assert _initial_named(satellite, turn) == {
        Literal(Atom("satellite", ("?s",))),
        Literal(Atom("direction", ("?d_new",))),
        Literal(Atom("direction", ("?d_prev",))),
    }
    # ?m could be mode or mine: no guess; ?to is a word, not an initial.
    image = _initial_named(satellite, satellite.action("take_image"))
    assert {lit.atom.args[0] for lit in image} == {"?s", "?d", "?i"}
    # A declared type says more than a name.
    typed = parse_domain(
        """
        (define (domain typed)
          (:requirements :strips :typing)
          (:types sat)
          (:predicates (satellite ?x - sat))
          (:action turn :parameters (?s - sat)))
        """
    )
    assert _initial_named(typed, typed.action("turn")) == frozenset()
    # The explorer's first try takes the guess: the satellite as ?s.
    schema = _Schema(satellite, turn, None, [], frozenset())
    state = frozenset({Atom("satellite", ("sat1",)), Atom("direction", ("star",))})
    keys = _state_keys(state | {Atom("direction", ("moon",))})
    right = schema.score(GroundAction("turn_to", ("sat1", "star", "moon")), keys)
    wrong = schema.score(GroundAction("turn_to", ("star", "sat1", "moon")), keys)
    assert right is not None and wrong is not None and right[0] > wrong[0]


BUTTON = parse_domain(
    """
    (define (domain button)
      (:requirements :strips)
      (:predicates (lit ?x) (pressed ?x))
      (:action press :parameters (?x)))
    """
)


def test_under_a_partial_view_a_grounding_that_failed_here_is_tried_again_when_none_is_left() -> (
    None
):
    # The only grounding failed where the state looked like this one. Under a full view that
    # settles it; under a partial one (here (pressed b) was hidden after) it may have worked
    # unseen, so it is tried again, a few times at most, rather than the run given up.
    state = frozenset({Atom("lit", ("b",))})
    press = GroundAction("press", ("b",))
    hidden = frozenset({Atom("pressed", ("b",))})
    masked = Transition(press, Snapshot(state), Snapshot(state, hidden))
    full = Transition(press, Snapshot(state), Snapshot(state))

    def tried(history: list[Transition]) -> tuple[GroundAction, ...]:
        goal = Atom("pressed", ("b",))
        return explore(
            untyped_context(BUTTON, ("b",), state, goal, history), random.Random(0)
        ).actions

    assert tried([full]) == ()
    assert tried([masked]) == (press,)
    assert tried([masked] * (RETRIES_UNDER_MASK + 1)) == ()


def test_under_a_partial_view_a_precondition_confirmed_by_one_failure_is_doubted_when_stuck() -> (
    None
):
    # press b1 worked where (lit b1) held; press b2 failed where (lit b2) did not, which
    # confirms (lit ?x). Now nothing is lit: every grounding lacks the confirmed literal.
    # Under a full view that is the end; under a partial one the failure may have been a
    # success that showed nothing, so a grounding is tried again rather than the run given up.
    press = {name: GroundAction("press", (name,)) for name in ("b1", "b2")}
    lit, pressed = ({name: Atom(p, (name,)) for name in ("b1", "b2")} for p in ("lit", "pressed"))
    worked = Transition(
        press["b1"],
        Snapshot(frozenset({lit["b1"]})),
        Snapshot(frozenset({lit["b1"], pressed["b1"]})),
    )
    view = frozenset({lit["b1"], pressed["b1"]})
    now = frozenset({pressed["b1"]})

    def tried(after_failure: Snapshot) -> tuple[GroundAction, ...]:
        history = [worked, Transition(press["b2"], Snapshot(view), after_failure)]
        goal = pressed["b2"]
        ctx = untyped_context(BUTTON, ("b1", "b2"), now, goal, history)
        assert [str(lit) for lit in ctx.proposal.hypotheses["press"].confirmed] == ["(lit ?x)"]  # type: ignore[union-attr]
        return explore(ctx, random.Random(0)).actions

    assert tried(Snapshot(view)) == ()
    assert tried(Snapshot(view - {pressed["b1"]}, frozenset({pressed["b2"], pressed["b1"]})))


# Looking at a dark room is what makes the goal; every look so far was at a lit one.
LAMP = parse_domain(
    """
    (define (domain lamp)
      (:requirements :strips :negative-preconditions :conditional-effects)
      (:predicates (at ?p) (path ?p ?q) (lit ?p) (seen ?p) (done))
      (:action go :parameters (?p ?q))
      (:action dim :parameters (?p))
      (:action look :parameters (?p)))
    """
)
PATHS = frozenset(Atom("path", pair) for pair in (("a", "b"), ("b", "a"), ("b", "c"), ("c", "b")))


def lamp_state(at: str, *facts: Atom) -> frozenset[Atom]:
    return PATHS | {Atom("at", (at,)), *facts}


def test_while_nothing_learned_makes_the_goal_a_way_leads_to_a_test_of_a_doubtful_literal() -> None:
    lit_a, lit_b, lit_c = (Atom("lit", (r,)) for r in "abc")
    seen_a, seen_b = Atom("seen", ("a",)), Atom("seen", ("b",))
    s0 = lamp_state("a", lit_a, lit_b, lit_c)
    s1 = s0 | {seen_a}
    s2 = lamp_state("a", lit_b, lit_c, seen_a)
    s3 = lamp_state("b", lit_b, lit_c, seen_a)
    s4 = s3 | {seen_b}
    s5 = lamp_state("a", lit_b, lit_c, seen_a, seen_b)
    s6 = lamp_state("b", lit_b, lit_c, seen_a, seen_b)
    steps = [
        ("look", ("a",), s0, s1),
        ("look", ("b",), s1, s1),  # not there: (at ?p) is needed
        ("dim", ("a",), s1, s2),
        ("go", ("a", "b"), s2, s3),
        ("look", ("b",), s3, s4),
        ("go", ("b", "a"), s4, s5),
        ("go", ("a", "b"), s5, s6),
    ]
    history = [Transition(GroundAction(n, a), Snapshot(b), Snapshot(c)) for n, a, b, c in steps]
    context = untyped_context(LAMP, ("a", "b", "c"), s6, Atom("done", ()), history)
    assert context.proposal is not None
    hypotheses = context.proposal.hypotheses
    likely = to_domain(LAMP, context.belief.most_likely())
    walker = Simulator(likely, context.problem)
    way_and_test = _approach_test(context, hypotheses, s6, likely, walker, _Failures(history))
    # No learned effect makes (done): the way to where a learned action can be tried with a
    # literal it always had false (its confirmed ones true), and that try.
    *way, test = way_and_test
    state = s6
    for step in way:
        state = walker.apply(state, step)
    hypothesis = hypotheses[test.name]
    bindings = binding(LAMP.action(test.name), test)
    value = {lit: literal_value(lit, bindings, state, frozenset()) for lit in hypothesis.kept}
    assert all(value[lit] for lit in hypothesis.confirmed)
    assert any(not value[lit] for lit in hypothesis.kept if lit not in hypothesis.confirmed)
    # Once a learned effect makes the goal, there is no such detour.
    dark = lamp_state("a", lit_b, lit_c, seen_a, seen_b)
    look_a = GroundAction("look", ("a",))
    done = Transition(look_a, Snapshot(dark), Snapshot(dark | {Atom("done", ())}))
    after = untyped_context(LAMP, ("a", "b", "c"), s6, Atom("done", ()), [*history, done])
    hypotheses = after.proposal.hypotheses if after.proposal else {}
    likely = to_domain(LAMP, after.belief.most_likely())
    walker = Simulator(likely, after.problem)
    assert _approach_test(after, hypotheses, s6, likely, walker, _Failures(history)) == ()


# A yard whose every walk so far was onto paved ground; d is not paved.
YARD = parse_domain(
    """
    (define (domain yard)
      (:requirements :strips)
      (:predicates (at ?p) (next ?p ?q) (paved ?p) (done))
      (:action walk :parameters (?p ?q))
      (:action finish :parameters (?p)))
    """
)


def test_a_kept_literal_no_action_changes_is_tested_where_the_objects_make_it_false() -> None:
    pairs = (("a", "b"), ("b", "c"), ("c", "d"))
    ground = frozenset(Atom("next", pair) for p in pairs for pair in (p, p[::-1])) | {
        Atom("paved", (c,)) for c in "abc"
    }
    at = {c: ground | {Atom("at", (c,))} for c in "abcd"}
    steps = [
        (("a", "b"), at["a"], at["b"]),
        (("b", "c"), at["b"], at["c"]),
        (("c", "b"), at["c"], at["b"]),
        (("b", "a"), at["b"], at["a"]),
        (("b", "c"), at["a"], at["a"]),  # not there: (at ?p) is needed
        (("a", "c"), at["a"], at["a"]),  # not next door: (next ?p ?q) is needed
    ]
    history = [Transition(GroundAction("walk", a), Snapshot(b), Snapshot(c)) for a, b, c in steps]
    context = untyped_context(YARD, tuple("abcd"), at["a"], Atom("done", ()), history)
    assert context.proposal is not None
    hypotheses = context.proposal.hypotheses
    assert Literal(Atom("paved", ("?q",))) in hypotheses["walk"].kept
    likely = to_domain(YARD, context.belief.most_likely())
    walker = Simulator(likely, context.problem)
    # No walk ever changed (paved ?q): only the choice of cell makes it false, and the one
    # unpaved cell is two walks away.
    way = _approach_test(context, hypotheses, at["a"], likely, walker, _Failures(history))
    assert [str(step) for step in way] == ["(walk a b)", "(walk b c)", "(walk c d)"]


def test_the_way_to_a_test_ends_with_the_grounding_the_planner_chose() -> None:
    likely = parse_domain(
        """
        (define (domain lamp)
          (:requirements :strips)
          (:predicates (at ?p) (path ?p ?q) (lit ?p) (seen ?p) (done))
          (:action go :parameters (?p ?q) :precondition (and (at ?p) (path ?p ?q))
            :effect (and (at ?q) (not (at ?p))))
          (:action dim :parameters (?p) :precondition (and (at ?p) (lit ?p))
            :effect (not (lit ?p)))
          (:action look :parameters (?p) :precondition (and (at ?p) (lit ?p))
            :effect (seen ?p)))
        """
    )
    objects = tuple(TypedName(r, ("object",)) for r in "abc")
    state = lamp_state("a", Atom("lit", ("a",)))
    problem = Problem("p", "lamp", objects, state, Atom("done", ()))
    at, lit = Literal(Atom("at", ("?p",))), Literal(Atom("lit", ("?p",)))
    # Room b is dark already: the nearest test is there (dimming a would do as well).
    way = way_to_test(likely, problem, {"go", "dim", "look"}, "look", (at,), lit)
    assert way is not None and way[-1].name == "look"
    assert len(way) == 2
    # A literal no learned action can falsify has no way to its test.
    static = Literal(Atom("path", ("?p", "?p")), positive=False)
    assert way_to_test(likely, problem, {"go", "look"}, "look", (at,), static) is None


def test_the_compiled_test_takes_names_the_skeleton_does_not_use() -> None:
    # A skeleton whose own predicate is named like the test's flag, true from the start:
    # were the flag that predicate, the goal would hold already and no way be found.
    likely = parse_domain(
        """
        (define (domain lamp)
          (:requirements :strips)
          (:predicates (at ?p) (path ?p ?q) (lit ?p) (seen ?p) (tested--))
          (:action go :parameters (?p ?q) :precondition (and (at ?p) (path ?p ?q))
            :effect (and (at ?q) (not (at ?p))))
          (:action look :parameters (?p) :precondition (and (at ?p) (lit ?p))
            :effect (seen ?p))
          (:action look--test :parameters (?p) :precondition (at ?p) :effect (seen ?p)))
        """
    )
    objects = tuple(TypedName(r, ("object",)) for r in "abc")
    state = lamp_state("a", Atom("lit", ("a",))) | {Atom("tested--", ())}
    problem = Problem("p", "lamp", objects, state, Atom("seen", ("b",)))
    at, lit = Literal(Atom("at", ("?p",))), Literal(Atom("lit", ("?p",)))
    way = way_to_test(likely, problem, {"go", "look", "look--test"}, "look", (at,), lit)
    assert way == (GroundAction("go", ("a", "b")), GroundAction("look", ("b",)))


def test_the_true_literals_found_by_the_index_are_those_each_literal_says() -> None:
    # Negative, equality and constant literals, repeated arguments: what the reader finds
    # must agree with evaluating every literal, on random states and groundings.
    domain = parse_domain(
        """
        (define (domain kitchen)
          (:requirements :typing :negative-preconditions :equality)
          (:types place thing)
          (:constants sink - place)
          (:predicates (at ?t - thing ?p - place) (near ?p ?q - place) (wet ?t - thing)
                       (busy))
          (:action wash :parameters (?t - thing ?p - place ?q - place)))
        """
    )
    action = domain.action("wash")
    literals = candidate_literals(domain, action, negative=True, equality=True)
    assert any(not lit.positive for lit in literals) and any(lit.equality for lit in literals)
    # Positive literals alone take the index; with the others each is tested.
    positive = [lit for lit in literals if lit.positive and not lit.equality]
    readers = [(lits, _compile(action, lits)) for lits in (literals, positive)]
    rng = random.Random(7)
    things, places = ("t1", "t2"), ("sink", "p1", "p2")
    atoms = [
        *(Atom("at", (t, p)) for t in things for p in places),
        *(Atom("near", (p, q)) for p in places for q in places),
        *(Atom("wet", (t,)) for t in things),
        Atom("busy", ()),
        Atom("smelly", ("t1",)),  # a fact no literal of the action reads
    ]
    for _ in range(200):
        keys = _state_keys(frozenset(a for a in atoms if rng.random() < 0.4))
        args = (rng.choice(things), rng.choice(places), rng.choice(places))
        for lits, compiled in readers:
            each = {i for i, (key, pos) in enumerate(compiled) if (key(args) in keys) == pos}
            assert _TrueLiterals(action, lits, compiled).true_in(args, keys) == each


def test_the_hypothesis_space_is_a_new_list_each_time() -> None:
    # Built once per skeleton action, but a caller that extends its list changes no other's.
    domain = parse_domain(
        """
        (define (domain d) (:requirements :strips)
          (:predicates (p ?x) (q ?x ?y)) (:action a :parameters (?x ?y)))
        """
    )
    action = domain.action("a")
    first = candidate_literals(domain, action, negative=False, equality=False)
    first.append(Literal(Atom("p", ("?z",))))
    second = candidate_literals(domain, action, negative=False, equality=False)
    assert second == first[:-1] and second is not first
    assert len(candidate_literals(domain, action, negative=True, equality=False)) == 2 * len(second)


# Taking from a closed box failed, which confirms (opened ?r); a table is no box at all.
SHELVES = """
    (define (domain shelves)
      (:requirements :strips {extra})
      (:predicates (in ?o ?r) (openable ?r) (opened ?r) (holding ?o))
      (:action open :parameters (?r))
      (:action take :parameters (?o ?r)))
    """


def _shelves_schema(disjunctive: bool) -> tuple[_Schema, set[tuple[str, tuple[str, ...]]]]:
    extra = ":disjunctive-preconditions" if disjunctive else ""
    skeleton = parse_domain(SHELVES.format(extra=extra))
    boxes = {Atom("openable", (b,)) for b in ("box1", "box2", "box3")}
    items = {Atom("in", ("o1", "box1")), Atom("in", ("o2", "box2")), Atom("in", ("o3", "table"))}
    start = frozenset(boxes | items)
    opened = {b: Atom("opened", (b,)) for b in ("box1", "box3")}
    history = [
        Transition(
            GroundAction("open", ("box1",)), Snapshot(start), Snapshot(start | {opened["box1"]})
        ),
        Transition(
            GroundAction("open", ("box3",)),
            Snapshot(start | {opened["box1"]}),
            Snapshot(start | set(opened.values())),
        ),
    ]
    now = start | set(opened.values())
    took = (now - {Atom("in", ("o1", "box1"))}) | {Atom("holding", ("o1",))}
    history.append(Transition(GroundAction("take", ("o1", "box1")), Snapshot(now), Snapshot(took)))
    history.append(Transition(GroundAction("take", ("o2", "box2")), Snapshot(took), Snapshot(took)))
    names = ("o1", "o2", "o3", "box1", "box2", "box3", "table")
    ctx = untyped_context(skeleton, names, took, Atom("holding", ("o3",)), history)
    hypothesis = ctx.proposal.hypotheses["take"]  # type: ignore[union-attr]
    assert "(opened ?r)" in [str(lit) for lit in hypothesis.confirmed]
    schemas = _schemas(ctx, ctx.proposal.hypotheses)  # type: ignore[union-attr]
    return schemas["take"], _state_keys(took)


def test_a_confirmed_literal_is_tested_where_a_kind_it_was_confirmed_of_is_false_too() -> None:
    # (opened ?r) was confirmed of a box, which is openable: under :disjunctive-preconditions
    # taking from the table may need nothing of the kind, (or (not (openable ?r)) (opened ?r)).
    take, keys = _shelves_schema(disjunctive=True)
    scored = take.score(GroundAction("take", ("o3", "table")), keys)
    assert scored is not None and scored[0][0] == 1  # a test (TIER_TEST)
    assert take.score(GroundAction("take", ("o2", "box2")), keys) is None  # a closed box
    # Without disjunctions the confirmed literal is simply needed.
    strict, keys = _shelves_schema(disjunctive=False)
    assert strict.score(GroundAction("take", ("o3", "table")), keys) is None


def test_a_test_counts_the_kind_literals_of_one_object_as_one_question() -> None:
    # Only an apple was picked up: (red ?o) (round ?o) (sweet ?o) (fruit ?o) held, and no
    # action changed them. A knife lacks all four: one question (is its kind needed?), not
    # four, so it is tested. Once paint is seen to change them they are states, not a kind.
    skeleton = parse_domain(
        """
        (define (domain kitchen)
          (:requirements :strips)
          (:predicates (red ?o) (round ?o) (sweet ?o) (fruit ?o) (on ?o ?s) (held ?o) (free))
          (:action pick :parameters (?o ?s))
          (:action paint :parameters (?o)))
        """
    )
    kinds = ("red", "round", "sweet", "fruit")
    start = frozenset(
        {Atom(p, (o,)) for p in kinds for o in ("a1", "a2")}
        | {Atom("on", ("a1", "s")), Atom("on", ("knife", "s")), Atom("free", ())}
    )
    took = (start - {Atom("on", ("a1", "s")), Atom("free", ())}) | {Atom("held", ("a1",))}
    history = [Transition(GroundAction("pick", ("a1", "s")), Snapshot(start), Snapshot(took))]
    names = ("a1", "a2", "knife", "s")
    goal = Atom("held", ("knife",))

    def test_of_the_knife(transitions: list[Transition]) -> object:
        ctx = untyped_context(skeleton, names, start, goal, transitions)
        pick = _schemas(ctx, ctx.proposal.hypotheses)["pick"]  # type: ignore[union-attr]
        scored = pick.score(GroundAction("pick", ("knife", "s")), _state_keys(start))
        return None if scored is None else scored[0]

    assert test_of_the_knife(history) == (1, -4.0)  # a test, ranked by its four literals
    painted = [
        Transition(
            GroundAction("paint", ("a2",)), Snapshot(took), Snapshot(took - {Atom(p, ("a2",))})
        )
        for p in kinds
    ]
    assert test_of_the_knife(history + painted) is None  # four questions: too many


def test_a_relation_over_parameters_named_as_the_predicate_names_its_places_is_likely() -> None:
    nomystery = parse_domain(
        """
        (define (domain nomystery)
          (:requirements :strips)
          (:predicates (vehicle ?x) (location ?x) (at ?v ?n) (connected ?n1 ?n2)
                       (fuel ?n ?a) (fuel-predecessor ?i ?j) (on ?x ?y))
          (:action drive :parameters (?v ?n1 ?n2 ?l1 ?l2))
          (:action stack :parameters (?x ?y)))
        """
    )
    drive = nomystery.action("drive")
    named = {str(lit.formula()) for lit in signature_named(nomystery, drive)}
    # ?n1 is named as at's ?n, digits aside; fuel's ?a names no parameter of drive.
    assert named == {
        "(at ?v ?n1)",
        "(at ?v ?n2)",
        "(connected ?n1 ?n2)",
        "(connected ?n2 ?n1)",
    }
    # ?x ?y say nothing of what an object is.
    assert signature_named(nomystery, nomystery.action("stack")) == frozenset()
    # The untried action's prior: such a relation is likelier than the same atom otherwise.
    schema = _Schema(nomystery, drive, None, [], frozenset())
    prior = {str(lit.formula()): p for lit, p in zip(schema.literals, schema.prior, strict=True)}
    assert prior["(at ?v ?n1)"] == SIGNATURE_PRIOR > 4 * prior["(at ?n1 ?v)"]


def test_without_types_a_longer_name_and_a_one_place_fact_that_is_no_class_speak() -> None:
    grid = parse_domain(
        """
        (define (domain grid)
          (:requirements :strips)
          (:predicates (key ?k) (holding ?k) (key-shape ?k ?s) (lock-shape ?x ?s)
                       (at-robot ?x) (arm-empty))
          (:action unlock :parameters (?curpos ?lockpos ?key ?shape)))
        """
    )
    unlock = grid.action("unlock")
    # ?key extends holding's ?k and ?shape key-shape's ?s; (key ?key) is a class, read by
    # the class model; lock-shape's ?x and at-robot's ?x name nothing; (arm-empty) has no
    # place to name.
    named = {str(lit.formula()) for lit in signature_named(grid, unlock, frozenset({"key"}))}
    assert named == {"(holding ?key)", "(key-shape ?key ?shape)"}
    assert "(key ?key)" in {str(lit.formula()) for lit in signature_named(grid, unlock)}
    # With types, a longer name is another role (parking's ?curbsrc is no ?curb).
    typed = parse_domain(
        """
        (define (domain parking)
          (:requirements :typing)
          (:types car curb)
          (:predicates (curb-clear ?curb - curb) (at-curb-num ?car - car ?curb - curb))
          (:action move :parameters (?car - car ?curbsrc ?curbdest - curb)))
        """
    )
    assert signature_named(typed, typed.action("move")) == frozenset()


def test_with_types_the_place_names_speak_only_where_the_types_leave_a_choice() -> None:
    elevators = parse_domain(
        """
        (define (domain elevators)
          (:requirements :typing)
          (:types elevator passenger count)
          (:predicates (passenger-at ?person - passenger ?floor - count)
                       (boarded ?person - passenger ?lift - elevator)
                       (lift-at ?lift - elevator ?floor - count)
                       (passengers ?lift - elevator ?n - count)
                       (next ?n1 - count ?n2 - count)
                       (up ?from - count ?to - count))
          (:action board :parameters (?p - passenger ?lift - elevator ?f ?n1 ?n2 - count))
          (:action go :parameters (?lift - elevator ?floor - count))
          (:action up :parameters (?from ?to - count))
          (:action down :parameters (?from ?to - count)))
        """
    )

    def named_in(action: str) -> set[str]:
        return {str(lit.formula()) for lit in signature_named(elevators, elevators.action(action))}

    # Three counts: the names say which is the floor (?f abbreviates ?floor, ?p ?person).
    # (boarded ?p ?lift) is over parameters whose types already say which they are.
    assert named_in("board") == {
        "(passenger-at ?p ?f)",
        "(lift-at ?lift ?f)",
        "(passengers ?lift ?n1)",
        "(passengers ?lift ?n2)",
        "(next ?n1 ?n2)",
        "(next ?n2 ?n1)",
    }
    # One count: its type already says it is the floor.
    assert named_in("go") == set()
    # A relation named after an action is read by that name alone (up's own prior).
    assert named_in("up") == named_in("down") == set()
    # A placeholder abbreviates nothing: ?a is no ?agent, ?o no ?other.
    agents = parse_domain(
        """
        (define (domain agents)
          (:requirements :typing)
          (:types agent)
          (:predicates (near ?agent - agent ?other - agent))
          (:action meet :parameters (?a ?o - agent))
          (:action greet :parameters (?ag ?oth - agent)))
        """
    )
    assert signature_named(agents, agents.action("meet")) == frozenset()
    assert {str(lit.formula()) for lit in signature_named(agents, agents.action("greet"))} == {
        "(near ?ag ?oth)"
    }
    schema = _Schema(elevators, elevators.action("up"), None, [], frozenset())
    prior = {str(lit.formula()): p for lit, p in zip(schema.literals, schema.prior, strict=True)}
    assert prior["(up ?from ?to)"] == NAMED_PRIOR


def test_a_true_atom_binds_a_literal_where_its_objects_fit_what_is_bound() -> None:
    allowed = [frozenset({"p1"}), frozenset({"c1", "c2"}), frozenset({"c1", "c2"})]

    def fits(args: tuple[str, ...], slots: tuple[int | str, ...], bound: dict[int, str]) -> bool:
        return _fits(args, slots, bound, set(bound.values()), allowed)

    assert fits(("p1", "c1"), (0, 1), {})
    assert not fits(("c1", "c1"), (0, 1), {})  # c1 is no object of the first
    assert fits(("c1", "c2"), (1, 2), {1: "c1"})
    assert not fits(("c2", "c1"), (1, 2), {1: "c1"})  # ?1 is c1 already
    assert not fits(("c1",), (2,), {0: "p1", 1: "c1"})  # c1 is ?1's
    assert not fits(("c1", "c1"), (1, 2), {})  # one object for two parameters
    assert fits(("c1", "home"), (1, "home"), {})  # a constant is itself
    assert not fits(("c1", "away"), (1, "home"), {})


def test_groundings_built_along_true_atoms_find_the_push_the_beam_never_builds() -> None:
    # Sokoban's p01 with the player above the stone in 4-4, the cell below it clear: the
    # one push that works is built by chaining true atoms, (at ?p ?ppos) to
    # (move-dir ?ppos ?from ?dir) to (at ?s ?from) and on; the beam, judging partial
    # groundings by their literals alone, cuts it before (move-dir ...) is read.
    folder = BENCHMARKS / "sokoban"
    skeleton = parse_domain((folder / "domain.pddl").read_text()).skeleton()
    problem = parse_problem((folder / "p01.pddl").read_text())
    player, above = Atom("at", ("player-01", "pos-6-4")), Atom("at", ("player-01", "pos-4-3"))
    state = problem.init - {player, Atom("clear", ("pos-4-3",))}
    keys = _state_keys(frozenset(state | {above, Atom("clear", ("pos-6-4",))}))
    push = skeleton.action("push-to-nongoal")
    table = ObjectTable(skeleton, problem)
    works = GroundAction(
        "push-to-nongoal", ("player-01", "stone-01", "pos-4-3", "pos-4-4", "pos-4-5", "dir-down")
    )
    schemas = [_Schema(skeleton, push, None, [], frozenset(), seed=s) for s in range(20)]
    assert not any(works in schema.beam(push, table, keys) for schema in schemas)
    assert [s for s, schema in enumerate(schemas) if works in schema.chained(push, table, keys)]
    # Each seed builds the same groundings in the same state.
    assert schemas[0].chained(push, table, keys) == schemas[0].chained(push, table, keys)


def test_groundings_are_built_along_true_atoms_only_once_the_action_failed_often() -> None:
    folder = BENCHMARKS / "sokoban"
    skeleton = parse_domain((folder / "domain.pddl").read_text()).skeleton()
    problem = parse_problem((folder / "p01.pddl").read_text())
    push = skeleton.action("push-to-nongoal")
    table = ObjectTable(skeleton, problem)
    keys = _state_keys(problem.init)
    here = Snapshot(problem.init)
    wrong = GroundAction(
        "push-to-nongoal", ("player-01", "stone-01", "pos-2-2", "pos-2-3", "pos-2-4", "dir-down")
    )

    def candidates(failures: int) -> list[GroundAction]:
        failed = [Transition(wrong, here, here)] * failures
        schema = _Schema(skeleton, push, None, failed, frozenset())
        beam = schema.beam(push, table, keys)
        return [g for g in _candidates(schema, push, {}, table, keys) if g not in beam]

    assert candidates(CHAINED_AFTER - 1) == []
    assert candidates(CHAINED_AFTER)  # the chained groundings join the beam's
