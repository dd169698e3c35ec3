"""An OpenAI-compatible chat-completions client over httpx (OpenAI, vLLM, Ollama, llama.cpp's
server and most gateways speak the protocol).

Retries with exponential backoff on 429, 5xx and timeouts (honouring ``Retry-After``);
every other failure is translated into the LLM layer's own errors. The API key is read from
the environment variable the config names, at call time; it is never stored or logged.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import httpx

from app.llm.errors import LLMResponseError, LLMUnavailableError

Message = dict[str, Any]
RETRYABLE = frozenset({408, 409, 429, 500, 502, 503, 504})


class LLMConfigError(ValueError):
    """LLM settings that cannot work (the message names the setting)."""


@dataclass(frozen=True)
class LLMConfig:
    base_url: str = "http://127.0.0.1:8000/v1"
    model: str = "gpt-4o"
    api_key_env: str = "OPENAI_API_KEY"
    temperature: float = 0.0
    max_tokens: int = 2048
    timeout_s: float = 60.0
    retries: int = 3
    backoff_s: float = 0.5
    seed: int | None = None
    models: dict[str, str] = field(default_factory=dict)  # per-module model override

    def model_for(self, module: str) -> str:
        return self.models.get(module, self.model)

    def checked(self) -> LLMConfig:
        if not self.base_url.startswith(("http://", "https://")):
            raise LLMConfigError(f"the LLM base URL must be http(s), got {self.base_url!r}")
        if not self.model:
            raise LLMConfigError("the LLM model must be named")
        if not 0 <= self.temperature <= 2:
            raise LLMConfigError(f"LLM temperature must be within 0..2, got {self.temperature}")
        from app.llm.prompts import MODULES

        unknown = sorted(set(self.models) - set(MODULES))
        if unknown:
            raise LLMConfigError(
                f"per-module models for unknown modules {unknown}; modules: {', '.join(MODULES)}"
            )
        return self

    def to_json(self) -> dict[str, Any]:
        return {**self.__dict__, "models": dict(self.models)}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> LLMConfig:
        return cls(**data)

    def with_seed(self, seed: int) -> LLMConfig:
        return replace(self, seed=seed)


@dataclass(frozen=True)
class Completion:
    content: str
    model: str
    tokens_in: int
    tokens_out: int
    latency_s: float


class ChatClient:
    def __init__(
        self,
        config: LLMConfig,
        *,
        transport: httpx.BaseTransport | None = None,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.config = config
        self.sleep = sleep
        self.http = httpx.Client(
            base_url=config.base_url.rstrip("/") + "/",
            timeout=config.timeout_s,
            transport=transport,
        )

    def close(self) -> None:
        self.http.close()

    def _headers(self) -> dict[str, str]:
        key = os.environ.get(self.config.api_key_env, "")
        return {"Authorization": f"Bearer {key}"} if key else {}

    def complete(self, messages: Sequence[Message], *, model: str | None = None) -> Completion:
        body: dict[str, Any] = {
            "model": model or self.config.model,
            "messages": list(messages),
            "temperature": self.config.temperature,
            "max_tokens": self.config.max_tokens,
        }
        if self.config.seed is not None:
            body["seed"] = self.config.seed
        started = time.monotonic()
        response = self._post_with_retries(body)
        return _completion(response, body["model"], time.monotonic() - started)

    def _post_with_retries(self, body: dict[str, Any]) -> httpx.Response:
        attempts = self.config.retries + 1
        last = ""
        for attempt in range(attempts):
            try:
                response = self.http.post("chat/completions", json=body, headers=self._headers())
            except httpx.TimeoutException:
                last = f"no answer within {self.config.timeout_s:g} s"
            except httpx.HTTPError as exc:
                last = f"{type(exc).__name__}: {exc}"
                if isinstance(exc, httpx.ConnectError):
                    last = f"cannot connect to {self.config.base_url} ({exc})"
            else:
                if response.status_code < 400:
                    return response
                last = f"HTTP {response.status_code}: {_error_text(response)}"
                if response.status_code not in RETRYABLE:
                    raise LLMResponseError(f"the LLM server refused the request: {last}")
                if attempt + 1 < attempts:
                    self.sleep(_retry_after(response) or self._backoff(attempt))
                    continue
                break
            if attempt + 1 < attempts:
                self.sleep(self._backoff(attempt))
        raise LLMUnavailableError(f"LLM server failed after {attempts} attempts: {last}")

    def _backoff(self, attempt: int) -> float:
        return float(self.config.backoff_s * 2.0**attempt)


def _retry_after(response: httpx.Response) -> float | None:
    value = response.headers.get("retry-after", "")
    try:
        seconds: float = min(float(value), 60.0)
        return seconds
    except ValueError:
        return None


def _error_text(response: httpx.Response) -> str:
    try:
        data = response.json()
        if isinstance(data, dict) and isinstance(data.get("error"), dict):
            return str(data["error"].get("message", data["error"]))[:300]
    except ValueError:
        pass
    return response.text[:300]


def _completion(response: httpx.Response, model: str, latency_s: float) -> Completion:
    try:
        data = response.json()
    except ValueError:
        raise LLMResponseError(f"the reply is not JSON: {response.text[:200]!r}") from None
    try:
        message = data["choices"][0]["message"]
        content = message.get("content") or ""
        usage = data.get("usage") or {}
    except (KeyError, IndexError, TypeError, AttributeError):
        raise LLMResponseError(
            f"the reply is not a chat completion (no choices[0].message): {str(data)[:200]}"
        ) from None
    if not isinstance(content, str):
        content = "".join(part.get("text", "") for part in content if isinstance(part, dict))
    return Completion(
        content=content,
        model=str(data.get("model", model)),
        tokens_in=int(usage.get("prompt_tokens", 0) or 0),
        tokens_out=int(usage.get("completion_tokens", 0) or 0),
        latency_s=latency_s,
    )
