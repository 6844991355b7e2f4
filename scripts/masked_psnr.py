#!/usr/bin/env python3
"""masked_psnr.py: PSNR against the reference over parts of a `lensmap compare` folder's images
(read with oiiotool --dumpdata; no Python packages needed).

  masked_psnr.py DIR [MODEL ...] [--rim N]   the glass silhouette's rim (covered pixels within N
                                             pixels, Euclidean between centres, of an uncovered
                                             one; default 4) against the interior
  masked_psnr.py DIR [MODEL ...] --rows A-B  the covered pixels of image rows A to B against the rest
  masked_psnr.py --changed BEFORE AFTER [MODEL]  the pixels whose MODEL image differs between two
                                             folders: each one's PSNR and mean angle (MODEL_angle.exr)

Covered: the reference's alpha > 0 (a scene of glass alone: its glass pixels). The peak: the
reference's largest RGB value over the covered pixels (compare's psnr_peak over the glass pixels).
"""
import math, re, subprocess, sys


def load(path):
    """(width, height, channel names, rows[y][x] = tuple of the channels)"""
    info = subprocess.run(['oiiotool', '--info', '-v', path], capture_output=True, text=True).stdout
    names = [c.strip() for c in re.search(r'channel list: (.*)', info).group(1).split(',')]
    lines = subprocess.run(['oiiotool', '--dumpdata', path], capture_output=True,
                           text=True).stdout.splitlines()
    w, h = map(int, re.search(r':\s+(\d+) x\s+(\d+)', lines[0]).groups())
    img = [[None] * w for _ in range(h)]
    for l in lines[1:]:
        m = re.match(r'\s*Pixel \((\d+), (\d+)\): (.*)', l)
        if m:
            img[int(m.group(2))][int(m.group(1))] = tuple(float(v) for v in m.group(3).split())
    return w, h, names, img


def psnr(img, ref, pixels, peak):
    sq = sum((img[y][x][c] - ref[y][x][c]) ** 2 for (x, y) in pixels for c in range(3))
    return 20 * math.log10(peak / math.sqrt(sq / (3 * len(pixels)))) if sq > 0 else float('inf')


def changed(before, after, model):
    w, h, _, ref = load(after + '/reference.exr')
    ib, ia = load(before + '/' + model + '.exr')[3], load(after + '/' + model + '.exr')[3]
    gb = load(before + '/' + model + '_angle.exr')[3]
    ga = load(after + '/' + model + '_angle.exr')[3]
    peak = max(max(ref[y][x][:3]) for y in range(h) for x in range(w) if ref[y][x][3] > 0)
    px = [(x, y) for y in range(h) for x in range(w) if ib[y][x][:3] != ia[y][x][:3]]
    if not px:
        print('no pixel differs')
        return
    mean = lambda g: sum(g[y][x][0] for x, y in px) / len(px)
    print('%d pixels differ: before %.2f dB %.1f deg, after %.2f dB %.1f deg' %
          (len(px), psnr(ib, ref, px, peak), mean(gb), psnr(ia, ref, px, peak), mean(ga)))


def main(args):
    if args and args[0] == '--changed':
        return changed(args[1], args[2], args[3] if len(args) > 3 else 'exact')
    rim, rows = 4.0, None
    if '--rim' in args:
        i = args.index('--rim'); rim = float(args[i + 1]); del args[i:i + 2]
    if '--rows' in args:
        i = args.index('--rows'); rows = tuple(int(v) for v in args[i + 1].split('-')); del args[i:i + 2]
    d, models = args[0], args[1:] or ['exact']
    w, h, names, ref = load(d + '/reference.exr')
    a = names.index('A')
    cov = [[ref[y][x][a] > 0 for x in range(w)] for y in range(h)]
    r = int(math.ceil(rim))
    inner, outer = [], []
    for y in range(h):
        for x in range(w):
            if not cov[y][x]:
                continue
            if rows:
                near = rows[0] <= y <= rows[1]
            else:
                near = any(0 <= x + dx < w and 0 <= y + dy < h and not cov[y + dy][x + dx]
                           for dy in range(-r, r + 1) for dx in range(-r, r + 1)
                           if dx * dx + dy * dy <= rim * rim)
            (outer if near else inner).append((x, y))
    peak = max(max(ref[y][x][:3]) for (x, y) in inner + outer)
    names2 = ('rows', 'rest') if rows else ('rim', 'interior')
    for m in models:
        img = load(d + '/' + m + '.exr')[3]
        p0, p1 = psnr(img, ref, outer, peak), psnr(img, ref, inner, peak)
        print('%s %s %d px %.2f dB %s %d px %.2f dB %s-%s %.2f dB' %
              (m, names2[0], len(outer), p0, names2[1], len(inner), p1, names2[0], names2[1], p0 - p1))


if __name__ == '__main__':
    main(sys.argv[1:])
