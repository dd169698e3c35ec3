"""From a model's reply to something the loop can use: take the fenced block, parse it
with the foundation's parser, check it against the skeleton; on failure, one repair round
that shows the model the exact error; then give up with an LLMOutputError."""

from __future__ import annotations

import json
import re
import warnings
from collections.abc import Callable
from typing import Any, TypeVar

from app.llm.calls import LLMCaller
from app.llm.errors import LLMOutputError
from app.llm.prompts import Prompt
from app.pddl.errors import PDDLError

T = TypeVar("T")
_FENCE = re.compile(r"```[ \t]*([A-Za-z]*)[ \t]*\n(.*?)```", re.DOTALL)


class UnusableAnswer(ValueError):
    """The answer parsed but does not fit: wrong predicate, arity, object, shape."""


def fenced(content: str, kinds: tuple[str, ...] = ("pddl", "lisp", "json", "")) -> str:
    """The first fenced block of one of ``kinds`` (its language tag), else the whole reply."""
    for match in _FENCE.finditer(content):
        if match.group(1).lower() in kinds:
            return match.group(2).strip()
    return content.strip()


def json_object(content: str) -> dict[str, Any]:
    text = fenced(content, ("json", ""))
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        where = f"line {exc.lineno} column {exc.colno}"
        raise UnusableAnswer(f"not JSON: {exc.msg} at {where}") from None
    if not isinstance(data, dict):
        raise UnusableAnswer(f"expected a JSON object, got {type(data).__name__}")
    return data


def ask_and_parse(caller: LLMCaller, prompt: Prompt, parse: Callable[[str], T]) -> T:
    messages = list(prompt.messages)
    reply = caller.ask(prompt.module, prompt.template_hash, messages)
    try:
        return _parse(parse, reply)
    except (PDDLError, UnusableAnswer) as first:
        problem = _describe(first)
    messages += [
        {"role": "assistant", "content": reply},
        {
            "role": "user",
            "content": f"Your answer could not be used: {problem}\n"
            "Answer again in the same format, with the mistake corrected.",
        },
    ]
    reply = caller.ask(prompt.module, prompt.template_hash, messages)
    try:
        return _parse(parse, reply)
    except (PDDLError, UnusableAnswer) as second:
        raise LLMOutputError(
            f"{prompt.module}: the model's answer was unusable, also after one repair round: "
            f"{_describe(second)}"
        ) from None


def _parse(parse: Callable[[str], T], reply: str) -> T:
    if not reply.strip():
        raise UnusableAnswer("the answer was empty")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a repaired fragment is still a usable one
        try:
            return parse(reply)
        except (PDDLError, UnusableAnswer):
            raise
        except (ValueError, KeyError, TypeError, RecursionError) as exc:
            # Whatever the model wrote, it must not crash the worker.
            raise UnusableAnswer(f"{type(exc).__name__}: {exc}") from None


def _describe(exc: Exception) -> str:
    return " ".join(str(exc).split())[:500]
