"""Formulas and effects compiled to closures over a variable binding, for fast evaluation.

- :data:`State` is a closed-world state: the frozenset of ground atoms that are true.
- :class:`FormulaCompiler` turns formulas and effects into closures over a binding.
- :func:`conjuncts` / :func:`free_variables`: small helpers on formulas.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from operator import itemgetter
from typing import TypeAlias, cast

from app.pddl.errors import PDDLSemanticError
from app.pddl.model import (
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    Effect,
    Equals,
    Exists,
    Forall,
    ForallEffect,
    Formula,
    Imply,
    Increase,
    Not,
    Or,
    TypedName,
    When,
    is_variable,
)
from app.pddl.objects import ObjectTable

State: TypeAlias = frozenset[Atom]
"""The ground atoms that are true (closed world: every other atom is false)."""

Bindings: TypeAlias = dict[str, str]
"""Variable (with its ``?``) to object name."""

Evaluator: TypeAlias = Callable[[State, Bindings], bool]
"""A compiled formula: ``evaluator(state, bindings)`` is its truth value."""

EffectFn: TypeAlias = Callable[[State, Bindings, set[Atom], set[Atom]], None]
"""A compiled effect: ``fn(pre_state, bindings, adds, deletes)`` collects the atoms it changes."""

ArgsFn: TypeAlias = Callable[[Bindings], tuple[str, ...]]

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
    def args_fn(args: tuple[str, ...]) -> ArgsFn:
        """A function from bindings to the ground arguments (variables substituted)."""
        flags = [is_variable(a) for a in args]
        if not any(flags):
            return lambda b: args
        if all(flags):
            if len(args) == 1:
                only = args[0]
                return lambda b: (b[only],)
            return cast(ArgsFn, itemgetter(*args))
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
