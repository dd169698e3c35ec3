"""Definite planner outcomes remembered per process, keyed by the exact planner input.

The learner asks Fast Downward the same question again and again: the believed domain
changes only when a new transition teaches something, and the state it plans from repeats
(a household run of 150 steps made 194 calls on 85 distinct inputs; each call costs a
translator start, about 0.25 s). Fast Downward is deterministic, so an input answered once
is answered alike again: a plan found, or the goal proven unsolvable. Outcomes that depend
on the machine rather than the input (a time or memory limit, a crash) are never kept.

The key is the whole input: domain and problem text, the search, the memory limit and,
for a search other than the default greedy one, the time limit (an anytime search such as
``seq-sat-lama-2011`` improves its plan with more time). Bounded, least recently used
first out.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from dataclasses import replace

from app.planner.result import PlannerResult, PlannerStatus

DEFINITE = frozenset({PlannerStatus.SOLVED, PlannerStatus.UNSOLVABLE})
LIMIT_FREE_SEARCHES = frozenset({"lama-first"})  # one plan, whatever the time it is given
MAX_ENTRIES = 512


def input_key(
    domain_text: str,
    problem_text: str,
    search: str,
    time_limit_s: int,
    memory_limit_mb: int | None,
) -> str:
    limit = "" if search in LIMIT_FREE_SEARCHES else str(time_limit_s)
    digest = hashlib.sha256()
    for part in (domain_text, problem_text, search, limit, str(memory_limit_mb)):
        digest.update(part.encode("utf-8"))
        digest.update(b"\0")
    return digest.hexdigest()


class PlannerCache:
    def __init__(self, max_entries: int = MAX_ENTRIES) -> None:
        self.max_entries = max_entries
        self._entries: OrderedDict[str, PlannerResult] = OrderedDict()
        self._lock = threading.Lock()  # a worker may plan from several threads
        self.hits = 0
        self.misses = 0

    def get(self, key: str) -> PlannerResult | None:
        """The remembered outcome, as if just computed: no time spent, marked cached."""
        with self._lock:
            found = self._entries.get(key)
            if found is None:
                self.misses += 1
                return None
            self._entries.move_to_end(key)
            self.hits += 1
        return replace(found, time_s=0.0, cached=True)

    def put(self, key: str, result: PlannerResult) -> None:
        if result.status not in DEFINITE:
            return
        with self._lock:
            self._entries[key] = result
            self._entries.move_to_end(key)
            while len(self._entries) > self.max_entries:
                self._entries.popitem(last=False)

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()
            self.hits = self.misses = 0

    def __len__(self) -> int:
        return len(self._entries)


PLANNER_CACHE = PlannerCache()
