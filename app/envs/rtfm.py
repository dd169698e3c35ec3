"""``rtfm``: RTFM's rock_paper_scissors task (Zhong et al., facebookresearch/RTFM) with the
monsters held still, played natively on a grid and observed as atoms, text and a PNG.

The game: a ``size`` x ``size`` room (10 x 10 by default, the outer ring walls, so 8 x 8
walkable), the agent, one dragon of an element (fire, cold or poison) and three helmets,
each protecting against one element. Every name is a letter, drawn per seed, as is every
position. A short document says which helmet beats which dragon ("X beats Y"). Actions
``up``, ``down``, ``left``, ``right`` ``(?from ?to - cell)`` move the agent between adjacent
walkable cells (``up`` lowers y: row 0 is drawn at the top). Stepping onto a helmet puts it
on; there is one slot, so the helmet worn before is gone. Stepping onto the dragon fights
it: with a helmet that beats it the game is won, without one it is lost. Either way the
game is over (``(playing)`` becomes false) and every action is a silent no-op until the
game restarts, which here is :meth:`reset` (back to this seed's placement): a loss costs
the learner a reset, so NR counts the restarts honestly. ``done`` is the win.

Observation: the cells (``c_x_y``, walls included), the helmets and the dragon, with the
atoms ``(agent-at ?c)``, ``(wall ?c)``, ``(up|down|left|right ?from ?to)`` between walkable
neighbours, ``(helmet-at ?h ?c)`` and ``(has-helmet ?c)`` for helmets on the floor,
``(wearing ?h)``, ``(dragon-at ?d ?c)``, ``(beats ?h ?d)`` (the document, read perfectly),
``(playing)`` and ``(won)``. The dragon is a domain constant (there is one per game), so
what a fight does can be said of the cell stepped onto.

Measure ``win`` (the paper's "winning score over the optimal winning score within 100
steps"): the optimal policy wins every game (the shortest winning route, fetching a
helmet that beats the dragon, is far under 100 steps), so its winning score is 1, and the
measure is 1.0 when the current game (since the last reset) was won within 100 actions
counted from that reset, failed actions included, else 0.0. Also reported:
``episode_steps`` (those actions) and ``optimal_steps`` (the shortest winning route).

Options: ``seed`` (placement and names), ``size`` (5-12, the room's side with its walls).
"""

from __future__ import annotations

import random
from collections import deque
from dataclasses import dataclass

from app.envs.base import (
    Environment,
    EnvSpecError,
    GroundTruth,
    Observability,
    Observation,
    OracleGoal,
    StepResult,
)
from app.envs.png import RGB, Canvas
from app.envs.registry import register
from app.pddl.model import Atom, Domain, GroundAction, TypedName
from app.pddl.parser import parse_domain, parse_problem

__all__ = ["ELEMENTS", "MOVES", "WIN_WITHIN", "RtfmEnvironment", "make_rtfm"]

ELEMENTS = ("fire", "cold", "poison")
MOVES: dict[str, tuple[int, int]] = {
    "up": (0, -1),
    "down": (0, 1),
    "left": (-1, 0),
    "right": (1, 0),
}
WIN_WITHIN = 100

Cell = tuple[int, int]

_MOVE_ACTION = """
  (:action {name}
    :parameters (?from ?to - cell)
    :precondition (and (agent-at ?from) ({name} ?from ?to) (playing))
    :effect (and (not (agent-at ?from)) (agent-at ?to) (not (has-helmet ?to))
                 (forall (?h - helmet) (when (helmet-at ?h ?to)
                                             (and (wearing ?h) (not (helmet-at ?h ?to)))))
                 (forall (?h - helmet) (when (and (wearing ?h) (has-helmet ?to))
                                             (not (wearing ?h))))
                 (when (dragon-at {dragon} ?to) (not (playing)))
                 (forall (?h - helmet) (when (and (wearing ?h) (beats ?h {dragon})
                                                  (dragon-at {dragon} ?to))
                                             (won)))))"""

# The one-slot helmet rule reads (has-helmet ?to) rather than "some helmet lies on ?to": a
# condition about the cell itself, which the symbolic learner's literals can state.
_DOMAIN = """
(define (domain rtfm-rock-paper-scissors)
  (:requirements :strips :typing :conditional-effects)
  (:types cell helmet dragon)
  (:constants {dragon} - dragon)
  (:predicates (agent-at ?c - cell) (wall ?c - cell)
               (up ?from ?to - cell) (down ?from ?to - cell)
               (left ?from ?to - cell) (right ?from ?to - cell)
               (helmet-at ?h - helmet ?c - cell) (has-helmet ?c - cell) (wearing ?h - helmet)
               (dragon-at ?d - dragon ?c - cell) (beats ?h - helmet ?d - dragon)
               (playing) (won))
{actions})
"""


def cell_name(cell: Cell) -> str:
    return f"c_{cell[0]}_{cell[1]}"


@dataclass(frozen=True)
class Layout:
    """One game's placement and names, fixed by the seed."""

    size: int
    agent: Cell
    dragon: str
    dragon_element: str
    dragon_cell: Cell
    helmets: tuple[tuple[str, str, Cell], ...]  # (name, element protected against, cell)

    def walkable(self, cell: Cell) -> bool:
        return 0 < cell[0] < self.size - 1 and 0 < cell[1] < self.size - 1

    @property
    def winning_helmets(self) -> tuple[str, ...]:
        return tuple(h for h, e, _ in self.helmets if e == self.dragon_element)


def random_layout(size: int, seed: int) -> Layout:
    rng = random.Random(f"psalm-v/rtfm/{seed}")
    inner = [(x, y) for y in range(1, size - 1) for x in range(1, size - 1)]
    agent, dragon_cell, *helmet_cells = rng.sample(inner, 5)
    letters = rng.sample("abdefghijkmnpqrstuvwxyz", 4)  # no c: cells are c_x_y
    elements = list(ELEMENTS)
    rng.shuffle(elements)
    helmets = tuple(zip(letters[1:], elements, helmet_cells, strict=True))
    return Layout(size, agent, letters[0], rng.choice(ELEMENTS), dragon_cell, helmets)


@dataclass(frozen=True)
class GameState:
    agent: Cell
    floor: tuple[tuple[str, Cell], ...]  # helmets still lying on the floor
    wearing: str | None
    playing: bool
    won: bool


class RtfmEnvironment(Environment):
    name = "rtfm"
    observability = Observability.FULL

    def __init__(self, layout: Layout) -> None:
        super().__init__()
        self.layout = layout
        self._domain = parse_domain(domain_text(layout.dragon))
        self._skeleton = self._domain.skeleton()
        size = layout.size
        self._cells = [(x, y) for y in range(size) for x in range(size)]
        self._objects = (
            *(TypedName(cell_name(c), ("cell",)) for c in self._cells),
            *(TypedName(h, ("helmet",)) for h, _, _ in layout.helmets),
            TypedName(layout.dragon, ("dragon",)),
        )
        self._static = frozenset(self._static_atoms())
        self._initial = GameState(
            layout.agent, tuple((h, c) for h, _, c in layout.helmets), None, True, False
        )
        self._state = self._initial
        self._episode_steps = 0

    # -- the game

    def _static_atoms(self) -> list[Atom]:
        lay = self.layout
        atoms = [Atom("wall", (cell_name(c),)) for c in self._cells if not lay.walkable(c)]
        for cell in self._cells:
            for move, (dx, dy) in MOVES.items():
                to = (cell[0] + dx, cell[1] + dy)
                if lay.walkable(cell) and lay.walkable(to):
                    atoms.append(Atom(move, (cell_name(cell), cell_name(to))))
        atoms.append(Atom("dragon-at", (lay.dragon, cell_name(lay.dragon_cell))))
        atoms += [Atom("beats", (h, lay.dragon)) for h in lay.winning_helmets]
        return atoms

    def atoms(self, state: GameState) -> frozenset[Atom]:
        """The state as ground atoms (what perfect perception reports)."""
        out = set(self._static)
        out.add(Atom("agent-at", (cell_name(state.agent),)))
        for helmet, cell in state.floor:
            out |= {
                Atom("helmet-at", (helmet, cell_name(cell))),
                Atom("has-helmet", (cell_name(cell),)),
            }
        if state.wearing is not None:
            out.add(Atom("wearing", (state.wearing,)))
        if state.playing:
            out.add(Atom("playing"))
        if state.won:
            out.add(Atom("won"))
        return frozenset(out)

    def _move(self, action: GroundAction) -> GameState | None:
        """The state after ``action``, or ``None`` when it does nothing."""
        state, lay = self._state, self.layout
        delta = MOVES.get(action.name)
        if delta is None or len(action.args) != 2 or not state.playing:
            return None
        source = (state.agent[0], state.agent[1])
        target = (source[0] + delta[0], source[1] + delta[1])
        if action.args != (cell_name(source), cell_name(target)) or not lay.walkable(target):
            return None
        floor, wearing = state.floor, state.wearing
        picked = [h for h, c in floor if c == target]
        if picked:  # one slot: the new helmet replaces the one worn
            wearing = picked[0]
            floor = tuple((h, c) for h, c in floor if c != target)
        playing, won = True, False
        if target == lay.dragon_cell:  # the fight ends the game, won or lost
            playing, won = False, wearing in lay.winning_helmets
        return GameState(target, floor, wearing, playing, won)

    def _observe(self) -> Observation:
        return Observation(self._objects, self.atoms(self._state))

    def _reset(self, seed: int | None) -> Observation:
        # The placement is the game's (option ``seed``); a reset restarts that same game.
        self._state = self._initial
        self._episode_steps = 0
        return self._observe()

    def _step(self, action: GroundAction) -> StepResult:
        self._episode_steps += 1
        after = self._move(action)
        if after is not None:
            self._state = after
        return StepResult(self._observe(), self._state.won, 1.0 if self._state.won else None)

    # -- what the learner is given

    def skeleton(self) -> Domain:
        return self._skeleton

    @property
    def task_text(self) -> str:
        return task_text(self.layout)

    def oracle_goal(self) -> OracleGoal:
        return OracleGoal(Atom("won"))

    def render(self) -> bytes:
        return draw(self.layout, self._state)

    def text(self) -> str:
        """The game as the original's text grid: ``#`` wall, ``@`` agent, letters for the
        dragon (upper case) and the helmets on the floor, ``.`` floor."""
        lay, state = self.layout, self._state
        marks = {c: h for h, c in state.floor}
        rows = []
        for y in range(lay.size):
            row = ""
            for x in range(lay.size):
                cell = (x, y)
                if cell == state.agent:
                    row += "@"
                elif cell == lay.dragon_cell:
                    row += lay.dragon.upper()
                elif cell in marks:
                    row += marks[cell]
                else:
                    row += "." if lay.walkable(cell) else "#"
            rows.append(row)
        worn = state.wearing or "nothing"
        return "\n".join(rows) + f"\nwearing: {worn}"

    def measures(self) -> dict[str, float]:
        won = self._state.won and self._episode_steps <= WIN_WITHIN
        return {
            "win": 1.0 if won else 0.0,
            "episode_steps": float(self._episode_steps),
            "optimal_steps": float(optimal_steps(self.layout)),
        }

    # -- evaluation only

    def ground_truth(self) -> GroundTruth:
        """FOR EVALUATION ONLY. THE LEARNER MUST NEVER CALL THIS."""
        objects = " ".join(o.name for o in self._objects if o.types == ("cell",))
        helmets = " ".join(h for h, _, _ in self.layout.helmets)
        init = " ".join(str(a) for a in sorted(self.atoms(self._initial), key=str))
        problem = parse_problem(
            f"(define (problem rtfm-game) (:domain rtfm-rock-paper-scissors)"
            f" (:objects {objects} - cell {helmets} - helmet) (:init {init}) (:goal (won)))",
            self._domain,
        )
        return GroundTruth(self._domain, problem)


def domain_text(dragon: str) -> str:
    actions = "".join(_MOVE_ACTION.format(name=m, dragon=dragon) for m in MOVES)
    return _DOMAIN.format(dragon=dragon, actions=actions)


def task_text(layout: Layout) -> str:
    """The task and the document, in English."""
    lines = [
        f"Defeat the {layout.dragon} dragon. It is a {layout.dragon_element} dragon.",
        "Step onto a helmet to wear it; you can wear one helmet at a time.",
        "Fight the dragon by stepping onto it: only a helmet that beats it wins the fight.",
    ]
    for helmet, element, _ in layout.helmets:
        lines.append(f"The {helmet} helmet protects against {element}.")
    for helmet in layout.winning_helmets:
        lines.append(f"{helmet} beats {layout.dragon}.")
    return " ".join(lines)


def optimal_steps(layout: Layout) -> int:
    """The fewest moves from the start to a won fight: to a winning helmet, then to the
    dragon, never through the dragon's cell and never onto a helmet that would replace it."""
    winning = {c for h, e, c in layout.helmets if e == layout.dragon_element}
    others = {c for h, e, c in layout.helmets if e != layout.dragon_element}

    def distance(start: Cell, goal: set[Cell], avoid: set[Cell]) -> tuple[int, Cell]:
        seen, queue = {start}, deque([(start, 0)])
        while queue:
            cell, d = queue.popleft()
            if cell in goal:
                return d, cell
            for dx, dy in MOVES.values():
                nxt = (cell[0] + dx, cell[1] + dy)
                if layout.walkable(nxt) and nxt not in seen and nxt not in avoid:
                    seen.add(nxt)
                    queue.append((nxt, d + 1))
        raise ValueError("unreachable")  # an open room: never

    first, helmet = distance(layout.agent, winning, {layout.dragon_cell})
    second, _ = distance(helmet, {layout.dragon_cell}, others)
    return first + second


_COLOURS: dict[str, RGB] = {"fire": (214, 39, 40), "cold": (31, 119, 180), "poison": (44, 160, 44)}


def draw(layout: Layout, state: GameState, cell: int = 24) -> bytes:
    """Walls grey, floor white, the agent black (a band of its helmet's colour on top), the
    dragon a large square of its element's colour, helmets small squares of theirs."""
    canvas = Canvas(layout.size * cell, layout.size * cell)
    element = {h: e for h, e, _ in layout.helmets}
    for y in range(layout.size):
        for x in range(layout.size):
            if not layout.walkable((x, y)):
                canvas.rectangle(x * cell, y * cell, cell, cell, (110, 110, 110))
    dx, dy = layout.dragon_cell
    canvas.rectangle(
        dx * cell + 2, dy * cell + 2, cell - 4, cell - 4, _COLOURS[layout.dragon_element]
    )
    for helmet, (hx, hy) in state.floor:
        canvas.rectangle(
            hx * cell + 6, hy * cell + 6, cell - 12, cell - 12, _COLOURS[element[helmet]]
        )
    ax, ay = state.agent
    canvas.rectangle(ax * cell + 4, ay * cell + 4, cell - 8, cell - 8, (0, 0, 0))
    if state.wearing is not None:
        canvas.rectangle(
            ax * cell + 4, ay * cell + 4, cell - 8, 5, _COLOURS[element[state.wearing]]
        )
    return canvas.png()


@register("rtfm")
def make_rtfm(*, seed: int = 0, size: int = 10) -> RtfmEnvironment:
    """Options: ``seed`` (int: placement and names), ``size`` (5-12: the room's side,
    walls included; the paper's is 10)."""
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise EnvSpecError(f"option 'seed' must be an integer, got {seed!r}")
    if isinstance(size, bool) or not isinstance(size, int) or not 5 <= size <= 12:
        raise EnvSpecError(f"option 'size' must be an integer in 5..12, got {size!r}")
    return RtfmEnvironment(random_layout(size, seed))
