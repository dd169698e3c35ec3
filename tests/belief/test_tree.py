"""Building belief trees from proposed actions: node kinds, keys and normalisation."""

from __future__ import annotations

from app.belief import (
    ActionBelief,
    Belief,
    Connector,
    Statement,
    Tree,
    build_trees,
    literal_key,
    negation_key,
)
from app.pddl.model import (
    Add,
    And,
    AndEffect,
    Atom,
    Delete,
    Equals,
    Forall,
    ForallEffect,
    Not,
    Or,
    TypedName,
    When,
)
from app.pddl.parser import parse_action

PARAMS = (TypedName("?x", ("block",)), TypedName("?y", ("block",)))


def trees(
    pre: str = "(and)", eff: str = "(and)", params: str = "?x ?y - block"
) -> tuple[Tree, Tree]:
    text = f"(:action a :parameters ({params}) :precondition {pre} :effect {eff})"
    return build_trees(parse_action(text), PARAMS)


def keys(
    pre: str = "(and)", eff: str = "(and)", params: str = "?x ?y - block"
) -> list[tuple[str, ...]]:
    p, e = trees(pre, eff, params)
    return [n.key for n in (*p.nodes, *e.nodes)]


def test_literals_at_the_root() -> None:
    p, e = trees("(and (on ?x ?y) (not (clear ?y)) (= ?y ?x))", "(and (clear ?y) (not (on ?x ?y)))")
    assert p.nodes == (
        Statement(("pre", "(on ?x ?y)"), Atom("on", ("?x", "?y"))),
        Statement(("pre", "(not (clear ?y))"), Not(Atom("clear", ("?y",)))),
        Statement(("pre", "(= ?x ?y)"), Equals("?x", "?y")),  # terms sorted
    )
    assert e.nodes == (
        Statement(("eff", "(clear ?y)"), Add(Atom("clear", ("?y",)))),
        Statement(("eff", "(not (on ?x ?y))"), Delete(Atom("on", ("?x", "?y")))),
    )


def test_nested_ands_flattened_and_duplicates_removed() -> None:
    assert keys("(and (p ?x) (and (q ?x) (and (p ?x))))", "(and (r) (and (r) (s)))") == [
        ("pre", "(p ?x)"),
        ("pre", "(q ?x)"),
        ("eff", "(r)"),
        ("eff", "(s)"),
    ]


def test_or_node_with_nested_and() -> None:
    p, _ = trees("(or (free ?y) (and (open ?y) (lit ?y)) (or (near ?x)))")
    or_key = ("pre", "or:(or (and (lit ?y) (open ?y)) (free ?y) (near ?x))")
    and_key = (*or_key, "and:(and (lit ?y) (open ?y))")
    assert [n.key for n in p.nodes] == [
        or_key,
        (*or_key, "(free ?y)"),
        and_key,
        (*and_key, "(open ?y)"),
        (*and_key, "(lit ?y)"),
        (*or_key, "(near ?x)"),
    ]
    assert p.nodes[0] == Connector(or_key, "or")


def test_imply_connector() -> None:
    imply = ("pre", "imply:(imply (and (p ?x) (r ?x)) (q ?x))")
    assert keys("(imply (and (r ?x) (p ?x)) (q ?x))") == [
        imply,
        (*imply, "if"),
        (*imply, "if", "(r ?x)"),
        (*imply, "if", "(p ?x)"),
        (*imply, "then"),
        (*imply, "then", "(q ?x)"),
    ]
    p, _ = trees("(imply (p ?x) (q ?x))")
    assert [n for n in p.nodes if isinstance(n, Connector)] == [
        Connector(("pre", "imply:(imply (p ?x) (q ?x))"), "imply"),
        Connector(("pre", "imply:(imply (p ?x) (q ?x))", "if"), "and"),
        Connector(("pre", "imply:(imply (p ?x) (q ?x))", "then"), "and"),
    ]
    assert keys("(imply (and) (q ?x))") == [("pre", "(q ?x)")]
    assert keys("(imply (p ?x) (and))") == []


def test_not_over_a_compound_and_double_negation() -> None:
    assert keys("(not (and (broken ?x) (heavy ?x)))") == [
        ("pre", "not:(not (and (broken ?x) (heavy ?x)))"),
        ("pre", "not:(not (and (broken ?x) (heavy ?x)))", "and:(and (broken ?x) (heavy ?x))"),
        (
            "pre",
            "not:(not (and (broken ?x) (heavy ?x)))",
            "and:(and (broken ?x) (heavy ?x))",
            "(broken ?x)",
        ),
        (
            "pre",
            "not:(not (and (broken ?x) (heavy ?x)))",
            "and:(and (broken ?x) (heavy ?x))",
            "(heavy ?x)",
        ),
    ]
    assert keys("(not (not (p ?x)))") == [("pre", "(p ?x)")]
    assert keys("(not (and (p ?x)))") == [("pre", "(not (p ?x))")]


def test_quantifiers_rename_bound_variables() -> None:
    a = keys("(forall (?z - block) (or (clear ?z) (not (on ?z ?x))))")
    b = keys("(forall (?w - block) (or (not (on ?w ?x)) (clear ?w)))")
    assert sorted(a) == sorted(b)
    assert a == [
        ("pre", "forall:(?q0 - block)"),
        ("pre", "forall:(?q0 - block)", "or:(or (clear ?q0) (not (on ?q0 ?x)))"),
        ("pre", "forall:(?q0 - block)", "or:(or (clear ?q0) (not (on ?q0 ?x)))", "(clear ?q0)"),
        (
            "pre",
            "forall:(?q0 - block)",
            "or:(or (clear ?q0) (not (on ?q0 ?x)))",
            "(not (on ?q0 ?x))",
        ),
    ]
    assert keys("(exists (?k - key) (and (has ?k) (fits ?k ?x)))") == [
        ("pre", "exists:(?q0 - key)"),
        ("pre", "exists:(?q0 - key)", "(has ?q0)"),
        ("pre", "exists:(?q0 - key)", "(fits ?q0 ?x)"),
    ]


def test_bound_variable_names_avoid_parameters() -> None:
    text = "(:action a :parameters (?a ?b) :precondition (forall (?z) (p ?z ?b)))"
    skeleton_params = (TypedName("?x"), TypedName("?q0"))
    pre, _ = build_trees(parse_action(text), skeleton_params)
    forall = ("pre", "forall:(?q0_ - object)")
    assert [n.key for n in pre.nodes] == [forall, (*forall, "(p ?q0_ ?q0)")]


def test_when_condition_is_canonical() -> None:
    _, e = trees(eff="(when (and (b ?x) (and (a ?x) (b ?x))) (and (c ?x) (not (d ?x))))")
    when = ("eff", "when:(and (a ?x) (b ?x))")
    assert e.nodes == (
        Connector(when, "when", condition=And((Atom("a", ("?x",)), Atom("b", ("?x",))))),
        Statement((*when, "(c ?x)"), Add(Atom("c", ("?x",)))),
        Statement((*when, "(not (d ?x))"), Delete(Atom("d", ("?x",)))),
    )
    assert keys(eff="(when (a ?x) (c ?x))") == keys(eff="(when (and (a ?x)) (c ?x))")


def test_when_normalisation() -> None:
    # empty condition: unconditional; nested whens: conditions conjoined
    assert keys(eff="(when (and) (c ?x))") == [("eff", "(c ?x)")]
    assert keys(eff="(when (a ?x) (when (b ?x) (c ?x)))") == keys(
        eff="(when (and (a ?x) (b ?x)) (c ?x))"
    )
    # forall inside when moves outside
    assert keys(eff="(when (a ?x) (forall (?z) (c ?z)))") == keys(
        eff="(forall (?z) (when (a ?x) (c ?z)))"
    )


def test_forall_effect_and_costs() -> None:
    ks = keys(
        eff="(and (forall (?v - block) (when (in ?v ?x) (at ?v ?y))) (increase (total-cost) 1))"
    )
    assert ks == [
        ("eff", "forall:(?q0 - block)"),
        ("eff", "forall:(?q0 - block)", "when:(and (in ?q0 ?x))"),
        ("eff", "forall:(?q0 - block)", "when:(and (in ?q0 ?x))", "(at ?q0 ?y)"),
    ]


def test_universal_effects_over_the_same_variables_share_one_node_keyed_by_content() -> None:
    helmet = "(forall (?v - block) (when (in ?v ?x) (at ?v ?y)))"
    win = "(forall (?v - block) (when (on ?v ?y) (clear ?x)))"
    alone = keys(eff=f"(and {helmet})")
    both = keys(eff=f"(and {win} {helmet})")
    # A universal effect proposed before it leaves the other's keys (and beliefs) as they were.
    assert set(alone) <= set(both)
    assert [k for k in both if len(k) == 2] == [("eff", "forall:(?q0 - block)")]


def test_parameters_renamed_by_position() -> None:
    assert keys("(on ?b ?a)", "(clear ?a)", params="?a ?b - block") == [
        ("pre", "(on ?y ?x)"),
        ("eff", "(clear ?x)"),
    ]


def test_negation_key_and_literal_key() -> None:
    s = Statement(("pre", "or:(or (p ?x) (q ?x))", "(p ?x)"), Atom("p", ("?x",)))
    assert negation_key(s) == ("pre", "or:(or (p ?x) (q ?x))", "(not (p ?x))")
    d = Statement(("eff", "(not (p ?x))"), Delete(Atom("p", ("?x",))))
    assert negation_key(d) == ("eff", "(p ?x)")
    assert literal_key(Equals("?y", "?x")) == ("pre", "(= ?x ?y)")
    assert literal_key(Not(Atom("p", ("?x",)))) == ("pre", "(not (p ?x))")
    assert literal_key(Add(Atom("p", ("?x",)))) == ("eff", "(p ?x)")


def test_first_proposed_order_across_updates() -> None:
    from app.pddl.model import Action, Domain

    skeleton = Domain("d", actions=(Action("a", PARAMS),))

    def prop(pre: str) -> dict[str, Action]:
        text = f"(:action a :parameters (?x ?y - block) :precondition {pre})"
        return {"a": parse_action(text)}

    b = Belief.empty(skeleton).update(prop("(and (p ?x) (or (q ?x) (r ?x)))"))
    b = b.update(prop("(and (s ?x) (p ?x))"))
    assert list(b.node_beliefs("a")) == [
        ("pre", "(p ?x)"),
        ("pre", "or:(or (q ?x) (r ?x))", "(q ?x)"),
        ("pre", "or:(or (q ?x) (r ?x))", "(r ?x)"),
        ("pre", "(s ?x)"),
    ]
    ml = b.most_likely()["a"].precondition
    assert ml == And(
        (
            Atom("p", ("?x",)),
            Or((Atom("q", ("?x",)), Atom("r", ("?x",)))),
            Atom("s", ("?x",)),
        )
    )


def test_rebuilt_quantifiers_and_conditional_effects() -> None:
    from app.pddl.model import Action, Domain

    skeleton = Domain("d", actions=(Action("a", PARAMS),))
    text = (
        "(:action a :parameters (?x ?y - block) :precondition (forall (?z - block) (p ?z))"
        " :effect (forall (?z - block) (when (q ?z) (r ?z))))"
    )
    b = Belief.empty(skeleton).update({"a": parse_action(text)})
    action = b.most_likely()["a"]
    z = (TypedName("?q0", ("block",)),)
    assert action.precondition == And((Forall(z, Atom("p", ("?q0",))),))
    assert isinstance(action.effect, AndEffect)
    assert action.effect.parts == (
        ForallEffect(z, When(And((Atom("q", ("?q0",)),)), Add(Atom("r", ("?q0",))))),
    )


def test_empty_belief_keeps_skeleton_parameters() -> None:
    from app.pddl.model import Action, Domain

    skeleton = Domain("d", actions=(Action("a", PARAMS),))
    assert Belief.empty(skeleton).actions == {"a": ActionBelief("a", PARAMS)}
