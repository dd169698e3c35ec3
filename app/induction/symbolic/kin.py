"""Kin actions: actions that do the same thing to their arguments, so that what one of them
was seen to do teaches the others.

RTFM's ``up``, ``down``, ``left`` and ``right`` differ only in the direction their
precondition reads: stepping onto a helmet puts it on whichever way the agent came. Learned
one by one, each move must step onto a helmet (and meet the dragon) itself before its model
says so; a learner that reads the four as one move learns that from the first. The test is
structural and seen, not named: the same parameter types in the same order, the same
unconditional add effects over them (position for position) and deletes that do not
disagree, learned from each action's own successes. Only effects are pooled; each action
keeps its own preconditions.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from app.induction.lifting import Literal, ground_atom
from app.pddl.model import Action, Add, Atom, Delete, Domain, Effect

__all__ = ["distinctive", "kin_of"]


def kin_of(skeleton: Domain, adds: Mapping[str, tuple[Effect, ...]]) -> dict[str, tuple[str, ...]]:
    """For each action in ``adds`` (those seen to succeed, with their learned effects), the
    other actions whose successes may be read as its own: the same parameter types, the
    same unconditional adds, and unconditional deletes of which one action's are the
    other's or part of them (up has seen a helmet taken from the cell it stepped onto, down
    not yet). Untyped logistics' fly-airplane adds what unload does, ``(at ?x0 ?x2)``, but
    deletes ``(at ?x0 ?x1)`` where unload deletes ``(in ?x0 ?x1)``: no kin. Actions with no
    unconditional add effect have no kin: nothing they were seen to do ties them to another."""
    shape: dict[str, tuple[tuple[tuple[str, ...], ...], frozenset[Atom], frozenset[Atom]]] = {}
    for name, effects in adds.items():
        action = skeleton.action(name)
        made = _positional(action, effects, Add)
        if made:
            types = tuple(p.types for p in action.parameters)
            shape[name] = (types, made, _positional(action, effects, Delete))
    kin: dict[str, tuple[str, ...]] = {}
    for name in sorted(shape):
        if name in kin:
            continue
        # The connected group, kept only where every two members are alike (deletes {},
        # {p} and {q} make none): every member then reads the same group.
        group, frontier = {name}, [name]
        while frontier:
            a = frontier.pop()
            for b in shape:
                if b not in group and _alike(shape[a], shape[b]):
                    group.add(b)
                    frontier.append(b)
        whole = all(_alike(shape[a], shape[b]) for a in group for b in group)
        for member in group:
            kin[member] = tuple(sorted(group - {member})) if whole else ()
    return kin


def _alike(
    a: tuple[tuple[tuple[str, ...], ...], frozenset[Atom], frozenset[Atom]],
    b: tuple[tuple[tuple[str, ...], ...], frozenset[Atom], frozenset[Atom]],
) -> bool:
    return a[:2] == b[:2] and (a[2] <= b[2] or b[2] <= a[2])


def distinctive(
    skeleton: Domain, name: str, evidence: Mapping[str, tuple[Sequence[Literal], Sequence[Literal]]]
) -> frozenset[Literal]:
    """The literals, over ``name``'s parameters and in both polarities, that one member of
    the kin group holds before every success and another was seen without (``evidence``:
    each member's kept and ruled-out precondition literals): what tells the kin apart (up's
    ``(up ?from ?to)``, false before every success of down), and so no condition of an
    effect they share. A literal one member merely has not yet seen false stays usable."""
    kept, ruled_out = set(), set()
    for n, (holds, seen_false) in evidence.items():
        names = _positions(skeleton.action(n))
        kept |= {_renamed(lit, names) for lit in holds}
        ruled_out |= {_renamed(lit, names) for lit in seen_false}
    back = {v: k for k, v in _positions(skeleton.action(name)).items()}
    found = {_renamed(lit, back) for lit in kept & ruled_out}
    return frozenset(found | {lit.negated() for lit in found})


def _positions(action: Action) -> dict[str, str]:
    return {p.name: f"?x{i}" for i, p in enumerate(action.parameters)}


def _renamed(literal: Literal, names: Mapping[str, str]) -> Literal:
    return Literal(ground_atom(literal.atom, names), literal.positive, literal.equality)


def _positional(
    action: Action, effects: tuple[Effect, ...], kind: type[Add | Delete]
) -> frozenset[Atom]:
    """The unconditional adds (or deletes), each parameter renamed by its position."""
    names = _positions(action)
    return frozenset(ground_atom(e.atom, names) for e in effects if isinstance(e, kind))
