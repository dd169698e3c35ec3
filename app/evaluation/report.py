"""results.csv (one row per run), results.md (the paper's table: mean and spread over
repeats) and results.svg (F1 and NES per entry and variant, with their spread)."""

from __future__ import annotations

import csv
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from app.evaluation.state import EvaluationState
from app.evaluation.suites import Run, Suite

COLUMNS = (
    "key", "entry", "variant", "env", "seed", "repeat", "job_id", "status",
    "f1", "precision", "recall", "learned_f1", "sr", "nr", "nes", "iterations", "wall_s",
    "message", "error",
)  # fmt: skip


@dataclass(frozen=True)
class Group:
    """The runs of one entry under one variant."""

    entry: str
    variant: str
    rows: tuple[dict[str, Any], ...]

    def values(self, column: str) -> list[float]:
        return [float(r[column]) for r in self.rows if r[column] not in ("", None)]

    def mean_spread(self, column: str) -> tuple[float, float] | None:
        values = self.values(column)
        if not values:
            return None
        spread = statistics.stdev(values) if len(values) > 1 else 0.0
        return statistics.fmean(values), spread


def rows_of(runs: list[Run], state: EvaluationState) -> list[dict[str, Any]]:
    rows = []
    for run in runs:
        record = state.runs[run.key]
        metrics = record.job.get("metrics", {}) if record.job else {}
        result = record.job.get("result") or {} if record.job else {}
        measured = record.status in ("succeeded", "exhausted")

        def metric(name: str, metrics: dict[str, Any] = metrics, measured: bool = measured) -> Any:
            value = metrics.get(name)
            return "" if value is None or not measured else value

        rows.append(
            {
                "key": run.key,
                "entry": run.entry,
                "variant": run.variant,
                "env": run.env,
                "seed": run.seed,
                "repeat": run.repeat,
                "job_id": record.job_id or "",
                "status": record.status,
                "f1": metric("f1"),
                "precision": metric("precision"),
                "recall": metric("recall"),
                # Without the names' reading of the reported domain (guess.py).
                "learned_f1": metric("learned_f1"),
                "sr": (1.0 if metrics.get("goal_reached") else 0.0) if measured else "",
                "nr": metric("nr"),
                "nes": metric("nes"),
                "iterations": result.get("iterations", metrics.get("iterations", "")),
                "wall_s": result.get("wall_s", metrics.get("wall_s", "")),
                "message": record.job.get("message", "") if record.job else "",
                "error": record.error,
            }
        )
    return rows


def groups_of(rows: list[dict[str, Any]]) -> list[Group]:
    order: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for row in rows:
        order.setdefault((row["entry"], row["variant"]), []).append(row)
    return [Group(entry, variant, tuple(rs)) for (entry, variant), rs in order.items()]


def totals_of(rows: list[dict[str, Any]]) -> list[Group]:
    """Per variant, every entry's runs together (only when the suite has several entries)."""
    if len({row["entry"] for row in rows}) < 2:
        return []
    order: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        order.setdefault(row["variant"], []).append(row)
    return [Group("**all entries**", variant, tuple(rs)) for variant, rs in order.items()]


def write_reports(suite: Suite, runs: list[Run], state: EvaluationState, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    rows = rows_of(runs, state)
    with (out / "results.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    groups = groups_of(rows)
    (out / "results.md").write_text(markdown(suite, groups + totals_of(rows), state.api))
    (out / "results.svg").write_text(plot(suite.name, groups))


def _cell(group: Group, column: str, scale: float = 1.0, digits: int = 1) -> str:
    found = group.mean_spread(column)
    if found is None:
        return "–"
    mean, spread = found
    return f"{mean * scale:.{digits}f} ± {spread * scale:.{digits}f}"


def markdown(suite: Suite, groups: list[Group], api: str) -> str:
    lines = [
        f"# Suite `{suite.name}`",
        "",
        suite.file.description.strip(),
        "",
        f"Service: {api}. Mean ± standard deviation over the measured runs of each row "
        "(runs that ended succeeded or exhausted; failed, cancelled and rejected runs are "
        "counted under 'ended' but not measured). F1 and SR in percent; SR is the share of "
        "runs whose goal was reached (the service reports no GC or Win for the pddl "
        "environment).",
        "",
        *(
            [
                "The **all entries** rows pool every run of a variant (spread across entries and "
                "seeds).",
                "",
            ]
            if any(g.entry == "**all entries**" for g in groups)
            else []
        ),
        "| entry | variant | runs | ended | F1 | SR | NR | NES |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for g in groups:
        statuses: dict[str, int] = {}
        for row in g.rows:
            statuses[row["status"]] = statuses.get(row["status"], 0) + 1
        ended = ", ".join(f"{n} {s}" for s, n in sorted(statuses.items()))
        measured = len(g.values("nes"))
        lines.append(
            f"| {g.entry} | {g.variant} | {measured}/{len(g.rows)} | {ended} | "
            f"{_cell(g, 'f1', 100)} | {_cell(g, 'sr', 100, 0)} | {_cell(g, 'nr')} | "
            f"{_cell(g, 'nes')} |"
        )
    lines.append("")
    return "\n".join(lines)


def plot(title: str, groups: list[Group]) -> str:
    """Two bar panels, F1 (%) and NES, one bar per row of the table, spread as whiskers."""
    bar, gap, left, top, panel_h = 18, 6, 170, 40, 200
    height = top + len(groups) * (bar + gap) + 40
    width = left + 2 * (panel_h + 80)
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'font-family="sans-serif" font-size="11">',
        f'<text x="8" y="18" font-size="14">suite {_escape(title)}: F1 (%) and NES</text>',
    ]
    for i, g in enumerate(groups):
        y = top + i * (bar + gap)
        label = _escape(f"{g.entry} / {g.variant}")
        parts.append(f'<text x="{left - 6}" y="{y + bar - 5}" text-anchor="end">{label}</text>')
    nes_max = max([m[0] + m[1] for g in groups if (m := g.mean_spread("nes"))] or [1.0]) or 1.0
    for panel, (column, scale, top_value, colour) in enumerate(
        (("f1", 100.0, 100.0, "#3b7dd8"), ("nes", 1.0, nes_max, "#d8873b"))
    ):
        x0 = left + panel * (panel_h + 80)
        parts.append(f'<text x="{x0}" y="{top - 8}">{column.upper()}</text>')
        parts.append(f'<line x1="{x0}" y1="{top - 4}" x2="{x0}" y2="{height - 30}" stroke="#999"/>')
        for i, g in enumerate(groups):
            found = g.mean_spread(column)
            if found is None:
                continue
            mean, spread = found[0] * scale, found[1] * scale
            y = top + i * (bar + gap)
            w = panel_h * mean / top_value
            parts.append(f'<rect x="{x0}" y="{y}" width="{w:.1f}" height="{bar}" fill="{colour}"/>')
            lo = x0 + panel_h * max(0.0, mean - spread) / top_value
            hi = x0 + panel_h * (mean + spread) / top_value
            mid = y + bar / 2
            parts.append(f'<line x1="{lo:.1f}" y1="{mid}" x2="{hi:.1f}" y2="{mid}" stroke="#222"/>')
            parts.append(f'<text x="{hi + 4:.1f}" y="{y + bar - 5}">{mean:.1f}</text>')
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
