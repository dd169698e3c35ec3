"""The chat-completions client against the local test double: retries, errors translated
at the boundary, the API key taken from its variable and never recorded."""

from __future__ import annotations

import json

import pytest

from app.llm.calls import LLMCaller
from app.llm.client import ChatClient, LLMConfig
from app.llm.errors import LLMResponseError, LLMUnavailableError
from tests.llm.fake_llm import Reply, Sequence, serve

MESSAGES = [
    {"role": "system", "content": "PSALM-V module: test"},
    {"role": "user", "content": "hi"},
]


def client(url: str, **changes: object) -> ChatClient:
    config = LLMConfig(base_url=url, model="double", backoff_s=0.01, **changes)  # type: ignore[arg-type]
    return ChatClient(config)


def test_a_429_then_success_is_retried_and_counted() -> None:
    script = Sequence(Reply("slow down", status=429, headers={"retry-after": "0"}), Reply("ok"))
    with serve(script) as fake:
        answer = client(fake.url).complete(MESSAGES)
    assert answer.content == "ok" and answer.tokens_in == 100 and answer.tokens_out == 20
    assert len(fake.requests) == 2
    assert fake.requests[0] == {
        "model": "double",
        "messages": MESSAGES,
        "temperature": 0.0,
        "max_tokens": 2048,
    }


def test_server_errors_until_the_retries_run_out() -> None:
    with (
        serve(Sequence(Reply("down", status=503))) as fake,
        pytest.raises(LLMUnavailableError, match="after 3 attempts: HTTP 503: down"),
    ):
        client(fake.url, retries=2).complete(MESSAGES)
    assert len(fake.requests) == 3


def test_a_timeout_is_retried_then_reported() -> None:
    with (
        serve(Sequence(Reply("late", delay_s=0.5))) as fake,
        pytest.raises(LLMUnavailableError, match=r"no answer within 0\.2 s"),
    ):
        client(fake.url, retries=1, timeout_s=0.2).complete(MESSAGES)
    assert len(fake.requests) == 2


def test_a_refusal_is_not_retried() -> None:
    with (
        serve(Sequence(Reply("bad key", status=401))) as fake,
        pytest.raises(LLMResponseError, match="refused the request: HTTP 401: bad key"),
    ):
        client(fake.url).complete(MESSAGES)
    assert len(fake.requests) == 1


@pytest.mark.parametrize(
    ("raw", "words"),
    [
        (b"<html>gateway</html>", "not JSON"),
        (json.dumps({"result": "hello"}).encode(), "not a chat completion"),
        (json.dumps({"choices": []}).encode(), "not a chat completion"),
    ],
)
def test_replies_in_the_wrong_shape_are_clear_errors(raw: bytes, words: str) -> None:
    with serve(Sequence(Reply(raw=raw))) as fake, pytest.raises(LLMResponseError, match=words):
        client(fake.url).complete(MESSAGES)


def test_nobody_listening_is_unavailable() -> None:
    with pytest.raises(LLMUnavailableError, match="cannot connect"):
        client("http://127.0.0.1:9/v1", retries=0).complete(MESSAGES)


def test_the_key_comes_from_its_variable_and_is_never_recorded(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("PSALMV_TEST_KEY", "sk-very-secret")
    with serve(Sequence(Reply("ok"))) as fake:
        caller = LLMCaller(client(fake.url, api_key_env="PSALMV_TEST_KEY"))
        caller.ask("test", "hash", MESSAGES)
    assert fake.headers[0]["Authorization"] == "Bearer sk-very-secret"
    assert "sk-very-secret" not in json.dumps([c.to_json() for c in caller.calls])
    assert "sk-very-secret" not in json.dumps(caller.config.to_json())
    monkeypatch.delenv("PSALMV_TEST_KEY")
    with serve(Sequence(Reply("ok"))) as fake:
        client(fake.url, api_key_env="PSALMV_TEST_KEY").complete(MESSAGES)
    assert "Authorization" not in fake.headers[0]  # a server that needs no key


def test_the_same_call_twice_is_answered_from_the_cache() -> None:
    with serve(Sequence(Reply("first"), Reply("second"))) as fake:
        caller = LLMCaller(client(fake.url))
        assert caller.ask("test", "hash", MESSAGES) == "first"
        assert caller.ask("test", "hash", MESSAGES) == "first"
        assert caller.ask("test", "other-template", MESSAGES) == "second"
    assert len(fake.requests) == 2
    assert [c.cache_hit for c in caller.calls] == [False, True, False]
    assert caller.calls[1].tokens_in == 0
