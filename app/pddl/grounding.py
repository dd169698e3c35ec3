"""Objects, typed universes, compiled formulas and the grounding of actions.

The pieces here are shared by the simulator (:mod:`app.pddl.simulator`) and anything else that
needs to evaluate PDDL formulas on states:

- :data:`State` is a closed-world state: the frozenset of ground atoms that are true.
- :func:`universe` maps every type to its objects (problem objects plus domain constants).
- :class:`ObjectTable` is the same information with per-object types, used for type checks.
- :class:`FormulaCompiler` turns formulas and effects into closures over a variable binding.
- :class:`Grounder` / :func:`ground_actions` enumerate well-typed (or applicable) ground actions.

Grounding in a state joins the positive atoms of the precondition's top-level conjunction
against the state's atoms (with hash indexes on the bound argument positions), so it never
enumerates the full cross-product of parameter domains when the precondition constrains them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from itertools import product
from operator import itemgetter
from typing import TypeAlias, cast

from app.pddl.errors import PDDLSemanticError
from app.pddl.model import (
    OBJECT,
    Action,
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    Domain,
    Effect,
    Equals,
    Exists,
    Forall,
    ForallEffect,
    Formula,
    GroundAction,
    Imply,
    Increase,
    Not,
    Or,
    Problem,
    TypedName,
    When,
    is_variable,
)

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

State: TypeAlias = frozenset[Atom]
"""The ground atoms that are true (closed world: every other atom is false)."""

Bindings: TypeAlias = dict[str, str]
"""Variable (with its ``?``) to object name."""

Evaluator: TypeAlias = Callable[[State, Bindings], bool]
"""A compiled formula: ``evaluator(state, bindings)`` is its truth value."""

EffectFn: TypeAlias = Callable[[State, Bindings, set[Atom], set[Atom]], None]
"""A compiled effect: ``fn(pre_state, bindings, adds, deletes)`` collects the atoms it changes."""

_ArgsFn: TypeAlias = Callable[[Bindings], tuple[str, ...]]

# --------------------------------------------------------------------------- objects


class ObjectTable:
    """The objects of a task (problem objects, then domain constants) and their types.

    ``types[o]`` is closed upwards: it holds every declared type of ``o`` (all of an
    ``either``), every ancestor of those, and ``object``.
    """

    def __init__(self, domain: Domain, problem: Problem) -> None:
        hierarchy = domain.type_hierarchy
        declared: dict[str, list[str]] = {}
        for obj in (*problem.objects, *domain.constants):
            declared.setdefault(obj.name, []).extend(obj.types)
        self.names: tuple[str, ...] = tuple(declared)
        self.index: dict[str, int] = {name: i for i, name in enumerate(self.names)}
        self.types: dict[str, frozenset[str]] = {}
        for name, types in declared.items():
            closed: set[str] = {OBJECT}
            for t in types:
                closed |= hierarchy.ancestors(t)
            self.types[name] = frozenset(closed)
        keys = dict.fromkeys([OBJECT, *hierarchy.parents])
        for name in self.names:
            keys.update(dict.fromkeys(sorted(self.types[name])))
        by_type: dict[str, list[str]] = {t: [] for t in keys}
        for name in self.names:
            for t in self.types[name]:
                by_type[t].append(name)
        self.by_type: dict[str, tuple[str, ...]] = {t: tuple(objs) for t, objs in by_type.items()}
        self._either: dict[tuple[str, ...], tuple[str, ...]] = {}

    def of_types(self, types: tuple[str, ...]) -> tuple[str, ...]:
        """The objects fitting a slot typed ``types`` (one type, or an ``either``), in order."""
        if len(types) == 1:
            return self.by_type.get(types[0], ())
        cached = self._either.get(types)
        if cached is None:
            wanted = set(types)
            cached = tuple(n for n in self.names if not wanted.isdisjoint(self.types[n]))
            self._either[types] = cached
        return cached

    def fits(self, name: str, types: tuple[str, ...]) -> bool:
        """Whether object ``name`` may fill a slot typed ``types``."""
        own = self.types.get(name)
        return own is not None and not own.isdisjoint(types)


def universe(domain: Domain, problem: Problem) -> dict[str, tuple[str, ...]]:
    """For every type (``object`` included), its objects: those of the type or a subtype.

    Objects are the problem's objects followed by the domain's constants, in declaration
    order; an object declared ``(either a b)`` belongs to both ``a`` and ``b``. Types that
    only appear on objects (undeclared in the domain) are keys too.
    """
    return dict(ObjectTable(domain, problem).by_type)


# --------------------------------------------------------------------------- formula helpers


def conjuncts(formula: Formula) -> list[Formula]:
    """The top-level conjuncts of ``formula``, with negations pushed through or/imply/not."""
    if isinstance(formula, And):
        return [c for part in formula.parts for c in conjuncts(part)]
    if isinstance(formula, Not):
        inner = formula.arg
        if isinstance(inner, Not):
            return conjuncts(inner.arg)
        if isinstance(inner, Or):
            return [c for part in inner.parts for c in conjuncts(Not(part))]
        if isinstance(inner, Imply):
            return [*conjuncts(inner.antecedent), *conjuncts(Not(inner.consequent))]
    return [formula]


def free_variables(formula: Formula) -> frozenset[str]:
    """The variables of ``formula`` that no quantifier inside it binds."""
    if isinstance(formula, Atom):
        return frozenset(a for a in formula.args if is_variable(a))
    if isinstance(formula, Equals):
        return frozenset(a for a in (formula.left, formula.right) if is_variable(a))
    if isinstance(formula, Not):
        return free_variables(formula.arg)
    if isinstance(formula, And | Or):
        return frozenset().union(*(free_variables(p) for p in formula.parts))
    if isinstance(formula, Imply):
        return free_variables(formula.antecedent) | free_variables(formula.consequent)
    bound = {v.name for v in formula.variables}
    return free_variables(formula.body) - bound


# --------------------------------------------------------------------------- compilation


def _true(state: State, bindings: Bindings) -> bool:
    return True


def _false(state: State, bindings: Bindings) -> bool:
    return False


class FormulaCompiler:
    """Compiles formulas and effects into closures, checking that every variable is bound.

    Quantified variables range over :meth:`ObjectTable.of_types` of their (either) type.
    The closures may temporarily rebind quantified variables in the bindings dict they are
    given and always restore it, so pass a dict that no other thread uses at the same time.
    """

    def __init__(self, objects: ObjectTable) -> None:
        self.objects = objects

    # -- terms

    @staticmethod
    def _check(terms: Iterable[str], scope: frozenset[str], where: object) -> None:
        for t in terms:
            if is_variable(t) and t not in scope:
                raise PDDLSemanticError(f"unbound variable {t} in {where}")

    @staticmethod
    def args_fn(args: tuple[str, ...]) -> _ArgsFn:
        """A function from bindings to the ground arguments (variables substituted)."""
        flags = [is_variable(a) for a in args]
        if not any(flags):
            return lambda b: args
        if all(flags):
            if len(args) == 1:
                only = args[0]
                return lambda b: (b[only],)
            return cast(_ArgsFn, itemgetter(*args))
        spec = list(zip(flags, args, strict=True))
        return lambda b: tuple([b[a] if var else a for var, a in spec])

    @staticmethod
    def term_fn(term: str) -> Callable[[Bindings], str]:
        if is_variable(term):
            return lambda b: b[term]
        return lambda b: term

    # -- formulas

    def formula(self, formula: Formula, scope: Iterable[str] = ()) -> Evaluator:
        """Compile ``formula``; ``scope`` names the variables the bindings will provide."""
        return self._formula(formula, frozenset(scope))

    def _formula(self, f: Formula, scope: frozenset[str]) -> Evaluator:
        if isinstance(f, Atom):
            self._check(f.args, scope, f)
            if not any(is_variable(a) for a in f.args):
                ground = Atom(f.predicate, f.args)
                return lambda s, b: ground in s
            predicate, args = f.predicate, self.args_fn(f.args)
            return lambda s, b: Atom(predicate, args(b)) in s
        if isinstance(f, Equals):
            self._check((f.left, f.right), scope, f"(= {f.left} {f.right})")
            left, right = self.term_fn(f.left), self.term_fn(f.right)
            return lambda s, b: left(b) == right(b)
        if isinstance(f, Not):
            inner = self._formula(f.arg, scope)
            return lambda s, b: not inner(s, b)
        if isinstance(f, And):
            parts = [self._formula(p, scope) for p in f.parts]
            if not parts:
                return _true
            if len(parts) == 1:
                return parts[0]

            def conjunction(s: State, b: Bindings) -> bool:
                for part in parts:  # noqa: SIM110 (a plain loop is faster than all())
                    if not part(s, b):
                        return False
                return True

            return conjunction
        if isinstance(f, Or):
            alternatives = [self._formula(p, scope) for p in f.parts]
            if not alternatives:
                return _false
            if len(alternatives) == 1:
                return alternatives[0]

            def disjunction(s: State, b: Bindings) -> bool:
                for alternative in alternatives:  # noqa: SIM110 (faster than any())
                    if alternative(s, b):
                        return True
                return False

            return disjunction
        if isinstance(f, Imply):
            antecedent = self._formula(f.antecedent, scope)
            consequent = self._formula(f.consequent, scope)
            return lambda s, b: not antecedent(s, b) or consequent(s, b)
        if isinstance(f, Exists | Forall):
            return self._quantifier(f.variables, f.body, scope, isinstance(f, Exists))
        raise TypeError(f"not a formula: {f!r}")

    def _quantifier(
        self,
        variables: tuple[TypedName, ...],
        body_formula: Formula,
        scope: frozenset[str],
        existential: bool,
    ) -> Evaluator:
        if not variables:
            return self._formula(body_formula, scope)
        var = variables[0]
        name, domain = var.name, self.objects.of_types(var.types)
        body = self._quantifier(variables[1:], body_formula, scope | {name}, existential)
        if existential:

            def exists(s: State, b: Bindings) -> bool:
                old = b.get(name)
                try:
                    for obj in domain:
                        b[name] = obj
                        if body(s, b):
                            return True
                    return False
                finally:
                    _restore(b, name, old)

            return exists

        def forall(s: State, b: Bindings) -> bool:
            old = b.get(name)
            try:
                for obj in domain:
                    b[name] = obj
                    if not body(s, b):
                        return False
                return True
            finally:
                _restore(b, name, old)

        return forall

    # -- effects

    def effect(self, effect: Effect, scope: Iterable[str] = ()) -> EffectFn | None:
        """Compile ``effect``; ``None`` when it changes nothing (e.g. only ``increase``)."""
        return self._effect(effect, frozenset(scope))

    def _effect(self, e: Effect, scope: frozenset[str]) -> EffectFn | None:
        if isinstance(e, Add | Delete):
            atom = e.atom
            self._check(atom.args, scope, atom)
            predicate, args = atom.predicate, self.args_fn(atom.args)
            if isinstance(e, Add):

                def add(s: State, b: Bindings, adds: set[Atom], dels: set[Atom]) -> None:
                    adds.add(Atom(predicate, args(b)))

                return add

            def delete(s: State, b: Bindings, adds: set[Atom], dels: set[Atom]) -> None:
                dels.add(Atom(predicate, args(b)))

            return delete
        if isinstance(e, Increase):
            return None
        if isinstance(e, AndEffect):
            parts = [p for p in (self._effect(x, scope) for x in e.parts) if p is not None]
            if not parts:
                return None
            if len(parts) == 1:
                return parts[0]

            def conjunction(s: State, b: Bindings, adds: set[Atom], dels: set[Atom]) -> None:
                for part in parts:
                    part(s, b, adds, dels)

            return conjunction
        if isinstance(e, When):
            inner = self._effect(e.effect, scope)
            if inner is None:
                return None
            condition = self._formula(e.condition, scope)
            body = inner

            def when(s: State, b: Bindings, adds: set[Atom], dels: set[Atom]) -> None:
                if condition(s, b):
                    body(s, b, adds, dels)

            return when
        if isinstance(e, ForallEffect):
            return self._forall_effect(e.variables, e.effect, scope)
        raise TypeError(f"not an effect: {e!r}")

    def _forall_effect(
        self, variables: tuple[TypedName, ...], effect: Effect, scope: frozenset[str]
    ) -> EffectFn | None:
        if not variables:
            return self._effect(effect, scope)
        var = variables[0]
        name, domain = var.name, self.objects.of_types(var.types)
        inner = self._forall_effect(variables[1:], effect, scope | {name})
        if inner is None:
            return None
        body = inner

        def forall(s: State, b: Bindings, adds: set[Atom], dels: set[Atom]) -> None:
            old = b.get(name)
            try:
                for obj in domain:
                    b[name] = obj
                    body(s, b, adds, dels)
            finally:
                _restore(b, name, old)

        return forall


def _restore(bindings: Bindings, name: str, old: str | None) -> None:
    if old is None:
        bindings.pop(name, None)
    else:
        bindings[name] = old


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
        self.key_fn: _ArgsFn | None = None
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
