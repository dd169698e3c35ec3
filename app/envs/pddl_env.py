"""The ``pddl`` environment: the ground-truth simulator over any domain and problem.

A failed action (inapplicable, unknown name, wrong arity, unknown object or type) leaves the
state unchanged and says nothing. ``done`` is the goal test on the true state after the step.

Observability ``full`` shows every true atom. ``masked`` hides, in every observation, a random
``round(mask_fraction * N)`` of the N well-typed ground atoms (every predicate over every tuple
of objects its parameter types admit, true or false); hidden atoms are unknown, not false. The
mask of the i-th observation since the last seeding comes from ``random.Random`` seeded with
the seed and i, so the same calls give the same observations; ``reset(seed)`` reseeds and
restarts the sequence, ``reset()`` continues it. A predicate with more than
:data:`MASK_PREDICATE_LIMIT` groundings is not enumerated: for it, the population the mask is
drawn from is its true atoms plus a fresh random sample of that many of its groundings.
"""

from __future__ import annotations

import math
import random
from bisect import bisect_right
from os import PathLike
from pathlib import Path

from app.envs.base import (
    Environment,
    EnvSpecError,
    GroundTruth,
    Observability,
    Observation,
    OracleGoal,
    StepResult,
)
from app.envs.registry import register
from app.envs.task_text import goal_to_text
from app.pddl.grounding import ObjectTable, State
from app.pddl.model import OBJECT, Atom, Domain, GroundAction, Problem, TypedName
from app.pddl.parser import parse_domain, parse_problem
from app.pddl.simulator import Simulator, SimulatorError

__all__ = ["MASK_PREDICATE_LIMIT", "PddlEnvironment", "make_pddl_environment"]

MASK_PREDICATE_LIMIT = 200_000

_Slots = tuple[tuple[str, ...], ...]


class _AtomSpace:
    """Every well-typed ground atom, numbered without being materialised."""

    def __init__(self, domain: Domain, objects: ObjectTable, limit: int) -> None:
        self.limit = limit
        self._blocks: list[tuple[str, _Slots]] = []
        self._starts: list[int] = []
        self._big: list[tuple[str, _Slots, int]] = []
        self.size = 0
        for predicate in domain.predicates:
            slots = tuple(objects.of_types(p.types) for p in predicate.parameters)
            count = math.prod(len(s) for s in slots)
            if count > limit:
                self._big.append((predicate.name, slots, count))
            elif count:
                self._blocks.append((predicate.name, slots))
                self._starts.append(self.size)
                self.size += count

    @staticmethod
    def _decode(predicate: str, slots: _Slots, index: int) -> Atom:
        args: list[str] = []
        for slot in reversed(slots):
            index, position = divmod(index, len(slot))
            args.append(slot[position])
        return Atom(predicate, tuple(reversed(args)))

    def _atom(self, index: int) -> Atom:
        block = bisect_right(self._starts, index) - 1
        predicate, slots = self._blocks[block]
        return self._decode(predicate, slots, index - self._starts[block])

    def hide(self, rng: random.Random, state: State, fraction: float) -> frozenset[Atom]:
        """``round(fraction * population)`` atoms drawn uniformly from the population."""
        extra: list[Atom] = []
        for predicate, slots, count in self._big:
            true = sorted((a for a in state if a.predicate == predicate), key=lambda a: a.args)
            seen = set(true)
            sample = (
                self._decode(predicate, slots, i) for i in rng.sample(range(count), self.limit)
            )
            extra += true + [a for a in sample if a not in seen]
        population = self.size + len(extra)
        chosen = rng.sample(range(population), round(fraction * population))
        return frozenset(self._atom(i) if i < self.size else extra[i - self.size] for i in chosen)


def _visible_objects(domain: Domain, problem: Problem, table: ObjectTable) -> tuple[TypedName, ...]:
    declared: dict[str, list[str]] = {name: [] for name in table.names}
    for obj in (*problem.objects, *domain.constants):
        declared[obj.name].extend(t for t in obj.types if t not in declared[obj.name])
    # A constant the domain declared as a plain object and the problem as a tool is a tool
    # (``object`` next to another type says nothing, and planners reject the ``either``).
    return tuple(
        TypedName(name, tuple(t for t in types if t != OBJECT) if len(types) > 1 else tuple(types))
        for name, types in declared.items()
    )


def _check_options(observability: object, mask_fraction: object, seed: object) -> Observability:
    values = {o.value for o in Observability}
    if not isinstance(observability, str) or observability.lower() not in values:
        accepted = ", ".join(repr(o.value) for o in Observability)
        raise EnvSpecError(
            f"option 'observability' must be one of {accepted}, got {observability!r}"
        )
    if isinstance(mask_fraction, bool) or not isinstance(mask_fraction, int | float):
        raise EnvSpecError(f"option 'mask_fraction' must be a number, got {mask_fraction!r}")
    if not 0 <= mask_fraction < 1:
        raise EnvSpecError(f"option 'mask_fraction' must be in [0, 1), got {mask_fraction!r}")
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise EnvSpecError(f"option 'seed' must be an integer, got {seed!r}")
    return Observability(observability.lower())


class PddlEnvironment(Environment):
    """A PDDL task acted out by the ground-truth simulator, observed fully or masked."""

    name = "pddl"

    def __init__(
        self,
        domain: Domain,
        problem: Problem,
        *,
        observability: Observability | str = Observability.FULL,
        mask_fraction: float = 0.2,
        seed: int = 0,
    ) -> None:
        super().__init__()
        if not domain.actions:
            raise EnvSpecError(
                f"the domain {domain.name!r} has no actions: an environment needs at least "
                "one action to act with"
            )
        self.observability = _check_options(observability, mask_fraction, seed)
        self._domain = domain
        self._problem = problem
        self._simulator = Simulator(domain, problem)
        self._skeleton = domain.skeleton()
        self._task_text = goal_to_text(problem.goal)
        self._objects = _visible_objects(domain, problem, self._simulator.objects)
        self._mask_fraction = float(mask_fraction)
        self._seed = seed
        self._counter = 0
        self._space: _AtomSpace | None = None
        self._state: State = self._simulator.initial_state

    @classmethod
    def from_text(
        cls,
        domain_text: str,
        problem_text: str,
        *,
        observability: Observability | str = Observability.FULL,
        mask_fraction: float = 0.2,
        seed: int = 0,
    ) -> PddlEnvironment:
        """Parse both files (PDDL errors propagate as the parser's ``PDDLError``s)."""
        domain = parse_domain(domain_text)
        problem = parse_problem(problem_text, domain)
        return cls(
            domain, problem, observability=observability, mask_fraction=mask_fraction, seed=seed
        )

    # -- acting

    def _observe(self) -> Observation:
        counter = self._counter
        self._counter += 1
        if self.observability is Observability.FULL:
            return Observation(self._objects, self._state)
        if self._space is None:
            self._space = _AtomSpace(self._domain, self._simulator.objects, MASK_PREDICATE_LIMIT)
        rng = random.Random(f"psalm-v/pddl-mask/{self._seed}/{counter}")
        hidden = self._space.hide(rng, self._state, self._mask_fraction)
        return Observation(self._objects, self._state - hidden, hidden)

    def _reset(self, seed: int | None) -> Observation:
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, int):
                raise TypeError(f"reset() takes an integer seed, got {seed!r}")
            self._seed = seed
            self._counter = 0
        self._state = self._simulator.initial_state
        return self._observe()

    def _step(self, action: GroundAction) -> StepResult:
        well_formed = isinstance(action.name, str) and all(isinstance(a, str) for a in action.args)
        try:
            if well_formed and self._simulator.is_applicable(self._state, action):
                self._state = self._simulator.apply(self._state, action)
        except SimulatorError:  # unknown name, arity, object or type: a silent no-op
            pass
        done = self._simulator.goal_reached(self._state)
        return StepResult(self._observe(), done)

    # -- what the learner is given

    def skeleton(self) -> Domain:
        return self._skeleton

    @property
    def task_text(self) -> str:
        return self._task_text

    def oracle_goal(self) -> OracleGoal:
        return OracleGoal(self._problem.goal)

    # -- evaluation only

    def ground_truth(self) -> GroundTruth:
        """FOR EVALUATION ONLY. THE LEARNER MUST NEVER CALL THIS.

        The full ground-truth domain (preconditions and effects) and problem (init, goal).
        """
        return GroundTruth(self._domain, self._problem)


# --------------------------------------------------------------------------- registry


def _pddl_source(kind: str, text: object, path: object) -> tuple[str, str]:
    """The PDDL text of option ``kind`` (or ``kind_path``) and a source name for errors."""
    if (text is None) == (path is None):
        which = "both" if text is not None else "neither"
        raise EnvSpecError(
            f"environment 'pddl' needs exactly one of option {kind!r} (PDDL text) or "
            f"'{kind}_path' (a file), got {which}"
        )
    if text is not None:
        if not isinstance(text, str):
            raise EnvSpecError(f"option {kind!r} must be PDDL text, got {type(text).__name__}")
        return text, kind  # errors name the option the text came in
    if not isinstance(path, str | PathLike):
        raise EnvSpecError(f"option '{kind}_path' must be a file path, got {type(path).__name__}")
    file = Path(path)
    try:
        return file.read_text(encoding="utf-8"), str(file)
    except (OSError, UnicodeDecodeError) as exc:
        raise EnvSpecError(f"option '{kind}_path': cannot read {file}: {exc}") from exc


@register("pddl")
def make_pddl_environment(
    *,
    domain: str | None = None,
    domain_path: str | PathLike[str] | None = None,
    problem: str | None = None,
    problem_path: str | PathLike[str] | None = None,
    observability: Observability | str = Observability.FULL,
    mask_fraction: float = 0.2,
    seed: int = 0,
) -> PddlEnvironment:
    """Options: ``domain`` (PDDL text) or ``domain_path``, ``problem`` or ``problem_path``,
    ``observability`` ("full" | "masked"), ``mask_fraction`` (0 <= f < 1), ``seed`` (int).

    Option values are checked here (they arrive from configuration, untyped)."""
    _check_options(observability, mask_fraction, seed)
    domain_text, domain_source = _pddl_source("domain", domain, domain_path)
    problem_text, problem_source = _pddl_source("problem", problem, problem_path)
    parsed_domain = parse_domain(domain_text, source=domain_source)
    parsed_problem = parse_problem(problem_text, parsed_domain, source=problem_source)
    return PddlEnvironment(
        parsed_domain,
        parsed_problem,
        observability=observability,
        mask_fraction=mask_fraction,
        seed=seed,
    )
