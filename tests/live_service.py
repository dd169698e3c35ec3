"""``psalmv serve`` (API and embedded Celery workers, SQLite, filesystem broker) as a child
process on a free port, for tests that need the whole service over real HTTP."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx
import pytest

from tests.service.test_celery_end_to_end import free_port

ROOT = Path(__file__).resolve().parents[1]
TERMINAL = frozenset({"succeeded", "exhausted", "failed", "cancelled"})


@contextmanager
def live_service(data_dir: Path, plugins: str = "") -> Iterator[str]:
    """The service's base URL once it is ready; stopped (with its workers) afterwards."""
    port = free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("PSALMV_")}
    env["PSALMV_DATA_DIR"] = str(data_dir)
    if plugins:
        env["PSALMV_PLUGINS"] = plugins
    data_dir.mkdir(parents=True, exist_ok=True)
    log = (data_dir / "serve.log").open("wb")
    server = subprocess.Popen(
        [sys.executable, "-m", "app", "serve", "--port", str(port)],
        env=env,
        cwd=ROOT,
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        _wait_ready(base, server, data_dir)
        yield base
    finally:
        if server.poll() is None:
            os.killpg(server.pid, signal.SIGTERM)
            try:
                server.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(server.pid, signal.SIGKILL)
                server.wait()
        log.close()


def _wait_ready(base: str, server: subprocess.Popen[bytes], data_dir: Path) -> None:
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        if server.poll() is not None:
            pytest.fail("psalmv serve exited:\n" + (data_dir / "serve.log").read_text()[-3000:])
        try:
            if httpx.get(f"{base}/readyz", timeout=2).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.3)
    pytest.fail("psalmv serve not ready in 90 s:\n" + (data_dir / "serve.log").read_text()[-3000:])


def wait_for(base: str, job_id: str, timeout_s: float = 240.0) -> dict[str, object]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        job: dict[str, object] = httpx.get(f"{base}/api/v1/jobs/{job_id}", timeout=10).json()
        if job["status"] in TERMINAL:
            return job
        time.sleep(0.3)
    pytest.fail(f"job {job_id} did not finish in {timeout_s} s")
