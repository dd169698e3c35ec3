"""The induction loop end to end on the pddl environment, with the symbolic backends."""

from __future__ import annotations

import itertools
import json
from dataclasses import replace
from typing import Any

import pytest

from app.envs.base import Environment, GroundTruth, Observation, OracleGoal, StepResult
from app.envs.pddl_env import PddlEnvironment
from app.induction.backends import build_world
from app.induction.evidence import Snapshot, Transition
from app.induction.loop import advance, replay_environment, run, start
from app.induction.runner import induce, summarise
from app.induction.state import LoopConfig, LoopState, Phase, Status, luby
from app.pddl.model import Domain, GroundAction
from app.pddl.parser import parse_domain, parse_problem
from tests.conftest import BENCHMARKS

BLOCKS = BENCHMARKS / "blocksworld"


def blocks_env(**options: Any) -> PddlEnvironment:
    return PddlEnvironment.from_text(
        (BLOCKS / "domain.pddl").read_text(), (BLOCKS / "p01.pddl").read_text(), **options
    )


def learner_view(summary: dict[str, Any]) -> dict[str, Any]:
    """What the learner produced, without evaluation or timing."""
    scores = {"f1", "learned_f1", "precision", "recall", "wall_s"}
    return {k: v for k, v in summary.items() if k not in scores}


def test_blocksworld_is_learned_exactly_and_the_goal_reached() -> None:
    env = blocks_env()
    result = induce(env, LoopConfig(seed=0))
    summary = result.summary()
    assert summary["status"] == "succeeded" and summary["goal_reached"]
    assert summary["f1"] == 1.0
    assert summary["llm_calls"] == 0
    assert "oracle goal" in summary["goal_source"]
    # The plan it reports takes the true initial state to the goal.
    truth = env.ground_truth()
    from app.pddl.model import Plan
    from app.pddl.simulator import validate_plan

    assert validate_plan(truth.domain, truth.problem, Plan(result.plan)).valid
    assert summary["nes"] == env.steps_taken
    # Each exploring walk's record says why the explorer took it, for the audit.
    walks = [r for r in result.state.records if r["phase"] == "sample"]
    reasons = {r["why"] for r in walks if "why" in r}
    assert reasons and all(isinstance(why, str) and why for why in reasons)


def test_the_summary_names_parameters_no_success_told_apart() -> None:
    # tpp's p01 has two levels for load's four level parameters: every load binds ?l1 and
    # ?l3 to one level, ?l2 and ?l4 to the other, so each literal is learned twice.
    tpp = BENCHMARKS / "tpp"
    env = PddlEnvironment.from_text(
        (tpp / "domain.pddl").read_text(), (tpp / "p01.pddl").read_text()
    )
    summary = induce(env, LoopConfig(seed=0, max_steps=300)).summary()
    assert summary["goal_reached"]
    assert summary["one_object_parameters"]["load"] == [["?l1", "?l3"], ["?l2", "?l4"]]


def test_same_seed_same_result() -> None:
    first = induce(blocks_env(), LoopConfig(seed=3)).summary()
    second = induce(blocks_env(), LoopConfig(seed=3)).summary()
    assert learner_view(first) == learner_view(second)


def _run_recording(env: Environment, config: LoopConfig) -> list[LoopState]:
    world = build_world(env, config)
    states = [start(config)]
    while not states[-1].finished:
        states.append(advance(states[-1], world)[0])
    return states


@pytest.mark.parametrize("observability", ["full", "masked"])
def test_resume_after_every_kind_of_step_gives_the_same_result(observability: str) -> None:
    # Masked, the whole run is long (about 4 minutes for its 8 resumed copies); its first
    # iterations already hold every kind of step.
    config = LoopConfig(seed=1, max_iterations=100 if observability == "full" else 12)
    baseline_env = blocks_env(observability=observability)
    states = _run_recording(baseline_env, config)
    final = states[-1]
    expected = learner_view(
        summarise(final, build_world(baseline_env, config), baseline_env).summary()
    )
    skeleton = baseline_env.skeleton()
    kinds_seen: set[Phase] = set()
    for index, state in enumerate(states[:-1]):
        if state.phase in kinds_seen:
            continue
        kinds_seen.add(state.phase)
        # Interrupt here: serialise through real JSON, restore in a fresh "process".
        restored = LoopState.from_json(json.loads(json.dumps(state.to_json())), skeleton)
        assert restored.to_json() == state.to_json()
        env = blocks_env(observability=observability)
        replay_environment(restored, env)
        world = build_world(env, config)
        resumed = run(restored, world)
        got = learner_view(summarise(resumed, world, env).summary())
        assert got == expected, f"resumed before step {index} ({state.phase}) differs"
    assert kinds_seen >= {
        Phase.INIT,
        Phase.SAMPLE,
        Phase.EXECUTE,
        Phase.CHECK,
        Phase.PREDICT,
        Phase.UPDATE,
        Phase.VALIDATE,
    }


class _OpaqueEnvironment(Environment):
    """Only the protocol the learner may use; the ground truth is out of reach."""

    name = "opaque"

    def __init__(self, inner: PddlEnvironment) -> None:
        super().__init__()
        self._inner = inner
        self.observability = inner.observability

    def _reset(self, seed: int | None) -> Observation:
        return self._inner.reset(seed)

    def _step(self, action: GroundAction) -> StepResult:
        return self._inner.step(action)

    def skeleton(self) -> Domain:
        return self._inner.skeleton()

    @property
    def task_text(self) -> str:
        return self._inner.task_text

    def oracle_goal(self) -> OracleGoal:
        return self._inner.oracle_goal()

    def ground_truth(self) -> GroundTruth:
        raise AssertionError("the learner read the ground truth")


def test_nothing_of_the_ground_truth_reaches_the_learner() -> None:
    plain = induce(blocks_env(), LoopConfig(seed=0)).summary()
    # 1. Behind a wrapper that refuses the ground truth, the learner does the same.
    world_env = _OpaqueEnvironment(blocks_env())
    config = LoopConfig(seed=0)
    world = build_world(world_env, config)
    state = run(start(config), world)
    assert state.status is Status.SUCCEEDED and state.nes == plain["nes"]
    # 2. Swapping the evaluation ground truth after construction changes only the F1.
    env = blocks_env()
    other = parse_domain((BENCHMARKS / "gripper" / "domain.pddl").read_text())
    problem = env.ground_truth().problem
    env.ground_truth = lambda: GroundTruth(other, problem)  # type: ignore[method-assign]
    swapped = induce(env, LoopConfig(seed=0)).summary()
    assert learner_view(swapped) == learner_view(plain)
    assert swapped["f1"] != plain["f1"]


@pytest.mark.parametrize(
    "switch", ["prospection", "error_prediction", "problem_check", "hard_evidence"]
)
def test_each_ablation_still_runs_to_an_end(switch: str) -> None:
    config = replace(LoopConfig(seed=0, max_steps=200), **{switch: False})
    summary = induce(blocks_env(), config).summary()
    assert summary["status"] in {"succeeded", "exhausted"}
    assert summary["f1"] is not None and summary["f1"] > 0.5


def test_step_budget_is_respected() -> None:
    summary = induce(blocks_env(), LoopConfig(seed=0, max_steps=5)).summary()
    assert summary["status"] == "exhausted" and summary["nes"] <= 5


def test_problem_file_is_the_observed_one() -> None:
    env = blocks_env()
    result = induce(env, LoopConfig(seed=0))
    truth = env.ground_truth().problem
    assert result.problem.init == truth.init
    assert {o.name for o in result.problem.objects} == {o.name for o in truth.objects}
    assert parse_problem(result.summary()["problem_pddl"], env.skeleton()).goal == truth.goal


def test_exploring_after_the_goal_keeps_the_plan_that_reached_it() -> None:
    env = blocks_env()
    config = LoopConfig(seed=0, explore_after_goal=True, max_steps=60)
    result = induce(env, config)
    summary = result.summary()
    assert summary["status"] == "succeeded" and summary["goal_reached"]
    assert "goal reached, then exploration ended" in summary["message"]
    assert summary["goal_nes"] is not None and summary["nes"] > summary["goal_nes"]
    # The reported plan is the one that first reached the goal, not what came after it.
    stopped = induce(blocks_env(), LoopConfig(seed=0)).summary()
    assert summary["goal_nes"] == stopped["nes"] and summary["plan"] == stopped["plan"]
    assert summary["f1"] == 1.0
    # ... and it survives a round trip through JSON, as the service stores it.
    restored = LoopState.from_json(json.loads(json.dumps(result.state.to_json())), env.skeleton())
    assert restored.solution == result.state.solution and restored.goal_nes == stopped["nes"]


def test_a_reset_free_environment_is_reset_once_and_each_step_is_checked() -> None:
    from app.envs import make_environment

    env = make_environment("blocksworld", {"task": 1, "failure_rate": 0.2, "reset_free": True})
    assert env.reset_free
    states = _run_recording(env, LoopConfig(seed=0, hard_evidence=False, max_steps=200))
    final = states[-1]
    assert env.resets == 1 and final.nr == 0
    surprises = [r for r in final.records if r.get("unexpected")]
    assert surprises, "slips at 20% should surprise the step-wise check at least once"
    # The check stops the trajectory at the action that surprised it.
    assert all(r["unexpected_at"] == r["executed"] - 1 for r in surprises)
    # Before each sampling the problem file's init is the believed current state.
    for before, after in itertools.pairwise(states):
        if before.phase is Phase.SAMPLE and after.iteration > before.iteration:
            assert after.problem is not None and after.problem.init == before.estimate
    assert final.status is Status.SUCCEEDED, final.message


def test_the_stepwise_check_is_off_by_default_and_on_by_option() -> None:
    from app.envs import make_environment

    def surprised(config: LoopConfig) -> list[dict[str, Any]]:
        env = make_environment("blocksworld", {"task": 1, "failure_rate": 0.2})
        state = induce(env, config).state
        return [r for r in state.records if r.get("phase") == "execute" and "unexpected" in r]

    assert not surprised(LoopConfig(seed=0, hard_evidence=False, max_steps=150))
    assert surprised(LoopConfig(seed=0, hard_evidence=False, max_steps=150, stepwise_check=True))


def test_a_goal_reached_too_late_for_the_measure_is_planned_again_from_a_reset() -> None:
    """Overcooked's Win counts a soup served within 100 steps of the reset. Where an
    environment says so, the goal run is planned from a reset whenever the plan from here
    would end past that horizon."""
    baseline = induce(blocks_env(), LoopConfig(seed=0)).state
    assert baseline.status is Status.SUCCEEDED and baseline.nr == 0
    horizon = 15
    assert len(baseline.since_reset) > horizon  # so the horizon changes something
    env = blocks_env()
    env.episode_horizon = horizon
    state = induce(env, LoopConfig(seed=0)).state
    assert state.status is Status.SUCCEEDED, state.message
    assert state.nr >= 1 and len(state.since_reset) <= horizon
    planned = [r for r in state.records if r.get("from_initial_state") == "solved"]
    assert planned and len(planned[-1]["plan"]) <= horizon


# Pigeonhole: twelve pigeons, eleven holes. Solvable under the delete relaxation and not ruled out
# by Fast Downward's mutexes, so the planner can only time out on it, on any machine.
_PIGEONS_DOMAIN = """(define (domain pigeons) (:requirements :strips)
 (:predicates (pigeon ?p) (hole ?h) (free ?h) (loose ?p) (placed ?p))
 (:action place :parameters (?p ?h)
  :precondition (and (pigeon ?p) (hole ?h) (free ?h) (loose ?p))
  :effect (and (placed ?p) (not (free ?h)) (not (loose ?p)))))"""


def _pigeons_problem(holes: int) -> str:
    pigeons = [f"p{i}" for i in range(holes + 1)]
    hole_names = [f"h{i}" for i in range(holes)]
    init = [f"(pigeon {p}) (loose {p})" for p in pigeons]
    init += [f"(hole {h}) (free {h})" for h in hole_names]
    goal = " ".join(f"(placed {p})" for p in pigeons)
    return (
        f"(define (problem pp) (:domain pigeons) (:objects {' '.join(pigeons + hole_names)})"
        f" (:init {' '.join(init)}) (:goal (and {goal})))"
    )


def test_a_validation_that_timed_out_halves_the_next_planner_limit() -> None:
    env = PddlEnvironment.from_text(_PIGEONS_DOMAIN, _pigeons_problem(11))
    config = LoopConfig(seed=0, planner_timeout_s=4.0)
    world = build_world(env, config)
    state, _ = advance(start(config), world)
    truth = {a.name: a for a in env.ground_truth().domain.actions}
    belief = state.belief
    assert belief is not None
    for _ in range(10):  # certain: every sample is the true domain
        belief = belief.update(truth)
    assert not belief.uncertain_nodes(0.0, 1.0)
    state = state.evolve(phase=Phase.VALIDATE, belief=belief)
    assert state.planner_limit_s == 4.0

    after, record = advance(state, world)
    assert record["planner"] == "timeout" and record["limit_s"] == 4.0
    assert after.planner_timeouts == 1 and after.planner_limit_s == 2.0
    # Never below Fast Downward's floor, and kept across a save and restore.
    floor = after.evolve(planner_timeouts=5)
    restored = LoopState.from_json(json.loads(json.dumps(floor.to_json())), env.skeleton())
    assert restored.planner_timeouts == 5 and restored.planner_limit_s == 2.0
    # A record from before the counter existed restores with none counted.
    older = {k: v for k, v in floor.to_json().items() if k != "planner_timeouts"}
    assert LoopState.from_json(older, env.skeleton()).planner_limit_s == 4.0


def test_at_the_floor_planner_limits_follow_lubys_sequence_up_to_w() -> None:
    # W = 30 s halves to 15, 7.5 and 3.75; then 2 s times Luby's 1, 1, 2, 1, 1, 2, 4, ...,
    # so a right model whose plan needs 2.7 s (parking's) gets a 4 s call after two more
    # timeouts, and never more than W.
    assert [luby(i) for i in range(1, 16)] == [1, 1, 2, 1, 1, 2, 4, 1, 1, 2, 1, 1, 2, 4, 8]
    with pytest.raises(ValueError, match="starts at 1"):
        luby(0)
    config = LoopConfig(planner_timeout_s=30.0)
    limits = [LoopState(config, planner_timeouts=n).planner_limit_s for n in range(12)]
    assert limits == [30.0, 15.0, 7.5, 3.75, 2.0, 2.0, 4.0, 2.0, 2.0, 4.0, 8.0, 2.0]
    assert LoopState(config, planner_timeouts=3 + 63).planner_limit_s == 30.0  # 2 * 32 > W
    small = LoopConfig(planner_timeout_s=1.0)  # below the floor: W, always
    assert {LoopState(small, planner_timeouts=n).planner_limit_s for n in range(9)} == {1.0}


_COOKIE_DOMAIN = """(define (domain cookie) (:requirements :strips)
 (:predicates (have ?c) (eaten ?c) (shown ?c))
 (:action eat :parameters (?c) :precondition (have ?c)
  :effect (and (eaten ?c) (not (have ?c))))
 (:action show :parameters (?c) :precondition (have ?c) :effect (shown ?c)))"""
_COOKIE_PROBLEM = """(define (problem one) (:domain cookie) (:objects c)
 (:init (have c)) (:goal (shown c)))"""


def test_a_goal_out_of_reach_from_here_is_planned_from_the_initial_state() -> None:
    """Exploring ate the cookie: the goal is unreachable from the current state, not from
    the initial one, so validation resets and plans from there."""
    env = PddlEnvironment.from_text(_COOKIE_DOMAIN, _COOKIE_PROBLEM)
    config = LoopConfig(seed=0)
    world = build_world(env, config)
    state, _ = advance(start(config), world)
    belief = state.belief
    assert belief is not None and state.current is not None
    for _ in range(10):
        belief = belief.update({a.name: a for a in env.ground_truth().domain.actions})
    eat = GroundAction("eat", ("c",))
    after = Snapshot.of(env.step(eat).observation)
    state = state.evolve(
        phase=Phase.VALIDATE,
        belief=belief,
        transitions=(Transition(eat, state.current, after),),
        since_reset=(eat,),
        current=after,
        estimate=after.true_atoms,
        nes=1,
    )

    validated, record = advance(state, world)
    assert record["planner"] == "unsolvable" and record["from_initial_state"] == "solved"
    assert validated.nr == 1 and validated.since_reset == ()
    assert validated.trajectory is not None
    assert validated.trajectory.actions == (GroundAction("show", ("c",)),)
    assert run(validated, world).status is Status.SUCCEEDED


_KITCHEN_DOMAIN = """(define (domain kitchen) (:requirements :strips :typing)
 (:types obj place)
 (:predicates (at-agent ?p - place) (at ?o - obj ?p - place) (holding ?o - obj)
              (sliceable ?o - obj) (handempty))
 (:action pickup :parameters (?o - obj ?p - place)
  :precondition (and (at-agent ?p) (at ?o ?p) (handempty))
  :effect (and (holding ?o) (not (at ?o ?p)) (not (handempty))))
 (:action drop :parameters (?o - obj ?p - place)
  :precondition (and (at-agent ?p) (holding ?o))
  :effect (and (at ?o ?p) (handempty) (not (holding ?o)))))"""
_KITCHEN_PROBLEM = """(define (problem mug) (:domain kitchen)
 (:objects apple mug - obj table - place)
 (:init (at-agent table) (at apple table) (at mug table) (sliceable apple) (handempty))
 (:goal (holding mug)))"""


def test_validation_failing_on_the_believed_domain_leaves_the_optimistic_plan_to_try() -> None:
    """One apple picked up and put down: the believed pickup needs (sliceable ?o), so the
    believed domain has no plan for the mug. Validation's planner said so; the sampler
    still plans optimistically (once per model), instead of only exploring."""
    from app.induction.loop import model_key, proposal_of

    env = PddlEnvironment.from_text(_KITCHEN_DOMAIN, _KITCHEN_PROBLEM)
    config = LoopConfig(seed=0)
    world = build_world(env, config)
    state, _ = advance(start(config), world)
    assert state.current is not None
    transitions, current = [], state.current
    for action in (
        GroundAction("pickup", ("apple", "table")),
        GroundAction("drop", ("apple", "table")),
    ):
        after = Snapshot.of(env.step(action).observation)
        transitions.append(Transition(action, current, after))
        current = after
    state = state.evolve(
        transitions=tuple(transitions),
        since_reset=tuple(t.action for t in transitions),
        current=current,
        estimate=current.true_atoms,
        nes=2,
    )
    belief = state.belief
    assert belief is not None
    state = state.evolve(belief=belief.update(proposal_of(state, world).actions))
    state = state.evolve(failed_model=model_key(state))  # as validation leaves it

    sampled, record = advance(state, world)
    assert record["source"] == "optimistic-plan"
    assert record["actions"] == ["(pickup mug table)"]
    assert sampled.optimism_tried == model_key(state)
    # Tried once on this model: the same model again is explored, not planned.
    _, again = advance(state.evolve(optimism_tried=model_key(state)), world)
    assert again["source"] == "explore"
