#!/usr/bin/python3
"""Writes data/textures/page.png: a procedural 'printed page' (CC0, no font, no third-party content).

Usage: make_page_texture.py OUTPUT.png

512x512 8-bit sRGB: paper-coloured background, a heading and paragraphs of 'text' whose glyphs
are 4x6 bitmaps drawn from a fixed seed (2 texels per bit), in words of random length on lines
of ragged length. Deterministic: the same bytes on every run.
"""

import random
import struct
import sys
import zlib

W = H = 512
PAPER = (236, 231, 218)
INK = (28, 28, 34)
HEAD = (120, 24, 20)


def png(path, rows):
    def chunk(kind, data):
        c = kind + data
        return struct.pack(">I", len(data)) + c + struct.pack(">I", zlib.crc32(c) & 0xFFFFFFFF)

    raw = b"".join(b"\0" + bytes(v for px in row for v in px) for row in rows)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        f.write(chunk(b"IEND", b""))


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    rng = random.Random(12)
    # 40 glyphs: 4 columns x 6 rows of bits, each with at least 7 bits set.
    glyphs = []
    while len(glyphs) < 40:
        g = [[rng.random() < 0.45 for _ in range(4)] for _ in range(6)]
        if sum(map(sum, g)) >= 7:
            glyphs.append(g)
    img = [[PAPER] * W for _ in range(H)]

    def draw(g, x0, y0, scale, color):
        for r in range(6):
            for c in range(4):
                if g[r][c]:
                    for dy in range(scale):
                        for dx in range(scale):
                            x, y = x0 + c * scale + dx, y0 + r * scale + dy
                            if 0 <= x < W and 0 <= y < H:
                                img[y][x] = color

    margin = 28
    # The heading: larger glyphs, centred.
    head = [rng.randrange(len(glyphs)) for _ in range(12)]
    x = (W - len(head) * 15) // 2
    for k in head:
        draw(glyphs[k], x, margin, 3, HEAD)
        x += 15
    y = margin + 18 + 16
    # Paragraphs of text lines: cells 10 texels wide, lines 18 texels apart.
    while y + 12 <= H - margin:
        lines = rng.randint(3, 6)
        for li in range(lines):
            if y + 12 > H - margin:
                break
            x = margin + (20 if li == 0 else 0)
            end = W - margin - (rng.randint(40, 200) if li == lines - 1 else rng.randint(0, 12))
            while True:
                n = rng.randint(2, 8)
                if x + n * 10 > end:
                    break
                for _ in range(n):
                    draw(glyphs[rng.randrange(len(glyphs))], x, y, 2, INK)
                    x += 10
                x += 10  # the space
            y += 18
        y += 10  # between paragraphs
    png(sys.argv[1], img)


if __name__ == "__main__":
    main()
