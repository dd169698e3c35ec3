"""RTFM's rock_paper_scissors room: the game, its rendering, the ground truth agreeing with
the native dynamics, and the symbolic learner winning a small room."""

from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.envs import make_environment
from app.envs.base import EnvSpecError
from app.envs.rtfm import MOVES, Layout, RtfmEnvironment, cell_name, optimal_steps
from app.induction.runner import induce
from app.induction.state import LoopConfig
from app.pddl.model import Atom, GroundAction
from app.pddl.simulator import Simulator

# A 6 x 6 room by hand: the agent at (1,1), the fire dragon z at (4,4), helmet b (fire) at
# (1,4), helmet e (cold) at (2,1), helmet f (poison) at (4,1).
LAYOUT = Layout(
    6,
    (1, 1),
    "z",
    "fire",
    (4, 4),
    (("b", "fire", (1, 4)), ("e", "cold", (2, 1)), ("f", "poison", (4, 1))),
)


def go(env: RtfmEnvironment, *directions: str) -> None:
    for direction in directions:
        x, y = env._state.agent
        dx, dy = MOVES[direction]
        env.step(GroundAction(direction, (cell_name((x, y)), cell_name((x + dx, y + dy)))))


def test_the_room_the_document_and_the_skeleton() -> None:
    env = make_environment("rtfm", {"seed": 3})
    assert isinstance(env, RtfmEnvironment)
    first = env.reset(0)
    lay = env.layout
    assert len([o for o in first.objects if o.types == ("cell",)]) == 100
    assert sum(a.predicate == "wall" for a in first.true_atoms) == 36
    assert sum(a.predicate == "up" for a in first.true_atoms) == 8 * 7
    assert [a.name for a in env.skeleton().actions] == ["up", "down", "left", "right"]
    assert all(not a.effect.parts for a in env.skeleton().actions)  # type: ignore[attr-defined]
    assert [c.name for c in env.skeleton().constants] == [lay.dragon]
    (winner,) = lay.winning_helmets
    assert Atom("beats", (winner, lay.dragon)) in first.true_atoms
    assert env.task_text.startswith(f"Defeat the {lay.dragon} dragon.")
    assert f"{winner} beats {lay.dragon}." in env.task_text
    assert env.oracle_goal().goal == Atom("won")
    rows = env.text().splitlines()
    assert rows[0] == "#" * 10 and rows[1][0] == "#" and rows[-1].startswith("wearing:")
    assert sum(row.count("@") for row in rows) == 1
    # Other seeds place and name things differently.
    assert make_environment("rtfm", {"seed": 4}).layout != lay  # type: ignore[attr-defined]


def test_helmets_are_worn_one_at_a_time_and_a_lost_fight_ends_the_game() -> None:
    env = RtfmEnvironment(LAYOUT)
    env.reset(0)
    go(env, "up")  # into the wall: nothing happens, silently
    assert env._state.agent == (1, 1)
    go(env, "right")
    state = env.atoms(env._state)
    assert Atom("wearing", ("e",)) in state and Atom("has-helmet", ("c_2_1",)) not in state
    go(env, "right", "right")
    state = env.atoms(env._state)
    assert Atom("wearing", ("f",)) in state and Atom("wearing", ("e",)) not in state
    assert not any(a.predicate == "helmet-at" and a.args[0] == "e" for a in state)  # gone
    go(env, "down", "down", "down")  # onto the fire dragon with a poison helmet
    assert Atom("playing") not in env.atoms(env._state)
    assert env.measures()["win"] == 0.0
    before = env.atoms(env._state)
    go(env, "up", "left")
    assert env.atoms(env._state) == before  # game over: every move is a no-op
    assert env.reset().true_atoms == env.atoms(env._initial)  # the game restarts


def test_the_right_helmet_wins_and_the_measure() -> None:
    env = RtfmEnvironment(LAYOUT)
    env.reset(0)
    assert optimal_steps(LAYOUT) == 6  # down x3 to b, right x3 to the dragon
    go(env, "down", "down", "down", "right", "right")
    assert env.measures()["win"] == 0.0
    result = env.step(GroundAction("right", ("c_3_4", "c_4_4")))
    assert result.done and Atom("won") in result.observation.true_atoms
    assert env.measures() == {"win": 1.0, "episode_steps": 6.0, "optimal_steps": 6.0}


def test_a_win_after_100_steps_scores_0() -> None:
    env = RtfmEnvironment(LAYOUT)
    env.reset(0)
    for _ in range(50):
        go(env, "right", "left")
    go(env, "down", "down", "down", "right", "right", "right")
    assert env._state.won and env.measures()["win"] == 0.0


def test_it_renders_a_png() -> None:
    env = RtfmEnvironment(LAYOUT)
    env.reset(0)
    first = env.render()
    assert first.startswith(b"\x89PNG\r\n\x1a\n")
    assert struct.unpack(">II", first[16:24]) == (144, 144)
    go(env, "right")
    assert env.render() != first


@pytest.mark.parametrize(
    ("options", "words"),
    [
        ({"seed": "one"}, "option 'seed'"),
        ({"size": 4}, "option 'size'"),
        ({"size": 10.0}, "option 'size'"),
        ({"monsters": 2}, "monsters"),
    ],
)
def test_bad_options(options: dict[str, object], words: str) -> None:
    with pytest.raises(EnvSpecError, match=words):
        make_environment("rtfm", options)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(min_value=0, max_value=10_000),
    size=st.sampled_from([5, 6, 10]),
    moves=st.lists(
        st.tuples(st.sampled_from(list(MOVES)), st.integers(min_value=0, max_value=199)),
        min_size=1,
        max_size=60,
    ),
)
def test_the_ground_truth_domain_agrees_with_the_environment(
    seed: int, size: int, moves: list[tuple[str, int]]
) -> None:
    """Moves from the agent's cell (mostly) or from anywhere, walls and game over included:
    the native game and the foundation's simulator on the ground truth see the same atoms
    and the same win; a game that ended restarts both."""
    env = make_environment("rtfm", {"seed": seed, "size": size})
    assert isinstance(env, RtfmEnvironment)
    truth = env.ground_truth()
    simulator = Simulator(truth.domain, truth.problem)
    state = simulator.initial_state
    assert env.reset(0).true_atoms == state
    for direction, pick in moves:
        here = env._state.agent
        if pick >= 150:  # from some other cell: (almost always) a silent failure
            here = (pick % size, (pick // size) % size)
        dx, dy = MOVES[direction]
        there = (min(size - 1, max(0, here[0] + dx)), min(size - 1, max(0, here[1] + dy)))
        action = GroundAction(direction, (cell_name(here), cell_name(there)))
        result = env.step(action)
        if simulator.is_applicable(state, action):
            state = simulator.apply(state, action)
        assert result.observation.true_atoms == state
        assert result.done == simulator.goal_reached(state)
        if Atom("playing") not in state and pick % 3 == 0:
            assert env.reset().true_atoms == simulator.initial_state
            state = simulator.initial_state


def test_a_small_room_is_learned_and_won() -> None:
    env = make_environment("rtfm", {"seed": 0, "size": 6})
    result = induce(env, LoopConfig(seed=0, max_wall_s=60))
    summary = result.summary()
    assert result.goal_reached and summary["measures"]["win"] == 1.0
    assert result.f1 is not None and result.f1.f1 > 0.7
    learned = {str(a) for a in result.domain.action("right").precondition.parts}  # type: ignore[attr-defined]
    assert learned == {"(agent-at ?from)", "(right ?from ?to)", "(playing)"}
