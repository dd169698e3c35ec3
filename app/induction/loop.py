"""The PSALM-V loop (DESIGN.md section 2) as one pure step function per phase.

``advance(state, world)`` runs the phase ``state.phase`` names and returns the next state and
a record of what happened. The state is serialisable (``LoopState.to_json``), so a caller
(the CLI, a Celery task) may persist it after any step and resume later; ``World`` holds
what cannot be serialised: the environment and the modules.

    init -> sample -> execute -> check -> predict -> update -> validate -> sample ...
                                    \\-> (problem file corrected) -> sample
    validate finds a plan -> execute it -> check -> predict -> update -> sample
"""

from __future__ import annotations

import hashlib
import random
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from app.belief import Belief, literal_key, to_domain
from app.envs.base import Environment, EnvironmentUnavailableError, OracleGoal
from app.induction.evidence import Snapshot, Transition
from app.induction.lifting import Literal
from app.induction.modules import (
    PLANNED,
    ErrorPredictor,
    GoalGenerator,
    ModuleError,
    ProblemChecker,
    ProblemInitializer,
    SamplingContext,
    SemanticsGenerator,
    Trajectory,
    TrajectorySampler,
)
from app.induction.persistence import PersistentViews
from app.induction.state import LoopConfig, LoopState, Phase, Status
from app.induction.symbolic.guess import (
    coincidences,
    guessed_actions,
    not_needed_to_undo,
    without,
)
from app.induction.symbolic.problem import with_first_sight
from app.induction.symbolic.semantics import SemanticsProposal
from app.llm.calls import LLMCaller
from app.pddl.grounding import universe
from app.pddl.model import TRUE, Atom, Domain, GroundAction, Problem
from app.pddl.simulator import Simulator, SimulatorError
from app.pddl.writer import write_action
from app.planner import PlannerStatus, plan

MAX_STUCK = 2


@dataclass
class World:
    """What a step needs besides the state: the environment and the six modules."""

    env: Environment
    skeleton: Domain
    problem_init: ProblemInitializer
    goal_generator: GoalGenerator
    sampler: TrajectorySampler
    checker: ProblemChecker
    error_predictor: ErrorPredictor
    semantics: SemanticsGenerator
    cache: dict[tuple[int, object], SemanticsProposal] = field(default_factory=dict)
    views: PersistentViews | None = None  # hidden atoms read from neighbouring views
    caller: LLMCaller | None = None  # the LLM backends' calls, for the record and the costs


Record = dict[str, Any]


def start(config: LoopConfig) -> LoopState:
    return LoopState(config=config)


def advance(state: LoopState, world: World) -> tuple[LoopState, Record]:
    """Run one step of the loop."""
    if state.finished:
        return state, {"phase": "done"}
    started = time.monotonic()
    step = _STEPS[state.phase]
    try:
        new_state, record = step(state, world)
    except (ModuleError, EnvironmentUnavailableError) as exc:
        # A module or environment that cannot do its part ends the run with its reason; the
        # state is the one before the step, so nothing recorded is lost.
        message = f"{state.phase} step: {exc}"
        new_state, record = _finish(state, Status.FAILED, message), {"failed": str(exc)}
    elapsed = time.monotonic() - started
    record = {"phase": str(state.phase), "iteration": state.iteration, **record}
    new_state = new_state.evolve(wall_s=state.wall_s + elapsed, records=(*state.records, record))
    over_time = new_state.wall_s > state.config.max_wall_s
    if new_state.status is Status.RUNNING and not new_state.finished and over_time:
        new_state = _end(new_state, Status.EXHAUSTED, "wall-time budget spent")
    return new_state, record


def run(
    state: LoopState,
    world: World,
    on_step: Callable[[LoopState, Record], None] | None = None,
) -> LoopState:
    while not state.finished:
        state, record = advance(state, world)
        if on_step is not None:
            on_step(state, record)
    return state


def replay_environment(state: LoopState, env: Environment) -> None:
    """Bring a fresh environment to where ``state`` left it: reset, replay since the reset."""
    if state.phase is Phase.INIT:
        return
    env.reset(_reset_seed(state.config, state.nr))
    for action in state.since_reset:
        env.step(action)


# --------------------------------------------------------------------------- helpers


def _finish(state: LoopState, status: Status, message: str) -> LoopState:
    return state.evolve(phase=Phase.DONE, status=status, message=message, trajectory=None)


def _end(state: LoopState, status: Status, message: str) -> LoopState:
    """A run out of budget or of things to try; one that reached the goal on the way (and
    explored on after it) has succeeded."""
    if state.solution is not None:
        return _finish(state, Status.SUCCEEDED, f"goal reached, then exploration ended: {message}")
    return _finish(state, status, message)


def _over_horizon(env: Environment, steps_since_reset: int) -> bool:
    """Whether a goal reached after this many steps since the reset is too late for the
    environment's own success measure (see ``Environment.episode_horizon``)."""
    horizon = env.episode_horizon
    return horizon is not None and not env.reset_free and steps_since_reset > horizon


def _reset_seed(config: LoopConfig, resets: int) -> int:
    return config.seed * 1009 + resets


def _rng(state: LoopState, salt: int) -> random.Random:
    return random.Random(f"{state.config.seed}/{state.iteration}/{salt}/{len(state.transitions)}")


def _objects(world: World, problem: Problem) -> dict[str, tuple[str, ...]]:
    return universe(world.skeleton, problem)


def evidence(state: LoopState, world: World) -> tuple[Transition, ...]:
    """The transitions as the modules read them: as observed, or with the views filled
    in by persistence (the observed ones stay what is stored and audited)."""
    if world.views is None:
        return state.transitions
    return world.views.of(state.transitions)


def _successes_seen_later(state: LoopState, world: World) -> int:
    """How many transitions that changed nothing visible the filled views show to have
    succeeded."""
    if world.views is None:
        return 0
    read = evidence(state, world)
    return sum(
        f.succeeded and not t.succeeded for t, f in zip(state.transitions, read, strict=True)
    )


def proposal_of(state: LoopState, world: World) -> SemanticsProposal:
    """The semantics proposed from every transition so far and the predicted error, computed
    once for each: within a run transitions only grow, so their count identifies them (a
    World serves one run)."""
    assert state.problem is not None
    # A generator that does not read the predicted error (the symbolic one) gives the same
    # proposal before and after error prediction: computed once per transition then.
    reads_error = getattr(world.semantics, "reads_error", True)
    key = (len(state.transitions), state.error if reads_error else None)
    if key not in world.cache:
        world.cache[key] = world.semantics.propose(
            world.skeleton, evidence(state, world), _objects(world, state.problem), state.error
        )
    return world.cache[key]


def planning_problem(state: LoopState) -> Problem:
    assert state.problem is not None
    return replace(state.problem, init=state.estimate)


def believed_domain(state: LoopState, world: World) -> Domain:
    assert state.belief is not None
    return to_domain(world.skeleton, state.belief.most_likely())


@dataclass(frozen=True)
class Reported:
    """The domain a run reports (and is scored on), the believed one it was read from, and
    what was read from names."""

    learned: Domain  # the believed domain, as learned
    domain: Domain  # the reported one: ``learned`` when nothing was read from names
    guessed: tuple[str, ...] = ()  # actions never seen to work, guessed whole (guess.py)
    dropped: dict[str, tuple[str, ...]] = field(default_factory=dict)  # literals read as needless


def reported_domain(state: LoopState, world: World) -> Reported:
    """The believed domain, and where the config asks for it and the semantics are the
    symbolic backend's, read with the skeleton's names where the data leaves a choice
    (guess.py): coincidental capabilities dropped, and literals an undoing does not need, a
    guess for each action it learned nothing of. The loop plans only with the believed domain."""
    believed = believed_domain(state, world)
    if not state.config.guess_from_names or not getattr(world.semantics, "reads_names", False):
        return Reported(believed, believed)
    hypotheses = proposal_of(state, world).hypotheses
    confirmed = {name: h.confirmed for name, h in hypotheses.items()}
    dropped = coincidences(believed, confirmed)
    for name, literals in not_needed_to_undo(believed, state.transitions, confirmed).items():
        dropped[name] = tuple(dict.fromkeys((*dropped.get(name, ()), *literals)))
    pruned = to_domain(believed, without(believed, dropped))
    guesses = guessed_actions(pruned)
    return Reported(
        believed,
        to_domain(pruned, guesses),
        tuple(sorted(guesses)),
        {name: tuple(str(lit) for lit in literals) for name, literals in dropped.items()},
    )


def _apply_effects(
    domain: Domain, problem: Problem, state: frozenset[Atom], action: GroundAction
) -> frozenset[Atom]:
    """The state after an action seen to succeed: its believed effects, applied whatever
    the believed preconditions say (they are wrong if they disagree with the success)."""
    skeleton_action = domain.action(action.name)
    unconditional = replace(domain, actions=(replace(skeleton_action, precondition=TRUE),))
    simulator = Simulator(unconditional, replace(problem, init=state))
    try:
        return simulator.apply(state, action)
    except SimulatorError:  # a malformed action: nothing to predict
        return state


# --------------------------------------------------------------------------- steps


def _init(state: LoopState, world: World) -> tuple[LoopState, Record]:
    observation = world.env.reset(_reset_seed(state.config, 0))
    try:
        oracle: OracleGoal | None = world.env.oracle_goal()
    except NotImplementedError:
        oracle = None
    goal = world.goal_generator.generate(world.env.task_text, world.skeleton, oracle)
    problem = world.problem_init.initial_problem(world.skeleton, observation, goal)
    snap = Snapshot.of(observation)
    # The environment's survey (exploring a partially seen home first): its observations
    # make the semantic map, what they show of the initial state goes into the problem file.
    current, estimate, transitions = snap, problem.init, []
    for action in world.env.survey()[: state.config.max_steps]:
        after = Snapshot.of(world.env.step(action).observation)
        transitions.append(Transition(action, current, after))
        estimate = after.true_atoms | (estimate & after.hidden)
        current = after
    if transitions:
        problem = with_first_sight(problem, snap, transitions)
    new = state.evolve(
        phase=Phase.SAMPLE,
        goal=goal,
        problem=problem,
        initial=snap,
        current=current,
        estimate=estimate,
        transitions=tuple(transitions),
        since_reset=tuple(t.action for t in transitions),
        nes=len(transitions),
        belief=Belief.empty(world.skeleton),
    )
    record = {
        "objects": len(problem.objects),
        "init_atoms": len(problem.init),
        "hidden": len(snap.hidden),
        "survey": len(transitions),
        "goal_source": goal.source,
    }
    return new, record


def _sample(state: LoopState, world: World) -> tuple[LoopState, Record]:
    iteration = state.iteration + 1
    if iteration > state.config.max_iterations:
        return _end(state, Status.EXHAUSTED, "iteration budget spent"), {}
    state = state.evolve(iteration=iteration, validating=False, last_failure=None)
    if world.env.reset_free:
        state = _rebuilt_from_observation(state)
    assert state.belief is not None
    # Once the goal was reached (exploring on after it), only learning is left to do.
    key = model_key(state)
    plan_first = state.solution is None and key != state.failed_model
    optimistic = state.solution is None and key != state.optimism_tried
    context = SamplingContext(
        skeleton=world.skeleton,
        problem=planning_problem(state),
        belief=state.belief,
        transitions=evidence(state, world),
        proposal=proposal_of(state, world),
        seed=_rng(state, 1).randrange(2**31),
        prospection=state.config.prospection,
        planner_timeout_s=state.planner_limit_s,
        horizon=state.config.horizon,
        plan_first=plan_first,
        optimistic=optimistic,
        initial=None if world.env.reset_free or state.problem is None else state.problem.init,
    )
    trajectory = world.sampler.sample(context)
    # Any planner call that ran out of time halves the next limit; a plan found restores W.
    timeouts = 0 if trajectory.source in PLANNED else state.planner_timeouts
    state = state.evolve(planner_timeouts=timeouts + trajectory.planner_timeouts)
    if trajectory.source in ("explore", "optimistic-plan"):
        # The believed domain had no plan, and optimism was tried: neither is worth asking
        # again until the model changes (validation's planner failing on the believed
        # domain leaves the optimistic plan still to try).
        if plan_first:
            state = state.evolve(failed_model=key)
        if optimistic:
            state = state.evolve(optimism_tried=key)
    record: Record = {"source": trajectory.source, "actions": [str(a) for a in trajectory.actions]}
    if trajectory.note:
        record["why"] = trajectory.note  # the explorer's reason, for the audit
    if trajectory.planner_timeouts:
        record["planner_timeouts"] = trajectory.planner_timeouts
        record["limit_s"] = context.planner_timeout_s
    if trajectory.actions:
        return state.evolve(phase=Phase.EXECUTE, trajectory=trajectory, stuck=0), record
    if state.stuck >= MAX_STUCK:
        return _end(
            state, Status.FAILED, "nothing left to try: no plan, no informative action"
        ), record
    if world.env.reset_free:  # no reset to fall back on: sample again from here
        return state.evolve(stuck=state.stuck + 1), {**record, "reset": False}
    return _reset(state, world), {**record, "reset": True}


def _rebuilt_from_observation(state: LoopState) -> LoopState:
    """Reset-free: the problem file's init is what is believed true now, and the
    observation now is the one the checker compares against (appendix A)."""
    assert state.problem is not None
    return state.evolve(problem=replace(state.problem, init=state.estimate), initial=state.current)


def _reset(state: LoopState, world: World) -> LoopState:
    """Back to the initial state (counts in NR); the problem file stays."""
    nr = state.nr + 1
    observation = world.env.reset(_reset_seed(state.config, nr))
    snap = Snapshot.of(observation)
    assert state.problem is not None
    # What this reset shows of the initial state corrects the problem file.
    problem = replace(state.problem, init=snap.true_atoms | (state.problem.init & snap.hidden))
    return state.evolve(
        phase=Phase.SAMPLE,
        nr=nr,
        since_reset=(),
        initial=snap,
        current=snap,
        problem=problem,
        estimate=problem.init,
        stuck=state.stuck + 1,
        trajectory=None,
    )


def _execute(state: LoopState, world: World) -> tuple[LoopState, Record]:
    assert state.trajectory is not None and state.current is not None
    likely = believed_domain(state, world)
    problem = planning_problem(state)
    current, estimate = state.current, state.estimate
    transitions, since_reset = list(state.transitions), list(state.since_reset)
    nes, failure, done, executed = state.nes, None, False, 0
    solution, goal_nes = state.solution, state.goal_nes
    stepwise = state.config.stepwise_check or world.env.reset_free
    surprise: list[str] = []
    late = False
    for action in state.trajectory.actions:
        if nes >= state.config.max_steps:
            break
        result = world.env.step(action)
        nes += 1
        executed += 1
        after = Snapshot.of(result.observation)
        transition = Transition(action, current, after)
        transitions.append(transition)
        since_reset.append(action)
        if stepwise and transition.succeeded:
            surprise = _surprise(likely, problem, estimate, transition)
        estimate = _next_estimate(state.config, likely, problem, estimate, transition, after)
        current = after
        if result.done and solution is None:
            if _over_horizon(world.env, len(since_reset)):
                # Reached too long after the reset for the environment's measure to count
                # it: validation plans the goal run again from a reset.
                late = True
                break
            done = True
            recent = transitions[len(transitions) - len(since_reset) :]
            solution, goal_nes = tuple(t.action for t in recent if t.succeeded), nes
            if not state.config.explore_after_goal:
                break
        if not transition.succeeded:
            failure = transition
            break
        if surprise:  # the rest of the plan assumed what did not happen
            break
    new = state.evolve(
        phase=Phase.CHECK,
        current=current,
        estimate=estimate,
        transitions=tuple(transitions),
        since_reset=tuple(since_reset),
        nes=nes,
        last_failure=failure,
        trajectory=None,
        solution=solution,
        goal_nes=goal_nes,
    )
    record = {
        "executed": executed,
        "failed_at": executed - 1 if failure else None,
        "validating": state.validating,
        "done": done,
        **({"late_goal": True} if late else {}),
        **({"unexpected": surprise, "unexpected_at": executed - 1} if surprise else {}),
    }
    if done and not state.config.explore_after_goal:
        # One last belief update, so the domain returned holds what this run observed.
        return new.evolve(
            phase=Phase.UPDATE, status=Status.SUCCEEDED, message="goal reached"
        ), record
    if nes >= state.config.max_steps:
        return _end(new, Status.EXHAUSTED, "step budget spent"), record
    return new, record


def _surprise(
    likely: Domain, problem: Problem, estimate: frozenset[Atom], transition: Transition
) -> list[str]:
    """The seen atoms whose value after a successful action differs from what the believed
    domain predicts from the believed state (the step-wise check)."""
    expected = _apply_effects(likely, problem, estimate, transition.action)
    seen = transition.after
    return sorted(str(a) for a in (expected ^ seen.true_atoms) - seen.hidden)[:10]


def _next_estimate(
    config: LoopConfig,
    likely: Domain,
    problem: Problem,
    estimate: frozenset[Atom],
    transition: Transition,
    seen: Snapshot,
) -> frozenset[Atom]:
    """Seen atoms as seen; hidden ones as before a failure (nothing changed), as the believed
    effects make them after a success, or false without the problem check (ablation)."""
    if not seen.hidden or not config.problem_check:
        return seen.true_atoms
    if not transition.succeeded:
        return seen.true_atoms | (estimate & seen.hidden)
    predicted = _apply_effects(likely, problem, estimate, transition.action)
    return seen.true_atoms | (predicted & seen.hidden)


def _check(state: LoopState, world: World) -> tuple[LoopState, Record]:
    if not state.config.problem_check:
        return state.evolve(phase=Phase.PREDICT), {"skipped": "ablation"}
    assert state.problem is not None and state.initial is not None and state.current is not None
    check = world.checker.check(
        state.problem, state.initial, state.transitions_since_reset, state.current
    )
    if check.corrected is None:
        return state.evolve(phase=Phase.PREDICT), {"problem_ok": True}
    record = {"problem_ok": False, "differences": list(check.differences)}
    corrected = check.corrected
    estimate = state.estimate  # after a change the estimate already holds what was seen
    if not any(t.succeeded for t in state.transitions_since_reset):
        estimate = state.current.true_atoms | (corrected.init & state.current.hidden)
    return state.evolve(phase=Phase.SAMPLE, problem=corrected, estimate=estimate), record


def _predict_error(state: LoopState, world: World) -> tuple[LoopState, Record]:
    if not state.config.error_prediction:
        return state.evolve(phase=Phase.UPDATE, error=None), {"skipped": "ablation"}
    proposal = proposal_of(state, world)
    error = world.error_predictor.predict(
        state.last_failure, planning_problem(state), proposal, state.estimate
    )
    record = {"kind": error.kind, "unsatisfied": list(error.unsatisfied), "why": error.explanation}
    return state.evolve(phase=Phase.UPDATE, error=error), record


def _update(state: LoopState, world: World) -> tuple[LoopState, Record]:
    assert state.belief is not None
    proposal = proposal_of(state, world)
    belief = state.belief.update(proposal.actions)
    ruled = 0
    if state.config.hard_evidence:
        for name, hypothesis in proposal.hypotheses.items():
            keys = [literal_key_of(lit) for lit in hypothesis.ruled_out]
            if keys:
                belief = belief.with_evidence(name, keys)
                ruled += len(keys)
    next_phase = Phase.SAMPLE if state.validating else Phase.VALIDATE
    if state.status is not Status.RUNNING:
        next_phase = Phase.DONE
    record = {
        "learned_actions": sorted(proposal.actions),
        "ruled_out": ruled,
        "unexplained_failures": sum(h.unexplained_failures for h in proposal.hypotheses.values()),
        # LLM proposals: why nothing was proposed, and what the hybrid filter dropped.
        **{k: getattr(proposal, k) for k in ("note", "dropped") if getattr(proposal, k, None)},
    }
    late = _successes_seen_later(state, world)
    if late:
        record["successes_seen_later"] = late  # shown only by the views around them
    new = state.evolve(phase=next_phase, belief=belief)
    if next_phase is Phase.DONE:
        new = _finish(new, state.status, state.message)
    return new, record


def literal_key_of(literal: Literal) -> tuple[str, ...]:
    return literal_key(literal.formula())  # type: ignore[arg-type]


def model_key(state: LoopState) -> str:
    """Identifies the planning task (most likely domain and believed state): the planner is
    not asked again what it just failed on. With uncertain nodes a new sample may differ,
    so the key is then unique and the planner always runs."""
    assert state.belief is not None
    if state.belief.uncertain_nodes(0.0, 1.0):
        return f"uncertain/{state.iteration}/{len(state.transitions)}"
    text = "\n".join(write_action(a) for _, a in sorted(state.belief.most_likely().items()))
    text += "\n" + " ".join(sorted(map(str, state.estimate)))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _validate(state: LoopState, world: World) -> tuple[LoopState, Record]:
    assert state.belief is not None
    if state.solution is not None:
        return state.evolve(phase=Phase.SAMPLE), {"planner": "skipped: goal already reached"}
    key = model_key(state)
    if key == state.failed_model:
        return state.evolve(phase=Phase.SAMPLE), {"planner": "skipped: same task as last failure"}
    rng = _rng(state, 2)
    domain = to_domain(world.skeleton, state.belief.sample(rng))
    limit = state.planner_limit_s
    result = plan(domain, planning_problem(state), timeout_s=limit, partial=False)
    record: Record = {
        "planner": str(result.status),
        "time_s": round(result.time_s, 3),
        "limit_s": limit,
    }
    if result.cached:
        record["cached"] = True  # the same question was answered before (app.planner.cache)
    timeouts = state.planner_timeouts + (result.status is PlannerStatus.TIMEOUT)
    # Exploring may have used up what the goal needs (sandwiches eaten, tiles painted, a box
    # in a corner), or the steps the environment's measure allows since the reset: the goal
    # may still be reachable, in time, from the initial state.
    unsolvable = result.status is PlannerStatus.UNSOLVABLE
    late = (
        result.solved
        and result.plan is not None
        and _over_horizon(world.env, len(state.since_reset) + len(result.plan.steps))
    )
    restart = (unsolvable or late) and bool(state.since_reset) and not world.env.reset_free
    if restart:
        assert state.problem is not None
        again = plan(domain, state.problem, timeout_s=limit, partial=False)
        timeouts += again.status is PlannerStatus.TIMEOUT
        record["from_initial_state"] = str(again.status)
        if again.cached:
            record["from_initial_state_cached"] = True
        record["time_s"] = round(record["time_s"] + again.time_s, 3)
        in_time = (
            again.solved
            and again.plan is not None
            and not _over_horizon(world.env, len(again.plan.steps))
        )
        if unsolvable or in_time:
            result = again
        else:
            restart = False  # no better from a reset: go on from here
    if result.solved and result.plan is not None and result.plan.steps:
        record["plan"] = [str(a) for a in result.plan.steps]
        trajectory = Trajectory(tuple(result.plan.steps), "validation")
        if restart:
            state = _reset(state, world).evolve(stuck=state.stuck)
        return state.evolve(
            phase=Phase.EXECUTE, trajectory=trajectory, validating=True, planner_timeouts=0
        ), record
    return state.evolve(phase=Phase.SAMPLE, failed_model=key, planner_timeouts=timeouts), record


def _done(state: LoopState, world: World) -> tuple[LoopState, Record]:
    return state, {}


_STEPS: dict[Phase, Callable[[LoopState, World], tuple[LoopState, Record]]] = {
    Phase.INIT: _init,
    Phase.SAMPLE: _sample,
    Phase.EXECUTE: _execute,
    Phase.CHECK: _check,
    Phase.PREDICT: _predict_error,
    Phase.UPDATE: _update,
    Phase.VALIDATE: _validate,
    Phase.DONE: _done,
}
