"""A plugin for the fault tests (loaded through PSALMV_PLUGINS): the ``pddl`` environment
with a delay on every action, so a test can kill a worker while it is executing."""

from __future__ import annotations

import time
from typing import Any

from app.envs.base import StepResult
from app.envs.pddl_env import make_pddl_environment
from app.envs.registry import register
from app.envs.wrappers import DelegatingEnvironment
from app.pddl.model import GroundAction


class SlowEnvironment(DelegatingEnvironment):
    def __init__(self, inner: Any, delay_s: float) -> None:
        super().__init__(inner)
        self.delay_s = delay_s

    def _step(self, action: GroundAction) -> StepResult:
        time.sleep(self.delay_s)
        return super()._step(action)


@register("slow-pddl")
def make_slow_pddl(*, delay_s: float = 0.2, **options: Any) -> SlowEnvironment:
    return SlowEnvironment(make_pddl_environment(**options), float(delay_s))
