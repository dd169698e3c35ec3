"""A one-line progress bar on a terminal; plain lines when the output is not one."""

from __future__ import annotations

from typing import TextIO

WIDTH = 30
ORDER = ("succeeded", "exhausted", "failed", "cancelled", "rejected", "running", "queued")


class ProgressBar:
    def __init__(self, total: int, stream: TextIO) -> None:
        self.total = total
        self.stream = stream
        self.tty = stream.isatty()
        self.last = ""

    def show(self, counts: dict[str, int], elapsed_s: float) -> None:
        done = sum(counts.get(s, 0) for s in ORDER[:5])
        filled = round(WIDTH * done / self.total) if self.total else WIDTH
        parts = ", ".join(f"{counts[s]} {s}" for s in ORDER if counts.get(s))
        minutes, seconds = divmod(int(elapsed_s), 60)
        text = f"[{'#' * filled}{'.' * (WIDTH - filled)}] {done}/{self.total} {parts}"
        line = f"{text}  {minutes}m{seconds:02d}s"
        if self.tty:
            self.stream.write("\r" + line.ljust(len(self.last)))
            self.stream.flush()
        elif text != self.last.rsplit("  ", 1)[0]:
            self.stream.write(line + "\n")
            self.stream.flush()
        self.last = line

    def note(self, message: str) -> None:
        if self.tty and self.last:
            self.stream.write("\n")
        self.stream.write(message + "\n")
        self.stream.flush()

    def done(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
