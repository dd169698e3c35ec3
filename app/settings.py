"""The service's one settings class, read from ``PSALMV_*`` environment variables.

Defaults give the embedded mode: a SQLite file and kombu's filesystem broker in the data
directory, so ``psalmv serve`` needs no server. Postgres and Redis are named by URL.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="PSALMV_", extra="ignore")

    data_dir: Path = Path("data")
    database_url: str = ""  # default: sqlite:///<data_dir>/psalmv.db
    broker_url: str = ""  # default: filesystem:// in <data_dir>/broker
    result_backend: str | None = None  # results live in the database; Celery's are unused

    # Budgets a job gets when its request names none, and the limits a request may ask.
    default_max_iterations: int = Field(100, ge=1)
    default_max_steps: int = Field(1000, ge=1)
    default_planner_timeout_s: float = Field(30.0, gt=0)
    default_max_wall_s: float = Field(3600.0, gt=0)
    limit_max_iterations: int = Field(10_000, ge=1)
    limit_max_steps: int = Field(100_000, ge=1)
    limit_planner_timeout_s: float = Field(600.0, gt=0)
    max_request_bytes: int = Field(2_000_000, ge=1024)

    # Every task gets a soft limit (the step is abandoned cleanly) and a hard one (the worker
    # process is killed). A step claimed longer ago than the hard limit is taken over.
    task_soft_time_limit_s: float = Field(300.0, gt=0)
    task_time_limit_s: float = Field(330.0, gt=0)
    # A job that made no progress for this long when a worker starts is resumed by it.
    stale_after_s: float = Field(360.0, gt=0)

    # Fast Downward's translator and search forked by a server per process, not started by
    # the driver (app.planner.forked): the same planner, a quarter of the time per call.
    planner_fork_server: bool = True

    # Modules imported by the API and every worker before work starts, comma-separated: a
    # place to register environments of one's own (``app.envs.register``).
    plugins: str = ""

    # LLM defaults (used by the LLM backends).
    llm_base_url: str = "http://127.0.0.1:8000/v1"
    llm_model: str = "gpt-4o"
    llm_api_key_env: str = "OPENAI_API_KEY"
    llm_temperature: float = 0.0
    llm_max_tokens: int = 2048
    llm_timeout_s: float = 60.0
    # What a job may name: the variables holding API keys, and the servers the workers may
    # call (comma-separated URL prefixes; empty: any, fine on a private machine).
    llm_key_env_names: str = "OPENAI_API_KEY"
    llm_allowed_base_urls: str = ""

    @property
    def llm_key_envs(self) -> list[str]:
        return [n.strip() for n in self.llm_key_env_names.split(",") if n.strip()]

    @property
    def llm_base_urls(self) -> list[str]:
        return [u.strip() for u in self.llm_allowed_base_urls.split(",") if u.strip()]

    @property
    def plugin_modules(self) -> list[str]:
        return [name.strip() for name in self.plugins.split(",") if name.strip()]

    @property
    def resolved_database_url(self) -> str:
        return self.database_url or f"sqlite:///{(self.data_dir / 'psalmv.db').resolve()}"

    @property
    def resolved_broker_url(self) -> str:
        return self.broker_url or "filesystem://"

    @property
    def broker_folder(self) -> Path:
        return (self.data_dir / "broker").resolve()

    @property
    def uses_filesystem_broker(self) -> bool:
        return self.resolved_broker_url.startswith("filesystem://")


@lru_cache(maxsize=1)
def get_settings() -> Settings:
    return Settings()
