"""Environment benchmark: the paper's robot BlocksWorld tasks with the symbolic backends
(perfect perception: the observation is the true state), against the paper's figures.

    .venv/bin/python bench/envs.py [--seeds 10] [--failure-rate 0.1]

Rows: tasks 1-3 at seed 0 with no mishaps, then each task over N seeds with mishaps
(``failure_rate``; hard evidence off, since a mishap can contradict a true precondition),
each once with resets and once reset-free (``reset_free``: no resets, the problem file rebuilt
from the current observation, a step-wise check), each run capped at 300 steps and
``--wall`` seconds.
Results go to ``bench/results/envs.md``.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys
import warnings
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.envs import make_environment  # noqa: E402
from app.induction.runner import induce  # noqa: E402
from app.induction.state import LoopConfig  # noqa: E402


def run(
    task: int, seed: int, failure_rate: float, wall_s: float = 120.0, reset_free: bool = False
) -> dict[str, Any]:
    options = {"task": task, "seed": seed, "failure_rate": failure_rate, "reset_free": reset_free}
    env = make_environment("blocksworld", options)
    config = LoopConfig(
        seed=seed, hard_evidence=failure_rate == 0, max_wall_s=wall_s, max_steps=300
    )
    summary = induce(env, config).summary()
    return {
        "task": task,
        "seed": seed,
        "failure_rate": failure_rate,
        "reset_free": reset_free,
        "status": summary["status"],
        "f1": summary["f1"],
        "gc": summary["measures"]["gc"],
        "nes": summary["nes"],
        "nr": summary["nr"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--failure-rate", type=float, default=0.1)
    parser.add_argument("--wall", type=float, default=120.0, help="seconds per run at most")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    groups = {}
    for free in (False, True):
        groups[free] = (
            [run(task, 0, 0.0, args.wall, free) for task in (1, 2, 3)],
            [
                run(t, s, args.failure_rate, args.wall, free)
                for t in (1, 2, 3)
                for s in range(args.seeds)
            ],
        )
    write(args, groups)


def mean(rows: list[dict[str, Any]], key: str) -> float:
    return statistics.fmean(float(r[key] or 0.0) for r in rows)


def write(
    args: argparse.Namespace,
    groups: dict[bool, tuple[list[dict[str, Any]], list[dict[str, Any]]]],
) -> None:
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    lines = [
        "# Environment benchmark: robot BlocksWorld (symbolic backends, perfect perception)",
        "",
        f"`python bench/envs.py {' '.join(sys.argv[1:])}` on {datetime.now(UTC):%Y-%m-%d %H:%M} "
        f"UTC, {platform.machine()}, Python {platform.python_version()}, commit {commit}.",
        "",
        "| setting | runs | mean F1 | mean GC | mean NES | mean NR | paper (GPT-4o) | target |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for free, (clean, noisy) in groups.items():
        mode = "reset-free" if free else "with resets"
        lines += [
            f"| tasks 1-3, no mishaps, {mode} | {len(clean)} | {100 * mean(clean, 'f1'):.1f} | "
            f"{100 * mean(clean, 'gc'):.1f} | {mean(clean, 'nes'):.1f} | "
            f"{mean(clean, 'nr'):.1f} | F1 100, GC 66.7, NES 9.3 | F1 100, GC 100, NES <= 9.3 |",
            f"| tasks 1-3, failure_rate {args.failure_rate}, {args.seeds} seeds, {mode} | "
            f"{len(noisy)} | {100 * mean(noisy, 'f1'):.1f} | {100 * mean(noisy, 'gc'):.1f} | "
            f"{mean(noisy, 'nes'):.1f} | {mean(noisy, 'nr'):.1f} | | F1 100, GC >= 90 |",
        ]
    lines += [
        "",
        "| task | seed | failure_rate | reset-free | status | F1 | GC | NES | NR |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for clean, noisy in groups.values():
        for r in clean + noisy:
            lines.append(
                f"| {r['task']} | {r['seed']} | {r['failure_rate']} | {r['reset_free']} | "
                f"{r['status']} | {100 * (r['f1'] or 0):.1f} | {100 * r['gc']:.0f} | "
                f"{r['nes']} | {r['nr']} |"
            )
    out = ROOT / "bench" / "results" / "envs.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines[:10]))


if __name__ == "__main__":
    main()
