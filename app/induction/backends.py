"""Assemble the six modules of a backend around an environment.

``symbolic``: no network, deterministic (DESIGN.md section 3). ``llm``: every module asks
the model. ``hybrid``: the LLM modules, with the proposed semantics filtered by the
symbolic learner's evidence (and its hard evidence applied to the belief).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from app.envs.base import Environment
from app.induction.loop import World
from app.induction.persistence import persistent_views
from app.induction.state import LoopConfig
from app.induction.symbolic.errors import SymbolicErrorPredictor
from app.induction.symbolic.goal import OracleGoalGenerator
from app.induction.symbolic.problem import SymbolicProblemChecker, SymbolicProblemInit
from app.induction.symbolic.sampler import SymbolicSampler
from app.induction.symbolic.semantics import SymbolicSemantics
from app.llm.calls import CallCache, LLMCaller
from app.llm.client import ChatClient, LLMConfig
from app.llm.retrieval import Example

PROPOSERS = ("symbolic", "llm", "hybrid")
Examples = Callable[[str], Sequence[Example]]  # task text -> (instruction, goal) examples


class UnknownProposerError(ValueError):
    pass


def check_proposer(proposer: str, llm: LLMConfig | None) -> None:
    if proposer not in PROPOSERS:
        raise UnknownProposerError(
            f"unknown proposer {proposer!r}; available: {', '.join(PROPOSERS)}"
        )
    if proposer != "symbolic" and llm is None:
        raise UnknownProposerError(
            f"proposer {proposer!r} needs an LLM: give its base URL and model "
            '(--llm-base-url, --llm-model; or "llm" in the job body)'
        )


def build_world(
    env: Environment,
    config: LoopConfig,
    proposer: str = "symbolic",
    llm: LLMConfig | None = None,
    cache: CallCache | None = None,
    goal_examples: Examples | None = None,
) -> World:
    check_proposer(proposer, llm)
    skeleton = env.skeleton()
    views = persistent_views(skeleton) if config.persistence else None
    if proposer == "symbolic" or llm is None:
        return World(
            env=env,
            skeleton=skeleton,
            problem_init=SymbolicProblemInit(),
            goal_generator=OracleGoalGenerator(),
            sampler=SymbolicSampler(),
            checker=SymbolicProblemChecker(),
            error_predictor=SymbolicErrorPredictor(skeleton),
            semantics=SymbolicSemantics(use_failures=config.error_prediction),
            views=views,
        )
    from app.induction.llm.errors import LLMErrorPredictor
    from app.induction.llm.goal import LLMGoalGenerator
    from app.induction.llm.problem import LLMProblemChecker, LLMProblemInit
    from app.induction.llm.sampler import LLMSampler
    from app.induction.llm.semantics import LLMSemantics

    caller = LLMCaller(ChatClient(llm.with_seed(config.seed)), cache)
    return World(
        env=env,
        skeleton=skeleton,
        problem_init=LLMProblemInit(caller, env.task_text),
        goal_generator=LLMGoalGenerator(caller, goal_examples),
        sampler=LLMSampler(caller),
        checker=LLMProblemChecker(caller, skeleton),
        error_predictor=LLMErrorPredictor(caller, skeleton),
        semantics=LLMSemantics(caller, hybrid=proposer == "hybrid"),
        caller=caller,
        views=views,
    )
