"""Service benchmark: what running a job through the service costs over running it in-process,
and how fast ``GET /api/v1/jobs/{id}`` answers under a bounded local load.

Run by hand (not a test), e.g.

    .venv/bin/python bench/service.py
    .venv/bin/python bench/service.py --setups sqlite --domains blocksworld --load-s 5

Each setup starts docker-compose's topology as local processes (the API, and workers for
default+llm, env and planner): ``sqlite`` uses a SQLite file and the filesystem broker,
``postgres`` a fresh Postgres database and Redis. The same job (p01 of a benchmark domain,
seed 0, symbolic backends) runs in-process as ``psalmv run`` does, then through the
service; the overhead per iteration and per step is the difference of their wall times
over the count. Results go to ``bench/results/service.md``.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import os
import platform
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
# A Redis database of its own: the test suite flushes its database (11) when it starts.
os.environ.setdefault("PSALMV_TEST_REDIS_DB", "12")

import httpx  # noqa: E402

from app.db.migrate import upgrade  # noqa: E402
from app.envs import make_environment  # noqa: E402
from app.induction.runner import induce  # noqa: E402
from app.induction.state import LoopConfig  # noqa: E402
from app.serve import WORKER_GROUPS, start_api, start_workers, stop_workers  # noqa: E402
from app.settings import Settings  # noqa: E402
from tests.servers import postgres_database, redis_broker  # noqa: E402

BENCHMARKS = ROOT / "benchmarks" / "pddl"
OUT = ROOT / "bench" / "results" / "service.md"


def job_options(domain: str) -> dict[str, Any]:
    folder = BENCHMARKS / domain
    return {
        "domain": (folder / "domain.pddl").read_text(),
        "problem": (folder / "p01.pddl").read_text(),
    }


def in_process(domain: str) -> dict[str, Any]:
    env = make_environment("pddl", job_options(domain))
    started = time.perf_counter()
    result = induce(env, LoopConfig(seed=0))
    wall = time.perf_counter() - started
    return {"wall_s": wall, "iterations": result.state.iteration, "summary": result.summary()}


@contextlib.contextmanager
def stack(setup: str, port: int) -> Iterator[str]:
    with contextlib.ExitStack() as stack_:
        folder = Path(stack_.enter_context(tempfile.TemporaryDirectory()))
        if setup == "postgres":
            url = stack_.enter_context(postgres_database())
            broker = stack_.enter_context(redis_broker())
        else:
            url, broker = f"sqlite:///{folder / 'psalmv.db'}", "filesystem://"
        env = {"PSALMV_DATA_DIR": str(folder), "PSALMV_DATABASE_URL": url}
        env["PSALMV_BROKER_URL"] = broker
        settings = Settings(data_dir=folder, database_url=url, broker_url=broker)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            upgrade(url)
        processes: list[subprocess.Popen[bytes]] = [start_api(settings, "127.0.0.1", port, env)]
        processes += start_workers(settings, WORKER_GROUPS, env)
        stack_.callback(stop_workers, processes)
        base = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            with contextlib.suppress(httpx.HTTPError):
                if httpx.get(f"{base}/readyz", timeout=2).status_code == 200:
                    break
            time.sleep(0.2)
        else:
            raise RuntimeError(f"{setup}: the API did not get ready")
        yield base


def through_service(base: str, domain: str) -> dict[str, Any]:
    body = {"env": {"name": "pddl", "options": job_options(domain)}, "seed": 0}
    job = httpx.post(f"{base}/api/v1/jobs", json=body, timeout=30).json()
    while job["status"] in ("queued", "running"):
        time.sleep(0.05)
        job = httpx.get(job["links"]["self"], timeout=10).json()
    created = datetime.fromisoformat(job["created_at"])
    finished = datetime.fromisoformat(job["finished_at"])
    return {"job": job, "wall_s": (finished - created).total_seconds()}


async def load(url: str, concurrency: int, seconds: float) -> dict[str, float]:
    latencies: list[float] = []
    errors = 0
    deadline = time.perf_counter() + seconds

    async def client(http: httpx.AsyncClient) -> None:
        nonlocal errors
        while time.perf_counter() < deadline:
            started = time.perf_counter()
            response = await http.get(url)
            latencies.append(time.perf_counter() - started)
            errors += response.status_code != 200

    limits = httpx.Limits(max_connections=concurrency)
    async with httpx.AsyncClient(timeout=10, limits=limits) as http:
        await asyncio.gather(*(client(http) for _ in range(concurrency)))
    ordered = sorted(latencies)

    def pct(p: float) -> float:
        return ordered[min(len(ordered) - 1, int(p * len(ordered)))] * 1000

    return {
        "requests": len(ordered),
        "rps": len(ordered) / seconds,
        "p50_ms": pct(0.50),
        "p95_ms": pct(0.95),
        "p99_ms": pct(0.99),
        "max_ms": ordered[-1] * 1000,
        "errors": errors,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--setups", default="sqlite,postgres")
    parser.add_argument("--domains", default="blocksworld,gripper,miconic")
    parser.add_argument("--load-s", type=float, default=10.0)
    parser.add_argument("--concurrency", type=int, default=8)
    parser.add_argument("--port", type=int, default=8731)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    domains = args.domains.split(",")
    baseline = {d: in_process(d) for d in domains}
    overhead_rows, load_rows = [], []
    for setup in args.setups.split(","):
        with stack(setup, args.port) as base:
            last_job = ""
            for domain in domains:
                run = through_service(base, domain)
                job, reference = run["job"], baseline[domain]
                same = (
                    job["metrics"]["f1"] == reference["summary"]["f1"]
                    and job["metrics"]["nes"] == reference["summary"]["nes"]
                )
                iterations, steps = job["iteration"], job["steps"]
                extra = run["wall_s"] - reference["wall_s"]
                overhead_rows.append(
                    [
                        setup,
                        domain,
                        iterations,
                        steps,
                        f"{reference['wall_s']:.2f}",
                        f"{run['wall_s']:.2f}",
                        f"{1000 * extra / iterations:.0f}",
                        f"{1000 * extra / steps:.1f}",
                        "yes" if same else "NO",
                    ]
                )
                last_job = job["links"]["self"]
            figures = asyncio.run(load(last_job, args.concurrency, args.load_s))
            load_rows.append(
                [
                    setup,
                    args.concurrency,
                    figures["requests"],
                    f"{figures['rps']:.0f}",
                    f"{figures['p50_ms']:.1f}",
                    f"{figures['p95_ms']:.1f}",
                    f"{figures['p99_ms']:.1f}",
                    f"{figures['max_ms']:.1f}",
                    figures["errors"],
                ]
            )
    write(args, overhead_rows, load_rows)


def table(header: list[str], rows: list[list[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(map(str, row)) + " |" for row in rows]


def write(args: argparse.Namespace, overhead: list[list[Any]], latency: list[list[Any]]) -> None:
    command = "python bench/service.py " + " ".join(sys.argv[1:])
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    lines = [
        "# Service benchmark",
        "",
        f"`{command.strip()}` on {datetime.now(UTC):%Y-%m-%d %H:%M} UTC, {platform.machine()}, "
        f"Python {platform.python_version()}, code at commit {commit}. Each setup runs the "
        "API and three workers (default+llm, env, planner; one pool process each) as local "
        "processes.",
        "",
        "## Orchestration overhead",
        "",
        "The same job (p01, seed 0, symbolic) in-process (`induce`, as `psalmv run`) and "
        "through the service (job created to job finished). Overhead = the difference over "
        "iterations, and over steps (one Celery task each).",
        "",
        *table(
            [
                "setup",
                "domain",
                "iterations",
                "steps",
                "in-process s",
                "service s",
                "overhead ms/iteration",
                "overhead ms/step",
                "same result",
            ],
            overhead,
        ),
        "",
        "## API latency",
        "",
        f"`GET /api/v1/jobs/{{id}}` of a finished job, {args.concurrency} concurrent clients "
        f"(httpx, one process) for {args.load_s:.0f} s, uvicorn with one process.",
        "",
        *table(
            [
                "setup",
                "clients",
                "requests",
                "req/s",
                "p50 ms",
                "p95 ms",
                "p99 ms",
                "max ms",
                "errors",
            ],
            latency,
        ),
        "",
    ]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
