"""What kind of object a parameter takes, read from the predicates' own place names.

An untyped skeleton still names things by one convention: nomystery declares
``(at ?v ?n)``, ``(fuel ?n ?a)`` and ``(capacity ?v ?s)``, and its actions take ``?v``,
``?n1``, ``?n2`` and ``?s1``. The objects found in a place named ``?n`` in the observed
state are all locations, so a parameter named ``?n1`` likely takes a location, and the
action likely tests ``(location ?n1)``. This is how a reader of the skeleton knows what a
parameter is without types; without it the explorer of a five-parameter action meets
millions of groundings, a handful of which work.
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence

from app.induction.lifting import Literal, candidate_literals
from app.induction.symbolic.classes import NO_CLASS, ObjectClasses, is_untyped
from app.pddl.grounding import ObjectTable
from app.pddl.model import Action, Atom, Domain

# Names that say nothing of what an object is (blocksworld's (on ?x ?y) over ?x ?y).
PLACEHOLDER_NAMES = frozenset({"x", "y", "z", "w", "o", "obj", "object", "a", "b", "i", "j"})


def stem(name: str) -> str:
    """A name's letters, lower case: ``?n1`` and ``?n`` are one name."""
    return "".join(ch for ch in name.lower() if ch.isalpha())


def place_name(name: str) -> str | None:
    """A parameter's or a place's name as the convention reads it; None for a placeholder
    (``?x``, ``?obj1``), which says nothing."""
    s = stem(name)
    return None if not s or s in PLACEHOLDER_NAMES else s


def signature_named(
    domain: Domain, action: Action, classes: frozenset[str] = frozenset()
) -> frozenset[Literal]:
    """A relation whose every argument is named as the predicate names that place: ``(at
    ?v ?n1)`` in nomystery's drive, where the skeleton declares ``(at ?v ?n)``. A reader
    takes it for the fact the action is about (on the untyped benchmark domains two such
    relations in three are preconditions, against one literal in nine).

    With declared types, only where the types leave a choice: a relation over a
    parameter that shares its type with another (elevators' board takes ``?f ?n1 ?n2``,
    all counts; ``(lift-at ?lift ?f)`` and ``(passengers ?lift ?n1)`` say which is the
    floor, as the skeleton's ``(lift-at ?lift ?floor)`` and ``(passengers ?lift ?n)``
    name them). There an abbreviation names a place too (``?f`` for ``?floor``): the type
    already says what the place holds.

    Without types, nothing else says what a parameter is, so there a name that extends
    the declared one speaks too (``?key`` for ``?k``), and so does a one-place fact that
    is not a class (``classes``, read by their own model): grid's unlock reads ``(holding
    ?key)`` and ``(key-shape ?key ?shape)`` from ``(holding ?k)`` and ``(key-shape ?k
    ?s)``. Over the untyped benchmark domains eight such one-place facts in eleven are
    preconditions, and five such relations in nine. (Before, grid's unlock was tried
    holding nothing in 109 of its 132 failures on seed 1; seed 2 never opened a lock.)

    A relation named after an action is read by that name alone: RTFM's ``up(?from ?to)``
    reads ``(up ?from ?to)`` as its own (``sampler._action_named``), not ``(down ?from
    ?to)``."""
    untyped = is_untyped(domain)
    actions = {stem(a.name) for a in domain.actions}
    declared = {p.name: [place_name(q.name) for q in p.parameters] for p in domain.predicates}
    types = Counter(p.types for p in action.parameters)
    shared = {p.name for p in action.parameters if types[p.types] > 1}
    params = {p.name for p in action.parameters}
    out = set()
    for literal in candidate_literals(domain, action, negative=False, equality=False):
        atom = literal.atom
        names = declared[atom.predicate]  # candidates come from the declared predicates
        if (
            (len(atom.args) >= 2 or (untyped and atom.args and atom.predicate not in classes))
            and stem(atom.predicate) not in actions
            and (untyped or shared.intersection(atom.args))
            and all(
                arg in params
                and _names(place_name(arg), name, abbreviated=not untyped, extended=untyped)
                for arg, name in zip(atom.args, names, strict=True)
            )
        ):
            out.add(literal)
    return frozenset(out)


def _names(
    parameter: str | None, place: str | None, *, abbreviated: bool, extended: bool = False
) -> bool:
    """Whether a parameter's stem names a place: the same name, or (``abbreviated``) its
    start (``?f`` for ``?floor``), or (``extended``) a longer one (``?key`` for ``?k``).
    With types, not a longer name (``?curbsrc`` for ``?curb``): its role is one the place
    does not name, so in parking's ``(at-curb-num ?car ?curb)`` the source and the
    destination curb would both read as the car's. A placeholder (None:
    ``?a``, ``?o``) names nothing, not even the start of ``?agent``."""
    if place is None or not parameter:
        return False
    return (
        parameter == place
        or (abbreviated and place.startswith(parameter))
        or (extended and parameter.startswith(place))
    )


def place_classes(
    domain: Domain, state: Iterable[Atom], classes: ObjectClasses
) -> dict[str, dict[str, str]]:
    """Per action, each parameter's class where the places named as it say one: for every
    predicate place named like the parameter, the classes that every object seen there
    has; the parameter gets the class when those places, together, name exactly one. A
    place with no object seen in it says nothing (``(in ?c ?v)`` before anything is
    loaded), nor does one whose objects share no class (``(at ?v ?n)``'s first place holds
    vehicles and packages)."""
    places: dict[str, list[tuple[str, int]]] = {}
    for predicate in domain.predicates:
        if predicate.name in classes.names:
            continue  # a class's own place is named by habit: zenotravel's (aircraft ?p)
        for i, parameter in enumerate(predicate.parameters):
            name = place_name(parameter.name)
            if name is not None:
                places.setdefault(name, []).append((predicate.name, i))
    occupants: dict[tuple[str, int], set[str]] = {}
    for atom in state:
        for i, arg in enumerate(atom.args):
            occupants.setdefault((atom.predicate, i), set()).add(arg)
    by_name: dict[str, set[str]] = {}
    for name, named_places in places.items():
        named = by_name.setdefault(name, set())
        for place in named_places:
            seen = occupants.get(place)
            if seen:
                named |= frozenset.intersection(*(classes.of.get(obj, frozenset()) for obj in seen))
    out: dict[str, dict[str, str]] = {}
    for action in domain.actions:
        out[action.name] = {}
        for parameter in action.parameters:
            named = by_name.get(place_name(parameter.name) or "", set())
            if len(named) == 1:
                out[action.name][parameter.name] = next(iter(named))
    return out


def twins(action: Action) -> list[list[int]]:
    """The positions of parameters named alike but for digits (``?n1 ?n2``, ``?l1 ?l2``):
    one kind of object, as an author numbers two of a kind."""
    groups: dict[str, list[int]] = {}
    for i, parameter in enumerate(action.parameters):
        name = place_name(parameter.name)
        if name is not None and any(ch.isdigit() for ch in parameter.name):
            groups.setdefault(name, []).append(i)
    return [g for g in groups.values() if len(g) > 1]


KIND_ASSIGNMENTS = 4  # the likeliest class assignments whose groundings are judged


class KindModel:
    """Each parameter's chances of each class (``NO_CLASS``: none), and the groundings
    of the likeliest assignments of classes to parameters: where the classes are right,
    the few groundings that work are among a thousand, not millions."""

    def __init__(
        self,
        classes: ObjectClasses,
        marginals: Sequence[Mapping[str, float]],
        tied: Sequence[Sequence[int]],
        named: Iterable[int] = (),
    ) -> None:
        self.classes = classes
        grouped = {i for g in tied for i in g}
        self.variables = [list(g) for g in tied] + [
            [i] for i in range(len(marginals)) if i not in grouped
        ]
        self.marginals = [marginals[v[0]] for v in self.variables]
        fixed = set(named)
        self.named = [v[0] in fixed for v in self.variables]

    def assignments(self) -> list[tuple[float, tuple[str, ...]]]:
        """The likeliest classes of the parameters, jointly, likeliest first (ties by
        name): a parameter whose name says its class takes it, the others vary. An
        assignment with more parameters of a class than it has objects is left out (two
        fuel levels and a truck among two trucks)."""
        options = [
            [(c, p) for c, p in m.items() if c != NO_CLASS]
            if named
            else sorted(m.items(), key=lambda kv: (-kv[1], kv[0]))[:KIND_ASSIGNMENTS]
            for m, named in zip(self.marginals, self.named, strict=True)
        ]
        scored = []
        for combo in itertools.product(*options):
            needed: dict[str, int] = {}
            for v, (c, _) in zip(self.variables, combo, strict=True):
                if c != NO_CLASS:
                    needed[c] = needed.get(c, 0) + len(v)
            if all(n <= len(self.classes.members[c]) for c, n in needed.items()):
                scored.append((math.prod(p for _, p in combo), tuple(c for c, _ in combo)))
        scored.sort(key=lambda item: (-item[0], item[1]))
        return scored[:KIND_ASSIGNMENTS]

    def object_sets(self, action: Action, table: ObjectTable) -> list[list[frozenset[str]]]:
        """For each of the likeliest assignments, each parameter's objects under it."""
        out = []
        for _, assignment in self.assignments():
            sets: list[frozenset[str]] = [frozenset() for _ in action.parameters]
            for v, c in zip(self.variables, assignment, strict=True):
                for i in v:
                    allowed = table.of_types(action.parameters[i].types)
                    sets[i] = frozenset(
                        o for o in allowed if c == NO_CLASS or o in self.classes.members[c]
                    )
            out.append(sets)
        return out
