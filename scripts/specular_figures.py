#!/usr/bin/python3
"""Prints docs/performance.md's table "Specular scenes (session 13)": lensmap compare on the
bundled near-field and series scenes, every model with and without the near field against the
reference, PSNR (dB) over the glass pixels, the mirror pixels and issue 29's pixel groups
(second_specular, glass_behind_glass), with each group's pixel count.

Usage: specular_figures.py LENSMAP [SCENE.json ...] [--models LIST] [--threads N]

Without scenes, the ones the table lists. Each compare runs once (--runs 1) into a temporary
folder; the figures do not depend on the timing.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

SCENES = [
    "compare_nf_balls_apart.json",
    "compare_nf_glass_mirror.json",
    "compare_nf_marble_magnifier.json",
    "compare_nf_glass_floor.json",
    "compare_nf_mirror_ball.json",
    "compare_nf_magnifier.json",
    "compare_series_two_balls.json",
    "compare_series_water.json",
    "compare_wine_glass.json",
]
GROUPS = ["second_specular", "glass_behind_glass"]


def db(v):
    return "-" if v is None else "inf" if v == float("inf") else "%.1f" % v


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("lensmap")
    ap.add_argument("scenes", nargs="*")
    ap.add_argument("--models", default="none,thin,paraxial,exact,mirror")
    ap.add_argument("--threads", default="2")
    a = ap.parse_args()
    here = os.path.dirname(os.path.abspath(__file__))
    scenes = a.scenes or [os.path.join(here, "..", "data", "scenes", s) for s in SCENES]
    print("| scene | pixels: glass / mirror / 2nd specular / glass behind glass | model | glass | "
          "mirror | 2nd specular | glass behind glass |")
    print("|---|---|---|---|---|---|---|")
    for scene in scenes:
        with tempfile.TemporaryDirectory() as tmp:
            r = subprocess.run([a.lensmap, "compare", scene, "--models", a.models, "--runs", "1",
                                "--threads", a.threads, "--json", "--quiet", "-o",
                                os.path.join(tmp, "out")], capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(scene + ": " + r.stderr)
            j = json.loads(r.stdout)
        counts = " / ".join(str(j.get(k, 0)) for k in
                            ["glass_pixels", "mirror_pixels"] + [g + "_pixels" for g in GROUPS])
        name = "`" + os.path.basename(scene)[:-5] + "`"
        for row in j["models"]:
            label = row["model"] + ("+nf" if row.get("near_field") else "")
            cells = [db(row["psnr_db"]) if j["glass_pixels"] else "-",
                     db(row.get("mirror_psnr_db")) if j.get("mirror_pixels") else "-"]
            cells += [db(row.get(g + "_psnr_db")) for g in GROUPS]
            print("| %s | %s | %s | %s |" % (name, counts, label, " | ".join(cells)))
            name = counts = ""


if __name__ == "__main__":
    main()
