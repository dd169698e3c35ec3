"""The six modules' prompt templates (``prompts/<module>.j2``, Jinja2).

A template has a ``system`` and a ``user`` block; rendering gives chat messages. Its hash
(sha256 of the template file) is stored with every call, so a call says which version of
the prompt produced it, and a changed prompt never hits an old cache entry.
"""

from __future__ import annotations

import base64
import hashlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from jinja2 import Environment, FileSystemLoader, StrictUndefined

from app.llm.client import Message

PROMPTS = Path(__file__).resolve().parents[2] / "prompts"
MODULES = (
    "problem_init",
    "goal_generation",
    "trajectory_sampling",
    "problem_check",
    "error_prediction",
    "action_semantics",
)


@dataclass(frozen=True)
class Prompt:
    module: str
    template_hash: str
    messages: tuple[Message, ...]


@lru_cache(maxsize=1)
def _environment() -> Environment:
    return Environment(
        loader=FileSystemLoader(PROMPTS),
        undefined=StrictUndefined,
        keep_trailing_newline=False,
        autoescape=False,  # prompts are plain text, not HTML
    )


@lru_cache(maxsize=16)
def template_hash(module: str) -> str:
    return hashlib.sha256((PROMPTS / f"{module}.j2").read_bytes()).hexdigest()


def render(module: str, image: bytes | None = None, **context: Any) -> Prompt:
    """The module's messages; ``image`` (PNG) goes with the user turn as a data-URL part."""
    template = _environment().get_template(f"{module}.j2")
    variables = template.new_context(context)
    system = "".join(template.blocks["system"](variables)).strip()
    user = "".join(template.blocks["user"](variables)).strip()
    content: str | list[dict[str, Any]] = user
    if image is not None:
        url = "data:image/png;base64," + base64.b64encode(image).decode()
        content = [{"type": "text", "text": user}, {"type": "image_url", "image_url": {"url": url}}]
    messages = ({"role": "system", "content": system}, {"role": "user", "content": content})
    return Prompt(module, template_hash(module), messages)
