"""``psalmv eval``: the command's body, so app/cli.py stays a thin wrapper."""

from __future__ import annotations

import signal
import sys
from pathlib import Path
from types import FrameType

from app.evaluation.client import ApiError
from app.evaluation.runner import EvalOptions, evaluate
from app.evaluation.state import StateError
from app.evaluation.suites import SuiteError, load_suite


def run_eval(
    api: str,
    suite_name: str,
    repeat: int | None,
    concurrency: int,
    out: Path | None,
    poll_s: float = 1.0,
    timeout_s: float | None = None,
) -> int:
    """0 when every run ended (whatever its status), 2 for bad input or an unusable API,
    130 when interrupted (Ctrl-C or SIGTERM): the state file is saved, a rerun resumes."""
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        if repeat is not None and repeat < 1:
            raise SuiteError(f"--repeat: at least 1, got {repeat}")
        if concurrency < 1:
            raise SuiteError(f"--concurrency: at least 1, got {concurrency}")
        suite = load_suite(suite_name)
        folder = out or Path("out") / "eval" / suite.name
        state = evaluate(suite, EvalOptions(api, folder, repeat, concurrency, poll_s, timeout_s))
    except (SuiteError, StateError, ApiError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\ninterrupted; run the same command again to resume", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    ended = sum(1 for r in state.runs.values() if r.status != "pending")
    print(f"{ended} runs; results in {folder}/results.md, results.csv, results.svg")
    return 0


def _interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt
