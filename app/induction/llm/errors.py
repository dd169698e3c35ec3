"""Error prediction by the LLM: why the failed action failed."""

from __future__ import annotations

from dataclasses import replace

from app.induction.evidence import Transition
from app.induction.llm import render
from app.induction.modules import PredictedError
from app.induction.symbolic.errors import SymbolicErrorPredictor
from app.induction.symbolic.semantics import SemanticsProposal
from app.llm.calls import LLMCaller
from app.llm.errors import LLMError
from app.llm.extract import UnusableAnswer, ask_and_parse, json_object
from app.llm.prompts import render as prompt
from app.pddl.model import Atom, Domain, Problem
from app.pddl.writer import write_domain

KINDS = ("precondition", "unexplained")


class LLMErrorPredictor:
    """Without a failure there is nothing to explain: the unmet goal atoms are listed as the
    symbolic predictor does. An unusable answer is recorded as an unexplained failure."""

    def __init__(self, caller: LLMCaller, skeleton: Domain) -> None:
        self.caller = caller
        self.skeleton = skeleton
        self.goal_check = SymbolicErrorPredictor(skeleton)

    def predict(
        self,
        failure: Transition | None,
        problem: Problem,
        proposal: SemanticsProposal | None,
        state: frozenset[Atom],
    ) -> PredictedError:
        if failure is None:
            return self.goal_check.predict(None, problem, proposal, state)
        domain = self.skeleton
        if proposal and proposal.actions:
            known = proposal.actions
            domain = replace(domain, actions=tuple(known.get(a.name, a) for a in domain.actions))
        message = prompt(
            "error_prediction",
            domain=write_domain(domain),
            action=str(failure.action),
            state=render.atoms(failure.before.true_atoms),
        )

        def parse(reply: str) -> PredictedError:
            data = json_object(reply)
            kind = data.get("kind")
            if kind not in KINDS:
                raise UnusableAnswer(f'"kind" must be one of {", ".join(KINDS)}, got {kind!r}')
            unsatisfied = data.get("unsatisfied", [])
            if not isinstance(unsatisfied, list):
                raise UnusableAnswer('"unsatisfied" must be a list of PDDL literals')
            return PredictedError(
                str(kind),
                failure.action,
                tuple(str(u) for u in unsatisfied),
                str(data.get("explanation", "")),
            )

        try:
            return ask_and_parse(self.caller, message, parse)
        except LLMError as exc:
            return PredictedError("unexplained", failure.action, (), f"no prediction: {exc}")
