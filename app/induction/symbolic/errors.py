"""Symbolic error prediction: why did the last action fail, or what did a trajectory miss?

- A failed action with believed preconditions false in the state before it: those.
- A failed action whose believed preconditions all held (or that was never seen to
  succeed): *unexplained*, with the candidate missing preconditions, the literals false then.
- No failure but the goal unmet: the goal atoms the believed state does not satisfy.
"""

from __future__ import annotations

from app.induction.evidence import Transition
from app.induction.lifting import candidate_literals, false_before
from app.induction.modules import PredictedError
from app.induction.symbolic.semantics import Capabilities, SemanticsProposal
from app.pddl.grounding import conjuncts
from app.pddl.model import Atom, Domain, Not, Problem

MAX_LISTED = 12


class SymbolicErrorPredictor:
    def __init__(self, skeleton: Domain) -> None:
        self.skeleton = skeleton

    def predict(
        self,
        failure: Transition | None,
        problem: Problem,
        proposal: SemanticsProposal | None,
        state: frozenset[Atom],
    ) -> PredictedError:
        if failure is None:
            return _unmet_goal(problem, state)
        action = self.skeleton.action(failure.action.name)
        hypothesis = proposal.hypotheses.get(action.name) if proposal else None
        if hypothesis is not None and hypothesis.known:
            false = false_before(action, hypothesis.kept, failure)
            if false:
                return PredictedError(
                    "precondition",
                    failure.action,
                    tuple(str(lit) for lit in false[:MAX_LISTED]),
                    f"{failure.action} failed: believed preconditions did not hold",
                )
        caps = Capabilities.of(self.skeleton)
        everything = candidate_literals(
            self.skeleton, action, negative=caps.negative, equality=caps.equality
        )
        candidates = false_before(action, everything, failure)
        return PredictedError(
            "unexplained",
            failure.action,
            tuple(str(lit) for lit in candidates[:MAX_LISTED]),
            f"{failure.action} failed though every believed precondition held; "
            "one of these may be a missing precondition",
        )


def _unmet_goal(problem: Problem, state: frozenset[Atom]) -> PredictedError:
    unmet = []
    for part in conjuncts(problem.goal):
        if isinstance(part, Atom) and part not in state:
            unmet.append(str(part))
        elif isinstance(part, Not) and isinstance(part.arg, Atom) and part.arg in state:
            unmet.append(f"(not {part.arg})")
    kind = "goal" if unmet else "none"
    return PredictedError(kind, None, tuple(unmet), "the trajectory ended short of the goal")
