"""``psalmv serve``: the API in this process and Celery workers as child processes.

The workers mirror docker-compose.yml's topology: one for the default and llm queues, one
for env, one for planner. They stop when the server stops.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from app.settings import Settings

WORKER_GROUPS: tuple[tuple[str, str], ...] = (
    ("default", "default,llm"),
    ("env", "env"),
    ("planner", "planner"),
)


def worker_command(name: str, queues: str, concurrency: int = 1) -> list[str]:
    return [
        sys.executable,
        "-m",
        "celery",
        "-A",
        "workers.celery_app",
        "worker",
        "--queues",
        queues,
        "--hostname",
        f"{name}@%h",
        "--concurrency",
        str(concurrency),
        "--loglevel",
        "INFO",
        "--without-mingle",
        "--without-gossip",
    ]


def start_workers(
    settings: Settings,
    groups: Sequence[tuple[str, str]] = WORKER_GROUPS,
    env: dict[str, str] | None = None,
) -> list[subprocess.Popen[bytes]]:
    logs = settings.data_dir / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    environment = {**os.environ, **(env or {})}
    workers = []
    for name, queues in groups:
        with (logs / f"worker-{name}.log").open("ab") as log:  # the child keeps its copy
            workers.append(
                subprocess.Popen(
                    worker_command(name, queues),
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    env=environment,
                    cwd=Path(__file__).resolve().parents[1],
                    start_new_session=True,  # its own process group: stopped as one
                    preexec_fn=_die_with_parent,
                )
            )
    return workers


def _die_with_parent() -> None:
    """In the child, before exec: Linux sends it SIGTERM when the server process dies, even
    by SIGKILL, so no worker outlives ``psalmv serve``."""
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, signal.SIGTERM)


def stop_workers(workers: Sequence[subprocess.Popen[bytes]], timeout_s: float = 15.0) -> None:
    for worker in workers:
        if worker.poll() is None:
            os.killpg(worker.pid, signal.SIGTERM)
    for worker in workers:
        try:
            worker.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(worker.pid, signal.SIGKILL)
            worker.wait()


def run_service(
    host: str,
    port: int,
    *,
    start_embedded_workers: bool = True,
    demo: dict[str, Any] | None = None,
) -> int:
    """Migrate the database, start the workers, serve until interrupted; 0 on a clean stop."""
    import uvicorn

    from app.api.main import create_app
    from app.db.migrate import upgrade
    from app.settings import get_settings

    settings = get_settings()
    upgrade(settings.resolved_database_url)
    workers = start_workers(settings) if start_embedded_workers else []
    base = f"http://{host}:{port}"
    print(f"PSALM-V API on {base}  (database {settings.resolved_database_url})", flush=True)
    if workers:
        print(f"workers: {len(workers)} processes; logs in {settings.data_dir / 'logs'}")
    if demo is not None:
        threading.Thread(target=_submit_demo, args=(base, demo), daemon=True).start()
    # uvicorn re-raises SIGTERM once it has shut down; as an exception it lets the workers
    # be stopped below instead of killing this process first.
    signal.signal(signal.SIGTERM, _terminate)
    try:
        uvicorn.run(create_app(settings), host=host, port=port, log_level="warning")
    finally:
        stop_workers(workers)
    return 0


def _terminate(signum: int, _frame: object) -> None:
    raise SystemExit(0)


def _submit_demo(base: str, request: dict[str, Any]) -> None:
    import httpx

    for _ in range(100):
        try:
            httpx.get(f"{base}/healthz", timeout=1).raise_for_status()
            break
        except httpx.HTTPError:
            time.sleep(0.1)
    try:
        response = httpx.post(f"{base}/api/v1/jobs", json=request, timeout=30)
        response.raise_for_status()
    except httpx.HTTPError as exc:
        print(f"demo job not submitted: {exc}", flush=True)
        return
    job = response.json()
    print(f"demo job submitted: {job['links']['self']}", flush=True)


def start_api(
    settings: Settings, host: str, port: int, env: dict[str, str] | None = None
) -> subprocess.Popen[bytes]:
    """The API alone (``psalmv serve --no-workers``) as a child process, logging to the
    data dir: how the tests and benchmarks run docker-compose's topology locally."""
    logs = settings.data_dir / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    with (logs / "api.log").open("ab") as log:
        return subprocess.Popen(
            [
                sys.executable,
                "-m",
                "app",
                "serve",
                "--host",
                host,
                "--port",
                str(port),
                "--no-workers",
            ],
            env={**os.environ, **(env or {})},
            cwd=Path(__file__).resolve().parents[1],
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
