"""The client of :mod:`app.planner.translate_server`: one server per process, started on
first use, that runs a planner call as the driver would in about a quarter of the time.

A call through the driver starts two Python interpreters (the driver, then the translator)
and imports the translator each time: about 0.2 s of a 0.25 s call on a household task,
whose translation takes 0.05 s and search 0.005 s. The server has the translator imported
and forks it per call, so those 0.2 s are paid once.

The server is a plain subprocess in its own session. A call that overruns its wall-clock
limit kills the server's process group (the server, the translator or search it forked)
and the next call starts a new server. A server that cannot start or answer is reported
as :class:`ServerUnavailable`, and the caller runs the driver instead. One call at a time
per server: a second thread that finds it busy is told so at once (:class:`ServerBusy`)
and runs the driver, as does a child process that inherited
the server from its parent (a Celery prefork worker): its pid is not the owner's.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import os
import select
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Mapping
from pathlib import Path

SERVER_SCRIPT = Path(__file__).with_name("translate_server.py")


class ServerUnavailable(RuntimeError):
    """The server could not be started or gave no usable answer."""


class ServerBusy(ServerUnavailable):
    """The server is running another thread's call."""


class ForkServer:
    """One translate server for this process."""

    def __init__(self, downward_root: Path) -> None:
        self.root = downward_root
        self._lock = threading.Lock()
        self._process: subprocess.Popen[bytes] | None = None
        self._owner = 0

    def try_run(
        self,
        workdir: Path,
        *,
        alias: str | None,
        search: list[str] | None,
        time_limit_s: int,
        memory_limit_mb: int | None,
        wall_timeout_s: float,
    ) -> int | None:
        """The driver's exit code for this call, or ``None`` when the wall-clock limit
        expired (the server was killed). Raises :class:`ServerBusy` when another thread's
        call is running, :class:`ServerUnavailable` when the server fails."""
        if not self._lock.acquire(blocking=False):
            raise ServerBusy("the planner server is running another call")
        try:
            request = {
                "dir": str(workdir),
                "alias": alias,
                "search": search,
                "time_limit_s": time_limit_s,
                "memory_limit_bytes": None
                if memory_limit_mb is None
                else int(memory_limit_mb) * 1024 * 1024,
            }
            return self._call(request, wall_timeout_s)
        finally:
            self._lock.release()

    def _call(self, request: Mapping[str, object], wall_timeout_s: float) -> int | None:
        process = self._server()
        assert process.stdin is not None and process.stdout is not None
        try:
            process.stdin.write((json.dumps(request) + "\n").encode("utf-8"))
            process.stdin.flush()
        except OSError as exc:
            self.stop()
            raise ServerUnavailable(f"the planner server did not take the task: {exc}") from exc
        try:
            line = self._read_line(process, wall_timeout_s)
        except BaseException:
            # Interrupted while the task runs (a Celery soft time limit, ^C): its reply
            # would be read as the next call's, so the server goes with it.
            self.stop()
            raise
        if line is None:
            self.stop()
            return None
        if not line:
            self.stop()
            raise ServerUnavailable("the planner server exited without an answer")
        reply = json.loads(line)
        if "exit_code" not in reply:
            raise ServerUnavailable(f"the planner server failed: {reply.get('error')}")
        return int(reply["exit_code"])

    @staticmethod
    def _read_line(process: subprocess.Popen[bytes], timeout_s: float) -> bytes | None:
        """One reply line; None when the time is up; b"" when the server is gone."""
        assert process.stdout is not None
        fd = process.stdout.fileno()
        poller = select.poll()  # not select.select: it fails on descriptors over 1023
        poller.register(fd, select.POLLIN | select.POLLHUP)
        deadline = time.monotonic() + timeout_s
        chunks: list[bytes] = []
        while True:
            left = deadline - time.monotonic()
            if left <= 0 or not poller.poll(left * 1000):
                return None
            chunk = os.read(fd, 65536)
            if not chunk:
                return b""
            chunks.append(chunk)
            if chunk.endswith(b"\n"):
                return b"".join(chunks)

    def _server(self) -> subprocess.Popen[bytes]:
        if self._process is not None and self._owner == os.getpid():
            if self._process.poll() is None:
                return self._process
            self.stop()
        if self._process is not None and self._owner != os.getpid():
            self._process = None  # the parent's server: not ours to use or to stop
        try:
            self._process = subprocess.Popen(
                [sys.executable, str(SERVER_SCRIPT), str(self.root)],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                start_new_session=True,
            )
        except OSError as exc:
            raise ServerUnavailable(f"cannot start the planner server: {exc}") from exc
        self._owner = os.getpid()
        return self._process

    def stop(self) -> None:
        """Kill the server and whatever it forked; the next call starts a new one."""
        process, self._process = self._process, None
        if process is None or self._owner != os.getpid():
            return
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(process.pid, signal.SIGKILL)
        with contextlib.suppress(OSError):
            process.wait(timeout=5)
        for stream in (process.stdin, process.stdout):
            with contextlib.suppress(OSError):
                if stream is not None:
                    stream.close()


_SERVERS: dict[Path, ForkServer] = {}
_SERVERS_LOCK = threading.Lock()


def server_for(downward_root: Path) -> ForkServer:
    with _SERVERS_LOCK:
        server = _SERVERS.get(downward_root)
        if server is None:
            server = _SERVERS[downward_root] = ForkServer(downward_root)
        return server


@atexit.register
def _stop_all() -> None:
    for server in list(_SERVERS.values()):
        server.stop()
