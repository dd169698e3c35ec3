"""Write the model back as PDDL that Fast Downward accepts.

Output is deterministic (init atoms sorted) so that equal models give equal text, which
makes text hashes usable as version identities.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import replace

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
    Imply,
    Increase,
    Not,
    Number,
    NumericExpression,
    Or,
    Plan,
    Problem,
    TypedName,
    When,
)

_INDENT = "  "


def _type_spec(types: tuple[str, ...]) -> str:
    return types[0] if len(types) == 1 else f"(either {' '.join(types)})"


def typed_list(names: Iterable[TypedName]) -> str:
    """``?a ?b - block ?c - (either x y)``; consecutive names of one type share it."""
    out: list[str] = []
    items = list(names)
    for i, item in enumerate(items):
        out.append(item.name)
        nxt = items[i + 1] if i + 1 < len(items) else None
        if nxt is None or nxt.types != item.types:
            out.append(f"- {_type_spec(item.types)}")
    return " ".join(out)


def _number(value: float) -> str:
    """Plain decimal notation: PDDL has no exponents, infinities or NaN."""
    if not math.isfinite(value):
        raise ValueError(f"PDDL cannot write the number {value!r}")
    if float(value).is_integer():
        return str(int(value))
    text = repr(value)
    return text if "e" not in text else f"{value:.20f}".rstrip("0")


def numeric(expression: NumericExpression) -> str:
    if isinstance(expression, Number):
        return _number(expression.value)
    return f"({' '.join((expression.name, *expression.args))})"


def formula(f: Formula) -> str:
    match f:
        case Atom():
            return str(f)
        case Equals(left, right):
            return f"(= {left} {right})"
        case Not(arg):
            return f"(not {formula(arg)})"
        case And(parts):
            return f"(and {' '.join(formula(p) for p in parts)})" if parts else "(and)"
        case Or(parts):
            return f"(or {' '.join(formula(p) for p in parts)})" if parts else "(or)"
        case Imply(a, b):
            return f"(imply {formula(a)} {formula(b)})"
        case Exists(variables, body):
            return f"(exists ({typed_list(variables)}) {formula(body)})"
        case Forall(variables, body):
            return f"(forall ({typed_list(variables)}) {formula(body)})"
    raise TypeError(f"not a formula: {f!r}")


def effect(e: Effect) -> str:
    match e:
        case Add(atom):
            return str(atom)
        case Delete(atom):
            return f"(not {atom})"
        case AndEffect(parts):
            return f"(and {' '.join(effect(p) for p in parts)})" if parts else "(and)"
        case When(condition, inner):
            return f"(when {formula(condition)} {effect(inner)})"
        case ForallEffect(variables, inner):
            return f"(forall ({typed_list(variables)}) {effect(inner)})"
        case Increase(function, amount):
            return f"(increase {numeric(function)} {numeric(amount)})"
    raise TypeError(f"not an effect: {e!r}")


def _block(head: str, parts: Iterable[str], depth: int = 1) -> str:
    """``(and`` on one line, one part per line below it, for readable conjunctions."""
    pad = _INDENT * depth
    body = "".join(f"\n{pad}{_INDENT}{p}" for p in parts)
    return f"({head}{body})"


def _precondition(f: Formula) -> str:
    if isinstance(f, And) and f.parts:
        return _block("and", (formula(p) for p in f.parts), 2)
    return formula(f)


def _effect(e: Effect) -> str:
    if isinstance(e, AndEffect) and e.parts:
        return _block("and", (effect(p) for p in e.parts), 2)
    return effect(e)


def write_action(action: Action) -> str:
    lines = [
        f"{_INDENT}(:action {action.name}",
        f"{_INDENT * 2}:parameters ({typed_list(action.parameters)})",
        f"{_INDENT * 2}:precondition {_precondition(action.precondition)}",
        f"{_INDENT * 2}:effect {_effect(action.effect)}",
    ]
    return "\n".join(lines) + ")"


def _types_section(domain: Domain) -> str:
    # One entry per (type, parent), so a type with two parents is declared twice, which is
    # how IPC files write multiple inheritance and what Fast Downward reads.
    entries = [
        TypedName(t.name, (parent,))
        for t in domain.types
        if t.name != OBJECT
        for parent in (t.parents or (OBJECT,))
    ]
    return f"(:types {typed_list(entries)})"


def write_domain(domain: Domain) -> str:
    out = [f"(define (domain {domain.name})"]
    if domain.requirements:
        out.append(f"{_INDENT}(:requirements {' '.join(domain.requirements)})")
    if domain.types:
        out.append(_INDENT + _types_section(domain))
    if domain.constants:
        out.append(f"{_INDENT}(:constants {typed_list(domain.constants)})")
    if domain.predicates:
        preds = (f"({p.name}{_params(p.parameters)})" for p in domain.predicates)
        out.append(_INDENT + _block(":predicates", preds))
    if domain.functions:
        funcs = (f"({f.name}{_params(f.parameters)}) - {f.type}" for f in domain.functions)
        out.append(_INDENT + _block(":functions", funcs))
    out.extend(write_action(a) for a in domain.actions)
    return "\n".join(out) + ")\n"


def _params(params: tuple[TypedName, ...]) -> str:
    return f" {typed_list(params)}" if params else ""


def write_problem(problem: Problem, domain: Domain | None = None) -> str:
    """The problem file; objects that are ``domain`` constants are left out (FD rejects both)."""
    constants = {c.name for c in domain.constants} if domain else set()
    objects = [o for o in problem.objects if o.name not in constants]
    out = [f"(define (problem {problem.name})"]
    out.append(f"{_INDENT}(:domain {problem.domain_name or (domain.name if domain else 'x')})")
    if problem.requirements:
        out.append(f"{_INDENT}(:requirements {' '.join(problem.requirements)})")
    if objects:
        out.append(f"{_INDENT}(:objects {typed_list(objects)})")
    init = [f"(= {numeric(h)} {_number(v)})" for h, v in problem.numeric_init]
    init += sorted(str(a) for a in problem.init)
    out.append(_INDENT + _block(":init", init))
    if isinstance(problem.goal, And) and problem.goal.parts:
        goal = _block("and", (formula(p) for p in problem.goal.parts), 2)
    else:
        goal = formula(problem.goal)
    out.append(f"{_INDENT}(:goal {goal})")
    if problem.metric is not None:
        out.append(
            f"{_INDENT}(:metric {problem.metric.direction} {numeric(problem.metric.expression)})"
        )
    return "\n".join(out) + ")\n"


def write_task(domain: Domain, problem: Problem) -> tuple[str, str]:
    """Domain and problem text for a planner, with shared names declared once.

    An object the problem declares that is also a domain constant (IPC files that use
    constants without declaring them, see ``checks``) moves into the domain's
    :constants with the problem's type, which is the authoritative one: Fast Downward
    rejects a name declared in both files.
    """
    declared = {o.name: o for o in problem.objects}
    constants = tuple(declared.get(c.name, c) for c in domain.constants)
    task_domain = replace(domain, constants=constants)
    return write_domain(task_domain), write_problem(problem, task_domain)


def write_plan(plan: Plan) -> str:
    return "".join(f"{step}\n" for step in plan.steps)
