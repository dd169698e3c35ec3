"""The objects of a task and their types: problem objects plus domain constants."""

from __future__ import annotations

from app.pddl.model import (
    OBJECT,
    Domain,
    Problem,
)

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
