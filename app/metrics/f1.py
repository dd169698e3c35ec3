"""F1 of predicted action semantics against a ground-truth domain (PSALM-V, appendix D).

Every action's precondition and effect are read as trees; each root-to-leaf path becomes one
string, e.g. ``putdown_pre-and-(arm-empty)``. Paths of the prediction and of the ground truth
are compared as multisets. Normalisation, so that equivalent spellings give equal paths:

* names are lower-cased; action parameters are renamed by position (``?x0``, ``?x1``, ...);
  quantified variables by how many quantified variables are already in scope (``?q0``,
  ``?q1``, ...), with their type kept: ``forall(?q0-receptacle)`` (``either`` types are
  written ``(either a b)``, sorted). Undeclared variables and constants are kept as written.
* both roots are always ``and``: a bare literal and a single-child ``and`` give the same path.
  An ``and`` inside an ``and`` adds no segment, nor does a single-child ``and``/``or``; an
  ``or`` inside an ``or`` is flattened too (``or`` is associative). Elsewhere a connector is a
  segment: ``and``, ``or``, ``not`` (over a compound formula), ``imply(if)`` / ``imply(then)``
  for the antecedent and consequent, ``exists(<decl>)``, ``forall(<decl>)``, ``when(<cond>)``.
* literal leaves: ``(p ?x0)``; a negative literal (a precondition ``not`` over an atom or an
  equality, or a delete effect) is one leaf ``(not (p ?x0))``, so that an add and a delete of
  the same atom never share a path; equality ``(= ?x0 ?x1)`` with its two terms sorted.
* effects: conjunction is the only way effects combine and ``forall``/``when`` distribute over
  it, so no ``AndEffect`` below the root adds a segment: ``forall x (and e1 e2)`` and
  ``(and (forall x e1) (forall x e2))`` give the same paths.
* ``when``: the segment holds the whole condition written canonically (``and``/``or`` parts
  flattened and sorted, variables renamed), e.g. ``when((and (clear ?x0) (not (on ?x0 ?x1))))``,
  and each effect literal of the conditional effect is one leaf below it. Each leaf thus
  carries its full condition: several ``when`` effects are never confused, a wrong condition
  misses every leaf of that ``when`` (one FN and one FP each), a wrong effect only its own
  leaf. A ``when`` whose condition is empty (true) is an unconditional effect.
* ``increase`` (action costs) is excluded: the learner never observes costs.

An empty precondition or effect gives no paths. Precision = TP/|pred|, recall = TP/|true|
with TP the sum of the per-path minimum counts, F1 their harmonic mean. Degenerate cases:
both lists empty gives 1.0 for all three (nothing to learn, nothing claimed); exactly one
empty gives 0.0 for all three. The domain scores are micro averages: TP, |true| and |pred|
summed over all actions ("summed over all actions"), then the same formulas. A true action
missing from the prediction scores all its paths as false negatives; a predicted action not
in the truth, all its paths as false positives. Actions are matched by lower-cased name (the
first of duplicates wins, as in ``Domain.action``).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from typing import Any

from app.pddl.model import (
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
    Or,
    TypedName,
    When,
    is_variable,
)

SEP = "-"
Env = dict[str, str]
Prefix = tuple[str, ...]


def _term(term: str, env: Env) -> str:
    term = term.lower()
    return env.get(term, term) if is_variable(term) else term


def _bind(variables: tuple[TypedName, ...], env: Env, depth: int) -> tuple[Env, int, str]:
    """Rename quantified variables ``?q<depth>...``; returns the new scope and the declaration."""
    inner = dict(env)
    decls = []
    for i, var in enumerate(variables):
        new = f"?q{depth + i}"
        inner[var.name.lower()] = new
        types = sorted(t.lower() for t in var.types)
        typ = types[0] if len(types) == 1 else f"(either {' '.join(types)})"
        decls.append(f"{new}{SEP}{typ}")
    return inner, depth + len(variables), " ".join(decls)


def _atom(atom: Atom, env: Env) -> str:
    return f"({' '.join((atom.predicate.lower(), *(_term(a, env) for a in atom.args)))})"


def _literal(f: Formula, env: Env) -> str | None:
    """The leaf text of a literal, or None for a compound formula."""
    if isinstance(f, Atom):
        return _atom(f, env)
    if isinstance(f, Equals):
        left, right = sorted((_term(f.left, env), _term(f.right, env)))
        return f"(= {left} {right})"
    if isinstance(f, Not) and isinstance(f.arg, Atom | Equals):
        return f"(not {_literal(f.arg, env)})"
    return None


def _flat(f: Formula, kind: type[And] | type[Or] = And) -> Iterator[Formula]:
    """The parts of ``f`` with nested connectors of the same ``kind`` flattened."""
    if isinstance(f, kind):
        for part in f.parts:
            yield from _flat(part, kind)
    else:
        yield f


def _canon(f: Formula, env: Env, depth: int) -> str:
    """A canonical s-expression of a formula (for ``when`` conditions)."""
    lit = _literal(f, env)
    if lit is not None:
        return lit
    if isinstance(f, And | Or):
        op, flat = type(f).__name__.lower(), _flat(f, type(f))
        parts = sorted(_canon(p, env, depth) for p in flat)
        return parts[0] if len(parts) == 1 else f"({' '.join((op, *parts))})"
    if isinstance(f, Not):
        return f"(not {_canon(f.arg, env, depth)})"
    if isinstance(f, Imply):
        return f"(imply {_canon(f.antecedent, env, depth)} {_canon(f.consequent, env, depth)})"
    assert isinstance(f, Exists | Forall)
    inner, deeper, decl = _bind(f.variables, env, depth)
    op = "exists" if isinstance(f, Exists) else "forall"
    return f"({op} ({decl}) {_canon(f.body, inner, deeper)})"


def _formula_paths(f: Formula, env: Env, depth: int, prefix: Prefix, out: list[str]) -> None:
    lit = _literal(f, env)
    if lit is not None:
        out.append(SEP.join((*prefix, lit)))
        return
    if isinstance(f, And | Or):
        op, flat = type(f).__name__.lower(), _flat(f, type(f))
        parts = list(flat)
        inner_prefix = prefix if len(parts) == 1 else (*prefix, op)
        for part in parts:
            _formula_paths(part, env, depth, inner_prefix, out)
    elif isinstance(f, Not):
        _formula_paths(f.arg, env, depth, (*prefix, "not"), out)
    elif isinstance(f, Imply):
        _formula_paths(f.antecedent, env, depth, (*prefix, "imply(if)"), out)
        _formula_paths(f.consequent, env, depth, (*prefix, "imply(then)"), out)
    elif isinstance(f, Exists | Forall):
        inner, deeper, decl = _bind(f.variables, env, depth)
        op = "exists" if isinstance(f, Exists) else "forall"
        _formula_paths(f.body, inner, deeper, (*prefix, f"{op}({decl})"), out)


def _effect_paths(e: Effect, env: Env, depth: int, prefix: Prefix, out: list[str]) -> None:
    if isinstance(e, AndEffect):
        for part in e.parts:
            _effect_paths(part, env, depth, prefix, out)
    elif isinstance(e, Add):
        out.append(SEP.join((*prefix, _atom(e.atom, env))))
    elif isinstance(e, Delete):
        out.append(SEP.join((*prefix, f"(not {_atom(e.atom, env)})")))
    elif isinstance(e, When):
        cond = _canon(e.condition, env, depth)
        inner_prefix = prefix if cond == "(and)" else (*prefix, f"when({cond})")
        _effect_paths(e.effect, env, depth, inner_prefix, out)
    elif isinstance(e, ForallEffect):
        inner, deeper, decl = _bind(e.variables, env, depth)
        _effect_paths(e.effect, inner, deeper, (*prefix, f"forall({decl})"), out)
    else:
        assert isinstance(e, Increase)  # action costs: not observable, not scored


def action_paths(action: Action) -> list[str]:
    """The normalised root-to-leaf paths of ``action``'s precondition and effect trees."""
    name = action.name.lower()
    env = {p.name.lower(): f"?x{i}" for i, p in enumerate(action.parameters)}
    out: list[str] = []
    for part in _flat(action.precondition):
        _formula_paths(part, env, 0, (f"{name}_pre", "and"), out)
    _effect_paths(action.effect, env, 0, (f"{name}_eff", "and"), out)
    return out


@dataclass(frozen=True)
class ActionF1:
    f1: float
    precision: float
    recall: float
    tp: int
    n_true: int
    n_pred: int
    missing: list[str]  # true paths not predicted (false negatives), sorted
    extra: list[str]  # predicted paths not true (false positives), sorted


@dataclass(frozen=True)
class F1Report:
    f1: float  # micro average over all actions
    precision: float
    recall: float
    tp: int
    n_true: int
    n_pred: int
    per_action: dict[str, ActionF1]

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.as_dict(), indent=indent)


def _prf(tp: int, n_true: int, n_pred: int) -> tuple[float, float, float]:
    """(precision, recall, f1), with the degenerate cases of the module docstring."""
    if n_true == 0 and n_pred == 0:
        return 1.0, 1.0, 1.0
    precision = tp / n_pred if n_pred else 0.0
    recall = tp / n_true if n_true else 0.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    return precision, recall, f1


def _action_f1(true: Counter[str], pred: Counter[str]) -> ActionF1:
    tp = sum((true & pred).values())
    n_true, n_pred = sum(true.values()), sum(pred.values())
    precision, recall, f1 = _prf(tp, n_true, n_pred)
    missing = sorted((true - pred).elements())
    extra = sorted((pred - true).elements())
    return ActionF1(f1, precision, recall, tp, n_true, n_pred, missing, extra)


def _by_name(domain: Domain) -> dict[str, Counter[str]]:
    paths: dict[str, Counter[str]] = {}
    for action in domain.actions:
        paths.setdefault(action.name.lower(), Counter(action_paths(action)))
    return paths


def f1_score(true_domain: Domain, predicted_domain: Domain) -> F1Report:
    """Micro-averaged path F1 of ``predicted_domain`` against ``true_domain``."""
    true, pred = _by_name(true_domain), _by_name(predicted_domain)
    names = list(true) + [n for n in pred if n not in true]
    per_action = {n: _action_f1(true.get(n, Counter()), pred.get(n, Counter())) for n in names}
    tp = sum(a.tp for a in per_action.values())
    n_true = sum(a.n_true for a in per_action.values())
    n_pred = sum(a.n_pred for a in per_action.values())
    precision, recall, f1 = _prf(tp, n_true, n_pred)
    return F1Report(f1, precision, recall, tp, n_true, n_pred, per_action)
