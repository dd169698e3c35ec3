"""Problem init from observations, and the problem-file checker (DESIGN.md section 3).

The symbolic perception takes the objects and the atoms seen true; an atom the environment
hid is assumed false until it is seen. Each reset's observation corrects the problem file
(the loop merges what it shows); the checker corrects it between resets while the state is
provably still the initial one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from app.envs.base import Observation
from app.induction.evidence import Snapshot, Transition
from app.induction.modules import Goal, ProblemCheck
from app.pddl.model import Domain, Problem


class SymbolicProblemInit:
    def initial_problem(self, skeleton: Domain, observation: Observation, goal: Goal) -> Problem:
        constants = {c.name for c in skeleton.constants}
        return Problem(
            name="inferred",
            domain_name=skeleton.name,
            objects=tuple(o for o in observation.objects if o.name not in constants),
            init=observation.true_atoms,
            goal=goal.formula,
        )


class SymbolicProblemChecker:
    def check(
        self,
        problem: Problem,
        initial: Snapshot,
        since_reset: Sequence[Transition],
        observed: Snapshot,
    ) -> ProblemCheck:
        """While nothing has changed since the reset (every action failed), the state is
        still the initial one: an atom now seen with another value than the problem file
        gives it (it was hidden when the file was made) is a file error, corrected here.
        After a change, a difference may be an action's doing: the semantics answer it."""
        if any(t.succeeded for t in since_reset):
            return ProblemCheck(None)
        wrong = [atom for atom in (frozenset(problem.init) ^ observed.true_atoms) - observed.hidden]
        if not wrong:
            return ProblemCheck(None)
        init = (set(problem.init) - set(wrong)) | (set(wrong) & observed.true_atoms)
        diffs = tuple(
            f"{a} is {'true' if a in observed.true_atoms else 'false'}, not as in the problem file"
            for a in sorted(wrong, key=str)
        )
        return ProblemCheck(replace(problem, init=frozenset(init)), diffs)
