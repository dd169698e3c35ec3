"""Semantic checks and tolerant repairs after parsing.

Errors (``PDDLSemanticError``) for what no planner could mean: an undeclared predicate,
a wrong arity, an unknown type, an unbound variable, an undeclared object in a problem.
Repairs, each with a ``PDDLWarning``, for what real IPC files do and Fast Downward
rejects or tolerates:

- a requirement the domain uses but does not declare is added;
- a constant used in an action but declared only in the problems is declared in the
  domain, typed by the predicate slot it fills;
- a ``totalCost``-style cost function is renamed ``total-cost`` (the only cost function
  Fast Downward plans with);
- ``total-cost`` increased but not declared is declared.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

from app.pddl.errors import PDDLSemanticError, PDDLWarning
from app.pddl.model import (
    OBJECT,
    Action,
    AndEffect,
    Atom,
    Domain,
    Effect,
    Equals,
    Exists,
    Forall,
    ForallEffect,
    Formula,
    Function,
    FunctionTerm,
    Imply,
    Increase,
    Metric,
    Not,
    Or,
    Predicate,
    Problem,
    TypedName,
    TypeHierarchy,
    When,
    is_variable,
)
from app.pddl.walk import effect_nodes, formula_nodes

TOTAL_COST = "total-cost"

# What each umbrella requirement stands for.
_IMPLIED = {
    ":adl": {
        ":strips",
        ":typing",
        ":negative-preconditions",
        ":disjunctive-preconditions",
        ":equality",
        ":quantified-preconditions",
        ":existential-preconditions",
        ":universal-preconditions",
        ":conditional-effects",
    },
    ":quantified-preconditions": {":existential-preconditions", ":universal-preconditions"},
    ":negation": {":negative-preconditions"},
}


def _warn(message: str, source: str) -> None:
    warnings.warn(f"{source}: {message}" if source else message, PDDLWarning, stacklevel=4)


def _covered(requirements: tuple[str, ...]) -> set[str]:
    covered = set(requirements)
    for req in requirements:
        covered |= _IMPLIED.get(req, set())
    return covered


# --------------------------------------------------------------------------- requirements


def used_requirements(domain: Domain) -> list[str]:
    """The requirements the domain's content needs, in a fixed order."""
    used: set[str] = set()
    if domain.types or any(t != OBJECT for p in _all_typed(domain) for t in p.types):
        used.add(":typing")
    for action in domain.actions:
        for node, _ in formula_nodes(action.precondition):
            used |= _formula_requirement(node)
        for effect_node, _ in effect_nodes(action.effect):
            match effect_node:
                case When() | ForallEffect():
                    used.add(":conditional-effects")
                case Increase(function=FunctionTerm(name=name)):
                    used.add(":action-costs" if name == TOTAL_COST else ":numeric-fluents")
                case Atom() | Equals() | Not() | Or() | Imply() | Exists() | Forall():
                    used |= _formula_requirement(effect_node)
    order = [
        ":strips",
        ":typing",
        ":negative-preconditions",
        ":disjunctive-preconditions",
        ":equality",
        ":existential-preconditions",
        ":universal-preconditions",
        ":conditional-effects",
        ":action-costs",
        ":numeric-fluents",
    ]
    return [r for r in order if r in used]


def _formula_requirement(node: Formula) -> set[str]:
    match node:
        case Not(Atom()):
            return {":negative-preconditions"}
        case Not(Equals()) | Equals():
            return {":equality"}
        case Not():
            return {":negative-preconditions"}
        case Or() | Imply():
            return {":disjunctive-preconditions"}
        case Exists():
            return {":existential-preconditions"}
        case Forall():
            return {":universal-preconditions"}
    return set()


def _all_typed(domain: Domain) -> list[TypedName]:
    out = list(domain.constants)
    for p in domain.predicates:
        out.extend(p.parameters)
    for a in domain.actions:
        out.extend(a.parameters)
    return out


# --------------------------------------------------------------------------- domain


def check_domain(domain: Domain, source: str = "") -> Domain:
    domain = _canonical_cost_function(domain, source)
    hierarchy = domain.type_hierarchy
    _check_types_known(domain, hierarchy, source)
    predicates = {p.name: p for p in domain.predicates}
    if len(predicates) != len(domain.predicates):
        _warn("a predicate is declared twice; the last declaration is used", source)
    constants = {c.name for c in domain.constants}
    inferred: dict[str, tuple[str, ...]] = {}
    for action in domain.actions:
        _check_action(action, predicates, constants, inferred, hierarchy, source)
    if inferred:
        names = ", ".join(sorted(inferred))
        _warn(
            f"constants used in actions but not declared in the domain: {names}; "
            "declared them (Fast Downward needs them in :constants)",
            source,
        )
        extra = tuple(TypedName(n, t) for n, t in sorted(inferred.items()))
        domain = replace(domain, constants=domain.constants + extra)
    declared_funcs = {f.name for f in domain.functions}
    if TOTAL_COST not in declared_funcs and _increases_total_cost(domain):
        _warn("(total-cost) is increased but not declared in :functions; declared it", source)
        domain = replace(domain, functions=(*domain.functions, Function(TOTAL_COST)))
    missing = [r for r in used_requirements(domain) if r not in _covered(domain.requirements)]
    if missing:
        _warn(
            f"the domain uses {' '.join(missing)} but :requirements does not declare it; inferred",
            source,
        )
        domain = replace(domain, requirements=domain.requirements + tuple(missing))
    return domain


def _check_types_known(domain: Domain, hierarchy: TypeHierarchy, source: str) -> None:
    def check(types: tuple[str, ...], where: str) -> None:
        for t in types:
            if t not in hierarchy:
                raise PDDLSemanticError(f"unknown type {t!r} in {where}", source)

    for c in domain.constants:
        check(c.types, f"constant {c.name}")
    for p in domain.predicates:
        for param in p.parameters:
            check(param.types, f"predicate {p.name}")
    for f in domain.functions:
        for param in f.parameters:
            check(param.types, f"function {f.name}")
    for a in domain.actions:
        for param in a.parameters:
            check(param.types, f"action {a.name}")
        for node, _ in effect_nodes(a.effect):
            if isinstance(node, Exists | Forall | ForallEffect):
                for v in node.variables:
                    check(v.types, f"a quantifier of action {a.name}")
        for node, _ in formula_nodes(a.precondition):
            if isinstance(node, Exists | Forall):
                for v in node.variables:
                    check(v.types, f"a quantifier of action {a.name}")


def _check_action(
    action: Action,
    predicates: dict[str, Predicate],
    constants: set[str],
    inferred: dict[str, tuple[str, ...]],
    hierarchy: TypeHierarchy,
    source: str,
) -> None:
    params = {p.name for p in action.parameters}
    if len(params) != len(action.parameters):
        raise PDDLSemanticError(f"action {action.name}: a parameter name is repeated", source)
    where = f"action {action.name}"
    nodes = [*formula_nodes(action.precondition), *effect_nodes(action.effect)]
    for node, scope in nodes:
        if isinstance(node, Atom):
            _check_atom(node, predicates, where, source)
            terms: tuple[str, ...] = node.args
        elif isinstance(node, Equals):
            terms = (node.left, node.right)
        else:
            continue
        for i, term in enumerate(terms):
            if is_variable(term):
                if term not in params and term not in scope:
                    raise PDDLSemanticError(f"{where}: variable {term} is not bound", source)
            elif term not in constants and term not in inferred:
                inferred[term] = _slot_type(node, i, predicates)


def _slot_type(
    node: Atom | Equals, index: int, predicates: dict[str, Predicate]
) -> tuple[str, ...]:
    if isinstance(node, Atom):
        predicate = predicates[node.predicate]
        return predicate.parameters[index].types
    return (OBJECT,)


def _check_atom(atom: Atom, predicates: dict[str, Predicate], where: str, source: str) -> None:
    predicate = predicates.get(atom.predicate)
    if predicate is None:
        raise PDDLSemanticError(f"{where}: undeclared predicate {atom.predicate!r}", source)
    arity = predicate.arity
    if len(atom.args) != arity:
        raise PDDLSemanticError(
            f"{where}: predicate {atom.predicate!r} takes {arity} argument(s), "
            f"got {len(atom.args)} in {atom}",
            source,
        )


# --------------------------------------------------------------------------- costs


def _is_cost_name(name: str) -> bool:
    return name != TOTAL_COST and name.replace("-", "").replace("_", "") == "totalcost"


def _rename_cost(term: FunctionTerm) -> FunctionTerm:
    return FunctionTerm(TOTAL_COST, term.args) if _is_cost_name(term.name) else term


def _rename_cost_effect(effect: Effect) -> Effect:
    match effect:
        case Increase(function, amount):
            new_amount = _rename_cost(amount) if isinstance(amount, FunctionTerm) else amount
            return Increase(_rename_cost(function), new_amount)
        case AndEffect(parts):
            return AndEffect(tuple(_rename_cost_effect(p) for p in parts))
        case When(condition, inner):
            return When(condition, _rename_cost_effect(inner))
        case ForallEffect(variables, inner):
            return ForallEffect(variables, _rename_cost_effect(inner))
    return effect


def _canonical_cost_function(domain: Domain, source: str) -> Domain:
    names = [f.name for f in domain.functions if _is_cost_name(f.name)]
    if not names or any(f.name == TOTAL_COST for f in domain.functions):
        return domain
    _warn(f"cost function ({names[0]}) renamed (total-cost), the name planners use", source)
    return replace(
        domain,
        functions=tuple(
            Function(TOTAL_COST, f.parameters, f.type) if _is_cost_name(f.name) else f
            for f in domain.functions
        ),
        actions=tuple(replace(a, effect=_rename_cost_effect(a.effect)) for a in domain.actions),
    )


def _increases_total_cost(domain: Domain) -> bool:
    return any(
        isinstance(node, Increase) and node.function.name == TOTAL_COST
        for a in domain.actions
        for node, _ in effect_nodes(a.effect)
    )


# --------------------------------------------------------------------------- problem


def check_problem(problem: Problem, domain: Domain | None, source: str = "") -> Problem:
    problem = replace(
        problem,
        numeric_init=tuple((_rename_cost(h), v) for h, v in problem.numeric_init),
        metric=_rename_metric(problem.metric),
    )
    if domain is None:
        return problem
    if problem.domain_name and problem.domain_name != domain.name:
        _warn(
            f"problem names domain {problem.domain_name!r}, checked against {domain.name!r}", source
        )
    hierarchy = domain.type_hierarchy
    for obj in problem.objects:
        for t in obj.types:
            if t not in hierarchy:
                raise PDDLSemanticError(f"unknown type {t!r} of object {obj.name}", source)
    objects = {o.name for o in problem.objects} | {c.name for c in domain.constants}
    predicates: dict[str, Predicate] = {p.name: p for p in domain.predicates}
    for atom in sorted(problem.init, key=str):
        _check_atom(atom, predicates, "init", source)
        for arg in atom.args:
            if arg not in objects:
                raise PDDLSemanticError(f"init: undeclared object {arg!r} in {atom}", source)
    for node, scope in formula_nodes(problem.goal):
        if isinstance(node, Atom):
            _check_atom(node, predicates, "goal", source)
            terms: tuple[str, ...] = node.args
        elif isinstance(node, Equals):
            terms = (node.left, node.right)
        else:
            continue
        for term in terms:
            if is_variable(term) and term not in scope:
                raise PDDLSemanticError(f"goal: variable {term} is not bound", source)
            if not is_variable(term) and term not in objects:
                raise PDDLSemanticError(f"goal: undeclared object {term!r}", source)
    return problem


def _rename_metric(metric: Metric | None) -> Metric | None:
    if metric is None or not isinstance(metric.expression, FunctionTerm):
        return metric
    return Metric(metric.direction, _rename_cost(metric.expression))
