"""Object classes of an untyped skeleton, and each parameter's likely class after failures."""

from __future__ import annotations

from dataclasses import replace

import pytest

from app.induction.evidence import Snapshot, Transition
from app.induction.lifting import Literal
from app.induction.symbolic.classes import NO_CLASS, class_marginals, object_classes
from app.induction.symbolic.sampler import _Schema
from app.pddl.model import Atom, GroundAction, Problem, TypedName
from app.pddl.parser import parse_domain

DEPOT = parse_domain(
    """
    (define (domain depot)
      (:requirements :strips)
      (:predicates (truck ?x) (place ?x) (crate ?x) (surface ?x) (clear ?x) (at ?x ?y))
      (:action drive :parameters (?x ?y ?z)))
    """
)
INIT = frozenset(
    {
        Atom("truck", ("t1",)),
        Atom("place", ("p1",)),
        Atom("place", ("p2",)),
        Atom("crate", ("c1",)),
        Atom("surface", ("c1",)),
        Atom("surface", ("s1",)),
        Atom("clear", ("c1",)),
        Atom("at", ("t1", "p1")),
        Atom("at", ("c1", "p1")),
    }
)
PROBLEM = Problem(
    "p",
    "depot",
    tuple(TypedName(n, ("object",)) for n in ("t1", "p1", "p2", "c1", "s1")),
    INIT,
    Atom("at", ("t1", "p2")),
)


def failed(*args: str) -> Transition:
    return Transition(GroundAction("drive", args), Snapshot(INIT), Snapshot(INIT))


def test_the_classes_are_the_unary_facts_never_seen_to_change() -> None:
    classes = object_classes(DEPOT, PROBLEM, [])
    assert classes is not None
    assert classes.names == {"truck", "place", "crate", "surface", "clear"}
    assert classes.of["c1"] == {"crate", "surface", "clear"}
    # Once a transition shows (clear c1) go, clear is a fluent, not a class.
    cleared = Snapshot(INIT - {Atom("clear", ("c1",))})
    moved = [Transition(GroundAction("drive", ("t1", "p1", "p2")), Snapshot(INIT), cleared)]
    classes = object_classes(DEPOT, PROBLEM, moved)
    assert classes is not None and "clear" not in classes.names


def test_a_typed_skeleton_has_no_classes_to_infer() -> None:
    typed = parse_domain(
        """
        (define (domain t)
          (:requirements :strips :typing)
          (:types truck)
          (:predicates (big ?x - truck))
          (:action go :parameters (?x - truck)))
        """
    )
    objects = (TypedName("a", ("truck",)), TypedName("b", ("truck",)))
    problem = Problem("p", "t", objects, frozenset({Atom("big", ("a",))}), Atom("big", ("b",)))
    assert object_classes(typed, problem, []) is None
    # Its declared types away, (big a) would be a class.
    untyped = replace(typed, types=())
    assert object_classes(untyped, problem, []) is not None


def test_each_failure_lowers_the_classes_its_objects_had_in_their_places() -> None:
    classes = object_classes(DEPOT, PROBLEM, [])
    assert classes is not None
    action = DEPOT.action("drive")
    before = class_marginals(action, classes, [])
    assert before[0]["crate"] == pytest.approx(1 / 6)
    # A crate as ?x failed, three times with places: crate, surface and clear lose for ?x.
    history = [failed("c1", "p1", "p2")] * 3
    after = class_marginals(action, classes, history)
    assert after[0]["crate"] < before[0]["crate"]
    assert after[0]["truck"] > before[0]["truck"]
    # Each parameter's chances still sum to one, "no class" included.
    for marginal in after:
        assert sum(marginal.values()) == pytest.approx(1.0)
        assert NO_CLASS in marginal


def test_the_explorer_reads_class_tests_as_one_class_per_parameter() -> None:
    classes = object_classes(DEPOT, PROBLEM, [])
    action = DEPOT.action("drive")
    history = [failed("c1", "p1", "p2")] * 3
    schema = _Schema(DEPOT, action, None, history, frozenset(), frozenset(), classes)
    prior = dict(zip(schema.literals, schema.prior, strict=True))
    truck_x, crate_x = Literal(Atom("truck", ("?x",))), Literal(Atom("crate", ("?x",)))
    assert prior[truck_x] > prior[crate_x]
    # Without the classes, each test is an independent literal with the same prior.
    plain = _Schema(DEPOT, action, None, history, frozenset())
    plain_prior = dict(zip(plain.literals, plain.prior, strict=True))
    assert plain_prior[truck_x] == plain_prior[crate_x]


def test_a_failure_that_may_have_been_a_silent_success_counts_for_less() -> None:
    classes = object_classes(DEPOT, PROBLEM, [])
    assert classes is not None
    action = DEPOT.action("drive")
    history = [failed("c1", "p1", "p2")] * 3
    sure = class_marginals(action, classes, history)
    doubtful = class_marginals(action, classes, [], history)
    uniform = class_marginals(action, classes, [])
    assert sure[0]["crate"] < doubtful[0]["crate"] < uniform[0]["crate"]


def test_a_name_keeps_the_class_model_away_from_the_action() -> None:
    # ?truck names its class: the name prior stays, and the other tests stay independent.
    named = parse_domain(
        """
        (define (domain depot)
          (:requirements :strips)
          (:predicates (truck ?x) (place ?x) (crate ?x) (surface ?x) (clear ?x) (at ?x ?y))
          (:action drive :parameters (?truck ?y ?z)))
        """
    )
    classes = object_classes(named, PROBLEM, [])
    action = named.action("drive")
    history = [failed("c1", "p1", "p2")] * 3
    with_classes = _Schema(named, action, None, history, frozenset(), frozenset(), classes)
    without = _Schema(named, action, None, history, frozenset())
    assert with_classes.prior == without.prior
