"""``psalmv serve`` as ``make run`` starts it: API and embedded workers on SQLite and the
filesystem broker, a demo job whose URL it prints, and no worker left behind after it."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from tests.conftest import BENCHMARKS
from tests.service.test_celery_end_to_end import free_port

ROOT = Path(__file__).resolve().parents[2]


def _children(pid: int) -> list[int]:
    """Direct children of ``pid`` (the workers), from /proc."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


def _gone(pids: list[int], timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if not any(Path(f"/proc/{pid}").exists() for pid in pids):
            return True
        time.sleep(0.2)
    return False


def _serve(tmp_path: Path, port: int, demo: str) -> subprocess.Popen[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("PSALMV_")}
    env["PSALMV_DATA_DIR"] = str(tmp_path)
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "app",
            "serve",
            "--port",
            str(port),
            "--demo",
            demo,
        ],
        env=env,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _demo_url(server: subprocess.Popen[str]) -> str:
    assert server.stdout is not None
    deadline = time.monotonic() + 60
    lines = []
    while time.monotonic() < deadline:
        line = server.stdout.readline()
        lines.append(line)
        match = re.search(r"demo job submitted: (\S+)", line)
        if match:
            return match.group(1)
    pytest.fail("no demo job URL printed:\n" + "".join(lines))


@pytest.mark.parametrize(
    ("stop", "demo"),
    [
        (signal.SIGTERM, "blocksworld"),  # what make run submits: the robot task 1
        (signal.SIGKILL, str(BENCHMARKS / "blocksworld")),
    ],
)
def test_serve_runs_the_demo_job_and_takes_its_workers_along(
    tmp_path: Path, stop: signal.Signals, demo: str
) -> None:
    port = free_port()
    server = _serve(tmp_path, port, demo)
    try:
        url = _demo_url(server)
        workers = _children(server.pid)
        assert len(workers) == 3, "one worker per queue group"
        deadline = time.monotonic() + 120
        while (job := httpx.get(url, timeout=10).json())["status"] in ("queued", "running"):
            assert time.monotonic() < deadline, job
            time.sleep(0.2)
        assert job["status"] == "succeeded" and job["metrics"]["f1"] == 1.0
        assert (tmp_path / "psalmv.db").exists() and (tmp_path / "broker").is_dir()
        detail = httpx.get(f"{url}/iterations/1", timeout=10).json()
        images = [o["image"] for o in detail["observations"] if o["image"]]
        if demo == "blocksworld":  # it renders every observation; the pddl env renders none
            assert images, detail["observations"]
            picture = httpx.get(images[0], timeout=10)
            assert picture.headers["content-type"] == "image/png"
            assert picture.content.startswith(b"\x89PNG")
            assert job["result"]["measures"] == {"gc": 1.0}
        else:
            assert not images
    finally:
        server.send_signal(stop)
        server.wait(30)
    assert _gone(workers, 30), f"workers outlived the server ({stop.name})"
