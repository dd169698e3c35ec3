"""Goal generation by the LLM: the task text to a PDDL goal formula (with retrieved
(instruction, goal) examples when a retriever is given)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from app.envs.base import OracleGoal
from app.induction.llm import render
from app.induction.llm.fit import check_atoms, formula_atoms
from app.induction.modules import Goal
from app.llm.calls import LLMCaller
from app.llm.extract import ask_and_parse, fenced
from app.llm.prompts import render as prompt
from app.pddl.model import Domain, Formula
from app.pddl.parser import parse_formula

Examples = Callable[[str], Sequence[tuple[str, str]]]


class LLMGoalGenerator:
    def __init__(self, caller: LLMCaller, examples: Examples | None = None) -> None:
        self.caller = caller
        self.examples = examples

    def generate(self, task_text: str, skeleton: Domain, oracle: OracleGoal | None) -> Goal:
        shots = self.examples(task_text) if self.examples else ()
        message = prompt(
            "goal_generation",
            skeleton=render.skeleton(skeleton),
            task=task_text,
            examples=[{"instruction": i, "goal": g} for i, g in shots],
        )

        def parse(reply: str) -> Formula:
            goal = parse_formula(fenced(reply))
            # Objects are not known yet (the problem file comes next); terms are checked
            # against the observation's objects when the problem is built.
            atoms = [(a, s | frozenset(a.args)) for a, s in formula_atoms(goal)]
            check_atoms(atoms, skeleton, (), "goal")
            return goal

        formula = ask_and_parse(self.caller, message, parse)
        return Goal(formula, f"llm goal ({self.caller.config.model_for('goal_generation')})")
