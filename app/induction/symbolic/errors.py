"""Symbolic error prediction: why did the last action fail, or what did a trajectory miss?

- A failed action with believed preconditions false in the state before it: those.
- A failed action whose believed preconditions all held (or that was never seen to
  succeed): *unexplained*, with the candidate missing preconditions, the literals false then.
- No failure but the goal unmet: the goal atoms the believed state does not satisfy.
"""

from __future__ import annotations

from app.induction.evidence import Transition
from app.induction.lifting import binding, candidate_literals, literal_value
from app.induction.modules import PredictedError
from app.induction.symbolic.semantics import SemanticsProposal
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
        b = binding(action, failure.action)
        snap = failure.before
        hypothesis = proposal.hypotheses.get(action.name) if proposal else None
        if hypothesis is not None and hypothesis.known:
            false = [
                lit
                for lit in hypothesis.kept
                if literal_value(lit, b, snap.true_atoms, snap.hidden) is False
            ]
            if false:
                return PredictedError(
                    "precondition",
                    failure.action,
                    tuple(str(lit) for lit in false[:MAX_LISTED]),
                    f"{failure.action} failed: believed preconditions did not hold",
                )
        candidates = [
            lit
            for lit in candidate_literals(self.skeleton, action, negative=False, equality=False)
            if literal_value(lit, b, snap.true_atoms, snap.hidden) is False
        ]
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
