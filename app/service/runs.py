"""A job's loop state and world, as a worker process holds them between steps.

The state is stored without its transitions (they are the executed actions' rows), so each
step writes and reads only what is new. A process keeps the world (environment and modules)
of the jobs it served last; the environment is replayed from the stored actions only when a
step needs it and it is not where the state says (another process reset or moved it).
"""

from __future__ import annotations

import json
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

from app.envs import make_environment
from app.envs.base import Environment, Observation, StepResult
from app.envs.wrappers import DelegatingEnvironment
from app.induction.backends import build_world
from app.induction.evidence import Transition
from app.induction.loop import World, replay_environment
from app.induction.state import LoopConfig, LoopState, Phase
from app.llm.calls import CallCache
from app.llm.client import LLMConfig
from app.pddl.model import Domain, GroundAction

CACHE_SIZE = 8


@dataclass(frozen=True)
class Captured:
    kind: str  # reset | step
    observation: Observation
    image: bytes | None


class RecordingEnvironment(DelegatingEnvironment):
    """Passes everything to the real environment and keeps the observations a step made
    (with their images), so the service can store them."""

    def __init__(self, inner: Environment) -> None:
        super().__init__(inner)
        self.captured: list[Captured] = []

    def _capture(self, kind: str, observation: Observation) -> None:
        image = observation.image if observation.image is not None else self.inner.render()
        self.captured.append(Captured(kind, observation, image))

    def _reset(self, seed: int | None) -> Observation:
        observation = super()._reset(seed)
        self._capture("reset", observation)
        return observation

    def _step(self, action: GroundAction) -> StepResult:
        result = super()._step(action)
        self._capture("step", result.observation)
        return result


@dataclass
class Run:
    """One job as this process holds it."""

    world: World
    env: RecordingEnvironment
    transitions: tuple[Transition, ...] = ()
    position: tuple[int, int] | None = None  # (resets, actions since) the env is at


class RunCache:
    """The most recently used jobs' runs of this process."""

    def __init__(self, size: int = CACHE_SIZE) -> None:
        self.size = size
        self._runs: OrderedDict[str, Run] = OrderedDict()

    def get(
        self,
        job_id: str,
        env_name: str,
        options: dict[str, Any],
        proposer: str,
        config: LoopConfig,
        llm: LLMConfig | None = None,
        cache: CallCache | None = None,
    ) -> Run:
        run = self._runs.get(job_id)
        if run is None:
            env = RecordingEnvironment(make_environment(env_name, options))
            run = Run(world=build_world(env, config, proposer, llm, cache), env=env)
            self._runs[job_id] = run
            while len(self._runs) > self.size:
                _close(self._runs.popitem(last=False)[1])
        self._runs.move_to_end(job_id)
        return run

    def drop(self, job_id: str) -> None:
        """Forget a job: after a failed step or a lost race, this process's copy is suspect."""
        run = self._runs.pop(job_id, None)
        if run is not None:
            _close(run)


def _close(run: Run) -> None:
    run.env.close()
    if run.world.caller is not None:
        run.world.caller.client.close()


def position(state: LoopState) -> tuple[int, int]:
    return state.nr, len(state.since_reset)


def prepare_env(run: Run, state: LoopState) -> None:
    """Make the environment match ``state`` before a step that acts in it from where the
    state is (execute) or reads its final state (done: the environment's own measures);
    other steps either reset it or leave it alone."""
    if state.phase in (Phase.EXECUTE, Phase.DONE) and run.position != position(state):
        replay_environment(state, run.env.inner)
        run.position = position(state)


def after_step(run: Run, before: LoopState, after: LoopState) -> None:
    """Where the environment is once the step ran: moved with the state if it was touched."""
    if run.env.captured:
        run.position = position(after)
    run.transitions = after.transitions


def state_text(state: LoopState) -> str:
    """The state to store: without transitions (stored as rows) and records (step runs)."""
    data = state.evolve(transitions=(), records=()).to_json()
    data["transition_count"] = len(state.transitions)
    return json.dumps(data, separators=(",", ":"))


def transition_count(text: str) -> int:
    return int(json.loads(text)["transition_count"])


def load_state(text: str, skeleton: Domain, transitions: tuple[Transition, ...]) -> LoopState:
    data = json.loads(text)
    count = data.pop("transition_count")
    if count != len(transitions):
        raise ValueError(f"state needs {count} transitions, {len(transitions)} given")
    return LoopState.from_json(data, skeleton).evolve(transitions=transitions)
