"""Line plots as inline SVG: one series over iterations, axes and a few ticks."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from html import escape

WIDTH, HEIGHT = 320, 160
LEFT, RIGHT, TOP, BOTTOM = 40, 10, 22, 26


@dataclass(frozen=True)
class Series:
    title: str
    points: Sequence[tuple[float, float]]  # (iteration, value)
    y_max: float | None = None  # None: the largest value
    colour: str = "#3b7dd8"
    css_id: str = ""


def line_plot(series: Series) -> str:
    """An SVG element; an empty plot says so rather than drawing nothing."""
    header = (
        f'<svg class="plot" id="{escape(series.css_id)}" xmlns="http://www.w3.org/2000/svg" '
        f'viewBox="0 0 {WIDTH} {HEIGHT}" width="{WIDTH}" height="{HEIGHT}" role="img" '
        f'aria-label="{escape(series.title)}">'
        f'<text x="{LEFT}" y="14" class="plot-title">{escape(series.title)}</text>'
    )
    if not series.points:
        return header + f'<text x="{LEFT}" y="{HEIGHT / 2}">no data yet</text></svg>'
    xs = [x for x, _ in series.points]
    ys = [y for _, y in series.points]
    x_lo, x_hi = min(xs), max(max(xs), min(xs) + 1)
    y_hi = series.y_max if series.y_max is not None else max(max(ys), 1.0)
    plot_w, plot_h = WIDTH - LEFT - RIGHT, HEIGHT - TOP - BOTTOM

    def at(x: float, y: float) -> tuple[float, float]:
        return (
            LEFT + plot_w * (x - x_lo) / (x_hi - x_lo),
            TOP + plot_h * (1 - (y / y_hi if y_hi else 0.0)),
        )

    parts = [header]
    bottom, right = TOP + plot_h, LEFT + plot_w
    parts.append(
        f'<polyline class="axes" points="{LEFT},{TOP} {LEFT},{bottom} {right},{bottom}" '
        'fill="none" stroke="#888"/>'
    )
    for value in (0.0, y_hi / 2, y_hi):
        _, y = at(x_lo, value)
        parts.append(
            f'<text x="{LEFT - 4}" y="{y + 4:.1f}" text-anchor="end" class="tick">'
            f"{_number(value)}</text>"
        )
    for value in sorted({x_lo, x_hi, round((x_lo + x_hi) / 2)}):
        x, _ = at(value, 0)
        parts.append(
            f'<text x="{x:.1f}" y="{bottom + 14}" text-anchor="middle" class="tick">'
            f"{_number(value)}</text>"
        )
    parts.append(
        f'<text x="{right}" y="{HEIGHT - 2}" text-anchor="end" class="tick">iteration</text>'
    )
    coords = " ".join(f"{x:.1f},{y:.1f}" for x, y in (at(px, py) for px, py in series.points))
    parts.append(
        f'<polyline class="line" points="{coords}" fill="none" stroke="{series.colour}" '
        'stroke-width="2"/>'
    )
    for px, py in series.points:
        x, y = at(px, py)
        parts.append(
            f'<circle cx="{x:.1f}" cy="{y:.1f}" r="2.5" fill="{series.colour}">'
            f"<title>iteration {_number(px)}: {_number(py)}</title></circle>"
        )
    parts.append("</svg>")
    return "".join(parts)


def _number(value: float) -> str:
    return f"{value:.0f}" if float(value).is_integer() else f"{value:.2f}"
