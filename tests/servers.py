"""Real database and broker servers for the tests: a fresh SQLite file or a fresh Postgres
database per test, and a Redis database. Outside CI an unreachable server skips its tests
with the reason; under CI (CI=true) it fails them."""

from __future__ import annotations

import os
import socket
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

POSTGRES_ADMIN = os.environ.get("PSALMV_TEST_POSTGRES", "postgresql://postgres@127.0.0.1:5432/test")
REDIS_HOST, REDIS_PORT = "127.0.0.1", 6379
REDIS_DB = int(os.environ.get("PSALMV_TEST_REDIS_DB", "11"))


def _reachable(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=1):
            return True
    except OSError:
        return False


def require(host: str, port: int, what: str) -> None:
    if _reachable(host, port):
        return
    message = f"{what} not reachable on {host}:{port}"
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(message + " (under CI the servers must be up: .ci/run starts them)")
    pytest.skip(message)


@contextmanager
def postgres_database() -> Iterator[str]:
    """A new, empty database on the local Postgres; dropped afterwards."""
    require("127.0.0.1", 5432, "PostgreSQL")
    import psycopg

    name = f"psalmv_test_{uuid.uuid4().hex[:12]}"
    admin = POSTGRES_ADMIN.replace("postgresql://", "postgresql://", 1)
    with psycopg.connect(admin, autocommit=True) as connection:
        connection.execute(f'CREATE DATABASE "{name}"')
    base = admin.rsplit("/", 1)[0]
    try:
        yield f"{base}/{name}"
    finally:
        from app.db.engine import dispose_engines

        dispose_engines()
        with psycopg.connect(admin, autocommit=True) as connection:
            connection.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def sqlite_database(folder: Path) -> str:
    return f"sqlite:///{folder / 'psalmv.db'}"


@contextmanager
def redis_broker() -> Iterator[str]:
    """A Redis database of its own for the test's queues, emptied before and after."""
    require(REDIS_HOST, REDIS_PORT, "Redis")
    import redis

    client = redis.Redis(REDIS_HOST, REDIS_PORT, db=REDIS_DB)
    client.flushdb()
    try:
        yield f"redis://{REDIS_HOST}:{REDIS_PORT}/{REDIS_DB}"
    finally:
        client.flushdb()
        client.close()


@contextmanager
def database(kind: str, folder: Path) -> Iterator[str]:
    if kind == "postgres":
        with postgres_database() as url:
            yield url
    else:
        yield sqlite_database(folder)
