"""Parse PDDL text into the model: domains, problems, plans and LLM fragments.

One lark LALR grammar (``pddl.lark``) built once per process. Input is lower-cased
(ASCII only, so line and column numbers stay true) before lexing. Syntax errors become
``PDDLSyntaxError``; the semantic checks and repairs live in ``checks``.
"""

from __future__ import annotations

import string
from functools import cache
from importlib import resources
from typing import Any

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from app.pddl import checks
from app.pddl.errors import PDDLSemanticError, PDDLSyntaxError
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
    GroundAction,
    Imply,
    Increase,
    Metric,
    Not,
    Number,
    NumericExpression,
    Or,
    Plan,
    Predicate,
    Problem,
    TypeDef,
    TypedName,
    When,
)

_LOWER = str.maketrans(string.ascii_uppercase, string.ascii_lowercase)

_TOKEN_NAMES = {
    "LPAR": "'('",
    "RPAR": "')'",
    "NAME": "a name",
    "VARIABLE": "a variable (?x)",
    "NUMBER": "a number",
    "REQUIREMENT": "a requirement (:strips ...)",
    "MINUS": "'-'",
    "EQUAL": "'='",
    "$END": "end of input",
    "<END-OF-FILE>": "end of input",
}


@cache
def _parser() -> Lark:
    grammar = resources.files("app.pddl").joinpath("pddl.lark").read_text()
    return Lark(
        grammar,
        parser="lalr",
        start=["domain", "problem", "plan", "gd", "effect", "action_def", "literals"],
        maybe_placeholders=False,
    )


# --------------------------------------------------------------------------- transformer


class _TypeMarker(tuple[str, ...]):
    """``- type`` inside a flat typed list."""


class _Untyped:
    """What ``typed_list`` yields for a name with no ``- type``: ``object``."""


def _group_typed(items: list[Any]) -> tuple[TypedName, ...]:
    """Group ``a b - t c`` into typed names: a and b get t, c gets object."""
    out: list[TypedName] = []
    pending: list[str] = []
    for item in items:
        if isinstance(item, _TypeMarker):
            out.extend(TypedName(n, tuple(item)) for n in pending)
            pending = []
        else:
            pending.append(str(item))
    out.extend(TypedName(n, (OBJECT,)) for n in pending)
    return tuple(out)


@v_args(inline=True)
class _ToModel(Transformer[Token, Any]):
    # --- typed lists
    @v_args(inline=False)
    def typed_names(self, items: list[Any]) -> tuple[TypedName, ...]:
        return _group_typed(items)

    @v_args(inline=False)
    def typed_variables(self, items: list[Any]) -> tuple[TypedName, ...]:
        return _group_typed(items)

    def type_marker(self, spec: tuple[str, ...]) -> _TypeMarker:
        return _TypeMarker(spec)

    def primitive_type(self, name: Token) -> tuple[str, ...]:
        return (str(name),)

    def either_type(self, *names: Token) -> tuple[str, ...]:
        return tuple(dict.fromkeys(str(n) for n in names))

    # --- formulas
    def atomic_formula(self, name: Token, *terms: Token) -> Atom:
        return Atom(str(name), tuple(str(t) for t in terms))

    def empty_and(self) -> Formula:
        return And(())

    def and_(self, *parts: Formula) -> Formula:
        return And(parts)

    def or_(self, *parts: Formula) -> Formula:
        return Or(parts)

    def not_(self, arg: Formula) -> Formula:
        return Not(arg)

    def imply(self, a: Formula, b: Formula) -> Formula:
        return Imply(a, b)

    def exists(self, variables: tuple[TypedName, ...], body: Formula) -> Formula:
        return Exists(variables, body)

    def forall(self, variables: tuple[TypedName, ...], body: Formula) -> Formula:
        return Forall(variables, body)

    def equals(self, left: Token, right: Token) -> Formula:
        return Equals(str(left), str(right))

    # --- effects
    def add(self, atom: Atom) -> Effect:
        return Add(atom)

    def empty_effect(self) -> Effect:
        return AndEffect(())

    def delete(self, atom: Atom) -> Effect:
        return Delete(atom)

    def and_effect(self, *parts: Effect) -> Effect:
        return AndEffect(parts)

    def when(self, condition: Formula, effect: Effect) -> Effect:
        return When(condition, effect)

    def forall_effect(self, variables: tuple[TypedName, ...], effect: Effect) -> Effect:
        return ForallEffect(variables, effect)

    def increase(self, head: FunctionTerm, amount: NumericExpression) -> Effect:
        return Increase(head, amount)

    def f_head(self, name: Token, *terms: Token) -> FunctionTerm:
        return FunctionTerm(str(name), tuple(str(t) for t in terms))

    def number(self, value: Token) -> NumericExpression:
        return Number(float(value))

    # --- domain
    def requirements(self, *reqs: Token) -> tuple[str, tuple[str, ...]]:
        return ("requirements", tuple(dict.fromkeys(str(r) for r in reqs)))

    def types_def(self, names: tuple[TypedName, ...]) -> tuple[str, tuple[TypeDef, ...]]:
        # A user type named object is the root itself.
        return ("types", tuple(TypeDef(n.name, n.types) for n in names if n.name != OBJECT))

    def constants_def(self, names: tuple[TypedName, ...]) -> tuple[str, tuple[TypedName, ...]]:
        return ("constants", names)

    def predicate_skeleton(self, name: Token, params: tuple[TypedName, ...]) -> Predicate:
        return Predicate(str(name), params)

    def predicates_def(self, *predicates: Predicate) -> tuple[str, tuple[Predicate, ...]]:
        return ("predicates", predicates)

    def function_skeleton(self, name: Token, params: tuple[TypedName, ...]) -> Function:
        return Function(str(name), params)

    def function_type(self, name: Token) -> _TypeMarker:
        return _TypeMarker((str(name),))

    @v_args(inline=False)
    def functions_def(self, items: list[Any]) -> tuple[str, tuple[Function, ...]]:
        # "(f ?x) (g) - number (h)": a "- type" types the skeletons before it.
        out: list[Function] = []
        pending: list[Function] = []
        for item in items:
            if isinstance(item, _TypeMarker):
                out.extend(Function(f.name, f.parameters, item[0]) for f in pending)
                pending = []
            else:
                pending.append(item)
        out.extend(pending)
        return ("functions", tuple(out))

    def derived_def(self, head: Predicate, body: Formula) -> tuple[str, str]:
        return ("derived", head.name)

    def parameters(self, params: tuple[TypedName, ...]) -> tuple[str, Any]:
        return ("parameters", params)

    def precondition(self, gd: Formula) -> tuple[str, Any]:
        return ("precondition", gd)

    def effect_field(self, effect: Effect) -> tuple[str, Any]:
        return ("effect", effect)

    def action_def(self, name: Token, *fields: tuple[str, Any]) -> Action:
        values: dict[str, Any] = {}
        for key, value in fields:
            if key in values:
                raise PDDLSemanticError(f"action {name}: :{key} given twice")
            values[key] = value
        return Action(
            str(name),
            values.get("parameters", ()),
            values.get("precondition", And(())),
            values.get("effect", AndEffect(())),
        )

    def domain(self, name: Token, *items: Any) -> Domain:
        sections: dict[str, list[Any]] = {}
        actions: list[Action] = []
        for item in items:
            if isinstance(item, Action):
                actions.append(item)
            else:
                sections.setdefault(item[0], []).append(item[1])
        if "derived" in sections:
            raise PDDLSemanticError(
                f"derived predicates (:derived {sections['derived'][0]}) are not supported"
            )

        def merged(key: str) -> tuple[Any, ...]:
            return tuple(x for part in sections.get(key, []) for x in part)

        return Domain(
            name=str(name),
            requirements=tuple(dict.fromkeys(merged("requirements"))),
            types=merged("types"),
            constants=merged("constants"),
            predicates=merged("predicates"),
            functions=merged("functions"),
            actions=tuple(actions),
        )

    # --- problem
    def problem_domain(self, name: Token) -> tuple[str, Any]:
        return ("domain", str(name))

    def objects(self, names: tuple[TypedName, ...]) -> tuple[str, Any]:
        return ("objects", names)

    def ground_atom(self, name: Token, *args: Token) -> Atom:
        return Atom(str(name), tuple(str(a) for a in args))

    def negative_init(self, atom: Atom) -> tuple[str, Atom]:
        return ("negative", atom)

    def numeric_init(self, head: FunctionTerm, value: Token) -> tuple[FunctionTerm, float]:
        return (head, float(value))

    @v_args(inline=False)
    def init(self, items: list[Any]) -> tuple[str, Any]:
        return ("init", items)

    def goal(self, gd: Formula) -> tuple[str, Any]:
        return ("goal", gd)

    def metric(self, direction: Token, expression: NumericExpression) -> tuple[str, Any]:
        return ("metric", Metric(str(direction), expression))

    def problem(self, name: Token, *items: tuple[str, Any]) -> Problem:
        values: dict[str, Any] = {}
        for key, value in items:
            if key in values and key != "objects":
                raise PDDLSemanticError(f"problem {name}: :{key} given twice")
            values[key] = value if key != "objects" else values.get(key, ()) + value
        atoms: list[Atom] = []
        numeric: list[tuple[FunctionTerm, float]] = []
        for item in values.get("init", []):
            if isinstance(item, Atom):
                atoms.append(item)
            elif isinstance(item[0], FunctionTerm):
                numeric.append(item)
            # ("negative", atom): closed world already makes it false
        return Problem(
            name=str(name),
            domain_name=values.get("domain", ""),
            objects=values.get("objects", ()),
            init=frozenset(atoms),
            goal=values.get("goal", And(())),
            numeric_init=tuple(numeric),
            metric=values.get("metric"),
            requirements=values.get("requirements", ()),
        )

    # --- plans and fragments
    def plan_step(self, name: Token, *args: Token) -> GroundAction:
        return GroundAction(str(name), tuple(str(a) for a in args))

    def plan(self, *steps: GroundAction) -> Plan:
        return Plan(steps)

    @v_args(inline=False)
    def literals(self, items: list[Formula]) -> tuple[Formula, ...]:
        return tuple(items)


# --------------------------------------------------------------------------- entry points


def _context(text: str, line: int, column: int) -> str:
    lines = text.splitlines() or [""]
    shown = lines[line - 1] if 0 < line <= len(lines) else ""
    if len(shown) > 100:
        start = max(0, column - 50)
        shown, column = shown[start : start + 100], column - start
    return f"  {shown}\n  {' ' * max(0, column - 1)}^"


def _expected(names: set[str] | frozenset[str]) -> str:
    shown = sorted({_TOKEN_NAMES.get(n, n.strip('"').lower()) for n in names})
    return ", ".join(shown[:8]) + (" ..." if len(shown) > 8 else "")


def _syntax_error(exc: UnexpectedInput, text: str, source: str, what: str) -> PDDLSyntaxError:
    line, column = max(exc.line, 1), max(exc.column, 1)
    if isinstance(exc, UnexpectedEOF):
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
        message = f"unexpected end of {what} (unbalanced parentheses?)"
    elif isinstance(exc, UnexpectedToken) and exc.token.type == "$END":
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
        message = f"unexpected end of {what}; expected {_expected(exc.expected)}"
    elif isinstance(exc, UnexpectedToken):
        message = f"unexpected {exc.token.value!r} in {what}; expected {_expected(exc.expected)}"
    elif isinstance(exc, UnexpectedCharacters):
        message = f"unexpected character {exc.char!r} in {what}"
    else:
        message = f"cannot parse {what}"
    return PDDLSyntaxError(message, line, column, _context(text, line, column), source)


def _parse(text: str, start: str, source: str, what: str) -> Any:
    lowered = text.translate(_LOWER)
    try:
        tree = _parser().parse(lowered, start=start)
    except UnexpectedInput as exc:
        raise _syntax_error(exc, text, source, what) from None
    try:
        return _ToModel().transform(tree)
    except Exception as exc:  # lark wraps callback errors in VisitError
        inner = getattr(exc, "orig_exc", exc)
        if isinstance(inner, PDDLSemanticError):
            raise PDDLSemanticError(inner.message, source) from None
        raise


def parse_domain(text: str, *, source: str = "") -> Domain:
    """A whole domain file, checked; repairs (inferred requirements ...) are warned."""
    domain: Domain = _parse(text, "domain", source, "domain")
    return checks.check_domain(domain, source)


def parse_problem(text: str, domain: Domain | None = None, *, source: str = "") -> Problem:
    """A whole problem file; checked against ``domain`` when one is given."""
    problem: Problem = _parse(text, "problem", source, "problem")
    return checks.check_problem(problem, domain, source)


def parse_plan(text: str, *, source: str = "") -> Plan:
    """One ground action per line, ``;`` comments (Fast Downward's sas_plan format)."""
    plan: Plan = _parse(text, "plan", source, "plan")
    return plan


def parse_formula(text: str, *, source: str = "") -> Formula:
    """A goal description fragment, e.g. ``(and (on a b) (not (clear c)))``."""
    formula: Formula = _parse(text, "gd", source, "formula")
    return formula


def parse_effect(text: str, *, source: str = "") -> Effect:
    """An effect fragment, e.g. ``(and (holding ?x) (not (clear ?x)))``."""
    effect: Effect = _parse(text, "effect", source, "effect")
    return effect


def parse_action(text: str, *, source: str = "") -> Action:
    """One ``(:action ...)`` definition."""
    action: Action = _parse(text, "action_def", source, "action")
    return action


def parse_literals(text: str, *, source: str = "") -> tuple[Formula, ...]:
    """A list of atoms, negated atoms or equalities, e.g. an observation."""
    literals: tuple[Formula, ...] = _parse(text, "literals", source, "atom list")
    return literals
