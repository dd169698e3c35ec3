"""What the skeleton's names say about an action never seen to work, as an LLM would read
them: ``CleanObject`` likely needs something ``cleanable`` and makes it ``isClean``;
``calibrate`` makes ``calibrated``; ``communicate_soil_data`` makes ``communicated_soil_data``.

Two readings, both from a predicate named after the action's verb:

- a *capability*, ``<verb>able`` (``sliceable``, ``openable``): a likely precondition;
- a *result*, ``is<verb>``, ``<verb>ed``, ``<verb>d``, ``<verb>ing`` or the verb itself
  (``isclean``, ``opened``, ``boarded``, ``lifting``, barman's ``clean``): a likely add effect.

A result English makes irregularly is read too (``isHot`` for ``HeatObject``; see
IRREGULAR_RESULTS), and so are compass words (``direction``: up and north one way along
one axis, down and south the other), for which way a move's relation runs (guess.py).

The verb is the action name's first word, or where the name is one word (ALFRED's
``cleanobject``), its beginning; a predicate of several words must agree with the action's
other words. Only a predicate whose parameters fit the action's in exactly one way (by
type) is read, so an untyped skeleton, where every parameter fits, yields nothing. These
are guesses: the explorer uses them to choose what to try first, never as evidence.
"""

from __future__ import annotations

import functools
import re

from app.induction.lifting import Literal, fillings
from app.pddl.model import Action, Atom, Domain, Predicate

MIN_VERB = 4  # shorter stems (on, at, in, hot) name too many things by chance
RESULT_ENDINGS = ("ed", "d", "ing")
# Results English does not make by an ending, with the verb that makes them: heating makes
# a thing hot (ALFRED's HeatObject and isHot), as any reader of the names knows.
IRREGULAR_RESULTS = {
    "hot": "heat",
    "cold": "cool",
    "lit": "light",
    "full": "fill",
    "frozen": "freeze",
    "broken": "break",
}

# The directions a grid's names say, as an axis and a way along it: a skeleton may name its
# moves by one set of words and its relations by another (Overcooked's up and left move
# along (north ?c ?d) and (east ?c ?d)).
COMPASS = {
    "up": ("vertical", 1),
    "north": ("vertical", 1),
    "down": ("vertical", -1),
    "south": ("vertical", -1),
    "right": ("horizontal", 1),
    "east": ("horizontal", 1),
    "left": ("horizontal", -1),
    "west": ("horizontal", -1),
}


# Verbs whose actions undo each other, as a reader of the names knows (stack and unstack,
# load and unload are read from the prefix).
OPPOSITE_VERBS = (("pick", "put"), ("open", "close"), ("lift", "drop"), ("attach", "detach"))
UNDOING_PREFIXES = ("un", "dis")
# Words after a verb that turn it the other way (switch_on and switch_off), as compass words
# of two directions do (jack-up and jack-down).
OPPOSITE_PARTICLES = (("on", "off"), ("in", "out"))


def name_words(name: str) -> list[str]:
    return [w for w in re.split(r"[^a-z0-9]+", name.lower()) if w]


def direction(name: str) -> tuple[str, int] | None:
    """The one direction a name says (``up``, ``move-west``, ``east``), else None."""
    said = {COMPASS[w] for w in name_words(name) if w in COMPASS}
    return said.pop() if len(said) == 1 else None


def same_verb(name: str, other: str) -> bool:
    """Whether two action names begin with the same word and no later words turn one the
    other way: kinds of one action (``serve_sandwich`` and ``serve_sandwich_no_gluten``,
    ``load-truck`` and ``load-airplane``), not one the other's undoing (``switch_on`` and
    ``switch_off``, ``jack-up`` and ``jack-down``)."""
    words, others = name_words(name), name_words(other)
    if not words or not others or words[0] != others[0]:
        return False
    if any({x, y} <= set(words) ^ set(others) for x, y in OPPOSITE_PARTICLES):
        return False
    ways = direction(name), direction(other)
    return None in ways or ways[0] == ways[1]


def undoes(name: str, other: str) -> bool:
    """Whether the names say the two actions undo each other: one verb is the other's with
    an undoing prefix (``unstack``, ``unload-truck``), or the verbs are opposites
    (``pickup`` and ``putdown``, ``PickupObject`` and ``PutObject``); the other words alike."""
    words, others = name_words(name), name_words(other)
    if not words or not others or words[1:] != others[1:]:
        return False
    a, b = words[0], others[0]
    if any(a == p + b or b == p + a for p in UNDOING_PREFIXES):
        return True
    return any(
        (a.startswith(x) and b.startswith(y)) or (a.startswith(y) and b.startswith(x))
        for x, y in OPPOSITE_VERBS
    )


def _stems(predicate: str) -> tuple[str | None, set[str]]:
    """The verb a capability predicate names, and the verbs a result predicate may name
    (a predicate's first word only)."""
    words = name_words(predicate)
    head = words[0] if words else ""
    capability = head[: -len("able")] if head.endswith("able") else None
    results = {head}
    if head.startswith("is") and len(head) > 2:
        results.add(head[2:])
    for word in list(results):
        for ending in RESULT_ENDINGS:
            if word.endswith(ending):
                results.add(word[: -len(ending)])
        if word in IRREGULAR_RESULTS:
            results.add(IRREGULAR_RESULTS[word])
    return capability, results


def _names_verb(action: Action, predicate: Predicate, stem: str | None) -> bool:
    if stem is None or len(stem) < MIN_VERB:
        return False
    words, own = name_words(action.name), name_words(predicate.name)
    if not words or not own:
        return False
    if len(own) > 1:
        return words[0] == stem and words[1:] == own[1:]
    return words[0] == stem if len(words) > 1 else words[0].startswith(stem)


def _fits(domain: Domain, action: Action, predicate: Predicate) -> list[tuple[int, ...]]:
    """Each way the predicate's parameter types fit the action's (parameter positions)."""
    if not predicate.parameters:
        return []
    index = {p.name: i for i, p in enumerate(action.parameters)}
    found = fillings(predicate, action.parameters, domain.type_hierarchy)
    return [tuple(index[name] for name in combo) for combo in found]


def _named(domain: Domain, action: Action, *, capability: bool) -> list[Predicate]:
    """The skeleton's predicates named as the action's capabilities, or as its results."""
    out = []
    for predicate in domain.predicates:
        if predicate.name == action.name and len(predicate.parameters) > 1:
            continue  # floortile's (down ?x ?y) for down: the relation it needs, no result
        able, verbs = _stems(predicate.name)
        is_capability = _names_verb(action, predicate, able)
        if capability:
            named = is_capability
        else:
            named = not is_capability and any(_names_verb(action, predicate, v) for v in verbs)
        if named:
            out.append(predicate)
    return out


@functools.lru_cache(maxsize=512)
def named_capabilities(domain: Domain, action: Action) -> frozenset[Literal]:
    """The capabilities, as positive precondition literals, where the types fit one way
    (an ambiguous fit, as a slice of one of two items, says nothing here)."""
    return frozenset(
        Literal(Atom(predicate, tuple(action.parameters[i].name for i in fit)))
        for predicate, fit in unique_slots(domain, action, capability=True)
    )


def unique_slots(
    domain: Domain, action: Action, *, capability: bool, prefer_declared: bool = False
) -> list[tuple[str, tuple[int, ...]]]:
    """The capability (or result) predicates that fit the action's parameters one way, or
    with ``prefer_declared``, one way with exactly their declared types (ALFRED's
    ``(isClean ?o - object)`` fits every parameter under the root type ``object``, and
    only ``?o`` is declared an ``object``)."""
    fits: dict[str, list[tuple[int, ...]]] = {}
    for predicate, fit in named_slots(domain, action, capability=capability):
        fits.setdefault(predicate, []).append(fit)
    out = []
    for predicate, options in fits.items():
        if prefer_declared and len(options) > 1:
            declared = [p.types for p in domain.predicate(predicate).parameters]
            options = [
                fit
                for fit in options
                if all(action.parameters[i].types == t for i, t in zip(fit, declared, strict=True))
            ]
        if len(options) == 1:
            out.append((predicate, options[0]))
    return out


@functools.lru_cache(maxsize=512)
def result_slots(domain: Domain, action: Action) -> tuple[tuple[str, tuple[int, ...]], ...]:
    """Each result predicate with each way its types fit (the parameter positions it
    reads), to tell which groundings would make a goal atom. An ambiguous fit is kept:
    either of the two items a slice names may be the one sliced."""
    return named_slots(domain, action, capability=False)


@functools.lru_cache(maxsize=512)
def named_slots(
    domain: Domain, action: Action, *, capability: bool
) -> tuple[tuple[str, tuple[int, ...]], ...]:
    """Each capability (or result) predicate with each way its types fit."""
    return tuple(
        (predicate.name, fit)
        for predicate in _named(domain, action, capability=capability)
        for fit in _fits(domain, action, predicate)
    )


@functools.lru_cache(maxsize=64)
def named_predicates(domain: Domain) -> frozenset[str]:
    """The predicates some action's name reads as its capability or its result."""
    return frozenset(
        predicate.name
        for action in domain.actions
        for capability in (True, False)
        for predicate in _named(domain, action, capability=capability)
    )
