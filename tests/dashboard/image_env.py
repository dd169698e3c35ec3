"""A test-only plugin (PSALMV_PLUGINS=tests.dashboard.image_env): the ``pddl`` environment
that also renders each state as a small PNG, so the dashboard's image area has images to
show. The picture is a grid with one coloured cell per true atom."""

from __future__ import annotations

import hashlib
import struct
import zlib
from typing import Any

from app.envs.base import Observation, StepResult
from app.envs.pddl_env import make_pddl_environment
from app.envs.registry import register
from app.envs.wrappers import DelegatingEnvironment
from app.pddl.model import GroundAction

CELL, COLUMNS = 8, 6


def png(width: int, height: int, rgb: list[list[tuple[int, int, int]]]) -> bytes:
    """An 8-bit RGB PNG of ``rgb`` (rows of pixels)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    raw = b"".join(b"\x00" + bytes(c for pixel in row for c in pixel) for row in rgb)
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw))
        + chunk(b"IEND", b"")
    )


def picture(atoms: list[str]) -> bytes:
    rows = max(COLUMNS, -(-len(atoms) // COLUMNS))  # square at least
    width, height = COLUMNS * CELL, rows * CELL
    pixels = [[(240, 240, 240)] * width for _ in range(height)]
    for n, atom in enumerate(sorted(atoms)):
        digest = hashlib.sha256(atom.encode()).digest()
        colour = (digest[0], digest[1], digest[2])
        top, left = (n // COLUMNS) * CELL, (n % COLUMNS) * CELL
        for y in range(top + 1, top + CELL - 1):
            for x in range(left + 1, left + CELL - 1):
                pixels[y][x] = colour
    return png(width, height, pixels)


class PicturedEnvironment(DelegatingEnvironment):
    def __init__(self, inner: Any) -> None:
        super().__init__(inner)
        self.atoms: list[str] = []

    def _reset(self, seed: int | None) -> Observation:
        observation = super()._reset(seed)
        self.atoms = sorted(map(str, observation.true_atoms))
        return observation

    def _step(self, action: GroundAction) -> StepResult:
        result = super()._step(action)
        self.atoms = sorted(map(str, result.observation.true_atoms))
        return result

    def render(self) -> bytes | None:
        return picture(self.atoms)


@register("pictured-pddl")
def make_pictured_pddl(**options: Any) -> PicturedEnvironment:
    return PicturedEnvironment(make_pddl_environment(**options))
