"""Assemble the six modules of a backend ("symbolic" today) around an environment."""

from __future__ import annotations

from app.envs.base import Environment
from app.induction.loop import World
from app.induction.state import LoopConfig
from app.induction.symbolic.errors import SymbolicErrorPredictor
from app.induction.symbolic.goal import OracleGoalGenerator
from app.induction.symbolic.problem import SymbolicProblemChecker, SymbolicProblemInit
from app.induction.symbolic.sampler import SymbolicSampler
from app.induction.symbolic.semantics import SymbolicSemantics

PROPOSERS = ("symbolic",)


class UnknownProposerError(ValueError):
    pass


def build_world(env: Environment, config: LoopConfig, proposer: str = "symbolic") -> World:
    if proposer not in PROPOSERS:
        raise UnknownProposerError(
            f"unknown proposer {proposer!r}; available: {', '.join(PROPOSERS)}"
        )
    skeleton = env.skeleton()
    return World(
        env=env,
        skeleton=skeleton,
        problem_init=SymbolicProblemInit(),
        goal_generator=OracleGoalGenerator(),
        sampler=SymbolicSampler(),
        checker=SymbolicProblemChecker(),
        error_predictor=SymbolicErrorPredictor(skeleton),
        semantics=SymbolicSemantics(use_failures=config.error_prediction),
    )
