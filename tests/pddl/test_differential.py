"""Differential tests: Fast Downward's plans, the simulator and VAL, on every benchmark.

(a) Fast Downward (lama-first) solves every benchmark problem and the simulator replays the
    plan to the goal.
(b) VAL (:mod:`tests.referee`) and :func:`validate_plan` agree on those plans and on three
    seeded mutations of each: a step dropped, two adjacent steps swapped, one argument of one
    step replaced by another object (of the parameter's type when there is one).
(c) Random applicable walks from the simulator are executable for VAL, end in the same state.
(d) Such a walk plus one random well-typed step: VAL and the simulator agree on that step.

"Agree" is strict: same ``valid``, same 0-based ``failed_step`` (VAL's is recovered from its
``Checking next happening (time N)`` lines, or from the step its type report names), same
``goal_reached`` whenever VAL checked the goal, and the same state after every executed step
(VAL's rebuilt from the ``Deleting``/``Adding`` lines of ``Validate -v``).

Domains where VAL cannot referee are listed, with the reason, in ``referee.VAL_UNUSABLE``;
their cases are strict xfails, never silent skips.

One known divergence, kept out of the generated cases and pinned by
``test_known_divergence_undefined_action_cost``: a ground action whose cost reads a numeric
fluent the problem leaves undefined (alfred's ``(gotolocation ?a ?l ?l)`` increases total-cost
by ``(distance ?l ?l)``, which no alfred problem defines). VAL (PDDL 2.1) fails the plan at
that step; the simulator ignores costs and applies it (a no-op); Fast Downward's translator
drops it as a no-op before instantiating its cost.
"""

from __future__ import annotations

import random
import warnings
from functools import cache
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.pddl.errors import PDDLWarning
from app.pddl.grounding import Grounder, ObjectTable, State
from app.pddl.model import Domain, FunctionTerm, GroundAction, Increase, Plan, Problem
from app.pddl.parser import parse_domain, parse_problem
from app.pddl.simulator import PlanValidation, Simulator, SimulatorError, validate_plan
from app.pddl.walk import effect_nodes
from app.planner import PlannerResult, plan
from tests.conftest import BENCHMARKS, benchmark_problems
from tests.referee import UNDEFINED_FLUENT, VAL_UNUSABLE, RefereeUnavailable, Verdict, judge

PLANNER_SEARCH = "lama-first"
PLANNER_TIMEOUT_S = 30.0

# --------------------------------------------------------------------------- shared, cached


@cache
def load(domain_path: Path, problem_path: Path) -> tuple[Domain, Problem]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PDDLWarning)  # the tolerated IPC quirks
        domain = parse_domain(domain_path.read_text(), source=str(domain_path))
        problem = parse_problem(problem_path.read_text(), domain, source=str(problem_path))
    return domain, problem


@cache
def fd_plan(domain_path: Path, problem_path: Path) -> PlannerResult:
    """Fast Downward's plan, once per session: (a) and (b) share it."""
    domain, problem = load(domain_path, problem_path)
    return plan(domain, problem, timeout_s=PLANNER_TIMEOUT_S, search=PLANNER_SEARCH)


@cache
def simulator(domain_path: Path, problem_path: Path) -> Simulator:
    return Simulator(*load(domain_path, problem_path))


@cache
def well_typed(domain_path: Path, problem_path: Path) -> tuple[GroundAction, ...]:
    """Every well-typed ground action but those with an undefined cost (known divergence)."""
    domain, problem = load(domain_path, problem_path)
    return tuple(
        a
        for a in Grounder(domain, problem).well_typed()
        if not reads_undefined_fluent(domain, problem, a)
    )


def case_id(domain_path: Path, problem_path: Path) -> str:
    return f"{domain_path.parent.name}/{problem_path.stem}"


def val_marks(domain_name: str) -> list[pytest.MarkDecorator]:
    """A strict xfail for a domain VAL cannot referee (``referee.VAL_UNUSABLE``)."""
    reason = VAL_UNUSABLE.get(domain_name)
    if reason is None:
        return []
    return [pytest.mark.xfail(reason=f"VAL: {reason}", raises=RefereeUnavailable, strict=True)]


def cases(*, refereed: bool) -> list[object]:
    """Every benchmark problem; with ``refereed``, VAL_UNUSABLE domains are strict xfails."""
    return [
        pytest.param(
            domain_path,
            problem_path,
            id=case_id(domain_path, problem_path),
            marks=val_marks(domain_path.parent.name) if refereed else [],
        )
        for domain_path, problem_path in benchmark_problems()
    ]


def reads_undefined_fluent(domain: Domain, problem: Problem, step: GroundAction) -> bool:
    """Whether ``step``'s cost (an ``increase`` by a function term) reads a numeric fluent
    the problem's :init leaves undefined: the known divergence (see the module docstring).
    A term over a variable the step's arguments do not bind counts as undefined."""
    action = domain.action(step.name)
    bindings = dict(zip((p.name for p in action.parameters), step.args, strict=True))
    defined = {head for head, _ in problem.numeric_init}
    for node, _ in effect_nodes(action.effect):
        if isinstance(node, Increase) and isinstance(node.amount, FunctionTerm):
            args = tuple(bindings.get(a, a) for a in node.amount.args)
            if FunctionTerm(node.amount.name, args) not in defined:
                return True
    return False


def trajectory(sim: Simulator, steps: Plan) -> list[State]:
    """The simulator's state after each step, up to the first step it cannot execute."""
    states: list[State] = []
    state = sim.initial_state
    for step in steps:
        try:
            state = sim.apply(state, step)
        except SimulatorError:
            break
        states.append(state)
    return states


def disagreement(sim: Simulator, steps: Plan, ours: PlanValidation, val: Verdict) -> str | None:
    """Why VAL and the simulator disagree on ``steps``, or ``None`` when they agree."""
    if val.reason == UNDEFINED_FLUENT:
        return f"VAL: step {val.failed_step} reads an undefined numeric fluent (known divergence)"
    if ours.valid != val.valid:
        return f"valid: simulator {ours.valid} ({ours.reason}), VAL {val.valid}"
    if ours.failed_step != val.failed_step:
        return f"failed step: simulator {ours.failed_step} ({ours.reason}), VAL {val.failed_step}"
    if val.goal_reached is not None and val.goal_reached != ours.goal_reached:
        return f"goal reached: simulator {ours.goal_reached}, VAL {val.goal_reached}"
    if val.effects is not None:
        theirs = val.states(sim.initial_state)
        mine = trajectory(sim, steps)
        if len(theirs) != len(mine):
            return f"steps executed: simulator {len(mine)}, VAL {len(theirs)}"
        for index, (a, b) in enumerate(zip(mine, theirs, strict=True)):
            if a != b:
                only_sim = sorted(map(str, a - b))
                only_val = sorted(map(str, b - a))
                return (
                    f"state after step {index} ({steps.steps[index]}): only in the simulator's "
                    f"{only_sim}, only in VAL's {only_val}"
                )
    return None


def describe(steps: Plan) -> str:
    return " ".join(map(str, steps.steps)) or "(empty plan)"


# --------------------------------------------------------------------------- (a) planner


@pytest.mark.slow
@pytest.mark.parametrize(("domain_path", "problem_path"), cases(refereed=False))
def test_fast_downward_plan_replays_to_the_goal(domain_path: Path, problem_path: Path) -> None:
    result = fd_plan(domain_path, problem_path)
    assert result.solved, f"{result.status}: {result.message}"
    assert result.plan is not None
    check = validate_plan(*load(domain_path, problem_path), result.plan)
    assert check.valid, check.reason


# --------------------------------------------------------------------------- (b) VAL vs simulator


def mutations(
    rng: random.Random, domain: Domain, problem: Problem, objects: ObjectTable, steps: Plan
) -> list[tuple[str, Plan]]:
    """Up to three labelled variants of ``steps``: drop, swap, wrong argument. The wrong
    argument never makes a step whose cost is undefined (the known divergence)."""
    plan_steps = list(steps.steps)
    out: list[tuple[str, Plan]] = []
    if plan_steps:
        i = rng.randrange(len(plan_steps))
        out.append((f"step {i} dropped", Plan(tuple(plan_steps[:i] + plan_steps[i + 1 :]))))
    pairs = [i for i in range(len(plan_steps) - 1) if plan_steps[i] != plan_steps[i + 1]]
    if pairs:
        i = rng.choice(pairs)
        swapped = [*plan_steps]
        swapped[i], swapped[i + 1] = swapped[i + 1], swapped[i]
        out.append((f"steps {i} and {i + 1} swapped", Plan(tuple(swapped))))
    with_args = [i for i, s in enumerate(plan_steps) if s.args]
    if with_args:
        i = rng.choice(with_args)
        step = plan_steps[i]
        k = rng.randrange(len(step.args))
        wanted = domain.action(step.name).parameters[k].types

        def replaced(obj: str) -> GroundAction:
            return GroundAction(step.name, (*step.args[:k], obj, *step.args[k + 1 :]))

        def usable(names: tuple[str, ...]) -> list[str]:
            return [
                o
                for o in names
                if o != step.args[k] and not reads_undefined_fluent(domain, problem, replaced(o))
            ]

        pool, kind = usable(objects.of_types(wanted)), "same-type"
        if not pool:
            pool, kind = usable(objects.names), "other-type"
        if pool:
            new = rng.choice(pool)
            changed = [*plan_steps]
            changed[i] = replaced(new)
            out.append((f"step {i} argument {k} -> {new} ({kind})", Plan(tuple(changed))))
    return out


@pytest.mark.slow
@pytest.mark.parametrize(("domain_path", "problem_path"), cases(refereed=True))
def test_val_agrees_with_the_simulator(domain_path: Path, problem_path: Path) -> None:
    result = fd_plan(domain_path, problem_path)
    if result.plan is None:
        pytest.skip(f"no Fast Downward plan ({result.status}); test_fast_downward_* fails for it")
    domain, problem = load(domain_path, problem_path)
    sim = simulator(domain_path, problem_path)
    rng = random.Random(case_id(domain_path, problem_path))
    variants = [
        ("the plan", result.plan),
        *mutations(rng, domain, problem, sim.objects, result.plan),
    ]
    problems: list[str] = []
    for label, steps in variants:
        ours = validate_plan(domain, problem, steps)
        why = disagreement(sim, steps, ours, judge(domain, problem, steps))
        if why:
            problems.append(f"{label}: {why}\n    plan: {describe(steps)}")
    assert not problems, "VAL and the simulator disagree:\n" + "\n".join(problems)


# --------------------------------------------------------------------------- (c), (d) walks

WALK_DOMAINS = [
    "blocksworld",
    "gripper",
    "logistics",
    "storage",
    "briefcaseworld",
    "miconic-simpleadl",
    "miconic-fulladl",
    "schedule",
    "alfred",  # ADL with quantified goals, numeric costs and problem-declared constants
    "tyreworld",  # constants used in the domain, declared only in the problems
]
MAX_WALK = 15

walk_settings = settings(
    max_examples=15,
    derandomize=True,  # same examples on every run
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def walk_cases() -> list[object]:
    return [pytest.param(name, id=name, marks=val_marks(name)) for name in WALK_DOMAINS]


def draw_walk(data: st.DataObject, domain_name: str) -> tuple[Path, Path, Plan]:
    """A benchmark problem of ``domain_name`` and a random walk of applicable actions."""
    folder = BENCHMARKS / domain_name
    problem_path = data.draw(st.sampled_from(sorted(folder.glob("p*.pddl"))), label="problem")
    domain_path = folder / "domain.pddl"
    sim = simulator(domain_path, problem_path)
    domain, problem = load(domain_path, problem_path)
    length = data.draw(st.integers(0, MAX_WALK), label="length")
    state = sim.initial_state
    steps: list[GroundAction] = []
    for _ in range(length):
        options = [
            a for a in sim.applicable(state) if not reads_undefined_fluent(domain, problem, a)
        ]
        if not options:
            break
        action = data.draw(st.sampled_from(options))
        state = sim.apply(state, action)
        steps.append(action)
    return domain_path, problem_path, Plan(tuple(steps))


@pytest.mark.parametrize("domain_name", walk_cases())
@walk_settings
@given(data=st.data())
def test_random_walks_execute_in_val(domain_name: str, data: st.DataObject) -> None:
    domain_path, problem_path, walk = draw_walk(data, domain_name)
    domain, problem = load(domain_path, problem_path)
    sim = simulator(domain_path, problem_path)
    val = judge(domain, problem, walk)
    # Every step applicable for VAL: it got to the goal check (goal_reached is not None).
    assert val.failed_step is None and val.goal_reached is not None, (
        f"VAL rejects a simulator walk at step {val.failed_step}: {describe(walk)}"
    )
    ours = validate_plan(domain, problem, walk)
    assert ours.failed_step is None
    why = disagreement(sim, walk, ours, val)
    assert why is None, f"{why}\n    walk: {describe(walk)}"


@pytest.mark.parametrize("domain_name", walk_cases())
@walk_settings
@given(data=st.data())
def test_a_random_step_after_a_walk(domain_name: str, data: st.DataObject) -> None:
    """Mostly inapplicable steps: negative, disjunctive and quantified preconditions judged
    on states the walks reach."""
    domain_path, problem_path, walk = draw_walk(data, domain_name)
    domain, problem = load(domain_path, problem_path)
    extra = data.draw(st.sampled_from(well_typed(domain_path, problem_path)), label="extra")
    steps = Plan((*walk.steps, extra))
    ours = validate_plan(domain, problem, steps)
    val = judge(domain, problem, steps)
    why = disagreement(simulator(domain_path, problem_path), steps, ours, val)
    assert why is None, f"{why}\n    plan: {describe(steps)}"


# --------------------------------------------------------------------------- known divergence


def test_known_divergence_undefined_action_cost() -> None:
    """VAL fails a step whose cost fluent is undefined; the simulator applies it (see the
    module docstring). If this starts failing, one side changed: update the docstring."""
    folder = BENCHMARKS / "alfred"
    domain, problem = load(folder / "domain.pddl", folder / "p01.pddl")
    sim = Simulator(domain, problem)
    here = next(a.args[1] for a in sim.initial_state if a.predicate == "atlocation")
    stay = GroundAction("gotolocation", ("agent1", here, here))
    assert reads_undefined_fluent(domain, problem, stay)
    steps = Plan((stay,))
    assert validate_plan(domain, problem, steps).failed_step is None
    assert sim.apply(sim.initial_state, stay) == sim.initial_state
    val = judge(domain, problem, steps)
    assert (val.valid, val.failed_step, val.reason) == (False, 0, UNDEFINED_FLUENT)
