"""Suites: YAML files listing environments, options, backends, seeds and ablations.

A suite expands into runs: every entry under every variant (an ablation setting), each
repeated with seeds ``seed, seed+1, ...``. Options ending in ``_file`` name files the client
reads and sends as text under the name without the suffix (the API accepts no paths);
relative paths resolve against the suite's ``root`` (itself relative to the suite file).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

SHIPPED = Path(__file__).resolve().parent / "suites"


class SuiteError(ValueError):
    """A suite that cannot be used; the message names the file and the field."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Variant(_Strict):
    name: str = Field(min_length=1)
    ablations: dict[str, bool] = Field(default_factory=dict)


class Entry(_Strict):
    name: str = Field(min_length=1)
    env: str = Field(min_length=1)
    options: dict[str, Any] = Field(default_factory=dict)
    proposer: str | None = None
    seed: int = Field(0, ge=0)
    budget: dict[str, float] = Field(default_factory=dict)


class SuiteFile(_Strict):
    name: str = Field(min_length=1)
    description: str = ""
    root: str = "."
    proposer: str = "symbolic"
    budget: dict[str, float] = Field(default_factory=dict)
    repeat: int = Field(1, ge=1)
    variants: list[Variant] = Field(default_factory=lambda: [Variant(name="full")])
    entries: list[Entry] = Field(min_length=1)


@dataclass(frozen=True)
class Run:
    """One job to submit: ``key`` identifies it across an interrupted evaluation."""

    key: str
    entry: str
    variant: str
    env: str
    seed: int
    repeat: int
    request: dict[str, Any]


@dataclass(frozen=True)
class Suite:
    path: Path
    file: SuiteFile
    digest: str  # of the suite file: a state file from another suite is not resumed

    @property
    def name(self) -> str:
        return self.file.name

    def runs(self, repeat: int | None = None) -> list[Run]:
        """Every entry under every variant, ``repeat`` times (the suite's own by default)."""
        count = repeat or self.file.repeat
        return [
            _run(self.file, self.path, entry, variant, r)
            for entry in self.file.entries
            for variant in self.file.variants
            for r in range(count)
        ]


def shipped_names() -> list[str]:
    return sorted(p.stem for p in SHIPPED.glob("*.yaml"))


def locate(name_or_file: str) -> Path:
    """A shipped suite's name (``smoke``) or a path to a YAML file."""
    candidate = Path(name_or_file)
    if candidate.suffix in (".yaml", ".yml", ".json") or candidate.exists():
        if not candidate.is_file():
            raise SuiteError(f"{name_or_file}: no such suite file")
        return candidate
    shipped = SHIPPED / f"{name_or_file}.yaml"
    if shipped.is_file():
        return shipped
    raise SuiteError(
        f"unknown suite {name_or_file!r}: not a file, and not one of the shipped suites "
        f"({', '.join(shipped_names())})"
    )


def load_suite(name_or_file: str) -> Suite:
    path = locate(name_or_file)
    raw = path.read_bytes()
    try:
        data = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise SuiteError(f"{path}: not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise SuiteError(f"{path}: a suite is a mapping with 'name' and 'entries'")
    try:
        file = SuiteFile.model_validate(data)
    except ValidationError as exc:
        problems = "; ".join(
            f"{'.'.join(str(part) for part in e['loc']) or '(top)'}: {e['msg']}"
            for e in exc.errors(include_url=False)
        )
        raise SuiteError(f"{path}: {problems}") from None
    names = [e.name for e in file.entries]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise SuiteError(f"{path}: entries: duplicate names {duplicates}")
    suite = Suite(path, file, hashlib.sha256(raw).hexdigest()[:16])
    suite.runs(1)  # reads every named file now, so a missing one is reported before submitting
    return suite


def _run(file: SuiteFile, path: Path, entry: Entry, variant: Variant, repeat: int) -> Run:
    seed = entry.seed + repeat
    request = {
        "env": {"name": entry.env, "options": _options(entry, path.parent / file.root, path)},
        "proposer": entry.proposer or file.proposer,
        "seed": seed,
        "budget": {**file.budget, **entry.budget},
        "ablations": variant.ablations,
    }
    key = f"{entry.name}/{variant.name}/r{repeat}"
    return Run(key, entry.name, variant.name, entry.env, seed, repeat, request)


def _options(entry: Entry, root: Path, suite_path: Path) -> dict[str, Any]:
    options: dict[str, Any] = {}
    for key, value in entry.options.items():
        if not key.endswith("_file"):
            options[key] = value
            continue
        file = root / str(value)
        try:
            options[key.removesuffix("_file")] = file.read_text(encoding="utf-8")
        except OSError as exc:
            raise SuiteError(
                f"{suite_path}: entry {entry.name!r}, option {key}: cannot read {file} "
                f"({exc.strerror or exc})"
            ) from None
        except UnicodeDecodeError:
            raise SuiteError(
                f"{suite_path}: entry {entry.name!r}, option {key}: {file} is not UTF-8 text"
            ) from None
    return options
