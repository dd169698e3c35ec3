"""Reading what Fast Downward leaves behind: its exit code, its log and its plan files.

Exit codes follow ``driver/returncodes.py`` of the bundled Fast Downward (and
https://www.fast-downward.org/latest/documentation/exit-codes/). A component killed by a
signal makes the driver exit with ``256 - signal``: SIGXCPU (232) is the soft CPU limit,
SIGKILL (247) the hard CPU limit one second later (or the system's OOM killer).
"""

from __future__ import annotations

import re
from pathlib import Path

from app.pddl.model import GroundAction, Plan
from app.planner.result import PlannerStatus

_S = PlannerStatus

EXIT_CODES: dict[int, tuple[PlannerStatus, str]] = {
    0: (_S.SOLVED, "plan found"),
    1: (_S.SOLVED, "plan found; the search then ran out of memory"),
    2: (_S.SOLVED, "plan found; the search then ran out of time"),
    3: (_S.SOLVED, "plan found; the search then ran out of memory and time"),
    10: (_S.UNSOLVABLE, "the translator proved the task unsolvable (goal not reachable)"),
    11: (_S.UNSOLVABLE, "the search proved the task unsolvable"),
    12: (_S.UNSOLVABLE, "no plan found, but the search is incomplete: not proven unsolvable"),
    13: (_S.UNSOLVABLE, "no plan within the cost bound"),
    20: (_S.OUT_OF_MEMORY, "the translator ran out of memory"),
    21: (_S.TIMEOUT, "the translator ran out of time"),
    22: (_S.OUT_OF_MEMORY, "the search ran out of memory"),
    23: (_S.TIMEOUT, "the search ran out of time"),
    24: (_S.OUT_OF_MEMORY, "the search ran out of memory and time"),
    30: (_S.ERROR, "translator critical error"),
    31: (_S.BAD_INPUT, "the translator rejected the input"),
    32: (_S.ERROR, "search critical error"),
    33: (_S.BAD_INPUT, "the search rejected its input or options"),
    34: (_S.UNSUPPORTED, "the search configuration does not support a feature of the task"),
    35: (_S.ERROR, "driver critical error"),
    36: (_S.BAD_INPUT, "the driver rejected its arguments"),
    37: (_S.UNSUPPORTED, "the driver does not support this on this platform"),
    256 - 24: (_S.TIMEOUT, "a component hit the CPU time limit (SIGXCPU)"),
    256 - 9: (_S.TIMEOUT, "a component was killed (SIGKILL: hard CPU limit or OOM killer)"),
}

# the statuses whose message is best taken from the planner's own output
_EXPLAINED_BY_LOG = {_S.BAD_INPUT, _S.UNSUPPORTED, _S.ERROR}

_NOISE = re.compile(
    r"^(INFO |WARNING |Parsing|translate exit code|search exit code|validate exit code"
    r"|Driver aborting|Remove intermediate|Peak memory|Traceback|Usage error occurred"
    r"|Terminating\.|Exit codes:|usage:|\[t=)"
    r"|\[[0-9.]+s CPU, [0-9.]+s wall-clock\]$"
)
_MAX_MESSAGE_LINES = 8


def status_for(exit_code: int) -> tuple[PlannerStatus, str]:
    """The status and a short explanation for a driver exit code."""
    known = EXIT_CODES.get(exit_code)
    if known is not None:
        return known
    if exit_code > 128:
        return _S.ERROR, f"a planner component was killed by signal {256 - exit_code}"
    return _S.ERROR, f"unknown Fast Downward exit code {exit_code}"


def meaningful_lines(text: str) -> list[str]:
    """The lines of a log that say something: no driver chatter, timings or indented context.

    Indented lines are the translator's ``->Parsing`` trail, the search's option-parsing
    trail, Python traceback frames and argparse's usage continuation; the unindented line
    after them is the one that explains.
    """
    lines = []
    for raw in text.splitlines():
        if not raw.strip() or raw[0].isspace():
            continue
        line = raw.rstrip()
        if not _NOISE.search(line):
            lines.append(line)
    return lines


def _before_marker(stdout: str, marker: str) -> str:
    """The part of ``stdout`` before the last line starting with ``marker``."""
    cut = stdout.rfind("\n" + marker)
    return stdout if cut < 0 else stdout[:cut]


def explain(exit_code: int, stdout: str, stderr: str) -> str:
    """The message for a result: the planner's own words where they matter."""
    status, short = status_for(exit_code)
    if status not in _EXPLAINED_BY_LOG:
        return short
    lines = meaningful_lines(stderr)
    if not lines:
        # the translator reports input errors on stdout, just before its exit-code line;
        # the search does so on stdout before "search exit code" when stderr is empty
        marker = "translate exit code" if exit_code in (30, 31) else "search exit code"
        lines = meaningful_lines(_before_marker(stdout, marker))
    if not lines:
        return short
    return "\n".join(lines[-_MAX_MESSAGE_LINES:])


# --------------------------------------------------------------------------- plans

_PLAN_FILE = re.compile(r"^sas_plan(?:\.(\d+))?$")


def find_plan_file(directory: Path) -> Path | None:
    """``sas_plan``, or for anytime configurations the last (best) ``sas_plan.N``."""
    best: tuple[int, Path] | None = None
    for path in directory.iterdir():
        match = _PLAN_FILE.match(path.name)
        if match:
            rank = int(match.group(1)) if match.group(1) else 0
            if best is None or rank > best[0]:
                best = (rank, path)
    return None if best is None else best[1]


def parse_sas_plan(text: str) -> Plan:
    """A plan from Fast Downward's plan file: one ``(name arg ...)`` a line, ``;`` comments."""
    steps = []
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        parts = line[1:-1].lower().split()
        if not (line.startswith("(") and line.endswith(")") and parts):
            raise ValueError(f"plan line {number} is not a ground action: {raw!r}")
        name, *args = parts
        steps.append(GroundAction(name, tuple(args)))
    return Plan(tuple(steps))
