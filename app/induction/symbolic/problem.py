"""Problem init from observations, and the problem-file checker (DESIGN.md section 3).

The symbolic perception takes the objects and the atoms seen true; an atom the environment
hid is assumed false until it is seen. The checker compares what the problem file (and the
believed effects since the reset) predicted with what is now seen: an atom that no action
since the reset is believed to have touched, but whose value is now seen to differ from the
problem file's, means the problem file was wrong, and it is corrected.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from app.envs.base import Observation
from app.induction.evidence import Snapshot, Transition
from app.induction.modules import Goal, ProblemCheck
from app.pddl.model import Atom, Domain, Problem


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
        transitions: Sequence[Transition],
        predicted: frozenset[Atom],
        observed: Snapshot,
    ) -> ProblemCheck:
        """``predicted``: the problem's init advanced by the believed effects of the actions
        executed since the reset; ``observed``: what is seen now."""
        wrong = [
            atom
            for atom in (predicted ^ observed.true_atoms) - observed.hidden
            # hidden when the file was made, and no believed effect changed it since
            if atom in initial.hidden and (atom in predicted) == (atom in problem.init)
        ]
        if not wrong:
            return ProblemCheck(None)
        init = set(problem.init)
        for atom in wrong:
            (init.add if atom in observed.true_atoms else init.discard)(atom)
        diffs = tuple(
            f"{a} is {'true' if a in observed.true_atoms else 'false'}, not as in the problem file"
            for a in sorted(wrong, key=str)
        )
        return ProblemCheck(replace(problem, init=frozenset(init)), diffs)
