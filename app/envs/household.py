"""``household``: ALFRED-style homes generated per seed, partially observed.

A home has a kitchen (fridge, microwave, sink basin, countertops, cabinets, a drawer) and a
living room (side table with a desk lamp, shelf, drawer, dining table); every receptacle
stands at its own location, the agent starts in the hall. Objects (apple, potato, tomato,
mug, book, bread, lettuce, cup, a knife, the lamp) lie in receptacles. The dynamics are
written here natively; the ground truth is the ALFRED PDDL domain reduced to the paper's ten
actions (``household.pddl`` beside this file says how it was reduced), and a property test
checks that the two agree.

**Partial observability.** Every object is named up front, but the agent sees an object (its
location, receptacle, state and properties) only while it holds it, or while it is at the
object's location and the object is not inside a closed receptacle; it sees a receptacle's
``opened`` only at its location. Everything else about those objects is ``hidden``: unknown,
not false. Static facts of receptacles and locations, the agent's own location and hand are
always seen. :meth:`HouseholdEnvironment.survey` is the exploration the paper's ALFRED agent
makes first: go to every receptacle, open the closed ones and close them again.

Tasks follow ALFRED's goal templates: ``pick_and_place``, ``pick_clean_then_place``,
``pick_heat_then_place``, ``pick_cool_then_place``, ``look_at_obj_in_light`` and
``pick_slice_then_place``, with English instructions. Options: ``seed`` (home and task),
``template`` (one of those, default chosen by the seed), ``observability`` ("partial" or
"full"). Measures: ``sr`` (the whole goal holds) and ``gc`` (the fraction of its conditions
that hold), as ALFRED defines them.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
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
from app.envs.png import RGB, Canvas
from app.envs.registry import register
from app.pddl.model import And, Atom, Domain, GroundAction, Problem, TypedName
from app.pddl.parser import parse_domain
from app.pddl.writer import formula

__all__ = [
    "TEMPLATES",
    "Home",
    "HouseholdEnvironment",
    "generate_home",
    "make_household",
    "training_examples",
]

DOMAIN_TEXT = (Path(__file__).with_name("household.pddl")).read_text(encoding="utf-8")
AGENT = "agent1"
START = "loc_hall"

TEMPLATES = (
    "pick_and_place",
    "pick_clean_then_place",
    "pick_heat_then_place",
    "pick_cool_then_place",
    "look_at_obj_in_light",
    "pick_slice_then_place",
)

# receptacle kind -> (openable, rtype, room)
RECEPTACLES: dict[str, tuple[bool, str, str]] = {
    "fridge": (True, "fridgetype", "kitchen"),
    "microwave": (True, "microwavetype", "kitchen"),
    "sinkbasin": (False, "sinkbasintype", "kitchen"),
    "countertop": (False, "countertoptype", "kitchen"),
    "cabinet": (True, "cabinettype", "kitchen"),
    "drawer": (True, "drawertype", "kitchen"),
    "sidetable": (False, "sidetabletype", "livingroom"),
    "shelf": (False, "shelftype", "livingroom"),
    "diningtable": (False, "diningtabletype", "livingroom"),
}

# object kind -> (properties, receptacle kinds it may start in)
_FOOD = ("fridge", "countertop", "diningtable", "cabinet")
OBJECTS: dict[str, tuple[frozenset[str], tuple[str, ...]]] = {
    "apple": (frozenset({"cleanable", "heatable", "coolable", "sliceable"}), _FOOD),
    "potato": (frozenset({"cleanable", "heatable", "coolable", "sliceable"}), _FOOD),
    "tomato": (frozenset({"cleanable", "heatable", "coolable", "sliceable"}), _FOOD),
    "bread": (frozenset({"heatable", "coolable", "sliceable"}), _FOOD),
    "lettuce": (frozenset({"cleanable", "coolable", "sliceable"}), _FOOD),
    "mug": (frozenset({"cleanable", "heatable", "coolable"}), ("cabinet", "countertop", "shelf")),
    "cup": (frozenset({"cleanable", "heatable", "coolable"}), ("cabinet", "countertop", "shelf")),
    "book": (frozenset(), ("shelf", "diningtable", "drawer", "sidetable")),
    "knife": (frozenset({"cleanable"}), ("drawer", "countertop", "diningtable")),
}
_PLACES = ("countertop", "cabinet", "drawer", "shelf", "diningtable", "sidetable")
_WORDS = {"sinkbasin": "sink basin", "countertop": "countertop", "diningtable": "dining table"}

_PHRASES: dict[str, tuple[str, ...]] = {
    "pick_and_place": (
        "Put {a} {o} in {r}.",
        "Pick up {a} {o} and put it in {r}.",
        "Move {a} {o} to {r}.",
    ),
    "pick_clean_then_place": (
        "Put a clean {o} in {r}.",
        "Rinse {a} {o} in the sink and put it in {r}.",
        "Clean {a} {o} and place it in {r}.",
    ),
    "pick_heat_then_place": (
        "Put a hot {o} in {r}.",
        "Heat {a} {o} in the microwave and put it in {r}.",
        "Warm up {a} {o} and place it in {r}.",
    ),
    "pick_cool_then_place": (
        "Put a cool {o} in {r}.",
        "Chill {a} {o} in the fridge and put it in {r}.",
        "Cool {a} {o} and place it in {r}.",
    ),
    "look_at_obj_in_light": (
        "Examine {a} {o} under the desk lamp.",
        "Look at {a} {o} in the light of the desk lamp.",
        "Hold {a} {o} and turn on the desk lamp.",
    ),
    "pick_slice_then_place": (
        "Put a sliced {o} in {r}.",
        "Slice {a} {o} with the knife and put it in {r}.",
        "Cut {a} {o} and place it in {r}.",
    ),
}


def _kind(name: str) -> str:
    return name.rstrip("0123456789")


def _spoken(name: str) -> str:
    kind, number = _kind(name), name[len(_kind(name)) :]
    return f"{_WORDS.get(kind, kind)} {number}".strip()


def location_of(receptacle: str) -> str:
    return f"loc_{receptacle}"


@dataclass
class Home:
    """A generated home and task: the static layout and the initial dynamic state."""

    receptacles: tuple[str, ...]
    objects: tuple[str, ...]  # the desk lamp included
    start_in: dict[str, str]  # object -> receptacle
    template: str
    target: str  # the object the task is about
    place: str | None  # the receptacle it should end in (None for look_at_obj_in_light)
    instruction: str
    properties: dict[str, frozenset[str]] = field(default_factory=dict)

    @property
    def locations(self) -> tuple[str, ...]:
        return (START, *(location_of(r) for r in self.receptacles))

    def rtype(self, receptacle: str) -> str:
        return RECEPTACLES[_kind(receptacle)][1]

    def openable(self, receptacle: str) -> bool:
        return RECEPTACLES[_kind(receptacle)][0]

    def otype(self, obj: str) -> str:
        return f"{_kind(obj)}type"

    def goal_atoms(self) -> tuple[Atom, ...]:
        o = self.target
        if self.template == "look_at_obj_in_light":
            lamp_at = location_of(self.start_in["desklamp1"])
            return (
                Atom("holds", (AGENT, o)),
                Atom("ison", ("desklamp1",)),
                Atom("atlocation", (AGENT, lamp_at)),
            )
        assert self.place is not None
        state = {
            "pick_clean_then_place": "isclean",
            "pick_heat_then_place": "ishot",
            "pick_cool_then_place": "iscool",
            "pick_slice_then_place": "issliced",
        }.get(self.template)
        placed = Atom("inreceptacle", (o, self.place))
        return (Atom(state, (o,)), placed) if state else (placed,)


def generate_home(seed: int, template: str | None = None) -> Home:
    """The home and task of ``seed`` (the template too, unless given)."""
    rng = random.Random(f"psalm-v/household/{seed}")
    chosen = template or TEMPLATES[seed % len(TEMPLATES)]
    counts = {
        "fridge": 1,
        "microwave": 1,
        "sinkbasin": 1,
        "countertop": 1,
        "cabinet": rng.randint(1, 2),
        "drawer": 1,
        "sidetable": 1,
        "shelf": rng.randint(0, 1),
        "diningtable": 1,
    }
    receptacles = tuple(f"{k}{i}" for k, n in counts.items() for i in range(1, n + 1))
    by_kind = {k: [r for r in receptacles if _kind(r) == k] for k in counts}
    needed = {
        "pick_clean_then_place": "cleanable",
        "pick_heat_then_place": "heatable",
        "pick_cool_then_place": "coolable",
        "pick_slice_then_place": "sliceable",
    }.get(chosen)
    kinds = [k for k in OBJECTS if k != "knife"]
    candidates = [k for k in kinds if needed is None or needed in OBJECTS[k][0]]
    if chosen == "look_at_obj_in_light":
        candidates = ["book", "mug", "cup"]
    target_kind = rng.choice(candidates)
    others = rng.sample([k for k in kinds if k != target_kind], rng.randint(2, 3))
    kinds_here = sorted({target_kind, *others, "knife"})
    objects = (*(f"{k}1" for k in kinds_here), "desklamp1")
    start_in = {}
    for obj in objects[:-1]:
        kinds_there = [k for k in OBJECTS[_kind(obj)][1] if by_kind[k]]
        start_in[obj] = rng.choice(by_kind[rng.choice(kinds_there)])
    start_in["desklamp1"] = "sidetable1"
    properties = {o: OBJECTS[_kind(o)][0] for o in objects[:-1]}
    properties["desklamp1"] = frozenset({"toggleable"})
    target = f"{target_kind}1"
    place = None
    if chosen != "look_at_obj_in_light":
        place = rng.choice(
            [r for r in receptacles if _kind(r) in _PLACES and r != start_in[target]]
        )
    phrase = rng.choice(_PHRASES[chosen])
    article = "an" if target_kind[0] in "aeiou" else "a"
    instruction = phrase.format(a=article, o=target_kind, r=_spoken(place) if place else "")
    return Home(receptacles, objects, start_in, chosen, target, place, instruction, properties)


# --------------------------------------------------------------------------- the dynamics


@dataclass
class _State:
    at: str
    held: str | None
    opened: set[str]
    inside: dict[str, str]  # object -> receptacle, for objects not held
    clean: set[str] = field(default_factory=set)
    hot: set[str] = field(default_factory=set)
    cool: set[str] = field(default_factory=set)
    on: set[str] = field(default_factory=set)
    toggled: set[str] = field(default_factory=set)
    sliced: set[str] = field(default_factory=set)


class HouseholdEnvironment(Environment):
    name = "household"

    def __init__(self, home: Home, *, full: bool = False) -> None:
        super().__init__()
        self.home = home
        self.full = full
        self.observability = Observability.FULL if full else Observability.MASKED
        self._domain = parse_domain(DOMAIN_TEXT, source="household.pddl")
        self._skeleton = self._domain.skeleton()
        self._objects = self._typed_objects()
        self._state = self._initial()

    # -- the home as PDDL

    def _typed_objects(self) -> tuple[TypedName, ...]:
        h = self.home
        constants = {c.name for c in self._domain.constants}
        rtypes = sorted({h.rtype(r) for r in h.receptacles} - constants)
        otypes = sorted({h.otype(o) for o in h.objects} - constants)
        return (
            TypedName(AGENT, ("agent",)),
            *(TypedName(loc, ("location",)) for loc in h.locations),
            *(TypedName(r, ("receptacle",)) for r in h.receptacles),
            *(TypedName(o, ("item",)) for o in h.objects),
            *(TypedName(t, ("rtype",)) for t in rtypes),
            *(TypedName(t, ("otype",)) for t in otypes),
            *self._domain.constants,
        )

    def _initial(self) -> _State:
        return _State(at=START, held=None, opened=set(), inside=dict(self.home.start_in))

    def _static_atoms(self) -> set[Atom]:
        h = self.home
        atoms = set()
        for r in h.receptacles:
            atoms.add(Atom("receptacleatlocation", (r, location_of(r))))
            atoms.add(Atom("receptacletype", (r, h.rtype(r))))
            if h.openable(r):
                atoms.add(Atom("openable", (r,)))
        return atoms

    def _object_atoms(self, s: _State, o: str) -> set[Atom]:
        atoms = {Atom("objecttype", (o, self.home.otype(o)))}
        atoms |= {Atom(p, (o,)) for p in self.home.properties[o]}
        if s.held == o:
            atoms.add(Atom("holds", (AGENT, o)))
        else:
            r = s.inside[o]
            atoms.add(Atom("inreceptacle", (o, r)))
            atoms.add(Atom("objectatlocation", (o, location_of(r))))
        for predicate, members in (
            ("isclean", s.clean),
            ("ishot", s.hot),
            ("iscool", s.cool),
            ("ison", s.on),
            ("istoggled", s.toggled),
            ("issliced", s.sliced),
        ):
            if o in members:
                atoms.add(Atom(predicate, (o,)))
        return atoms

    def atoms(self) -> frozenset[Atom]:
        """The true state as ground atoms."""
        s = self._state
        atoms = self._static_atoms()
        atoms.add(Atom("atlocation", (AGENT, s.at)))
        if s.held is None:
            atoms.add(Atom("handempty", (AGENT,)))
        atoms |= {Atom("opened", (r,)) for r in s.opened}
        for o in self.home.objects:
            atoms |= self._object_atoms(s, o)
        return frozenset(atoms)

    def problem(self) -> Problem:
        """The task as a PDDL problem over the ground-truth domain."""
        saved, self._state = self._state, self._initial()
        init = self.atoms()
        self._state = saved
        constants = {c.name for c in self._domain.constants}
        objects = tuple(o for o in self._objects if o.name not in constants)
        return Problem("household", self._domain.name, objects, init, And(self.home.goal_atoms()))

    # -- what the agent sees

    def visible(self, o: str) -> bool:
        s = self._state
        if s.held == o:
            return True
        r = s.inside[o]
        return location_of(r) == s.at and (not self.home.openable(r) or r in s.opened)

    def _object_space(self, o: str) -> set[Atom]:
        """Every well-typed atom about object ``o`` (hidden wholesale while it is unseen)."""
        h = self.home
        # Not (holds agent o): the agent knows what its hand holds, seen or not.
        out = {Atom("objectatlocation", (o, loc)) for loc in h.locations}
        out |= {Atom("inreceptacle", (o, r)) for r in h.receptacles}
        out |= {Atom("objecttype", (o, t.name)) for t in self._objects if t.types == ("otype",)}
        out.add(Atom("objecttype", (o, "knifetype")))
        for p in ("isclean", "cleanable", "ishot", "heatable", "iscool", "coolable"):
            out.add(Atom(p, (o,)))
        for p in ("toggleable", "ison", "istoggled", "sliceable", "issliced"):
            out.add(Atom(p, (o,)))
        return out

    def _observe(self) -> Observation:
        true = self.atoms()
        image = None
        if self.full:
            return Observation(self._objects, true, frozenset(), image)
        hidden: set[Atom] = set()
        for o in self.home.objects:
            if not self.visible(o):
                hidden |= self._object_space(o)
        for r in self.home.receptacles:
            if location_of(r) != self._state.at:
                hidden.add(Atom("opened", (r,)))
        return Observation(self._objects, true - hidden, frozenset(hidden), image)

    def render(self) -> bytes:
        """The home as the agent would see it from above: a column per receptacle (open
        ones light), its objects as squares coloured by kind, the agent's column marked,
        the held object above the agent. Everything is drawn, seen or not: the picture is
        for people watching the run, the learner gets the observation."""
        return draw_home(self.home, self._state)

    # -- acting

    def _reset(self, seed: int | None) -> Observation:
        # The home is fixed by the option seed; a reset returns to its initial state.
        self._state = self._initial()
        return self._observe()

    def _step(self, action: GroundAction) -> StepResult:
        handler = _ACTIONS.get(action.name.lower())
        known = {o.name for o in self._objects}
        if handler is not None and all(a in known for a in action.args):
            handler(self, *action.args)  # type: ignore[operator]
        return StepResult(self._observe(), self.success())

    def _at(self, agent: str, loc: str) -> bool:
        return agent == AGENT and self._state.at == loc

    def _receptacle_at(self, r: str, loc: str) -> bool:
        return r in self.home.receptacles and location_of(r) == loc

    def _object_at(self, o: str, loc: str) -> bool:
        s = self._state
        return o in s.inside and s.held != o and location_of(s.inside[o]) == loc

    def _reachable(self, r: str) -> bool:
        """Inside an openable receptacle only while it is open."""
        return not self.home.openable(r) or r in self._state.opened

    def _goto(self, a: str, start: str, end: str) -> None:
        if self._at(a, start) and end in self.home.locations:
            self._state.at = end

    def _open(self, a: str, loc: str, r: str) -> None:
        if self._at(a, loc) and self._receptacle_at(r, loc) and self.home.openable(r):
            self._state.opened.add(r)

    def _close(self, a: str, loc: str, r: str) -> None:
        if self._at(a, loc) and self._receptacle_at(r, loc) and self.home.openable(r):
            self._state.opened.discard(r)

    def _pickup(self, a: str, loc: str, o: str, r: str) -> None:
        s = self._state
        ok = self._at(a, loc) and self._object_at(o, loc) and s.inside.get(o) == r
        if ok and self._receptacle_at(r, loc) and s.held is None and self._reachable(r):
            del s.inside[o]
            s.held = o

    def _put(self, a: str, loc: str, o: str, r: str) -> None:
        s = self._state
        ok = self._at(a, loc) and self._receptacle_at(r, loc) and s.held == o
        if ok and self._reachable(r):
            s.inside[o] = r
            s.held = None

    def _treat(
        self, kind: str, needs: str, into: set[str], a: str, loc: str, r: str, o: str
    ) -> None:
        h, s = self.home, self._state
        ok = r in h.receptacles and h.rtype(r) == kind and self._at(a, loc)
        if ok and self._receptacle_at(r, loc) and s.held == o and needs in h.properties[o]:
            into.add(o)

    def _clean(self, a: str, loc: str, r: str, o: str) -> None:
        self._treat("sinkbasintype", "cleanable", self._state.clean, a, loc, r, o)

    def _heat(self, a: str, loc: str, r: str, o: str) -> None:
        self._treat("microwavetype", "heatable", self._state.hot, a, loc, r, o)

    def _cool(self, a: str, loc: str, r: str, o: str) -> None:
        self._treat("fridgetype", "coolable", self._state.cool, a, loc, r, o)

    def _toggle(self, a: str, loc: str, o: str) -> None:
        s = self._state
        toggleable = o in self.home.objects and "toggleable" in self.home.properties[o]
        if toggleable and self._at(a, loc) and self._object_at(o, loc):
            s.on ^= {o}
            s.toggled.add(o)

    def _slice(self, a: str, loc: str, co: str, ko: str) -> None:
        s, h = self._state, self.home
        if co in h.objects and ko in h.objects and h.otype(ko) == "knifetype":
            ok = self._at(a, loc) and self._object_at(co, loc) and s.held == ko
            if ok and "sliceable" in h.properties[co]:
                s.sliced.add(co)

    # -- what the learner is given

    def skeleton(self) -> Domain:
        return self._skeleton

    @property
    def task_text(self) -> str:
        return self.home.instruction

    def oracle_goal(self) -> OracleGoal:
        return OracleGoal(And(self.home.goal_atoms()))

    def survey(self) -> tuple[GroundAction, ...]:
        """Go to every receptacle; open each closed one and close it again."""
        steps, here = [], START
        for r in self.home.receptacles:
            there = location_of(r)
            steps.append(GroundAction("gotolocation", (AGENT, here, there)))
            here = there
            if self.home.openable(r):
                steps.append(GroundAction("openobject", (AGENT, there, r)))
                steps.append(GroundAction("closeobject", (AGENT, there, r)))
        return tuple(steps)

    # -- evaluation only

    def success(self) -> bool:
        true = self.atoms()
        return all(a in true for a in self.home.goal_atoms())

    def measures(self) -> dict[str, float]:
        true = self.atoms()
        goal = self.home.goal_atoms()
        held = sum(a in true for a in goal)
        return {"sr": float(held == len(goal)), "gc": held / len(goal)}

    def ground_truth(self) -> GroundTruth:
        """FOR EVALUATION ONLY. THE LEARNER MUST NEVER CALL THIS."""
        return GroundTruth(self._domain, self.problem())


_ACTIONS = {
    "gotolocation": HouseholdEnvironment._goto,
    "openobject": HouseholdEnvironment._open,
    "closeobject": HouseholdEnvironment._close,
    "pickupobject": HouseholdEnvironment._pickup,
    "putobject": HouseholdEnvironment._put,
    "cleanobject": HouseholdEnvironment._clean,
    "heatobject": HouseholdEnvironment._heat,
    "coolobject": HouseholdEnvironment._cool,
    "toggleobject": HouseholdEnvironment._toggle,
    "sliceobject": HouseholdEnvironment._slice,
}


_KIND_COLOURS: tuple[RGB, ...] = (
    (214, 39, 40),
    (255, 127, 14),
    (44, 160, 44),
    (31, 119, 180),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (23, 190, 207),
)


def _colour(obj: str) -> RGB:
    kind = _kind(obj)
    return _KIND_COLOURS[sum(map(ord, kind)) % len(_KIND_COLOURS)]


def draw_home(home: Home, state: _State, size: int = 16) -> bytes:
    column, gap = 3 * size, 6
    width = len(home.receptacles) * (column + gap) + gap
    height = 9 * size
    canvas = Canvas(width, height)
    for i, r in enumerate(home.receptacles):
        x = gap + i * (column + gap)
        closed = home.openable(r) and r not in state.opened
        canvas.rectangle(
            x, 3 * size, column, 6 * size - gap, (120, 120, 120) if closed else (225, 225, 210)
        )
        inside = sorted(o for o, where in state.inside.items() if where == r and o != state.held)
        for j, o in enumerate(inside):
            canvas.rectangle(
                x + 4 + (j % 2) * (size + 4),
                4 * size + (j // 2) * (size + 4),
                size,
                size,
                _colour(o),
            )
        if state.at == location_of(r):  # the agent stands here
            canvas.rectangle(x, 2 * size, column, size // 2, (0, 0, 0))
            if state.held is not None:
                canvas.rectangle(x + size, 2, size, size, _colour(state.held))
    return canvas.png()


def training_examples(count: int = 60, first_seed: int = 100_000) -> list[tuple[str, str]]:
    """(instruction, goal) pairs from homes of seeds the benchmark never uses, every
    template equally often: the training split for retrieval-augmented goal generation."""
    out = []
    for seed in range(first_seed, first_seed + count):
        home = generate_home(seed)
        out.append((home.instruction, formula(And(home.goal_atoms()))))
    return out


@register("household")
def make_household(
    *, seed: int = 0, template: str | None = None, observability: str = "partial"
) -> HouseholdEnvironment:
    """Options: ``seed`` (int: the home and the task), ``template`` (one of
    :data:`TEMPLATES`, default by seed), ``observability`` ("partial" | "full")."""
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise EnvSpecError(f"option 'seed' must be an integer, got {seed!r}")
    if template is not None and template not in TEMPLATES:
        raise EnvSpecError(
            f"option 'template' must be one of {', '.join(TEMPLATES)}, got {template!r}"
        )
    if observability not in ("partial", "full"):
        raise EnvSpecError(
            f"option 'observability' must be 'partial' or 'full', got {observability!r}"
        )
    return HouseholdEnvironment(generate_home(seed, template), full=observability == "full")
