"""The PSALM-V belief update, with hand-computed sequences (alpha = 0.7, beta = 0.8)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.belief import ALPHA, BETA, Belief, updated_belief
from app.pddl.model import Action, Domain, TypedName
from app.pddl.parser import parse_action

SKELETON = Domain(
    "d",
    actions=(
        Action("pick", (TypedName("?x", ("block",)),)),
        Action("stack", (TypedName("?x", ("block",)), TypedName("?y", ("block",)))),
    ),
)


def act(text: str) -> Action:
    return parse_action(text)


def pick(pre: str = "(and)", eff: str = "(and)") -> dict[str, Action]:
    return {
        "pick": act(f"(:action pick :parameters (?x - block) :precondition {pre} :effect {eff})")
    }


def beliefs(belief: Belief, action: str = "pick") -> dict[tuple[str, ...], float]:
    return belief.node_beliefs(action)


# --------------------------------------------------------------------------- the pure rule


def test_constants_are_the_papers() -> None:
    assert (ALPHA, BETA) == (0.7, 0.8)


def test_hand_computed_sequence() -> None:
    p = updated_belief(0.0, True, False)  # new node: clip(1 - 0) = 1
    assert p == 1.0
    p = updated_belief(p, False, False)  # 0.8*1 + 0 - 0 = 0.8
    assert p == pytest.approx(0.8)
    p = updated_belief(p, False, True)  # 0.8*0.8 + 0 - 0.7*0.2 = 0.64 - 0.14 = 0.5
    assert p == pytest.approx(0.5)
    p = updated_belief(p, True, False)  # 0.8*0.5 + 0.2 = 0.6
    assert p == pytest.approx(0.6)
    p = updated_belief(p, True, True)  # 0.8*0.6 + 0.2 - 0.14 = 0.54
    assert p == pytest.approx(0.54)


def test_node_at_zero_reproposed_jumps_to_one() -> None:
    assert updated_belief(0.0, True, False) == 1.0  # first line: clip(1)
    assert updated_belief(0.0, False, False) == 0.0  # stays at 0
    assert updated_belief(0.0, False, True) == 0.0  # clip(-0.7) = 0


def test_node_at_zero_with_both_proposed_is_point_three() -> None:
    assert updated_belief(0.0, True, True) == pytest.approx(0.3)  # clip(1 - 0.7)


def test_clip_at_zero() -> None:
    # 0.8*0.1 + 0 - 0.7*0.2 = 0.08 - 0.14 = -0.06 -> 0
    assert updated_belief(0.1, False, True) == 0.0


def test_clip_at_one() -> None:
    assert updated_belief(1.0, True, False) == pytest.approx(1.0)  # 0.8 + 0.2
    # a negative penalty (not the paper's) pushes past 1: clip(1 + 0.5) = 1
    assert updated_belief(0.0, True, True, alpha=-0.5) == 1.0
    assert updated_belief(1.0, True, True, alpha=-2.0) == 1.0  # 0.8 + 0.2 + 0.4 -> 1


def test_decay_by_beta() -> None:
    p = 1.0
    for _ in range(5):
        p = updated_belief(p, False, False)
    assert p == pytest.approx(0.8**5)  # 0.32768


def test_custom_alpha_beta() -> None:
    # 0.5*0.6 + 0.5*1 - 0.2*0.5*1 = 0.3 + 0.5 - 0.1 = 0.7
    assert updated_belief(0.6, True, True, alpha=0.2, beta=0.5) == pytest.approx(0.7)


@given(
    st.floats(0.0, 1.0),
    st.booleans(),
    st.booleans(),
    st.floats(0.0, 1.0),
    st.floats(0.0, 1.0),
)
def test_result_in_unit_interval(p: float, a: bool, b: bool, alpha: float, beta: float) -> None:
    assert 0.0 <= updated_belief(p, a, b, alpha, beta) <= 1.0


# --------------------------------------------------------------------------- Belief.update


def test_sequence_through_belief() -> None:
    b = Belief.empty(SKELETON).update(pick("(clear ?x)"))
    assert beliefs(b) == {("pre", "(clear ?x)"): 1.0}  # t=1: new -> 1
    b = b.update({})
    assert beliefs(b)[("pre", "(clear ?x)")] == pytest.approx(0.8)  # t=2: 0.8*1
    b = b.update(pick("(not (clear ?x))"))
    got = beliefs(b)
    assert got[("pre", "(clear ?x)")] == pytest.approx(0.5)  # t=3: 0.64 - 0.14
    assert got[("pre", "(not (clear ?x))")] == 1.0  # new, its negation not proposed now
    b = b.update(pick("(clear ?x)"))
    got = beliefs(b)
    assert got[("pre", "(clear ?x)")] == pytest.approx(0.6)  # t=4: 0.8*0.5 + 0.2
    assert got[("pre", "(not (clear ?x))")] == pytest.approx(0.66)  # 0.8 - 0.14


def test_new_node_with_negation_in_same_step() -> None:
    b = Belief.empty(SKELETON).update(pick("(and (clear ?x) (not (clear ?x)))"))
    assert beliefs(b) == {
        ("pre", "(clear ?x)"): pytest.approx(0.3),  # clip(1 - 0.7)
        ("pre", "(not (clear ?x))"): pytest.approx(0.3),
    }


def test_reproposed_after_reaching_zero_jumps_to_one() -> None:
    b = Belief.empty(SKELETON).update(pick("(clear ?x)"))  # 1
    b = b.update(pick("(not (clear ?x))"))  # 0.8 - 0.14 = 0.66
    b = b.update(pick("(not (clear ?x))"))  # 0.528 - 0.14 = 0.388
    b = b.update(pick("(not (clear ?x))"))  # 0.3104 - 0.14 = 0.1704
    b = b.update(pick("(not (clear ?x))"))  # 0.13632 - 0.14 < 0 -> 0
    assert beliefs(b)[("pre", "(clear ?x)")] == 0.0
    b = b.update(pick("(clear ?x)"))  # p = 0: first line, clip(1 - 0) = 1
    assert beliefs(b)[("pre", "(clear ?x)")] == 1.0


def test_effect_siblings_add_and_delete() -> None:
    b = Belief.empty(SKELETON).update(pick(eff="(holding ?x)"))
    b = b.update(pick(eff="(not (holding ?x))"))
    assert beliefs(b) == {
        ("eff", "(holding ?x)"): pytest.approx(0.66),  # 0.8*1 - 0.7*0.2
        ("eff", "(not (holding ?x))"): 1.0,  # new
    }


def test_precondition_and_effect_are_not_siblings() -> None:
    b = Belief.empty(SKELETON).update(pick("(clear ?x)", "(not (clear ?x))"))
    assert beliefs(b) == {("pre", "(clear ?x)"): 1.0, ("eff", "(not (clear ?x))"): 1.0}


def test_siblings_only_under_the_same_parent() -> None:
    b = Belief.empty(SKELETON).update(pick(eff="(holding ?x)"))
    b = b.update(pick(eff="(and (holding ?x) (when (heavy ?x) (not (holding ?x))))"))
    assert beliefs(b) == {
        ("eff", "(holding ?x)"): pytest.approx(1.0),  # 0.8 + 0.2, not lowered
        ("eff", "when:(and (heavy ?x))", "(not (holding ?x))"): 1.0,
    }


def test_when_nodes_update_and_decay() -> None:
    b = Belief.empty(SKELETON).update(pick(eff="(when (and (a ?x) (b ?x)) (c ?x))"))
    # the same condition written in another order is the same node
    b = b.update(pick(eff="(when (and (b ?x) (a ?x)) (not (c ?x)))"))
    key = ("eff", "when:(and (a ?x) (b ?x))", "(c ?x)")
    assert beliefs(b) == {
        key: pytest.approx(0.66),  # 0.8 - 0.14
        ("eff", "when:(and (a ?x) (b ?x))", "(not (c ?x))"): 1.0,
    }
    b = b.update(pick(eff="(when (a ?x) (c ?x))"))  # another condition: another node
    got = beliefs(b)
    assert got[key] == pytest.approx(0.528)  # 0.8*0.66, decay only
    assert got[("eff", "when:(and (a ?x))", "(c ?x)")] == 1.0


def test_or_nodes() -> None:
    b = Belief.empty(SKELETON).update(pick("(or (p ?x) (q ?x))"))
    b = b.update(pick("(or (q ?x) (p ?x))"))  # same disjunction, reordered
    assert beliefs(b) == {
        ("pre", "or:(or (p ?x) (q ?x))", "(p ?x)"): pytest.approx(1.0),
        ("pre", "or:(or (p ?x) (q ?x))", "(q ?x)"): pytest.approx(1.0),
    }
    b = b.update(pick("(or (p ?x) (r ?x))"))
    got = beliefs(b)
    assert got[("pre", "or:(or (p ?x) (q ?x))", "(p ?x)")] == pytest.approx(0.8)
    assert got[("pre", "or:(or (p ?x) (r ?x))", "(p ?x)")] == 1.0


def test_parameters_renamed_by_position() -> None:
    text = "(:action stack :parameters (?a - block ?b - block) :precondition (on ?b ?a))"
    b = Belief.empty(SKELETON).update({"stack": act(text)})
    assert beliefs(b, "stack") == {("pre", "(on ?y ?x)"): 1.0}
    text = "(:action stack :parameters (?top ?bottom - block) :precondition (on ?bottom ?top))"
    b = b.update({"stack": act(text)})
    assert beliefs(b, "stack") == {("pre", "(on ?y ?x)"): pytest.approx(1.0)}  # same node
    assert b.actions["stack"].parameters == SKELETON.action("stack").parameters


def test_absent_actions_decay_and_unknown_actions_are_ignored() -> None:
    b = Belief.empty(SKELETON).update(pick("(clear ?x)"))
    ghost = act("(:action fly :parameters (?x) :precondition (wings ?x))")
    b = b.update({"fly": ghost})
    assert list(b.actions) == ["pick", "stack"]
    assert beliefs(b) == {("pre", "(clear ?x)"): pytest.approx(0.8)}


def test_action_names_match_case_insensitively() -> None:
    b = Belief.empty(SKELETON).update({"PICK": pick("(clear ?x)")["pick"]})
    assert beliefs(b) == {("pre", "(clear ?x)"): 1.0}


def test_update_returns_a_new_belief() -> None:
    empty = Belief.empty(SKELETON)
    after = empty.update(pick("(clear ?x)"))
    assert beliefs(empty) == {}
    assert after != empty


# --------------------------------------------------------------------------- hard evidence


def test_evidence_holds_a_node_at_zero() -> None:
    b = Belief.empty(SKELETON).update(pick("(and (clear ?x) (light ?x))"))
    b = b.with_evidence("pick", [("pre", "(light ?x)")])
    assert beliefs(b) == {("pre", "(clear ?x)"): 1.0, ("pre", "(light ?x)"): 0.0}
    for _ in range(3):
        b = b.update(pick("(and (clear ?x) (light ?x))"))
    assert beliefs(b)[("pre", "(light ?x)")] == 0.0
    assert beliefs(b)[("pre", "(clear ?x)")] == pytest.approx(1.0)


def test_without_respecting_evidence_the_papers_rule_runs() -> None:
    b = Belief.empty(SKELETON).update(pick("(light ?x)"))
    b = b.with_evidence("pick", [("pre", "(light ?x)")])
    b = b.update(pick("(light ?x)"), respect_ruled_out=False)  # p = 0: clip(1) = 1
    assert beliefs(b) == {("pre", "(light ?x)"): 1.0}
    b = b.update(pick("(light ?x)"))  # respected again: back to 0
    assert beliefs(b) == {("pre", "(light ?x)"): 0.0}


def test_evidence_before_the_node_is_proposed() -> None:
    b = Belief.empty(SKELETON).with_evidence("pick", [("pre", "(light ?x)")])
    b = b.update(pick("(and (clear ?x) (light ?x))"))
    assert beliefs(b) == {("pre", "(clear ?x)"): 1.0, ("pre", "(light ?x)"): 0.0}
    # a ruled-out proposal still lowers its negation sibling
    b = Belief.empty(SKELETON).update(pick("(not (light ?x))"))
    b = b.with_evidence("pick", [("pre", "(light ?x)")]).update(pick("(light ?x)"))
    assert beliefs(b)[("pre", "(not (light ?x))")] == pytest.approx(0.66)


def test_evidence_for_an_unknown_action() -> None:
    with pytest.raises(KeyError):
        Belief.empty(SKELETON).with_evidence("fly", [("pre", "(wings ?x)")])
