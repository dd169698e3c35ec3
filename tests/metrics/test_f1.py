"""Path F1 (PSALM-V appendix D), with hand-computed expectations."""

from __future__ import annotations

import json

import pytest

from app.metrics import ActionF1, F1Report, action_paths, f1_score
from app.pddl.model import (
    Action,
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    Domain,
    Effect,
    Equals,
    Exists,
    Forall,
    ForallEffect,
    Formula,
    FunctionTerm,
    Imply,
    Increase,
    Not,
    Number,
    Or,
    TypedName,
    When,
)


def at(predicate: str, *args: str) -> Atom:
    return Atom(predicate, args)


def params(*names: str, type_: str = "block") -> tuple[TypedName, ...]:
    return tuple(TypedName(n, (type_,)) for n in names)


def act(name: str, ps: tuple[TypedName, ...], pre: Formula, eff: Effect) -> Action:
    return Action(name, ps, pre, eff)


def dom(*actions: Action) -> Domain:
    return Domain("d", actions=actions)


PICKUP = act(
    "pickup",
    params("?x"),
    And((at("clear", "?x"), at("ontable", "?x"), at("handempty"))),
    AndEffect(
        (
            Add(at("holding", "?x")),
            Delete(at("clear", "?x")),
            Delete(at("ontable", "?x")),
            Delete(at("handempty")),
        )
    ),
)
PUTDOWN = act(
    "putdown",
    params("?x"),
    at("holding", "?x"),
    AndEffect(
        (
            Delete(at("holding", "?x")),
            Add(at("clear", "?x")),
            Add(at("ontable", "?x")),
            Add(at("handempty")),
        )
    ),
)


def test_putdown_paths_exact() -> None:
    assert action_paths(PUTDOWN) == [
        "putdown_pre-and-(holding ?x0)",
        "putdown_eff-and-(not (holding ?x0))",
        "putdown_eff-and-(clear ?x0)",
        "putdown_eff-and-(ontable ?x0)",
        "putdown_eff-and-(handempty)",
    ]


def test_identical_domains_score_one() -> None:
    report = f1_score(dom(PICKUP, PUTDOWN), dom(PICKUP, PUTDOWN))
    # pickup 3 pre + 4 eff, putdown 1 pre + 4 eff: 12 paths, all matched.
    assert (report.f1, report.precision, report.recall) == (1.0, 1.0, 1.0)
    assert (report.tp, report.n_true, report.n_pred) == (12, 12, 12)
    assert report.per_action["pickup"].missing == []
    assert report.per_action["pickup"].extra == []


def stack(a: str, b: str, name: str = "stack", holding: str = "holding") -> Action:
    return act(
        name,
        params(a, b),
        And((at(holding, a), at("clear", b))),
        AndEffect((Add(at("on", a, b)), Delete(at("clear", b)))),
    )


def test_parameter_renaming_and_case_invariance() -> None:
    true = dom(stack("?x", "?y"))
    assert f1_score(true, dom(stack("?a", "?b"))).f1 == 1.0
    assert f1_score(true, dom(stack("?A", "?B", name="Stack", holding="Holding"))).f1 == 1.0
    assert action_paths(stack("?a", "?b"))[0] == "stack_pre-and-(holding ?x0)"


def test_swapped_parameter_order_is_not_equal() -> None:
    # Same body, parameters declared (?y ?x): every literal's positions change.
    swapped = act(
        "stack",
        params("?y", "?x"),
        And((at("holding", "?x"), at("clear", "?y"))),
        AndEffect((Add(at("on", "?x", "?y")), Delete(at("clear", "?y")))),
    )
    report = f1_score(dom(stack("?x", "?y")), dom(swapped))
    assert report.tp == 0
    assert report.f1 == pytest.approx(0.0)


def test_nested_and_flattening() -> None:
    a, b, c = at("a", "?x"), at("b", "?x"), at("c", "?x")
    flat = act("f", params("?x"), And((a, b, c)), AndEffect((Add(a), Add(b))))
    nested = act(
        "f",
        params("?x"),
        And((a, And((b, And((c,)))))),
        AndEffect((AndEffect((Add(a),)), AndEffect((AndEffect((Add(b),)),)))),
    )
    assert action_paths(nested) == action_paths(flat)
    assert action_paths(flat)[:3] == ["f_pre-and-(a ?x0)", "f_pre-and-(b ?x0)", "f_pre-and-(c ?x0)"]
    # A bare literal and a single-child `and` give the same path; the root is always `and`.
    bare = act("g", params("?x"), a, Add(b))
    single = act("g", params("?x"), And((a,)), AndEffect((Add(b),)))
    assert action_paths(bare) == action_paths(single) == ["g_pre-and-(a ?x0)", "g_eff-and-(b ?x0)"]
    assert f1_score(dom(flat), dom(nested)).f1 == 1.0


def test_missing_precondition_literal() -> None:
    # True: 3 pre + 2 eff = 5 paths; predicted: 2 pre + 2 eff = 4 paths, all correct.
    # TP = 4, P = 4/4 = 1, R = 4/5 = 0.8, F1 = 2*1*0.8/(1+0.8) = 1.6/1.8 = 8/9.
    eff = AndEffect((Add(at("holding", "?x")), Delete(at("handempty"))))
    true = act(
        "pickup", params("?x"), And((at("clear", "?x"), at("ontable", "?x"), at("handempty"))), eff
    )
    pred = act("pickup", params("?x"), And((at("clear", "?x"), at("handempty"))), eff)
    report = f1_score(dom(true), dom(pred))
    assert (report.tp, report.n_true, report.n_pred) == (4, 5, 4)
    assert report.precision == pytest.approx(1.0)
    assert report.recall == pytest.approx(0.8)
    assert report.f1 == pytest.approx(8 / 9)
    per = report.per_action["pickup"]
    assert per.f1 == pytest.approx(8 / 9)
    assert per.missing == ["pickup_pre-and-(ontable ?x0)"]
    assert per.extra == []


def test_or_precondition_tree() -> None:
    p, q, r = at("p", "?x"), at("q", "?x"), at("at", "?x")
    eff = Add(at("done", "?x"))
    true = act("go", params("?x"), And((r, Or((p, q)))), eff)
    assert action_paths(true) == [
        "go_pre-and-(at ?x0)",
        "go_pre-and-or-(p ?x0)",
        "go_pre-and-or-(q ?x0)",
        "go_eff-and-(done ?x0)",
    ]
    # Nested / single-child ors flatten.
    assert action_paths(act("go", params("?x"), And((r, Or((p, Or((Or((q,)),)))))), eff)) == (
        action_paths(true)
    )
    # A single-child `and` inside an `or`, and a single-child `or`, add no segment.
    one = act("go", params("?x"), And((r, Or((And((p,)), q)))), eff)
    assert action_paths(one) == action_paths(true)
    assert action_paths(act("h", params("?x"), Or((p,)), AndEffect(()))) == ["h_pre-and-(p ?x0)"]
    # Prediction forgets the `or`: (at) and (done) match; 2 of 4 each way.
    # TP = 2, P = 2/4, R = 2/4, F1 = 0.5.
    pred = act("go", params("?x"), And((r, p, q)), eff)
    report = f1_score(dom(true), dom(pred))
    assert report.tp == 2
    assert (report.precision, report.recall, report.f1) == pytest.approx((0.5, 0.5, 0.5))
    assert report.per_action["go"].missing == ["go_pre-and-or-(p ?x0)", "go_pre-and-or-(q ?x0)"]


def unstack(condition: Formula, effect: Effect) -> Action:
    return act(
        "unstack",
        params("?x", "?y"),
        at("handempty"),
        AndEffect((When(condition, effect), Delete(at("handempty")))),
    )


GOOD_COND = And((at("on", "?x", "?y"), at("clear", "?x")))
GOOD_EFF = AndEffect((Add(at("holding", "?x")), Delete(at("on", "?x", "?y"))))


def test_when_effect_tree() -> None:
    true = unstack(GOOD_COND, GOOD_EFF)
    cond = "when((and (clear ?x0) (on ?x0 ?x1)))"
    assert action_paths(true) == [
        "unstack_pre-and-(handempty)",
        f"unstack_eff-and-{cond}-(holding ?x0)",
        f"unstack_eff-and-{cond}-(not (on ?x0 ?x1))",
        "unstack_eff-and-(not (handempty))",
    ]
    # The condition's `and` parts are sorted: order in the prediction does not matter.
    reordered = unstack(And((at("clear", "?x"), And((at("on", "?x", "?y"),)))), GOOD_EFF)
    assert f1_score(dom(true), dom(reordered)).f1 == 1.0


def test_when_with_wrong_condition() -> None:
    # Condition misses (clear ?x): both when leaves are wrong; pre and (not (handempty)) match.
    # TP = 2, n_true = n_pred = 4: P = R = F1 = 0.5.
    report = f1_score(
        dom(unstack(GOOD_COND, GOOD_EFF)), dom(unstack(at("on", "?x", "?y"), GOOD_EFF))
    )
    assert report.tp == 2
    assert (report.precision, report.recall, report.f1) == pytest.approx((0.5, 0.5, 0.5))
    assert report.per_action["unstack"].extra == [
        "unstack_eff-and-when((on ?x0 ?x1))-(holding ?x0)",
        "unstack_eff-and-when((on ?x0 ?x1))-(not (on ?x0 ?x1))",
    ]
    # Right condition, one wrong effect leaf: TP = 3 of 4, F1 = 0.75.
    wrong_eff = AndEffect((Add(at("holding", "?y")), Delete(at("on", "?x", "?y"))))
    assert f1_score(dom(unstack(GOOD_COND, GOOD_EFF)), dom(unstack(GOOD_COND, wrong_eff))).f1 == (
        pytest.approx(0.75)
    )


def test_when_with_true_condition_is_unconditional() -> None:
    a = act("a", (), And(()), When(And(()), Add(at("p"))))
    assert action_paths(a) == ["a_eff-and-(p)"]


def empty_receptacle(var: str, exists_type: str = "food") -> Action:
    o = TypedName(var, (exists_type,))
    f = TypedName(var, ("food",))
    return act(
        "empty",
        (TypedName("?r", ("receptacle",)),),
        Exists((o,), at("in", var, "?r")),
        ForallEffect(
            (f,),
            When(
                at("in", var, "?r"), AndEffect((Delete(at("in", var, "?r")), Add(at("trash", var))))
            ),
        ),
    )


def test_forall_exists() -> None:
    true = empty_receptacle("?o")
    assert action_paths(true) == [
        "empty_pre-and-exists(?q0-food)-(in ?q0 ?x0)",
        "empty_eff-and-forall(?q0-food)-when((in ?q0 ?x0))-(not (in ?q0 ?x0))",
        "empty_eff-and-forall(?q0-food)-when((in ?q0 ?x0))-(trash ?q0)",
    ]
    assert f1_score(dom(true), dom(empty_receptacle("?thing"))).f1 == 1.0
    # Wrong quantifier type: the exists path misses. TP = 2 of 3: P = R = F1 = 2/3.
    report = f1_score(dom(true), dom(empty_receptacle("?o", exists_type="object")))
    assert report.tp == 2
    assert (report.precision, report.recall, report.f1) == pytest.approx((2 / 3, 2 / 3, 2 / 3))


def test_nested_quantifiers_and_imply() -> None:
    pre = Forall(
        (TypedName("?a", ("t",)),),
        Imply(at("in", "?p", "?a"), Exists((TypedName("?b", ("u", "s")),), at("r", "?a", "?b"))),
    )
    assert action_paths(act("n", (TypedName("?p"),), pre, AndEffect(()))) == [
        "n_pre-and-forall(?q0-t)-imply(if)-(in ?x0 ?q0)",
        "n_pre-and-forall(?q0-t)-imply(then)-exists(?q1-(either s u))-(r ?q0 ?q1)",
    ]


def test_forall_effect_distributes_over_and() -> None:
    x = (TypedName("?z", ("t",)),)
    e1, e2 = Add(at("p", "?z")), Delete(at("q", "?z"))
    joint = act("a", (), And(()), ForallEffect(x, AndEffect((e1, e2))))
    split = act("a", (), And(()), AndEffect((ForallEffect(x, e1), ForallEffect(x, e2))))
    assert (
        action_paths(joint)
        == action_paths(split)
        == [
            "a_eff-and-forall(?q0-t)-(p ?q0)",
            "a_eff-and-forall(?q0-t)-(not (q ?q0))",
        ]
    )


def test_negative_literals_and_equality() -> None:
    pre = And(
        (Not(at("p", "?x")), Not(Equals("?y", "?x")), Not(And((at("q", "?x"), at("r", "?y")))))
    )
    a = act("neg", params("?x", "?y"), pre, Delete(at("clear", "?x")))
    assert action_paths(a) == [
        "neg_pre-and-(not (p ?x0))",
        "neg_pre-and-(not (= ?x0 ?x1))",
        "neg_pre-and-not-and-(q ?x0)",
        "neg_pre-and-not-and-(r ?x1)",
        "neg_eff-and-(not (clear ?x0))",
    ]
    assert action_paths(act("e", params("?x", "?y"), Equals("?y", "?x"), AndEffect(()))) == [
        "e_pre-and-(= ?x0 ?x1)"
    ]
    # Positive instead of negative: pre (p ?x0) vs (not (p ?x0)), add vs delete -> no match.
    true = act("t", params("?x"), Not(at("p", "?x")), Delete(at("clear", "?x")))
    pred = act("t", params("?x"), at("p", "?x"), Add(at("clear", "?x")))
    report = f1_score(dom(true), dom(pred))
    assert report.tp == 0
    assert report.f1 == pytest.approx(0.0)


def two_paths(name: str) -> Action:
    return act(name, params("?x"), at("p", "?x"), Add(at("q", "?x")))


def test_extra_predicted_action_counts_as_false_positives() -> None:
    extra = act("b", params("?x"), And((at("p", "?x"), at("r", "?x"))), Add(at("s", "?x")))
    # a: 2 true, 2 predicted, 2 TP; b: 0 true, 3 predicted.
    # Micro: TP = 2, |true| = 2, |pred| = 5: P = 0.4, R = 1, F1 = 0.8/1.4 = 4/7.
    report = f1_score(dom(two_paths("a")), dom(two_paths("a"), extra))
    assert (report.tp, report.n_true, report.n_pred) == (2, 2, 5)
    assert (report.precision, report.recall, report.f1) == pytest.approx((0.4, 1.0, 4 / 7))
    b = report.per_action["b"]
    assert (b.f1, b.precision, b.recall, b.n_true, b.n_pred) == (0.0, 0.0, 0.0, 0, 3)
    assert len(b.extra) == 3
    assert list(report.per_action) == ["a", "b"]


def test_missing_predicted_action_counts_as_false_negatives() -> None:
    # TP = 2, |true| = 4, |pred| = 2: P = 1, R = 0.5, F1 = 1/1.5 = 2/3.
    report = f1_score(dom(two_paths("a"), two_paths("c")), dom(two_paths("a")))
    assert (report.precision, report.recall, report.f1) == pytest.approx((1.0, 0.5, 2 / 3))
    c = report.per_action["c"]
    assert (c.f1, c.tp, c.n_true, c.n_pred) == (0.0, 0, 2, 0)
    assert c.missing == ["c_eff-and-(q ?x0)", "c_pre-and-(p ?x0)"]


def test_micro_average_over_two_actions() -> None:
    a = act(
        "a",
        params("?x"),
        And((at("p", "?x"), at("q", "?x"))),
        AndEffect((Add(at("r", "?x")), Delete(at("p", "?x")))),
    )
    true_b = two_paths("b")  # b_pre-and-(p ?x0), b_eff-and-(q ?x0)
    pred_b = act(
        "b",
        params("?x"),
        And((at("p", "?x"), at("s", "?x"))),
        AndEffect((Add(at("t", "?x")), Add(at("u", "?x")))),
    )
    report = f1_score(dom(a, true_b), dom(a, pred_b))
    # a: 4/4 matched, F1 = 1. b: TP = 1, P = 1/4, R = 1/2, F1 = (2/8)/(3/4) = 1/3.
    assert report.per_action["a"].f1 == pytest.approx(1.0)
    b = report.per_action["b"]
    assert (b.precision, b.recall, b.f1) == pytest.approx((0.25, 0.5, 1 / 3))
    # Micro: TP = 5, |true| = 6, |pred| = 8: P = 5/8, R = 5/6,
    # F1 = 2*(25/48)/(35/24) = 5/7 (the macro mean would be 2/3).
    assert (report.tp, report.n_true, report.n_pred) == (5, 6, 8)
    assert (report.precision, report.recall, report.f1) == pytest.approx((5 / 8, 5 / 6, 5 / 7))


def test_degenerate_cases_and_costs() -> None:
    empty = act("noop", (), And(()), AndEffect(()))
    assert action_paths(empty) == []
    assert f1_score(dom(empty), dom(empty)).per_action["noop"].f1 == 1.0
    assert f1_score(dom(), dom()).f1 == 1.0
    # True action has no paths, prediction claims one: 0.0.
    noisy = act("noop", (), at("p"), AndEffect(()))
    assert f1_score(dom(empty), dom(noisy)).f1 == 0.0
    assert f1_score(dom(noisy), dom(empty)).f1 == 0.0
    # Costs are not scored.
    cost = Increase(FunctionTerm("total-cost"), Number(1.0))
    with_cost = act("c", (), at("p"), AndEffect((Add(at("q")), cost)))
    assert action_paths(with_cost) == ["c_pre-and-(p)", "c_eff-and-(q)"]
    assert f1_score(dom(with_cost), dom(act("c", (), at("p"), Add(at("q"))))).f1 == 1.0


def test_duplicate_paths_are_a_multiset() -> None:
    # True has (p) twice and (q); prediction (p) twice: TP = min(2, 2) + min(1, 0) = 2;
    # P = 2/2 = 1, R = 2/3, F1 = (4/3)/(5/3) = 0.8.
    true = act("d", (), And((at("p"), at("p"), at("q"))), AndEffect(()))
    report = f1_score(dom(true), dom(act("d", (), And((at("p"), at("p"))), AndEffect(()))))
    assert report.tp == 2
    assert (report.precision, report.recall, report.f1) == pytest.approx((1.0, 2 / 3, 0.8))
    assert report.per_action["d"].missing == ["d_pre-and-(q)"]
    # Missing paths keep their multiplicity.
    only_q = f1_score(dom(true), dom(act("d", (), at("q"), AndEffect(())))).per_action["d"]
    assert only_q.missing == ["d_pre-and-(p)", "d_pre-and-(p)"]


def test_report_as_plain_dict_and_json() -> None:
    report = f1_score(dom(two_paths("a")), dom(two_paths("a"), two_paths("b")))
    assert isinstance(report, F1Report)
    assert isinstance(report.per_action["a"], ActionF1)
    d = report.as_dict()
    assert d["f1"] == pytest.approx(2 * 0.5 / 1.5)
    assert d["per_action"]["b"] == {
        "f1": 0.0,
        "precision": 0.0,
        "recall": 0.0,
        "tp": 0,
        "n_true": 0,
        "n_pred": 2,
        "missing": [],
        "extra": ["b_eff-and-(q ?x0)", "b_pre-and-(p ?x0)"],
    }
    assert json.loads(report.to_json()) == d
