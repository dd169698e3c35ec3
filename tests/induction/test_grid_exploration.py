"""The learner on grid moves: a relation named like its action, mirror images confirmed as
one fact, alike actions lending preconditions, and exploration that goes for states never
seen (what the rtfm room needs)."""

from __future__ import annotations

import itertools
import random
from dataclasses import replace

from app.belief import Belief
from app.induction.evidence import Snapshot, Transition
from app.induction.lifting import Literal
from app.induction.modules import SamplingContext
from app.induction.symbolic.sampler import (
    NAMED_PRIOR,
    _path_to_novelty,
    _prior,
    _sibling_literals,
    explore,
)
from app.induction.symbolic.semantics import propose_semantics
from app.pddl.model import Atom, GroundAction, Problem, TypedName
from app.pddl.parser import parse_domain
from app.pddl.simulator import Simulator

DOMAIN = parse_domain(
    """
    (define (domain line)
      (:requirements :strips :typing)
      (:types cell)
      (:predicates (at ?c - cell) (east ?a ?b - cell) (west ?a ?b - cell))
      (:action east :parameters (?from ?to - cell))
      (:action west :parameters (?from ?to - cell)))
    """
)
CELLS = ("c1", "c2", "c3", "c4")
ROAD = frozenset(
    {Atom("east", (a, b)) for a, b in itertools.pairwise(CELLS)}
    | {Atom("west", (b, a)) for a, b in itertools.pairwise(CELLS)}
)


def at(cell: str) -> Snapshot:
    return Snapshot(ROAD | {Atom("at", (cell,))})


def move(name: str, a: str, b: str, *, ok: bool = True) -> Transition:
    return Transition(GroundAction(name, (a, b)), at(a), at(b) if ok else at(a))


def test_a_relation_named_like_the_action_is_a_likely_precondition() -> None:
    east = DOMAIN.action("east")
    named = Literal(Atom("east", ("?from", "?to")))
    assert _prior(named, 12, 2, east) == NAMED_PRIOR
    for other in (Atom("east", ("?to", "?from")), Atom("west", ("?to", "?from"))):
        assert _prior(Literal(other), 12, 2, east) < NAMED_PRIOR


def test_a_literal_and_its_mirror_image_are_confirmed_together() -> None:
    # (east ?from ?to) and (west ?to ?from) say the same: a failure where both are false
    # (and nothing else) confirms the fact, so exploration stops testing it.
    transitions = [move("east", "c1", "c2"), move("east", "c2", "c4", ok=False)]
    proposal = propose_semantics(DOMAIN, transitions, {"cell": CELLS})
    confirmed = {str(lit) for lit in proposal.hypotheses["east"].confirmed}
    assert confirmed == {"(east ?from ?to)", "(west ?to ?from)"}
    precondition = {str(f) for f in proposal.actions["east"].precondition.parts}  # type: ignore[attr-defined]
    assert precondition == {"(at ?from)", "(east ?from ?to)"}


def test_exploration_walks_to_a_state_never_seen() -> None:
    # Back and forth between c1 and c2: from c2, c3 is new and c1 is not.
    seen = [move("east", "c1", "c2"), move("west", "c2", "c1"), move("east", "c1", "c2")]
    # Failures at c2 that confirm every precondition, so no test outranks a known move.
    for name, a, b in (("east", "c3", "c4"), ("east", "c2", "c1"), ("west", "c3", "c2")):
        seen.append(Transition(GroundAction(name, (a, b)), at("c2"), at("c2")))
    seen.append(Transition(GroundAction("west", ("c2", "c3")), at("c2"), at("c2")))
    objects = tuple(TypedName(c, ("cell",)) for c in CELLS)
    problem = Problem("p", "line", objects, at("c2").true_atoms, Atom("at", ("c4",)))
    proposal = propose_semantics(DOMAIN, seen, {"cell": CELLS})
    belief = Belief.empty(DOMAIN).update(proposal.actions)
    for seed in range(8):
        context = SamplingContext(
            skeleton=DOMAIN,
            problem=problem,
            belief=belief,
            transitions=seen,
            proposal=proposal,
            seed=seed,
            prospection=True,
            planner_timeout_s=5.0,
        )
        first = explore(context, random.Random(seed)).actions[0]
        assert first == GroundAction("east", ("c2", "c3")), seed


def test_alike_actions_lend_their_preconditions_but_not_their_own_relation() -> None:
    proposal = propose_semantics(DOMAIN, [move("east", "c1", "c2")], {"cell": CELLS})
    lent = _sibling_literals(DOMAIN, DOMAIN.action("west"), proposal.hypotheses)
    assert {str(lit) for lit in lent} == {"(at ?from)"}


def test_the_walk_to_the_nearest_state_never_seen() -> None:
    seen = [move("east", "c1", "c2"), move("west", "c2", "c1")]
    proposal = propose_semantics(DOMAIN, seen, {"cell": CELLS})
    learned = replace(DOMAIN, actions=tuple(proposal.actions[a.name] for a in DOMAIN.actions))
    objects = tuple(TypedName(c, ("cell",)) for c in CELLS)
    problem = Problem("p", "line", objects, at("c1").true_atoms, Atom("at", ("c4",)))
    states = {s.true_atoms for t in seen for s in (t.before, t.after)}
    path = _path_to_novelty(
        Simulator(learned, problem),
        at("c1").true_atoms,
        lambda _, __, after: after not in states,
        frozenset({"east", "west"}),
    )
    assert path == (GroundAction("east", ("c1", "c2")), GroundAction("east", ("c2", "c3")))
    everything = states | {at(c).true_atoms for c in CELLS}
    simulator = Simulator(learned, problem)
    nowhere_new = _path_to_novelty(
        simulator, at("c1").true_atoms, lambda _, __, after: after not in everything,
        frozenset({"east"}),
    )  # fmt: skip
    assert nowhere_new == ()


CARGO = parse_domain(
    """
    (define (domain cargo)
      (:requirements :strips)
      (:predicates (at ?x ?y) (in ?x ?y) (truck ?x) (empty ?x))
      (:action load :parameters (?obj ?truck ?loc))
      (:action unload :parameters (?obj ?truck ?loc))
      (:action load-van :parameters (?obj ?truck ?loc))
      (:action board :parameters (?driver ?truck ?loc)))
    """
)


def test_what_a_sibling_consumes_is_lent_to_a_kind_of_it_not_to_an_inverse() -> None:
    before = frozenset(
        {
            Atom("at", ("o", "l")),
            Atom("at", ("t", "l")),
            Atom("truck", ("t",)),
            Atom("empty", ("t",)),
        }
    )
    after = (before - {Atom("at", ("o", "l"))}) | {Atom("in", ("o", "t"))}
    loaded = Transition(GroundAction("load", ("o", "t", "l")), Snapshot(before), Snapshot(after))
    names = {"object": ("o", "t", "l", "d")}
    proposal = propose_semantics(CARGO, [loaded], names)
    # load deletes (at ?obj ?loc) for good: unload, its likely inverse, is not lent it.
    lent = {
        str(lit) for lit in _sibling_literals(CARGO, CARGO.action("unload"), proposal.hypotheses)
    }
    assert "(at ?obj ?loc)" not in lent
    assert {"(at ?truck ?loc)", "(truck ?truck)", "(empty ?truck)"} <= lent
    # load-van, named by the same verb, is another kind of load, no inverse: it is lent.
    lent = {
        str(lit) for lit in _sibling_literals(CARGO, CARGO.action("load-van"), proposal.hypotheses)
    }
    assert "(at ?obj ?loc)" in lent
    # board's ?driver is not load's ?obj: nothing about it is lent (untyped: names are types).
    lent = {
        str(lit) for lit in _sibling_literals(CARGO, CARGO.action("board"), proposal.hypotheses)
    }
    assert not any("?driver" in lit for lit in lent)
    assert "(at ?truck ?loc)" in lent


KITCHEN = parse_domain(
    """
    (define (domain kitchen)
      (:requirements :strips :typing)
      (:types agent location receptacle item)
      (:predicates (at ?a - agent ?l - location) (rat ?r - receptacle ?l - location)
                   (holds ?a - agent ?o - item) (hot ?o - item))
      (:action put :parameters (?a - agent ?l - location ?o - item ?r - receptacle))
      (:action heat :parameters (?a - agent ?l - location ?r - receptacle ?o - item)))
    """
)


def test_the_same_parameters_in_another_order_are_alike_by_name_and_type() -> None:
    # ALFRED's PutObject(?a ?l ?o ?r) and HeatObject(?a ?l ?r ?o): heat is lent put's
    # "the agent is where the receptacle is", renamed by name, not by position. Put's
    # (holds ?a ?o) it consumes for good, so that is not lent.
    before = frozenset(
        {
            Atom("at", ("me", "kitchen")),
            Atom("rat", ("oven", "kitchen")),
            Atom("holds", ("me", "pie")),
        }
    )
    after = before - {Atom("holds", ("me", "pie"))}
    put = Transition(
        GroundAction("put", ("me", "kitchen", "pie", "oven")), Snapshot(before), Snapshot(after)
    )
    names = {"agent": ("me",), "location": ("kitchen",), "receptacle": ("oven",), "item": ("pie",)}
    proposal = propose_semantics(KITCHEN, [put], names)
    lent = {
        str(lit) for lit in _sibling_literals(KITCHEN, KITCHEN.action("heat"), proposal.hypotheses)
    }
    assert {"(at ?a ?l)", "(rat ?r ?l)"} <= lent
    assert "(holds ?a ?o)" not in lent
