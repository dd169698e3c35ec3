"""The paper's robot BlocksWorld: its three tasks, the rendering, silent mishaps."""

from __future__ import annotations

import struct
import zlib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.envs import make_environment
from app.envs.base import EnvSpecError
from app.envs.blocksworld import stacks_of
from app.induction.runner import induce
from app.induction.state import LoopConfig
from app.pddl.model import Atom, GroundAction


@pytest.mark.parametrize(
    ("task", "stacks", "text"),
    [
        (
            1,
            [["blue"], ["yellow", "green", "orange"]],
            "yellow should be on top of orange. green should be on top of blue.",
        ),
        (
            2,
            [["purple", "green", "yellow", "orange", "blue"]],
            "orange should be on top of green. green should be on top of purple.",
        ),
        (
            3,
            [["blue"], ["orange", "green", "yellow", "purple"]],
            "green should be on top of purple. blue should be on top of green.",
        ),
    ],
)
def test_the_papers_tasks(task: int, stacks: list[list[str]], text: str) -> None:
    env = make_environment("blocksworld", {"task": task})
    start = env.reset(0)
    assert sorted(stacks_of(start.true_atoms)[0]) == sorted(stacks)
    assert env.task_text == "Your goal is to move the blocks. " + text
    # Task 2's tower already has green on purple: half its goal holds from the start.
    assert env.measures()["gc"] == (0.5 if task == 2 else 0.0)
    assert [a.name for a in env.skeleton().actions] == ["pickup", "putdown", "stack", "unstack"]


def _png_size(data: bytes) -> tuple[int, int]:
    assert data.startswith(b"\x89PNG\r\n\x1a\n")
    width, height = struct.unpack(">II", data[16:24])
    idat = data.index(b"IDAT")
    length = struct.unpack(">I", data[idat - 4 : idat])[0]
    raw = zlib.decompress(data[idat + 4 : idat + 4 + length])
    assert len(raw) == height * (1 + 3 * width)
    return width, height


def test_it_renders_a_png_of_the_stacks_and_the_gripper() -> None:
    env = make_environment("blocksworld", {"task": 1})
    env.reset(0)
    first = env.render()
    assert _png_size(first) == (210, 260)
    env.step(GroundAction("unstack", ("orange", "green")))
    assert env.render() != first


def test_task_1_is_learned_and_solved() -> None:
    env = make_environment("blocksworld", {"task": 1})
    result = induce(env, LoopConfig(seed=0))
    assert result.goal_reached and result.f1 is not None and result.f1.f1 == 1.0
    assert result.summary()["measures"] == {"gc": 1.0}


def test_mishaps_are_silent_seeded_and_replayable() -> None:
    def trace(seed: int) -> list[frozenset[Atom]]:
        env = make_environment("blocksworld", {"task": 1, "failure_rate": 0.9, "seed": 1})
        seen = [env.reset(seed).true_atoms]
        for action in (("unstack", ("orange", "green")), ("stack", ("orange", "blue"))):
            seen.append(env.step(GroundAction(*action)).observation.true_atoms)
        return seen

    first = trace(5)
    assert first == trace(5)  # the same seed, the same mishaps
    after = first[-1]
    # The block left the gripper, but not necessarily onto blue.
    assert Atom("handempty") in after and Atom("holding", ("orange",)) not in after
    landed = [a for a in after if a.args[:1] == ("orange",) and a.predicate in ("on", "ontable")]
    assert len(landed) == 1
    assert any(
        trace(seed)[-1] != make_environment("blocksworld", {"task": 1}).reset(0).true_atoms
        for seed in range(3)
    )


def test_random_tasks_and_bad_options() -> None:
    env = make_environment("blocksworld", {"task": "random", "blocks": 6, "seed": 4})
    assert len(env.reset(0).objects) == 6 and not env.reset_free
    assert make_environment("blocksworld", {"reset_free": "true"}).reset_free
    for options, words in (
        ({"task": 4}, "option 'task'"),
        ({"task": "random", "blocks": 2}, "option 'blocks'"),
        ({"failure_rate": 1.5}, "option 'failure_rate'"),
        ({"reset_free": "sometimes"}, "option 'reset_free'"),
        ({"colour": "red"}, "colour"),
    ):
        with pytest.raises(EnvSpecError, match=words):
            make_environment("blocksworld", options)


@settings(max_examples=40, deadline=None)
@given(
    task=st.sampled_from(["1", "2", "3"]),
    picks=st.lists(st.integers(min_value=0, max_value=10_000), min_size=1, max_size=25),
)
def test_the_ground_truth_domain_agrees_with_the_environment(task: str, picks: list[int]) -> None:
    """Random well-typed action sequences: the environment and the foundation's simulator on
    its ground-truth domain see the same states and the same goal signal."""
    from app.pddl.grounding import ground_actions
    from app.pddl.simulator import Simulator

    env = make_environment("blocksworld", {"task": task})
    truth = env.ground_truth()
    simulator = Simulator(truth.domain, truth.problem)
    actions = sorted(ground_actions(truth.domain, truth.problem), key=str)
    state = simulator.initial_state
    assert env.reset(0).true_atoms == state
    for pick in picks:
        action = actions[pick % len(actions)]
        result = env.step(action)
        if simulator.is_applicable(state, action):
            state = simulator.apply(state, action)
        assert result.observation.true_atoms == state
        assert result.done == simulator.goal_reached(state)
