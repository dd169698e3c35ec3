"""Conditions with a witness: an effect that happens when *some* object stands in the right
relation, which no condition over the action's own terms can say.

RTFM's win is the example: stepping onto the dragon sets ``(won)`` when the helmet worn
beats it, and the helmet is no parameter of the move. Seen once won and once lost, no
literal over the move's cells and the dragon tells the two apart; "some ?h is worn and
beats the dragon" does. PDDL says it as ``(forall (?h) (when (and (wearing ?h) (beats ?h
g) ...) (won)))``: the effect fires when some object satisfies the condition.

The search is the greedy set cover of the plain condition, over witness sets: each case
keeps the objects for which every chosen literal holds; a positive case must keep one, a
negative case is excluded once it keeps none.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from app.induction.evidence import Transition
from app.induction.lifting import Literal, lifted_atoms, literal_value, literals_of
from app.pddl.model import Domain, TypedName

__all__ = ["MAX_WORK", "witnessed_condition"]

# Literal evaluations one search may make over all types (literals x cases x objects, per
# type): it runs on every proposal, so a large task skips it rather than slow every step.
MAX_WORK = 200_000

Case = tuple[Transition, dict[str, str]]


def witnessed_condition(
    domain: Domain,
    terms: tuple[TypedName, ...],
    qvar: str,
    positive: Sequence[Case],
    negative: Sequence[Case],
    objects: Mapping[str, tuple[str, ...]],
    *,
    negated: bool = False,
    avoid: frozenset[Literal] = frozenset(),
) -> tuple[TypedName, list[Literal]] | None:
    """The quantified variable and a condition that holds for some object before every
    positive case and for none before any negative one, using that variable; ``None``
    when no type's objects give one. ``negated``: negative literals may be used;
    ``avoid``: literals the condition may not use."""
    plain = [
        lit
        for lit in literals_of(lifted_atoms(domain, terms), negative=negated)
        if lit not in avoid
    ]
    budget = MAX_WORK
    for qtype in sorted(objects):
        pool = objects[qtype]
        var = TypedName(qvar, (qtype,))
        named = literals_of(
            lifted_atoms(domain, (*terms, var), must_use=frozenset({qvar})), negative=negated
        )
        literals = plain + named
        if not pool or not named:
            continue
        work = len(literals) * (len(positive) + len(negative)) * len(pool)
        if work > budget:
            continue
        budget -= work
        chosen = _cover(literals, qvar, positive, negative, pool)
        if chosen is not None and any(lit in named for lit in chosen):
            return var, chosen
    return None


def _cover(
    literals: list[Literal],
    qvar: str,
    positive: Sequence[Case],
    negative: Sequence[Case],
    pool: tuple[str, ...],
) -> list[Literal] | None:
    def witnesses(lit: Literal, case: Case, arguments: bool) -> frozenset[str]:
        t, b = case
        return frozenset(
            o
            for o in pool
            if (arguments or o not in t.action.args)
            and literal_value(lit, {**b, qvar: o}, t.before.true_atoms, t.before.hidden)
            is not False
        )

    # Each case's witnesses per literal, computed once for all rounds. A positive case needs
    # one that is no argument of the call (one that is would only restate a literal over a
    # parameter: the cell the agent came from, to say which way it moved); a negative case
    # must keep none, arguments included, as the universal effect ranges over every object.
    pos_sets = {lit: [witnesses(lit, c, False) for c in positive] for lit in literals}
    neg_sets = {lit: [witnesses(lit, c, True) for c in negative] for lit in literals}
    everyone = frozenset(pool)
    kept_pos = [everyone for _ in positive]
    kept_neg = [everyone for _ in negative]
    chosen: list[Literal] = []
    while any(kept_neg):
        best: tuple[tuple[int, int], Literal, list[frozenset[str]], list[frozenset[str]]] | None
        best = None
        left = sum(len(w) for w in kept_neg)
        for lit in literals:
            if lit in chosen:
                continue
            pos = [w & x for w, x in zip(kept_pos, pos_sets[lit], strict=True)]
            if not all(pos):
                continue  # a positive case would lose its last witness
            neg = [w & x for w, x in zip(kept_neg, neg_sets[lit], strict=True)]
            remaining = sum(len(w) for w in neg)
            if remaining == left:
                continue  # excludes no witness of any negative case
            key = (sum(1 for w in neg if not w), -remaining)
            if best is None or key > best[0]:
                best = (key, lit, pos, neg)
        if best is None:
            return None
        _, lit, kept_pos, kept_neg = best
        chosen.append(lit)
    return chosen
