"""``overcooked``: the forced_coordination layout on the real Overcooked-AI dynamics.

The state and its transitions are those of PyPI ``overcooked-ai`` (1.1.0): its
``OvercookedGridworld`` MDP and ``get_state_transition``; its ``OvercookedEnv`` wrapper is not
used (it breaks on numpy 2). Two chefs, each with the paper's six actions: ``up``, ``down``,
``left``, ``right``, ``pick-up``, ``put-down``. The layout forces coordination: the left chef
(``agent1``) reaches the onion and dish dispensers, the right chef (``agent0``) the pots and
the serving window, and the counters between them are the only way across. Goal: deliver a
three-onion soup.

One environment step is one chef's action; the other chef does ``Action.STAY``. Mapping onto
the MDP (a step that does not apply is a silent no-op and sends nothing to the MDP):

- ``up ?a ?from ?to`` (and ``down``, ``left``, ``right``): one MDP move, if ``?a`` stands on
  ``?from`` and ``?to`` is the floor cell next to it in that direction. Moves that would only
  turn the chef (into a counter) are not actions of this interface: facing is set by
  ``pick-up``/``put-down`` themselves, so it is no part of the observed state.
- ``pick-up ?a ?c ?t ?k`` ("take a ?k from station ?t", empty-handed): the chef on ``?c``
  turns towards the station ``?t`` next to it (a move into it, blocked, so only a turn:
  one MDP step) and interacts (a second MDP step). It applies only if that makes the
  empty-handed chef hold ``?k``: an onion or a dish from a dispenser, an item from a counter.
  Otherwise the MDP state is left as it was (the interact is tried on a copy).
- ``put-down ?a ?c ?t ?k`` ("the ?k in hand onto or into ?t"): the same turn and interact;
  it applies only if it takes the held ``?k`` out of the hand: onto an empty counter, an onion
  into a pot with fewer than three, the dish into a pot whose soup is ready (the chef then
  holds the soup), the soup onto the serving window.

So NES counts these single actions, not MDP time steps (a pick-up is two, the third onion's
put-down three). In this layout no floor cell has a floor neighbour to its left or right:
``left`` and ``right`` never apply (in the MDP they could only turn a chef), so no learner
ever sees them work, and their ground-truth paths cap the F1 a learner can reach (91.1).

Cooking. In overcooked-ai 1.1.0 a pot with three onions does not start by itself: an
empty-handed interact starts it, and cooking then takes ``cook_time`` time steps (20 by
default). Here the MDP is built with ``cook_time=1`` (an MDP parameter) and the put-down of
the third onion is followed by that empty-handed interact (a third MDP step), so the soup is
ready right after the third onion, as in the classic game. Empty-handed interacts at a pot
are never issued otherwise (``pick-up`` only applies where it yields the item), so soups of
one or two onions, which no order accepts, cannot be cooked. Time is thus no part of the
PDDL.

Observation (perfect perception of the MDP state): ``(at ?a ?c)``, ``(hand-empty ?a)`` or
``(holding ?a ?k)``; a counter ``(clear ?t)`` or ``(on ?t ?k)``; a pot ``(pot-empty ?t)``,
``(pot-one ?t)`` or ``(pot-two ?t)`` with ``(accepts ?t onion)``, or ``(soup-ready ?t)`` with
``(accepts ?t dish)``; ``(delivered)`` once a soup was served. ``(clear ?t)``: nothing lies
on ``?t`` to be taken (also pots and the serving window, never dispensers); ``(keeps ?t)``:
what is put down on ``?t`` leaves the hand empty (counters, the serving window, a pot until
its soup is ready: the dish put into a ready pot comes back with the soup). Static:
``north``/``east`` between floor cells (``down`` reads ``north`` backwards), ``next`` from a
cell to an adjacent station, ``(counter ?t)`` with ``(accepts ?t k)`` for every kind,
``(serving ?t)`` with ``(accepts ?t soup)``, and a dispenser's ``(on ?t onion)`` or
``(on ?t dish)`` (it always offers its item). ``render()`` is the package's own
``StateVisualizer`` (pygame, run headless with ``SDL_VIDEODRIVER=dummy``).

Measure ``win``: the sparse reward the MDP paid for deliveries within the first
:data:`WIN_HORIZON` environment steps of the current episode (since the last reset), over the
optimal winning score, the reward of one three-onion soup (20), which the optimal plan earns
well within those steps; capped at 1. So ``win`` is 1 if a soup was delivered within 100
steps of the last reset, else 0. Also reported: ``episode_steps``, the steps since that
reset (failed ones included). The environment declares :data:`WIN_HORIZON` as its
``episode_horizon``, so a learner that served its soup later plans the soup run again from
a reset.

Options: ``seed`` (integer; the layout and its dynamics are deterministic, the seed only
labels the run).
"""

from __future__ import annotations

import contextlib
import io
import os
from dataclasses import dataclass
from functools import cache
from typing import Any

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
from app.pddl.model import Atom, Domain, GroundAction, TypedName
from app.pddl.parser import parse_domain, parse_problem

__all__ = ["DOMAIN", "WIN_HORIZON", "OvercookedEnvironment", "make_overcooked"]

LAYOUT = "forced_coordination"
WIN_HORIZON = 100
COOK_TIME = 1
KINDS = ("onion", "dish", "soup")

# The predicates are listed in this order on purpose: where two literals explain a
# conditional effect equally well the learner takes the first, and a pot's own level is the
# natural reason for what happens to it.
DOMAIN = """
(define (domain overcooked-forced-coordination)
  (:requirements :strips :typing :conditional-effects)
  (:types agent cell station kind)
  (:constants onion dish soup - kind)
  (:predicates
    (at ?a - agent ?c - cell)
    (north ?c - cell ?d - cell) (east ?c - cell ?d - cell)
    (next ?c - cell ?t - station)
    (pot-empty ?t - station) (pot-one ?t - station) (pot-two ?t - station)
    (soup-ready ?t - station)
    (clear ?t - station) (counter ?t - station) (serving ?t - station)
    (keeps ?t - station)
    (accepts ?t - station ?k - kind)
    (on ?t - station ?k - kind)
    (hand-empty ?a - agent)
    (holding ?a - agent ?k - kind)
    (delivered))
  (:action up
    :parameters (?a - agent ?from - cell ?to - cell)
    :precondition (and (at ?a ?from) (north ?from ?to))
    :effect (and (at ?a ?to) (not (at ?a ?from))))
  (:action down
    :parameters (?a - agent ?from - cell ?to - cell)
    :precondition (and (at ?a ?from) (north ?to ?from))
    :effect (and (at ?a ?to) (not (at ?a ?from))))
  (:action left
    :parameters (?a - agent ?from - cell ?to - cell)
    :precondition (and (at ?a ?from) (east ?to ?from))
    :effect (and (at ?a ?to) (not (at ?a ?from))))
  (:action right
    :parameters (?a - agent ?from - cell ?to - cell)
    :precondition (and (at ?a ?from) (east ?from ?to))
    :effect (and (at ?a ?to) (not (at ?a ?from))))
  (:action pick-up
    :parameters (?a - agent ?c - cell ?t - station ?k - kind)
    :precondition (and (at ?a ?c) (next ?c ?t) (hand-empty ?a) (on ?t ?k))
    :effect (and (holding ?a ?k) (not (hand-empty ?a))
                 (when (counter ?t) (and (not (on ?t ?k)) (clear ?t)))))
  (:action put-down
    :parameters (?a - agent ?c - cell ?t - station ?k - kind)
    :precondition (and (at ?a ?c) (next ?c ?t) (holding ?a ?k) (clear ?t) (accepts ?t ?k))
    :effect (and (not (holding ?a ?k))
                 (when (counter ?t) (and (on ?t ?k) (not (clear ?t))))
                 (when (keeps ?t) (hand-empty ?a))
                 (when (pot-empty ?t) (and (pot-one ?t) (not (pot-empty ?t))))
                 (when (pot-one ?t) (and (pot-two ?t) (not (pot-one ?t))))
                 (when (pot-two ?t)
                       (and (not (pot-two ?t)) (soup-ready ?t) (not (keeps ?t))
                            (not (accepts ?t onion)) (accepts ?t dish)))
                 (when (soup-ready ?t)
                       (and (holding ?a soup) (not (soup-ready ?t)) (keeps ?t) (pot-empty ?t)
                            (accepts ?t onion) (not (accepts ?t dish))))
                 (when (serving ?t) (delivered)))))
"""

# The MDP's directions, (dx, dy) with y growing downwards, and the move action of each.
MOVES: dict[str, tuple[int, int]] = {
    "up": (0, -1),
    "down": (0, 1),
    "left": (-1, 0),
    "right": (1, 0),
}
# (north ?c ?d): ?d is the floor cell north of ?c; (east ?c ?d) likewise. Their converses
# are not predicates of their own: a relation and its mirror image are always false
# together, so a failure could never single out which of the two was needed.
RELATION = {"up": "north", "right": "east"}
STATION_NAMES = {"X": "counter", "P": "pot", "O": "onions", "D": "dishes", "S": "serving"}
INTERACT = "interact"
STAY = (0, 0)

Pos = tuple[int, int]


def _mdp_module() -> Any:
    """overcooked-ai, imported on first use (it is an optional extra: ``.[overcooked]``)."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        # Importing the package imports gym (for its OvercookedEnv, unused here), which prints
        # a notice about numpy 2 to stderr: not ours to show.
        with contextlib.redirect_stderr(io.StringIO()):
            from overcooked_ai_py.mdp import overcooked_mdp
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise EnvSpecError(
            "environment 'overcooked' needs the overcooked-ai package: "
            "pip install -e '.[overcooked]'"
        ) from exc
    return overcooked_mdp


@dataclass(frozen=True)
class Layout:
    """The grid as PDDL objects: floor cells, the stations next to them, static facts."""

    floor: dict[str, Pos]
    stations: dict[str, Pos]
    terrain: dict[str, str]  # station name -> terrain letter
    static: frozenset[Atom]

    @classmethod
    def of(cls, terrain: list[list[str]]) -> Layout:
        height, width = len(terrain), len(terrain[0])
        floor = {
            f"cell-{x}-{y}": (x, y)
            for y in range(height)
            for x in range(width)
            if terrain[y][x] == " "
        }
        at = {pos: name for name, pos in floor.items()}
        stations: dict[str, Pos] = {}
        letters: dict[str, str] = {}
        static: set[Atom] = set()
        for name, (x, y) in floor.items():
            for move, (dx, dy) in MOVES.items():
                nx, ny = x + dx, y + dy
                if not (0 <= nx < width and 0 <= ny < height):
                    continue
                if (nx, ny) in at:
                    if move in RELATION:
                        static.add(Atom(RELATION[move], (name, at[nx, ny])))
                    continue
                letter = terrain[ny][nx]
                station = f"{STATION_NAMES[letter]}-{nx}-{ny}"
                stations[station] = (nx, ny)
                letters[station] = letter
                static.add(Atom("next", (name, station)))
        for station, letter in letters.items():
            # A dispenser always offers its item: (on <dispenser> <item>) never changes.
            if letter == "O":
                static.add(Atom("on", (station, "onion")))
            elif letter == "D":
                static.add(Atom("on", (station, "dish")))
            elif letter == "S":
                static |= {
                    Atom("serving", (station,)),
                    Atom("keeps", (station,)),
                    Atom("clear", (station,)),
                    Atom("accepts", (station, "soup")),
                }
            elif letter == "X":  # a counter takes any item, when clear
                static |= {Atom("counter", (station,)), Atom("keeps", (station,))}
                static |= {Atom("accepts", (station, kind)) for kind in KINDS}
        return cls(floor, dict(sorted(stations.items())), letters, frozenset(static))


class OvercookedEnvironment(Environment):
    name = "overcooked"
    observability = Observability.FULL
    episode_horizon = WIN_HORIZON  # Win counts a soup served within it

    def __init__(self, seed: int = 0) -> None:
        super().__init__()
        self._mdp_lib = _mdp_module()
        self._mdp = self._mdp_lib.OvercookedGridworld.from_layout_name(LAYOUT, cook_time=COOK_TIME)
        self._action_cls = __import__("overcooked_ai_py.mdp.actions", fromlist=["Action"]).Action
        self._layout = Layout.of(self._mdp.terrain_mtx)
        self._domain = _domain()
        self._agents = tuple(f"agent{i}" for i in range(len(self._mdp.start_player_positions)))
        self._seed = seed
        self._objects = (
            *(TypedName(a, ("agent",)) for a in self._agents),
            *(TypedName(c, ("cell",)) for c in self._layout.floor),
            *(TypedName(t, ("station",)) for t in self._layout.stations),
            *self._domain.constants,
        )
        self._state = self._mdp.get_standard_start_state()
        self._delivered = False
        self._episode_steps = 0
        self._score = 0.0  # sparse reward earned within WIN_HORIZON steps of the reset
        self._initial_atoms = self._atoms()
        self._problem = parse_problem(self._problem_text(), self._domain)

    # -- the state as atoms

    def _atoms(self) -> frozenset[Atom]:
        atoms = set(self._layout.static)
        for agent, player in zip(self._agents, self._state.players, strict=True):
            atoms.add(Atom("at", (agent, self._cell(player.position))))
            held = player.held_object
            if held is None:
                atoms.add(Atom("hand-empty", (agent,)))
            else:
                atoms.add(Atom("holding", (agent, held.name)))
        for station, pos in self._layout.stations.items():
            letter = self._layout.terrain[station]
            obj = self._state.objects.get(pos)
            if letter == "X":
                atoms.add(Atom("on", (station, obj.name)) if obj else Atom("clear", (station,)))
            elif letter == "P":
                atoms |= self._pot_atoms(station, obj)
        if self._delivered:
            atoms.add(Atom("delivered"))
        return frozenset(atoms)

    @staticmethod
    def _pot_atoms(station: str, soup: Any) -> set[Atom]:
        idle = {Atom("keeps", (station,)), Atom("accepts", (station, "onion"))}
        idle.add(Atom("clear", (station,)))  # nothing lies in a pot to be picked up
        if soup is None:
            return {Atom("pot-empty", (station,)), *idle}
        if soup.is_ready:
            return {
                Atom("soup-ready", (station,)),
                Atom("accepts", (station, "dish")),
                Atom("clear", (station,)),
            }
        level = len(soup.ingredients)
        # With cook_time 1 and the third onion's interact a soup is never idle at three
        # onions nor cooking: anything else would be a state the PDDL cannot describe.
        if not soup.is_idle or level > 2:
            raise RuntimeError(f"pot {station} in an unexpected state: {soup!r}")
        name = ("pot-empty", "pot-one", "pot-two")[level]
        return {Atom(name, (station,)), *idle}

    def _cell(self, pos: Pos) -> str:
        return f"cell-{pos[0]}-{pos[1]}"

    def _observe(self) -> Observation:
        return Observation(self._objects, self._atoms())

    # -- acting

    def _reset(self, seed: int | None) -> Observation:
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, int):
                raise TypeError(f"reset() takes an integer seed, got {seed!r}")
            self._seed = seed
        self._state = self._mdp.get_standard_start_state()
        self._delivered = False
        self._episode_steps = 0
        self._score = 0.0
        return self._observe()

    def _step(self, action: GroundAction) -> StepResult:
        self._episode_steps += 1
        outcome = self._outcome(action)
        if outcome is not None:
            self._state, reward, served = outcome
            self._delivered = self._delivered or served
            if self._episode_steps <= WIN_HORIZON:
                self._score += reward
        return StepResult(self._observe(), self._delivered)

    def _transition(self, state: Any, index: int, act: Any) -> tuple[Any, float, bool]:
        joint = [STAY] * len(self._agents)
        joint[index] = act
        new, infos = self._mdp.get_state_transition(state, tuple(joint))
        served = bool(infos["event_infos"]["soup_delivery"][index])
        return new, float(sum(infos["sparse_reward_by_agent"])), served

    def _outcome(self, action: GroundAction) -> tuple[Any, float, bool] | None:
        """The MDP state after ``action``, or None where it does not apply (a no-op)."""
        args = action.args
        if not all(isinstance(a, str) for a in args) or not args or args[0] not in self._agents:
            return None
        index = self._agents.index(args[0])
        player = self._state.players[index]
        floor, stations = self._layout.floor, self._layout.stations
        if action.name in MOVES and len(args) == 3:
            start, target = floor.get(args[1]), floor.get(args[2])
            dx, dy = MOVES[action.name]
            if start is None or start != player.position or target is None:
                return None
            if target != (start[0] + dx, start[1] + dy):
                return None
            return self._transition(self._state, index, (dx, dy))
        if action.name not in ("pick-up", "put-down") or len(args) != 4:
            return None
        cell, station, kind = floor.get(args[1]), stations.get(args[2]), args[3]
        if cell is None or cell != player.position or station is None or kind not in KINDS:
            return None
        facing = (station[0] - cell[0], station[1] - cell[1])
        if facing not in MOVES.values():
            return None
        held = player.held_object.name if player.held_object else None
        if (held is None) != (action.name == "pick-up"):
            return None
        if action.name == "put-down" and held != kind:
            return None
        turned, r1, s1 = self._transition(self._state, index, facing)  # blocked: a turn
        state, r2, s2 = self._transition(turned, index, self._action_cls.INTERACT)
        after = state.players[index].held_object
        after_name = after.name if after else None
        if action.name == "pick-up" and after_name != kind:
            return None
        if action.name == "put-down" and after_name == kind:
            return None
        reward, served = r1 + r2, s1 or s2
        soup = state.objects.get(station)
        if soup is not None and soup.name == "soup" and soup.is_idle and soup.is_full:
            # overcooked-ai 1.1.0 needs an empty-handed interact to start the full pot.
            state, r3, s3 = self._transition(state, index, self._action_cls.INTERACT)
            reward, served = reward + r3, served or s3
        return state, reward, served

    # -- what the learner is given

    def skeleton(self) -> Domain:
        return self._domain.skeleton()

    @property
    def task_text(self) -> str:
        return (
            "Two chefs share a kitchen split by a wall of counters. Cook and deliver an "
            "onion soup: put three onions in a pot, take the soup in a dish and deliver it "
            "at the serving window."
        )

    def oracle_goal(self) -> OracleGoal:
        return OracleGoal(self._problem.goal)

    def render(self) -> bytes:
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # no display here: draw off-screen
        import pygame

        surface = _visualizer().render_state(self._state, grid=self._mdp.terrain_mtx)
        buffer = io.BytesIO()
        pygame.image.save(surface, buffer, "state.png")
        return buffer.getvalue()

    def measures(self) -> dict[str, float]:
        return {
            "win": min(1.0, self._score / OPTIMAL_SCORE),
            "episode_steps": float(self._episode_steps),
        }

    # -- evaluation only

    def _problem_text(self) -> str:
        objects = " ".join(
            f"{o.name} - {o.types[0]}" for o in self._objects if o not in self._domain.constants
        )
        init = " ".join(sorted(str(a) for a in self._initial_atoms))
        return (
            f"(define (problem forced-coordination) (:domain overcooked-forced-coordination)"
            f" (:objects {objects}) (:init {init}) (:goal (delivered)))"
        )

    def ground_truth(self) -> GroundTruth:
        """FOR EVALUATION ONLY. THE LEARNER MUST NEVER CALL THIS."""
        return GroundTruth(self._domain, self._problem)


OPTIMAL_SCORE = 20.0  # the MDP's reward for the three-onion recipe (Recipe.value default)


@cache
def _domain() -> Domain:
    return parse_domain(DOMAIN)


@cache
def _visualizer() -> Any:
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    from overcooked_ai_py.visualization.state_visualizer import StateVisualizer

    return StateVisualizer(is_rendering_hud=False)


@register("overcooked")
def make_overcooked(*, seed: int = 0) -> OvercookedEnvironment:
    """Options: ``seed`` (integer; the layout is deterministic)."""
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise EnvSpecError(f"option 'seed' must be an integer, got {seed!r}")
    return OvercookedEnvironment(seed)
