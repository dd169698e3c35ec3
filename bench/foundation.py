"""Foundation benchmarks: parsing, simulator throughput, planner-wrapper overhead.

Run by hand (``make bench``); prints each section and writes Markdown to bench/RESULTS.md.

    .venv/bin/python bench/foundation.py [--quick] [--out PATH]
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import random
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.pddl.model import Domain, Problem  # noqa: E402
from app.pddl.parser import _parser, parse_domain, parse_problem  # noqa: E402
from app.pddl.simulator import Simulator  # noqa: E402
from app.pddl.writer import write_task  # noqa: E402
from app.planner import plan  # noqa: E402
from app.planner.fast_downward import locate  # noqa: E402
from app.planner.fd_output import status_for  # noqa: E402

BENCH = ROOT / "benchmarks" / "pddl"
PSALMV = ROOT / ".venv" / "bin" / "psalmv"
now = time.perf_counter


def domains() -> list[Path]:
    return sorted(d for d in BENCH.iterdir() if (d / "domain.pddl").is_file())


def table(header: list[str], rows: Sequence[Sequence[object]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]


def machine() -> list[str]:
    cpu = "unknown"
    with open("/proc/cpuinfo", encoding="utf-8") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    version_py = locate().root / "driver" / "version.py"
    fd = version_py.read_text(encoding="utf-8").split('__version__ = "')[1].split('"')[0]
    return [
        f"- date: {datetime.datetime.now().astimezone():%Y-%m-%d %H:%M %Z}",
        f"- CPU: {cpu}; {os.cpu_count()} logical cores ({len(os.sched_getaffinity(0))} usable)",
        f"- OS: {platform.system()} {platform.release()} ({platform.machine()}); load average "
        f"at start {' / '.join(f'{x:.2f}' for x in os.getloadavg())} (1 / 5 / 15 min)",
        f"- Python {platform.python_version()} ({sys.executable})",
        f"- Fast Downward {fd} (up-fast-downward wheel, {locate().root})",
    ]


# --------------------------------------------------------------------------- 1. parsing


def load_texts(folders: list[Path]) -> list[tuple[Path, str, list[tuple[Path, str]]]]:
    out = []
    for d in folders:
        problems = [(p, p.read_text(encoding="utf-8")) for p in sorted(d.glob("p*.pddl"))]
        out.append((d / "domain.pddl", (d / "domain.pddl").read_text(encoding="utf-8"), problems))
    return out


def parse_pass(tasks: list[tuple[Path, str, list[tuple[Path, str]]]]) -> dict[Path, float]:
    """Parse every file once (problems against their domain); seconds per file."""
    times: dict[Path, float] = {}
    for dpath, dtext, problems in tasks:
        t = now()
        domain = parse_domain(dtext, source=str(dpath))
        times[dpath] = now() - t
        for ppath, ptext in problems:
            t = now()
            parse_problem(ptext, domain, source=str(ppath))
            times[ppath] = now() - t
    return times


def bench_parse(repeats: int) -> list[str]:
    sets = {
        "top level (domain.pddl + p*.pddl of 30 domains)": domains(),
        "strict/ copies (alfred, tyreworld)": sorted(p.parent for p in BENCH.glob("*/strict")),
    }
    rows: list[list[object]] = []
    slow: list[str] = []
    for label, folders in sets.items():
        tasks = load_texts(folders)
        nbytes = sum(len(t.encode()) for _, d, ps in tasks for t in [d, *(p for _, p in ps)])
        cold = parse_pass(tasks)  # the first pass in the process also builds the lark grammar
        warm = [parse_pass(tasks) for _ in range(repeats)]
        totals = sorted(sum(w.values()) for w in warm)
        per_file = {f: statistics.median(w[f] for w in warm) for f in cold}
        worst = max(per_file, key=per_file.__getitem__)
        cold_s = f"{sum(cold.values()):.3f}" if not rows else "- (grammar built)"
        row = [label, len(cold), f"{nbytes / 1024:.0f} KiB", cold_s, f"{totals[0]:.3f}"]
        row += [f"{statistics.median(totals):.3f}", f"{nbytes / 1e6 / totals[0]:.2f}"]
        row += [f"{statistics.median(per_file.values()) * 1e3:.1f}"]
        rows.append([*row, f"{per_file[worst] * 1e3:.1f} ({worst.relative_to(BENCH)})"])
        if not slow:
            top = sorted(per_file, key=per_file.__getitem__, reverse=True)[:5]
            slow = [f"{f.relative_to(BENCH)} {per_file[f] * 1e3:.1f} ms" for f in top]
    _parser.cache_clear()
    t = now()
    _parser()
    grammar_s = now() - t
    header = ["files", "n", "bytes", "cold s", "warm best s", "warm median s", "MB/s (best)"]
    header += ["median ms/file", "max ms/file"]
    return [
        "## 1. Parsing",
        "",
        f"Text read beforehand (no I/O timed); each problem parsed and checked against its "
        f"domain; warnings silenced. Cold = the first pass in the process, including the "
        f"lark LALR grammar build ({grammar_s:.3f} s on its own); warm = {repeats} more passes "
        f"(best and median pass total). Per-file figures: median over the warm passes.",
        "",
        *table(header, rows),
        "",
        "Slowest files (warm): " + "; ".join(slow) + ".",
    ]


# --------------------------------------------------------------------------- 2. simulator


def bench_simulator(walks: int, steps: int, seed: int) -> list[str]:
    rows: list[list[object]] = []
    counts: list[tuple[int, float, float]] = []  # steps, apply s first, apply s cached
    for d in domains():
        domain = parse_domain((d / "domain.pddl").read_text(encoding="utf-8"))
        problem = parse_problem((d / "p01.pddl").read_text(encoding="utf-8"), domain)
        t = now()
        sim = Simulator(domain, problem)
        build_s = now() - t
        rng = random.Random(seed)
        app_times, apply_s, trace, branching, dead = [], 0.0, [], [], 0
        for _ in range(walks):
            state = sim.initial_state
            for _ in range(steps):
                t = now()
                actions = sim.applicable(state)
                app_times.append(now() - t)
                if not actions:
                    dead += 1
                    break
                branching.append(len(actions))
                action = rng.choice(actions)
                t = now()
                after = sim.apply(state, action)
                apply_s += now() - t
                trace.append((state, action))
                state = after
        cached_s = math.inf
        for _ in range(3):  # the same steps again, every ground action cached: best of 3
            t = now()
            for state, action in trace:
                sim.apply(state, action)
            cached_s = min(cached_s, now() - t)
        n = len(trace)
        counts.append((n, apply_s, cached_s))
        row = [d.name, n, f"{statistics.mean(branching):.0f}", f"{n / apply_s:,.0f}"]
        row += [f"{n / cached_s:,.0f}", f"{statistics.median(app_times) * 1e3:.3f}"]
        rows.append([*row, f"{max(app_times) * 1e3:.2f}", dead, f"{build_s * 1e3:.1f}"])
        print(f"  {d.name}: apply {row[3]}/s, applicable {row[5]} ms", flush=True)
    total_n = sum(c[0] for c in counts)
    total_apply, total_cached = sum(c[1] for c in counts), sum(c[2] for c in counts)
    gmean = math.exp(statistics.mean(math.log(n / a) for n, a, _ in counts))
    cgmean = math.exp(statistics.mean(math.log(n / c) for n, _, c in counts))
    slowest = sorted(rows, key=lambda r: -float(str(r[5])))[:3]
    header = ["domain (p01)", "steps", "mean applicable", "apply/s (first)", "apply/s (cached)"]
    header += ["applicable() median ms", "max ms", "dead ends", "Simulator() ms"]
    return [
        "## 2. Simulator",
        "",
        f"Seeded random walks (seed {seed}) from the initial state of each domain's p01: "
        f"{walks} walks of up to {steps} steps; each step calls `applicable(state)` (timed on "
        f"its own), picks one uniformly and calls `apply(state, action)` (timed on its own). "
        f"'first' is the walk itself (the first apply of a ground action also validates and "
        f"instantiates it); 'cached' replays the same steps with every ground action cached "
        f"(best of 3 replays). A walk ends early at a dead end (no applicable action).",
        "",
        *table(header, rows),
        "",
        f"Overall apply(): {total_n / total_apply:,.0f} actions/s first, "
        f"{total_n / total_cached:,.0f} cached (total steps / total time over "
        f"{total_n:,} steps); geometric mean over domains {gmean:,.0f} first, "
        f"{cgmean:,.0f} cached.",
        "",
        "Slowest applicable(): "
        + "; ".join(f"{r[0]} {r[5]} ms (mean {r[2]} applicable)" for r in slowest)
        + ".",
    ]


# --------------------------------------------------------------------------- 3. planner


def run_bare(domain_text: str, problem_text: str) -> tuple[float, str, int | None]:
    with tempfile.TemporaryDirectory(prefix="bench-fd-") as tmp:
        work = Path(tmp)
        (work / "domain.pddl").write_text(domain_text, encoding="utf-8")
        (work / "problem.pddl").write_text(problem_text, encoding="utf-8")
        command = [sys.executable, str(locate().driver), "--alias", "lama-first"]
        t = now()
        done = subprocess.run(
            [*command, "domain.pddl", "problem.pddl"], cwd=work, capture_output=True, timeout=120
        )
        elapsed = now() - t
        status = str(status_for(done.returncode)[0])
        plan_file = work / "sas_plan"
        if not plan_file.is_file():
            return elapsed, status, None
        lines = plan_file.read_text(encoding="utf-8").splitlines()
        return elapsed, status, sum(1 for ln in lines if ln.startswith("("))


def run_cli(dpath: Path, ppath: Path) -> tuple[float, str, int | None]:
    t = now()
    done = subprocess.run(
        [str(PSALMV), "plan", str(dpath), str(ppath), "--json"], capture_output=True, timeout=120
    )
    elapsed = now() - t
    try:
        out = json.loads(done.stdout)
    except json.JSONDecodeError:
        return elapsed, f"cli-exit-{done.returncode}", None
    return elapsed, out["status"], len(out["plan"]) if out["plan"] else None


def run_inproc(domain: Domain, problem: Problem) -> tuple[float, str, int | None]:
    t = now()
    result = plan(domain, problem)
    elapsed = now() - t
    return elapsed, str(result.status), len(result.plan) if result.plan is not None else None


def bench_planner(names: list[str], repeats: int) -> list[str]:
    rows, flags, sums = [], [], [0.0, 0.0, 0.0]
    for d in domains():
        for name in names:
            dpath, ppath = d / "domain.pddl", d / f"{name}.pddl"
            if not ppath.is_file():
                continue
            domain = parse_domain(dpath.read_text(encoding="utf-8"))
            problem = parse_problem(ppath.read_text(encoding="utf-8"), domain)
            texts = write_task(domain, problem)
            raw = (dpath.read_text(encoding="utf-8"), ppath.read_text(encoding="utf-8"))
            original = run_bare(*raw)[1]  # does bare FD take the original files?
            runs = [
                [run_bare(*texts) for _ in range(repeats)],
                [run_cli(dpath, ppath) for _ in range(repeats)],
                [run_inproc(domain, problem) for _ in range(repeats)],
            ]
            medians = [statistics.median(r[0] for r in rs) for rs in runs]
            outcomes = {(r[1], r[2]) for rs in runs for r in rs}
            sums = [s + m for s, m in zip(sums, medians, strict=True)]
            _, status, length = runs[0][0]
            label = f"{d.name}/{name}"
            if len(outcomes) > 1:
                flags.append(f"{label}: {sorted(outcomes, key=str)}")
            row = [label, status, length if length is not None else "-", original]
            row += [f"{m:.3f}" for m in medians]
            row += [f"{medians[1] / medians[0]:.2f}", f"{medians[2] / medians[0]:.2f}"]
            rows.append(row)
            print("  " + " ".join(str(c) for c in row), flush=True)
    header = ["problem", "status", "plan length", "bare FD on original files", "(a) bare FD s"]
    header += ["(b) psalmv plan s", "(c) plan() s", "b/a", "c/a"]
    same = "; ".join(flags) or "none: all runs of (a), (b), (c) agree on status and plan length"
    return [
        "## 3. `psalmv plan` vs bare Fast Downward (lama-first)",
        "",
        f"Median of {repeats} run(s) each. (a) `python fast-downward.py --alias lama-first "
        f"domain.pddl problem.pddl` in a fresh temp dir on the files written by `write_task`; "
        f"(b) `psalmv plan DOMAIN PROBLEM --json` as a subprocess on the original files "
        f"(Python start-up, imports, parsing, writing, FD); (c) in-process "
        f"`app.planner.plan(domain, problem)` on already parsed models. The column 'bare FD "
        f"on original files' is one extra bare run on the unmodified benchmark files.",
        "",
        *table(header, rows),
        "",
        f"Sums of medians: (a) {sums[0]:.2f} s, (b) {sums[1]:.2f} s, (c) {sums[2]:.2f} s; "
        f"overall ratio (b)/(a) = {sums[1] / sums[0]:.2f}, (c)/(a) = {sums[2] / sums[0]:.2f}; "
        f"mean overhead per problem (b)-(a) {(sums[1] - sums[0]) / len(rows):.3f} s, "
        f"(c)-(a) {(sums[2] - sums[0]) / len(rows):.3f} s.",
        "",
        f"Status or plan-length differences between (a), (b), (c): {same}.",
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and problems (smoke run)")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "RESULTS.md")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    started = now()
    doc = ["# Foundation benchmarks", "", *machine(), ""]
    if args.quick:
        doc += ["**Quick smoke run (--quick): fewer repeats and problems.**", ""]
    print("\n".join(doc), flush=True)
    sections: list[Callable[[], list[str]]] = [
        lambda: bench_parse(2 if args.quick else 5),
        lambda: bench_simulator(*((3, 30) if args.quick else (20, 100)), args.seed),
        lambda: bench_planner(["p01"] if args.quick else ["p01", "p02"], 1 if args.quick else 3),
    ]
    for section in sections:
        lines = section()
        print("\n".join(lines) + "\n", flush=True)
        doc += [*lines, ""]
    load = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    doc.append(
        f"Generated by `bench/foundation.py` in {now() - started:.0f} s; load at end {load}."
    )
    args.out.write_text("\n".join(doc) + "\n", encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
