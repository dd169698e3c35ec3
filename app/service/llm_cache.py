"""The LLM call cache of the service: answers already stored in ``llm_calls``."""

from __future__ import annotations

from app.db.engine import reading
from app.db.repositories import LLMCalls


class StoredCallCache:
    """Reads the audit trail; writes happen when the step commits its calls."""

    def __init__(self, url: str) -> None:
        self.url = url
        self.fresh: dict[str, str] = {}  # answered in this process, not yet committed

    def get(self, key: str) -> str | None:
        if key in self.fresh:
            return self.fresh[key]
        with reading(self.url) as session:
            return LLMCalls(session).response_for(key)

    def put(self, key: str, response: str) -> None:
        self.fresh[key] = response
