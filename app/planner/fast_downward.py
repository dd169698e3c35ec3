"""Running Fast Downward on PDDL text, one subprocess in its own temporary directory per call.

The planner is the driver script of the ``up-fast-downward`` wheel, found through the import
system (the package itself is never imported: that would pull in unified-planning) and run
with this interpreter. Fast Downward writes ``output.sas`` and ``sas_plan`` into its working
directory, so each call gets a fresh :class:`tempfile.TemporaryDirectory`, removed afterwards.

Time is limited twice. ``--overall-time-limit`` makes Fast Downward stop itself gracefully
(exit 21 or 23); it counts CPU seconds and only whole ones, and a limit under 2 s leaves the
translator 0 s (it is killed at once), so it is ``max(2, ceil(timeout_s))``. A wall-clock
timeout of ``timeout_s + 1 s`` on the subprocess is the safety net for a loaded machine or a
hung process: it kills the whole process group (driver, translator, search).

Unless switched off (``PSALMV_PLANNER_FORK_SERVER=false``), the translator and the search
run through a per-process server that forks them (:mod:`app.planner.forked`): the same
programs with the same options, limits and exit codes, without the two interpreter starts
of the driver (about 0.2 s of a 0.25 s call). Portfolios always run through the driver.

An input answered definitely before (a plan, or unsolvable) is answered again from the
process's :mod:`app.planner.cache` without a subprocess.
"""

from __future__ import annotations

import contextlib
import functools
import importlib.util
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from app.planner.cache import PLANNER_CACHE, PlannerCache, input_key
from app.planner.fd_output import explain, find_plan_file, parse_sas_plan, status_for
from app.planner.forked import ServerUnavailable, server_for
from app.planner.result import PlannerResult, PlannerStatus, PlannerUnavailableError
from app.settings import get_settings

DEFAULT_SEARCH = "lama-first"
WALL_CLOCK_GRACE_S = 1.0
MIN_FD_TIME_LIMIT_S = 2


@dataclass(frozen=True)
class FastDownward:
    """Where the bundled planner lives."""

    root: Path  # .../up_fast_downward/downward

    @property
    def driver(self) -> Path:
        return self.root / "fast-downward.py"

    @property
    def search_binary(self) -> Path:
        return self.root / "builds" / "release" / "bin" / "downward"


@functools.cache
def locate() -> FastDownward:
    """The bundled Fast Downward; :class:`PlannerUnavailableError` when it is missing."""
    spec = importlib.util.find_spec("up_fast_downward")
    locations = list(spec.submodule_search_locations or []) if spec else []
    if not locations:
        raise PlannerUnavailableError(
            "Fast Downward not found: install the 'up-fast-downward' package"
        )
    fd = FastDownward(Path(locations[0]) / "downward")
    for needed in (fd.driver, fd.search_binary):
        if not needed.is_file():
            raise PlannerUnavailableError(f"Fast Downward is incomplete: {needed} is missing")
    return fd


@functools.cache
def known_aliases() -> frozenset[str]:
    """The driver's configuration aliases and portfolio names (``driver/aliases.py``)."""
    driver_dir = locate().root / "driver"
    text = (driver_dir / "aliases.py").read_text(encoding="utf-8")
    aliases = set(re.findall(r'^ALIASES\["([^"]+)"\]', text, flags=re.MULTILINE))
    return frozenset(aliases | portfolios())


@functools.cache
def portfolios() -> frozenset[str]:
    """The names of the driver's portfolios (several searches in turn, run by the driver)."""
    folder = locate().root / "driver" / "portfolios"
    if not folder.is_dir():
        return frozenset()
    return frozenset(p.stem.replace("_", "-") for p in folder.glob("*.py"))


def search_arguments(search: str) -> tuple[list[str], list[str]]:
    """Driver options and component options for an alias name or a search string.

    A name without parentheses must be a known alias; anything else is a search string.
    Raises ``ValueError`` for an unknown alias.
    """
    search = search.strip()
    if "(" not in search:
        if search not in known_aliases():
            known = ", ".join(sorted(known_aliases()))
            raise ValueError(f"unknown Fast Downward alias {search!r}; known: {known}")
        return ["--alias", search], []
    return [], ["--search", search]


def fd_time_limit(timeout_s: float) -> int:
    return max(MIN_FD_TIME_LIMIT_S, math.ceil(timeout_s))


def run_fast_downward(
    domain_text: str,
    problem_text: str,
    *,
    timeout_s: float = 30.0,
    search: str = DEFAULT_SEARCH,
    memory_limit_mb: int | None = None,
    cache: PlannerCache | None = PLANNER_CACHE,
) -> PlannerResult:
    """Plan for PDDL text with Fast Downward; every planner outcome is a :class:`PlannerResult`.

    ``search`` is an alias (``lama-first``, ``seq-sat-lama-2011``, a portfolio name) or a
    search string (``lazy_greedy([ff()])``, ``astar(lmcut())``). An unknown alias is a
    ``bad_input`` result. Only a missing installation raises (:class:`PlannerUnavailableError`).
    A definite outcome (a plan, or unsolvable) for the same input is answered from
    ``cache`` (see :mod:`app.planner.cache`; None: always run the planner).
    """
    if timeout_s <= 0:
        return PlannerResult(PlannerStatus.TIMEOUT, message="no time left for a planner call")
    key = input_key(domain_text, problem_text, search, fd_time_limit(timeout_s), memory_limit_mb)
    remembered = cache.get(key) if cache is not None else None
    if remembered is not None:
        return remembered
    result = _run(domain_text, problem_text, timeout_s, search, memory_limit_mb)
    if cache is not None:
        cache.put(key, result)
    return result


def _run(
    domain_text: str,
    problem_text: str,
    timeout_s: float,
    search: str,
    memory_limit_mb: int | None,
) -> PlannerResult:
    started = time.monotonic()
    try:
        driver_options, component_options = search_arguments(search)
    except ValueError as exc:
        return PlannerResult(PlannerStatus.BAD_INPUT, message=str(exc))
    fd = locate()
    limits = ["--overall-time-limit", f"{fd_time_limit(timeout_s)}s"]
    if memory_limit_mb is not None:
        limits += ["--overall-memory-limit", f"{int(memory_limit_mb)}M"]
    command = [
        sys.executable,
        str(fd.driver),
        *limits,
        *driver_options,
        "domain.pddl",
        "problem.pddl",
        *component_options,
    ]
    with tempfile.TemporaryDirectory(prefix="psalmv-fd-") as tmp:
        workdir = Path(tmp)
        (workdir / "domain.pddl").write_text(domain_text, encoding="utf-8")
        (workdir / "problem.pddl").write_text(problem_text, encoding="utf-8")
        wall_timeout_s = timeout_s + WALL_CLOCK_GRACE_S
        ran, exit_code = _run_forked(
            fd, workdir, driver_options, component_options, timeout_s, memory_limit_mb,
            wall_timeout_s,
        )  # fmt: skip
        if not ran:
            exit_code = run_in_process_group(command, workdir, wall_timeout_s)
        elapsed = time.monotonic() - started
        if exit_code is None:
            return PlannerResult(
                PlannerStatus.TIMEOUT,
                time_s=elapsed,
                message=f"killed after {timeout_s + WALL_CLOCK_GRACE_S:.1f}s wall-clock",
            )
        return _read_outcome(workdir, exit_code, elapsed)


def _run_forked(
    fd: FastDownward,
    workdir: Path,
    driver_options: list[str],
    component_options: list[str],
    timeout_s: float,
    memory_limit_mb: int | None,
    wall_timeout_s: float,
) -> tuple[bool, int | None]:
    """The call through this process's translate server (see :mod:`app.planner.forked`),
    with the options of :func:`search_arguments`: whether it ran, and the driver's exit
    code (None on a wall-clock timeout). It does not run for a portfolio, nor when the
    server is busy, unavailable or switched off."""
    alias = driver_options[1] if driver_options else None  # ["--alias", name]
    if not get_settings().planner_fork_server or alias in portfolios():
        return False, None
    options = component_options or None
    try:
        return True, server_for(fd.root).try_run(
            workdir,
            alias=alias,
            search=options,
            time_limit_s=fd_time_limit(timeout_s),
            memory_limit_mb=memory_limit_mb,
            wall_timeout_s=wall_timeout_s,
        )
    except ServerUnavailable:
        return False, None


def _read_outcome(workdir: Path, exit_code: int, elapsed: float) -> PlannerResult:
    stdout = _read_log(workdir / "stdout.log")
    stderr = _read_log(workdir / "stderr.log")
    status, _ = status_for(exit_code)
    message = explain(exit_code, stdout, stderr)
    if status is not PlannerStatus.SOLVED:
        return PlannerResult(status, time_s=elapsed, message=message, exit_code=exit_code)
    plan_file = find_plan_file(workdir)
    if plan_file is None:
        return PlannerResult(
            PlannerStatus.ERROR,
            time_s=elapsed,
            message="Fast Downward reported a plan but wrote no plan file",
            exit_code=exit_code,
        )
    try:
        plan = parse_sas_plan(plan_file.read_text(encoding="utf-8", errors="replace"))
    except ValueError as exc:
        return PlannerResult(
            PlannerStatus.ERROR, time_s=elapsed, message=str(exc), exit_code=exit_code
        )
    return PlannerResult(status, plan=plan, time_s=elapsed, message=message, exit_code=exit_code)


def _read_log(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""


def run_in_process_group(command: list[str], workdir: Path, wall_timeout_s: float) -> int | None:
    """Run ``command`` in ``workdir`` in a new session, logs to ``stdout.log``/``stderr.log``.

    Returns the exit code, or ``None`` when the wall-clock timeout expired and the whole
    process group was killed. A process that cannot be started is a
    :class:`PlannerUnavailableError`.
    """
    # Output goes through pipes and communicate(), which wakes the moment the process
    # exits; Popen.wait(timeout) would poll with sleeps of up to 50 ms on every call.
    try:
        process = subprocess.Popen(
            command,
            cwd=workdir,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )
    except OSError as exc:
        raise PlannerUnavailableError(f"cannot start Fast Downward: {exc}") from exc
    try:
        out, err = process.communicate(timeout=wall_timeout_s)
    except subprocess.TimeoutExpired:
        _kill_group(process.pid)
        out, err = process.communicate()
        _write_logs(workdir, out, err)
        return None
    finally:
        if process.poll() is None:  # interrupted (e.g. KeyboardInterrupt): leave nothing
            _kill_group(process.pid)
            process.wait()
    _write_logs(workdir, out, err)
    return process.returncode


def _write_logs(workdir: Path, out: bytes, err: bytes) -> None:
    (workdir / "stdout.log").write_bytes(out)
    (workdir / "stderr.log").write_bytes(err)


def _kill_group(pgid: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(pgid, signal.SIGKILL)
