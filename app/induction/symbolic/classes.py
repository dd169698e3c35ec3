"""Object classes of an untyped skeleton, and which class each parameter of an untried action
likely needs.

In an untyped domain the types are unary predicates that never change, as ``(truck ?x)``,
``(hoist ?x)``, ``(place ?x)``, and nearly every parameter is tested by one of them. Read as
independent literals, these tests favour the objects of the most classes (a crate is also a
surface), and a failure, which any of forty false literals may explain, barely moves the
belief. Read as one class (or none) per parameter, a failed grounding lowers its objects'
classes in those places together, and the explorer turns to other kinds of object.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from app.induction.evidence import Transition
from app.pddl.model import OBJECT, Action, Domain, Problem

NO_CLASS = ""  # the parameter is tested by no class
REST_HELD = 0.5  # the chance the rest of a precondition held at a failure whose classes did
DOUBTFUL = 0.8  # the chance a doubtful failure (hidden atoms, repeated objects) was one
SWEEPS = 3  # mean-field passes: each parameter's classes given the others'
MIN_CLASS_PRIOR, MAX_CLASS_PRIOR = 0.02, 0.9


@dataclass(frozen=True)
class ObjectClasses:
    names: frozenset[str]  # the class predicates
    of: Mapping[str, frozenset[str]]  # each object's classes
    members: Mapping[str, frozenset[str]]  # each class's objects


def is_untyped(skeleton: Domain) -> bool:
    """Whether the skeleton declares no type but ``object``: then names and unary facts are
    all that says what an object is."""
    return all(t.name == OBJECT for t in skeleton.types)


def object_classes(
    skeleton: Domain, problem: Problem, transitions: Sequence[Transition]
) -> ObjectClasses | None:
    """The unary predicates never seen to change that hold of some objects but not all, in
    a skeleton that declares no types; None in a typed one (its types say it already)."""
    if not is_untyped(skeleton):
        return None
    unary = {p.name for p in skeleton.predicates if len(p.parameters) == 1}
    changed = {a.predicate for t in transitions for a in t.shown_changes}
    members: dict[str, set[str]] = {}
    for atom in problem.init:
        if atom.predicate in unary and atom.predicate not in changed:
            members.setdefault(atom.predicate, set()).add(atom.args[0])
    everything = len({o.name for o in problem.objects} | {c.name for c in skeleton.constants})
    names = frozenset(c for c, m in members.items() if len(m) < everything)
    if not names:
        return None
    of: dict[str, set[str]] = {}
    for c in names:
        for obj in members[c]:
            of.setdefault(obj, set()).add(c)
    return ObjectClasses(
        names,
        {obj: frozenset(cs) for obj, cs in of.items()},
        {c: frozenset(members[c]) for c in names},
    )


def class_marginals(
    action: Action,
    classes: ObjectClasses,
    failures: Sequence[Transition],
    doubtful: Sequence[Transition] = (),
    named: Mapping[int, dict[str, float]] | None = None,
    tied: Sequence[Sequence[int]] = (),
    rest_held: Callable[[Transition], float] | None = None,
) -> list[dict[str, float]]:
    """For each parameter, the chance that its test is each class (or ``NO_CLASS``), given
    the action's failures: a failure says that not all tests held with the rest, so each
    class its objects had loses by the chance the rest held (the other parameters' tests
    and the other literals). A ``doubtful`` failure, which may have been a success that
    showed nothing, counts for less. Every class (and none) starts alike: this is for
    parameters whose names say nothing. ``named``: the marginals of the parameters (by
    position) whose names say their class, held as they are: a failure whose named
    classes held says more of the others'. ``tied``: groups of parameters of one class
    (nomystery's ?l1 and ?l2), read as one."""
    options = (*sorted(classes.names), NO_CLASS)
    named = named or {}
    grouped = {i for group in tied for i in group}
    variables = [list(g) for g in tied] + [
        [i] for i in range(len(action.parameters)) if i not in grouped
    ]
    rest_of = rest_held or (lambda _: REST_HELD)
    signatures = Counter(
        (tuple(classes.of.get(a, frozenset()) for a in f.action.args), weight * rest_of(f))
        for group, weight in ((failures, 1.0), (doubtful, DOUBTFUL))
        for f in group
    )
    uniform = {c: 1 / len(options) for c in options}
    marginals = [named.get(v[0]) or uniform for v in variables]
    for _ in range(SWEEPS if signatures else 0):
        shared = {
            sig: [frozenset.intersection(*(sig[i] for i in v)) for v in variables]
            for sig, _ in signatures
        }
        held = {
            sig: [
                m[NO_CLASS] + sum(m.get(c, 0.0) for c in common)
                for m, common in zip(marginals, shared[sig], strict=True)
            ]
            for sig, _ in signatures
        }
        updated = []
        for k, v in enumerate(variables):
            if v[0] in named:
                updated.append(marginals[k])
                continue
            log_weights = dict.fromkeys(options, 0.0)
            for (sig, weight), count in signatures.items():
                rest = math.prod(h for j, h in enumerate(held[sig]) if j != k)
                loss = count * math.log1p(-weight * rest)
                for c in (*shared[sig][k], NO_CLASS):
                    log_weights[c] += loss
            updated.append(_normalised(log_weights))
        marginals = updated
    out: list[dict[str, float]] = [{} for _ in action.parameters]
    for v, m in zip(variables, marginals, strict=True):
        for i in v:
            out[i] = m
    return out


def _normalised(log_weights: Mapping[str, float]) -> dict[str, float]:
    top = max(log_weights.values())
    exp = {c: math.exp(v - top) for c, v in log_weights.items()}
    total = sum(exp.values())
    return {c: v / total for c, v in exp.items()}
