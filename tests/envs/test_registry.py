"""The environment registry and the pddl factory's options."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.envs import (
    EnvSpecError,
    Observability,
    PddlEnvironment,
    UnknownEnvironmentError,
    available_environments,
    make_environment,
    register,
    registry,
)
from app.pddl.errors import PDDLSemanticError, PDDLSyntaxError
from app.pddl.model import GroundAction
from tests.conftest import BENCHMARKS

BLOCKS = BENCHMARKS / "blocksworld"


def paths() -> dict[str, object]:
    return {"domain_path": str(BLOCKS / "domain.pddl"), "problem_path": BLOCKS / "p01.pddl"}


def test_pddl_is_registered() -> None:
    assert "pddl" in available_environments()
    assert available_environments() == sorted(available_environments())


def test_make_pddl_from_paths() -> None:
    env = make_environment("pddl", {**paths(), "observability": "masked", "seed": 4})
    assert isinstance(env, PddlEnvironment)
    assert env.observability is Observability.MASKED
    assert len(env.reset().hidden) == 6  # default mask_fraction 0.2 of 29 atoms


def test_make_pddl_from_text_and_names_are_case_insensitive() -> None:
    options = {
        "domain": (BLOCKS / "domain.pddl").read_text(),
        "problem": (BLOCKS / "p01.pddl").read_text(),
    }
    env = make_environment(" PDDL ", options)
    env.reset()
    assert env.step(GroundAction("unstack", ("b", "c"))).observation.true_atoms != frozenset()


def test_unknown_environment_lists_the_available_ones() -> None:
    with pytest.raises(UnknownEnvironmentError, match=r"unknown environment 'minecraft'.*pddl"):
        make_environment("minecraft", {})
    assert issubclass(UnknownEnvironmentError, EnvSpecError)
    assert issubclass(EnvSpecError, ValueError)


def test_unknown_option_names_what_is_accepted() -> None:
    with pytest.raises(EnvSpecError) as info:
        make_environment("pddl", {**paths(), "mask": 0.3})
    message = str(info.value)
    assert "'mask'" in message and "accepted:" in message
    for option in ("domain", "domain_path", "problem", "problem_path", "mask_fraction", "seed"):
        assert option in message


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"problem_path": str(BLOCKS / "p01.pddl")}, "exactly one of option 'domain'.*neither"),
        ({"domain_path": str(BLOCKS / "domain.pddl")}, "exactly one of option 'problem'.*neither"),
        (
            {**paths(), "domain": "(define (domain x))"},
            "exactly one of option 'domain'.*both",
        ),
        ({**paths(), "domain_path": "/nonexistent/domain.pddl"}, "'domain_path': cannot read"),
        ({**paths(), "domain_path": 3}, "'domain_path' must be a file path"),
        ({"domain": 3, "problem_path": str(BLOCKS / "p01.pddl")}, "'domain' must be PDDL text"),
        ({**paths(), "observability": "partial"}, "'observability' must be one of"),
        ({**paths(), "observability": 1}, "'observability' must be one of"),
        ({**paths(), "mask_fraction": 2}, r"'mask_fraction' must be in \[0, 1\)"),
        ({**paths(), "seed": "x"}, "'seed' must be an integer"),
    ],
)
def test_bad_options(options: dict[str, object], message: str) -> None:
    with pytest.raises(EnvSpecError, match=message):
        make_environment("pddl", options)


def test_non_string_option_names_are_rejected() -> None:
    with pytest.raises(EnvSpecError, match="option names must be strings"):
        make_environment("pddl", {1: 2})  # type: ignore[dict-item]


def test_pddl_errors_propagate_from_the_parser(tmp_path: Path) -> None:
    broken = tmp_path / "domain.pddl"
    broken.write_text("(define (domain x) (:predicates (p ?a)")
    with pytest.raises(PDDLSyntaxError, match=str(broken)):
        make_environment("pddl", {**paths(), "domain_path": broken})
    wrong_problem = (
        "(define (problem p) (:domain blocks) (:objects a) (:init (nope a)) (:goal (clear a)))"
    )
    with pytest.raises(PDDLSemanticError, match="nope"):
        make_environment("pddl", {"domain_path": paths()["domain_path"], "problem": wrong_problem})


def test_a_domain_with_no_actions_is_an_option_error() -> None:
    options = {
        "domain": "(define (domain empty) (:predicates (p)))",
        "problem": "(define (problem e) (:domain empty) (:init) (:goal (p)))",
    }
    with pytest.raises(EnvSpecError, match="the domain 'empty' has no actions"):
        make_environment("pddl", options)


def test_register_a_new_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(registry, "_FACTORIES", dict(registry._FACTORIES))
    built: list[dict[str, object]] = []

    @register("Toy")
    def toy(*, size: int = 3) -> PddlEnvironment:
        built.append({"size": size})
        return make_environment("pddl", paths())  # type: ignore[return-value]

    assert "toy" in available_environments()
    make_environment("toy", {"size": 5})
    assert built == [{"size": 5}]
    with pytest.raises(EnvSpecError, match=r"unknown option\(s\) 'colour'.*accepted: size"):
        make_environment("toy", {"colour": "red"})
    with pytest.raises(ValueError, match="already registered"):
        register("toy")(lambda: toy())
    assert registry.accepted_options("toy") == ["size"]


def test_a_factory_taking_any_options_gets_them_all(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(registry, "_FACTORIES", dict(registry._FACTORIES))
    seen: dict[str, object] = {}

    @register("anything")
    def anything(**options: object) -> PddlEnvironment:
        seen.update(options)
        return make_environment("pddl", paths())  # type: ignore[return-value]

    make_environment("anything", {"whatever": 1})
    assert seen == {"whatever": 1}
    assert registry.accepted_options("anything") is None


def test_an_empty_name_cannot_be_registered() -> None:
    with pytest.raises(ValueError, match="cannot be empty"):
        register("  ")
