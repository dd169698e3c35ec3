"""``psalmv eval`` as a user runs it: a real ``psalmv serve`` (API, Celery workers), the
command as a process, results files; an interrupted evaluation resumes without
resubmitting what it already submitted; bad input gets a message, not a traceback."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.conftest import BENCHMARKS
from tests.live_service import ROOT, live_service

SUITE = """\
name: tiny
description: blocksworld twice
root: {root}
budget: {{max_iterations: 40, max_steps: 400, planner_timeout_s: 10}}
repeat: 2
entries:
  - name: blocksworld
    env: pddl
    options:
      domain_file: blocksworld/domain.pddl
      problem_file: blocksworld/p01.pddl
"""


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    with live_service(tmp_path_factory.mktemp("eval-service")) as base:
        yield base


@pytest.fixture
def suite_file(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(SUITE.format(root=BENCHMARKS))
    return path


def psalmv_eval(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "app", "eval", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )


def job_ids(base: str) -> set[str]:
    items = httpx.get(f"{base}/api/v1/jobs", params={"limit": 200}, timeout=10).json()["items"]
    return {str(job["id"]) for job in items}


def test_eval_runs_a_suite_and_resumes(service: str, suite_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "results"
    before = job_ids(service)
    args = ("--api", service, "--suite", str(suite_file), "--out", str(out), "--poll", "0.3")
    done = psalmv_eval(*args, "--concurrency", "2")
    assert done.returncode == 0, done.stderr
    assert "2/2" in done.stderr and "2 runs; results in" in done.stdout

    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [r["key"] for r in rows] == ["blocksworld/full/r0", "blocksworld/full/r1"]
    assert [r["seed"] for r in rows] == ["0", "1"]
    assert all(r["status"] == "succeeded" and float(r["f1"]) > 0.5 for r in rows)
    new = job_ids(service) - before
    assert {r["job_id"] for r in rows} == new and len(new) == 2
    table = (out / "results.md").read_text()
    assert "| blocksworld | full | 2/2 | 2 succeeded |" in table
    assert (out / "results.svg").read_text().startswith("<svg")

    again = psalmv_eval(*args)
    assert again.returncode == 0, again.stderr
    assert "resuming: 2 of 2 runs already finished" in again.stderr
    assert job_ids(service) - before == new, "nothing resubmitted"


def test_interrupted_eval_resumes_its_jobs(service: str, suite_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "results"
    before = job_ids(service)
    args = ["--api", service, "--suite", str(suite_file), "--out", str(out), "--poll", "0.3"]
    first = subprocess.Popen(
        [sys.executable, "-m", "app", "eval", *args, "--concurrency", "1"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    state = out / "state.json"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if state.exists() and any(
            run["job_id"] for run in json.loads(state.read_text())["runs"].values()
        ):
            break
        time.sleep(0.1)
    first.send_signal(signal.SIGTERM)  # as Ctrl-C; SIGINT is ignored under `cmd &` shells
    _, stderr = first.communicate(timeout=30)
    assert first.returncode == 130 and "run the same command again to resume" in stderr
    assert "Traceback" not in stderr
    submitted = job_ids(service) - before
    assert len(submitted) == 1

    second = psalmv_eval(*args, "--concurrency", "2")
    assert second.returncode == 0, second.stderr
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert all(r["status"] == "succeeded" for r in rows)
    final = job_ids(service) - before
    assert len(final) == 2 and submitted <= final, "the first job was polled, not resubmitted"


def test_bad_input_is_a_message(service: str, tmp_path: Path) -> None:
    unknown = psalmv_eval("--api", service, "--suite", "nope", "--out", str(tmp_path))
    assert unknown.returncode == 2 and "unknown suite 'nope'" in unknown.stderr
    down = psalmv_eval("--api", "http://127.0.0.1:9", "--suite", "smoke", "--out", str(tmp_path))
    assert down.returncode == 2 and "ConnectError" in down.stderr
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("name: w\nentries: [{name: x, env: no-such-env}]\n")
    refused = psalmv_eval("--api", service, "--suite", str(wrong), "--out", str(tmp_path / "w"))
    assert refused.returncode == 0, refused.stderr
    assert "unknown environment 'no-such-env'" in refused.stderr
    row = next(csv.DictReader((tmp_path / "w" / "results.csv").open()))
    assert row["status"] == "rejected" and "no-such-env" in row["error"]
    for result in (unknown, down, refused):
        assert "Traceback" not in result.stderr
