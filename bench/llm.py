"""LLM benchmark: the symbolic, llm and hybrid proposers on p01 of benchmark domains, with
calls, tokens and cost. Needs an OpenAI-compatible server:

    .venv/bin/python bench/llm.py --base-url http://host:8000/v1 --model NAME
    .venv/bin/python bench/llm.py --base-url ... --model gpt-4o --price-in 2.5 --price-out 10

``--test-double`` starts the tests' chat-completions test double (a perfect model built
from the ground truth) instead, to check the script itself. Results go to
``bench/results/llm-<model>.md``.
"""

from __future__ import annotations

import argparse
import contextlib
import platform
import re
import subprocess
import sys
import time
import warnings
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.envs import make_environment  # noqa: E402
from app.induction.runner import induce  # noqa: E402
from app.induction.state import LoopConfig  # noqa: E402
from app.llm.client import LLMConfig  # noqa: E402

BENCHMARKS = ROOT / "benchmarks" / "pddl"
QUICK = "blocksworld,gripper,miconic,newspapers,ferry,hanoi,visitall,npuzzle"


def environment(domain: str) -> Any:
    folder = BENCHMARKS / domain
    return make_environment(
        "pddl",
        {"domain_path": str(folder / "domain.pddl"), "problem_path": str(folder / "p01.pddl")},
    )


@contextlib.contextmanager
def double(domain: str) -> Iterator[str]:
    from tests.llm.fake_llm import GroundTruth, serve

    truth = environment(domain).ground_truth()
    with serve(GroundTruth(truth.domain, truth.problem)) as fake:
        yield fake.url


def run(
    domain: str, proposer: str, llm: LLMConfig | None, args: argparse.Namespace
) -> dict[str, Any]:
    config = LoopConfig(seed=args.seed, max_steps=args.max_steps, max_wall_s=args.wall)
    started = time.monotonic()
    result = induce(environment(domain), config, proposer=proposer, llm=llm)
    summary = result.summary()
    cost = (summary["tokens_in"] * args.price_in + summary["tokens_out"] * args.price_out) / 1e6
    return {
        "domain": domain,
        "proposer": proposer,
        "status": summary["status"],
        "goal": summary["goal_reached"],
        "f1": summary["f1"],
        "nes": summary["nes"],
        "nr": summary["nr"],
        "calls": summary["llm_calls"],
        "tokens_in": summary["tokens_in"],
        "tokens_out": summary["tokens_out"],
        "cost_usd": cost,
        "wall_s": time.monotonic() - started,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base-url")
    parser.add_argument("--model", default="test-double")
    parser.add_argument("--api-key-env", default="OPENAI_API_KEY")
    parser.add_argument("--test-double", action="store_true")
    parser.add_argument("--domains", default=QUICK)
    parser.add_argument("--proposers", default="symbolic,llm,hybrid")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=500)
    parser.add_argument("--wall", type=float, default=600.0)
    parser.add_argument("--price-in", type=float, default=0.0, help="USD per 1M input tokens")
    parser.add_argument("--price-out", type=float, default=0.0, help="USD per 1M output tokens")
    args = parser.parse_args()
    if not args.test_double and not args.base_url:
        parser.error("--base-url is needed (or --test-double)")
    warnings.simplefilter("ignore")
    rows = []
    for domain in args.domains.split(","):
        with double(domain) if args.test_double else contextlib.nullcontext(args.base_url) as url:
            llm = LLMConfig(base_url=url, model=args.model, api_key_env=args.api_key_env)
            for proposer in args.proposers.split(","):
                rows.append(run(domain, proposer, None if proposer == "symbolic" else llm, args))
                print(rows[-1], flush=True)
    write(args, rows)


def write(args: argparse.Namespace, rows: list[dict[str, Any]]) -> None:
    fields = list(rows[0])
    lines = [
        f"# LLM benchmark: {args.model}",
        "",
        f"`python bench/llm.py {' '.join(sys.argv[1:])}` on {datetime.now(UTC):%Y-%m-%d %H:%M} "
        f"UTC, {platform.machine()}, Python {platform.python_version()}, commit "
        + subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
        ).stdout.strip()
        + f". p01 of each domain, seed {args.seed}, at most {args.max_steps} steps; cost at "
        f"${args.price_in}/M input and ${args.price_out}/M output tokens.",
        "",
    ]
    if args.test_double:
        lines += [
            "**Test double, not a model**: the replies come from the tests' chat-completions "
            "test double answering every module from the ground truth. These rows show the "
            "script works, not how any LLM performs.",
            "",
        ]
    lines += [
        "| proposer | domains | mean F1 | goal reached | mean NES | calls | tokens in "
        "| tokens out | cost USD |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for proposer in args.proposers.split(","):
        mine = [r for r in rows if r["proposer"] == proposer]
        f1s = [r["f1"] or 0.0 for r in mine]
        lines.append(
            f"| {proposer} | {len(mine)} | {sum(f1s) / len(f1s):.3f} | "
            f"{sum(r['goal'] for r in mine)}/{len(mine)} | "
            f"{sum(r['nes'] for r in mine) / len(mine):.1f} | "
            f"{sum(r['calls'] for r in mine)} | {sum(r['tokens_in'] for r in mine)} | "
            f"{sum(r['tokens_out'] for r in mine)} | {sum(r['cost_usd'] for r in mine):.4f} |"
        )
    lines += ["", "| " + " | ".join(fields) + " |", "|" + "---|" * len(fields)]
    for r in rows:
        cells = [f"{v:.3f}" if isinstance(v, float) else str(v) for v in r.values()]
        lines.append("| " + " | ".join(cells) + " |")
    name = re.sub(r"[^A-Za-z0-9_.-]+", "-", args.model)
    out = ROOT / "bench" / "results" / f"llm-{name}.md"
    out.write_text("\n".join(lines) + "\n")
    print(out)


if __name__ == "__main__":
    main()
