"""Environments to act in: one protocol (:mod:`app.envs.base`), named by a registry.

Importing this package registers the built-in environments (``pddl``, ``blocksworld``,
``rtfm``, ``overcooked``, ``household``, ``remote``).
"""

from app.envs.base import (
    Environment,
    EnvSpecError,
    GroundTruth,
    Observability,
    Observation,
    OracleGoal,
    StepResult,
    UnknownEnvironmentError,
)
from app.envs.blocksworld import BlocksworldEnvironment  # registers "blocksworld"
from app.envs.household import HouseholdEnvironment  # registers "household"
from app.envs.overcooked import OvercookedEnvironment  # registers "overcooked"
from app.envs.pddl_env import PddlEnvironment  # registers "pddl"
from app.envs.registry import available_environments, make_environment, register
from app.envs.remote import RemoteEnvironment  # registers "remote"
from app.envs.rtfm import RtfmEnvironment  # registers "rtfm"
from app.envs.task_text import goal_to_text

__all__ = [
    "BlocksworldEnvironment",
    "EnvSpecError",
    "Environment",
    "GroundTruth",
    "HouseholdEnvironment",
    "Observability",
    "Observation",
    "OracleGoal",
    "OvercookedEnvironment",
    "PddlEnvironment",
    "RemoteEnvironment",
    "RtfmEnvironment",
    "StepResult",
    "UnknownEnvironmentError",
    "available_environments",
    "goal_to_text",
    "make_environment",
    "register",
]
