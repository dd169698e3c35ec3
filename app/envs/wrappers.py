"""An environment that passes everything to another one; subclasses change one thing."""

from __future__ import annotations

from app.envs.base import Environment, GroundTruth, Observation, OracleGoal, StepResult
from app.pddl.model import Domain, GroundAction


class DelegatingEnvironment(Environment):
    def __init__(self, inner: Environment) -> None:
        super().__init__()
        self.inner = inner
        self.name = inner.name
        self.observability = inner.observability
        self.reset_free = inner.reset_free
        self.episode_horizon = inner.episode_horizon

    def _reset(self, seed: int | None) -> Observation:
        return self.inner.reset(seed)

    def _step(self, action: GroundAction) -> StepResult:
        return self.inner.step(action)

    def skeleton(self) -> Domain:
        return self.inner.skeleton()

    @property
    def task_text(self) -> str:
        return self.inner.task_text

    def oracle_goal(self) -> OracleGoal:
        return self.inner.oracle_goal()

    def survey(self) -> tuple[GroundAction, ...]:
        return self.inner.survey()

    def render(self) -> bytes | None:
        return self.inner.render()

    def ground_truth(self) -> GroundTruth:
        return self.inner.ground_truth()

    def measures(self) -> dict[str, float]:
        return self.inner.measures()

    def close(self) -> None:
        self.inner.close()
