"""Environment benchmark: overcooked forced_coordination (real overcooked-ai dynamics) with
the symbolic backends and perfect perception, against the paper's figures.

    .venv/bin/python bench/env_overcooked.py [--seeds 3] [--wall 120] [--iterations 400]

Rows: the full loop over N seeds, then one row per ablation switch (LoopConfig
prospection=False, error_prediction=False, problem_check=False) over the same seeds. Each
run has the oracle goal ``(delivered)``, at most 1000 steps, ``--iterations`` iterations and
``--wall`` seconds. Win: see ``app/envs/overcooked.py`` (1 when a soup was delivered within
100 steps of the last reset). Results go to ``bench/results/env-overcooked.md``.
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

SETTINGS: dict[str, dict[str, bool]] = {
    "full loop": {},
    "without prospection": {"prospection": False},
    "without error prediction": {"error_prediction": False},
    "without problem-file check": {"problem_check": False},
}
PAPER = {
    "full loop": "F1 100, Win 100, NR 13, NES 119",
}


def run(setting: str, seed: int, wall_s: float, iterations: int) -> dict[str, Any]:
    env = make_environment("overcooked", {"seed": seed})
    config = LoopConfig(
        seed=seed,
        max_wall_s=wall_s,
        max_steps=1000,
        max_iterations=iterations,
        **SETTINGS[setting],
    )
    summary = induce(env, config).summary()
    return {
        "setting": setting,
        "seed": seed,
        "status": summary["status"],
        "f1": summary["f1"],
        "win": summary["measures"]["win"],
        "nes": summary["nes"],
        "nr": summary["nr"],
    }


def mean(rows: list[dict[str, Any]], key: str) -> float:
    return statistics.fmean(float(r[key] or 0.0) for r in rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--wall", type=float, default=120.0, help="seconds per run at most")
    parser.add_argument("--iterations", type=int, default=400)
    parser.add_argument("--no-ablations", action="store_true")
    parser.add_argument("--out", default="env-overcooked.md", help="file in bench/results")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    names = ["full loop"] if args.no_ablations else list(SETTINGS)
    rows = [run(n, s, args.wall, args.iterations) for n in names for s in range(args.seeds)]
    write(rows, args.out)


def write(rows: list[dict[str, Any]], out_name: str = "env-overcooked.md") -> None:
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    lines = [
        "# Environment benchmark: overcooked forced_coordination (symbolic backends, "
        "perfect perception)",
        "",
        f"`python bench/env_overcooked.py {' '.join(sys.argv[1:])}` on "
        f"{datetime.now(UTC):%Y-%m-%d %H:%M} UTC, {platform.machine()}, "
        f"Python {platform.python_version()}, commit {commit}.",
        "",
        "| setting | runs | mean F1 | mean Win | mean NES | mean NR | paper (GPT-4o) | target |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name in dict.fromkeys(r["setting"] for r in rows):
        group = [r for r in rows if r["setting"] == name]
        target = "F1 100, Win 100, NES <= 119" if name == "full loop" else ""
        lines.append(
            f"| {name} | {len(group)} | {100 * mean(group, 'f1'):.1f} | "
            f"{100 * mean(group, 'win'):.1f} | {mean(group, 'nes'):.1f} | "
            f"{mean(group, 'nr'):.1f} | {PAPER.get(name, '')} | {target} |"
        )
    lines += ["", "| setting | seed | status | F1 | Win | NES | NR |", "|" + "---|" * 7]
    for r in rows:
        lines.append(
            f"| {r['setting']} | {r['seed']} | {r['status']} | {100 * (r['f1'] or 0):.1f} | "
            f"{100 * r['win']:.0f} | {r['nes']} | {r['nr']} |"
        )
    out = ROOT / "bench" / "results" / out_name
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
