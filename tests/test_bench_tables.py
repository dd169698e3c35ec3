"""bench/induction.py --from-csv: tables from rows recorded by earlier sweeps."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEADER = "domain,setting,seed,status,goal,f1,precision,recall,nes,nr,iterations,wall_s\n"


def tables(tmp_path: Path, *csvs: str) -> subprocess.CompletedProcess[str]:
    paths = []
    for i, text in enumerate(csvs):
        path = tmp_path / f"rows{i}.csv"
        path.write_text(text)
        paths.append(str(path))
    command = [sys.executable, str(ROOT / "bench" / "induction.py"), "--mode", "full"]
    return subprocess.run(
        [*command, "--from-csv", *paths, "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_rows_of_two_sweeps_make_one_table_over_their_seeds(tmp_path: Path) -> None:
    seed0 = HEADER + "gripper,full,0,succeeded,True,1.0,1.0,1.0,30,0,16,5.2\n"
    seeds12 = HEADER + (
        "gripper,full,1,succeeded,True,0.5,1.0,0.5,10,0,5,1.0\n"
        "gripper,full,2,exhausted,False,0.0,0.0,0.0,500,2,300,180.0\n"
    )
    result = tables(tmp_path, seeds12, seed0)
    assert result.returncode == 0, result.stderr
    text = (tmp_path / "induction-full.md").read_text()
    assert "seeds 0-2" in text and "rows read from rows0.csv, rows1.csv" in text
    assert "| full | 3 | 0.500 | 2/3 (67%) | 180.0 | 0.67 | 20.0 |" in text
    assert "| gripper | full | 3 | 2/3 | 0.500 (0.000-1.000) | 180.0 (10-500) |" in text
    rows = (tmp_path / "induction-full.csv").read_text().splitlines()
    assert [row.split(",")[2] for row in rows[1:]] == ["0", "1", "2"]


def test_a_run_recorded_twice_is_refused(tmp_path: Path) -> None:
    row = HEADER + "gripper,full,0,succeeded,True,1.0,1.0,1.0,30,0,16,5.2\n"
    result = tables(tmp_path, row, row)
    assert result.returncode == 2
    assert "a run is in the CSV files twice: ('gripper', 'full', 0)" in result.stderr


def test_a_file_that_is_not_such_a_csv_is_named(tmp_path: Path) -> None:
    result = tables(tmp_path, "name,value\nx,1\n")
    assert result.returncode == 2
    assert "rows0.csv: not a CSV this benchmark wrote" in result.stderr
    assert "Traceback" not in result.stderr


def test_learn_mode_learns_on_past_the_goal_and_records_when_it_was_reached(
    tmp_path: Path,
) -> None:
    command = [sys.executable, str(ROOT / "bench" / "induction.py"), "--mode", "learn"]
    options = ["--domains", "visitall", "--max-steps", "40", "--wall", "30", "--workers", "1"]
    result = subprocess.run(
        [*command, *options, "--out", str(tmp_path)], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    with open(tmp_path / "induction-learn.csv", newline="") as handle:
        (values,) = list(csv.DictReader(handle))
    assert values["setting"] == "learning past the goal"
    assert values["goal"] == "True" and values["status"] == "succeeded"
    # The goal came first, then the run went on to the step budget.
    assert int(values["goal_nes"]) < int(values["nes"]) == 40


def test_an_ablation_sweep_turns_off_the_switches_asked_under_the_view_asked() -> None:
    sys.path.insert(0, str(ROOT / "bench"))
    try:
        import induction  # the benchmark script, imported for its job list
    finally:
        sys.path.remove(str(ROOT / "bench"))
    parser_args = [
        "--mode", "ablations", "--masked", "--switches", "problem-check", "--wall", "9",
    ]  # fmt: skip
    args = induction.build_parser().parse_args(parser_args)
    jobs = induction.jobs(args, ["gripper"])
    assert [setting for _, setting, _, _ in jobs] == ["all on", "no problem check"]
    view = {"observability": "masked", "mask_fraction": 0.2, "seed": 0}
    assert all(options == view for _, _, options, _ in jobs)
    assert jobs[1][3]["problem_check"] is False and "problem_check" not in jobs[0][3]
    unknown = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "induction.py"), "--switches", "nope"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert unknown.returncode == 2 and "unknown switch 'nope'" in unknown.stderr
