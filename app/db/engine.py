"""Engines and sessions. The caller owns the transaction: ``with transaction(url) as s``
to write, ``with reading(url) as s`` to only read.

SQLite is set up for several processes (API and workers) writing one file: WAL journal, a
busy timeout instead of immediate "database is locked" errors, and foreign keys on. Writing
transactions take the write lock when they begin; reading ones do not, so under WAL readers
never wait for writers or for each other.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.orm import Session, sessionmaker

_ENGINES: dict[tuple[str, bool], Engine] = {}


def engine_for(url: str, *, read_only: bool = False) -> Engine:
    """One engine per URL and process, and one more for reading sessions."""
    key = (url, read_only)
    if key not in _ENGINES:
        _ENGINES[key] = _create(url, read_only)
    return _ENGINES[key]


def _create(url: str, read_only: bool) -> Engine:
    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite":
        if parsed.database and parsed.database != ":memory:":
            Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(url, connect_args={"timeout": 30})
        event.listen(engine, "connect", _sqlite_pragmas)
        # pysqlite's own BEGIN handling defers locks until the first write, so a reader that
        # later writes can deadlock; writers issue BEGIN IMMEDIATE (SQLAlchemy's recipe).
        begin = "BEGIN" if read_only else "BEGIN IMMEDIATE"
        event.listen(engine, "begin", lambda conn: conn.exec_driver_sql(begin))
        return engine
    if parsed.drivername == "postgresql":
        url = parsed.set(drivername="postgresql+psycopg").render_as_string(hide_password=False)
    if read_only and parsed.get_backend_name() == "postgresql":
        # One snapshot for the whole read (READ COMMITTED would take one per statement).
        return create_engine(
            url,
            pool_pre_ping=True,
            isolation_level="REPEATABLE READ",
            execution_options={"postgresql_readonly": True},
        )
    return create_engine(url, pool_pre_ping=True)


def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
    dbapi_connection.isolation_level = None  # let the "begin" listener issue BEGIN
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.execute("PRAGMA busy_timeout=30000")
    cursor.close()


@lru_cache(maxsize=16)
def _sessions(url: str, read_only: bool) -> sessionmaker[Session]:
    return sessionmaker(engine_for(url, read_only=read_only), expire_on_commit=False)


@contextmanager
def transaction(url: str) -> Iterator[Session]:
    """One unit of work: committed when the block ends, rolled back if it raises."""
    with _sessions(url, False).begin() as session:
        yield session


@contextmanager
def reading(url: str) -> Iterator[Session]:
    """A transaction that only reads (one consistent snapshot); never commits anything.
    Closing the session ends it (and leaves the rows read usable, unlike a rollback)."""
    with _sessions(url, True)() as session:
        yield session


def dispose_engines() -> None:
    """Forget pooled connections (after a fork, or at the end of a test)."""
    for engine in _ENGINES.values():
        engine.dispose()
    _ENGINES.clear()
    _sessions.cache_clear()
