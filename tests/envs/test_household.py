"""The household environment: generated homes, partial observability, its ground truth."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.envs import make_environment
from app.envs.base import EnvSpecError
from app.envs.household import (
    AGENT,
    TEMPLATES,
    HouseholdEnvironment,
    generate_home,
    location_of,
    training_examples,
)
from app.pddl.grounding import universe
from app.pddl.model import Atom, GroundAction, Plan
from app.pddl.simulator import Simulator, validate_plan


def household(**options: object) -> HouseholdEnvironment:
    env = make_environment("household", options)
    assert isinstance(env, HouseholdEnvironment)
    return env


def test_homes_and_tasks_are_generated_per_seed_over_every_template() -> None:
    assert generate_home(3) == generate_home(3)
    assert {generate_home(s).template for s in range(len(TEMPLATES))} == set(TEMPLATES)
    home = generate_home(0, "pick_heat_then_place")
    assert home.template == "pick_heat_then_place"
    assert {"fridge1", "microwave1", "sinkbasin1", "sidetable1"} <= set(home.receptacles)
    assert "knife1" in home.objects and "desklamp1" in home.objects
    assert Atom("ishot", (home.target,)) in home.goal_atoms()
    assert "heatable" in home.properties[home.target]


def test_options_are_checked() -> None:
    with pytest.raises(EnvSpecError, match="template"):
        household(template="juggle")
    with pytest.raises(EnvSpecError, match="observability"):
        household(observability="x-ray")
    with pytest.raises(EnvSpecError, match="seed"):
        household(seed="1")


def test_the_agent_sees_only_what_is_where_it_stands_and_not_in_closed_receptacles() -> None:
    env = household(seed=1)  # its fridge holds something at the start
    home = env.home
    start = env.reset()
    assert Atom("atlocation", (AGENT, "loc_hall")) in start.true_atoms
    # The hall holds nothing: every object is hidden, none seen false.
    for o in home.objects:
        assert start.value(Atom("inreceptacle", (o, home.start_in[o]))) is None
    assert start.value(Atom("opened", ("fridge1",))) is None
    in_fridge = [o for o, r in home.start_in.items() if r == "fridge1"]
    assert in_fridge, "seed 1 puts something in the fridge"
    env.step(GroundAction("gotolocation", (AGENT, "loc_hall", "loc_fridge1")))
    closed = env.step(GroundAction("closeobject", (AGENT, "loc_fridge1", "fridge1"))).observation
    assert closed.value(Atom("opened", ("fridge1",))) is False
    assert closed.value(Atom("inreceptacle", (in_fridge[0], "fridge1"))) is None
    opened = env.step(GroundAction("openobject", (AGENT, "loc_fridge1", "fridge1"))).observation
    assert opened.value(Atom("inreceptacle", (in_fridge[0], "fridge1"))) is True
    assert opened.value(Atom("objectatlocation", (in_fridge[0], "loc_hall"))) is False
    # Full observability hides nothing.
    assert household(seed=1, observability="full").reset().hidden == frozenset()


def test_the_survey_opens_and_closes_every_openable_receptacle() -> None:
    env = household(seed=4)
    env.reset()
    for action in env.survey():
        before = env.atoms()
        env.step(action)
        assert env.atoms() != before, f"{action} of the survey changed nothing"
    assert not any(a.predicate == "opened" for a in env.atoms())
    assert not any(a.predicate == "holds" for a in env.atoms())


def solve(env: HouseholdEnvironment) -> list[GroundAction]:
    """A plan for the task, written from the layout (not by the learner)."""
    home, a = env.home, AGENT
    plan: list[GroundAction] = []
    here = "loc_hall"

    def go(receptacle: str) -> str:
        nonlocal here
        there = location_of(receptacle)
        plan.append(GroundAction("gotolocation", (a, here, there)))
        here = there
        return there

    def reach(r: str) -> str:
        there = go(r)
        if home.openable(r):
            plan.append(GroundAction("openobject", (a, there, r)))
        return there

    def pick(obj: str) -> None:
        r = home.start_in[obj]
        plan.append(GroundAction("pickupobject", (a, reach(r), obj, r)))

    o = home.target
    if home.template == "pick_slice_then_place":
        pick("knife1")
        plan.append(
            GroundAction("putobject", (a, reach(home.start_in[o]), "knife1", home.start_in[o]))
        )
        plan.append(GroundAction("pickupobject", (a, here, "knife1", home.start_in[o])))
        plan.append(GroundAction("sliceobject", (a, here, o, "knife1")))
        plan.append(GroundAction("putobject", (a, here, "knife1", home.start_in[o])))
    pick(o)
    treat = {
        "pick_clean_then_place": ("cleanobject", "sinkbasin1"),
        "pick_heat_then_place": ("heatobject", "microwave1"),
        "pick_cool_then_place": ("coolobject", "fridge1"),
    }.get(home.template)
    if treat:
        plan.append(GroundAction(treat[0], (a, go(treat[1]), treat[1], o)))
    if home.template == "look_at_obj_in_light":
        plan.append(GroundAction("toggleobject", (a, go("sidetable1"), "desklamp1")))
    else:
        assert home.place is not None
        plan.append(GroundAction("putobject", (a, reach(home.place), o, home.place)))
    return plan


@pytest.mark.parametrize("template", TEMPLATES)
def test_every_template_is_solvable_and_measured(template: str) -> None:
    env = household(seed=2, template=template)
    env.reset()
    assert env.measures()["sr"] == 0.0
    plan = solve(env)
    for i, action in enumerate(plan):
        result = env.step(action)
        assert result.done == (i == len(plan) - 1), f"{action} (step {i})"
    assert env.measures() == {"sr": 1.0, "gc": 1.0}
    # The ground-truth simulator accepts the same plan and reaches the same goal.
    truth = env.ground_truth()
    assert validate_plan(truth.domain, truth.problem, Plan(tuple(plan))).valid


def test_gc_counts_the_goal_conditions_that_hold() -> None:
    env = household(seed=1, template="pick_clean_then_place")
    env.reset()
    plan = solve(env)
    for action in plan[:-1]:  # cleaned, not yet placed
        env.step(action)
    assert env.measures() == {"sr": 0.0, "gc": 0.5}


def test_the_training_split_pairs_instructions_with_goals_from_unused_seeds() -> None:
    examples = training_examples(12)
    assert len(examples) == 12 and len({i for i, _ in examples}) > 6
    instruction, goal = examples[0]
    assert goal.startswith("(and") and instruction.endswith(".")
    home = generate_home(100_000)
    assert examples[0] == (home.instruction, goal)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    choices=st.lists(st.tuples(st.integers(0, 10**6), st.booleans()), max_size=60),
)
def test_the_ground_truth_domain_agrees_with_the_native_dynamics(
    seed: int, choices: list[tuple[int, bool]]
) -> None:
    """Random action sequences (half drawn from the applicable ones, so that the state gets
    somewhere; half any well-typed action) give the same states in the environment and in
    the foundation's simulator over the environment's ground-truth domain and problem."""
    env = household(seed=seed)
    truth = env.ground_truth()
    simulator = Simulator(truth.domain, truth.problem)
    env.reset()
    state = simulator.initial_state
    assert env.atoms() == state
    objects = universe(truth.domain, truth.problem)
    for number, applicable_only in choices:
        if applicable_only and (applicable := simulator.applicable(state)):
            action = applicable[number % len(applicable)]
        else:
            schema = truth.domain.actions[number % len(truth.domain.actions)]
            args, rest = [], number
            for p in schema.parameters:
                pool = objects[p.types[0]]
                rest, index = divmod(rest, len(pool))
                args.append(pool[index])
            action = GroundAction(schema.name, tuple(args))
        if simulator.is_applicable(state, action):
            state = simulator.apply(state, action)
        result = env.step(action)
        assert env.atoms() == state, action
        assert result.done == simulator.goal_reached(state)
        assert result.observation.true_atoms <= state


def test_the_shipped_training_split_is_the_generated_one() -> None:
    """``--goal-examples benchmarks/household/goal-examples.jsonl`` feeds retrieval."""
    from pathlib import Path

    from app.llm.retrieval import load_examples

    path = Path(__file__).resolve().parents[2] / "benchmarks" / "household" / "goal-examples.jsonl"
    assert load_examples(path) == training_examples(60)


def test_it_renders_a_png_of_the_home_that_follows_the_agent() -> None:
    from app.envs import make_environment

    env = make_environment("household", {"seed": 1})
    env.reset(0)
    first = env.render()
    assert first is not None and first.startswith(b"\x89PNG")
    env.step(env.survey()[0])  # go to the first receptacle
    assert env.render() != first
