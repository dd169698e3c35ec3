"""The whole loop with the LLM backends against the chat-completions test double: success
on blocksworld when the double answers as a perfect model, a clear failure when it answers
garbage, the requests it received (modules, model, image parts), and the hybrid filter."""

from __future__ import annotations

import json
import subprocess
import sys
from typing import Any

import pytest

from app.envs import make_environment
from app.envs.base import Observation, StepResult
from app.envs.wrappers import DelegatingEnvironment
from app.induction.runner import induce
from app.induction.state import LoopConfig
from app.llm.client import LLMConfig
from app.pddl.model import GroundAction
from tests.conftest import BENCHMARKS
from tests.llm.fake_llm import Garbage, GroundTruth, Reply, module_of, pddl, serve

BLOCKS = BENCHMARKS / "blocksworld"
PNG = bytes.fromhex(
    "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
    "1f15c4890000000d49444154789c6360f8cf000002010100c8e5c0c70000000049454e44ae426082"
)


def blocks_env() -> Any:
    options = {
        "domain_path": str(BLOCKS / "domain.pddl"),
        "problem_path": str(BLOCKS / "p01.pddl"),
    }
    return make_environment("pddl", options)


def psalmv(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "app", *args], capture_output=True, text=True, timeout=300
    )


def run_args(url: str, proposer: str = "llm") -> list[str]:
    return [
        "run",
        "--domain",
        str(BLOCKS / "domain.pddl"),
        "--problem",
        str(BLOCKS / "p01.pddl"),
        "--proposer",
        proposer,
        "--llm-base-url",
        url,
        "--llm-model",
        "test-double",
        "--json",
    ]


def perfect() -> GroundTruth:
    truth = blocks_env().ground_truth()
    return GroundTruth(truth.domain, truth.problem)


def test_psalmv_run_with_a_perfect_model_learns_blocksworld() -> None:
    with serve(perfect()) as fake:
        run = psalmv(*run_args(fake.url))
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["status"] == "succeeded" and out["goal_reached"] is True
    assert out["f1"] == 1.0
    assert out["llm_calls"] >= 5 and out["tokens_in"] > 0 and out["tokens_out"] > 0
    assert out["goal_source"].startswith("llm goal (test-double)")
    modules = {module_of(body) for body in fake.requests}
    assert {
        "goal_generation",
        "problem_init",
        "trajectory_sampling",
        "problem_check",
        "action_semantics",
    } <= modules
    assert {body["model"] for body in fake.requests} == {"test-double"}
    assert set(out["llm_by_module"]) == modules


def test_garbage_answers_end_the_run_as_failed_with_the_reason() -> None:
    with serve(Garbage()) as fake:
        run = psalmv(*run_args(fake.url))
    assert run.returncode == 1 and "Traceback" not in run.stderr
    out = json.loads(run.stdout)
    assert out["status"] == "failed" and out["goal_reached"] is False
    assert out["message"].startswith("init step: goal_generation: the model's answer was unusable")
    assert len(fake.requests) == 2  # the question and one repair round


def test_an_llm_proposer_without_a_model_is_a_clear_error() -> None:
    run = psalmv(
        "run",
        "--domain",
        str(BLOCKS / "domain.pddl"),
        "--problem",
        str(BLOCKS / "p01.pddl"),
        "--proposer",
        "llm",
    )
    assert run.returncode == 2 and "--llm-base-url" in run.stderr and "Traceback" not in run.stderr


class FirstPlanWrong(GroundTruth):
    """The perfect model, except that its first plan starts with an impossible action."""

    def __init__(self) -> None:
        base = perfect()
        super().__init__(base.domain, base.problem)
        self.wrong_once = True

    def __call__(self, body: dict[str, Any]) -> Reply:
        if module_of(body) == "trajectory_sampling" and self.wrong_once:
            self.wrong_once = False
            return Reply(pddl("(put-down a)"))  # the hand is empty at the start
        return super().__call__(body)


def test_a_failed_action_is_explained_by_the_error_predictor() -> None:
    with serve(FirstPlanWrong()) as fake:
        result = induce(
            blocks_env(),
            LoopConfig(seed=0),
            proposer="llm",
            llm=LLMConfig(base_url=fake.url, model="m"),
        )
    assert result.goal_reached and result.f1 is not None and result.f1.f1 == 1.0
    asked = [b for b in fake.requests if module_of(b) == "error_prediction"]
    assert len(asked) == 1
    assert "Failed action: (put-down a)" in asked[0]["messages"][1]["content"]
    assert result.state.transitions[0].succeeded is False


class WithPicture(DelegatingEnvironment):
    def _reset(self, seed: int | None) -> Observation:
        seen = super()._reset(seed)
        return Observation(seen.objects, seen.true_atoms, seen.hidden, PNG)

    def _step(self, action: GroundAction) -> StepResult:
        result = super()._step(action)
        seen = result.observation
        return StepResult(Observation(seen.objects, seen.true_atoms, seen.hidden, PNG), result.done)


def test_an_observation_image_goes_to_problem_init_as_a_data_url_part() -> None:
    with serve(perfect()) as fake:
        induce(
            WithPicture(blocks_env()),
            LoopConfig(seed=0),
            proposer="llm",
            llm=LLMConfig(base_url=fake.url, model="vlm"),
        )
    (init,) = [b for b in fake.requests if module_of(b) == "problem_init"]
    parts = init["messages"][1]["content"]
    assert [p["type"] for p in parts] == ["text", "image_url"]
    assert parts[1]["image_url"]["url"].startswith("data:image/png;base64,iVBORw0KGgo")
    assert "The image shows the current scene." in parts[0]["text"]


class ExtraPrecondition(GroundTruth):
    """Proposes pick-up with a precondition every success contradicts."""

    def __call__(self, body: dict[str, Any]) -> Reply:
        reply = super().__call__(body)
        if module_of(body) == "action_semantics":
            reply = Reply(
                (reply.content or "").replace("(ontable ?x)", "(ontable ?x) (holding ?x)", 1)
            )
        return reply


@pytest.mark.parametrize(("proposer", "f1_is_one"), [("llm", False), ("hybrid", True)])
def test_hybrid_drops_what_the_observations_contradict(proposer: str, f1_is_one: bool) -> None:
    base = perfect()
    script = ExtraPrecondition(base.domain, base.problem)
    with serve(script) as fake:
        result = induce(
            blocks_env(),
            LoopConfig(seed=0),
            proposer=proposer,
            llm=LLMConfig(base_url=fake.url, model="m"),
        )
    assert result.goal_reached and result.f1 is not None
    assert (result.f1.f1 == 1.0) is f1_is_one
    dropped = [r.get("dropped", 0) for r in result.state.records if r["phase"] == "update"]
    assert (sum(dropped) > 0) is (proposer == "hybrid")
