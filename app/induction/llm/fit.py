"""Does what the model wrote fit the skeleton? Predicates, arity, objects, action names and
parameters are checked; anything else is an UnusableAnswer naming the mistake (which the
repair round shows the model)."""

from __future__ import annotations

from collections.abc import Collection, Iterable

from app.llm.extract import UnusableAnswer
from app.pddl.model import Action, Atom, Domain, Formula, GroundAction, is_variable
from app.pddl.walk import effect_nodes, formula_nodes


def check_atoms(
    atoms: Iterable[tuple[Atom, frozenset[str]]], domain: Domain, terms: Collection[str], where: str
) -> None:
    arity = {p.name: len(p.parameters) for p in domain.predicates}
    constants = {c.name for c in domain.constants}
    for atom, scope in atoms:
        if atom.predicate not in arity:
            known = ", ".join(sorted(arity))
            raise UnusableAnswer(f"{where}: unknown predicate {atom.predicate!r} (known: {known})")
        if len(atom.args) != arity[atom.predicate]:
            raise UnusableAnswer(
                f"{where}: {atom} has {len(atom.args)} arguments, "
                f"{atom.predicate} takes {arity[atom.predicate]}"
            )
        for term in atom.args:
            if term not in terms and term not in scope and term not in constants:
                kind = "variable" if is_variable(term) else "object"
                raise UnusableAnswer(f"{where}: {atom} uses the unknown {kind} {term!r}")


def formula_atoms(formula: Formula) -> list[tuple[Atom, frozenset[str]]]:
    return [(node, scope) for node, scope in formula_nodes(formula) if isinstance(node, Atom)]


def fit_formula(formula: Formula, domain: Domain, objects: Collection[str], where: str) -> Formula:
    check_atoms(formula_atoms(formula), domain, objects, where)
    return formula


def fit_action(action: Action, skeleton: Domain) -> Action:
    names = [a.name for a in skeleton.actions]
    if action.name not in names:
        raise UnusableAnswer(
            f"no action named {action.name!r}; the domain's are {', '.join(names)}"
        )
    declared = skeleton.action(action.name)
    if len(action.parameters) != len(declared.parameters):
        raise UnusableAnswer(
            f"{action.name} takes {len(declared.parameters)} parameters "
            f"({' '.join(p.name for p in declared.parameters)}), not {len(action.parameters)}"
        )
    params = {p.name for p in action.parameters}
    atoms = formula_atoms(action.precondition)
    atoms += [(n, s) for n, s in effect_nodes(action.effect) if isinstance(n, Atom)]
    check_atoms(atoms, skeleton, params, f"action {action.name}")
    return action


def fit_ground_action(step: GroundAction, skeleton: Domain, objects: Collection[str]) -> None:
    names = {a.name: len(a.parameters) for a in skeleton.actions}
    if step.name not in names:
        raise UnusableAnswer(f"{step}: no action named {step.name!r}")
    if len(step.args) != names[step.name]:
        raise UnusableAnswer(f"{step}: {step.name} takes {names[step.name]} arguments")
    constants = {c.name for c in skeleton.constants}
    for arg in step.args:
        if arg not in objects and arg not in constants:
            raise UnusableAnswer(f"{step}: unknown object {arg!r}")
