"""Does what the model wrote fit the skeleton? Predicates, arity, objects, action names and
parameters are checked; anything else is an UnusableAnswer naming the mistake (which the
repair round shows the model)."""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping

from app.llm.extract import UnusableAnswer
from app.pddl.model import Action, Atom, Domain, Formula, GroundAction, is_variable
from app.pddl.walk import effect_nodes, formula_nodes


def check_atoms(
    atoms: Iterable[tuple[Atom, frozenset[str]]],
    domain: Domain,
    terms: Mapping[str, tuple[str, ...]] | Collection[str],
    where: str,
) -> None:
    """Predicates known, arity right, every term known; and where a term's type is known
    (``terms`` as a mapping, or a constant), of a type the predicate's slot accepts."""
    arity = {p.name: len(p.parameters) for p in domain.predicates}
    slots = {p.name: p.parameters for p in domain.predicates}
    constants = {c.name: c.types for c in domain.constants}
    typed = terms if isinstance(terms, Mapping) else {}
    hierarchy = domain.type_hierarchy
    for atom, scope in atoms:
        if atom.predicate not in arity:
            known = ", ".join(sorted(arity))
            raise UnusableAnswer(f"{where}: unknown predicate {atom.predicate!r} (known: {known})")
        if len(atom.args) != arity[atom.predicate]:
            raise UnusableAnswer(
                f"{where}: {atom} has {len(atom.args)} arguments, "
                f"{atom.predicate} takes {arity[atom.predicate]}"
            )
        for slot, term in zip(slots[atom.predicate], atom.args, strict=True):
            if term not in terms and term not in scope and term not in constants:
                kind = "variable" if is_variable(term) else "object"
                raise UnusableAnswer(f"{where}: {atom} uses the unknown {kind} {term!r}")
            types = typed.get(term) or (constants.get(term) if term not in scope else None)
            if types and not hierarchy.matches(types, slot.types):
                raise UnusableAnswer(
                    f"{where}: {atom}: {term} is a {' or '.join(types)}, but {atom.predicate} "
                    f"takes a {' or '.join(slot.types)} there"
                )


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
    for number, (mine, theirs) in enumerate(
        zip(action.parameters, declared.parameters, strict=True), 1
    ):
        if set(mine.types) != set(theirs.types):
            raise UnusableAnswer(
                f"{action.name}: parameter {number} ({mine.name}) is typed "
                f"{' or '.join(mine.types)}; the domain says {' or '.join(theirs.types)}"
            )
    params = {p.name: p.types for p in action.parameters}
    atoms = formula_atoms(action.precondition)
    atoms += [(n, s) for n, s in effect_nodes(action.effect) if isinstance(n, Atom)]
    check_atoms(atoms, skeleton, params, f"action {action.name}")
    return action


def fit_ground_action(
    step: GroundAction, skeleton: Domain, objects: Mapping[str, tuple[str, ...]]
) -> None:
    actions = {a.name: a for a in skeleton.actions}
    if step.name not in actions:
        raise UnusableAnswer(f"{step}: no action named {step.name!r}")
    parameters = actions[step.name].parameters
    if len(step.args) != len(parameters):
        raise UnusableAnswer(f"{step}: {step.name} takes {len(parameters)} arguments")
    known = {**objects, **{c.name: c.types for c in skeleton.constants}}
    hierarchy = skeleton.type_hierarchy
    for arg, parameter in zip(step.args, parameters, strict=True):
        if arg not in known:
            raise UnusableAnswer(f"{step}: unknown object {arg!r}")
        if not hierarchy.matches(known[arg], parameter.types):
            raise UnusableAnswer(
                f"{step}: {arg} is a {' or '.join(known[arg])}, {step.name} takes a "
                f"{' or '.join(parameter.types)} there"
            )
