#!/usr/bin/python3
"""Writes data/ocio/filmic.spi1d: the tone curve of lensmap's "Filmic" view (docs/display.md).

Usage: make_filmic_lut.py OUTPUT.spi1d

lensmap's own curve (no third-party data or code; the file is CC0 like the script's output),
applied per channel after the config's inset matrix and before the sRGB encoding:

    f(x) = c * x^k / (x^k + m^k)   for x > 0,   f(x) = 0 for x <= 0

a Naka-Rushton (Michaelis-Menten) curve, the logistic in log2(x), normalised so that scene white
W maps to display white: c = (W^k + m^k) / W^k. Past W it goes on above 1 (towards c, 1.002):
the display clips those values, and lensmap counts them (out_of_range_clamped). k is the contrast (the toe's slope in log-log),
W = 64 (8.5 stops above middle grey) and m is chosen so that middle grey 0.18 stays 0.18, as the
plain sRGB view shows it: m^k = g^k W^k (1 - g) / (g W^k - g^k) with g = 0.18.

The LUT's input is log2(x) (the config's LogTransform before it) over [-16, 10], 4096 entries,
interpolated linearly; its output is display-linear, encoded afterwards by the config's sRGB curve.
Deterministic: the same bytes on every run.
"""

import math
import sys

K = 1.35          # contrast: the log-log slope in the shadows
WHITE = 64.0      # scene value shown as display white: 8.5 stops above middle grey
GREY = 0.18       # middle grey, kept
LOG_MIN, LOG_MAX = -16.0, 10.0
SIZE = 4096


def curve(x):
    if x <= 0.0:
        return 0.0
    wk, gk = WHITE ** K, GREY ** K
    mk = gk * wk * (1.0 - GREY) / (GREY * wk - gk)
    c = (wk + mk) / wk
    xk = x ** K
    return c * xk / (xk + mk)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    lines = ["Version 1", "From %.1f %.1f" % (LOG_MIN, LOG_MAX), "Length %d" % SIZE,
             "Components 1", "{"]
    for i in range(SIZE):
        t = LOG_MIN + (LOG_MAX - LOG_MIN) * i / (SIZE - 1)
        lines.append("    %.9g" % curve(2.0 ** t))
    lines.append("}")
    with open(sys.argv[1], "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
