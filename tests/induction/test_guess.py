"""The guess reported for actions never seen to work (guess.py): read from the skeleton's
names and the preconditions every learned action shares, and never planned with."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from app.envs import make_environment
from app.induction.backends import build_world
from app.induction.evidence import Snapshot, Transition, atom_from_text
from app.induction.lifting import Literal
from app.induction.loop import Reported, believed_domain, reported_domain, run, start
from app.induction.runner import induce
from app.induction.state import LoopConfig
from app.induction.symbolic.guess import (
    coincidences,
    guessed_actions,
    learned_nothing,
    not_needed_to_undo,
    without,
)
from app.metrics import action_paths
from app.pddl.model import Add, And, AndEffect, Atom, Delete, Domain, GroundAction, When
from app.pddl.parser import parse_domain
from app.pddl.writer import write_action
from tests.conftest import BENCHMARKS

LEARNED = ("gotolocation", "openobject", "closeobject", "pickupobject", "putobject")


def household_truth() -> Domain:
    return make_environment("household", {"seed": 0}).ground_truth().domain


def with_learned(truth: Domain, learned: tuple[str, ...]) -> Domain:
    """The truth, with every action outside ``learned`` reduced to its signature."""
    actions = tuple(a if a.name in learned else a.skeleton() for a in truth.actions)
    return replace(truth, actions=actions)


def lines(domain: Domain, name: str) -> set[str]:
    """The guessed action's precondition literals and add effects, as text."""
    action = guessed_actions(domain)[name]
    assert isinstance(action.precondition, And) and isinstance(action.effect, AndEffect)
    found = {str(p) if isinstance(p, Atom) else f"(not {p.arg})" for p in action.precondition.parts}
    return found | {str(e.atom) for e in action.effect.parts if isinstance(e, Add)}


def test_an_untried_action_gets_its_named_capability_result_and_the_shared_situation() -> None:
    domain = with_learned(household_truth(), LEARNED)
    assert sorted(guessed_actions(domain)) == [
        "cleanobject",
        "coolobject",
        "heatobject",
        "sliceobject",
        "toggleobject",
    ]
    # Every learned action over an agent and a location needs the agent there, every one
    # over a receptacle and a location needs the receptacle there: lent, as are the names.
    assert lines(domain, "cleanobject") == {
        "(atlocation ?a ?l)",
        "(receptacleatlocation ?r ?l)",
        "(cleanable ?o)",
        "(not (isclean ?o))",
        "(isclean ?o)",
    }
    # Not lent: (holds ?a ?o), which put needs and pickup makes; pickup's (handempty ?a),
    # which the others do not need; and the disjunction, a clause, not a literal.
    assert not any("holds" in line or "handempty" in line for line in lines(domain, "coolobject"))


def test_what_names_say_nothing_of_and_no_pattern_fits_one_way_is_not_guessed() -> None:
    domain = with_learned(household_truth(), LEARNED)
    # Heating makes a thing hot: English's irregular result, read as a named one.
    assert lines(domain, "heatobject") == {
        "(atlocation ?a ?l)",
        "(receptacleatlocation ?r ?l)",
        "(heatable ?o)",
        "(not (ishot ?o))",
        "(ishot ?o)",
    }
    # What no name reads (heat's microwave, a constant) is not guessed.
    assert not any("microwave" in line for line in lines(domain, "heatobject"))
    # Two items: which one is sliced, which one is sliceable, which one is at the place?
    assert lines(domain, "sliceobject") == {"(atlocation ?a ?l)"}


def test_a_capability_coincidentally_learned_by_every_action_is_not_lent() -> None:
    domain = with_learned(household_truth(), LEARNED)
    # Pickup and put learned (heatable ?o) by coincidence: each success was of a heatable item.
    bent = tuple(
        replace(a, precondition=And((*a.precondition.parts, Atom("heatable", ("?o",)))))
        if a.name in ("pickupobject", "putobject")
        else a
        for a in domain.actions
    )
    guessed = guessed_actions(replace(domain, actions=bent))
    assert "heatable" not in write_action(guessed["cleanobject"])


def test_learned_actions_are_left_as_learned_and_untyped_skeletons_lend_nothing() -> None:
    domain = with_learned(household_truth(), LEARNED)
    assert not set(guessed_actions(domain)) & set(LEARNED)
    assert all(not learned_nothing(domain.action(name)) for name in LEARNED)
    untyped = parse_domain(
        """
        (define (domain lift)
          (:requirements :strips)
          (:predicates (at ?x ?y) (on ?x ?y) (clear ?x))
          (:action move :parameters (?x ?from ?to)
            :precondition (and (at ?x ?from) (clear ?to))
            :effect (and (at ?x ?to) (not (at ?x ?from))))
          (:action lift :parameters (?x ?from ?to)
            :precondition (and (at ?x ?from) (clear ?x))
            :effect (on ?x ?to))
          (:action drop :parameters (?x ?y ?z)))
        """
    )
    assert guessed_actions(untyped) == {}  # (at ?x ?from) fits drop's places six ways


def test_the_guess_changes_the_report_only_never_what_the_loop_does() -> None:
    env = make_environment("household", {"seed": 0, "observability": "partial"})
    config = LoopConfig(seed=0, max_steps=200, max_iterations=100, max_wall_s=60)
    guessing = induce(env, config)
    env = make_environment("household", {"seed": 0, "observability": "partial"})
    plain = induce(env, replace(config, guess_from_names=False))
    assert guessing.state.transitions == plain.state.transitions
    assert guessing.goal_reached and plain.goal_reached
    assert plain.guessed == () and plain.f1 == plain.learned_f1
    assert "cleanobject" in guessing.guessed and plain.dropped == {}
    # Pick-up, seen on cups only, kept what cups are; the report drops those of other names.
    assert "(cleanable ?o)" in guessing.dropped["pickupobject"]
    assert guessing.learned_f1 == plain.f1
    assert guessing.f1 is not None and plain.f1 is not None
    assert guessing.f1.f1 > plain.f1.f1
    summary = guessing.summary()
    assert summary["guessed"] == list(guessing.guessed)
    assert summary["learned_f1"] == plain.f1.f1


def test_an_effect_every_learned_action_able_to_make_makes_is_lent_too() -> None:
    shop = parse_domain(
        """
        (define (domain shop)
          (:requirements :typing :negative-preconditions)
          (:types part colour)
          (:predicates (scheduled ?x - part) (cold ?x - part) (painted ?x - part ?c - colour)
                       (polished ?x - part))
          (:action polish :parameters (?x - part)
            :precondition (cold ?x) :effect (and (scheduled ?x) (polished ?x)))
          (:action paint :parameters (?x - part ?c - colour)
            :precondition (not (scheduled ?x)) :effect (and (scheduled ?x) (painted ?x ?c)))
          (:action drill :parameters (?x - part ?c - colour)))
        """
    )
    drill = guessed_actions(shop)["drill"]
    assert drill.effect == AndEffect((Add(Atom("scheduled", ("?x",))),))
    # One learned action needs the part cold, the other not: that is not lent. Paint, of
    # drill's parameter types in order, needs the part not scheduled and uses that up:
    # a lone twin's consumption is what an inverse would need the opposite of.
    assert drill.precondition == And(())


def test_another_actions_capability_is_dropped_as_a_coincidence_unless_confirmed() -> None:
    truth = household_truth()
    pickup = truth.action("pickupobject")
    assert isinstance(pickup.precondition, And)
    seen_on_fruit = replace(
        pickup,
        precondition=And((*pickup.precondition.parts, Atom("heatable", ("?o",)))),
    )
    actions = tuple(seen_on_fruit if a.name == "pickupobject" else a for a in truth.actions)
    domain = with_learned(replace(truth, actions=actions), (*LEARNED, "cleanobject"))
    heatable = Literal(Atom("heatable", ("?o",)))
    # Heat's name reads (heatable ?o), pick-up's does not: the report drops it there.
    assert coincidences(domain, {}) == {"pickupobject": (heatable,)}
    # Clean keeps its own (cleanable ?o); close keeps (openable ?r), as it undoes open's
    # (opened ?r); a literal a failure confirmed stays.
    assert coincidences(domain, {"pickupobject": [heatable]}) == {}
    kept = without(domain, coincidences(domain, {}))["pickupobject"]
    assert kept.precondition == pickup.precondition


def test_an_action_of_the_same_parameter_types_in_order_lends_what_names_do_not_read() -> None:
    domain = with_learned(household_truth(), (*LEARNED, "heatobject"))
    # Heat (?a ?l ?r ?o) lends clean (?a ?l ?r ?o) its (holds ?a ?o); not its
    # (heatable ?o) or (not (ishot ?o)), named, nor its microwave, a constant.
    assert lines(domain, "cleanobject") == {
        "(atlocation ?a ?l)",
        "(receptacleatlocation ?r ?l)",
        "(holds ?a ?o)",
        "(cleanable ?o)",
        "(not (isclean ?o))",
        "(isclean ?o)",
    }


def test_what_two_twins_both_do_is_lent_as_an_effect() -> None:
    truth = make_environment("overcooked", {}).ground_truth().domain
    learned = tuple(a.name for a in truth.actions if a.name not in ("left", "right"))
    left = guessed_actions(with_learned(truth, learned))["left"]
    # Up and down both move the chef from ?from to ?to.
    assert isinstance(left.effect, AndEffect)
    assert set(left.effect.parts) == {
        Add(Atom("at", ("?a", "?to"))),
        Delete(Atom("at", ("?a", "?from"))),
    }
    # One twin is not enough: clean, with heat alone learned, is not lent (isHot ?o).
    house = with_learned(household_truth(), (*LEARNED, "heatobject"))
    assert "(ishot ?o)" not in lines(house, "cleanobject")


def test_which_way_an_untried_move_runs_is_read_from_the_directions_its_twins_name() -> None:
    truth = make_environment("overcooked", {}).ground_truth().domain
    learned = tuple(a.name for a in truth.actions if a.name not in ("left", "right"))
    guessed = guessed_actions(with_learned(truth, learned))
    # Up needs (north ?from ?to), down (north ?to ?from): a relation says where ?to lies
    # from ?from, so right needs (east ?from ?to) and left, the other way, (east ?to ?from).
    assert guessed["left"].precondition == And(
        (Atom("at", ("?a", "?from")), Atom("east", ("?to", "?from")))
    )
    assert Atom("east", ("?from", "?to")) in guessed["right"].precondition.parts
    # A lone twin lends no relation as it is: down, with only up learned, runs the other way.
    down = guessed_actions(with_learned(truth, ("up",)))["down"]
    assert Atom("north", ("?to", "?from")) in down.precondition.parts
    assert Atom("north", ("?from", "?to")) not in down.precondition.parts
    # Several relations along the axis (floortile's left and right): the one named the
    # move's way, in the order its learned twin reads its own.
    tiles = parse_domain((BENCHMARKS / "floortile" / "domain.pddl").read_text())
    parts = guessed_actions(with_learned(tiles, ("up", "down", "right")))["left"].precondition
    assert Atom("left", ("?y", "?x")) in parts.parts
    relations = {a.predicate for a in parts.parts if isinstance(a, Atom)}
    assert not relations & {"right", "up", "down"}


class Unread:
    """Proposes as the symbolic backend does but, as an LLM proposer, reads no names."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner

    def propose(self, *args: Any) -> Any:
        return self.inner.propose(*args)


def test_an_llm_proposers_report_is_left_as_it_proposed() -> None:
    env = make_environment("household", {"seed": 0, "observability": "partial"})
    config = LoopConfig(seed=0, max_steps=200, max_iterations=100, max_wall_s=60)
    world = build_world(env, config, "symbolic", None)
    state = run(start(config), world, None)
    assert reported_domain(state, world).guessed
    unread = replace(world, semantics=Unread(world.semantics), cache={})
    believed = believed_domain(state, world)
    assert reported_domain(state, unread) == Reported(believed, believed)


def test_an_inverse_gets_neither_what_its_twin_consumes_nor_an_effect_that_goes_both_ways() -> None:
    truth = parse_domain((BENCHMARKS / "blocksworld" / "domain.pddl").read_text())
    domain = with_learned(truth, ("put-down", "stack", "unstack"))
    # Put-down needs the block held and uses that up: pick-up, its twin, makes it held.
    # Every learned move makes some block clear, and stack makes one not clear.
    assert [a.name for a in domain.actions if learned_nothing(a)] == ["pick-up"]
    assert "pick-up" not in guessed_actions(domain)


def test_an_actions_own_constant_fills_a_pattern_of_own_constants() -> None:
    truth = parse_domain((BENCHMARKS / "schedule" / "domain.pddl").read_text())
    domain = with_learned(truth, ("do-polish", "do-roll", "do-time-step"))
    # do-polish makes the polisher busy, do-roll the roller: do-lathe, the lathe. The time
    # step frees both by name, which undoes no machine's own.
    lathe = guessed_actions(domain)["do-lathe"]
    assert isinstance(lathe.effect, AndEffect)
    assert Add(Atom("busy", ("lathe",))) in lathe.effect.parts
    assert Add(Atom("busy", ("polisher",))) not in lathe.effect.parts


def test_an_action_named_as_undoing_a_learned_twin_needs_what_it_makes_and_reverses_it() -> None:
    truth = make_environment("blocksworld", {"task": 2}).ground_truth().domain
    # Robot task 2 reaches its goal without pickup: putdown, its undoing twin by name,
    # needs the block held and makes it clear, on the table, the hand empty.
    pickup = guessed_actions(with_learned(truth, ("putdown", "stack", "unstack")))["pickup"]
    assert sorted(action_paths(pickup)) == sorted(action_paths(truth.action("pickup")))
    # Stack and unstack, by the prefix; what stack needed and kept would be needed too.
    unstack = guessed_actions(with_learned(truth, ("pickup", "putdown", "stack")))["unstack"]
    assert sorted(action_paths(unstack)) == sorted(action_paths(truth.action("unstack")))


def _state(*atoms: str) -> Snapshot:
    return Snapshot(frozenset(atom_from_text(a) for a in atoms))


def _unstack_a_from_b(after: Snapshot) -> Transition:
    """Unstack a from b, where b stands on c: as learned when ``after`` holds exactly the
    learned changes."""
    before = _state("(on a b)", "(on b c)", "(ontable c)", "(clear a)", "(handempty)")
    return Transition(GroundAction("unstack", ("a", "b")), before, after)


def test_a_literal_seen_false_just_after_the_twin_it_undoes_worked_is_not_needed() -> None:
    truth = make_environment("blocksworld", {"task": 1}).ground_truth().domain
    stack = truth.action("stack")
    assert isinstance(stack.precondition, And)
    onto_table_blocks = replace(
        stack, precondition=And((*stack.precondition.parts, Atom("ontable", ("?y",))))
    )
    domain = replace(
        truth, actions=tuple(onto_table_blocks if a.name == "stack" else a for a in truth.actions)
    )
    ontable_y = Literal(Atom("ontable", ("?y",)))
    as_learned = _state("(holding a)", "(clear b)", "(on b c)", "(ontable c)")
    # Stack, seen to work onto blocks on the table only, kept (ontable ?y); unstack, which
    # stack undoes, left b off the table: stacking a back onto b needs no table under b.
    assert not_needed_to_undo(domain, [_unstack_a_from_b(as_learned)], {}) == {
        "stack": (ontable_y,)
    }
    assert not_needed_to_undo(domain, [_unstack_a_from_b(as_learned)], {"stack": [ontable_y]}) == {}
    # A twin's success that went otherwise than learned (a slip: a on the table) or where
    # the literal was hidden says nothing.
    slipped = _state("(ontable a)", "(clear a)", "(clear b)", "(on b c)", "(ontable c)")
    hidden = Snapshot(as_learned.true_atoms, frozenset({atom_from_text("(ontable b)")}))
    assert not_needed_to_undo(domain, [_unstack_a_from_b(slipped)], {}) == {}
    assert not_needed_to_undo(domain, [_unstack_a_from_b(hidden)], {}) == {}
    # The true domain keeps all it needs: nothing of it is false after an unstack.
    assert not_needed_to_undo(truth, [_unstack_a_from_b(as_learned)], {}) == {}
    # A twin with a conditional effect says nothing: which changes were its own is unclear.
    unstack = domain.action("unstack")
    assert isinstance(unstack.effect, AndEffect)
    when = When(Atom("on", ("?y", "?x")), Add(Atom("clear", ("?y",))))
    conditional = replace(unstack, effect=AndEffect((*unstack.effect.parts, when)))
    actions = tuple(conditional if a.name == "unstack" else a for a in domain.actions)
    unsure = replace(domain, actions=actions)
    assert not_needed_to_undo(unsure, [_unstack_a_from_b(as_learned)], {}) == {}


def test_a_robot_run_with_slips_reports_stack_without_the_table_its_successes_had() -> None:
    env = make_environment("blocksworld", {"task": 1, "seed": 1, "failure_rate": 0.1})
    result = induce(env, LoopConfig(seed=1, hard_evidence=False, max_steps=300, max_wall_s=60))
    assert result.goal_reached
    assert result.dropped == {"stack": ("(ontable ?y)",)}
    assert result.f1 is not None and result.f1.f1 == 1.0
    assert result.learned_f1 is not None and result.learned_f1.f1 < 1.0
