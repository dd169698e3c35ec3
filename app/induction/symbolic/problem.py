"""Problem init from observations, and the problem-file checker (DESIGN.md section 3).

The symbolic perception takes the objects and the atoms seen true; an atom the environment
hid is assumed false until it is seen. Each reset's observation corrects the problem file
(the loop merges what it shows); the checker corrects it between resets while the state is
provably still the initial one, and, after actions, with what :func:`first_sight` shows of
the initial state (an object found later in a closed fridge was there from the start).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from app.envs.base import Observation
from app.induction.evidence import Snapshot, Transition
from app.induction.modules import Goal, ProblemCheck
from app.pddl.model import Atom, Domain, Problem


def first_sight(initial: Snapshot, transitions: Sequence[Transition]) -> dict[Atom, bool]:
    """Atoms hidden in ``initial`` whose initial value the later observations show.

    An atom first seen after some actions still has its initial value if none of the
    successful actions before (or at) that sight names all of its arguments: an action
    changes only atoms over its own arguments (and constants), the usual shape of a
    domain's effects. So the apple first seen in the fridge, after going there and opening
    it, was in the fridge from the start; an apple first seen after picking it up tells
    nothing about where it was.
    """
    unseen = set(initial.hidden)
    touched: list[frozenset[str]] = []
    found: dict[Atom, bool] = {}
    for t in transitions:
        if t.succeeded:
            touched.append(frozenset(t.action.args))
        if not unseen:
            break
        seen = unseen - t.after.hidden
        for atom in seen:
            args = set(atom.args)
            if not any(args <= names for names in touched):
                found[atom] = atom in t.after.true_atoms
        unseen -= seen
    return found


def with_first_sight(
    problem: Problem, initial: Snapshot, transitions: Sequence[Transition]
) -> Problem:
    """The problem file with what :func:`first_sight` shows of the initial state."""
    found = first_sight(initial, transitions)
    init = (set(problem.init) - set(found)) | {a for a, v in found.items() if v}
    return replace(problem, init=frozenset(init))


class SymbolicProblemInit:
    def initial_problem(self, skeleton: Domain, observation: Observation, goal: Goal) -> Problem:
        # A constant stays out of the objects unless the observation types it more
        # finely: IPC domains use constants they never declare (tyreworld's wrench), which
        # the parser declares as plain objects, and the problem says the wrench is a tool.
        constants = {c.name: set(c.types) for c in skeleton.constants}
        return Problem(
            name="inferred",
            domain_name=skeleton.name,
            objects=tuple(
                o
                for o in observation.objects
                if o.name not in constants or not set(o.types) <= constants[o.name]
            ),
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
        After a change, a difference may be an action's doing: the semantics answer it,
        except for atoms first seen since (:func:`first_sight`), which were as seen."""
        if any(t.succeeded for t in since_reset):
            found = first_sight(initial, since_reset)
            late = [a for a, v in found.items() if (a in problem.init) != v]
            if not late:
                return ProblemCheck(None)
            init = (set(problem.init) - set(late)) | {a for a in late if found[a]}
            diffs = tuple(
                f"{a} was {'true' if found[a] else 'false'} at the start, first seen later"
                for a in sorted(late, key=str)
            )
            return ProblemCheck(replace(problem, init=frozenset(init)), diffs)
        wrong = [atom for atom in (frozenset(problem.init) ^ observed.true_atoms) - observed.hidden]
        if not wrong:
            return ProblemCheck(None)
        init = (set(problem.init) - set(wrong)) | (set(wrong) & observed.true_atoms)
        diffs = tuple(
            f"{a} is {'true' if a in observed.true_atoms else 'false'}, not as in the problem file"
            for a in sorted(wrong, key=str)
        )
        return ProblemCheck(replace(problem, init=frozenset(init)), diffs)
