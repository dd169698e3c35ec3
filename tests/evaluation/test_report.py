"""The results files from a known state: per-run rows, mean ± spread per entry and
variant, runs that did not measure anything kept out of the means."""

from __future__ import annotations

import csv
from pathlib import Path

from app.evaluation.report import write_reports
from app.evaluation.state import EvaluationState, RunState
from app.evaluation.suites import load_suite


def test_tables_give_mean_and_spread(tmp_path: Path) -> None:
    suite_file = tmp_path / "suite.yaml"
    suite_file.write_text(
        "name: t\ndescription: two seeds\nrepeat: 3\n"
        "variants: [{name: full}, {name: no-prospection, ablations: {prospection: false}}]\n"
        "entries: [{name: dummy, env: pddl}]\n"
    )
    suite = load_suite(str(suite_file))
    runs = suite.runs()
    state = EvaluationState("t", suite.digest, "http://api")
    measured = {
        "dummy/full/r0": (1.0, True, 0, 10),
        "dummy/full/r1": (0.5, False, 2, 30),
        "dummy/no-prospection/r0": (0.25, True, 1, 40),
        "dummy/no-prospection/r1": (0.75, True, 1, 60),
    }
    for run in runs:
        if run.key in measured:
            f1, goal, nr, nes = measured[run.key]
            metrics = {"f1": f1, "learned_f1": f1 / 2, "goal_reached": goal, "nr": nr, "nes": nes}
            job = {"metrics": metrics}
            state.runs[run.key] = RunState("job-" + run.key, "succeeded", job)
        else:
            state.runs[run.key] = RunState("job-x", "failed", {"metrics": {"nes": 99}}, "boom")
    write_reports(suite, runs, state, tmp_path)

    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert len(rows) == 6
    failed = next(r for r in rows if r["key"] == "dummy/full/r2")
    assert failed["status"] == "failed" and failed["nes"] == "" and failed["error"] == "boom"
    first = next(r for r in rows if r["key"] == "dummy/full/r0")
    assert (first["f1"], first["learned_f1"]) == ("1.0", "0.5")  # the guesses apart

    table = (tmp_path / "results.md").read_text()
    assert "| entry | variant | runs | ended | F1 | SR | NR | NES |" in table
    full = "| dummy | full | 2/3 | 1 failed, 2 succeeded | 75.0 ± 35.4 | 50 ± 71 | 1.0 ± 1.4 |"
    assert full + " 20.0 ± 14.1 |" in table
    assert "| dummy | no-prospection | 2/3 |" in table and "50.0 ± 35.4 | 100 ± 0" in table

    assert "| **all entries**" not in table  # one entry: nothing to pool

    svg = (tmp_path / "results.svg").read_text()
    assert svg.startswith("<svg") and svg.count("<rect") == 4
    assert "dummy / no-prospection" in svg
