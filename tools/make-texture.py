#!/usr/bin/env python3
"""Writes assets/textures/latlong.png: a 256x128 latitude-longitude test image (meridian
stripes in hue, parallels in brightness, a dark seam marker at u = 0 and white poles), the
image the 2D texture mapping scenes use. Pure Python (zlib), so nothing to install."""
import math, struct, zlib, pathlib

W, H = 256, 128

def pixel(x, y):
    u, v = (x + 0.5) / W, (y + 0.5) / H
    h = (u * 6.0) % 6.0
    c = [max(0.0, min(1.0, abs(h - k) - 1.0 if k == 3 else 2.0 - abs(h - k))) for k in (0, 2, 4)]
    band = 0.55 + 0.45 * (0.5 + 0.5 * math.cos(2 * math.pi * v * 8))
    rgb = [ch * band + 0.1 for ch in c]
    if u < 0.015 or u > 0.985:
        rgb = [0.05, 0.05, 0.05]
    if v < 0.06 or v > 0.94:
        rgb = [0.95, 0.95, 0.95]
    return bytes(max(0, min(255, int(255 * ch))) for ch in rgb) + b"\xff"

rows = b"".join(b"\x00" + b"".join(pixel(x, y) for x in range(W)) for y in range(H))
def chunk(tag, data):
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 6, 0, 0, 0)) \
    + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")
out = pathlib.Path(__file__).resolve().parent.parent / "assets" / "textures" / "latlong.png"
out.write_bytes(png)
print(f"wrote {out} ({W}x{H})")
