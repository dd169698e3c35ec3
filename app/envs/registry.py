"""Named environments: ``make_environment("pddl", {"domain_path": ..., ...})``.

A factory is registered with :func:`register` and takes its options as keyword arguments.
The registry rejects option names the factory does not declare (unless it takes
``**options``); the factory validates the values and raises :class:`EnvSpecError` naming the
option and what it accepts.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from typing import TypeAlias, TypeVar

from app.envs.base import Environment, EnvSpecError, UnknownEnvironmentError

__all__ = ["EnvironmentFactory", "available_environments", "make_environment", "register"]

EnvironmentFactory: TypeAlias = Callable[..., Environment]
"""``factory(**options) -> Environment``."""

_F = TypeVar("_F", bound=EnvironmentFactory)

_FACTORIES: dict[str, EnvironmentFactory] = {}


def _normal(name: str) -> str:
    return name.strip().lower()


def register(name: str) -> Callable[[_F], _F]:
    """Register ``factory(**options) -> Environment`` under ``name`` (case-insensitive)."""
    key = _normal(name)
    if not key:
        raise ValueError("an environment name cannot be empty")

    def decorator(factory: _F) -> _F:
        if key in _FACTORIES and _FACTORIES[key] is not factory:
            raise ValueError(f"an environment named {key!r} is already registered")
        _FACTORIES[key] = factory
        return factory

    return decorator


def available_environments() -> list[str]:
    """The registered names, sorted."""
    return sorted(_FACTORIES)


def accepted_options(name: str) -> list[str] | None:
    """The option names the environment ``name`` declares (``None``: it takes any)."""
    factory = _factory(name)
    parameters = inspect.signature(factory).parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters):
        return None
    kinds = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return [p.name for p in parameters if p.kind in kinds]


def _factory(name: str) -> EnvironmentFactory:
    if not isinstance(name, str):
        raise EnvSpecError(f"an environment name must be a string, got {type(name).__name__}")
    factory = _FACTORIES.get(_normal(name))
    if factory is None:
        known = ", ".join(available_environments()) or "(none)"
        raise UnknownEnvironmentError(f"unknown environment {name!r}; available: {known}")
    return factory


def make_environment(name: str, options: Mapping[str, object] | None = None) -> Environment:
    """Build the environment registered as ``name`` with ``options``.

    Raises :class:`UnknownEnvironmentError` for a name nobody registered and
    :class:`EnvSpecError` for an unknown, missing or invalid option.
    """
    factory = _factory(name)
    options = dict(options or {})
    for key in options:
        if not isinstance(key, str):
            raise EnvSpecError(f"option names must be strings, got {key!r}")
    accepted = accepted_options(name)
    if accepted is not None:
        unknown = sorted(set(options) - set(accepted))
        if unknown:
            listed = ", ".join(repr(u) for u in unknown)
            raise EnvSpecError(
                f"unknown option(s) {listed} for environment {_normal(name)!r}; "
                f"accepted: {', '.join(accepted) or '(none)'}"
            )
    return factory(**options)
