"""Goal-directed exploration: when an untried action keeps failing here, the explorer plans
(with the actions learned so far, on the real planner) a way to where the facts its failures
lacked hold, and tries it there."""

from __future__ import annotations

import random
from dataclasses import replace

from app.belief import Belief, to_domain
from app.induction.evidence import Snapshot, Transition
from app.induction.modules import SamplingContext
from app.induction.symbolic.approach import addable, way_to
from app.induction.symbolic.sampler import explore
from app.induction.symbolic.semantics import propose_semantics
from app.pddl.model import Atom, GroundAction, Problem, TypedName
from app.pddl.parser import parse_domain
from app.pddl.simulator import Simulator

TRUTH = parse_domain(
    """
    (define (domain drivers)
      (:requirements :strips :typing)
      (:types driver truck place)
      (:predicates (at-driver ?d - driver ?p - place) (at-truck ?t - truck ?p - place)
                   (road ?a ?b - place) (driving ?d - driver ?t - truck))
      (:action walk :parameters (?d - driver ?from ?to - place)
        :precondition (and (at-driver ?d ?from) (road ?from ?to))
        :effect (and (not (at-driver ?d ?from)) (at-driver ?d ?to)))
      (:action board :parameters (?d - driver ?t - truck ?p - place)
        :precondition (and (at-driver ?d ?p) (at-truck ?t ?p))
        :effect (and (not (at-driver ?d ?p)) (driving ?d ?t))))
    """
)
SKELETON = parse_domain(
    """
    (define (domain drivers)
      (:requirements :strips :typing)
      (:types driver truck place)
      (:predicates (at-driver ?d - driver ?p - place) (at-truck ?t - truck ?p - place)
                   (road ?a ?b - place) (driving ?d - driver ?t - truck))
      (:action walk :parameters (?d - driver ?from ?to - place))
      (:action board :parameters (?d - driver ?t - truck ?p - place)))
    """
)
PLACES = ("p1", "p2", "p3", "p4")
OBJECTS = (
    TypedName("d", ("driver",)),
    TypedName("t", ("truck",)),
    *(TypedName(p, ("place",)) for p in PLACES),
)
ROADS = frozenset(
    Atom("road", (a, b)) for a, b in [("p1", "p2"), ("p2", "p1"), ("p2", "p3"), ("p3", "p2")]
) | {Atom("road", ("p3", "p4")), Atom("road", ("p4", "p3"))}


def problem(init: frozenset[Atom]) -> Problem:
    return Problem("p", "drivers", OBJECTS, init, Atom("driving", ("d", "t")))


def history() -> tuple[list[Transition], frozenset[Atom]]:
    """The driver walked p1 -> p2 and back (walk is learned); boarding failed twice at p1,
    where the truck is not (it stands at p4)."""
    state = ROADS | {Atom("at-driver", ("d", "p1")), Atom("at-truck", ("t", "p4"))}
    world = Simulator(TRUTH, problem(state))
    steps = [
        GroundAction("walk", ("d", "p1", "p2")),
        GroundAction("walk", ("d", "p2", "p1")),
        GroundAction("board", ("d", "t", "p1")),
        GroundAction("board", ("d", "t", "p2")),
    ]
    transitions = []
    for step in steps:
        after = world.apply(state, step) if world.is_applicable(state, step) else state
        transitions.append(Transition(step, Snapshot(state), Snapshot(after)))
        state = after
    return transitions, state


def context(transitions: list[Transition], state: frozenset[Atom]) -> SamplingContext:
    names = {"driver": ("d",), "truck": ("t",), "place": PLACES}
    proposal = propose_semantics(SKELETON, transitions, names)
    belief = Belief.empty(SKELETON).update(proposal.actions)
    return SamplingContext(
        skeleton=SKELETON,
        problem=problem(state),
        belief=belief,
        transitions=transitions,
        proposal=proposal,
        seed=0,
        prospection=True,
        planner_timeout_s=5.0,
    )


def test_the_explorer_walks_to_where_the_untried_action_may_work_and_tries_it() -> None:
    transitions, state = history()
    trajectory = explore(context(transitions, state), random.Random(0))
    *way, last = trajectory.actions
    assert last.name == "board" and last.args[:2] == ("d", "t")
    assert way and all(step.name == "walk" for step in way)
    # Executed in the real world, the way is possible and the untried action then works.
    world = Simulator(TRUTH, problem(state))
    for step in trajectory.actions:
        assert world.is_applicable(state, step), step
        state = world.apply(state, step)
    assert Atom("driving", ("d", "t")) in state


def test_only_atoms_a_learned_action_adds_count_as_reachable() -> None:
    _, state = history()
    walk_only = to_domain(SKELETON, {"walk": TRUTH.action("walk")})
    can_add = addable(walk_only, {"walk"}, state)
    assert can_add(("at-driver", ("d", "p4")))
    assert not can_add(("driving", ("d", "t")))  # board is not learned
    assert addable(TRUTH, {"walk", "board"}, state)(("driving", ("d", "t")))


UNTYPED = parse_domain(
    """
    (define (domain untyped)
      (:requirements :strips)
      (:predicates (driver ?x) (place ?x) (at ?x ?y))
      (:action walk :parameters (?d ?from ?to)
        :precondition (and (driver ?d) (place ?to) (at ?d ?from))
        :effect (and (not (at ?d ?from)) (at ?d ?to))))
    """
)


def test_in_an_untyped_skeleton_static_one_place_preconditions_act_as_types() -> None:
    state = frozenset(
        {
            Atom("driver", ("d",)),
            Atom("place", ("p",)),
            Atom("place", ("q",)),
            Atom("at", ("d", "p")),
        }
        | {Atom("at", ("truck", "p"))}
    )
    can_add = addable(UNTYPED, {"walk"}, state)
    assert can_add(("at", ("d", "q")))
    assert not can_add(("at", ("truck", "q")))  # no learned action moves what is no driver


def test_no_way_when_the_learned_actions_cannot_reach_the_facts() -> None:
    _, state = history()
    walk_only = to_domain(SKELETON, {"walk": TRUTH.action("walk")})
    there = way_to(walk_only, problem(state), {"walk"}, frozenset({Atom("at-driver", ("d", "p4"))}))
    assert there is not None and len(there) == 3
    assert (
        way_to(walk_only, problem(state), {"walk"}, frozenset({Atom("at-truck", ("t", "p1"))}))
        is None
    )


KITCHEN = """
    (define (domain kitchen)
      (:requirements :strips :typing)
      (:types agent place item)
      (:predicates (at ?a - agent ?l - place) (holds ?a - agent ?o - item)
                   (waved ?o - item) (cold ?o - item) (fridge ?l - place)
                   (road ?x ?y - place))
      (:action go :parameters (?a - agent ?from ?to - place)
        %s)
      (:action wave :parameters (?a - agent ?l - place ?o - item)
        %s)
      (:action chill :parameters (?a - agent ?l - place ?o - item)
        %s))
    """
KITCHEN_TRUTH = parse_domain(
    KITCHEN
    % (
        ":precondition (and (at ?a ?from) (road ?from ?to))"
        " :effect (and (not (at ?a ?from)) (at ?a ?to))",
        ":precondition (and (at ?a ?l) (holds ?a ?o)) :effect (waved ?o)",
        ":precondition (and (at ?a ?l) (holds ?a ?o) (fridge ?l)) :effect (cold ?o)",
    )
)
KITCHEN_SKELETON = parse_domain(KITCHEN % ("", "", ""))
ROOMS = ("l1", "l2", "l3")
KITCHEN_OBJECTS = (
    TypedName("a", ("agent",)),
    TypedName("o", ("item",)),
    *(TypedName(r, ("place",)) for r in ROOMS),
)


def test_a_try_far_likelier_to_work_is_walked_to_before_an_unlikely_one_here() -> None:
    """The agent holds o at l1; the fridge is at l3. Go and wave are learned (wave lends
    chill its (at ?a ?l)); chill failed once here. Trying it here for another place (where
    the agent is not) is unlikely to work; walking to l3 first is likelier per step."""
    roads = frozenset(Atom("road", (x, y)) for x in ROOMS for y in ROOMS if x != y)
    state = roads | {
        Atom("fridge", ("l3",)),
        Atom("at", ("a", "l1")),
        Atom("holds", ("a", "o")),
    }
    task = Problem("p", "kitchen", KITCHEN_OBJECTS, state, Atom("cold", ("o",)))
    world = Simulator(KITCHEN_TRUTH, task)
    steps = [
        GroundAction("go", ("a", "l1", "l2")),
        GroundAction("wave", ("a", "l2", "o")),
        GroundAction("go", ("a", "l2", "l1")),
    ]
    transitions = []
    for step in steps:
        after = world.apply(state, step)
        transitions.append(Transition(step, Snapshot(state), Snapshot(after)))
        state = after
    chill_here = GroundAction("chill", ("a", "l1", "o"))
    transitions.append(Transition(chill_here, Snapshot(state), Snapshot(state)))
    names = {"agent": ("a",), "item": ("o",), "place": ROOMS}
    proposal = propose_semantics(KITCHEN_SKELETON, transitions, names)
    sampling = SamplingContext(
        skeleton=KITCHEN_SKELETON,
        problem=replace(task, init=state),
        belief=Belief.empty(KITCHEN_SKELETON).update(proposal.actions),
        transitions=transitions,
        proposal=proposal,
        seed=0,
        prospection=True,
        planner_timeout_s=5.0,
    )
    trajectory = explore(sampling, random.Random(0))
    *way, last = trajectory.actions
    assert last == GroundAction("chill", ("a", "l3", "o")), trajectory
    assert GroundAction("go", ("a", "l1", "l3")) in way
    for step in trajectory.actions:
        assert world.is_applicable(state, step), step
        state = world.apply(state, step)
    assert Atom("cold", ("o",)) in state


def test_no_way_whose_first_step_already_failed_in_a_state_like_this() -> None:
    # As in the first test, but the walk the way starts with failed here before (under a
    # mask the believed state can be stale): the same way would fail the same way again.
    transitions, state = history()
    trajectory = explore(context(transitions, state), random.Random(0))
    first = trajectory.actions[0]
    assert first.name == "walk"
    stuck = [*transitions, Transition(first, Snapshot(state), Snapshot(state))]
    again = explore(context(stuck, state), random.Random(0))
    assert not again.actions or again.actions[0] != first
