"""Writer and parser are inverse: random formulas, effects, domains and problems round-trip.

The generated models stay inside what the writer can express and the parser reads back
unchanged:

- names come from a small vocabulary with ``-``, ``_`` and digits, never a PDDL keyword
  (the model would take ``Atom("and")``, but ``(and)`` reads back as a conjunction);
- ``either`` types list distinct types (the parser drops repeats);
- cost amounts are integers or multiples of 0.01: the writer prints other floats with
  ``repr``, and a value below 1e-4 comes out as ``1e-05``, which the grammar's NUMBER does
  not accept (reported, not tested here);
- a type has one parent (the writer declares a two-parent type twice, ``c - a c - b``, which
  reads back as two one-parent TypeDefs: the same hierarchy, not the same model);
- whole domains bind every variable (parameters, quantifiers) and declare every constant,
  type and requirement used, so the semantic checks repair nothing.
"""

from __future__ import annotations

import warnings
from functools import cache

from hypothesis import given, settings
from hypothesis import strategies as st

from app.pddl.errors import PDDLWarning
from app.pddl.model import (
    OBJECT,
    Action,
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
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
    Number,
    Or,
    Predicate,
    Problem,
    TypeDef,
    TypedName,
    When,
)
from app.pddl.parser import parse_domain, parse_effect, parse_formula, parse_problem
from app.pddl.writer import effect, formula, write_domain, write_problem

# --------------------------------------------------------------------------- vocabulary

PREDICATES = {"p": 0, "q1": 1, "on-top": 2, "at_x": 3}
CONSTANTS = ("a", "b-2", "c_3")
VARIABLES = ("?x", "?y", "?z-1", "?w_2")
TYPES = ("block", "table-t", "t_3")  # declared in every generated domain, besides object
OBJECTS = ("o1", "o-2", "o_3")  # problem objects
TOTAL_COST = FunctionTerm("total-cost")
MAX_DEPTH = 4

round_trip_settings = settings(max_examples=150, derandomize=True, database=None, deadline=None)


def type_specs() -> st.SearchStrategy[tuple[str, ...]]:
    """One type, or an ``either`` of distinct types."""
    every = (OBJECT, *TYPES)
    return st.one_of(
        st.sampled_from(every).map(lambda t: (t,)),
        st.lists(st.sampled_from(every), min_size=2, max_size=3, unique=True).map(tuple),
    )


def typed_variables(
    min_size: int = 1, max_size: int = 3
) -> st.SearchStrategy[tuple[TypedName, ...]]:
    names = st.lists(st.sampled_from(VARIABLES), min_size=min_size, max_size=max_size, unique=True)
    return names.flatmap(
        lambda ns: st.tuples(*(type_specs() for _ in ns)).map(
            lambda ts: tuple(TypedName(n, t) for n, t in zip(ns, ts, strict=True))
        )
    )


def bound(scope: frozenset[str], variables: tuple[TypedName, ...]) -> frozenset[str]:
    return scope | {v.name for v in variables}


def terms(scope: frozenset[str]) -> st.SearchStrategy[str]:
    """A variable in scope or a constant."""
    return st.sampled_from((*sorted(scope), *CONSTANTS))


@cache
def atoms(scope: frozenset[str]) -> st.SearchStrategy[Atom]:
    def with_args(name: str) -> st.SearchStrategy[Atom]:
        args = st.tuples(*(terms(scope) for _ in range(PREDICATES[name])))
        return args.map(lambda xs: Atom(name, xs))

    return st.sampled_from(sorted(PREDICATES)).flatmap(with_args)


@cache
def formulas(scope: frozenset[str], depth: int = MAX_DEPTH) -> st.SearchStrategy[Formula]:
    """Formulas nested at most ``depth`` deep whose free variables lie in ``scope``."""
    leaves: st.SearchStrategy[Formula] = st.one_of(
        atoms(scope), st.builds(Equals, terms(scope), terms(scope))
    )
    if depth == 0:
        return leaves
    sub = formulas(scope, depth - 1)

    def quantified(kind: type[Exists] | type[Forall]) -> st.SearchStrategy[Formula]:
        return typed_variables().flatmap(
            lambda vs: formulas(bound(scope, vs), depth - 1).map(lambda body: kind(vs, body))
        )

    return st.one_of(
        leaves,
        st.builds(Not, sub),
        st.lists(sub, max_size=3).map(lambda ps: And(tuple(ps))),
        st.lists(sub, max_size=3).map(lambda ps: Or(tuple(ps))),
        st.builds(Imply, sub, sub),
        quantified(Exists),
        quantified(Forall),
    )


def amounts() -> st.SearchStrategy[Number]:
    return st.one_of(
        st.integers(0, 10**9).map(lambda n: Number(float(n))),
        st.integers(0, 10**5).map(lambda n: Number(n / 100)),
    )


@cache
def effects(scope: frozenset[str], depth: int = MAX_DEPTH) -> st.SearchStrategy[Effect]:
    """Effects nested at most ``depth`` deep over the variables in ``scope``."""
    leaves: st.SearchStrategy[Effect] = st.one_of(
        atoms(scope).map(Add),
        atoms(scope).map(Delete),
        amounts().map(lambda n: Increase(TOTAL_COST, n)),
    )
    if depth == 0:
        return leaves
    sub = effects(scope, depth - 1)
    return st.one_of(
        leaves,
        st.lists(sub, max_size=3).map(lambda ps: AndEffect(tuple(ps))),
        st.builds(When, formulas(scope, depth - 1), sub),
        typed_variables().flatmap(
            lambda vs: effects(bound(scope, vs), depth - 1).map(lambda e: ForallEffect(vs, e))
        ),
    )


# --------------------------------------------------------------------------- fragments

ANY_VARIABLE = frozenset(VARIABLES)  # fragments may have free variables


@round_trip_settings
@given(formulas(ANY_VARIABLE))
def test_formula_round_trips(f: Formula) -> None:
    text = formula(f)
    assert parse_formula(text) == f, text


@round_trip_settings
@given(effects(ANY_VARIABLE))
def test_effect_round_trips(e: Effect) -> None:
    text = effect(e)
    assert parse_effect(text) == e, text


@round_trip_settings
@given(formulas(ANY_VARIABLE))
def test_formula_text_is_upper_case_insensitive(f: Formula) -> None:
    # PDDL is case-insensitive and the parser lower-cases: upper-cased text reads the same.
    assert parse_formula(formula(f).upper()) == f


# --------------------------------------------------------------------------- whole domains


@st.composite
def type_defs(draw: st.DrawFn) -> tuple[TypeDef, ...]:
    """TYPES as a forest: each type's parent is object or a type declared before it."""
    out: list[TypeDef] = []
    for i, name in enumerate(TYPES):
        out.append(TypeDef(name, (draw(st.sampled_from((OBJECT, *TYPES[:i]))),)))
    return tuple(out)


def parameter_names(arity: int) -> tuple[str, ...]:
    return tuple(f"?p{i}" for i in range(arity))


@st.composite
def predicate_defs(draw: st.DrawFn) -> tuple[Predicate, ...]:
    return tuple(
        Predicate(name, tuple(TypedName(v, draw(type_specs())) for v in parameter_names(arity)))
        for name, arity in PREDICATES.items()
    )


@st.composite
def actions(draw: st.DrawFn, name: str) -> Action:
    parameters = draw(typed_variables(min_size=0, max_size=3))
    scope = frozenset(p.name for p in parameters)
    depth = draw(st.integers(0, 3))
    return Action(name, parameters, draw(formulas(scope, depth)), draw(effects(scope, depth)))


@st.composite
def domains(draw: st.DrawFn) -> Domain:
    action_names = st.sampled_from(("move", "pick-up", "drop_2"))
    names = draw(st.lists(action_names, min_size=1, max_size=2, unique=True))
    return Domain(
        name=draw(st.sampled_from(("dom", "my-domain", "d_1"))),
        requirements=(":adl", ":action-costs"),
        types=draw(type_defs()),
        constants=tuple(TypedName(c, draw(type_specs())) for c in CONSTANTS),
        predicates=draw(predicate_defs()),
        functions=(Function("total-cost"),),
        actions=tuple(draw(actions(n)) for n in names),
    )


def parse_strictly(text: str) -> Domain:
    # A repair (inferred requirement, declared constant ...) would change the model.
    with warnings.catch_warnings():
        warnings.simplefilter("error", PDDLWarning)
        return parse_domain(text)


@settings(max_examples=60, derandomize=True, database=None, deadline=None)
@given(domains())
def test_domain_round_trips(domain: Domain) -> None:
    text = write_domain(domain)
    assert parse_strictly(text) == domain, text


# --------------------------------------------------------------------------- whole problems


@st.composite
def problems(draw: st.DrawFn) -> tuple[Domain, Problem]:
    domain = draw(domains())
    objects = tuple(TypedName(o, draw(type_specs())) for o in OBJECTS)
    names = (*OBJECTS, *CONSTANTS)
    init = set()
    for predicate, arity in PREDICATES.items():
        args = st.tuples(*(st.sampled_from(names) for _ in range(arity)))
        init |= {Atom(predicate, xs) for xs in draw(st.lists(args, max_size=4))}
    costs = draw(st.booleans())
    problem = Problem(
        name=draw(st.sampled_from(("prob", "p-01", "p_2"))),
        domain_name=domain.name,
        objects=objects,
        init=frozenset(init),
        # A goal has no free variables; its constants are domain constants.
        goal=draw(formulas(frozenset(), draw(st.integers(0, 3)))),
        numeric_init=((TOTAL_COST, 0.0),) if costs else (),
        metric=Metric("minimize", TOTAL_COST) if costs else None,
    )
    return domain, problem


@settings(max_examples=60, derandomize=True, database=None, deadline=None)
@given(problems())
def test_problem_round_trips(task: tuple[Domain, Problem]) -> None:
    domain, problem = task
    text = write_problem(problem)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PDDLWarning)
        assert parse_problem(text, domain) == problem, text
