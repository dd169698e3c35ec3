"""The pddl environment: silent failures, goal signal, skeleton, masking, counters, task text."""

from __future__ import annotations

import math
import warnings

import pytest

from app.envs import (
    Environment,
    EnvSpecError,
    GroundTruth,
    Observability,
    Observation,
    OracleGoal,
    PddlEnvironment,
    StepResult,
    goal_to_text,
    pddl_env,
)
from app.pddl.grounding import ObjectTable
from app.pddl.model import (
    NO_EFFECT,
    TRUE,
    Atom,
    Equals,
    Exists,
    Forall,
    GroundAction,
    Imply,
    Not,
    Or,
    TypedName,
)
from app.pddl.parser import parse_domain, parse_formula, parse_problem
from app.pddl.simulator import Simulator
from tests.conftest import BENCHMARKS, benchmark_domains

BLOCKS = BENCHMARKS / "blocksworld"
PLAN_P01 = [
    ("unstack", "b", "c"),
    ("put-down", "b"),
    ("unstack", "c", "a"),
    ("put-down", "c"),
    ("unstack", "a", "d"),
    ("stack", "a", "b"),
    ("pick-up", "c"),
    ("stack", "c", "a"),
    ("pick-up", "d"),
    ("stack", "d", "c"),
]

TYPED_DOMAIN = """
(define (domain shop)
  (:requirements :strips :typing)
  (:types item place - object shelf - place)
  (:constants counter - place)
  (:predicates (at ?i - item ?p - place) (sold ?i - item) (open))
  (:action sell :parameters (?i - item)
    :precondition (and (open) (at ?i counter)) :effect (and (sold ?i) (not (at ?i counter))))
  (:action move :parameters (?i - item ?from - place ?to - place)
    :precondition (at ?i ?from) :effect (and (at ?i ?to) (not (at ?i ?from)))))
"""
TYPED_PROBLEM = """
(define (problem p) (:domain shop)
  (:objects apple pear - item s1 - shelf)
  (:init (open) (at apple s1) (at pear counter))
  (:goal (and (sold apple) (not (at pear s1)))))
"""


def ga(name: str, *args: str) -> GroundAction:
    return GroundAction(name, args)


def blocks(**options: object) -> PddlEnvironment:
    domain = (BLOCKS / "domain.pddl").read_text()
    problem = (BLOCKS / "p01.pddl").read_text()
    return PddlEnvironment.from_text(domain, problem, **options)  # type: ignore[arg-type]


def all_atoms(env: PddlEnvironment) -> int:
    truth = env.ground_truth()
    table = ObjectTable(truth.domain, truth.problem)
    return sum(
        math.prod(len(table.of_types(p.types)) for p in pred.parameters)
        for pred in truth.domain.predicates
    )


# --------------------------------------------------------------------------- acting


def test_reset_shows_the_initial_state() -> None:
    env = blocks()
    obs = env.reset()
    assert isinstance(env, Environment)
    assert env.name == "pddl" and env.observability is Observability.FULL
    assert obs.true_atoms == frozenset(
        {
            Atom("clear", ("b",)),
            Atom("ontable", ("d",)),
            Atom("on", ("b", "c")),
            Atom("on", ("c", "a")),
            Atom("on", ("a", "d")),
            Atom("handempty"),
        }
    )
    assert obs.hidden == frozenset() and obs.image is None
    assert [o.name for o in obs.objects] == ["a", "c", "d", "b"]
    assert env.render() is None


def test_an_applicable_action_changes_the_state() -> None:
    env = blocks()
    before = env.reset().true_atoms
    result = env.step(ga("unstack", "b", "c"))
    assert isinstance(result, StepResult)
    after = result.observation.true_atoms
    assert Atom("holding", ("b",)) in after and Atom("clear", ("c",)) in after
    assert Atom("on", ("b", "c")) not in after and Atom("handempty") not in after
    assert after != before and result.done is False and result.reward is None


@pytest.mark.parametrize(
    "action",
    [
        ga("pick-up", "d"),  # inapplicable: d is not clear
        ga("stack", "a", "b"),  # inapplicable: not holding a
        ga("fly", "a"),  # unknown action name
        ga("unstack", "b"),  # wrong arity
        ga("unstack", "b", "c", "a"),  # wrong arity
        ga("unstack", "b", "zz"),  # unknown object
        GroundAction("unstack", (1, 2)),  # type: ignore[arg-type]  # not even strings
    ],
)
def test_a_failed_action_is_a_silent_no_op(action: GroundAction) -> None:
    env = blocks()
    before = env.reset()
    result = env.step(action)
    assert result.observation == before
    assert result.done is False
    assert set(vars(result)) == {"observation", "done", "reward"}  # no error text, no flag
    assert env.steps_taken == 1


def test_action_names_and_arguments_are_case_insensitive() -> None:
    env = blocks()
    env.reset()
    after = env.step(ga("UNSTACK", "B", "C")).observation
    assert Atom("holding", ("b",)) in after.true_atoms


def test_step_rejects_what_is_not_a_ground_action() -> None:
    env = blocks()
    with pytest.raises(TypeError, match="GroundAction"):
        env.step("(unstack b c)")  # type: ignore[arg-type]
    assert env.steps_taken == 0


def test_the_known_plan_reaches_the_goal_only_at_the_end() -> None:
    env = blocks()
    env.reset()
    dones = [env.step(ga(*step)).done for step in PLAN_P01]
    assert dones == [False] * 9 + [True]
    final = env.step(ga("unstack", "x", "y"))  # a failed step after the goal keeps reporting it
    assert final.done is True


def test_reset_returns_to_the_initial_state_and_counters_count() -> None:
    env = blocks()
    first = env.reset()
    for step in PLAN_P01[:3]:
        env.step(ga(*step))
    env.step(ga("fly"))
    assert env.steps_taken == 4 and env.resets == 1
    assert env.reset() == first
    assert env.steps_taken == 4 and env.resets == 2


def test_stepping_before_any_reset_acts_on_the_initial_state() -> None:
    env = blocks()
    assert Atom("holding", ("b",)) in env.step(ga("unstack", "b", "c")).observation.true_atoms
    assert env.resets == 0


# --------------------------------------------------------------------------- what the learner gets


def test_skeleton_keeps_signatures_and_drops_semantics() -> None:
    env = PddlEnvironment.from_text(TYPED_DOMAIN, TYPED_PROBLEM)
    truth = env.ground_truth().domain
    skeleton = env.skeleton()
    assert all(a.precondition == TRUE and a.effect == NO_EFFECT for a in skeleton.actions)
    assert truth.action("sell").precondition != TRUE  # the ground truth has them
    assert skeleton.types == truth.types and skeleton.constants == truth.constants
    assert skeleton.constants == (TypedName("counter", ("place",)),)
    assert skeleton.predicates == truth.predicates
    assert [(a.name, a.parameters) for a in skeleton.actions] == [
        ("sell", (TypedName("?i", ("item",)),)),
        (
            "move",
            tuple(
                TypedName(n, (t,))
                for n, t in [("?i", "item"), ("?from", "place"), ("?to", "place")]
            ),
        ),
    ]
    assert env.action_signatures() == skeleton.actions


def test_observed_objects_include_constants_with_types() -> None:
    obs = PddlEnvironment.from_text(TYPED_DOMAIN, TYPED_PROBLEM).reset()
    assert obs.objects == (
        TypedName("apple", ("item",)),
        TypedName("pear", ("item",)),
        TypedName("s1", ("shelf",)),
        TypedName("counter", ("place",)),
    )


def test_nothing_public_exposes_the_ground_truth() -> None:
    env = PddlEnvironment.from_text(TYPED_DOMAIN, TYPED_PROBLEM)
    truth = env.ground_truth()
    assert isinstance(truth, GroundTruth)
    for name in dir(env):
        if name.startswith("_") or name == "ground_truth":
            continue
        value = getattr(env, name)
        assert value is not truth.domain and value is not truth.problem, name
        assert not isinstance(value, Simulator), name
    assert "LEARNER MUST NEVER" in (PddlEnvironment.ground_truth.__doc__ or "")
    obs = env.reset()
    assert not any(isinstance(v, type(truth.problem)) for v in vars(obs).values())


def test_task_text_and_oracle_goal() -> None:
    env = blocks()
    assert env.task_text == "Your goal: d should be on c. c should be on a. a should be on b."
    oracle = env.oracle_goal()
    assert isinstance(oracle, OracleGoal)
    assert oracle.goal == env.ground_truth().problem.goal
    assert "oracle" in oracle.label and "not inferred" in oracle.label


def test_typed_goal_text() -> None:
    env = PddlEnvironment.from_text(TYPED_DOMAIN, TYPED_PROBLEM)
    assert env.task_text == "Your goal: apple should be sold. pear should not be at s1."


@pytest.mark.parametrize(
    ("goal", "text"),
    [
        ("(on a b)", "a should be on b."),
        ("(clear a)", "a should be clear."),
        ("(on-table a)", "a should be on table."),
        ("(at-robby r1 room2)", "at robby: r1, room2 should hold."),
        ("(handempty)", "handempty should hold."),
        ("(not (on a b))", "a should not be on b."),
        ("(not (at-robby r1 room2))", "at robby: r1, room2 should not hold."),
        ("(and (clear a) (and (on a b)))", "a should be clear. a should be on b."),
        ("(or (clear a) (on a b))", "at least one of: a should be clear or a should be on b."),
        (
            "(forall (?x - block) (clear ?x))",
            "for every ?x of type block: ?x should be clear.",
        ),
        ("(exists (?x) (holding ?x))", "for some ?x: ?x should be holding."),
        ("(imply (clear a) (on a b))", "if a should be clear, then a should be on b."),
        ("(not (= a b))", "a should not be the same as b."),
        (
            "(or (and (clear a) (clear b)) (not (or (on a b) (on b a))))",
            "at least one of: (all of: a should be clear and b should be clear) or "
            "(it should not be that (at least one of: a should be on b or b should be on a)).",
        ),
    ],
)
def test_goal_to_text(goal: str, text: str) -> None:
    assert goal_to_text(parse_formula(goal)) == "Your goal: " + text


def test_goal_to_text_on_built_formulas() -> None:
    assert goal_to_text(TRUE) == "Your goal: nothing: the goal is already true."
    assert goal_to_text(Equals("a", "b")) == "Your goal: a should be the same as b."
    assert goal_to_text(Atom("isHomeBase", ("l1",))) == "Your goal: l1 should be is home base."
    quantified = Forall((TypedName("?x", ("a", "b")),), Exists((), Not(Imply(TRUE, Or(())))))
    assert goal_to_text(quantified).startswith("Your goal: for every ?x of type a or b: (")


# --------------------------------------------------------------------------- masking


def test_masked_observations_hide_the_right_fraction() -> None:
    env = blocks(observability="masked", mask_fraction=0.2, seed=3)
    total = all_atoms(env)
    assert total == 29  # 4 blocks: on 16, ontable 4, clear 4, holding 4, handempty 1
    true_state = Simulator(*vars(env.ground_truth()).values()).initial_state
    obs = env.reset()
    assert len(obs.hidden) == round(0.2 * total) == 6
    assert obs.hidden.isdisjoint(obs.true_atoms)
    assert obs.true_atoms == true_state - obs.hidden
    for atom in obs.hidden:
        assert obs.value(atom) is None and not obs.is_known(atom)
    assert obs.value(Atom("on", ("d", "d"))) in {False, None}
    visible_true = next(iter(obs.true_atoms))
    assert obs.value(visible_true) is True and obs.is_known(visible_true)


def test_masks_are_deterministic_for_a_seed_and_vary_between_steps() -> None:
    def run(seed: int) -> list[Observation]:
        env = blocks(observability="masked", seed=seed)
        return [env.reset(), *(env.step(ga(*s)).observation for s in PLAN_P01)]

    first, again, other = run(7), run(7), run(8)
    assert first == again
    assert first != other
    assert len({o.hidden for o in first}) > 1
    failed = blocks(observability="masked", seed=7)
    start = failed.reset()
    same_state = failed.step(ga("pick-up", "d")).observation  # fails: the mask is redrawn
    assert start.hidden != same_state.hidden
    assert start.true_atoms | start.hidden >= same_state.true_atoms


def test_reset_with_a_seed_restarts_the_mask_sequence() -> None:
    env = blocks(observability="masked", seed=1)
    first = env.reset()
    continued = env.reset()  # no seed: the sequence continues
    assert continued.hidden != first.hidden
    assert env.reset(seed=1) == first
    assert env.reset(seed=2) != first


def test_mask_fraction_zero_hides_nothing() -> None:
    obs = blocks(observability="masked", mask_fraction=0.0).reset()
    assert obs.hidden == frozenset() and len(obs.true_atoms) == 6


@pytest.mark.parametrize("folder", benchmark_domains(), ids=lambda p: p.name)
def test_masking_over_every_benchmark(folder: object) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        domain = parse_domain((folder / "domain.pddl").read_text())  # type: ignore[operator]
        problem = parse_problem((folder / "p01.pddl").read_text(), domain)  # type: ignore[operator]
    env = PddlEnvironment(domain, problem, observability="masked", mask_fraction=0.3, seed=5)
    obs = env.reset()
    assert len(obs.hidden) == round(0.3 * all_atoms(env))
    assert obs.true_atoms == frozenset(problem.init) - obs.hidden


def test_predicates_over_the_limit_are_masked_among_a_sample(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(pddl_env, "MASK_PREDICATE_LIMIT", 5)  # "on" (16 groundings) is too big
    env = blocks(observability="masked", mask_fraction=0.5, seed=0)
    obs = env.reset()
    on_true = 3  # (on b c) (on c a) (on a d)
    small = 29 - 16
    sampled = len({a for a in obs.hidden if a.predicate == "on"})
    assert 0 < sampled <= on_true + 5
    assert small / 2 <= len(obs.hidden) <= round(0.5 * (small + on_true + 5))
    assert obs.hidden.isdisjoint(obs.true_atoms)
    assert blocks(observability="masked", mask_fraction=0.5, seed=0).reset() == obs


# --------------------------------------------------------------------------- construction


def test_a_domain_without_actions_is_rejected() -> None:
    with pytest.raises(EnvSpecError, match="has no actions"):
        PddlEnvironment.from_text(
            "(define (domain empty) (:predicates (p)))",
            "(define (problem e) (:domain empty) (:init (p)) (:goal (p)))",
        )


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"observability": "partial"}, "'observability' must be one of 'full', 'masked'"),
        ({"mask_fraction": 1.0}, r"'mask_fraction' must be in \[0, 1\)"),
        ({"mask_fraction": -0.1}, r"'mask_fraction' must be in \[0, 1\)"),
        ({"mask_fraction": "0.2"}, "'mask_fraction' must be a number"),
        ({"seed": 1.5}, "'seed' must be an integer"),
        ({"seed": True}, "'seed' must be an integer"),
    ],
)
def test_invalid_constructor_options(options: dict[str, object], message: str) -> None:
    with pytest.raises(EnvSpecError, match=message):
        blocks(**options)


def test_observability_accepts_the_enum_and_any_case() -> None:
    assert blocks(observability=Observability.MASKED).observability is Observability.MASKED
    assert blocks(observability="MASKED").observability is Observability.MASKED


def test_reset_rejects_a_non_integer_seed() -> None:
    with pytest.raises(TypeError, match="integer seed"):
        blocks().reset(seed="1")  # type: ignore[arg-type]


def test_observation_cannot_show_and_hide_an_atom() -> None:
    with pytest.raises(ValueError, match="both show and hide"):
        Observation((), frozenset({Atom("p")}), frozenset({Atom("p")}))
