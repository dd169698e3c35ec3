"""Reading hidden atoms from the views around them (persistence.py)."""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

from app.envs.pddl_env import PddlEnvironment
from app.induction.evidence import Snapshot, Transition
from app.induction.persistence import PersistentViews, persistent_views
from app.induction.runner import InductionResult, induce
from app.induction.state import LoopConfig
from app.pddl.model import Atom, GroundAction
from app.pddl.parser import parse_domain

AT_S1 = Atom("at", ("driver", "s1"))
AT_S2 = Atom("at", ("driver", "s2"))
TRUCK = Atom("at", ("truck", "s1"))
WALK = GroundAction("walk", ("driver", "s1", "s2"))
WAIT = GroundAction("wait", ("truck",))
DRIVE = GroundAction("drive", ("truck", "s1", "s2"))


def view(true: set[Atom], hidden: set[Atom] | None = None) -> Snapshot:
    return Snapshot(frozenset(true), frozenset(hidden or ()))


def chain(actions: list[GroundAction], views: list[Snapshot]) -> list[Transition]:
    return [Transition(a, views[i], views[i + 1]) for i, a in enumerate(actions)]


def test_a_success_whose_changes_were_hidden_shows_them_a_step_later() -> None:
    # The walk moved the driver, but both of its atoms were hidden after it; the next
    # action names neither the driver nor s2, and the view after it shows where he is.
    o0 = view({AT_S1, TRUCK})
    o1 = view({TRUCK}, {AT_S1, AT_S2})
    o2 = view({AT_S2, TRUCK})
    raw = chain([WALK, WAIT], [o0, o1, o2])
    assert not raw[0].succeeded
    filled = PersistentViews().of(raw)
    assert filled[0].succeeded
    assert filled[0].shown_changes == {AT_S1, AT_S2}
    assert filled[0].after == filled[1].before == view({AT_S2, TRUCK})


def test_an_action_naming_the_atom_between_the_views_leaves_it_hidden() -> None:
    # The truck's place, hidden after the walk, was seen before it and after a drive:
    # the walk does not name the truck (read from before), the drive does (not after).
    o0 = view({AT_S1, TRUCK})
    o1 = view({AT_S2}, {TRUCK})
    o2 = view({AT_S2})
    filled = PersistentViews().of(chain([WALK, DRIVE], [o0, o1, o2]))
    assert filled[0].after == view({AT_S2, TRUCK})
    # Named on both sides: nothing can be read.
    o1_both = view({AT_S2}, {TRUCK})
    walk_back = GroundAction("walk-with", ("truck", "s1", "s2"))
    filled = PersistentViews().of(chain([walk_back, DRIVE], [o0, o1_both, o2]))
    assert filled[0].after == o1_both


def test_views_that_disagree_or_a_reset_between_them_fill_nothing() -> None:
    hidden = view(set(), {TRUCK})
    # Seen true before and false after, though nothing between names the truck: what
    # happened is not what the rule says, so the atom stays unknown.
    walk_back = GroundAction("walk", ("driver", "s2", "s1"))
    filled = PersistentViews().of(chain([WALK, walk_back], [view({TRUCK}), hidden, view(set())]))
    assert filled[0].after == hidden
    # A reset: the second transition starts from a view that is not the first's after,
    # so the truck seen there says nothing of the view before the reset.
    first = Transition(DRIVE, view({TRUCK}), hidden)
    second = Transition(WALK, view({TRUCK}), view({TRUCK}))
    filled = PersistentViews().of([first, second])
    assert filled[0].after == hidden


def test_an_atom_is_read_at_most_a_window_away() -> None:
    hidden = view(set(), {TRUCK})
    views = [view({TRUCK}), hidden, hidden, hidden, hidden]
    filled = PersistentViews(window=3).of(chain([WALK] * 4, views))
    assert [TRUCK in t.after.true_atoms for t in filled] == [True, True, True, False]


def test_the_views_kept_between_calls_are_those_a_fresh_reading_gives() -> None:
    rng = random.Random(7)
    atoms = [Atom("p", (x,)) for x in "abcd"] + [Atom("q", (x, y)) for x in "ab" for y in "cd"]
    objects = ["a", "b", "c", "d"]
    state = {a for a in atoms if rng.random() < 0.5}
    current = view(state, {a for a in atoms if rng.random() < 0.3})
    transitions: list[Transition] = []
    truths: list[set[Atom]] = []
    views = PersistentViews()
    for step in range(60):
        if step % 17 == 16:  # a reset: a new view that does not continue the chain
            current = view(state, {a for a in atoms if rng.random() < 0.3})
        args = tuple(rng.sample(objects, 2))
        for atom in atoms:  # the action may change atoms over its own arguments only
            if set(atom.args) <= set(args) and rng.random() < 0.5:
                state ^= {atom}
        after = view(set(state), {a for a in atoms if rng.random() < 0.3})
        after = Snapshot(after.true_atoms - after.hidden, after.hidden)
        transitions.append(Transition(GroundAction("act", args), current, after))
        truths.append(set(state))
        current = after
        assert views.of(transitions) == PersistentViews().of(transitions)
        assert views.of(list(transitions)) == PersistentViews().of(transitions)  # asked again
    filled = views.of(transitions)
    # Every value read is the true one, and many hidden ones were read.
    for t, truth in zip(filled, truths, strict=True):
        assert t.after.true_atoms <= truth
        assert not (truth - t.after.true_atoms) - t.after.hidden
    hidden_before = sum(len(t.after.hidden) for t in transitions)
    assert sum(len(t.after.hidden) for t in filled) < hidden_before / 2


def test_skeletons_with_quantified_effects_are_read_as_observed() -> None:
    strips = (
        "(define (domain d) (:requirements :strips) (:predicates (p ?x))"
        " (:action a :parameters (?x) :effect (p ?x)))"
    )
    conditional = strips.replace(":strips", ":strips :conditional-effects")
    adl = strips.replace(":strips", ":adl")
    assert persistent_views(parse_domain(strips)) is not None
    assert persistent_views(parse_domain(conditional)) is None
    assert persistent_views(parse_domain(adl)) is None


def test_a_masked_run_records_the_successes_read_later_and_stores_what_it_saw() -> None:
    gripper = Path(__file__).resolve().parents[2] / "benchmarks" / "pddl" / "gripper"

    def masked() -> PddlEnvironment:
        return PddlEnvironment.from_text(
            (gripper / "domain.pddl").read_text(),
            (gripper / "p01.pddl").read_text(),
            observability="masked",
            seed=1,
        )

    def run(**changes: Any) -> tuple[list[int], InductionResult]:
        result = induce(masked(), LoopConfig(seed=1, max_iterations=60, **changes))
        updates = [r for r in result.state.records if r.get("phase") == "update"]
        return [r.get("successes_seen_later", 0) for r in updates], result

    late, result = run()
    assert max(late) >= 1
    # What is stored is what was seen: a transition that showed no change stays so.
    views = persistent_views(masked().skeleton())
    assert views is not None
    stored = result.state.transitions
    read = views.of(stored)
    assert (
        sum(f.succeeded and not t.succeeded for t, f in zip(stored, read, strict=True)) == late[-1]
    )
    without, _ = run(persistence=False)
    assert set(without) == {0}
