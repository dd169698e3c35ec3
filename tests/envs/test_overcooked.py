"""The overcooked environment: forced_coordination on overcooked-ai's own MDP."""

from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("overcooked_ai_py")

from app.envs import make_environment
from app.envs.base import EnvSpecError
from app.envs.overcooked import OvercookedEnvironment
from app.pddl.grounding import ground_actions
from app.pddl.model import Atom, GroundAction
from app.pddl.simulator import Simulator

SOLUTION = [
    ("pick-up", "agent1", "cell-1-2", "onions-0-2", "onion"),
    ("put-down", "agent1", "cell-1-2", "counter-2-2", "onion"),
    ("down", "agent0", "cell-3-1", "cell-3-2"),
    ("pick-up", "agent0", "cell-3-2", "counter-2-2", "onion"),
    ("up", "agent0", "cell-3-2", "cell-3-1"),
    ("put-down", "agent0", "cell-3-1", "pot-3-0", "onion"),
    ("pick-up", "agent1", "cell-1-2", "onions-0-2", "onion"),
    ("up", "agent1", "cell-1-2", "cell-1-1"),
    ("put-down", "agent1", "cell-1-1", "counter-2-1", "onion"),
    ("pick-up", "agent0", "cell-3-1", "counter-2-1", "onion"),
    ("put-down", "agent0", "cell-3-1", "pot-3-0", "onion"),
    ("pick-up", "agent1", "cell-1-1", "onions-0-1", "onion"),
    ("put-down", "agent1", "cell-1-1", "counter-2-1", "onion"),
    ("pick-up", "agent0", "cell-3-1", "counter-2-1", "onion"),
    ("put-down", "agent0", "cell-3-1", "pot-3-0", "onion"),
    ("down", "agent1", "cell-1-1", "cell-1-2"),
    ("down", "agent1", "cell-1-2", "cell-1-3"),
    ("pick-up", "agent1", "cell-1-3", "dishes-0-3", "dish"),
    ("up", "agent1", "cell-1-3", "cell-1-2"),
    ("up", "agent1", "cell-1-2", "cell-1-1"),
    ("put-down", "agent1", "cell-1-1", "counter-2-1", "dish"),
    ("pick-up", "agent0", "cell-3-1", "counter-2-1", "dish"),
    ("put-down", "agent0", "cell-3-1", "pot-3-0", "dish"),
    ("down", "agent0", "cell-3-1", "cell-3-2"),
    ("down", "agent0", "cell-3-2", "cell-3-3"),
    ("put-down", "agent0", "cell-3-3", "serving-3-4", "soup"),
]


@pytest.fixture(scope="module")
def env() -> OvercookedEnvironment:
    made = make_environment("overcooked", {})
    assert isinstance(made, OvercookedEnvironment)
    return made


def _act(name: str, *args: str) -> GroundAction:
    return GroundAction(name, args)


def test_the_layout_the_actions_and_the_goal(env: OvercookedEnvironment) -> None:
    start = env.reset(0).true_atoms
    assert Atom("at", ("agent0", "cell-3-1")) in start
    assert Atom("at", ("agent1", "cell-1-2")) in start
    assert {a.name for a in env.skeleton().actions} == {
        "up",
        "down",
        "left",
        "right",
        "pick-up",
        "put-down",
    }
    # Every action names its chef, so one plan schedules both.
    assert all(a.parameters[0].types == ("agent",) for a in env.skeleton().actions)
    assert str(env.oracle_goal().goal) == "(delivered)"
    assert "onion soup" in env.task_text


def test_a_hand_made_plan_delivers_the_soup_and_wins(env: OvercookedEnvironment) -> None:
    env.reset(0)
    results = [env.step(_act(*step)) for step in SOLUTION]
    assert [r.done for r in results] == [False] * (len(SOLUTION) - 1) + [True]
    assert env.measures() == {"win": 1.0, "episode_steps": float(len(SOLUTION))}
    env.reset(0)
    assert env.measures() == {"win": 0.0, "episode_steps": 0.0}
    # A soup served after the first 100 steps of the episode does not count.
    for _ in range(100):
        env.step(_act("left", "agent0", "cell-3-1", "cell-2-1"))
    for step in SOLUTION:
        env.step(_act(*step))
    assert env.measures()["win"] == 0.0


def test_what_does_not_apply_is_a_silent_no_op(env: OvercookedEnvironment) -> None:
    start = env.reset(0).true_atoms
    for action in (
        _act("up", "agent0", "cell-3-1", "cell-3-2"),  # wrong direction
        _act("down", "agent0", "cell-1-1", "cell-1-2"),  # not where the chef stands
        _act("pick-up", "agent0", "cell-3-1", "pot-3-0", "onion"),  # an empty pot gives none
        _act("pick-up", "agent1", "cell-1-2", "onions-0-2", "dish"),  # onions, not dishes
        _act("put-down", "agent1", "cell-1-2", "counter-2-2", "onion"),  # empty hand
        _act("pick-up", "agent1", "cell-1-2", "counter-2-1", "onion"),  # not next to it
        _act("fly", "agent1"),
        _act("up", "agent9", "cell-1-2", "cell-1-1"),
    ):
        assert env.step(action).observation.true_atoms == start, action
    env.step(_act("pick-up", "agent1", "cell-1-2", "onions-0-2", "onion"))
    holding = env.step(_act("put-down", "agent1", "cell-1-2", "onions-0-2", "onion"))
    assert Atom("holding", ("agent1", "onion")) in holding.observation.true_atoms


def test_the_third_onion_cooks_the_soup_at_once(env: OvercookedEnvironment) -> None:
    env.reset(0)
    for step in SOLUTION[:14]:
        env.step(_act(*step))
    atoms = env.step(_act(*SOLUTION[14])).observation.true_atoms
    assert Atom("accepts", ("pot-3-0", "dish")) in atoms
    assert Atom("accepts", ("pot-3-0", "onion")) not in atoms
    soup = env._state.objects[(3, 0)]
    assert soup.is_ready and soup.ingredients == ["onion"] * 3


def test_it_renders_the_packages_visualiser_png(env: OvercookedEnvironment) -> None:
    env.reset(0)
    image = env.render()
    assert image.startswith(b"\x89PNG\r\n\x1a\n")
    width, height = struct.unpack(">II", image[16:24])
    assert width > 100 and height > 100
    env.step(_act("pick-up", "agent1", "cell-1-2", "onions-0-2", "onion"))
    assert env.render() != image


def test_bad_options() -> None:
    with pytest.raises(EnvSpecError, match="option 'seed'"):
        make_environment("overcooked", {"seed": "x"})
    with pytest.raises(EnvSpecError, match="layout"):
        make_environment("overcooked", {"layout": "cramped_room"})


@settings(max_examples=40, deadline=None)
@given(
    prefix=st.integers(min_value=0, max_value=len(SOLUTION)),
    picks=st.lists(st.integers(min_value=0, max_value=100_000), min_size=1, max_size=60),
)
def test_the_ground_truth_domain_agrees_with_the_mdp(
    env: OvercookedEnvironment, prefix: int, picks: list[int]
) -> None:
    """Random well-typed action sequences, after a random part of a winning plan (so that
    soups are carried and served too) and biased towards the applicable actions:
    overcooked-ai's MDP and the foundation's simulator on the ground-truth domain see the
    same states and the same goal signal."""
    truth = env.ground_truth()
    simulator = Simulator(truth.domain, truth.problem)
    actions = sorted(ground_actions(truth.domain, truth.problem), key=str)
    state = simulator.initial_state
    assert env.reset(0).true_atoms == state
    steps = [(-1, _act(*step)) for step in SOLUTION[:prefix]] + [(p, None) for p in picks]
    for pick, scripted in steps:
        if scripted is not None:
            result = env.step(scripted)
            assert simulator.is_applicable(state, scripted), scripted
            state = simulator.apply(state, scripted)
            assert result.observation.true_atoms == state, scripted
            continue
        applicable = [a for a in actions if simulator.is_applicable(state, a)]
        # Three in four picks among the applicable actions, the rest among all of them.
        pool = applicable if pick % 4 and applicable else actions
        action = pool[(pick // 4) % len(pool)]
        result = env.step(action)
        if simulator.is_applicable(state, action):
            state = simulator.apply(state, action)
        assert result.observation.true_atoms == state, action
        assert result.done == simulator.goal_reached(state)
