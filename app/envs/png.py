"""A tiny PNG writer (RGB, no dependencies) and a canvas to draw filled rectangles on:
enough for the environments' renderings of blocks and grids."""

from __future__ import annotations

import struct
import zlib

RGB = tuple[int, int, int]


class Canvas:
    def __init__(self, width: int, height: int, background: RGB = (255, 255, 255)) -> None:
        self.width, self.height = width, height
        self.pixels = bytearray(bytes(background) * (width * height))

    def rectangle(self, x: int, y: int, w: int, h: int, colour: RGB) -> None:
        """Fill ``w`` x ``h`` pixels from (x, y), clipped to the canvas."""
        left, right = max(0, x), min(self.width, x + w)
        if left >= right:
            return
        row = bytes(colour) * (right - left)
        for line in range(max(0, y), min(self.height, y + h)):
            start = (line * self.width + left) * 3
            self.pixels[start : start + len(row)] = row

    def png(self) -> bytes:
        stride = self.width * 3
        raw = b"".join(
            b"\x00" + bytes(self.pixels[i * stride : (i + 1) * stride]) for i in range(self.height)
        )
        header = struct.pack(">IIBBBBB", self.width, self.height, 8, 2, 0, 0, 0)
        return (
            b"\x89PNG\r\n\x1a\n"
            + _chunk(b"IHDR", header)
            + _chunk(b"IDAT", zlib.compress(raw, 9))
            + _chunk(b"IEND", b"")
        )


def _chunk(kind: bytes, data: bytes) -> bytes:
    crc = zlib.crc32(kind + data) & 0xFFFFFFFF
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)
