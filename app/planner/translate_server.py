"""A process that runs Fast Downward's translator and search as the driver would, without
starting a Python interpreter per call: it imports the translator once and forks a child
for each task (a fresh copy of the translator's module state, as a new process has).

Run as a script by :mod:`app.planner.forked` (standard library only: it must not import the
service), with the bundled Fast Downward's root (``.../downward``) as its argument. One
request per line on stdin, one reply per line on stdout, both JSON:

    {"dir": "/tmp/psalmv-fd-x", "alias": "lama-first" | null, "search": [...] | null,
     "time_limit_s": 30, "memory_limit_bytes": null}
    {"exit_code": 11}

``dir`` holds ``domain.pddl`` and ``problem.pddl``; the translator and the search write
``output.sas``, ``sas_plan``, ``stdout.log`` and ``stderr.log`` there. The exit code is the
driver's for the same call (``driver/main.py``, ``driver/run_components.py``): the
translator's code unless it is 0 (1, an uncaught crash, becomes 30), then the search's; a
component killed by signal s gives 256 - s. Time limits are CPU seconds, set with
``RLIMIT_CPU`` as the driver sets them (soft limit, hard limit one second later); the
search gets what the translator left. Wall-clock limits are the caller's: it kills this
process's group. End of input ends the process.
"""

from __future__ import annotations

import json
import os
import resource
import runpy
import sys
import traceback
from pathlib import Path
from typing import Any

TRANSLATE_CRITICAL_ERROR = 30


def _limit(time_limit_s: int | None, memory_limit_bytes: int | None) -> None:
    if time_limit_s is not None:
        resource.setrlimit(resource.RLIMIT_CPU, (time_limit_s, time_limit_s + 1))
    if memory_limit_bytes is not None:
        resource.setrlimit(resource.RLIMIT_AS, (memory_limit_bytes, memory_limit_bytes))


def _redirect(stdout: int, stderr: int, stdin: int | None = None) -> None:
    os.dup2(stdout, 1)
    os.dup2(stderr, 2)
    if stdin is not None:
        os.dup2(stdin, 0)


def _translate_child(time_limit_s: int | None, memory_limit_bytes: int | None) -> None:
    """In the forked child: ``python -m fast_downward.translate domain.pddl problem.pddl
    --sas-file output.sas``, its modules already imported. Never returns."""
    code = 0
    try:
        _limit(time_limit_s, memory_limit_bytes)
        sys.argv = ["translate", "domain.pddl", "problem.pddl", "--sas-file", "output.sas"]
        runpy.run_module("fast_downward.translate", run_name="__main__", alter_sys=True)
    except SystemExit as exc:  # as the interpreter ends on it: sys.exit("why") prints why
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        if exc.code is not None and not isinstance(exc.code, int):
            print(exc.code, file=sys.stderr)
    except BaseException:  # an uncaught exception ends an interpreter with 1
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def _wait(pid: int) -> tuple[int, float]:
    """The child's exit code as subprocess reports it (-signal when killed) and its CPU."""
    _, status, usage = os.wait4(pid, 0)
    cpu = usage.ru_utime + usage.ru_stime
    if os.WIFSIGNALED(status):
        return -os.WTERMSIG(status), cpu
    return os.WEXITSTATUS(status), cpu


def _driver_code(code: int) -> int:
    return 256 + code if code < 0 else code  # sys.exit(-s) exits with 256 - s


def _search_options(request: dict[str, Any], aliases: Any) -> list[str]:
    alias = request.get("alias")
    if alias is not None:
        return [x.replace(" ", "").replace("\n", "") for x in aliases.ALIASES[alias]]
    return list(request["search"])


def _handle(request: dict[str, Any], search_binary: str, aliases: Any) -> int:
    workdir = request["dir"]
    time_limit = request.get("time_limit_s")
    memory = request.get("memory_limit_bytes")
    options = _search_options(request, aliases)
    os.chdir(workdir)
    out = os.open("stdout.log", os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    err = os.open("stderr.log", os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    try:
        pid = os.fork()
        if pid == 0:
            # Not the request pipe: the translator reads files only, and must take nothing.
            _redirect(out, err, os.open(os.devnull, os.O_RDONLY))
            _translate_child(time_limit, memory)
        code, cpu = _wait(pid)
        if code != 0:
            return TRANSLATE_CRITICAL_ERROR if code == 1 else _driver_code(code)
        remaining = None if time_limit is None else int(max(0.0, time_limit - cpu) + 0.001)
        sas = os.open("output.sas", os.O_RDONLY)
        pid = os.fork()
        if pid == 0:
            try:
                _redirect(out, err, sas)
                _limit(remaining, memory)
                os.execv(
                    search_binary, [search_binary, *options, "--internal-plan-file", "sas_plan"]
                )
            finally:
                os._exit(127)
        os.close(sas)
        code, _ = _wait(pid)
        return _driver_code(code)
    finally:
        os.close(out)
        os.close(err)


def main() -> None:
    root = Path(sys.argv[1])
    # Not this script's folder, whose fast_downward.py would hide the translator's package.
    here = Path(__file__).resolve().parent
    sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != here]
    sys.path.insert(0, str(root / "builds" / "release" / "bin"))
    sys.path.insert(0, str(root))
    # The translator's modules, imported once here so that each forked child has them.
    # (Not its __main__, which runpy runs afresh in each child.)
    import fast_downward.translate.main  # type: ignore[import-untyped]
    import fast_downward.translate.options  # type: ignore[import-untyped]  # noqa: F401
    from driver import aliases  # type: ignore[import-not-found]  # the driver's own table

    search_binary = str(root / "builds" / "release" / "bin" / "downward")
    for line in sys.stdin:
        request = json.loads(line)
        try:
            reply: dict[str, object] = {"exit_code": _handle(request, search_binary, aliases)}
        except Exception as exc:  # a reply for every request: the caller waits for one
            reply = {"error": f"{type(exc).__name__}: {exc}"}
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
