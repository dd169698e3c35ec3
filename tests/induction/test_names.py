"""What the skeleton's names say about an untried action (names.py), and how the explorer
uses it: a capability is a likely precondition, a result named by the goal a reason to
try that action first."""

from __future__ import annotations

from app.induction.lifting import Literal
from app.induction.symbolic.names import named_capabilities, result_slots, same_verb, undoes
from app.pddl.model import Atom
from app.pddl.parser import parse_domain

HOUSE = parse_domain(
    """
    (define (domain house)
      (:requirements :typing)
      (:types agent place receptacle item)
      (:predicates (at ?a - agent ?l - place) (holds ?a - agent ?o - item)
                   (cleanable ?o - item) (isclean ?o - item) (ishot ?o - item)
                   (openable ?r - receptacle) (opened ?r - receptacle)
                   (sliceable ?o - item) (issliced ?o - item)
                   (down ?x ?y - place))
      (:action cleanobject :parameters (?a - agent ?l - place ?r - receptacle ?o - item))
      (:action heatobject :parameters (?a - agent ?l - place ?r - receptacle ?o - item))
      (:action openobject :parameters (?a - agent ?l - place ?r - receptacle))
      (:action sliceobject :parameters (?a - agent ?l - place ?co - item ?ko - item))
      (:action down :parameters (?a - agent ?x ?y - place)))
    """
)


def capabilities(name: str) -> set[str]:
    return {str(lit) for lit in named_capabilities(HOUSE, HOUSE.action(name))}


def test_a_predicate_named_verb_able_is_a_capability_over_the_one_fitting_parameter() -> None:
    assert capabilities("cleanobject") == {"(cleanable ?o)"}
    assert capabilities("openobject") == {"(openable ?r)"}
    assert Literal(Atom("cleanable", ("?o",))) in named_capabilities(
        HOUSE, HOUSE.action("cleanobject")
    )


def test_a_result_is_named_is_verb_or_verb_ed_and_short_or_unrelated_stems_say_nothing() -> None:
    assert result_slots(HOUSE, HOUSE.action("cleanobject")) == (("isclean", (3,)),)
    assert result_slots(HOUSE, HOUSE.action("openobject")) == (("opened", (2,)),)
    # ishot is no word of "heatobject", but English makes "hot" of heating (an irregular
    # result, see IRREGULAR_RESULTS).
    assert result_slots(HOUSE, HOUSE.action("heatobject")) == (("ishot", (3,)),)


def test_an_ambiguous_fit_is_no_capability_but_either_slot_may_be_the_result() -> None:
    assert capabilities("sliceobject") == set()  # which of ?co and ?ko is sliceable?
    assert result_slots(HOUSE, HOUSE.action("sliceobject")) == (
        ("issliced", (2,)),
        ("issliced", (3,)),
    )


def test_a_relation_named_as_the_action_itself_is_no_result() -> None:
    assert result_slots(HOUSE, HOUSE.action("down")) == ()


def test_words_after_the_verb_must_agree() -> None:
    rovers = parse_domain(
        """
        (define (domain r)
          (:requirements :typing)
          (:types rover waypoint)
          (:predicates (communicated_soil_data ?w - waypoint)
                       (communicated_rock_data ?w - waypoint))
          (:action communicate_soil_data :parameters (?r - rover ?w - waypoint)))
        """
    )
    action = rovers.action("communicate_soil_data")
    assert result_slots(rovers, action) == (("communicated_soil_data", (1,)),)


def test_untyped_parameters_fit_every_way_so_no_capability_is_read() -> None:
    untyped = parse_domain(
        """
        (define (domain u)
          (:requirements :strips)
          (:predicates (cleanable ?x) (isclean ?x))
          (:action cleanit :parameters (?x ?y)))
        """
    )
    assert named_capabilities(untyped, untyped.action("cleanit")) == frozenset()


def test_the_explorer_first_tries_the_untried_action_named_as_making_the_goal() -> None:
    import random

    from app.belief import Belief
    from app.induction.modules import SamplingContext
    from app.induction.symbolic.sampler import explore
    from app.pddl.model import Problem, TypedName

    objects = (
        TypedName("a", ("agent",)),
        TypedName("l", ("place",)),
        TypedName("r", ("receptacle",)),
        TypedName("o", ("item",)),
    )
    init = frozenset({Atom("at", ("a", "l")), Atom("holds", ("a", "o"))})
    problem = Problem("p", "house", objects, init, Atom("isclean", ("o",)))
    firsts = set()
    for seed in range(8):
        context = SamplingContext(
            skeleton=HOUSE,
            problem=problem,
            belief=Belief.empty(HOUSE),
            transitions=[],
            proposal=None,
            seed=seed,
            prospection=True,
            planner_timeout_s=5.0,
        )
        firsts.add(explore(context, random.Random(seed)).actions[0].name)
    assert firsts == {"cleanobject"}


def test_names_of_one_verb_are_kinds_of_one_action_unless_later_words_turn_it() -> None:
    assert same_verb("serve_sandwich", "serve_sandwich_no_gluten")
    assert same_verb("load-truck", "load-airplane")
    assert not same_verb("fill-shot", "refill-shot")
    assert not same_verb("switch_on", "switch_off") and not same_verb("jack-up", "jack-down")
    assert not same_verb("stack", "unstack") and undoes("stack", "unstack")
    # The other words must agree for opposite verbs: pick-up and put-down (up, down) are not
    # read as undoing each other (a limit of the reading, not a wish).
    assert undoes("pickup", "putdown") and not undoes("pick-up", "put-down")
