"""``remote``: an environment served over HTTP by another process (a robot, a simulator),
and the server side, ``psalmv env-serve``, for any registered environment.

The protocol (JSON over HTTP; the schema is in docs/remote.md):

    GET  /describe   -> {"name", "observability", "reset_free": bool,
                         "episode_horizon": int | null, "skeleton": PDDL,
                         "task_text", "survey": ["(action ...)"],
                         "oracle_goal": PDDL formula | null,
                         "ground_truth": {"domain", "problem"} | null  (evaluation only)}
    POST /reset      {"seed": int | null}      -> {"observation": Observation}
    POST /step       {"action": "(pickup red)"} -> {"observation": Observation, "done": bool,
                                                   "reward": float | null}
    GET  /observe    -> {"observation": Observation}
    Observation = {"objects": [{"name", "types"}], "true": ["(atom ...)"], "hidden": [...],
                   "image": base64 PNG | null}

The client retries connection failures and timeouts; when the remote stays away it raises
EnvironmentUnavailableError, which ends the run as failed with that message.
"""

from __future__ import annotations

import base64
import threading
import time
from typing import Any

import httpx
from pydantic import BaseModel

from app.envs.base import (
    Environment,
    EnvironmentUnavailableError,
    EnvSpecError,
    GroundTruth,
    Observability,
    Observation,
    OracleGoal,
    StepResult,
)
from app.envs.registry import register
from app.pddl.errors import PDDLError
from app.pddl.model import Atom, Domain, GroundAction, TypedName
from app.pddl.parser import parse_domain, parse_formula, parse_problem
from app.pddl.writer import formula, write_domain, write_problem

MAX_TIMEOUT_S = 120.0

# --------------------------------------------------------------------------- wire format


def observation_json(observation: Observation) -> dict[str, Any]:
    return {
        "objects": [{"name": o.name, "types": list(o.types)} for o in observation.objects],
        "true": sorted(map(str, observation.true_atoms)),
        "hidden": sorted(map(str, observation.hidden)),
        "image": base64.b64encode(observation.image).decode() if observation.image else None,
    }


def observation_from_json(data: dict[str, Any]) -> Observation:
    from app.induction.evidence import atom_from_text

    def atoms(texts: list[str]) -> frozenset[Atom]:
        return frozenset(map(atom_from_text, texts))

    image = data.get("image")
    return Observation(
        tuple(TypedName(o["name"], tuple(o["types"])) for o in data["objects"]),
        atoms(data["true"]),
        atoms(data.get("hidden", [])),
        base64.b64decode(image) if image else None,
    )


def describe_json(env: Environment) -> dict[str, Any]:
    try:
        goal: str | None = formula(env.oracle_goal().goal)
    except NotImplementedError:
        goal = None
    try:
        truth = env.ground_truth()
        ground_truth: dict[str, str] | None = {
            "domain": write_domain(truth.domain),
            "problem": write_problem(truth.problem),
        }
    except NotImplementedError:
        ground_truth = None
    return {
        "name": env.name,
        "observability": str(env.observability),
        "reset_free": env.reset_free,
        "episode_horizon": env.episode_horizon,
        "survey": [str(a) for a in env.survey()],
        "skeleton": write_domain(env.skeleton()),
        "task_text": env.task_text,
        "oracle_goal": goal,
        "ground_truth": ground_truth,
    }


# --------------------------------------------------------------------------- client


class RemoteEnvironment(Environment):
    name = "remote"

    def __init__(self, url: str, timeout_s: float = 30.0, retries: int = 3) -> None:
        super().__init__()
        self.url = url.rstrip("/")
        self.retries = retries
        self.http = httpx.Client(base_url=self.url, timeout=timeout_s)
        description = self._call("GET", "/describe")
        self.name = f"remote:{description.get('name', '?')}"
        self.observability = Observability(description.get("observability", "full"))
        self.reset_free = bool(description.get("reset_free", False))
        self.episode_horizon = described_horizon(description.get("episode_horizon"))
        from app.induction.evidence import ground_action

        self._survey = tuple(ground_action(str(a)) for a in description.get("survey") or ())
        self._skeleton = parse_domain(description["skeleton"])
        self._task_text = str(description.get("task_text", ""))
        goal = description.get("oracle_goal")
        self._goal = parse_formula(goal) if goal else None
        self._truth = description.get("ground_truth")
        self._last: Observation | None = None

    def _call(self, method: str, path: str, body: dict[str, Any] | None = None) -> Any:
        last = ""
        for attempt in range(self.retries + 1):
            try:
                response = self.http.request(method, path, json=body)
            except httpx.TimeoutException:
                last = "no answer in time"
            except httpx.HTTPError as exc:
                last = f"{type(exc).__name__}: {exc}"
            else:
                if response.status_code < 500:
                    if response.status_code >= 400:
                        raise EnvironmentUnavailableError(
                            f"remote environment {self.url} refused {path}: "
                            f"HTTP {response.status_code}"
                        )
                    try:
                        return response.json()
                    except ValueError:
                        raise EnvironmentUnavailableError(
                            f"remote environment {self.url}: {path} did not answer JSON"
                        ) from None
                last = f"HTTP {response.status_code}"
            if attempt < self.retries:
                time.sleep(0.2 * 2**attempt)
        raise EnvironmentUnavailableError(
            f"remote environment {self.url} unreachable after {self.retries + 1} attempts "
            f"({path}): {last}"
        )

    def _reset(self, seed: int | None) -> Observation:
        data = self._call("POST", "/reset", {"seed": seed})
        self._last = observation_from_json(data["observation"])
        return self._last

    def _step(self, action: GroundAction) -> StepResult:
        data = self._call("POST", "/step", {"action": str(action)})
        self._last = observation_from_json(data["observation"])
        return StepResult(self._last, bool(data["done"]), data.get("reward"))

    def skeleton(self) -> Domain:
        return self._skeleton

    @property
    def task_text(self) -> str:
        return self._task_text

    def survey(self) -> tuple[GroundAction, ...]:
        return self._survey

    def oracle_goal(self) -> OracleGoal:
        if self._goal is None:
            raise NotImplementedError("the remote environment gives no symbolic goal")
        return OracleGoal(self._goal)

    def render(self) -> bytes | None:
        return self._last.image if self._last else None

    def close(self) -> None:
        self.http.close()

    def ground_truth(self) -> GroundTruth:
        """FOR EVALUATION ONLY (a remote robot usually has none)."""
        if not self._truth:
            raise NotImplementedError("the remote environment has no ground truth")
        domain = parse_domain(self._truth["domain"])
        return GroundTruth(domain, parse_problem(self._truth["problem"], domain))


def described_horizon(value: Any) -> int | None:
    """``episode_horizon`` of a description: null, or a positive whole number of steps (a
    zero or negative one would make every goal late, a fraction is no step count)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
        raise ValueError(f"episode_horizon must be null or a positive integer, got {value!r}")
    return value


@register("remote")
def make_remote(*, url: str = "", timeout_s: float = 30.0, retries: int = 3) -> Environment:
    """Options: ``url`` (http(s)://host:port of an env-serve), ``timeout_s``, ``retries``."""
    if not isinstance(url, str) or not url.startswith(("http://", "https://")):
        raise EnvSpecError(f"environment 'remote' needs option 'url' (http://...), got {url!r}")
    if not isinstance(timeout_s, int | float) or not 0 < timeout_s <= MAX_TIMEOUT_S:
        raise EnvSpecError(f"option 'timeout_s' must be in (0, {MAX_TIMEOUT_S}], got {timeout_s!r}")
    if not isinstance(retries, int) or isinstance(retries, bool) or not 0 <= retries <= 10:
        raise EnvSpecError(f"option 'retries' must be an integer in 0..10, got {retries!r}")
    try:
        return RemoteEnvironment(url, float(timeout_s), retries)
    except EnvironmentUnavailableError as exc:
        raise EnvSpecError(str(exc)) from None
    except (KeyError, TypeError, ValueError, IndexError, PDDLError) as exc:
        raise EnvSpecError(
            f"remote environment {url}: /describe is not the protocol's ({type(exc).__name__}: "
            f"{exc}); see docs/remote.md"
        ) from None


# --------------------------------------------------------------------------- server


class ResetBody(BaseModel):
    seed: int | None = None


class StepBody(BaseModel):
    action: str


def serving_app(env: Environment) -> Any:
    """A FastAPI app that serves ``env`` over the protocol (one client at a time)."""
    from fastapi import FastAPI, HTTPException

    from app.induction.evidence import ground_action

    app = FastAPI(title=f"PSALM-V environment: {env.name}")
    lock = threading.Lock()
    current: dict[str, Observation] = {}

    @app.get("/describe")
    def describe() -> dict[str, Any]:
        return describe_json(env)

    @app.post("/reset")
    def reset(body: ResetBody) -> dict[str, Any]:
        with lock:
            current["obs"] = env.reset(body.seed)
            return {"observation": _with_image(env, current["obs"])}

    @app.post("/step")
    def step(body: StepBody) -> dict[str, Any]:
        try:
            action = ground_action(body.action)
        except (ValueError, IndexError):
            raise HTTPException(422, f"not a ground action: {body.action!r}") from None
        with lock:
            result = env.step(action)
            current["obs"] = result.observation
            return {
                "observation": _with_image(env, result.observation),
                "done": result.done,
                "reward": result.reward,
            }

    @app.get("/observe")
    def observe() -> dict[str, Any]:
        with lock:
            if "obs" not in current:
                current["obs"] = env.reset(None)
            return {"observation": _with_image(env, current["obs"])}

    return app


def _with_image(env: Environment, observation: Observation) -> dict[str, Any]:
    data = observation_json(observation)
    if data["image"] is None:
        image = env.render()
        data["image"] = base64.b64encode(image).decode() if image else None
    return data
