"""``blocksworld``: the paper's robot BlocksWorld (pickup, putdown, stack, unstack), blocks
named by colour, rendered as a PNG of the stacks.

Options: ``task`` 1, 2 or 3 (the paper's three robot tasks, reconstructed from its
appendix) or ``random`` with ``blocks`` N; ``seed``; ``failure_rate`` p: with probability
p a stack or put-down goes wrong as the paper's robot did (the block lands on the table, or
on another clear block), seeded; ``reset_free``: the scene is set up once and never reset
(the learner plans from what it sees and checks each step, the paper's appendix A).
Success measure: GC, the fraction of the goal's conditions that hold.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Iterable

from app.envs.base import EnvSpecError, Observation, StepResult
from app.envs.pddl_env import PddlEnvironment
from app.envs.png import RGB, Canvas
from app.envs.registry import register
from app.pddl.model import Atom, GroundAction
from app.pddl.parser import parse_domain, parse_problem

DOMAIN = """
(define (domain robot-blocksworld)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x - block ?y - block) (ontable ?x - block) (clear ?x - block)
               (handempty) (holding ?x - block))
  (:action pickup
    :parameters (?x - block)
    :precondition (and (clear ?x) (ontable ?x) (handempty))
    :effect (and (not (ontable ?x)) (not (clear ?x)) (not (handempty)) (holding ?x)))
  (:action putdown
    :parameters (?x - block)
    :precondition (holding ?x)
    :effect (and (not (holding ?x)) (clear ?x) (handempty) (ontable ?x)))
  (:action stack
    :parameters (?x - block ?y - block)
    :precondition (and (holding ?x) (clear ?y))
    :effect (and (not (holding ?x)) (not (clear ?y)) (clear ?x) (handempty) (on ?x ?y)))
  (:action unstack
    :parameters (?x - block ?y - block)
    :precondition (and (on ?x ?y) (clear ?x) (handempty))
    :effect (and (holding ?x) (clear ?y) (not (clear ?x)) (not (handempty))
                 (not (on ?x ?y)))))
"""

COLOURS: dict[str, RGB] = {
    "red": (214, 39, 40),
    "orange": (255, 127, 14),
    "yellow": (238, 210, 2),
    "green": (44, 160, 44),
    "blue": (31, 119, 180),
    "purple": (148, 103, 189),
    "pink": (247, 129, 191),
    "brown": (140, 86, 75),
    "gray": (127, 127, 127),
    "cyan": (23, 190, 207),
}

# Stacks bottom to top; goal as (upper, lower) pairs.
Stacks = list[list[str]]
TASKS: dict[str, tuple[Stacks, list[tuple[str, str]]]] = {
    "1": ([["yellow", "green", "orange"], ["blue"]], [("yellow", "orange"), ("green", "blue")]),
    "2": (
        [["purple", "green", "yellow", "orange", "blue"]],
        [("orange", "green"), ("green", "purple")],
    ),
    "3": (
        [["orange", "green", "yellow", "purple"], ["blue"]],
        [("green", "purple"), ("blue", "green")],
    ),
}


def _random_task(blocks: int, rng: random.Random) -> tuple[Stacks, list[tuple[str, str]]]:
    names = list(COLOURS)[:blocks]
    rng.shuffle(names)
    stacks: Stacks = []
    for name in names:
        if stacks and rng.random() < 0.6:
            rng.choice(stacks).append(name)
        else:
            stacks.append([name])
    order = names[:]
    rng.shuffle(order)
    goal = [(order[i], order[i + 1]) for i in range(min(2, blocks - 1))]
    return stacks, goal


def _atoms(stacks: Stacks) -> list[str]:
    atoms = ["(handempty)"]
    for stack in stacks:
        atoms.append(f"(ontable {stack[0]})")
        atoms += [f"(on {up} {down})" for down, up in itertools.pairwise(stack)]
        atoms.append(f"(clear {stack[-1]})")
    return atoms


def task_text(goal: Iterable[tuple[str, str]]) -> str:
    parts = " ".join(f"{up} should be on top of {down}." for up, down in goal)
    return f"Your goal is to move the blocks. {parts}"


class BlocksworldEnvironment(PddlEnvironment):
    name = "blocksworld"

    def __init__(
        self,
        stacks: Stacks,
        goal: list[tuple[str, str]],
        failure_rate: float,
        seed: int,
        reset_free: bool = False,
    ) -> None:
        blocks = [b for stack in stacks for b in stack]
        problem = f"""
        (define (problem robot-task) (:domain robot-blocksworld)
          (:objects {" ".join(blocks)} - block)
          (:init {" ".join(_atoms(stacks))})
          (:goal (and {" ".join(f"(on {u} {d})" for u, d in goal)})))"""
        domain = parse_domain(DOMAIN)
        super().__init__(domain, parse_problem(problem, domain), seed=seed)
        self._goal_pairs = goal
        self._text = task_text(goal)
        self._failure_rate = failure_rate
        self._mishaps = random.Random(f"psalm-v/blocksworld/{seed}")
        self._blocks = blocks
        self.reset_free = reset_free

    @property
    def task_text(self) -> str:
        return self._text

    def _reset(self, seed: int | None) -> Observation:
        if seed is not None:
            self._mishaps = random.Random(f"psalm-v/blocksworld/{seed}")
        return super()._reset(seed)

    def _step(self, action: GroundAction) -> StepResult:
        before = self._state
        result = super()._step(action)
        placed = action.name in ("stack", "putdown") and self._state != before
        if placed and self._failure_rate and self._mishaps.random() < self._failure_rate:
            self._counter -= 1  # the observation just made is replaced by the one below
            self._state = self._mishap(action.args[0])
            return StepResult(self._observe(), self._simulator.goal_reached(self._state))
        return result

    def _mishap(self, block: str) -> frozenset[Atom]:
        """The block slips: it ends on the table or on another clear block."""
        state = {a for a in self._state if not (a.predicate == "on" and a.args[0] == block)}
        state.discard(Atom("ontable", (block,)))
        below = [a.args[1] for a in self._state if a.predicate == "on" and a.args[0] == block]
        for lower in below:
            state.add(Atom("clear", (lower,)))
        targets = sorted(b for b in self._blocks if b != block and Atom("clear", (b,)) in state)
        choice = self._mishaps.choice([None, *targets])
        if choice is None:
            state.add(Atom("ontable", (block,)))
        else:
            state.add(Atom("on", (block, choice)))
            state.discard(Atom("clear", (choice,)))
        return frozenset(state)

    def measures(self) -> dict[str, float]:
        held = sum(Atom("on", pair) in self._state for pair in self._goal_pairs)
        return {"gc": held / len(self._goal_pairs)}

    def render(self) -> bytes:
        return draw(self._state, self._blocks)


def stacks_of(state: frozenset[Atom]) -> tuple[Stacks, str | None]:
    above = {a.args[1]: a.args[0] for a in state if a.predicate == "on"}
    stacks = []
    for base in sorted(a.args[0] for a in state if a.predicate == "ontable"):
        stack = [base]
        while stack[-1] in above:
            stack.append(above[stack[-1]])
        stacks.append(stack)
    held = next((a.args[0] for a in state if a.predicate == "holding"), None)
    return stacks, held


def draw(state: frozenset[Atom], blocks: list[str], size: int = 40) -> bytes:
    stacks, held = stacks_of(state)
    columns = max(len(blocks), 1)
    width, height = columns * (size + 10) + 10, (len(blocks) + 2) * size + 20
    canvas = Canvas(width, height)
    table = height - 10
    canvas.rectangle(0, table, width, 10, (90, 60, 30))
    for column, stack in enumerate(stacks):
        for level, block in enumerate(stack):
            x, y = 10 + column * (size + 10), table - (level + 1) * size
            canvas.rectangle(x, y, size, size - 2, COLOURS.get(block, (0, 0, 0)))
    if held is not None:  # in the gripper, above the stacks
        canvas.rectangle(width - size - 10, 4, size, 4, (0, 0, 0))
        canvas.rectangle(width - size - 10, 10, size, size - 2, COLOURS.get(held, (0, 0, 0)))
    return canvas.png()


@register("blocksworld")
def make_blocksworld(
    *,
    task: str | int = 1,
    blocks: int = 4,
    seed: int = 0,
    failure_rate: float = 0.0,
    reset_free: bool | str = False,
) -> BlocksworldEnvironment:
    """Options: ``task`` (1, 2, 3 or "random"), ``blocks`` (3-10, for random), ``seed``,
    ``failure_rate`` (0 <= p < 1), ``reset_free`` (true or false)."""
    key = str(task)
    no_resets = _flag("reset_free", reset_free)
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise EnvSpecError(f"option 'seed' must be an integer, got {seed!r}")
    if not isinstance(failure_rate, int | float) or not 0 <= failure_rate < 1:
        raise EnvSpecError(f"option 'failure_rate' must be in [0, 1), got {failure_rate!r}")
    if key == "random":
        if not isinstance(blocks, int) or not 3 <= blocks <= len(COLOURS):
            raise EnvSpecError(f"option 'blocks' must be 3..{len(COLOURS)}, got {blocks!r}")
        stacks, goal = _random_task(blocks, random.Random(f"psalm-v/blocksworld-task/{seed}"))
    elif key in TASKS:
        stacks, goal = TASKS[key]
    else:
        raise EnvSpecError(f"option 'task' must be 1, 2, 3 or 'random', got {task!r}")
    return BlocksworldEnvironment(
        [s[:] for s in stacks], goal, float(failure_rate), seed, reset_free=no_resets
    )


def _flag(name: str, value: object) -> bool:
    """A boolean option, also as the text a command line or query string gives."""
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.strip().lower() in ("true", "false", "1", "0"):
        return value.strip().lower() in ("true", "1")
    raise EnvSpecError(f"option {name!r} must be true or false, got {value!r}")
