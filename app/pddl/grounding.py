"""The grounding of actions: well-typed and applicable ground actions.

Grounding in a state joins the positive atoms of the precondition's top-level conjunction
against the state's atoms (with hash indexes on the bound argument positions), so it never
enumerates the full cross-product of parameter domains when the precondition constrains them.
The objects live in :mod:`app.pddl.objects`, compiled formulas in :mod:`app.pddl.evaluation`;
both are re-exported here for the simulator and the learner.
"""

from __future__ import annotations

from itertools import product

from app.pddl.evaluation import (
    ArgsFn,
    Bindings,
    EffectFn,
    Evaluator,
    FormulaCompiler,
    State,
    conjuncts,
    free_variables,
)
from app.pddl.model import (
    Action,
    Atom,
    Domain,
    GroundAction,
    Problem,
    is_variable,
)
from app.pddl.objects import ObjectTable, universe

__all__ = [
    "Bindings",
    "EffectFn",
    "Evaluator",
    "FormulaCompiler",
    "Grounder",
    "ObjectTable",
    "State",
    "conjuncts",
    "free_variables",
    "ground_actions",
    "universe",
]

# --------------------------------------------------------------------------- grounding


class _StateIndex:
    """The atoms of one state by predicate, with lazily built hash indexes on positions."""

    def __init__(self, state: State) -> None:
        self.state = state
        self.relations: dict[tuple[str, int], list[tuple[str, ...]]] = {}
        for atom in state:
            self.relations.setdefault((atom.predicate, len(atom.args)), []).append(atom.args)
        self._indexes: dict[
            tuple[str, int, tuple[int, ...]], dict[tuple[str, ...], list[tuple[str, ...]]]
        ] = {}

    def size(self, predicate: str, arity: int) -> int:
        return len(self.relations.get((predicate, arity), ()))

    def index(
        self, predicate: str, arity: int, positions: tuple[int, ...]
    ) -> dict[tuple[str, ...], list[tuple[str, ...]]]:
        key = (predicate, arity, positions)
        found = self._indexes.get(key)
        if found is None:
            found = {}
            for args in self.relations.get((predicate, arity), ()):
                found.setdefault(tuple([args[p] for p in positions]), []).append(args)
            self._indexes[key] = found
        return found


class _Level:
    """One level of the grounding search: bind some parameters, then run the ready checks.

    A *match* level looks the already bound arguments of a precondition atom up in a hash
    index of the state and binds the atom's new variables from each matching row; an
    *enumerate* level binds one parameter to each object of its type.
    """

    __slots__ = ("checks", "domain", "key_fn", "new_vars", "param", "same", "table")

    def __init__(self) -> None:
        self.table: dict[tuple[str, ...], list[tuple[str, ...]]] | None = None
        self.key_fn: ArgsFn | None = None
        self.new_vars: list[tuple[int, str, frozenset[str]]] = []
        self.same: list[tuple[int, int]] = []
        self.param = ""
        self.domain: tuple[str, ...] = ()
        self.checks: list[Evaluator] = []


class _ActionGrounder:
    """Grounds one action: cross-product when no state is given, a join otherwise."""

    def __init__(self, action: Action, objects: ObjectTable, compiler: FormulaCompiler) -> None:
        self.action = action
        self.objects = objects
        self.params = tuple(p.name for p in action.parameters)
        self.domains = tuple(objects.of_types(p.types) for p in action.parameters)
        self.domain_sets = {p: frozenset(d) for p, d in zip(self.params, self.domains, strict=True)}
        scope = frozenset(self.params)
        self.generators: list[Atom] = []
        self.filters: list[tuple[frozenset[str], Evaluator]] = []
        for part in conjuncts(action.precondition):
            variables = free_variables(part)
            if isinstance(part, Atom) and variables and variables <= scope:
                self.generators.append(part)
            else:
                self.filters.append((variables, compiler.formula(part, scope)))

    def well_typed(self) -> list[GroundAction]:
        name = self.action.name
        return [GroundAction(name, combo) for combo in product(*self.domains)]

    def applicable(self, index: _StateIndex) -> list[GroundAction]:
        state = index.state
        if any(not dom for dom in self.domains):
            return []
        for atom in self.generators:
            if index.size(atom.predicate, len(atom.args)) == 0:
                return []
        env: Bindings = {}
        pending = [(v, c) for v, c in self.filters if v]
        for variables, check in self.filters:
            if not variables and not check(state, env):
                return []

        levels: list[_Level] = []
        bound: set[str] = set()
        remaining = list(self.generators)
        while remaining:
            atom = min(remaining, key=lambda a: self._cost(a, bound, index))
            remaining.remove(atom)
            levels.append(self._match_level(atom, bound, index))
            bound |= {a for a in atom.args if is_variable(a)}
            pending = self._attach_checks(levels[-1], pending, bound)
        for param, domain in zip(self.params, self.domains, strict=True):
            if param not in bound:
                level = _Level()
                level.param, level.domain = param, domain
                levels.append(level)
                bound.add(param)
                pending = self._attach_checks(level, pending, bound)

        results: list[tuple[str, ...]] = []
        self._search(levels, 0, state, env, results)
        order = self.objects.index
        results.sort(key=lambda args: [order[a] for a in args])
        name = self.action.name
        return [GroundAction(name, args) for args in results]

    def _search(
        self,
        levels: list[_Level],
        depth: int,
        state: State,
        env: Bindings,
        results: list[tuple[str, ...]],
    ) -> None:
        if depth == len(levels):
            results.append(tuple([env[p] for p in self.params]))
            return
        level = levels[depth]
        checks = level.checks
        if level.table is None:
            param = level.param
            for obj in level.domain:
                env[param] = obj
                if not checks or all(check(state, env) for check in checks):
                    self._search(levels, depth + 1, state, env, results)
            return
        assert level.key_fn is not None
        rows = level.table.get(level.key_fn(env))
        if not rows:
            return
        same, new_vars = level.same, level.new_vars
        for row in rows:
            if same and any(row[i] != row[j] for i, j in same):
                continue
            fits = True
            for pos, var, allowed in new_vars:
                value = row[pos]
                if value not in allowed:
                    fits = False
                    break
                env[var] = value
            if fits and (not checks or all(check(state, env) for check in checks)):
                self._search(levels, depth + 1, state, env, results)

    # -- building the search

    @staticmethod
    def _cost(atom: Atom, bound: set[str], index: _StateIndex) -> tuple[bool, bool, int]:
        known = [not is_variable(a) or a in bound for a in atom.args]
        return (not all(known), not any(known), index.size(atom.predicate, len(atom.args)))

    def _match_level(self, atom: Atom, bound: set[str], index: _StateIndex) -> _Level:
        level = _Level()
        key_positions: list[int] = []
        key_terms: list[str] = []
        first_seen: dict[str, int] = {}
        for pos, term in enumerate(atom.args):
            if not is_variable(term) or term in bound:
                key_positions.append(pos)
                key_terms.append(term)
            elif term in first_seen:
                level.same.append((first_seen[term], pos))
            else:
                first_seen[term] = pos
                level.new_vars.append((pos, term, self.domain_sets[term]))
        level.table = index.index(atom.predicate, len(atom.args), tuple(key_positions))
        level.key_fn = FormulaCompiler.args_fn(tuple(key_terms))
        return level

    @staticmethod
    def _attach_checks(
        level: _Level, pending: list[tuple[frozenset[str], Evaluator]], bound: set[str]
    ) -> list[tuple[frozenset[str], Evaluator]]:
        level.checks = [check for variables, check in pending if variables <= bound]
        return [(v, c) for v, c in pending if not v <= bound]


class Grounder:
    """Grounds every action of a task; build once, then ground in as many states as needed."""

    def __init__(self, domain: Domain, problem: Problem, objects: ObjectTable | None = None):
        self.objects = objects if objects is not None else ObjectTable(domain, problem)
        compiler = FormulaCompiler(self.objects)
        self._actions = [_ActionGrounder(a, self.objects, compiler) for a in domain.actions]

    def well_typed(self) -> list[GroundAction]:
        """Every well-typed ground action (the full cross-product of parameter domains)."""
        return [g for action in self._actions for g in action.well_typed()]

    def applicable(self, state: State) -> list[GroundAction]:
        """The ground actions whose precondition holds in ``state``.

        Ordered by action declaration, then by the objects' declaration order (the order
        :meth:`well_typed` uses), so the result does not depend on set iteration order.
        """
        index = _StateIndex(state)
        return [g for action in self._actions for g in action.applicable(index)]


def ground_actions(
    domain: Domain, problem: Problem, state: State | None = None
) -> list[GroundAction]:
    """Every well-typed ground action of the task or, given ``state``, those applicable in it."""
    grounder = Grounder(domain, problem)
    return grounder.well_typed() if state is None else grounder.applicable(state)
