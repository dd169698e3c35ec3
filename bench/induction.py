"""Induction benchmark: the symbolic PSALM-V loop on p01 of every benchmark domain.

Run by hand (not a test), e.g.

    .venv/bin/python bench/induction.py --mode full
    .venv/bin/python bench/induction.py --mode masked --mask 0.2
    .venv/bin/python bench/induction.py --mode ablations --domains blocksworld,gripper
    .venv/bin/python bench/induction.py --mode ablations --masked --switches problem_check
    .venv/bin/python bench/induction.py --mode full --seeds 3   # loop seeds 0, 1, 2
    .venv/bin/python bench/induction.py --mode learn   # full, learning on past the goal

A run's course is chaotic: one explorer choice changes every later state, so one seed can
gain or lose a domain's goal by chance. ``--seeds N`` runs every job under N loop seeds
(and, masked, N mask seeds) and adds a table per domain over them.

Each run is its own process (two at a time by default); results go to
``bench/results/induction-<mode>.md`` and ``.csv`` with the command that made them.
"""

from __future__ import annotations

import argparse
import csv
import platform
import statistics
import sys
import time
import warnings
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BENCHMARKS = ROOT / "benchmarks" / "pddl"
ABLATIONS = ("prospection", "error_prediction", "problem_check", "hard_evidence", "persistence")
Job = tuple[str, str, dict[str, Any], dict[str, Any]]
FIELDS = (
    "domain",
    "setting",
    "seed",
    "status",
    "goal",
    "f1",
    "precision",
    "recall",
    "nes",
    "nr",
    "iterations",
    "wall_s",
    "goal_nes",
    "learned_f1",
    "guessed",
)


def run_one(job: Job) -> dict[str, Any]:
    """One induction in a fresh process; errors are results, not crashes."""
    domain, setting, env_options, config_changes = job
    seed = config_changes["seed"]
    warnings.simplefilter("ignore")
    from app.envs.pddl_env import PddlEnvironment
    from app.induction.runner import induce
    from app.induction.state import LoopConfig

    folder = BENCHMARKS / domain
    started = time.monotonic()
    try:
        env = PddlEnvironment.from_text(
            (folder / "domain.pddl").read_text(), (folder / "p01.pddl").read_text(), **env_options
        )
        summary = induce(env, replace(LoopConfig(), **config_changes)).summary()
    except Exception as exc:  # report, keep going with the other domains
        return {
            "domain": domain,
            "setting": setting,
            "seed": seed,
            "status": f"error: {exc}"[:80],
            "goal": False,
            "f1": 0.0,
            "precision": 0.0,
            "recall": 0.0,
            "nes": 0,
            "nr": 0,
            "iterations": 0,
            "wall_s": round(time.monotonic() - started, 1),
            "goal_nes": None,
            "learned_f1": 0.0,
            "guessed": 0,
        }
    return {
        "domain": domain,
        "setting": setting,
        "seed": seed,
        "status": summary["status"],
        "goal": summary["goal_reached"],
        "f1": summary["f1"] or 0.0,
        "precision": summary["precision"] or 0.0,
        "recall": summary["recall"] or 0.0,
        "nes": summary["nes"],
        "nr": summary["nr"],
        "iterations": summary["iterations"],
        "wall_s": round(summary["wall_s"], 1),
        "goal_nes": summary["goal_nes"],
        # The F1 above scores guesses at the actions never seen to work (guess.py); this
        # one scores only what was learned, and ``guessed`` counts the guessed actions.
        "learned_f1": summary["learned_f1"] or 0.0,
        "guessed": len(summary["guessed"]),
    }


def jobs(args: argparse.Namespace, domains: list[str]) -> list[Job]:
    out: list[Job] = []
    for seed in range(args.seed, args.seed + args.seeds):
        base = {
            "max_wall_s": args.wall,
            "max_steps": args.max_steps,
            "max_iterations": args.max_iterations,
            "seed": seed,
        }
        masked = {"observability": "masked", "mask_fraction": args.mask, "seed": seed}
        if args.mode == "full":
            out += [(d, "full", {}, base) for d in domains]
        elif args.mode == "learn":
            # The paper stops at the goal; this asks what the same budget learns in all.
            learn = {**base, "explore_after_goal": True}
            out += [(d, "learning past the goal", {}, learn) for d in domains]
        elif args.mode == "masked":
            out += [(d, f"masked {args.mask:.0%}", masked, base) for d in domains]
        else:
            # Under --masked the switches that act only on what was hidden (the problem
            # check, persistence) act at all.
            view = masked if args.masked else {}
            for d in domains:
                out.append((d, "all on", view, base))
                out += [
                    (d, f"no {a.replace('_', ' ')}", view, {**base, a: False})
                    for a in args.switches
                ]
    return out


def table(rows: list[dict[str, Any]]) -> list[str]:
    lines = ["| " + " | ".join(FIELDS) + " |", "|" + "---|" * len(FIELDS)]
    for r in rows:
        cells = [
            "-"
            if r[f] is None
            else f"{r[f]:.3f}"
            if isinstance(r[f], float) and f != "wall_s"
            else str(r[f])
            for f in FIELDS
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def summary_lines(rows: list[dict[str, Any]]) -> list[str]:
    """Per setting, over all its runs (every domain, every seed)."""
    lines = [
        "| setting | runs | mean F1 | goal reached | mean NES | mean NR | mean NES to the goal "
        "| mean F1 of the learned actions alone |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for setting in dict.fromkeys(r["setting"] for r in rows):
        group = [r for r in rows if r["setting"] == setting]
        lines.append(
            f"| {setting} | {len(group)} | {statistics.mean(r['f1'] for r in group):.3f} | "
            f"{sum(r['goal'] for r in group)}/{len(group)} "
            f"({sum(r['goal'] for r in group) / len(group):.0%}) | "
            f"{statistics.mean(r['nes'] for r in group):.1f} | "
            f"{statistics.mean(r['nr'] for r in group):.2f} | {goal_nes_text(group)} | "
            f"{statistics.mean(r['learned_f1'] for r in group):.3f} |"
        )
    return lines


def goal_nes_text(group: list[dict[str, Any]]) -> str:
    """Mean NES when the goal was first reached, over the runs that reached it."""
    reached = [r["goal_nes"] for r in group if r["goal_nes"] is not None]
    return f"{statistics.mean(reached):.1f}" if reached else "-"


def per_domain_lines(rows: list[dict[str, Any]]) -> list[str]:
    """Per domain and setting, over the seeds: goals reached, F1 and NES as mean (min-max)."""
    lines = [
        "| domain | setting | seeds | goal reached | F1 mean (min-max) | NES mean (min-max) |",
        "|---|---|---|---|---|---|",
    ]
    for domain, setting in dict.fromkeys((r["domain"], r["setting"]) for r in rows):
        group = [r for r in rows if (r["domain"], r["setting"]) == (domain, setting)]
        f1s, nes = [r["f1"] for r in group], [r["nes"] for r in group]
        lines.append(
            f"| {domain} | {setting} | {len(group)} | {sum(r['goal'] for r in group)}"
            f"/{len(group)} | {statistics.mean(f1s):.3f} ({min(f1s):.3f}-{max(f1s):.3f}) | "
            f"{statistics.mean(nes):.1f} ({min(nes)}-{max(nes)}) |"
        )
    return lines


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", choices=("full", "learn", "masked", "ablations"), default="full")
    parser.add_argument("--mask", type=float, default=0.2)
    parser.add_argument("--domains", default="", help="comma-separated; default: all")
    parser.add_argument("--wall", type=float, default=120.0, help="wall budget per run, s")
    parser.add_argument("--max-steps", type=int, default=1000)
    parser.add_argument("--max-iterations", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0, help="the first seed")
    parser.add_argument("--seeds", type=int, default=1, help="how many seeds, from --seed")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--switches",
        type=lambda text: tuple(a.strip().replace("-", "_") for a in text.split(",")),
        default=ABLATIONS,
        help=f"--mode ablations: the switches turned off in turn (default: {','.join(ABLATIONS)})",
    )
    parser.add_argument(
        "--masked", action="store_true", help="--mode ablations under the --mask observability"
    )
    parser.add_argument("--out", type=Path, default=ROOT / "bench" / "results")
    parser.add_argument(
        "--from-csv",
        type=Path,
        nargs="+",
        metavar="CSV",
        help="run nothing: write the tables of --mode from rows these runs recorded "
        "(seeds swept at different times, say)",
    )
    return parser


def main() -> None:
    parser = build_parser()
    args = parser.parse_args()
    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    unknown = [a for a in args.switches if a not in ABLATIONS]
    if unknown:
        parser.error(f"unknown switch {unknown[0]!r}; known: {', '.join(ABLATIONS)}")
    if args.from_csv:
        write_tables(args, recorded_rows(args.from_csv, parser), started=None)
        return
    domains = [d.strip() for d in args.domains.split(",") if d.strip()] or sorted(
        p.name for p in BENCHMARKS.iterdir() if (p / "p01.pddl").exists()
    )
    todo = jobs(args, domains)
    started = time.monotonic()
    with ProcessPoolExecutor(args.workers, max_tasks_per_child=1) as pool:
        rows = []
        for row in pool.map(run_one, todo):
            print(" ".join(f"{k}={row[k]}" for k in FIELDS), flush=True)
            rows.append(row)
    write_tables(args, rows, started)


def write_tables(
    args: argparse.Namespace, rows: list[dict[str, Any]], started: float | None
) -> None:
    """The mode's .csv and .md; ``started`` None when the rows were read, not run."""
    args.out.mkdir(parents=True, exist_ok=True)
    name = f"{args.mode}-masked" if args.mode == "ablations" and args.masked else args.mode
    stem = args.out / f"induction-{name}"
    with open(f"{stem}.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    command = "python bench/induction.py " + " ".join(sys.argv[1:])
    text = [
        f"# Induction benchmark: {name}",
        "",
        f"`{command}` on {datetime.now(UTC):%Y-%m-%d %H:%M} UTC, {platform.machine()}, "
        f"Python {platform.python_version()}; symbolic backends, p01 of each domain, "
        f"{seeds_text(rows)}, budget per run: {args.wall:.0f} s wall, {args.max_steps} steps, "
        f"{args.max_iterations} iterations; "
        + (
            f"{time.monotonic() - started:.0f} s in all with {args.workers} workers."
            if started is not None
            else "rows read from " + ", ".join(p.name for p in args.from_csv) + "."
        ),
        "",
        *summary_lines(rows),
        "",
        *([*per_domain_lines(rows), ""] if len({r["seed"] for r in rows}) > 1 else []),
        *table(rows),
        "",
    ]
    Path(f"{stem}.md").write_text("\n".join(text))
    print("\n".join(summary_lines(rows)))


def recorded_rows(paths: list[Path], parser: argparse.ArgumentParser) -> list[dict[str, Any]]:
    """Rows of earlier runs' CSV files, typed as ``run_one`` returns them, by seed."""
    rows: list[dict[str, Any]] = []
    for path in paths:
        try:
            with open(path, newline="") as handle:
                for raw in csv.DictReader(handle):
                    rows.append(
                        {
                            **raw,
                            "seed": int(raw["seed"]),
                            "goal": raw["goal"] == "True",
                            **{f: float(raw[f]) for f in ("f1", "precision", "recall", "wall_s")},
                            **{f: int(raw[f]) for f in ("nes", "nr", "iterations")},
                            # Rows from before guessing: every action there was learned.
                            "learned_f1": float(raw.get("learned_f1") or raw["f1"]),
                            "guessed": int(raw.get("guessed") or 0),
                            # Rows from before the column: those runs stopped at the goal.
                            "goal_nes": int(raw["goal_nes"])
                            if raw.get("goal_nes")
                            else int(raw["nes"])
                            if raw["goal"] == "True"
                            else None,
                        }
                    )
        except (OSError, KeyError, ValueError) as exc:
            parser.error(f"{path}: not a CSV this benchmark wrote ({exc})")
    if not rows:
        parser.error("the CSV files hold no rows")
    runs = Counter((r["domain"], r["setting"], r["seed"]) for r in rows)
    twice = sorted(run for run, n in runs.items() if n > 1)
    if twice:
        parser.error(f"a run is in the CSV files twice: {twice[0]} (and {len(twice) - 1} more)")
    return sorted(rows, key=lambda r: (r["seed"], r["domain"], r["setting"]))


def seeds_text(rows: list[dict[str, Any]]) -> str:
    seeds = sorted({r["seed"] for r in rows})
    if len(seeds) == 1:
        return f"seed {seeds[0]}"
    if seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"seeds {seeds[0]}-{seeds[-1]}"
    return "seeds " + ", ".join(map(str, seeds))


if __name__ == "__main__":
    main()
