"""Environment benchmark: ``household`` (ALFRED-style homes, partially observed) with the
symbolic backends (perfect perception: the observation is the true view), against the paper.

    .venv/bin/python bench/env_household.py [--seeds 20] [--ablation-seeds 0] [--wall 120]

One task per seed (seed s: home s, template s mod 6, so every ALFRED template is covered),
each run capped at ``--steps`` actions, ``--iterations`` iterations and ``--wall`` seconds.
With ``--ablation-seeds N`` the first N seeds are run again with each ablation switch.
Results go to ``bench/results/env-household.md`` (or ``--out``).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys
import warnings
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.envs import make_environment  # noqa: E402
from app.induction.runner import induce  # noqa: E402
from app.induction.state import LoopConfig  # noqa: E402

SWITCHES = ("prospection", "error_prediction", "problem_check")
PAPER = {
    "full": "F1 91, SR 74, GC 75, NR 24, NES 158",
    "prospection": "F1 76, NES 151",
    "error_prediction": "F1 64, NES 241",
    "problem_check": "F1 65, NES 287",
}


def run(seed: int, config: LoopConfig, observability: str) -> dict[str, Any]:
    env = make_environment("household", {"seed": seed, "observability": observability})
    summary = induce(env, replace(config, seed=seed)).summary()
    home = env.home  # type: ignore[attr-defined]
    return {
        "seed": seed,
        "template": home.template,
        "task": env.task_text,
        "status": summary["status"],
        "f1": summary["f1"] or 0.0,
        "learned_f1": summary["learned_f1"] or 0.0,  # without the guesses (guess.py)
        "guessed": len(summary["guessed"]),
        "sr": summary["measures"]["sr"],
        "gc": summary["measures"]["gc"],
        "nes": summary["nes"],
        "nr": summary["nr"],
        "wall_s": summary["wall_s"],
    }


def mean(rows: list[dict[str, Any]], key: str) -> float:
    return statistics.fmean(float(r[key]) for r in rows) if rows else 0.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--ablation-seeds", type=int, default=0)
    parser.add_argument("--wall", type=float, default=120.0, help="seconds per run at most")
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--iterations", type=int, default=400)
    parser.add_argument("--observability", default="partial", choices=("partial", "full"))
    parser.add_argument("--out", default="bench/results/env-household.md")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    config = LoopConfig(max_wall_s=args.wall, max_steps=args.steps, max_iterations=args.iterations)
    rows: dict[str, list[dict[str, Any]]] = {"full": []}
    for seed in range(args.seeds):
        rows["full"].append(run(seed, config, args.observability))
        print(rows["full"][-1], flush=True)
    for switch in SWITCHES if args.ablation_seeds else ():
        ablated = replace(config, **{switch: False})
        rows[switch] = [run(s, ablated, args.observability) for s in range(args.ablation_seeds)]
        print(switch, rows[switch], flush=True)
    write(args, rows)


def write(args: argparse.Namespace, rows: dict[str, list[dict[str, Any]]]) -> None:
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    lines = [
        "# Environment benchmark: household (ALFRED-style, symbolic backends, perfect perception)",
        "",
        f"`python bench/env_household.py {' '.join(sys.argv[1:])}` on "
        f"{datetime.now(UTC):%Y-%m-%d %H:%M} UTC, {platform.machine()}, Python "
        f"{platform.python_version()}, commit {commit}; observability {args.observability}; "
        f"each run capped at {args.steps} steps, {args.iterations} iterations, "
        f"{args.wall:.0f} s (the machine was shared with other jobs).",
        "",
        "| setting | runs | mean F1 | F1 of the learned actions alone | SR | GC | mean NES "
        "| mean NR | paper (GPT-4o) | target |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, group in rows.items():
        label = "full loop" if name == "full" else f"{name}=False"
        target = "F1 >= 91, SR >= 74" if name == "full" else ""
        lines.append(
            f"| {label} | {len(group)} | {100 * mean(group, 'f1'):.1f} | "
            f"{100 * mean(group, 'learned_f1'):.1f} | {100 * mean(group, 'sr'):.1f} | "
            f"{100 * mean(group, 'gc'):.1f} | "
            f"{mean(group, 'nes'):.1f} | {mean(group, 'nr'):.1f} | {PAPER[name]} | {target} |"
        )
    lines += [
        "",
        "| setting | seed | template | task | status | F1 | learned F1 | guessed | SR | GC | NES "
        "| NR | wall s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, group in rows.items():
        for r in group:
            lines.append(
                f"| {name} | {r['seed']} | {r['template']} | {r['task']} | {r['status']} | "
                f"{100 * r['f1']:.1f} | {100 * r['learned_f1']:.1f} | {r['guessed']} | "
                f"{r['sr']:.0f} | {100 * r['gc']:.0f} | {r['nes']} | "
                f"{r['nr']} | {r['wall_s']:.0f} |"
            )
    out = ROOT / args.out
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines[:12]))


if __name__ == "__main__":
    main()
