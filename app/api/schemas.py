"""Request bodies of the jobs API; pydantic checks types and ranges at the boundary."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class EnvRequest(_Strict):
    name: str = Field(min_length=1, max_length=64)
    options: dict[str, Any] = Field(default_factory=dict)


class Budget(_Strict):
    max_iterations: int | None = Field(None, ge=1)
    max_steps: int | None = Field(None, ge=1)
    planner_timeout_s: float | None = Field(None, gt=0, allow_inf_nan=False)
    max_wall_s: float | None = Field(None, gt=0, allow_inf_nan=False)


class Ablations(_Strict):
    prospection: bool = True
    error_prediction: bool = True
    problem_check: bool = True
    hard_evidence: bool = True
    persistence: bool = True  # read hidden atoms from the views around them


class Learning(_Strict):
    """How the loop goes on past the paper's defaults (the first two off: the paper's loop;
    the guess changes only the reported domain)."""

    explore_after_goal: bool = False  # keep learning once the goal is reached
    stepwise_check: bool = False  # stop a plan at the first unpredicted outcome
    guess_from_names: bool = True  # read the reported domain with names (guess.py; not planned)


class LLMRequest(_Strict):
    """Which model the llm and hybrid proposers ask. The API key stays on the workers, in
    the environment variable ``api_key_env`` names; it is never sent or stored."""

    base_url: str = Field(min_length=8, max_length=500, pattern=r"^https?://")
    model: str = Field(min_length=1, max_length=128)
    api_key_env: str = Field("OPENAI_API_KEY", pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")
    temperature: float = Field(0.0, ge=0, le=2)
    max_tokens: int = Field(2048, ge=1, le=200_000)
    timeout_s: float = Field(60.0, gt=0, le=600)
    # Per-module model override, e.g. {"action_semantics": "gpt-4o"}.
    models: dict[str, Annotated[str, Field(min_length=1, max_length=128)]] = Field(
        default_factory=dict
    )


class JobRequest(_Strict):
    env: EnvRequest
    proposer: str = "symbolic"
    llm: LLMRequest | None = None
    seed: int = Field(0, ge=0, lt=2**31)
    budget: Budget = Field(default_factory=Budget)
    ablations: Ablations = Field(default_factory=Ablations)
    learning: Learning = Field(default_factory=Learning)
