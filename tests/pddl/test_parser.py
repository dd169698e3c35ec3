"""Parser and writer: the benchmark files, tolerance, fragments and clear errors."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import pytest

from app.pddl.errors import PDDLSemanticError, PDDLSyntaxError, PDDLWarning
from app.pddl.model import (
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    Equals,
    Exists,
    Forall,
    ForallEffect,
    FunctionTerm,
    GroundAction,
    Imply,
    Increase,
    Not,
    Number,
    Or,
    TypedName,
    When,
)
from app.pddl.parser import (
    parse_action,
    parse_domain,
    parse_effect,
    parse_formula,
    parse_literals,
    parse_plan,
    parse_problem,
)
from app.pddl.writer import effect as effect_text
from app.pddl.writer import write_domain, write_plan, write_problem
from tests.conftest import benchmark_domains, benchmark_problems

DOMAIN_FILES = [d / "domain.pddl" for d in benchmark_domains()] + sorted(
    d / "strict" / "domain.pddl" for d in benchmark_domains() if (d / "strict").is_dir()
)


def _quiet_domain(path: Path):  # type: ignore[no-untyped-def]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PDDLWarning)
        return parse_domain(path.read_text(), source=str(path))


@pytest.mark.parametrize("path", DOMAIN_FILES, ids=lambda p: str(p.relative_to(p.parents[2])))
def test_every_benchmark_domain_round_trips(path: Path) -> None:
    domain = _quiet_domain(path)
    assert domain.actions
    assert parse_domain(write_domain(domain)) == domain


@pytest.mark.parametrize(
    ("domain_path", "problem_path"),
    benchmark_problems(),
    ids=lambda p: f"{p.parent.name}/{p.name}",
)
def test_every_benchmark_problem_round_trips(domain_path: Path, problem_path: Path) -> None:
    domain = _quiet_domain(domain_path)
    problem = parse_problem(problem_path.read_text(), domain, source=str(problem_path))
    assert problem.init and problem.objects
    assert parse_problem(write_problem(problem), domain) == problem
    # Written against its domain (constants left out), it still parses to the same init/goal.
    again = parse_problem(write_problem(problem, domain), domain)
    assert (again.init, again.goal) == (problem.init, problem.goal)


BLOCKS = """
(define (domain BLOCKS)
  (:requirements :strips)
  (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
  (:action pick-up
     :parameters (?x)
     :precondition (and (clear ?x) (ontable ?x) (handempty))
     :effect (and (not (ontable ?x)) (not (clear ?x)) (not (handempty)) (holding ?x))))
"""


def test_keywords_and_names_are_case_insensitive() -> None:
    text = BLOCKS.replace("define", "DEFINE").replace(":action", ":ACTION").replace("and", "AND")
    text = text.replace("(clear ?x) (ontable", "(CLEAR ?X) (OnTable").replace("(?x)", "(?X)")
    domain = parse_domain(text)
    assert domain == parse_domain(BLOCKS)
    assert domain.name == "blocks"
    assert domain.action("pick-up").precondition == And(
        (Atom("clear", ("?x",)), Atom("ontable", ("?x",)), Atom("handempty"))
    )


def test_types_either_two_parents_and_object() -> None:
    text = """
    (define (domain d) (:requirements :typing)
      (:types object place - object area - object area crate - surface surface)
      (:predicates (in ?x - (either area crate) ?p - place))
      (:action a :parameters (?x - (either area crate) ?p - place)
        :precondition (in ?x ?p) :effect (not (in ?x ?p))))
    """
    domain = parse_domain(text)
    hierarchy = domain.type_hierarchy
    assert hierarchy.is_subtype("area", "surface")
    assert hierarchy.is_subtype("area", "object")
    assert not hierarchy.is_subtype("place", "surface")
    assert domain.predicate("in").parameters[0] == TypedName("?x", ("area", "crate"))
    assert all(t.name != "object" for t in domain.types)
    assert parse_domain(write_domain(domain)) == domain


def test_undeclared_constants_are_declared_with_a_warning() -> None:
    text = """
    (define (domain tyre) (:requirements :typing) (:types tool hub)
      (:predicates (have ?t - tool) (loose ?h - hub))
      (:action undo :parameters (?h - hub)
        :precondition (have wrench) :effect (loose ?h)))
    """
    with pytest.warns(PDDLWarning, match="wrench"):
        domain = parse_domain(text)
    assert TypedName("wrench", ("tool",)) in domain.constants
    problem = parse_problem(
        "(define (problem p) (:domain tyre) (:objects wrench - tool h1 - hub)"
        " (:init (have wrench)) (:goal (loose h1)))",
        domain,
    )
    # Written for Fast Downward, the object that is now a domain constant is left out.
    assert "wrench" not in write_problem(problem, domain).split("(:objects")[1].split(")")[0]


def test_missing_requirements_are_inferred_with_a_warning() -> None:
    text = """
    (define (domain d) (:requirements :strips)
      (:predicates (p ?x) (q ?x))
      (:action a :parameters (?x)
        :precondition (and (not (p ?x)) (or (q ?x) (exists (?y) (p ?y))))
        :effect (forall (?z) (when (p ?z) (not (q ?z))))))
    """
    with pytest.warns(PDDLWarning, match="inferred"):
        domain = parse_domain(text)
    assert domain.requirements == (
        ":strips",
        ":negative-preconditions",
        ":disjunctive-preconditions",
        ":existential-preconditions",
        ":conditional-effects",
    )


def test_adl_covers_its_parts_without_warning() -> None:
    text = BLOCKS.replace(":strips", ":adl").replace(
        "(clear ?x) (ontable", "(not (clear ?x)) (ontable"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", PDDLWarning)
        domain = parse_domain(text)
    assert domain.requirements == (":adl",)


def test_totalcost_style_function_is_renamed() -> None:
    text = """
    (define (domain d) (:requirements :adl)
      (:predicates (at ?l))
      (:functions (distance ?a ?b) (totalCost))
      (:action go :parameters (?a ?b) :precondition (at ?a)
        :effect (and (at ?b) (not (at ?a)) (increase (totalCost) (distance ?a ?b)))))
    """
    with pytest.warns(PDDLWarning) as caught:
        domain = parse_domain(text)
    messages = [str(w.message) for w in caught]
    assert any("renamed (total-cost)" in m for m in messages)
    assert any(":action-costs" in m and "inferred" in m for m in messages)
    assert [f.name for f in domain.functions] == ["distance", "total-cost"]
    effect = domain.action("go").effect
    assert isinstance(effect, AndEffect)
    assert effect.parts[2] == Increase(
        FunctionTerm("total-cost"), FunctionTerm("distance", ("?a", "?b"))
    )
    problem = parse_problem(
        "(define (problem p) (:domain d) (:objects x y) (:init (at x) (= (totalCost) 0)"
        " (= (distance x y) 3)) (:goal (at y)) (:metric minimize (totalCost)))",
        domain,
    )
    assert problem.numeric_init[0] == (FunctionTerm("total-cost"), 0.0)
    assert problem.metric is not None and problem.metric.expression == FunctionTerm("total-cost")


def test_fragments() -> None:
    assert parse_formula("(and (on ?x ?y) (not (= ?x ?y)) (imply (p) (q)))") == And(
        (Atom("on", ("?x", "?y")), Not(Equals("?x", "?y")), Imply(Atom("p"), Atom("q")))
    )
    assert parse_formula("(forall (?b - block) (or (clear ?b) (exists (?c) (on ?c ?b))))") == (
        Forall(
            (TypedName("?b", ("block",)),),
            Or((Atom("clear", ("?b",)), Exists((TypedName("?c"),), Atom("on", ("?c", "?b"))))),
        )
    )
    assert parse_effect("(and (holding ?x) (not (clear ?x)) (when (p) (q)))") == AndEffect(
        (
            Add(Atom("holding", ("?x",))),
            Delete(Atom("clear", ("?x",))),
            When(Atom("p"), Add(Atom("q"))),
        )
    )
    assert parse_effect("(forall (?z) (increase (total-cost) 2))") == ForallEffect(
        (TypedName("?z"),), Increase(FunctionTerm("total-cost"), Number(2.0))
    )
    action = parse_action("(:action put-down :parameters (?x) :effect (ontable ?x))")
    assert action.name == "put-down" and action.precondition == And(())
    assert parse_literals("(on a b) (not (clear a)) (= a a)") == (
        Atom("on", ("a", "b")),
        Not(Atom("clear", ("a",))),
        Equals("a", "a"),
    )


def test_plan_files() -> None:
    plan = parse_plan("(UNSTACK b c)\n; a comment\n(put-down b)\n; cost = 2 (unit cost)\n")
    assert plan.steps == (GroundAction("unstack", ("b", "c")), GroundAction("put-down", ("b",)))
    assert parse_plan(write_plan(plan)) == plan
    assert len(parse_plan("")) == 0


def test_syntax_error_names_line_column_and_text() -> None:
    text = (
        "(define (domain d)\n  (:predicates (p ?x))\n"
        "  (:action a :parameters (?x) :effect (p ?x)))\n)"
    )
    with pytest.raises(PDDLSyntaxError) as info:
        parse_domain(text, source="d.pddl")
    err = info.value
    assert (err.line, err.column) == (4, 1)
    assert "d.pddl:4:1" in str(err) and "end of input" in str(err)


def test_syntax_error_for_bad_token() -> None:
    with pytest.raises(PDDLSyntaxError) as info:
        parse_domain("(define (domain d)\n  (:predicates (p ?x))\n  (:action a :parameters ?x))")
    err = info.value
    assert err.line == 3 and err.column == 26
    assert "'?x'" in err.message and "'('" in err.message
    assert "(:action a :parameters ?x))" in err.context


def test_unbalanced_parentheses() -> None:
    with pytest.raises(PDDLSyntaxError, match="unexpected end"):
        parse_formula("(and (on a b)")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("(:action a :parameters (?x) :precondition (nope ?x))", "undeclared predicate 'nope'"),
        ("(:action a :parameters (?x) :precondition (p ?x ?x))", "takes 1 argument"),
        ("(:action a :parameters (?x - thing) :precondition (p ?x))", "unknown type 'thing'"),
        ("(:action a :parameters (?x) :precondition (p ?y))", "variable ?y is not bound"),
        ("(:action a :parameters (?x ?x) :precondition (p ?x))", "parameter name is repeated"),
    ],
)
def test_semantic_errors_name_what_is_wrong(text: str, message: str) -> None:
    domain = f"(define (domain d) (:requirements :typing) (:types t) (:predicates (p ?x)) {text})"
    with pytest.raises(PDDLSemanticError, match=re.escape(message)):
        parse_domain(domain)


@pytest.mark.parametrize(
    ("problem", "message"),
    [
        ("(:objects a - t) (:init (p b)) (:goal (p a))", "undeclared object 'b'"),
        ("(:objects a - u) (:init) (:goal (p a))", "unknown type 'u'"),
        ("(:objects a - t) (:init (q a)) (:goal (p a))", "undeclared predicate 'q'"),
        ("(:objects a - t) (:init) (:goal (p a a))", "takes 1 argument"),
        ("(:objects a - t) (:init) (:goal (p c))", "undeclared object 'c'"),
    ],
)
def test_problem_errors_against_the_domain(problem: str, message: str) -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types t) (:predicates (p ?x - t))"
        " (:action a :parameters (?x - t) :precondition (p ?x) :effect (not (p ?x))))"
    )
    with pytest.raises(PDDLSemanticError, match=message):
        parse_problem(f"(define (problem x) (:domain d) {problem})", domain)


def test_small_numbers_are_written_without_exponent() -> None:
    tiny = Increase(FunctionTerm("total-cost"), Number(1e-05))
    assert "e-" not in effect_text(tiny)
    assert parse_effect(effect_text(tiny)) == tiny
    with pytest.raises(ValueError, match="cannot write"):
        effect_text(Increase(FunctionTerm("total-cost"), Number(float("inf"))))
