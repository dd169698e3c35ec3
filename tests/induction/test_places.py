"""What the predicates' place names say of an untyped action's parameters (nomystery)."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.envs.pddl_env import PddlEnvironment
from app.induction.evidence import Snapshot, Transition
from app.induction.lifting import Literal
from app.induction.symbolic.classes import NO_CLASS, class_marginals, object_classes
from app.induction.symbolic.places import KindModel, place_classes, twins
from app.induction.symbolic.sampler import INITIAL_PRIOR, _Schema, _state_keys
from app.pddl.grounding import ObjectTable
from app.pddl.model import Atom, GroundAction


@pytest.fixture(scope="module")
def nomystery(benchmarks: Path) -> PddlEnvironment:
    folder = benchmarks / "nomystery"
    return PddlEnvironment.from_text(
        (folder / "domain.pddl").read_text(), (folder / "p01.pddl").read_text()
    )


def test_the_places_named_like_a_parameter_say_its_class(nomystery: PddlEnvironment) -> None:
    skeleton = nomystery.skeleton()
    init = nomystery._problem.init
    classes = object_classes(skeleton, nomystery._problem, [])
    assert classes is not None
    # (at ?v ?n) and (capacity ?v ?s): only vehicles have a capacity, only places hold things.
    drive = place_classes(skeleton, init, classes)["drive"]
    assert drive == {"?v": "vehicle", "?n1": "location", "?n2": "location"}
    # No place is named ?l; (in ?c ?v) holds nothing yet, so ?c is not said either.
    load = place_classes(skeleton, init, classes)["load"]
    assert load == {
        "?v": "vehicle",
        "?n": "location",
        "?s1": "capacity-number",
        "?s2": "capacity-number",
    }
    assert twins(skeleton.action("drive")) == [[1, 2], [3, 4]]


def test_a_class_the_places_gave_to_other_parameters_is_not_read_from_an_initial(
    nomystery: PddlEnvironment,
) -> None:
    skeleton = nomystery.skeleton()
    drive = skeleton.action("drive")
    classes = object_classes(skeleton, nomystery._problem, [])
    placed = place_classes(skeleton, nomystery._problem.init, classes)["drive"]
    schema = _Schema(skeleton, drive, None, [], frozenset(), classes=classes, placed=placed)
    prior = dict(zip(schema.literals, schema.prior, strict=True))
    assert prior[Literal(Atom("location", ("?n1",)))] == INITIAL_PRIOR
    # ?l1 starts as location does, but the locations are ?n1 and ?n2: ?l1 is something else.
    assert prior[Literal(Atom("location", ("?l1",)))] < INITIAL_PRIOR
    # Without the places, the initial rule reads ?l1 as a location.
    plain = _Schema(skeleton, drive, None, [], frozenset(), classes=classes)
    assert (
        dict(zip(plain.literals, plain.prior, strict=True))[Literal(Atom("location", ("?l1",)))]
        == INITIAL_PRIOR
    )


def test_a_failure_where_the_named_classes_held_blames_the_others(
    nomystery: PddlEnvironment,
) -> None:
    skeleton = nomystery.skeleton()
    drive = skeleton.action("drive")
    init = nomystery._problem.init
    classes = object_classes(skeleton, nomystery._problem, [])
    assert classes is not None
    # Drive with two locations as the fuel levels: it fails, nothing to say why.
    tried = GroundAction("drive", ("ice", "sexau", "wittlingen", "muellheim", "schallstadt"))
    failure = [Transition(tried, Snapshot(init), Snapshot(init))] * 2
    named = {
        i: {c: 0.5, NO_CLASS: 0.5} for i, c in ((0, "vehicle"), (1, "location"), (2, "location"))
    }
    tied = twins(drive)
    alone = class_marginals(drive, classes, failure)
    told = class_marginals(drive, classes, failure, named=named, tied=tied)
    assert told[3]["location"] < alone[3]["location"]
    assert told[3] == told[4]  # ?l1 and ?l2 are read as one
    assert told[0] == named[0]  # the names' classes stay as the names say
    # A likely relation false at the failure explains it instead: the classes lose less.
    excused = class_marginals(
        drive, classes, failure, named=named, tied=tied, rest_held=lambda _: 0.1
    )
    assert told[3]["location"] < excused[3]["location"]


def test_the_named_classes_stay_and_the_others_vary_over_the_likeliest_assignments(
    nomystery: PddlEnvironment,
) -> None:
    skeleton = nomystery.skeleton()
    drive = skeleton.action("drive")
    classes = object_classes(skeleton, nomystery._problem, [])
    assert classes is not None
    named = {"vehicle": 0.5, NO_CLASS: 0.5}
    place = {"location": 0.5, NO_CLASS: 0.5}
    # Untried, ?l1 and ?l2 are alike likely any class; vehicle a little likelier.
    unknown = {c: 0.15 for c in classes.names} | {"vehicle": 0.2, NO_CLASS: 0.1}
    model = KindModel(classes, [named, place, place, unknown, unknown], twins(drive), (0, 1, 2))
    assignments = [a for _, a in model.assignments()]
    # Variables: the ?n twins, the ?l twins, then ?v. Named classes are kept; of the
    # four likeliest classes of the ?l twins, vehicle is left out: two vehicles cannot be
    # ?v, ?l1 and ?l2 at once.
    assert all(a[0] == "location" and a[2] == "vehicle" for a in assignments)
    assert "vehicle" not in {a[1] for a in assignments}
    assert len({a[1] for a in assignments}) == len(assignments) == 3


def test_an_assignment_s_groundings_are_judged_whole_so_failures_rule_them_out(
    nomystery: PddlEnvironment,
) -> None:
    skeleton = nomystery.skeleton()
    drive = skeleton.action("drive")
    problem = nomystery._problem
    init = problem.init
    classes = object_classes(skeleton, problem, [])
    assert classes is not None
    table = ObjectTable(skeleton, problem)
    keys = _state_keys(init)
    fuel = {c: 0.05 for c in classes.names} | {"fuel-number": 0.7, NO_CLASS: 0.05}
    model = KindModel(
        classes,
        [{"vehicle": 0.5, NO_CLASS: 0.5}, *[{"location": 0.5, NO_CLASS: 0.5}] * 2, fuel, fuel],
        twins(drive),
        (0, 1, 2),
    )
    sets = model.object_sets(drive, table)[0]
    assert sets[3] == sets[4] == {f"fuel-{n}" for n in range(6)}
    placed = place_classes(skeleton, init, classes)["drive"]
    # The flat beam fills ?l1 ?l2 with locations, which make the most relations true.
    schema = _Schema(skeleton, drive, None, [], frozenset(), classes=classes, placed=placed)
    assert not any(g.args[3].startswith("fuel-") for g in schema.beam(drive, table, keys))
    first = schema.likeliest(drive, table, keys, sets)
    assert first and all(g.args[3] in sets[3] and g.args[4] in sets[4] for g in first)
    # Each of those failed: none comes back, nor any grounding those failures rule out.
    failures = [Transition(g, Snapshot(init), Snapshot(init)) for g in first]
    after = _Schema(skeleton, drive, None, failures, frozenset(), classes=classes, placed=placed)
    again = after.likeliest(drive, table, keys, sets)
    assert again and not set(again) & set(first)
    assert all(after.log_chance(g, keys) is not None for g in again)
