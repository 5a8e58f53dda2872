#!/usr/bin/env python3
"""Writes assets/textures/bricks-height.png: a 256x128 grey height map of bevelled bricks
(1 on the brick faces, 0 in the mortar, a linear bevel between), 8 courses of 8 bricks, each
course offset by half a brick, tiling in u and v, the height map the displacement mapping
scene (assets/scenes/sphere-dist-displaced.toml, thesis Sect. 5.4) reads. Pure Python
(zlib), so nothing to install."""
import struct, zlib, pathlib

W, H = 256, 128
COURSES, BRICKS = 8, 8
MORTAR, BEVEL = 0.06, 0.1  # shares of a brick's height

def height(x, y):
    u, v = (x + 0.5) / W, (y + 0.5) / H
    cv = v * COURSES
    row = int(cv)
    cu = u * BRICKS + (0.5 if row % 2 else 0.0)
    fu, fv = cu % 1.0, cv % 1.0
    # distance to the brick's edge in brick heights (a brick is twice as wide as high)
    d = min(fv, 1.0 - fv, 2.0 * min(fu, 1.0 - fu))
    return max(0.0, min(1.0, (d - MORTAR) / BEVEL))

rows = b"".join(b"\x00" + bytes(int(255 * height(x, y) + 0.5) for x in range(W)) for y in range(H))
def chunk(tag, data):
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 0, 0, 0, 0)) \
    + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")
out = pathlib.Path(__file__).resolve().parent.parent / "assets" / "textures" / "bricks-height.png"
out.write_bytes(png)
print(f"wrote {out} ({W}x{H})")
