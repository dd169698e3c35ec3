"""Problem init with a survey, and the problem-file check of atoms first seen later."""

from __future__ import annotations

from app.envs.pddl_env import PddlEnvironment
from app.induction.backends import build_world
from app.induction.evidence import Snapshot, Transition
from app.induction.loop import advance, start
from app.induction.state import LoopConfig
from app.induction.symbolic.problem import SymbolicProblemChecker, first_sight
from app.pddl.model import TRUE, Atom, GroundAction, Problem, TypedName

IN_FRIDGE = Atom("in", ("apple", "fridge"))
HELD = Atom("held", ("apple",))
OPEN = Atom("open", ("fridge",))
AT_FRIDGE = Atom("at", ("kitchen",))
CLEAN = Atom("clean", ("apple",))
AT_HALL = Atom("at", ("hall",))


def snap(true: set[Atom], hidden: set[Atom] = frozenset()) -> Snapshot:  # type: ignore[assignment]
    return Snapshot(frozenset(true), frozenset(hidden))


def walk_and_open() -> tuple[Snapshot, list[Transition]]:
    """In the hall, the fridge (closed) and what is in it are hidden; going there shows it
    closed, opening it shows the apple."""
    start_ = snap({AT_HALL}, {IN_FRIDGE, HELD, OPEN})
    there = snap({AT_FRIDGE}, {IN_FRIDGE, HELD})
    opened = snap({AT_FRIDGE, OPEN, IN_FRIDGE})
    return start_, [
        Transition(GroundAction("go", ("hall", "kitchen")), start_, there),
        Transition(GroundAction("open", ("fridge",)), there, opened),
    ]


def test_first_sight_gives_the_initial_value_of_what_no_action_could_have_changed() -> None:
    initial, transitions = walk_and_open()
    found = first_sight(initial, transitions)
    # The apple in the fridge and not held: no action named the apple. The fridge was seen
    # closed on arrival, before it was opened.
    assert found == {IN_FRIDGE: True, HELD: False, OPEN: False}


def test_first_sight_says_nothing_of_an_atom_an_action_may_have_changed() -> None:
    initial = snap({AT_FRIDGE, IN_FRIDGE}, {CLEAN})
    after = snap({AT_FRIDGE, HELD, CLEAN})
    pickup = Transition(GroundAction("pickup", ("apple", "fridge")), initial, after)
    # (clean apple) names only the pickup's arguments: the pickup may have made it so.
    assert first_sight(initial, [pickup]) == {}


def test_the_checker_corrects_the_file_with_objects_found_later() -> None:
    initial, transitions = walk_and_open()
    objects = (TypedName("apple"), TypedName("fridge"), TypedName("hall"), TypedName("kitchen"))
    problem = Problem("p", "d", objects, frozenset({AT_HALL}), TRUE)
    check = SymbolicProblemChecker().check(problem, initial, transitions, transitions[-1].after)
    assert check.corrected is not None
    assert check.corrected.init == {AT_HALL, IN_FRIDGE}
    assert any("first seen later" in d for d in check.differences)
    # Once corrected, the same observations find nothing more to correct.
    again = SymbolicProblemChecker().check(
        check.corrected, initial, transitions, transitions[-1].after
    )
    assert again.corrected is None


DOMAIN = """
(define (domain fridge) (:requirements :strips :typing) (:types place thing)
  (:predicates (at ?p - place) (open) (inside ?t - thing))
  (:action go :parameters (?from - place ?to - place) :precondition (at ?from)
    :effect (and (at ?to) (not (at ?from))))
  (:action open-fridge :parameters () :precondition (not (open)) :effect (open))
  (:action close-fridge :parameters () :precondition (open) :effect (not (open))))
"""
PROBLEM = """
(define (problem p) (:domain fridge) (:objects hall kitchen - place apple - thing)
  (:init (at hall) (inside apple)) (:goal (and (at kitchen))))
"""


class SurveyedFridge(PddlEnvironment):
    """The apple is seen only while the fridge is open."""

    def _observe(self):  # type: ignore[no-untyped-def]
        obs = super()._observe()
        if Atom("open", ()) in obs.true_atoms:
            return obs
        apple = Atom("inside", ("apple",))
        return type(obs)(obs.objects, obs.true_atoms - {apple}, frozenset({apple}))

    def survey(self) -> tuple[GroundAction, ...]:
        return (GroundAction("open-fridge", ()), GroundAction("close-fridge", ()))


def test_problem_init_runs_the_survey_and_maps_what_it_saw() -> None:
    env = SurveyedFridge.from_text(DOMAIN.replace("(not (open))", "(and)"), PROBLEM)
    world = build_world(env, LoopConfig(seed=0))
    state, record = advance(start(LoopConfig(seed=0)), world)
    assert record["survey"] == 2 and state.nes == 2 and env.steps_taken == 2
    assert state.problem is not None and Atom("inside", ("apple",)) in state.problem.init
    assert Atom("inside", ("apple",)) in state.estimate  # hidden again, but remembered
    assert [t.action.name for t in state.transitions] == ["open-fridge", "close-fridge"]
    assert state.since_reset == env.survey()


def test_an_undeclared_constant_keeps_the_type_the_problem_gives_it() -> None:
    """Tyreworld's actions use ``wrench``, ``jack`` and ``pump`` without declaring them
    (the parser declares them plain objects); the problem says they are tools. The inferred
    problem must say so too, or fetch can never take the wrench (F1 0.29, no goal)."""
    from app.planner import plan
    from tests.conftest import BENCHMARKS

    tyres = BENCHMARKS / "tyreworld"
    env = PddlEnvironment.from_text(
        (tyres / "domain.pddl").read_text(), (tyres / "p01.pddl").read_text()
    )
    observed = {o.name: o.types for o in env.reset(0).objects}
    assert observed["wrench"] == ("tool",)
    config = LoopConfig(seed=0)
    state, _ = advance(start(config), build_world(env, config))
    assert state.problem is not None
    assert TypedName("wrench", ("tool",)) in state.problem.objects
    # The planner accepts the inferred problem and, with the true actions, solves it.
    assert plan(env.ground_truth().domain, state.problem, timeout_s=10).solved
