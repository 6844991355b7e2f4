#!/usr/bin/env python3
"""The preparation's time on every bundled scene: `lensmap render --json`'s timings (docs/cli.md).

    bench/prepare_timings.py [LENSMAP] [--runs N] [--threads N] [--model M]

Renders each scene of data/scenes and data/gltf (with the courtyard map) once per run, uncached
(--no-cache) and cached (a fresh --cache-dir, warmed by one render first), and prints a Markdown
table of the fastest run's figures in milliseconds: load, prepare (total and its phases), frame,
write (wall-clock figures: they move with the machine's load), and the process's CPU time after
start-up over the frame's CPU time (steadier).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = os.path.join(ROOT, "data", "envmaps", "courtyard_512.exr")


def scenes():
    d = os.path.join(ROOT, "data", "scenes")
    out = [os.path.join(d, f) for f in sorted(os.listdir(d)) if f.endswith(".json")]
    g = os.path.join(ROOT, "data", "gltf")
    out += [os.path.join(g, f) for f in sorted(os.listdir(g)) if f.endswith(".glb")]
    return out


def run(exe, scene, out, extra):
    cmd = [exe, "render", scene, "-o", out, "--quiet", "--json"] + extra
    if scene.endswith(".glb"):
        cmd += ["--environment", ENV]
    r = subprocess.run(cmd, capture_output=True, text=True, check=True)
    j = json.loads(r.stdout.splitlines()[0])
    j["times"]["frame_cpu"] = j["cpu_seconds"]
    return j["times"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("lensmap", nargs="?", default=os.path.join(ROOT, "build", "lensmap"))
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--model", default="")
    a = ap.parse_args()
    extra = ["--threads", str(a.threads)] + (["--model", a.model] if a.model else [])
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out.exr")
        print("| scene | cache | load | phases of load over 1 ms | prepare "
              "| phases of prepare over 1 ms | frame | write | (process - startup) / frame, CPU |")
        print("|---|---|---|---|---|---|---|---|---|")
        for scene in scenes():
            cache = os.path.join(tmp, "cache-" + os.path.basename(scene))
            for mode, flags in (("none", ["--no-cache"]), ("warm", ["--cache-dir", cache])):
                if mode == "warm":
                    run(a.lensmap, scene, out, extra + flags)
                best = None
                for _ in range(a.runs):
                    t = run(a.lensmap, scene, out, extra + flags)
                    if best is None or t["process_cpu"] - t["startup"] < best["process_cpu"] - best["startup"]:
                        best = t
                p = best["prepare"]
                phases = ", ".join(f"{k} {1e3 * v:.0f}" for k, v in
                                   sorted(p.items(), key=lambda kv: -kv[1])
                                   if k != "total" and v >= 1e-3)
                lphases = ", ".join(f"{k} {1e3 * v:.0f}" for k, v in
                                    sorted(best["load"].items(), key=lambda kv: -kv[1])
                                    if k != "total" and v >= 1e-3)
                ratio = (best["process_cpu"] - best["startup"]) / max(best["frame_cpu"], 1e-9)
                print(f"| {os.path.relpath(scene, ROOT)} | {mode} | {1e3 * best['load']['total']:.0f} "
                      f"| {lphases} | {1e3 * p['total']:.0f} | {phases} | {1e3 * best['frame']:.0f} "
                      f"| {1e3 * best['write']:.0f} | {ratio:.2f} |")
                sys.stdout.flush()


if __name__ == "__main__":
    main()
