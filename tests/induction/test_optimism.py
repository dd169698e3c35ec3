"""Optimistic planning: when the believed (most specific) domain has no plan, the plan on the
most general domain the evidence allows goes toward the goal and tests what is in its way."""

from __future__ import annotations

import random
from collections.abc import Mapping
from dataclasses import replace

from app.belief import Belief, to_domain
from app.induction.evidence import Snapshot, Transition
from app.induction.modules import SamplingContext
from app.induction.symbolic.optimism import (
    COPY_MARK,
    RELAX_COST,
    optimistic_domain,
    optimistic_task,
    plan_optimistically,
    unseen_adds,
)
from app.induction.symbolic.sampler import SymbolicSampler, plan_with_belief
from app.induction.symbolic.semantics import propose_semantics
from app.pddl.model import (
    AndEffect,
    Atom,
    Domain,
    GroundAction,
    Increase,
    Number,
    Or,
    Problem,
    TypedName,
)
from app.pddl.parser import parse_domain

SKELETON = parse_domain(
    """
    (define (domain kitchen)
      (:requirements :strips :typing)
      (:types obj place)
      (:predicates (at-agent ?p - place) (at ?o - obj ?p - place) (holding ?o - obj)
                   (sliceable ?o - obj) (handempty))
      (:action pickup :parameters (?o - obj ?p - place)))
    """
)
OBJECTS = (
    TypedName("apple", ("obj",)),
    TypedName("mug", ("obj",)),
    TypedName("table", ("place",)),
    TypedName("counter", ("place",)),
)
INIT = frozenset(
    {
        Atom("at-agent", ("table",)),
        Atom("at", ("apple", "table")),
        Atom("at", ("mug", "table")),
        Atom("sliceable", ("apple",)),
        Atom("handempty", ()),
    }
)
GOAL = Atom("holding", ("mug",))


def picked_apple() -> Transition:
    after = (INIT - {Atom("at", ("apple", "table")), Atom("handempty", ())}) | {
        Atom("holding", ("apple",))
    }
    return Transition(GroundAction("pickup", ("apple", "table")), Snapshot(INIT), Snapshot(after))


def failed(*args: str) -> Transition:
    return Transition(GroundAction("pickup", args), Snapshot(INIT), Snapshot(INIT))


def learner_context(
    skeleton: Domain,
    transitions: list[Transition],
    names: Mapping[str, tuple[str, ...]],
    problem: Problem,
) -> SamplingContext:
    proposal = propose_semantics(skeleton, transitions, names)
    return SamplingContext(
        skeleton=skeleton,
        problem=problem,
        belief=Belief.empty(skeleton).update(proposal.actions),
        transitions=transitions,
        proposal=proposal,
        seed=0,
        prospection=True,
        planner_timeout_s=5.0,
    )


def context(transitions: list[Transition], skeleton: Domain = SKELETON) -> SamplingContext:
    names = {"obj": ("apple", "mug"), "place": ("table", "counter")}
    return learner_context(
        skeleton, transitions, names, Problem("p", "kitchen", OBJECTS, INIT, GOAL)
    )


def test_one_success_leaves_a_spurious_precondition_that_blocks_the_believed_plan() -> None:
    ctx = context([picked_apple()])
    assert plan_with_belief(ctx, random.Random(0)) is None  # (sliceable ?o) was believed


def test_the_optimistic_plan_tries_the_action_where_the_spurious_literal_is_false() -> None:
    ctx = context([picked_apple()])
    trajectory = plan_optimistically(ctx)
    assert trajectory is not None and trajectory.source == "optimistic-plan"
    assert trajectory.actions[-1].name == "pickup" and trajectory.actions[-1].args[0] == "mug"
    # The sampler takes it when the believed domain has no plan.
    assert SymbolicSampler().sample(ctx).source == "optimistic-plan"


def test_a_failure_several_literals_explain_becomes_a_disjunction_the_plan_satisfies() -> None:
    # Picking the mug up at the counter failed: the agent was not there, the mug was not
    # there, and the mug is not sliceable. One of the three is needed.
    history = [picked_apple(), failed("mug", "counter")]
    ctx = context(history)
    hypotheses = ctx.proposal.hypotheses if ctx.proposal else {}
    likely = to_domain(SKELETON, ctx.belief.most_likely())
    general = optimistic_domain(SKELETON, likely, hypotheses, history)
    assert general is not None
    precondition = general.action("pickup").precondition
    assert any(isinstance(part, Or) for part in getattr(precondition, "parts", ()))
    trajectory = plan_optimistically(ctx)
    assert trajectory is not None
    assert trajectory.actions == (GroundAction("pickup", ("mug", "table")),)


def test_no_optimistic_plan_that_would_fail_as_an_earlier_one_did() -> None:
    # The mug, not sliceable, failed to come up at the table where everything else held:
    # (sliceable ?o) is proved needed, and no plan can get the mug.
    history = [picked_apple(), failed("mug", "table")]
    assert plan_optimistically(context(history)) is None


SHELVES_TEXT = """
    (define (domain shelves)
      (:requirements :strips :typing :negative-preconditions :disjunctive-preconditions)
      (:types obj rec)
      (:predicates (holding ?o - obj) (in ?o - obj ?r - rec) (openable ?r - rec)
                   (opened ?r - rec))
      (:action put :parameters (?o - obj ?r - rec)))
    """
SHELVES = parse_domain(SHELVES_TEXT)
SHELF_OBJECTS = (
    TypedName("apple", ("obj",)),
    TypedName("table", ("rec",)),
    TypedName("cabinet", ("rec",)),
)
HOLDING = frozenset({Atom("holding", ("apple",)), Atom("openable", ("cabinet",))})
ON_TABLE = (HOLDING - {Atom("holding", ("apple",))}) | {Atom("in", ("apple", "table"))}
# Put worked on the table (not openable) and failed on the closed cabinet.
PUT_TABLE_THEN_CABINET = [
    Transition(GroundAction("put", ("apple", "table")), Snapshot(HOLDING), Snapshot(ON_TABLE)),
    Transition(GroundAction("put", ("apple", "cabinet")), Snapshot(HOLDING), Snapshot(HOLDING)),
]


def shelf_context(skeleton: Domain, history: list[Transition]) -> SamplingContext:
    """Holding the apple, the goal is the apple in the cabinet."""
    goal = Atom("in", ("apple", "cabinet"))
    problem = Problem("p", skeleton.name, SHELF_OBJECTS, HOLDING, goal)
    names = {"obj": ("apple",), "rec": ("table", "cabinet")}
    return learner_context(skeleton, history, names, problem)


def test_where_preconditions_may_be_disjunctions_a_proved_negative_literal_is_not_required() -> (
    None
):
    # Put worked on the table (not openable) and failed on the closed cabinet: the only
    # kept literal false then was (not (openable ?r)), half of (or (not (openable ?r))
    # (opened ?r)), whose other half the most specific hypothesis never kept.
    history = PUT_TABLE_THEN_CABINET
    ctx = shelf_context(SHELVES, history)
    assert ctx.proposal is not None
    h = ctx.proposal.hypotheses["put"]
    assert any(not lit.positive and lit.atom.predicate == "openable" for lit in h.confirmed)
    likely = to_domain(SHELVES, ctx.belief.most_likely())
    general = optimistic_domain(SHELVES, likely, ctx.proposal.hypotheses, history)
    assert general is not None
    assert "openable" not in str(general.action("put").precondition)
    assert "openable" in str(likely.action("put").precondition)
    # Its plan would put the apple in the closed cabinet again, where that already failed
    # in a state that looked the same (and nothing makes (opened ?r)): not worth a step.
    assert plan_optimistically(ctx) is None


# The shelves with actions that open and close a receptacle.
CUPBOARD_TEXT = SHELVES_TEXT.replace("(domain shelves)", "(domain cupboard)").replace(
    "(:action put :parameters (?o - obj ?r - rec)))",
    "(:action put :parameters (?o - obj ?r - rec)) (:action open :parameters (?r - rec))"
    " (:action close :parameters (?r - rec)))",
)
CUPBOARD = parse_domain(CUPBOARD_TEXT)


def test_the_copy_without_a_proved_negative_literal_needs_its_partner_and_the_plan_makes_it() -> (
    None
):
    # Put worked on the table and failed on the closed cabinet; open was seen to work. The
    # copy of put without (not (openable ?r)) needs instead a fluent literal false at that
    # failure, (opened ?r): the plan opens the cabinet first. (Dropping every unconfirmed
    # literal at once, as before, planned the put into the closed cabinet again.)
    opened = Transition(
        GroundAction("open", ("cabinet",)),
        Snapshot(ON_TABLE),
        Snapshot(ON_TABLE | {Atom("opened", ("cabinet",))}),
    )
    ctx = shelf_context(CUPBOARD, [*PUT_TABLE_THEN_CABINET, opened])
    trajectory = plan_optimistically(ctx)
    assert trajectory is not None
    assert trajectory.actions == (
        GroundAction("open", ("cabinet",)),
        GroundAction("put", ("apple", "cabinet")),
    )


def test_the_plan_relaxes_the_literal_in_the_goals_way_and_keeps_the_rest() -> None:
    # Two spurious literals on pickup: (sliceable ?o) blocks the mug, and (at-agent ?p) is
    # unconfirmed too. The cheapest plan drops only the first: it picks the mug up at the
    # table where the agent stands, not at the counter (which only dropping both allows).
    # (The relaxed copies are planned on where preconditions may be disjunctions.)
    disjunctive = replace(
        SKELETON, requirements=(*SKELETON.requirements, ":disjunctive-preconditions")
    )
    ctx = context([picked_apple()], disjunctive)
    trajectory = plan_optimistically(ctx)
    assert trajectory is not None
    assert trajectory.actions == (GroundAction("pickup", ("mug", "table")),)


def test_the_most_general_copy_costs_as_much_as_dropping_its_literals_one_by_one() -> None:
    # At a flat price the copy with every unconfirmed literal dropped undercut plans that
    # fetch the object first (the household's put into the cabinet from the hall, with
    # empty hands): it must cost what its dropped literals would cost one by one, and more.
    disjunctive = replace(
        SKELETON, requirements=(*SKELETON.requirements, ":disjunctive-preconditions")
    )
    ctx = context([picked_apple()], disjunctive)
    assert ctx.proposal is not None
    likely = to_domain(disjunctive, ctx.belief.most_likely())
    task = optimistic_task(
        disjunctive, likely, ctx.problem, ctx.proposal.hypotheses, list(ctx.transitions)
    )
    assert task is not None

    def cost(name: str) -> float:
        effect = task.domain.action(name).effect
        assert isinstance(effect, AndEffect) and isinstance(effect.parts[-1], Increase)
        amount = effect.parts[-1].amount
        assert isinstance(amount, Number)
        return amount.value

    singles = [a.name for a in task.domain.actions if a.name.startswith(f"pickup{COPY_MARK}")]
    singles.remove(f"pickup{COPY_MARK}")
    # (at-agent ?p), (at ?o ?p), (sliceable ?o) and (handempty), each dropped alone.
    assert len(singles) == 4 and all(cost(name) == RELAX_COST for name in singles)
    # The general copy keeps the state literals pick-up was seen to change, (at ?o ?p) and
    # (handempty), which a plan can make true, and drops the other two.
    general = task.domain.action(f"pickup{COPY_MARK}")
    assert str(general.precondition).count("Atom(") == 2
    assert "'at'" in str(general.precondition) and "handempty" in str(general.precondition)
    assert cost(f"pickup{COPY_MARK}") == RELAX_COST * (2 + 1)


def test_a_plan_whose_step_failed_in_a_state_like_this_is_not_taken_again() -> None:
    # The apple was picked up once, and the agent is back where that worked: the believed
    # plan for holding the apple is to pick it up. Had that pick-up already failed here
    # (a silent no-op under a partial view, noise), executing it again would change
    # nothing, and the same plan would come back every iteration.
    goal = Atom("holding", ("apple",))
    problem = Problem("p", "kitchen", OBJECTS, INIT, goal)
    names = {"obj": ("apple", "mug"), "place": ("table", "counter")}
    ctx = learner_context(SKELETON, [picked_apple()], names, problem)
    planned = plan_with_belief(ctx, random.Random(0))
    assert planned is not None
    assert planned.actions == (GroundAction("pickup", ("apple", "table")),)
    history = [picked_apple(), failed("apple", "table")]
    ctx = learner_context(SKELETON, history, names, problem)
    assert plan_with_belief(ctx, random.Random(0)) is None


def test_the_most_general_copy_needs_a_partner_where_two_dropped_literals_explain_a_failure() -> (
    None
):
    # The apple (red) was put on the table; the pear (not red) then failed to go into the
    # closed cabinet: (red ?o) and (not (openable ?r)) were both false, so no copy without
    # one literal can put the pear there. The most general copy drops both, and must then
    # need (opened ?r) like the single copies: the plan opens the cabinet first.
    skeleton = parse_domain(
        CUPBOARD_TEXT.replace("(opened ?r - rec)", "(opened ?r - rec) (red ?o - obj)")
    )
    objects = (*SHELF_OBJECTS, TypedName("pear", ("obj",)))
    red_apple = HOLDING | {Atom("red", ("apple",))}
    on_table = (red_apple - {Atom("holding", ("apple",))}) | {Atom("in", ("apple", "table"))}
    pear = (on_table | {Atom("holding", ("pear",))}) - {Atom("holding", ("apple",))}
    opened = pear | {Atom("opened", ("cabinet",))}
    history = [
        Transition(
            GroundAction("put", ("apple", "table")), Snapshot(red_apple), Snapshot(on_table)
        ),
        Transition(GroundAction("put", ("pear", "cabinet")), Snapshot(pear), Snapshot(pear)),
        Transition(GroundAction("open", ("cabinet",)), Snapshot(pear), Snapshot(opened)),
        Transition(GroundAction("close", ("cabinet",)), Snapshot(opened), Snapshot(pear)),
    ]
    problem = Problem("p", skeleton.name, objects, pear, Atom("in", ("pear", "cabinet")))
    names = {"obj": ("apple", "pear"), "rec": ("table", "cabinet")}
    trajectory = plan_optimistically(learner_context(skeleton, history, names, problem))
    assert trajectory is not None
    assert trajectory.actions == (
        GroundAction("open", ("cabinet",)),
        GroundAction("put", ("pear", "cabinet")),
    )


# Taking things out of receptacles, learned only where the receptacle was open.
TAKE = parse_domain(
    """
    (define (domain pantry)
      (:requirements :strips :typing :negative-preconditions :disjunctive-preconditions)
      (:types obj rec)
      (:predicates (holding ?o - obj) (in ?o - obj ?r - rec) (openable ?r - rec)
                   (opened ?r - rec) (handempty))
      (:action take :parameters (?o - obj ?r - rec))
      (:action open :parameters (?r - rec))
      (:action close :parameters (?r - rec)))
    """
)


def pantry_history() -> tuple[frozenset[Atom], list[Transition]]:
    """Take failed from the closed cabinet and worked once it was open; the drawer was
    opened too. The initial state, and what was seen."""
    closed = frozenset(
        {
            Atom("in", ("apple", "cabinet")),
            Atom("in", ("pear", "table")),
            Atom("openable", ("cabinet",)),
            Atom("openable", ("drawer",)),
            Atom("handempty", ()),
        }
    )
    opened = closed | {Atom("opened", ("cabinet",))}
    taken = (opened - {Atom("in", ("apple", "cabinet")), Atom("handempty", ())}) | {
        Atom("holding", ("apple",))
    }
    both = taken | {Atom("opened", ("drawer",))}
    return closed, [
        Transition(GroundAction("take", ("apple", "cabinet")), Snapshot(closed), Snapshot(closed)),
        Transition(GroundAction("open", ("cabinet",)), Snapshot(closed), Snapshot(opened)),
        Transition(GroundAction("take", ("apple", "cabinet")), Snapshot(opened), Snapshot(taken)),
        Transition(GroundAction("open", ("drawer",)), Snapshot(taken), Snapshot(both)),
    ]


PANTRY_OBJECTS = (
    TypedName("apple", ("obj",)),
    TypedName("pear", ("obj",)),
    TypedName("cabinet", ("rec",)),
    TypedName("drawer", ("rec",)),
    TypedName("table", ("rec",)),
)
PANTRY_NAMES = {"obj": ("apple", "pear"), "rec": ("cabinet", "drawer", "table")}


def test_a_proved_state_literal_may_be_one_half_of_an_or_with_the_negated_kind() -> None:
    # (opened ?r) was the only kept literal false when take failed, and (openable ?r) held
    # then and at the success; "opened" was only ever seen of openable things. The truth
    # may be (or (not (openable ?r)) (opened ?r)): the pear on the table, which cannot be
    # opened, is taken at once, not after "opening" the table (the household's apple on
    # the countertop, never picked up in 600 steps).
    closed, history = pantry_history()
    problem = Problem("p", "pantry", PANTRY_OBJECTS, closed, Atom("holding", ("pear",)))
    trajectory = plan_optimistically(learner_context(TAKE, history, PANTRY_NAMES, problem))
    assert trajectory is not None
    assert trajectory.actions == (GroundAction("take", ("pear", "table")),)
    # From the closed cabinet it still opens first: the failure there is not forgotten.
    apple = replace(problem, goal=Atom("holding", ("apple",)))
    trajectory = plan_optimistically(learner_context(TAKE, history, PANTRY_NAMES, apple))
    assert trajectory is not None
    assert trajectory.actions == (
        GroundAction("open", ("cabinet",)),
        GroundAction("take", ("apple", "cabinet")),
    )


def test_a_state_seen_of_one_object_only_has_no_kind_to_pair_with() -> None:
    # Without the drawer, "opened" was seen of the cabinet alone: whatever else the cabinet
    # is says little about what opened things are, and (opened ?r) stays needed.
    closed, history = pantry_history()
    history = history[:3]
    problem = Problem("p", "pantry", PANTRY_OBJECTS, closed, Atom("holding", ("pear",)))
    ctx = learner_context(TAKE, history, PANTRY_NAMES, problem)
    assert ctx.proposal is not None
    likely = to_domain(TAKE, ctx.belief.most_likely())
    general = optimistic_domain(TAKE, likely, ctx.proposal.hypotheses, history)
    assert general is not None
    assert "opened" in str(general.action("take").precondition)
    history = pantry_history()[1]
    general = optimistic_domain(TAKE, likely, ctx.proposal.hypotheses, history)
    assert general is not None
    assert "opened" not in str(general.action("take").precondition)


SERVING = parse_domain(
    """
    (define (domain serving)
      (:requirements :strips :typing)
      (:types dish kid)
      (:predicates (ready ?d - dish) (served ?k - kid))
      (:action serve :parameters (?d - dish ?k - kid)))
    """
)


def served(
    dish: str, kid: str, before: set[Atom], hidden: frozenset[Atom] = frozenset()
) -> Transition:
    after = (before - {Atom("ready", (dish,))}) | {Atom("served", (kid,))}
    return Transition(
        GroundAction("serve", (dish, kid)),
        Snapshot(frozenset(before), hidden),
        Snapshot(frozenset(after)),
    )


def serving_context(first_hidden: bool) -> SamplingContext:
    """Kid k1 served twice (the second time already served): whether the first serve hid
    ``(served k1)`` before it decides whether "serve makes served" was ever seen."""
    k1 = Atom("served", ("k1",))
    ready = [Atom("ready", (d,)) for d in ("d1", "d2", "d3")]
    history = [
        served("d1", "k1", {*ready}, frozenset({k1}) if first_hidden else frozenset()),
        served("d2", "k1", {ready[1], ready[2], k1}),
    ]
    objects = (
        *(TypedName(d, ("dish",)) for d in ("d1", "d2", "d3")),
        *(TypedName(k, ("kid",)) for k in ("k1", "k2")),
    )
    problem = Problem("p", "serving", objects, frozenset({ready[2], k1}), Atom("served", ("k2",)))
    names = {"dish": ("d1", "d2", "d3"), "kid": ("k1", "k2")}
    return learner_context(SERVING, history, names, problem)


def test_a_goal_fact_an_action_may_have_made_unseen_is_its_effect_in_the_optimistic_plan() -> None:
    ctx = serving_context(first_hidden=True)
    h = ctx.proposal.hypotheses["serve"] if ctx.proposal else None
    assert h is not None and "(served ?k)" in {str(lit) for lit in h.kept}  # seen true before
    assert plan_with_belief(ctx, random.Random(0)) is None  # nothing learned makes served
    assert unseen_adds(SERVING, SERVING.action("serve"), h, ctx.transitions, {"served"}) == (
        Atom("served", ("?k",)),
    )
    trajectory = plan_optimistically(ctx)
    # Only what failures proved is required (none here): the plan serves k2 with any dish.
    assert trajectory is not None and len(trajectory.actions) == 1
    assert trajectory.actions[0].name == "serve" and trajectory.actions[0].args[1] == "k2"


def test_a_goal_fact_seen_before_every_success_is_no_unseen_effect() -> None:
    ctx = serving_context(first_hidden=False)  # the first serve showed served k1 made
    h = ctx.proposal.hypotheses["serve"] if ctx.proposal else None
    assert h is not None
    assert unseen_adds(SERVING, SERVING.action("serve"), h, ctx.transitions, {"served"}) == ()
