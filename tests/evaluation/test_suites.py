"""Suite files: the shipped ones load and expand as documented; bad ones get errors that
name the file and the field."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.evaluation.suites import SuiteError, load_suite, shipped_names
from tests.conftest import BENCHMARKS


def test_shipped_suites() -> None:
    assert {"smoke", "paper", "ipc"} <= set(shipped_names())


def test_ipc_has_every_benchmark_domain_once() -> None:
    suite = load_suite("ipc")
    folders = sorted(p.name for p in BENCHMARKS.iterdir() if (p / "domain.pddl").is_file())
    assert sorted(e.name for e in suite.file.entries) == folders and len(folders) == 30
    runs = suite.runs()
    assert len(runs) == 30
    blocks = next(r for r in runs if r.entry == "blocksworld")
    options = blocks.request["env"]["options"]
    assert options["domain"] == (BENCHMARKS / "blocksworld" / "domain.pddl").read_text()
    assert options["problem"] == (BENCHMARKS / "blocksworld" / "p01.pddl").read_text()
    assert not any(key.endswith(("_file", "_path")) for key in options)


def test_paper_crosses_entries_with_the_ablations() -> None:
    suite = load_suite("paper")
    variants = {v.name: v.ablations for v in suite.file.variants}
    assert variants["full"] == {}
    assert variants["no-prospection"] == {"prospection": False}
    assert variants["no-error-prediction"] == {"error_prediction": False}
    assert variants["no-problem-check"] == {"problem_check": False}
    runs = suite.runs()
    assert len(runs) == len(suite.file.entries) * len(variants) * suite.file.repeat
    seeds = sorted(r.seed for r in runs if r.entry == "blocksworld" and r.variant == "full")
    assert seeds == [0, 1, 2]
    assert len({r.key for r in runs}) == len(runs)
    assert len(suite.runs(repeat=1)) == len(suite.file.entries) * len(variants)


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "suite.yaml"
    path.write_text(text)
    return path


def test_unknown_suite_lists_the_shipped_ones() -> None:
    with pytest.raises(SuiteError, match=r"unknown suite 'nope'.*smoke"):
        load_suite("nope")


def test_missing_file_names_entry_and_option(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "name: t\nentries:\n  - name: a\n    env: pddl\n    options: {domain_file: none.pddl}\n",
    )
    with pytest.raises(SuiteError, match=r"entry 'a', option domain_file: cannot read .*none"):
        load_suite(str(path))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("name: t\n", r"entries: Field required"),
        ("name: t\nentries: []\n", r"entries: List should have at least 1 item"),
        ("name: t\nrepeat: 0\nentries: [{name: a, env: pddl}]\n", r"repeat: Input should be"),
        ("name: t\ncolour: red\nentries: [{name: a, env: pddl}]\n", r"colour: Extra inputs"),
        ("name: t\nentries: [{name: a, env: pddl}, {name: a, env: pddl}]\n", r"duplicate"),
        ("name: [unclosed\n", r"not valid YAML"),
        ("- a list\n", r"a suite is a mapping"),
    ],
)
def test_bad_suites_name_the_field(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(SuiteError, match=message):
        load_suite(str(write(tmp_path, text)))
