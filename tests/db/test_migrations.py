"""The Alembic migrations build, from an empty database, exactly the schema the models
describe, on SQLite and on Postgres; and they go down and up again."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest
from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import inspect

from app.db.engine import dispose_engines, engine_for
from app.db.migrate import alembic_config, upgrade
from app.db.models import Base
from tests.servers import database


@pytest.fixture(params=["sqlite", "postgres"])
def empty_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    with database(request.param, tmp_path) as url:
        yield url
        dispose_engines()


def _differences(url: str) -> list[object]:
    with engine_for(url).connect() as connection:
        return list(compare_metadata(MigrationContext.configure(connection), Base.metadata))


def test_upgrade_from_empty_matches_the_models(empty_url: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        upgrade(empty_url)
    assert _differences(empty_url) == []
    tables = set(inspect(engine_for(empty_url)).get_table_names())
    assert set(Base.metadata.tables) <= tables


def test_downgrade_to_base_and_up_again(empty_url: str) -> None:
    config = alembic_config(empty_url)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        command.upgrade(config, "head")
        command.downgrade(config, "base")
        assert set(inspect(engine_for(empty_url)).get_table_names()) <= {"alembic_version"}
        command.upgrade(config, "head")
    assert _differences(empty_url) == []
