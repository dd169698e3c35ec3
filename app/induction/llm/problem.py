"""Problem init (VLM: the observation's atoms, and its image when there is one) and the
problem-file checker by the LLM."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

from app.envs.base import Observation
from app.induction.evidence import Snapshot, Transition
from app.induction.llm import render
from app.induction.llm.fit import check_atoms, formula_atoms
from app.induction.modules import Goal, ProblemCheck
from app.llm.calls import LLMCaller
from app.llm.errors import LLMError, LLMOutputError
from app.llm.extract import UnusableAnswer, ask_and_parse, fenced, json_object
from app.llm.prompts import render as prompt
from app.pddl.model import Atom, Domain, Problem
from app.pddl.parser import parse_literals


def _atoms(
    text: str, skeleton: Domain, objects: Mapping[str, tuple[str, ...]], where: str
) -> frozenset[Atom]:
    literals = parse_literals(text) if text.strip() else ()
    found = [a for a in literals if isinstance(a, Atom)]
    if len(found) != len(literals):
        raise UnusableAnswer(f"{where}: list true atoms only, no negations or connectives")
    check_atoms([(a, frozenset()) for a in found], skeleton, objects, where)
    return frozenset(found)


class LLMProblemInit:
    def __init__(self, caller: LLMCaller, task_text: str = "") -> None:
        self.caller = caller
        self.task_text = task_text

    def initial_problem(self, skeleton: Domain, observation: Observation, goal: Goal) -> Problem:
        constants = {c.name for c in skeleton.constants}
        objects = tuple(o for o in observation.objects if o.name not in constants)
        names = {o.name: o.types for o in objects}
        # The goal was written before the objects were known: its terms are checked here.
        goal_atoms = [(a, frozenset[str]()) for a, _ in formula_atoms(goal.formula)]
        try:
            check_atoms(goal_atoms, skeleton, names, "goal")
        except UnusableAnswer as exc:
            raise LLMOutputError(f"goal_generation: {exc}") from None
        message = prompt(
            "problem_init",
            image=observation.image,
            skeleton=render.skeleton(skeleton),
            objects=render.objects(objects),
            true_atoms=render.atoms(observation.true_atoms),
            hidden=render.inline(observation.hidden) if observation.hidden else "",
            has_image=observation.image is not None,
            task=self.task_text,
        )
        init = ask_and_parse(
            self.caller, message, lambda reply: _atoms(fenced(reply), skeleton, names, "init")
        )
        return Problem("inferred", skeleton.name, objects, init, goal.formula)


class LLMProblemChecker:
    """Asks whether the file's initial state fits the observations; an unusable answer
    leaves the file as it is (recorded in the step's differences)."""

    def __init__(self, caller: LLMCaller, skeleton: Domain) -> None:
        self.caller = caller
        self.skeleton = skeleton

    def check(
        self,
        problem: Problem,
        initial: Snapshot,
        since_reset: Sequence[Transition],
        observed: Snapshot,
    ) -> ProblemCheck:
        names = {o.name: o.types for o in problem.objects}
        message = prompt(
            "problem_check",
            init=render.atoms(problem.init),
            initial=render.inline(initial.true_atoms),
            executed=render.executions(since_reset),
            current=render.inline(observed.true_atoms),
            hidden=render.inline(observed.hidden) if observed.hidden else "",
        )

        def parse(reply: str) -> ProblemCheck:
            data = json_object(reply)
            if not isinstance(data.get("correct"), bool):
                raise UnusableAnswer('the JSON needs "correct": true or false')
            if data["correct"]:
                return ProblemCheck(None)
            init = _atoms(str(data.get("init", "")), self.skeleton, names, "init")
            differences = tuple(str(d) for d in data.get("differences", []) or [])
            if init == problem.init:
                return ProblemCheck(None)
            return ProblemCheck(replace(problem, init=init), differences or ("llm correction",))

        try:
            return ask_and_parse(self.caller, message, parse)
        except LLMError as exc:
            return ProblemCheck(None, (f"problem check skipped: {exc}",))
