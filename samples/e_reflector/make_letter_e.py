#!/usr/bin/env python3
"""Writes letter_e.png: the target of the E-reflector sample, a white capital E on black,
256 x 256 8-bit grey; the E spans 80 x 100 pixels (156 x 195 mm on the receiver), inside the
parabolic start's light spot. Pure Python (zlib), so the file is the same byte for byte everywhere.

    python3 make_letter_e.py [OUT.png]
"""
import struct
import sys
import zlib

SIZE = 256
# The E as rectangles [x0, x1) x [y0, y1) in pixels, row 0 at the top.
STROKES = [
    (88, 112, 78, 178),   # the upright
    (88, 168, 78, 102),   # top arm
    (88, 158, 116, 140),  # middle arm
    (88, 168, 154, 178),  # bottom arm
]


def chunk(kind, data):
    body = kind + data
    return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "letter_e.png"
    rows = bytearray()
    for y in range(SIZE):
        rows.append(0)  # filter: none
        for x in range(SIZE):
            inside = any(x0 <= x < x1 and y0 <= y < y1 for x0, x1, y0, y1 in STROKES)
            rows.append(255 if inside else 0)
    png = b"\x89PNG\r\n\x1a\n"
    png += chunk(b"IHDR", struct.pack(">IIBBBBB", SIZE, SIZE, 8, 0, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(bytes(rows), 9))
    png += chunk(b"IEND", b"")
    with open(out, "wb") as f:
        f.write(png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
