"""Kin actions (the same parameters, the same adds) pool what they were seen to do, and an
effect no condition over the action's terms explains gets one with a witness object."""

from __future__ import annotations

from app.induction.evidence import Snapshot, Transition
from app.induction.lifting import Literal
from app.induction.symbolic.kin import distinctive, kin_of
from app.induction.symbolic.semantics import propose_semantics
from app.pddl.model import (
    Action,
    Add,
    And,
    Atom,
    Delete,
    ForallEffect,
    GroundAction,
    TypedName,
    When,
)
from app.pddl.parser import parse_domain

# RTFM in small: cells, two moves, helmets put on where they lie, one dragon (a constant).
DOMAIN = parse_domain(
    """
    (define (domain mini-rtfm)
      (:requirements :typing :conditional-effects)
      (:types cell helmet dragon)
      (:constants g - dragon)
      (:predicates (at ?c - cell) (up ?a ?b - cell) (down ?a ?b - cell)
                   (helmet-at ?h - helmet ?c - cell) (wearing ?h - helmet)
                   (dragon-at ?d - dragon ?c - cell) (beats ?h - helmet ?d - dragon) (won))
      (:action up :parameters (?from ?to - cell))
      (:action down :parameters (?from ?to - cell))
      (:action look :parameters (?from ?to - cell)))
    """
)
OBJECTS = {
    "cell": ("c1", "c2", "c3", "c4"),
    "helmet": ("h1", "h2"),
    "dragon": ("g",),
}
GRID = ["(up c2 c1)", "(up c3 c2)", "(up c4 c3)", "(down c1 c2)", "(down c2 c3)", "(down c3 c4)"]


def atom(text: str) -> Atom:
    name, *args = text.strip("()").split()
    return Atom(name, tuple(args))


def state(*texts: str) -> frozenset[Atom]:
    return frozenset(atom(t) for t in (*GRID, "(beats h1 g)", *texts))


def move(name: str, src: str, dst: str, before: list[str], after: list[str]) -> Transition:
    return Transition(
        GroundAction(name, (src, dst)), Snapshot(state(*before)), Snapshot(state(*after))
    )


def effects_of(action: Action) -> list[str]:
    return sorted(str(e) for e in action.effect.parts)  # type: ignore[attr-defined]


def test_a_helmet_seen_put_on_by_one_move_is_put_on_by_its_kin() -> None:
    transitions = [
        move("up", "c3", "c2", ["(at c3)", "(helmet-at h1 c2)"], ["(at c2)", "(wearing h1)"]),
        move("up", "c2", "c1", ["(at c2)", "(wearing h1)"], ["(at c1)", "(wearing h1)"]),
        move("down", "c1", "c2", ["(at c1)", "(wearing h1)"], ["(at c2)", "(wearing h1)"]),
    ]
    proposal = propose_semantics(DOMAIN, transitions, OBJECTS)
    # down never stepped onto a helmet; up did, and the two move their agent alike.
    put_on = ForallEffect(
        (TypedName("?q0", ("helmet",)),),
        When(Atom("helmet-at", ("?q0", "?to")), Add(Atom("wearing", ("?q0",)))),
    )
    assert put_on in proposal.actions["down"].effect.parts  # type: ignore[attr-defined]
    assert put_on in proposal.actions["up"].effect.parts  # type: ignore[attr-defined]
    # Each keeps its own precondition: down's direction is its own.
    assert Atom("down", ("?from", "?to")) in proposal.actions["down"].precondition.parts  # type: ignore[attr-defined]
    assert Atom("up", ("?from", "?to")) not in proposal.actions["down"].precondition.parts  # type: ignore[attr-defined]


def test_actions_that_add_different_things_are_no_kin() -> None:
    transitions = [
        move("up", "c2", "c1", ["(at c2)"], ["(at c1)"]),
        move("look", "c1", "c2", ["(at c1)"], ["(at c1)", "(dragon-at g c2)"]),
    ]
    kin = kin_of(
        DOMAIN,
        {
            n: propose_semantics(DOMAIN, transitions, OBJECTS).hypotheses[n].effect
            for n in ("up", "look")
        },
    )
    assert kin == {"up": (), "look": ()}


def test_what_tells_kin_apart_is_distinctive_in_both_polarities() -> None:
    up, down = (Literal(Atom(n, ("?from", "?to"))) for n in ("up", "down"))
    at = Literal(Atom("at", ("?from",)))
    wall = Literal(Atom("wall", ("?to",)))  # kept by up, never seen false by down: usable
    evidence = {"up": ((at, up, wall), (down,)), "down": ((at, down), (up,))}
    found = distinctive(DOMAIN, "up", evidence)
    assert found == {up, down, up.negated(), down.negated()}


def test_a_witness_condition_holds_for_no_object_before_a_case_without_the_effect() -> None:
    # (won) after a step while some cell off the way is lit; not after a step onto a lit
    # cell. "(forall ?q0 (when (lit ?q0) (won)))" would claim a win there too (the forall
    # ranges over the call's own cells as well), so no witness condition is proposed.
    lit = parse_domain(
        """
        (define (domain lamps)
          (:requirements :typing :conditional-effects)
          (:types cell)
          (:predicates (at ?c - cell) (lit ?c - cell) (won))
          (:action step :parameters (?from ?to - cell)))
        """
    )

    def step(src: str, dst: str, before: list[str], won: bool) -> Transition:
        b = frozenset(atom(t) for t in (f"(at {src})", *before))
        a = (
            (b - {atom(f"(at {src})")})
            | {atom(f"(at {dst})")}
            | ({atom("(won)")} if won else set())
        )
        return Transition(GroundAction("step", (src, dst)), Snapshot(b), Snapshot(a))

    transitions = [
        step("c1", "c2", ["(lit c3)"], won=True),
        step("c1", "c4", ["(lit c4)"], won=False),
        step("c1", "c2", [], won=False),
    ]
    cells = {"cell": ("c1", "c2", "c3", "c4")}
    effects = propose_semantics(lit, transitions, cells).actions["step"].effect.parts  # type: ignore[attr-defined]
    assert not any(isinstance(e, ForallEffect) for e in effects)


def test_a_win_decided_by_the_helmet_worn_is_said_with_a_witness() -> None:
    lose = ["(at c3)", "(dragon-at g c2)", "(wearing h2)"]
    win = ["(at c3)", "(dragon-at g c2)", "(wearing h1)"]
    transitions = [
        move("up", "c4", "c3", ["(at c4)", "(wearing h1)"], ["(at c3)", "(wearing h1)"]),
        move("up", "c3", "c2", lose, [*lose[1:], "(at c2)"]),
        move("up", "c3", "c2", win, [*win[1:], "(at c2)", "(won)"]),
    ]
    proposal = propose_semantics(DOMAIN, transitions, OBJECTS)
    helmet = TypedName("?q0", ("helmet",))
    # No literal over the move's cells and the dragon tells the win from the loss; the
    # helmet worn, and what it beats, do.
    condition = And(
        (
            Atom("dragon-at", ("g", "?to")),
            Atom("wearing", ("?q0",)),
            Atom("beats", ("?q0", "g")),
        )
    )
    found = [
        e
        for e in proposal.actions["up"].effect.parts  # type: ignore[attr-defined]
        if isinstance(e, ForallEffect)
        and isinstance(e.effect, When)
        and e.effect.effect == Add(Atom("won", ()))
    ]
    assert len(found) == 1 and found[0].variables == (helmet,)
    assert set(found[0].effect.condition.parts) == set(condition.parts)  # type: ignore[attr-defined]


def test_the_same_adds_with_deletes_that_disagree_are_no_kin() -> None:
    # Untyped logistics: fly-airplane adds (at ?x0 ?x2) as unload does, but deletes where
    # the airplane was, not what was in it.
    logistics = parse_domain(
        """
        (define (domain cargo)
          (:requirements :strips)
          (:predicates (at ?x ?y) (in ?x ?y))
          (:action unload :parameters (?obj ?plane ?loc))
          (:action fly :parameters (?plane ?from ?to))
          (:action drop :parameters (?obj ?truck ?loc)))
        """
    )
    at, inside = (lambda *a: Atom("at", a)), (lambda *a: Atom("in", a))
    effects = {
        "unload": (Add(at("?obj", "?loc")), Delete(inside("?obj", "?plane"))),
        "drop": (Add(at("?obj", "?loc")), Delete(inside("?obj", "?truck"))),
        "fly": (Add(at("?plane", "?to")), Delete(at("?plane", "?from"))),
    }
    assert kin_of(logistics, effects) == {"unload": ("drop",), "drop": ("unload",), "fly": ()}
    # Deletes {}, {p} and {q}: each of the last two is alike with the first, not with each
    # other, so there is no group at all (the sampler and the learner would disagree on it).
    shaky = {
        "unload": (Add(at("?obj", "?loc")),),
        "drop": (Add(at("?obj", "?loc")), Delete(inside("?obj", "?truck"))),
        "fly": (Add(at("?plane", "?to")), Delete(at("?plane", "?from"))),
    }
    assert kin_of(logistics, shaky) == {"unload": (), "drop": (), "fly": ()}
