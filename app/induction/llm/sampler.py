"""Trajectory sampling by the LLM: a plan from the current state, checked against the
skeleton and, with prospection, cut to the prefix the most likely domain accepts (at least
one action, so that a wrong belief still gets tested)."""

from __future__ import annotations

from app.belief import to_domain
from app.induction.llm.fit import fit_ground_action
from app.induction.llm.render import execution
from app.induction.modules import SamplingContext, Trajectory
from app.induction.symbolic.sampler import valid_prefix
from app.llm.calls import LLMCaller
from app.llm.errors import LLMError
from app.llm.extract import UnusableAnswer, ask_and_parse, fenced
from app.llm.prompts import render as prompt
from app.pddl.model import GroundAction
from app.pddl.parser import parse_plan
from app.pddl.writer import write_domain, write_problem

MAX_ACTIONS = 20


class LLMSampler:
    def __init__(self, caller: LLMCaller) -> None:
        self.caller = caller

    def sample(self, context: SamplingContext) -> Trajectory:
        likely = to_domain(context.skeleton, context.belief.most_likely())
        objects = {o.name: o.types for o in context.problem.objects}
        failures = [execution(t) for t in context.transitions[-10:] if not t.succeeded]
        message = prompt(
            "trajectory_sampling",
            domain=write_domain(likely),
            problem=write_problem(context.problem),
            failures=failures,
            max_actions=MAX_ACTIONS,
        )

        def parse(reply: str) -> tuple[GroundAction, ...]:
            steps = parse_plan(fenced(reply)).steps
            if not steps:
                raise UnusableAnswer("the plan is empty")
            for step in steps:
                fit_ground_action(step, context.skeleton, objects)
            return tuple(steps[:MAX_ACTIONS])

        try:
            steps = ask_and_parse(self.caller, message, parse)
        except LLMError as exc:
            return Trajectory((), "llm", f"no usable plan: {exc}")
        if context.prospection:
            keep = valid_prefix(likely, context.problem, steps, context.horizon)
            steps = steps[: max(1, keep)]
        return Trajectory(steps, "llm")
