"""TEST DOUBLE of an OpenAI-compatible chat-completions server. No real model can be
reached from this project's machines, so the LLM backends are tested against this local
HTTP server, which answers with scripted replies and records every request body.

``Script`` decides each reply from the request; ready-made ones: ``GroundTruth`` (answers
each PSALM-V module as a perfect model would, from the environment's ground truth: the test
double knows the answers, the learner does not), ``Garbage``, and ``Sequence`` (a fixed
list of replies: statuses, delays, contents, raw bodies)."""

from __future__ import annotations

import json
import re
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from app.pddl.model import Domain, Problem
from app.pddl.parser import parse_problem
from app.pddl.writer import formula, write_action
from app.planner import plan


@dataclass
class Reply:
    content: str | None = ""
    status: int = 200
    delay_s: float = 0.0
    raw: bytes | None = None  # sent as the body instead of a completion
    headers: dict[str, str] = field(default_factory=dict)


Script = Callable[[dict[str, Any]], Reply]


@dataclass
class FakeLLM:
    url: str
    requests: list[dict[str, Any]]
    headers: list[dict[str, str]]


def module_of(body: dict[str, Any]) -> str:
    system = body["messages"][0]["content"]
    match = re.search(r"PSALM-V module: (\w+)", system)
    return match.group(1) if match else ""


def user_text(body: dict[str, Any]) -> str:
    content = body["messages"][1]["content"]
    if isinstance(content, list):
        return "".join(part.get("text", "") for part in content if part.get("type") == "text")
    return str(content)


def block_after(text: str, heading: str) -> str:
    match = re.search(re.escape(heading) + r"\s*```pddl\n(.*?)```", text, re.DOTALL)
    assert match, f"no fenced block after {heading!r}"
    return match.group(1)


def pddl(text: str) -> str:
    return f"Here it is:\n```pddl\n{text}\n```\n"


class GroundTruth:
    """A perfect model, for the loop's success test."""

    def __init__(self, domain: Domain, problem: Problem) -> None:
        self.domain, self.problem = domain, problem

    def __call__(self, body: dict[str, Any]) -> Reply:
        module, text = module_of(body), user_text(body)
        if module == "goal_generation":
            return Reply(pddl(formula(self.problem.goal)))
        if module == "problem_init":
            return Reply(pddl(block_after(text, "Atoms observed true:")))
        if module == "action_semantics":
            return Reply(pddl("\n".join(write_action(a) for a in self.domain.actions)))
        if module == "trajectory_sampling":
            current = parse_problem(block_after(text, "Problem (its init is the current state):"))
            result = plan(self.domain, current, timeout_s=30)
            steps = result.plan.steps if result.plan else ()
            return Reply(pddl("\n".join(map(str, steps))))
        if module == "problem_check":
            return Reply('{"correct": true}')
        if module == "error_prediction":
            return Reply('{"kind": "unexplained", "unsatisfied": [], "explanation": "double"}')
        return Reply("unknown module", status=400)


class Garbage:
    def __call__(self, body: dict[str, Any]) -> Reply:
        return Reply("I am sorry, I cannot help with planning today.")


class Sequence:
    """Replies in order; the last one repeats."""

    def __init__(self, *replies: Reply) -> None:
        self.replies = list(replies)

    def __call__(self, body: dict[str, Any]) -> Reply:
        return self.replies.pop(0) if len(self.replies) > 1 else self.replies[0]


def completion(content: str | None, model: str) -> dict[str, Any]:
    return {
        "id": "chatcmpl-test-double",
        "object": "chat.completion",
        "model": model,
        "choices": [
            {
                "index": 0,
                "message": {"role": "assistant", "content": content},
                "finish_reason": "stop",
            }
        ],
        "usage": {"prompt_tokens": 100, "completion_tokens": 20, "total_tokens": 120},
    }


@contextmanager
def serve(script: Script) -> Iterator[FakeLLM]:
    requests: list[dict[str, Any]] = []
    headers: list[dict[str, str]] = []
    lock = threading.Lock()

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args: Any) -> None:  # quiet
            pass

        def do_POST(self) -> None:
            length = int(self.headers.get("content-length", 0))
            body = json.loads(self.rfile.read(length))
            with lock:
                requests.append(body)
                headers.append(dict(self.headers))
                reply = script(body)
            if self.path.rstrip("/") != "/v1/chat/completions":
                reply = Reply(status=404, raw=b'{"error": {"message": "no such route"}}')
            if reply.delay_s:
                time.sleep(reply.delay_s)
            payload = reply.raw
            if payload is None:
                data = completion(reply.content, body.get("model", ""))
                if reply.status >= 400:
                    data = {"error": {"message": reply.content or "scripted error"}}
                payload = json.dumps(data).encode()
            try:
                self.send_response(reply.status)
                self.send_header("content-type", "application/json")
                self.send_header("content-length", str(len(payload)))
                for key, value in reply.headers.items():
                    self.send_header(key, value)
                self.end_headers()
                self.wfile.write(payload)
            except (BrokenPipeError, ConnectionResetError):
                pass  # the client gave up (a timeout test)

    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield FakeLLM(f"http://127.0.0.1:{server.server_address[1]}/v1", requests, headers)
    finally:
        server.shutdown()
        server.server_close()
