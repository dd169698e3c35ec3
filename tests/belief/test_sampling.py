"""Sampling a concrete domain, the most likely domain, uncertain nodes and JSON round trips."""

from __future__ import annotations

import json
import random
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest

from app.belief import Belief, to_domain
from app.metrics import f1_score
from app.pddl.model import (
    Action,
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    Domain,
    Not,
    Or,
    Predicate,
    TypeDef,
    TypedName,
    When,
)
from app.pddl.parser import parse_action, parse_domain, parse_problem
from app.pddl.writer import write_domain
from app.planner import PlannerStatus, plan
from tests.conftest import benchmark_domains

X = (TypedName("?x", ("block",)),)
SKELETON = Domain(
    "d",
    requirements=(":strips", ":typing"),
    types=(TypeDef("block"),),
    predicates=tuple(Predicate(n, X) for n in ("a", "b", "c", "p", "q", "r", "h")),
    actions=(Action("pick", X), Action("drop", X)),
)


def pick(pre: str = "(and)", eff: str = "(and)") -> dict[str, Action]:
    text = f"(:action pick :parameters (?x - block) :precondition {pre} :effect {eff})"
    return {"pick": parse_action(text)}


def with_beliefs(belief: Belief, action: str, values: Mapping[tuple[str, ...], float]) -> Belief:
    """``belief`` with some statement beliefs set directly (through the JSON form)."""
    data: dict[str, Any] = belief.to_json()
    for tree in ("precondition", "effect"):
        for node in data["actions"][action][tree]:
            if tuple(node["key"]) in values:
                node["belief"] = values[tuple(node["key"])]
    return Belief.from_json(data)


def atom(name: str) -> Atom:
    return Atom(name, ("?x",))


A, B, C = ("pre", "(a ?x)"), ("pre", "(b ?x)"), ("pre", "(c ?x)")


@pytest.fixture
def graded() -> Belief:
    b = Belief.empty(SKELETON).update(pick("(and (a ?x) (b ?x) (c ?x))"))
    return with_beliefs(b, "pick", {A: 0.8, B: 0.5, C: 0.2})


# --------------------------------------------------------------------------- sample


def test_inclusion_frequencies(graded: Belief) -> None:
    rng = random.Random(7)
    n = 4000
    counts = dict.fromkeys("abc", 0)
    for _ in range(n):
        pre = graded.sample(rng)["pick"].precondition
        assert isinstance(pre, And)
        for part in pre.parts:
            assert isinstance(part, Atom)
            counts[part.predicate] += 1
    # binomial sd at n = 4000 is at most sqrt(0.25/4000) = 0.0079; +-0.03 is ~3.8 sd
    assert counts["a"] / n == pytest.approx(0.8, abs=0.03)
    assert counts["b"] / n == pytest.approx(0.5, abs=0.03)
    assert counts["c"] / n == pytest.approx(0.2, abs=0.03)


def test_sampling_is_deterministic_for_a_seed(graded: Belief) -> None:
    draws = [[graded.sample(random.Random(seed)) for seed in range(20)] for _ in range(2)]
    assert draws[0] == draws[1]
    assert len({repr(d) for d in draws[0]}) > 1  # different seeds give different domains


def test_belief_one_always_and_zero_never() -> None:
    b = Belief.empty(SKELETON).update(pick("(and (a ?x) (b ?x))"))
    b = with_beliefs(b, "pick", {B: 0.0})
    rng = random.Random(0)
    for _ in range(200):
        assert b.sample(rng)["pick"].precondition == And((atom("a"),))


def test_or_with_one_survivor_collapses() -> None:
    b = Belief.empty(SKELETON).update(pick("(or (p ?x) (q ?x) (r ?x))"))
    parent = ("pre", "or:(or (p ?x) (q ?x) (r ?x))")
    b = with_beliefs(b, "pick", {(*parent, "(q ?x)"): 0.0, (*parent, "(r ?x)"): 0.0})
    assert b.sample(random.Random(0))["pick"].precondition == And((atom("p"),))
    b = with_beliefs(b, "pick", {(*parent, "(r ?x)"): 1.0})
    assert b.sample(random.Random(0))["pick"].precondition == And((Or((atom("p"), atom("r"))),))
    b = with_beliefs(b, "pick", {(*parent, f"({n} ?x)"): 0.0 for n in "pqr"})
    assert b.sample(random.Random(0))["pick"].precondition == And(())  # connector gone


def test_when_without_surviving_effects_disappears() -> None:
    b = Belief.empty(SKELETON).update(
        pick(eff="(and (h ?x) (when (a ?x) (and (b ?x) (not (c ?x)))))")
    )
    when = ("eff", "when:(and (a ?x))")
    gone = with_beliefs(b, "pick", {(*when, "(b ?x)"): 0.0, (*when, "(not (c ?x))"): 0.0})
    assert gone.sample(random.Random(0))["pick"].effect == AndEffect((Add(atom("h")),))
    one = with_beliefs(b, "pick", {(*when, "(b ?x)"): 0.0})
    assert one.sample(random.Random(0))["pick"].effect == AndEffect(
        (Add(atom("h")), When(And((atom("a"),)), Delete(atom("c"))))
    )


def test_not_connector_survives_with_a_child() -> None:
    b = Belief.empty(SKELETON).update(pick("(not (and (a ?x) (b ?x)))"))
    key = ("pre", "not:(not (and (a ?x) (b ?x)))", "and:(and (a ?x) (b ?x))", "(b ?x)")
    b = with_beliefs(b, "pick", {key: 0.0})
    assert b.most_likely()["pick"].precondition == And((Not(atom("a")),))


def test_sampled_domain_is_valid_pddl(graded: Belief) -> None:
    b = graded.update(
        pick(
            "(and (a ?x) (or (p ?x) (not (q ?x))) (forall (?z - block) (imply (h ?z) (r ?z))))",
            "(and (not (a ?x)) (when (b ?x) (c ?x)) (forall (?z - block) (when (p ?z) (q ?z))))",
        )
    )
    domain = to_domain(SKELETON, b.most_likely())
    assert {":negative-preconditions", ":disjunctive-preconditions", ":conditional-effects"} <= set(
        domain.requirements
    )
    assert domain.requirements[:2] == (":strips", ":typing")
    reparsed = parse_domain(write_domain(domain))
    assert reparsed.action("pick") == domain.action("pick")
    assert domain.action("drop") == Action("drop", X, And(()), AndEffect(()))


# --------------------------------------------------------------------------- most likely


def test_most_likely_threshold(graded: Belief) -> None:
    assert graded.most_likely()["pick"].precondition == And((atom("a"), atom("b")))  # 0.8, 0.5
    b = with_beliefs(graded, "pick", {B: 0.49, C: 0.51})
    assert b.most_likely()["pick"].precondition == And((atom("a"), atom("c")))


def test_most_likely_after_the_update_reaches_half() -> None:
    b = Belief.empty(SKELETON).update(pick("(a ?x)")).update({})  # 1 -> 0.8
    b = b.update(pick("(not (a ?x))"))  # 0.64 - 0.14 = 0.5 (in floats, within 1e-9)
    assert b.most_likely()["pick"].precondition == And((atom("a"), Not(atom("a"))))
    b = b.update({})  # 0.4 and 0.8
    assert b.most_likely()["pick"].precondition == And((Not(atom("a")),))


# --------------------------------------------------------------------------- uncertain


def test_uncertain_nodes(graded: Belief) -> None:
    assert graded.uncertain_nodes() == [("pick", B, 0.5)]  # 0.8 and 0.2 are not strictly inside
    assert graded.uncertain_nodes(0.1, 0.9) == [
        ("pick", A, 0.8),
        ("pick", B, 0.5),
        ("pick", C, 0.2),
    ]
    assert graded.uncertain_nodes(0.5, 0.9) == [("pick", A, 0.8)]


# --------------------------------------------------------------------------- JSON


def test_json_round_trip() -> None:  # imply, exists, not-over-or, when, forall, evidence
    b = Belief.empty(SKELETON).update(
        pick(
            "(and (a ?x) (not (= ?x ?x)) (or (p ?x) (and (q ?x) (r ?x))) (not (or (b ?x) (c ?x)))"
            " (exists (?k - block) (h ?k)) (imply (a ?x) (b ?x)))",
            "(and (not (a ?x)) (when (and (b ?x) (c ?x)) (h ?x))"
            " (forall (?z) (when (p ?z) (q ?z))))",
        )
    )
    b = b.update(pick("(b ?x)")).with_evidence("pick", [("pre", "(c ?x)"), ("pre", "(a ?x)")])
    data = b.to_json()
    text = json.dumps(data)
    back = Belief.from_json(json.loads(text))
    assert back == b
    assert json.dumps(back.to_json()) == text  # stable order
    assert list(data["actions"]) == ["pick", "drop"]
    assert data["actions"]["pick"]["ruled_out"] == [["pre", "(a ?x)"], ["pre", "(c ?x)"]]


def test_json_rejects_bad_documents(graded: Belief) -> None:
    with pytest.raises(ValueError):
        Belief.from_json({"format": "other", "version": 1, "actions": {}})
    data = graded.to_json()
    data["actions"]["pick"]["precondition"][0]["belief"] = 1.5
    with pytest.raises(ValueError):
        Belief.from_json(data)
    data = graded.to_json()
    data["actions"]["pick"]["precondition"][0]["literal"] = {"op": "xor"}
    with pytest.raises(ValueError):
        Belief.from_json(data)


# --------------------------------------------------------------------------- real domains


def _true_proposal(domain: Domain) -> Belief:
    return Belief.empty(domain.skeleton()).update({a.name: a for a in domain.actions})


@pytest.mark.parametrize("folder", benchmark_domains(), ids=lambda p: p.name)
def test_proposing_the_truth_gives_it_back(folder: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        truth = parse_domain((folder / "domain.pddl").read_text())
    learned = to_domain(truth.skeleton(), _true_proposal(truth).most_likely())
    report = f1_score(truth, learned)
    if folder.name == "rovers":
        # communicate_*: (not (available ?r)) (available ?r) in one effect, likewise
        # channel_free: each is proposed with its negation, so both start at 0.3
        assert {n for n, a in report.per_action.items() if a.f1 < 1} == {
            "communicate_soil_data",
            "communicate_rock_data",
            "communicate_image_data",
        }
        assert all(not a.extra for a in report.per_action.values())
    elif folder.name == "satellite":
        # take_image lists (power_on ?i) twice; the belief keeps one node
        assert report.per_action["take_image"].missing == ["take_image_pre-and-(power_on ?x2)"]
        assert report.n_pred == report.n_true - 1
    else:
        assert report.f1 == 1.0, {n: a for n, a in report.per_action.items() if a.f1 < 1}


@pytest.mark.parametrize("name", ["blocksworld", "alfred", "miconic-fulladl"])
def test_most_likely_domain_plans(benchmarks: Path, name: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        truth = parse_domain((benchmarks / name / "domain.pddl").read_text())
        problem = parse_problem((benchmarks / name / "p01.pddl").read_text(), truth)
    learned = to_domain(truth.skeleton(), _true_proposal(truth).most_likely())
    result = plan(learned, problem, timeout_s=60)
    assert result.status is PlannerStatus.SOLVED, result.message
    assert result.plan is not None and len(result.plan) > 0
