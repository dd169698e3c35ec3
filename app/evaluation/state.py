"""The evaluation's state file (``state.json`` in --out): which run became which job and
how it ended, so that an interrupted evaluation resumes instead of resubmitting."""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

STATE_FILE = "state.json"


class StateError(ValueError):
    pass


@dataclass
class RunState:
    job_id: str | None = None
    status: str = "pending"  # pending | submitted | a job status | rejected
    job: dict[str, Any] = field(default_factory=dict)  # the job as last read, once terminal
    error: str = ""


@dataclass
class EvaluationState:
    suite: str
    digest: str
    api: str
    runs: dict[str, RunState] = field(default_factory=dict)

    @classmethod
    def open(cls, folder: Path, suite: str, digest: str, api: str) -> EvaluationState:
        path = folder / STATE_FILE
        if not path.exists():
            return cls(suite, digest, api)
        try:
            data = json.loads(path.read_text())
            runs = {key: RunState(**value) for key, value in data["runs"].items()}
            state = cls(data["suite"], data["digest"], data["api"], runs)
        except (ValueError, KeyError, TypeError) as exc:
            raise StateError(f"{path}: not a state file of psalmv eval ({exc})") from None
        if state.suite != suite or state.digest != digest:
            raise StateError(
                f"{path} belongs to suite {state.suite!r} ({state.digest}), not {suite!r} "
                f"({digest}); use another --out, or delete it to start over"
            )
        state.api = api
        return state

    def save(self, folder: Path) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / STATE_FILE
        temporary = path.with_suffix(".tmp")
        payload = {
            "suite": self.suite,
            "digest": self.digest,
            "api": self.api,
            "runs": {key: asdict(run) for key, run in self.runs.items()},
        }
        temporary.write_text(json.dumps(payload, indent=1, sort_keys=True))
        os.replace(temporary, path)  # a reader never sees half a file
