"""Shared fixtures: where the benchmark domains live; a fresh planner cache per test."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# A copy of ../shared/benchmarks/pddl lives in the repository so a clean clone can test.
BENCHMARKS = Path(
    os.environ.get("PSALMV_BENCHMARKS", Path(__file__).resolve().parents[1] / "benchmarks" / "pddl")
)


def benchmark_domains() -> list[Path]:
    """Every benchmark domain folder (the top-level files, not strict/ copies)."""
    return sorted(p for p in BENCHMARKS.iterdir() if (p / "domain.pddl").exists())


def benchmark_problems() -> list[tuple[Path, Path]]:
    return [(d / "domain.pddl", p) for d in benchmark_domains() for p in sorted(d.glob("p*.pddl"))]


@pytest.fixture(scope="session")
def benchmarks() -> Path:
    if not BENCHMARKS.is_dir():
        pytest.fail(f"benchmarks not found at {BENCHMARKS}; set PSALMV_BENCHMARKS")
    return BENCHMARKS


@pytest.fixture(autouse=True)
def fresh_planner_cache() -> None:
    """Each test plans afresh: the planner cache lives as long as the process, and a test
    that reads a planner run's time or exit code must not get an earlier test's answer."""
    from app.planner.cache import PLANNER_CACHE

    PLANNER_CACHE.clear()
