"""Goal generation without an LLM: the environment's symbolic goal, labelled as the oracle."""

from __future__ import annotations

from app.envs.base import OracleGoal
from app.induction.modules import Goal
from app.pddl.model import Domain


class OracleGoalGenerator:
    def generate(self, task_text: str, skeleton: Domain, oracle: OracleGoal | None) -> Goal:
        if oracle is None:
            raise ValueError(
                "the symbolic goal generator needs the environment's oracle goal; "
                "this environment offers none (use an LLM goal generator)"
            )
        return Goal(oracle.goal, oracle.label)
