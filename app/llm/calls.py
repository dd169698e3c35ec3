"""Asking the model: a content-addressed cache, and a record of every call (tokens in and
out, latency, cache hit) that the service stores and ``psalmv run`` sums up."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from app.llm.client import ChatClient, LLMConfig, Message


@dataclass(frozen=True)
class CallRecord:
    module: str
    model: str
    template_hash: str
    cache_key: str
    messages: tuple[Message, ...]
    response: str
    tokens_in: int
    tokens_out: int
    latency_s: float
    cache_hit: bool

    def to_json(self) -> dict[str, Any]:
        return {**self.__dict__, "messages": list(self.messages)}


class CallCache(Protocol):
    def get(self, key: str) -> str | None: ...

    def put(self, key: str, response: str) -> None: ...


@dataclass
class MemoryCache:
    entries: dict[str, str] = field(default_factory=dict)

    def get(self, key: str) -> str | None:
        return self.entries.get(key)

    def put(self, key: str, response: str) -> None:
        self.entries[key] = response


def cache_key(config: LLMConfig, model: str, template: str, messages: Sequence[Message]) -> str:
    """The same server, model, prompt version, messages and sampling settings."""
    text = json.dumps(
        [
            config.base_url.rstrip("/"),
            model,
            template,
            list(messages),
            config.temperature,
            config.max_tokens,
            config.seed,
        ],
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()


class LLMCaller:
    """What the LLM modules share: the client, the cache, and the calls made so far."""

    def __init__(self, client: ChatClient, cache: CallCache | None = None) -> None:
        self.client = client
        self.config: LLMConfig = client.config
        self.cache: CallCache = cache if cache is not None else MemoryCache()
        self.calls: list[CallRecord] = []  # every call this caller made
        self._pending: list[CallRecord] = []  # since the last drain

    def ask(self, module: str, template_hash: str, messages: Sequence[Message]) -> str:
        model = self.config.model_for(module)
        key = cache_key(self.config, model, template_hash, messages)
        cached = self.cache.get(key)
        if cached is not None:
            self._record(module, model, template_hash, key, messages, cached, 0, 0, 0.0, True)
            return cached
        completion = self.client.complete(messages, model=model)
        self.cache.put(key, completion.content)
        self._record(
            module,
            completion.model[:128],  # as the server names it (stored in a 128-char column)
            template_hash,
            key,
            messages,
            completion.content,
            completion.tokens_in,
            completion.tokens_out,
            completion.latency_s,
            False,
        )
        return completion.content

    def _record(self, *fields: Any) -> None:
        module, model, template, key, messages, response, t_in, t_out, latency, hit = fields
        record = CallRecord(
            module, model, template, key, tuple(messages), response, t_in, t_out, latency, hit
        )
        self.calls.append(record)
        self._pending.append(record)

    def drain(self) -> list[CallRecord]:
        """The calls since the last drain (the service stores them with the step)."""
        calls, self._pending = self._pending, []
        return calls


def totals(calls: Sequence[CallRecord]) -> dict[str, Any]:
    by_module: dict[str, dict[str, float]] = {}
    for call in calls:
        entry = by_module.setdefault(
            call.module,
            {"calls": 0, "cache_hits": 0, "tokens_in": 0, "tokens_out": 0, "latency_s": 0.0},
        )
        entry["calls"] += 1
        entry["cache_hits"] += call.cache_hit
        entry["tokens_in"] += call.tokens_in
        entry["tokens_out"] += call.tokens_out
        entry["latency_s"] += call.latency_s
    return {
        "llm_calls": len(calls),
        "llm_cache_hits": sum(c.cache_hit for c in calls),
        "tokens_in": sum(c.tokens_in for c in calls),
        "tokens_out": sum(c.tokens_out for c in calls),
        "llm_latency_s": round(sum(c.latency_s for c in calls), 3),
        "by_module": by_module,
    }
