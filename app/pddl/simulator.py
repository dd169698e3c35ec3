"""The ground-truth simulator: PDDL (ADL subset) semantics on closed-world states.

Semantics implemented, as in the PDDL 2.1 / ADL definition that VAL and Fast Downward follow:

- preconditions and goals may use ``and``, ``or``, ``not``, ``imply``, ``exists``, ``forall``
  and ``=`` (on object names, after substituting variables); quantified variables range over
  the objects of their type (subtypes and ``either`` types included);
- effects may be conditional (``when``) and universal (``forall``), nested freely; every effect
  condition is evaluated in the state *before* the action;
- the new state is ``(state - deletes) | adds``: an atom both deleted and added stays true;
- ``increase`` (action costs) is ignored.

Errors::

    PDDLError
    └── SimulatorError
        ├── InvalidActionError       unknown action, wrong arity, unknown object, wrong type
        └── InapplicableActionError  a well-formed ground action whose precondition is false
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from app.pddl.errors import PDDLError
from app.pddl.grounding import (
    Bindings,
    EffectFn,
    Evaluator,
    FormulaCompiler,
    Grounder,
    ObjectTable,
    State,
    conjuncts,
)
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
    Formula,
    GroundAction,
    Imply,
    Not,
    Or,
    Plan,
    Problem,
    is_variable,
)
from app.pddl.writer import formula as pddl_formula

__all__ = [
    "InapplicableActionError",
    "InvalidActionError",
    "PlanValidation",
    "Simulator",
    "SimulatorError",
    "State",
    "substitute",
    "validate_plan",
]


class SimulatorError(PDDLError):
    """A ground action the simulator cannot execute."""

    def __init__(self, message: str, action: GroundAction) -> None:
        self.message = message
        self.action = action
        super().__init__(message)


class InvalidActionError(SimulatorError):
    """The ground action is not an action of the task: unknown name, arity, object or type."""


class InapplicableActionError(SimulatorError):
    """A well-formed ground action whose precondition does not hold in the state."""

    def __init__(self, action: GroundAction, unsatisfied: tuple[Formula, ...]) -> None:
        self.unsatisfied = unsatisfied
        parts = ", ".join(pddl_formula(f) for f in unsatisfied) or "(unknown)"
        super().__init__(f"{action} is not applicable: unsatisfied precondition {parts}", action)


# --------------------------------------------------------------------------- formatting


def substitute(formula: Formula, bindings: Mapping[str, str]) -> Formula:
    """``formula`` with its free variables replaced by their bound objects."""

    def term(t: str, b: Mapping[str, str]) -> str:
        return b.get(t, t) if is_variable(t) else t

    def go(f: Formula, b: Mapping[str, str]) -> Formula:
        if isinstance(f, Atom):
            return Atom(f.predicate, tuple(term(a, b) for a in f.args))
        if isinstance(f, Equals):
            return Equals(term(f.left, b), term(f.right, b))
        if isinstance(f, Not):
            return Not(go(f.arg, b))
        if isinstance(f, And):
            return And(tuple(go(p, b) for p in f.parts))
        if isinstance(f, Or):
            return Or(tuple(go(p, b) for p in f.parts))
        if isinstance(f, Imply):
            return Imply(go(f.antecedent, b), go(f.consequent, b))
        inner = {k: v for k, v in b.items() if k not in {v.name for v in f.variables}}
        return type(f)(f.variables, go(f.body, inner))

    return go(formula, bindings)


# --------------------------------------------------------------------------- simulator


class _Template:
    """One action, compiled: literal preconditions and plain effects are instantiated per
    ground action; the rest (quantifiers, disjunctions, conditional effects) are closures."""

    def __init__(self, action: Action, compiler: FormulaCompiler) -> None:
        self.action = action
        self.params = tuple(p.name for p in action.parameters)
        scope = frozenset(self.params)
        self.positive: list[tuple[str, tuple[str, ...]]] = []
        self.negative: list[tuple[str, tuple[str, ...]]] = []
        self.static: list[Evaluator] = []  # equalities: they depend on the bindings only
        # Compiling the whole precondition and effect once checks that every variable is bound.
        compiler.formula(action.precondition, scope)
        compiler.effect(action.effect, scope)
        complex_parts: list[Formula] = []
        for part in conjuncts(action.precondition):
            if isinstance(part, Atom):
                self.positive.append((part.predicate, part.args))
            elif isinstance(part, Not) and isinstance(part.arg, Atom):
                self.negative.append((part.arg.predicate, part.arg.args))
            elif not _mentions_atoms(part):
                self.static.append(compiler.formula(part, scope))
            else:
                complex_parts.append(part)
        self.rest: Evaluator | None = (
            compiler.formula(And(tuple(complex_parts)), scope) if complex_parts else None
        )
        self.adds: list[tuple[str, tuple[str, ...]]] = []
        self.dels: list[tuple[str, tuple[str, ...]]] = []
        conditional: list[Effect] = []
        for effect in _effect_parts(action.effect):
            if isinstance(effect, Add):
                self.adds.append((effect.atom.predicate, effect.atom.args))
            elif isinstance(effect, Delete):
                self.dels.append((effect.atom.predicate, effect.atom.args))
            else:
                conditional.append(effect)
        self.conditional: EffectFn | None = compiler.effect(AndEffect(tuple(conditional)), scope)


def _mentions_atoms(formula: Formula) -> bool:
    if isinstance(formula, Atom):
        return True
    if isinstance(formula, Equals):
        return False
    if isinstance(formula, Not):
        return _mentions_atoms(formula.arg)
    if isinstance(formula, And | Or):
        return any(_mentions_atoms(p) for p in formula.parts)
    if isinstance(formula, Imply):
        return _mentions_atoms(formula.antecedent) or _mentions_atoms(formula.consequent)
    return True  # quantifiers: their range is fixed, but keep them with the state checks


def _effect_parts(effect: Effect) -> list[Effect]:
    """The parts of nested top-level conjunctions of an effect."""
    if isinstance(effect, AndEffect):
        return [p for part in effect.parts for p in _effect_parts(part)]
    return [effect]


class _Instance:
    """A validated ground action with its instantiated atoms."""

    __slots__ = (
        "adds",
        "bindings",
        "conditional",
        "dels",
        "negative",
        "ok",
        "positive",
        "rest",
        "template",
    )

    def __init__(self, template: _Template, args: tuple[str, ...]) -> None:
        self.template = template
        bindings: Bindings = dict(zip(template.params, args, strict=True))
        self.bindings = bindings

        def ground(items: list[tuple[str, tuple[str, ...]]]) -> frozenset[Atom]:
            return frozenset(
                Atom(p, tuple(bindings[a] if is_variable(a) else a for a in xs)) for p, xs in items
            )

        self.positive = ground(template.positive)
        self.negative = ground(template.negative)
        self.ok = all(check(frozenset(), bindings) for check in template.static)
        self.rest = template.rest
        self.adds = ground(template.adds)
        self.dels = ground(template.dels)
        self.conditional = template.conditional

    def applicable(self, state: State) -> bool:
        return (
            self.ok
            and self.positive <= state
            and self.negative.isdisjoint(state)
            and (self.rest is None or self.rest(state, dict(self.bindings)))
        )


_CACHE_LIMIT = 200_000


class Simulator:
    """Executes ground actions of one task (domain + problem) on closed-world states.

    Build it once per task: formulas are compiled at construction and every ground action
    is validated and instantiated once, then cached.
    """

    def __init__(self, domain: Domain, problem: Problem) -> None:
        self.domain = domain
        self.problem = problem
        self.objects = ObjectTable(domain, problem)
        self._compiler = FormulaCompiler(self.objects)
        self._templates = {a.name: _Template(a, self._compiler) for a in domain.actions}
        self._grounder = Grounder(domain, problem, self.objects)
        self._goal = self._compiler.formula(problem.goal)
        self._goal_parts = conjuncts(problem.goal)
        self._instances: dict[GroundAction, _Instance] = {}
        self._formulas: dict[tuple[Formula, frozenset[str]], Evaluator] = {}
        self.initial_state: State = frozenset(problem.init)

    # -- ground actions

    def _instance(self, action: GroundAction) -> _Instance:
        found = self._instances.get(action)
        if found is not None:
            return found
        template = self._templates.get(action.name.lower())
        if template is None:
            raise InvalidActionError(f"{action}: unknown action {action.name!r}", action)
        parameters = template.action.parameters
        # PDDL is case-insensitive and the model stores lower-case names.
        args = tuple(arg.lower() for arg in action.args)
        if len(args) != len(parameters):
            raise InvalidActionError(
                f"{action}: action {template.action.name!r} takes {len(parameters)} "
                f"argument(s), got {len(action.args)}",
                action,
            )
        for position, (arg, param) in enumerate(zip(args, parameters, strict=True)):
            if arg not in self.objects.index:
                raise InvalidActionError(
                    f"{action}: argument {position + 1} ({param.name}) {arg!r} is not an object "
                    "of the problem or a constant of the domain",
                    action,
                )
            if not self.objects.fits(arg, param.types):
                wanted = " or ".join(param.types)
                declared = ", ".join(sorted(self.objects.types[arg]))
                raise InvalidActionError(
                    f"{action}: argument {position + 1} ({param.name}) {arg!r} is not of type "
                    f"{wanted} (its types: {declared})",
                    action,
                )
        instance = _Instance(template, args)
        if len(self._instances) >= _CACHE_LIMIT:
            self._instances.clear()
        self._instances[action] = instance
        return instance

    def check_action(self, action: GroundAction) -> None:
        """Raise :class:`InvalidActionError` unless ``action`` is a well-typed action."""
        self._instance(action)

    def applicable(self, state: State) -> list[GroundAction]:
        """Every ground action applicable in ``state`` (deterministic order)."""
        return self._grounder.applicable(state)

    def is_applicable(self, state: State, action: GroundAction) -> bool:
        """Whether ``action``'s precondition holds; raises :class:`InvalidActionError` for an
        action that is not one of the task's (unknown name, arity, object or type)."""
        return self._instance(action).applicable(state)

    def unsatisfied(self, state: State, action: GroundAction) -> tuple[Formula, ...]:
        """The top-level precondition conjuncts of ``action`` that are false in ``state``,
        with the action's arguments substituted (empty when it is applicable)."""
        instance = self._instance(action)
        template = instance.template
        scope = frozenset(template.params)
        failed: list[Formula] = []
        for part in conjuncts(template.action.precondition):
            if not self._evaluator(part, scope)(state, dict(instance.bindings)):
                failed.append(substitute(part, instance.bindings))
        return tuple(failed)

    def apply(self, state: State, action: GroundAction) -> State:
        """The successor state; raises :class:`InapplicableActionError` if the precondition
        is false and :class:`InvalidActionError` if ``action`` is not one of the task's."""
        instance = self._instance(action)
        if type(state) is not frozenset:
            state = frozenset(state)
        if not instance.applicable(state):
            raise InapplicableActionError(action, self.unsatisfied(state, action))
        if instance.conditional is None:
            adds, dels = instance.adds, instance.dels
            return (state - dels) | adds if dels else state | adds
        more_adds: set[Atom] = set(instance.adds)
        more_dels: set[Atom] = set(instance.dels)
        instance.conditional(state, dict(instance.bindings), more_adds, more_dels)
        return (state - more_dels) | more_adds

    # -- formulas and goals

    def _evaluator(self, formula: Formula, scope: frozenset[str]) -> Evaluator:
        key = (formula, scope)
        found = self._formulas.get(key)
        if found is None:
            found = self._compiler.formula(formula, scope)
            if len(self._formulas) >= _CACHE_LIMIT:
                self._formulas.clear()
            self._formulas[key] = found
        return found

    def holds(
        self, formula: Formula, state: State, bindings: Mapping[str, str] | None = None
    ) -> bool:
        """Whether ``formula`` is true in ``state`` with its free variables bound by
        ``bindings``; an unbound free variable raises :class:`PDDLSemanticError`."""
        env: Bindings = dict(bindings or {})
        return self._evaluator(formula, frozenset(env))(state, env)

    def goal_reached(self, state: State) -> bool:
        return self._goal(state, {})

    def unmet_goals(self, state: State) -> tuple[Formula, ...]:
        """The top-level goal conjuncts that are false in ``state``."""
        empty = frozenset[str]()
        return tuple(g for g in self._goal_parts if not self._evaluator(g, empty)(state, {}))


# --------------------------------------------------------------------------- plans


@dataclass(frozen=True)
class PlanValidation:
    """The outcome of replaying a plan from the initial state.

    ``goal_reached`` is judged in the last state reached: after the final step, or before
    the first failed one. ``failed_step`` is the 0-based index of the first step that could
    not be executed (inapplicable or not an action of the task), ``None`` if all could.
    """

    valid: bool
    goal_reached: bool
    failed_step: int | None
    reason: str


_MAX_LISTED = 5


def _listing(formulas: tuple[Formula, ...]) -> str:
    shown = ", ".join(pddl_formula(f) for f in formulas[:_MAX_LISTED])
    more = len(formulas) - _MAX_LISTED
    return f"{shown} (and {more} more)" if more > 0 else shown


def validate_plan(domain: Domain, problem: Problem, plan: Plan) -> PlanValidation:
    """Replay ``plan``: valid when every step is applicable and the goal holds at the end."""
    simulator = Simulator(domain, problem)
    state = simulator.initial_state
    for step, action in enumerate(plan.steps):
        try:
            state = simulator.apply(state, action)
        except InvalidActionError as error:
            reason = f"step {step} (0-based) is not an action of the task: {error.message}"
        except InapplicableActionError as error:
            reason = (
                f"step {step} (0-based) {action} is not applicable: unsatisfied "
                f"precondition {_listing(error.unsatisfied) or '(unknown)'}"
            )
        else:
            continue
        return PlanValidation(False, simulator.goal_reached(state), step, reason)
    if simulator.goal_reached(state):
        return PlanValidation(True, True, None, "plan valid")
    unmet = simulator.unmet_goals(state)
    reason = (
        f"all {len(plan)} steps applicable but the goal is not reached: unmet {_listing(unmet)}"
    )
    return PlanValidation(False, False, None, reason)
