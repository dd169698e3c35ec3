"""The LLM layer's errors; the client translates every transport failure into these.

LLMError
├── LLMUnavailableError   the server could not be reached or kept failing (after retries)
├── LLMResponseError      a reply that is not a chat completion (status, JSON, shape)
└── LLMOutputError        a completion whose content the module cannot use (after repair)
"""

from __future__ import annotations

from app.induction.modules import ModuleError


class LLMError(ModuleError):
    pass


class LLMUnavailableError(LLMError):
    pass


class LLMResponseError(LLMError):
    pass


class LLMOutputError(LLMError):
    pass
