"""Grounding and the ground-truth simulator: ADL semantics with hand-computed expectations."""

from __future__ import annotations

import itertools
import warnings

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.pddl.errors import PDDLError, PDDLSemanticError
from app.pddl.grounding import Grounder, conjuncts, free_variables, ground_actions, universe
from app.pddl.model import (
    NO_EFFECT,
    TRUE,
    Action,
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    Domain,
    Effect,
    Equals,
    Exists,
    Forall,
    ForallEffect,
    Formula,
    FunctionTerm,
    GroundAction,
    Imply,
    Increase,
    Not,
    Number,
    Or,
    Plan,
    Problem,
    TypeDef,
    TypedName,
    When,
)
from app.pddl.parser import parse_domain, parse_plan, parse_problem
from app.pddl.simulator import (
    InapplicableActionError,
    InvalidActionError,
    PlanValidation,
    Simulator,
    SimulatorError,
    substitute,
    validate_plan,
)
from app.pddl.writer import formula as format_formula
from tests.conftest import BENCHMARKS

# --------------------------------------------------------------------------- helpers


def A(predicate: str, *args: str) -> Atom:
    return Atom(predicate, args)


def G(name: str, *args: str) -> GroundAction:
    return GroundAction(name, args)


def P(name: str, *types: str) -> TypedName:
    return TypedName(name, types or ("object",))


def act(
    name: str,
    params: tuple[TypedName, ...] = (),
    pre: Formula = TRUE,
    eff: Effect = NO_EFFECT,
) -> Action:
    return Action(name, params, pre, eff)


def task(
    actions: tuple[Action, ...],
    objects: tuple[TypedName, ...],
    init: tuple[Atom, ...] = (),
    goal: Formula = TRUE,
    types: tuple[TypeDef, ...] = (),
    constants: tuple[TypedName, ...] = (),
) -> tuple[Domain, Problem]:
    domain = Domain("test", (":adl",), types, constants, (), (), actions)
    return domain, Problem("p", "test", objects, frozenset(init), goal)


def simulator(*actions: Action, objects: tuple[TypedName, ...], **kw: object) -> Simulator:
    domain, problem = task(actions, objects, **kw)  # type: ignore[arg-type]
    return Simulator(domain, problem)


def brute_force(sim: Simulator, state: frozenset[Atom]) -> list[GroundAction]:
    return [
        g for g in Grounder(sim.domain, sim.problem).well_typed() if sim.is_applicable(state, g)
    ]


# Vehicles: a type with two parents (amphibian is a car and a boat).
VEHICLE_TYPES = (
    TypeDef("vehicle"),
    TypeDef("car", ("vehicle",)),
    TypeDef("boat", ("vehicle",)),
    TypeDef("amphibian", ("car", "boat")),
    TypeDef("place"),
)
VEHICLE_OBJECTS = (
    P("c1", "car"),
    P("b1", "boat"),
    P("a1", "amphibian"),
    P("p1", "place"),
    P("p2", "place"),
    P("m1", "car", "place"),  # declared (either car place)
)

# --------------------------------------------------------------------------- universe


def test_universe_type_with_two_parents_and_either_object() -> None:
    domain, problem = task((), VEHICLE_OBJECTS, types=VEHICLE_TYPES, constants=(P("k", "boat"),))
    u = universe(domain, problem)
    assert u["car"] == ("c1", "a1", "m1")
    assert u["boat"] == ("b1", "a1", "k")
    assert u["amphibian"] == ("a1",)
    assert u["vehicle"] == ("c1", "b1", "a1", "m1", "k")
    assert u["place"] == ("p1", "p2", "m1")
    assert u["object"] == ("c1", "b1", "a1", "p1", "p2", "m1", "k")


def test_universe_lists_declared_types_without_objects_and_undeclared_object_types() -> None:
    domain, problem = task((), (P("x", "gadget"),), types=(TypeDef("empty"),))
    u = universe(domain, problem)
    assert u["empty"] == ()
    assert u["gadget"] == ("x",)
    assert u["object"] == ("x",)


def test_ground_actions_well_typed_with_subtypes_either_and_constants() -> None:
    sail = act("sail", (P("?v", "boat"), P("?to", "place")))
    tow = act("tow", (P("?x", "amphibian", "place"),))
    domain, problem = task(
        (sail, tow), VEHICLE_OBJECTS, types=VEHICLE_TYPES, constants=(P("k", "boat"),)
    )
    got = ground_actions(domain, problem)
    boats = ("b1", "a1", "k")
    places = ("p1", "p2", "m1")
    expected = [G("sail", v, p) for v in boats for p in places]
    expected += [G("tow", x) for x in ("a1", "p1", "p2", "m1")]
    assert got == expected


def test_ground_actions_in_a_state_joins_atoms() -> None:
    move = act(
        "move",
        (P("?v", "vehicle"), P("?from", "place"), P("?to", "place")),
        And((A("at", "?v", "?from"), A("road", "?from", "?to"), Not(A("broken", "?v")))),
    )
    domain, problem = task((move,), VEHICLE_OBJECTS, types=VEHICLE_TYPES)
    state = frozenset(
        {
            A("at", "c1", "p1"),
            A("at", "b1", "p2"),
            A("at", "a1", "p1"),
            A("at", "p1", "p1"),  # p1 is not a vehicle: must not ground
            A("road", "p1", "p2"),
            A("road", "p2", "m1"),
            A("broken", "a1"),
        }
    )
    got = ground_actions(domain, problem, state)
    assert got == [G("move", "c1", "p1", "p2"), G("move", "b1", "p2", "m1")]
    assert got == brute_force(Simulator(domain, problem), state)


def test_grounding_with_repeated_variable_constant_and_unconstrained_parameter() -> None:
    loop = act(
        "loop",
        (P("?x", "place"), P("?v", "car"), P("?w", "car")),
        And((A("road", "?x", "?x"), A("owner", "k", "?v"), Not(Equals("?v", "?w")))),
    )
    domain, problem = task(
        (loop,), VEHICLE_OBJECTS, types=VEHICLE_TYPES, constants=(P("k", "boat"),)
    )
    state = frozenset(
        {
            A("road", "p1", "p1"),
            A("road", "p1", "p2"),
            A("owner", "k", "a1"),
            A("owner", "b1", "c1"),
        }
    )
    got = ground_actions(domain, problem, state)
    assert got == [G("loop", "p1", "a1", "c1"), G("loop", "p1", "a1", "m1")]
    assert got == brute_force(Simulator(domain, problem), state)


# --------------------------------------------------------------------------- preconditions

ITEMS = (P("v1", "car"), P("v2", "car"), P("l1", "place"), P("l2", "place"))


def _check(pre: Formula, params: tuple[TypedName, ...] = (P("?v", "car"),)) -> Simulator:
    return simulator(act("go", params, pre), objects=ITEMS, types=VEHICLE_TYPES)


def test_negative_precondition() -> None:
    sim = _check(Not(A("broken", "?v")))
    assert sim.is_applicable(frozenset(), G("go", "v1"))
    assert not sim.is_applicable(frozenset({A("broken", "v1")}), G("go", "v1"))
    assert sim.is_applicable(frozenset({A("broken", "v2")}), G("go", "v1"))
    assert sim.applicable(frozenset({A("broken", "v2")})) == [G("go", "v1")]


def test_disjunctive_precondition() -> None:
    sim = _check(Or((A("fueled", "?v"), A("electric", "?v"))))
    assert not sim.is_applicable(frozenset(), G("go", "v1"))
    assert sim.is_applicable(frozenset({A("fueled", "v1")}), G("go", "v1"))
    assert sim.is_applicable(frozenset({A("electric", "v1")}), G("go", "v1"))
    assert not sim.is_applicable(frozenset({A("electric", "v2")}), G("go", "v1"))


def test_imply_precondition() -> None:
    sim = _check(Imply(A("loaded", "?v"), A("fueled", "?v")))
    assert sim.is_applicable(frozenset(), G("go", "v1"))  # antecedent false
    assert not sim.is_applicable(frozenset({A("loaded", "v1")}), G("go", "v1"))
    assert sim.is_applicable(frozenset({A("loaded", "v1"), A("fueled", "v1")}), G("go", "v1"))


def test_exists_precondition_ranges_over_the_type() -> None:
    sim = _check(Exists((P("?l", "place"),), A("at", "?v", "?l")))
    assert not sim.is_applicable(frozenset(), G("go", "v1"))
    assert sim.is_applicable(frozenset({A("at", "v1", "l2")}), G("go", "v1"))
    # v2 is a car, not a place: it is outside the quantifier's range.
    assert not sim.is_applicable(frozenset({A("at", "v1", "v2")}), G("go", "v1"))


def test_forall_precondition() -> None:
    pre = Forall((P("?l", "place"),), Imply(A("flooded", "?l"), A("at", "?v", "?l")))
    sim = _check(pre)
    assert sim.is_applicable(frozenset(), G("go", "v1"))
    flooded = frozenset({A("flooded", "l1"), A("flooded", "l2"), A("at", "v1", "l1")})
    assert not sim.is_applicable(flooded, G("go", "v1"))
    assert sim.is_applicable(flooded | {A("at", "v1", "l2")}, G("go", "v1"))
    assert sim.applicable(flooded | {A("at", "v1", "l2")}) == [G("go", "v1")]


def test_equality_on_objects_and_constants() -> None:
    params = (P("?a", "place"), P("?b", "place"))
    sim = _check(And((Not(Equals("?a", "?b")), Not(Equals("?b", "l2")))), params)
    assert sim.applicable(frozenset()) == [G("go", "l2", "l1")]
    assert sim.holds(Equals("?x", "v1"), frozenset(), {"?x": "v1"})
    assert not sim.holds(Equals("?x", "v2"), frozenset(), {"?x": "v1"})


def test_quantifier_shadows_a_parameter() -> None:
    # The inner ?v is the quantified one, not the action's parameter.
    sim = _check(And((A("ok", "?v"), Exists((P("?v", "place"),), A("dry", "?v")))))
    assert not sim.is_applicable(frozenset({A("ok", "v1")}), G("go", "v1"))
    assert sim.is_applicable(frozenset({A("ok", "v1"), A("dry", "l1")}), G("go", "v1"))
    # After the quantifier, ?v is the outer binding again.
    bindings = {"?v": "v1"}
    f = And((Exists((P("?v", "place"),), A("dry", "?v")), A("ok", "?v")))
    assert sim.holds(f, frozenset({A("ok", "v1"), A("dry", "l1")}), bindings)
    assert bindings == {"?v": "v1"}


def test_universal_effect_variable_shadows_a_parameter() -> None:
    mark = act(
        "mark",
        (P("?x"),),
        eff=AndEffect(
            (
                ForallEffect((P("?x"),), When(A("p", "?x"), Add(A("q", "?x")))),
                When(A("r"), Add(A("marked", "?x"))),
            )
        ),
    )
    sim = simulator(mark, objects=(P("a"), P("b")))
    after = sim.apply(frozenset({A("p", "a"), A("p", "b"), A("r")}), G("mark", "a"))
    assert after == {A("p", "a"), A("p", "b"), A("r"), A("q", "a"), A("q", "b"), A("marked", "a")}


# --------------------------------------------------------------------------- effects


def test_conditional_effect_reads_the_pre_state() -> None:
    toggle = act(
        "toggle",
        (P("?l"),),
        eff=AndEffect(
            (
                When(A("on", "?l"), Delete(A("on", "?l"))),
                When(Not(A("on", "?l")), Add(A("on", "?l"))),
                When(A("on", "?l"), Add(A("was-on", "?l"))),
            )
        ),
    )
    sim = simulator(toggle, objects=(P("x"),))
    on = sim.apply(frozenset(), G("toggle", "x"))
    assert on == {A("on", "x")}
    off = sim.apply(on, G("toggle", "x"))
    assert off == {A("was-on", "x")}


def test_forall_when_effect_moves_the_contents() -> None:
    move = act(
        "move",
        (P("?from", "place"), P("?to", "place")),
        A("is-at", "?from"),
        AndEffect(
            (
                Add(A("is-at", "?to")),
                Delete(A("is-at", "?from")),
                ForallEffect(
                    (P("?x", "portable"),),
                    When(
                        A("in", "?x"),
                        AndEffect((Add(A("at", "?x", "?to")), Delete(A("at", "?x", "?from")))),
                    ),
                ),
            )
        ),
    )
    objects = (P("home", "place"), P("work", "place"), P("o1", "portable"), P("o2", "portable"))
    sim = simulator(move, objects=objects)
    before = frozenset(
        {A("is-at", "home"), A("in", "o1"), A("at", "o1", "home"), A("at", "o2", "home")}
    )
    after = sim.apply(before, G("move", "home", "work"))
    assert after == {
        A("is-at", "work"),
        A("in", "o1"),
        A("at", "o1", "work"),
        A("at", "o2", "home"),
    }


def test_nested_forall_with_two_variables_and_an_equality_condition() -> None:
    reset = act(
        "reset",
        eff=ForallEffect(
            (P("?a"), P("?b")),
            When(Not(Equals("?a", "?b")), Add(A("diff", "?a", "?b"))),
        ),
    )
    sim = simulator(reset, objects=(P("x"), P("y"), P("z")))
    after = sim.apply(frozenset(), G("reset"))
    expected = {A("diff", a, b) for a, b in itertools.permutations("xyz", 2)}
    assert after == expected


def test_delete_and_add_of_the_same_atom_leaves_it_true() -> None:
    move = act(
        "move",
        (P("?from", "place"), P("?to", "place")),
        A("at", "?from"),
        AndEffect((Delete(A("at", "?from")), Add(A("at", "?to")))),
    )
    sim = simulator(move, objects=(P("l1", "place"), P("l2", "place")))
    assert sim.apply(frozenset({A("at", "l1")}), G("move", "l1", "l1")) == {A("at", "l1")}
    assert sim.apply(frozenset({A("at", "l1")}), G("move", "l1", "l2")) == {A("at", "l2")}


def test_conditional_add_beats_unconditional_delete() -> None:
    flip = act(
        "flip",
        eff=AndEffect((Delete(A("p")), When(A("p"), Add(A("p"))), When(A("p"), Add(A("q"))))),
    )
    sim = simulator(flip, objects=())
    assert sim.apply(frozenset({A("p")}), G("flip")) == {A("p"), A("q")}
    assert sim.apply(frozenset(), G("flip")) == frozenset()


def test_increase_is_ignored() -> None:
    cost = Increase(FunctionTerm("total-cost"), Number(3))
    sim = simulator(act("pay", eff=AndEffect((cost, Add(A("paid"))))), objects=())
    assert sim.apply(frozenset(), G("pay")) == {A("paid")}
    only_cost = simulator(act("pay", eff=cost), objects=())
    assert only_cost.apply(frozenset({A("x")}), G("pay")) == {A("x")}


def test_either_typed_parameter_accepts_each_type() -> None:
    park = act("park", (P("?x", "boat", "place"),), eff=Add(A("parked", "?x")))
    sim = simulator(park, objects=VEHICLE_OBJECTS, types=VEHICLE_TYPES)
    assert sim.apply(frozenset(), G("park", "a1")) == {A("parked", "a1")}  # amphibian: a boat
    assert sim.apply(frozenset(), G("park", "p1")) == {A("parked", "p1")}
    with pytest.raises(InvalidActionError, match="c1"):
        sim.apply(frozenset(), G("park", "c1"))
    assert [g.args[0] for g in sim.applicable(frozenset())] == ["b1", "a1", "p1", "p2", "m1"]


# --------------------------------------------------------------------------- errors


def _drive() -> Simulator:
    drive = act(
        "drive",
        (P("?v", "car"), P("?to", "place")),
        And((A("fueled", "?v"), Not(A("at", "?v", "?to")))),
        Add(A("at", "?v", "?to")),
    )
    return simulator(drive, objects=VEHICLE_OBJECTS, types=VEHICLE_TYPES)


def test_inapplicable_action_names_the_false_precondition() -> None:
    sim = _drive()
    with pytest.raises(InapplicableActionError) as info:
        sim.apply(frozenset({A("at", "c1", "p1")}), G("drive", "c1", "p1"))
    assert isinstance(info.value, SimulatorError)
    assert isinstance(info.value, PDDLError)
    assert info.value.unsatisfied == (A("fueled", "c1"), Not(A("at", "c1", "p1")))
    assert "(fueled c1)" in str(info.value)
    assert "(not (at c1 p1))" in str(info.value)


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (G("fly", "c1", "p1"), "unknown action 'fly'"),
        (G("drive", "c1"), "takes 2 argument(s), got 1"),
        (G("drive", "c1", "p1", "p2"), "takes 2 argument(s), got 3"),
        (G("drive", "c9", "p1"), "'c9' is not an object"),
        (G("drive", "b1", "p1"), "'b1' is not of type car"),
        (G("drive", "c1", "c1"), "'c1' is not of type place"),
    ],
)
def test_invalid_actions_raise_clear_errors(action: GroundAction, message: str) -> None:
    sim = _drive()
    state = frozenset({A("fueled", "c1")})
    with pytest.raises(InvalidActionError, match=message.replace("(", r"\(").replace(")", r"\)")):
        sim.apply(state, action)
    with pytest.raises(InvalidActionError):
        sim.is_applicable(state, action)


def test_valid_action_of_a_subtype_and_either_object() -> None:
    sim = _drive()
    state = frozenset({A("fueled", "a1"), A("fueled", "m1")})
    assert sim.apply(state, G("drive", "a1", "m1")) == state | {A("at", "a1", "m1")}
    assert sim.is_applicable(state, G("drive", "m1", "m1"))
    # PDDL names are case-insensitive.
    assert sim.apply(state, G("DRIVE", "A1", "M1")) == state | {A("at", "a1", "m1")}


def test_holds_with_bindings_and_unbound_variable() -> None:
    sim = _drive()
    state = frozenset({A("at", "c1", "p2")})
    assert sim.holds(A("at", "?v", "p2"), state, {"?v": "c1"})
    assert not sim.holds(A("at", "?v", "p2"), state, {"?v": "b1"})
    assert sim.holds(Exists((P("?v", "car"),), A("at", "?v", "p2")), state)
    assert not sim.holds(Exists((P("?v", "boat"),), A("at", "?v", "p2")), state)
    with pytest.raises(PDDLSemanticError, match=r"\?v"):
        sim.holds(A("at", "?v", "p2"), state)


def test_unbound_variable_in_an_action_is_rejected_at_construction() -> None:
    bad = act("bad", (P("?x"),), A("p", "?y"))
    with pytest.raises(PDDLSemanticError, match=r"\?y"):
        simulator(bad, objects=(P("o"),))


# --------------------------------------------------------------------------- goals and plans


def _delivery(goal: Formula) -> tuple[Domain, Problem]:
    deliver = act(
        "deliver",
        (P("?o", "parcel"), P("?to", "place")),
        And((A("held", "?o"), Not(A("sealed", "?to")))),
        AndEffect((Add(A("at", "?o", "?to")), Delete(A("held", "?o")))),
    )
    objects = (P("o1", "parcel"), P("o2", "parcel"), P("l1", "place"), P("l2", "place"))
    init = (A("held", "o1"), A("held", "o2"), A("sealed", "l2"))
    return task((deliver,), objects, init, goal)


ALL_AT_L1 = Forall((P("?o", "parcel"),), Exists((P("?l", "place"),), A("at", "?o", "?l")))


def test_goal_with_forall_and_exists() -> None:
    domain, problem = _delivery(ALL_AT_L1)
    sim = Simulator(domain, problem)
    s1 = sim.apply(sim.initial_state, G("deliver", "o1", "l1"))
    assert not sim.goal_reached(s1)
    s2 = sim.apply(s1, G("deliver", "o2", "l1"))
    assert sim.goal_reached(s2)
    assert sim.unmet_goals(s2) == ()


def test_validate_plan_valid() -> None:
    domain, problem = _delivery(ALL_AT_L1)
    plan = Plan((G("deliver", "o1", "l1"), G("deliver", "o2", "l1")))
    assert validate_plan(domain, problem, plan) == PlanValidation(True, True, None, "plan valid")


def test_validate_plan_failed_step_reports_the_precondition() -> None:
    domain, problem = _delivery(ALL_AT_L1)
    plan = Plan((G("deliver", "o1", "l1"), G("deliver", "o1", "l2"), G("deliver", "o2", "l1")))
    result = validate_plan(domain, problem, plan)
    assert not result.valid
    assert result.failed_step == 1
    assert not result.goal_reached
    assert "step 1" in result.reason
    assert "(held o1)" in result.reason
    assert "(not (sealed l2))" in result.reason


def test_validate_plan_goal_not_reached_lists_unmet_goals() -> None:
    domain, problem = _delivery(And((A("at", "o1", "l1"), A("at", "o2", "l1"))))
    result = validate_plan(domain, problem, Plan((G("deliver", "o1", "l1"),)))
    assert result.failed_step is None
    assert not result.goal_reached
    assert not result.valid
    assert "(at o2 l1)" in result.reason
    assert "(at o1 l1)" not in result.reason


def test_validate_plan_goal_reached_before_a_failing_step() -> None:
    domain, problem = _delivery(A("at", "o1", "l1"))
    plan = Plan((G("deliver", "o1", "l1"), G("deliver", "o1", "l1")))
    result = validate_plan(domain, problem, plan)
    assert (result.valid, result.goal_reached, result.failed_step) == (False, True, 1)


@pytest.mark.parametrize(
    ("step", "needle"),
    [(G("teleport", "o1"), "unknown action 'teleport'"), (G("deliver", "o1"), "takes 2")],
)
def test_validate_plan_unknown_action_or_wrong_arity_is_a_failed_step(
    step: GroundAction, needle: str
) -> None:
    domain, problem = _delivery(ALL_AT_L1)
    result = validate_plan(domain, problem, Plan((G("deliver", "o1", "l1"), step)))
    assert (result.valid, result.failed_step, result.goal_reached) == (False, 1, False)
    assert needle in result.reason


def test_empty_plan() -> None:
    domain, problem = _delivery(Not(A("at", "o1", "l1")))
    assert validate_plan(domain, problem, Plan()).valid
    domain, problem = _delivery(A("at", "o1", "l1"))
    result = validate_plan(domain, problem, Plan())
    assert (result.valid, result.goal_reached, result.failed_step) == (False, False, None)


# --------------------------------------------------------------------------- helpers


def test_conjuncts_push_negation_and_free_variables() -> None:
    f = And((A("p", "?x"), Not(Or((A("q", "?y"), Not(A("r")))))))
    assert conjuncts(f) == [A("p", "?x"), Not(A("q", "?y")), A("r")]
    assert conjuncts(Not(Imply(A("a"), A("b")))) == [A("a"), Not(A("b"))]
    assert free_variables(Forall((P("?x"),), And((A("p", "?x", "?z"), Equals("?w", "c"))))) == {
        "?z",
        "?w",
    }


def test_substitute_and_format_respect_quantifier_scope() -> None:
    f = And((A("p", "?x"), Exists((P("?x", "t"),), A("q", "?x", "?y"))))
    ground = substitute(f, {"?x": "a", "?y": "b"})
    assert format_formula(ground) == "(and (p a) (exists (?x - t) (q ?x b)))"
    either = Forall((P("?v", "car", "boat"),), Imply(Equals("?v", "c"), Not(A("r"))))
    assert format_formula(either) == "(forall (?v - (either car boat)) (imply (= ?v c) (not (r))))"


# --------------------------------------------------------------------------- property


_PREDICATES = {"at": 2, "fueled": 1, "road": 2}
_ATOMS = [
    A(p, *args)
    for p, n in _PREDICATES.items()
    for args in itertools.product(("c1", "a1", "p1", "p2", "m1"), repeat=n)
]


@settings(max_examples=60, deadline=None)
@given(st.sets(st.sampled_from(_ATOMS)))
def test_join_grounding_equals_brute_force(atoms: set[Atom]) -> None:
    move = act(
        "move",
        (P("?v", "car"), P("?from", "place"), P("?to", "place")),
        And(
            (
                A("at", "?v", "?from"),
                A("road", "?from", "?to"),
                Not(Equals("?from", "?to")),
                Or((A("fueled", "?v"), Not(Exists((P("?w", "car"),), A("fueled", "?w"))))),
            )
        ),
    )
    loop = act(
        "loop", (P("?x", "place"), P("?y")), And((A("road", "?x", "?x"), Not(A("at", "?y", "?x"))))
    )
    sim = simulator(move, loop, objects=VEHICLE_OBJECTS, types=VEHICLE_TYPES)
    state = frozenset(atoms)
    assert sim.applicable(state) == brute_force(sim, state)


# --------------------------------------------------------------------------- benchmarks

# Plans found by Fast Downward (lama-first) and accepted by VAL for these benchmark problems.
BENCHMARK_PLANS = {
    ("miconic-fulladl", "p01"): "(up f0 f1) (stop f1) (down f1 f0) (stop f0)",
    ("miconic-simpleadl", "p01"): "(up f0 f1) (stop f1) (down f1 f0) (stop f0)",
    ("briefcaseworld", "p03"): (
        "(move l0 l1) (put-in o2 l1) (put-in o1 l1) (move l1 l0) (take-out o1) (move l0 l1) "
        "(move l1 l2) (take-out o2) (move l2 l1)"
    ),
    ("schedule", "p04"): (
        "(do-grind c0) (do-lathe a0) (do-time-step) (do-immersion-paint a0 yellow)"
    ),
    ("alfred", "p02"): " ".join(
        [
            "(gotolocation agent1 loc_bar_0_bar_0_bar_0_bar_30 loc_bar_2_bar_3_bar_1_bar_45)",
            "(pickupobjectinreceptacle1 agent1 loc_bar_2_bar_3_bar_1_bar_45 potato_bar_1",
            "countertop_bar_1)",
            "(gotolocation agent1 loc_bar_2_bar_3_bar_1_bar_45",
            "loc_bar_5_bar__minus_2_bar_0_bar_30)",
            "(gotolocation agent1 loc_bar_5_bar__minus_2_bar_0_bar_30",
            "loc_bar__minus_3_bar_1_bar_2_bar_0)",
            "(heatobject agent1 loc_bar__minus_3_bar_1_bar_2_bar_0 microwave_bar_1 potato_bar_1)",
            "(gotolocation agent1 loc_bar__minus_3_bar_1_bar_2_bar_0",
            "loc_bar_5_bar__minus_2_bar_0_bar_30)",
            "(putobjectinreceptacle1 agent1 loc_bar_5_bar__minus_2_bar_0_bar_30 potatotype",
            "potato_bar_1 diningtable_bar_1)",
        ]
    ),
    ("elevators", "p01"): (
        "(move-up-slow slow1-0 n4 n5) (move-down-slow slow0-0 n4 n1) (board p1 slow0-0 n1 n0 n1) "
        "(move-down-slow slow0-0 n1 n0) (board p3 slow0-0 n0 n1 n2) (move-up-slow slow0-0 n0 n2) "
        "(leave p3 slow0-0 n2 n2 n1) (move-up-slow slow0-0 n2 n3) (board p0 slow0-0 n3 n1 n2) "
        "(move-up-slow slow0-0 n3 n4) (leave p0 slow0-0 n4 n2 n1) (leave p1 slow0-0 n4 n1 n0) "
        "(move-up-slow slow1-0 n5 n7) (board p2 slow1-0 n7 n0 n1) (move-down-slow slow1-0 n7 n4) "
        "(board p1 slow1-0 n4 n1 n2) (move-up-slow slow1-0 n4 n5) (leave p1 slow1-0 n5 n2 n1) "
        "(move-up-slow slow1-0 n5 n6) (leave p2 slow1-0 n6 n1 n0)"
    ),
}


def _load(name: str, problem_name: str) -> tuple[Domain, Problem]:
    folder = BENCHMARKS / name
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        domain = parse_domain((folder / "domain.pddl").read_text())
        problem = parse_problem((folder / f"{problem_name}.pddl").read_text(), domain)
    return domain, problem


def _replay(name: str, problem_name: str) -> tuple[Simulator, list[frozenset[Atom]], Plan]:
    domain, problem = _load(name, problem_name)
    plan = parse_plan(BENCHMARK_PLANS[name, problem_name])
    sim = Simulator(domain, problem)
    states = [sim.initial_state]
    for step in plan:
        assert step in sim.applicable(states[-1]), step
        states.append(sim.apply(states[-1], step))
    return sim, states, plan


@pytest.mark.parametrize(("name", "problem_name"), sorted(BENCHMARK_PLANS))
def test_benchmark_plans_replay(name: str, problem_name: str) -> None:
    sim, states, plan = _replay(name, problem_name)
    assert sim.goal_reached(states[-1])
    assert not any(sim.goal_reached(s) for s in states[:-1])
    assert validate_plan(sim.domain, sim.problem, plan).valid
    shortened = Plan(plan.steps[:-1])
    assert not validate_plan(sim.domain, sim.problem, shortened).goal_reached


def test_miconic_fulladl_final_state() -> None:
    sim, states, _ = _replay("miconic-fulladl", "p01")
    assert states[2] == sim.initial_state - {A("lift-at", "f0")} | {
        A("lift-at", "f1"),
        A("boarded", "p0"),
    }
    assert states[-1] == sim.initial_state | {A("served", "p0")}


def test_briefcaseworld_final_state_is_the_goal() -> None:
    _, states, _ = _replay("briefcaseworld", "p03")
    assert states[-1] == {
        A("at", "o0", "l0"),
        A("at", "o1", "l0"),
        A("at", "o2", "l2"),
        A("is-at", "l1"),
    }


def test_schedule_conditional_and_universal_effects() -> None:
    _, states, _ = _replay("schedule", "p04")
    final = states[-1]
    assert A("surface-condition", "c0", "smooth") in final
    assert A("surface-condition", "c0", "rough") not in final
    assert not any(a.predicate == "painted" and a.args[0] == "c0" for a in final)  # ground off
    assert A("surface-condition", "a0", "rough") in final
    assert A("surface-condition", "a0", "smooth") not in final
    assert {a for a in final if a.predicate == "painted" and a.args[0] == "a0"} == {
        A("painted", "a0", "yellow")
    }
    assert {a for a in final if a.predicate in ("busy", "scheduled")} == {
        A("busy", "immersion-painter"),
        A("scheduled", "a0"),
    }
    assert A("objscheduled") in final


def test_schedule_inapplicable_step_reason() -> None:
    domain, problem = _load("schedule", "p04")
    plan = Plan((G("do-grind", "c0"), G("do-grind", "a0")))
    result = validate_plan(domain, problem, plan)
    assert result.failed_step == 1
    assert "(not (busy grinder))" in result.reason


@pytest.mark.parametrize("name", ["blocksworld", "miconic-fulladl", "schedule", "briefcaseworld"])
def test_benchmark_grounding_matches_brute_force(name: str) -> None:
    domain, problem = _load(name, "p01")
    sim = Simulator(domain, problem)
    state = sim.initial_state
    for _ in range(6):
        applicable = sim.applicable(state)
        assert applicable == brute_force(sim, state)
        if not applicable:
            break
        state = sim.apply(state, applicable[-1])


def test_atom_of_an_undeclared_predicate_is_false() -> None:
    sim = simulator(act("a", (), A("ghost")), objects=())
    assert sim.applicable(frozenset()) == []
    assert sim.applicable(frozenset({A("ghost")})) == [G("a")]
