#!/usr/bin/env python3
"""lensmap against a path tracer (Mitsuba 3) at equal error: a glass ball in a lat-long map.

The same scene in both renderers: a glass ball (Mitsuba `dielectric`, int_ior 1.5, ext_ior 1.0;
lensmap `glass` ior 1.5 on its `sphere` primitive, whose curvature is exact) in the same lat-long
HDR map, 320x240, the same pinhole camera. The script

1. proves that the two agree on the conventions: the environment alone, rendered by both, must
   match to at least --min-env-psnr dB (and shows what each convention would cost if mapped
   wrongly);
2. renders a converged Mitsuba reference (--reference-spp, cached on disk by a hash of the scene);
3. renders the ball with lensmap under each model (--models) at a few spp (--lensmap-spp) and
   measures PSNR against the reference over the whole image and over the ball's pixels;
4. renders with Mitsuba at 1, 2, 4, ... spp, timing the render call alone (scene loaded), until past
   the best lensmap PSNR, and interpolates (PSNR against log time) the time and spp at which
   Mitsuba reaches each lensmap PSNR;
5. times lensmap's whole process (median of --runs runs: start-up, preparation, render and EXR
   output, what a user of the command waits for) and reads its frame time (`--json` "seconds");
6. measures how much of the gap comes from how Fresnel is handled (lensmap raytrace with and
   without --fresnel-split, glass without Fresnel) against how much from the lens models.

Every timing is at each thread count of --threads, the same for both renderers. Output: a table on
stdout and DIR/pathtracer_compare.json. Not a test: when mitsuba (pip install mitsuba) or numpy is
not importable it says so and exits 0.

    python3 bench/pathtracer_compare.py --lensmap build/lensmap --out /tmp/ptc --threads 1,2

Conventions (found by the environment-only check; the script maps them, lensmap is unchanged):
- lat-long orientation: both put +Z at the image centre, +X at 1/4 of the width, +Y up (lensmap's
  default `exr` convention is Mitsuba's envmap's: u = atan2(x, -z) / 2 pi + 1/2, v = acos(y) / pi).
- rotation: lensmap's environment `rotate [x, y, z, deg]` looks the map up at R^T d, as Mitsuba's
  emitter `to_world` rotate(axis, deg) does; both right-handed.
- camera: lensmap's `vfov_deg` is vertical: Mitsuba's `perspective` needs fov_axis 'y' (its
  default is 'x'). Both are right-handed, +Y up, image row 0 at the top; Mitsuba's look_at gives
  the same, unmirrored image.
- pixels: lensmap integrates a box over each pixel (1 spp: the pixel centre, else a jittered grid):
  Mitsuba needs the `box` reconstruction filter (its default `gaussian` spreads samples over
  neighbours).
- the map's filtering: both are bilinear with texel centres at (c + 1/2) / W across, but Mitsuba's
  rows lie at v = r / (H - 1) (the first and last rows on the poles) where lensmap's lie at
  (r + 1/2) / H and cross over the poles half a turn away. Mitsuba therefore gets a map of 2H + 1
  rows: lensmap's rows at the odd rows, the means of neighbours between them and the mean of the
  first (last) row with itself half a turn away on the poles, on which Mitsuba's bilinear lookup
  is exactly lensmap's.
- negative texels (the bundled 512x256 courtyard has some, from its Lanczos downsampling) are
  clamped to 0 in the copy both renderers read: Mitsuba warns on every negative sample.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import platform
import shlex
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# The scene, one description for both renderers.
SCENE = {
    "width": 320,
    "height": 240,
    "vfov_deg": 40.0,
    "position": [0.0, 0.5, 4.0],
    "look_at": [0.0, 0.0, 0.0],
    "up": [0.0, 1.0, 0.0],
    "env_rotate": [0.0, 1.0, 0.0, 150.0],
    "radius": 1.0,
    "ior": 1.5,
    "subdivisions": 6,  # lensmap's icosphere: 81920 triangles
}
REFERENCE_SEED = 1 << 20  # the timed renders use seeds 1, 2, ...: independent of the reference


def parse_list(text, kind=int):
    return [kind(x) for x in text.split(",") if x.strip()]


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--lensmap", default=str(ROOT / "build" / "lensmap"), help="lensmap binary")
    p.add_argument("--out", default="pathtracer_compare", help="output folder")
    p.add_argument("--threads", default="1,2",
                   help="thread counts, comma-separated (both renderers)")
    p.add_argument("--reference-spp", type=int, default=4096, help="Mitsuba reference spp")
    p.add_argument("--envmap", default=str(ROOT / "data" / "envmaps" / "courtyard_512.exr"))
    p.add_argument("--models", default="thin,paraxial,exact,raytrace",
                   help="lensmap models; raytrace+split is raytrace --fresnel-split")
    p.add_argument("--lensmap-spp", default="1,4,16")
    p.add_argument("--runs", type=int, default=10, help="lensmap process runs per row (median)")
    p.add_argument("--mitsuba-runs", type=int, default=3,
                   help="Mitsuba renders per spp (median time)")
    p.add_argument("--mitsuba-max-spp", type=int, default=1024)
    p.add_argument("--mitsuba-sampler", default="multijitter",
                   help="Mitsuba sampler: multijitter (stratified for any spp; +5 dB over "
                   "independent at 16 spp here), independent, stratified, ldsampler, ...")
    p.add_argument("--max-depth", type=int, default=16,
                   help="interfaces per path: lensmap raytrace --max-depth, Mitsuba max_depth + 1")
    p.add_argument("--check-spp", type=int, default=256,
                   help="spp of the environment-only check (its wrong mappings at a quarter)")
    p.add_argument("--min-env-psnr", type=float, default=60.0)
    p.add_argument("--no-fresnel-study", action="store_true")
    p.add_argument("--cache-dir", default=None, help="reference cache (default OUT/cache)")
    return p.parse_args(argv)


# ---- small helpers ------------------------------------------------------------------------------


def psnr(img, ref, mask=None):
    """PSNR (dB) of linear RGB, peak = the reference's largest value in the region (as lensmap
    compare's psnr_db)."""
    import numpy as np

    a, b = (img, ref) if mask is None else (img[mask], ref[mask])
    mse = float(np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2))
    peak = float(b.max())
    return math.inf if mse == 0 else 10.0 * math.log10(peak * peak / mse), mse


def mse_to_psnr(mse, peak):
    return math.inf if mse == 0 else 10.0 * math.log10(peak * peak / mse)


def machine():
    info = {"node": platform.node(), "system": platform.platform(), "cpus": os.cpu_count()}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                info["cpu"] = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    info["loadavg"] = list(os.getloadavg())
    return info


def run_timed(cmd):
    """Runs cmd; returns (wall seconds, stdout). Exits on failure."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out, err = proc.communicate()
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"failed ({proc.returncode}): {shlex.join(cmd)}\n{err.decode(errors='replace')}")
    return wall, out.decode()


def child_cpu():
    r = os.times()
    return r.children_user + r.children_system


# ---- the scene in lensmap and in Mitsuba --------------------------------------------------------


def lensmap_scene(env_path, ball=True, fresnel=True):
    s = SCENE
    scene = {
        "camera": {"position": s["position"], "look_at": s["look_at"], "up": s["up"],
                   "vfov_deg": s["vfov_deg"], "width": s["width"], "height": s["height"]},
        "environment": {"image": str(env_path), "layout": "latlong", "rotate": s["env_rotate"]},
        "objects": [],
        "render": {"spp": 1, "model": "exact", "near_field": "off"},
    }
    if ball:
        glass = {"ior": s["ior"]}
        if not fresnel:
            glass["fresnel"] = False
        scene["objects"].append({"name": "ball",
                                 "mesh": {"sphere": {"radius": s["radius"],
                                                     "subdivisions": s["subdivisions"]}},
                                 "material": {"glass": glass}})
    return scene


def mitsuba_env_rows(rgb):
    """lensmap's H x W map as the 2H + 1 rows on which Mitsuba's bilinear envmap lookup (rows at
    v = r / (rows - 1)) equals lensmap's (rows at (r + 1/2) / H, crossing the poles)."""
    import numpy as np

    h, w, _ = rgb.shape
    out = np.empty((2 * h + 1, w, 3), np.float32)
    out[1::2] = rgb
    out[2:-1:2] = 0.5 * (rgb[:-1] + rgb[1:])
    out[0] = 0.5 * (rgb[0] + np.roll(rgb[0], -(w // 2), axis=0))
    out[-1] = 0.5 * (rgb[-1] + np.roll(rgb[-1], -(w // 2), axis=0))
    return out


def mitsuba_scene(mi, env_rgb, ball=True, spp=1, sampler="independent", max_depth=17,
                  fov_axis="y", rotate=True, remap_rows=True, mirror_map=False, half_pixel=False):
    """The scene in Mitsuba; the keywords after max_depth map a convention wrongly on purpose
    (env_check)."""
    import numpy as np

    s = SCENE
    T = mi.ScalarTransform4f
    if mirror_map:
        env_rgb = env_rgb[:, ::-1]
    data = mitsuba_env_rows(env_rgb) if remap_rows else np.ascontiguousarray(env_rgb)
    emitter = {"type": "envmap", "bitmap": mi.Bitmap(data)}
    if rotate:
        emitter["to_world"] = T().rotate(s["env_rotate"][:3], s["env_rotate"][3])
    d = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": max_depth},
        "sensor": {
            "type": "perspective", "fov_axis": fov_axis, "fov": s["vfov_deg"],
            "to_world": T().look_at(origin=s["position"], target=s["look_at"], up=s["up"]),
            "film": {"type": "hdrfilm", "width": s["width"], "height": s["height"],
                     "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": sampler, "sample_count": spp},
        },
        "emitter": emitter,
    }
    if half_pixel:  # the image moved by half a pixel right and down
        d["sensor"]["principal_point_offset_x"] = -0.5 / s["width"]
        d["sensor"]["principal_point_offset_y"] = -0.5 / s["height"]
    if ball:
        d["ball"] = {"type": "sphere", "radius": s["radius"], "center": [0.0, 0.0, 0.0],
                     "bsdf": {"type": "dielectric", "int_ior": s["ior"], "ext_ior": 1.0}}
    return mi.load_dict(d)


def ball_mask(sub=8):
    """Pixels of which any of sub x sub sample positions sees the (true) sphere, by lensmap's camera
    (camera.cpp: nx = 2 sx / W - 1, ny = 1 - 2 sy / H, vertical field of view)."""
    import numpy as np

    s = SCENE
    w, h = s["width"], s["height"]
    pos, at, up = (np.array(s[k], np.float64) for k in ("position", "look_at", "up"))
    fwd = (at - pos) / np.linalg.norm(at - pos)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    upv = np.cross(right, fwd)
    ty = math.tan(math.radians(s["vfov_deg"]) / 2)
    tx = ty * w / h
    off = (np.arange(sub) + 0.5) / sub
    sx = (np.arange(w)[:, None] + off[None, :]).reshape(-1)
    sy = (np.arange(h)[:, None] + off[None, :]).reshape(-1)
    nx = 2 * sx / w - 1
    ny = 1 - 2 * sy / h
    d = (fwd[None, None, :] + (ny[:, None, None] * ty) * upv[None, None, :] +
         (nx[None, :, None] * tx) * right[None, None, :])
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    # |pos + t d|^2 = r^2 has a real root in front of the camera.
    b = d @ pos
    c = pos @ pos - s["radius"] ** 2
    hit = (b * b - c > 0) & (b < 0)
    cover = hit.reshape(h, sub, w, sub).mean(axis=(1, 3))
    return cover > 0, cover


# ---- lensmap ----------------------------------------------------------------------------------


def lensmap_cmd(args, scene_path, model, spp, threads, out_exr, extra=()):
    split = model == "raytrace+split"
    model = "raytrace" if split else model
    cmd = [args.lensmap, "render", str(scene_path), "-o", str(out_exr), "--spp", str(spp),
           "--threads", str(threads), "--model", model, "--pixel-type", "float", "--quiet",
           "--json"]
    if model == "raytrace":
        cmd += ["--max-depth", str(args.max_depth)]
    if split:
        cmd += ["--fresnel-split"]
    return cmd + list(extra)


class EnoughThreadsForExr:
    """Mitsuba 3.9's EXR reader and writer hang with a thread pool of one (dr.set_thread_count(1),
    the 1-thread timings): they run with at least two."""

    def __enter__(self):
        import drjit as dr

        self.n = dr.thread_count()
        if self.n < 2:
            dr.set_thread_count(2)

    def __exit__(self, *exc):
        import drjit as dr

        dr.set_thread_count(self.n)


def read_rgb(mi, path):
    import numpy as np

    with EnoughThreadsForExr():
        return np.array(mi.Bitmap(str(path)), dtype=np.float32)[:, :, :3]


def write_exr(mi, rgb, path):
    import numpy as np

    with EnoughThreadsForExr():
        mi.Bitmap(np.ascontiguousarray(rgb)).write(str(path))


def time_lensmap(cmd, runs):
    """Whole-process wall time (median and min of `runs`, after one warm-up), the child's CPU time
    and the frame time lensmap reports (--json "seconds", median)."""
    run_timed(cmd)  # warm-up: page cache, curvature cache
    walls, cpus, frames, frame_cpus = [], [], [], []
    for _ in range(runs):
        c0 = child_cpu()
        wall, out = run_timed(cmd)
        cpus.append(child_cpu() - c0)
        walls.append(wall)
        frames.append(json.loads(out)["seconds"])
        frame_cpus.append(json.loads(out)["cpu_seconds"])
    return {"process_median_s": statistics.median(walls), "process_min_s": min(walls),
            "process_cpu_median_s": statistics.median(cpus),
            "frame_median_s": statistics.median(frames), "frame_min_s": min(frames),
            "frame_cpu_median_s": statistics.median(frame_cpus), "json": json.loads(out)}


# ---- Mitsuba ----------------------------------------------------------------------------------


def render_mitsuba(mi, scene, spp, seed):
    """One render call, timed alone; returns (image, wall seconds, process CPU seconds)."""
    import numpy as np

    c0 = time.process_time()
    t0 = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=seed)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    return np.array(img, dtype=np.float32)[:, :, :3], wall, cpu


def mitsuba_curve(mi, scene, ref, mask, targets, args, log):
    """Mitsuba at 1, 2, 4, ... spp until past both targets (whole image, ball) or the cap."""
    import numpy as np

    peak_all, peak_ball = float(ref.max()), float(ref[mask].max())
    render_mitsuba(mi, scene, 1, 0)  # warm-up
    curve, seed, spp = [], 1, 1
    while spp <= args.mitsuba_max_spp:
        walls, cpus, mse_all, mse_ball = [], [], [], []
        for _ in range(args.mitsuba_runs):
            img, wall, cpu = render_mitsuba(mi, scene, spp, seed)
            seed += 1
            walls.append(wall)
            cpus.append(cpu)
            diff = (img.astype(np.float64) - ref) ** 2
            mse_all.append(float(diff.mean()))
            mse_ball.append(float(diff[mask].mean()))
        row = {"spp": spp, "seconds_median": statistics.median(walls), "seconds_min": min(walls),
               "cpu_median_s": statistics.median(cpus),
               "psnr_all_db": mse_to_psnr(statistics.mean(mse_all), peak_all),
               "psnr_ball_db": mse_to_psnr(statistics.mean(mse_ball), peak_ball)}
        curve.append(row)
        log(f"  mitsuba {spp:5d} spp  {row['seconds_median']:8.3f} s  "
            f"all {row['psnr_all_db']:6.2f} dB  ball {row['psnr_ball_db']:6.2f} dB")
        if row["psnr_all_db"] > targets[0] and row["psnr_ball_db"] > targets[1]:
            break
        spp *= 2
    return curve


def equal_error(curve, key, target, time_key="seconds_median"):
    """Time and spp at which Mitsuba reaches `target` dB: PSNR interpolated linearly against
    log time (and log spp) between the two measured points around it. None past the curve; the
    1-spp point (flagged) when even 1 spp is better."""
    pts = [(c[key], c[time_key], c["spp"]) for c in curve]
    if not pts:
        return None
    if target <= pts[0][0]:
        return {"seconds": pts[0][1], "spp": pts[0][2], "bound": "at_most"}
    for (p0, t0, s0), (p1, t1, s1) in zip(pts, pts[1:]):
        if p0 <= target <= p1 and p1 > p0:
            f = (target - p0) / (p1 - p0)
            return {"seconds": math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0))),
                    "spp": math.exp(math.log(s0) + f * (math.log(s1) - math.log(s0))),
                    "bound": "interpolated"}
    # Non-monotone noise: take the first point at or past the target.
    for p, t, s in pts:
        if p >= target:
            return {"seconds": t, "spp": s, "bound": "first_past"}
    return None


# ---- the run ----------------------------------------------------------------------------------


def env_check(mi, args, env_rgb, env_path, out, log):
    """The environment alone in both renderers, and what each convention would cost if mapped
    wrongly."""
    scene_path = out / "env_only.json"
    scene_path.write_text(json.dumps(lensmap_scene(env_path, ball=False), indent=1))
    exr = out / "lensmap_env_only.exr"
    run_timed(lensmap_cmd(args, scene_path, "exact", args.check_spp, 0, exr))
    lens = read_rgb(mi, exr)
    variants = {
        "as mapped": {},
        "map rows not remapped (Mitsuba's rows at r / (H - 1))": {"remap_rows": False},
        "field of view horizontal (Mitsuba's default fov_axis x)": {"fov_axis": "x"},
        "environment not rotated": {"rotate": False},
        "map mirrored (+X at 3/4 of the width: cmft's convention)": {"mirror_map": True},
        "pixel centres half a pixel off": {"half_pixel": True},
    }
    result = {}
    for name, kw in variants.items():
        spp = args.check_spp if not kw else max(1, args.check_spp // 4)
        scene = mitsuba_scene(mi, env_rgb, ball=False, spp=spp, sampler=args.mitsuba_sampler,
                              **kw)
        img, _, _ = render_mitsuba(mi, scene, spp, 7)
        result[name] = psnr(img, lens)[0]
        log(f"  environment only, {name}: {result[name]:.1f} dB")
    return {"spp": args.check_spp, "psnr_db": result["as mapped"], "variants": result}


def reference(mi, args, env_rgb, cache_dir, threads, log):
    import numpy as np
    import drjit as dr

    key = json.dumps({"scene": SCENE, "env": hashlib.sha256(env_rgb.tobytes()).hexdigest(),
                      "mitsuba": mi.__version__, "spp": args.reference_spp,
                      "sampler": args.mitsuba_sampler, "max_depth": args.max_depth + 1,
                      "seed": REFERENCE_SEED}, sort_keys=True)
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    path = cache_dir / f"reference-{digest}.exr"
    meta = cache_dir / f"reference-{digest}.json"
    if path.exists() and meta.exists():
        log(f"reference: cached {path}")
        info = json.loads(meta.read_text())
        info["cached"] = True
        return read_rgb(mi, path), info
    log(f"reference: Mitsuba {args.reference_spp} spp on {threads} threads ...")
    dr.set_thread_count(threads)
    scene = mitsuba_scene(mi, env_rgb, spp=args.reference_spp, sampler=args.mitsuba_sampler,
                          max_depth=args.max_depth + 1)
    img, wall, _ = render_mitsuba(mi, scene, args.reference_spp, REFERENCE_SEED)
    cache_dir.mkdir(parents=True, exist_ok=True)
    write_exr(mi, img, path)
    info = {"spp": args.reference_spp, "seconds": wall, "threads": threads, "file": str(path),
            "key": json.loads(key)}
    meta.write_text(json.dumps(info, indent=1))
    info["cached"] = False
    return read_rgb(mi, path), info


def fresnel_study(mi, args, env_path, ref, mask, out, spp, log):
    """How glass's Fresnel is handled, against the lens models: each lensmap variant's PSNR
    against the Mitsuba reference and against lensmap's own raytrace."""
    nf_path = out / "ball_nofresnel.json"
    nf_path.write_text(json.dumps(lensmap_scene(env_path, fresnel=False), indent=1))
    ball_path = out / "ball.json"
    variants = [
        ("raytrace, Fresnel at the entry (lensmap's default)", ball_path, "raytrace", ()),
        ("raytrace --fresnel-split (every interface, physically complete)", ball_path, "raytrace",
         ("--fresnel-split",)),
        ("raytrace, no Fresnel", nf_path, "raytrace", ()),
        ("exact, Fresnel at the entry", ball_path, "exact", ()),
        ("exact, no Fresnel", nf_path, "exact", ()),
        ("paraxial, Fresnel at the entry", ball_path, "paraxial", ()),
        ("thin, Fresnel at the entry", ball_path, "thin", ()),
    ]
    images, rows = {}, []
    for i, (name, scene_path, model, extra) in enumerate(variants):
        exr = out / f"fresnel_{i}.exr"
        run_timed(lensmap_cmd(args, scene_path, model, spp, 0, exr, extra))
        images[name] = read_rgb(mi, exr)
    rt = images[variants[0][0]]
    for name, _, _, _ in variants:
        img = images[name]
        pa, ma = psnr(img, ref)
        pb, mb = psnr(img, ref, mask)
        ra, _ = psnr(img, rt)
        rb, _ = psnr(img, rt, mask)
        rows.append({"variant": name, "spp": spp, "psnr_all_db": pa, "psnr_ball_db": pb,
                     "mse_ball": mb, "psnr_vs_raytrace_all_db": ra,
                     "psnr_vs_raytrace_ball_db": rb})
        log(f"  {name:66s} ball {pb:6.2f} dB vs Mitsuba, {rb:6.2f} dB vs raytrace")
    # exact's MSE over the ball split into its parts: the lens model (exact against raytrace,
    # both with Fresnel at the entry only), Fresnel's handling (entry only against every
    # interface) and what is left (the reference's noise, the icosphere's facets, sampling).
    mse = {r["variant"]: r["mse_ball"] for r in rows}
    m_exact, m_rt, m_split = (mse[variants[i][0]] for i in (3, 0, 1))
    shares = {"lens_model": (m_exact - m_rt) / m_exact, "fresnel": (m_rt - m_split) / m_exact,
              "rest": m_split / m_exact}
    log("  share of exact's MSE over the ball: " +
        ", ".join(f"{k} {100 * v:.0f}%" for k, v in shares.items()))
    return {"spp": spp, "variants": rows, "exact_mse_shares": shares}


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        import numpy as np
        import mitsuba as mi
        import drjit as dr
    except ImportError as e:
        print(f"pathtracer_compare: skipped, {e.name} is not importable "
              "(pip install mitsuba numpy, in a venv)")
        return 0
    mi.set_variant("scalar_rgb")
    mi.set_log_level(mi.LogLevel.Error)
    if not Path(args.lensmap).exists():
        sys.exit(f"pathtracer_compare: no lensmap binary at {args.lensmap}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cache_dir = Path(args.cache_dir) if args.cache_dir else out / "cache"
    threads_list = parse_list(args.threads)
    models = parse_list(args.models, str)
    spps = parse_list(args.lensmap_spp)

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    report = {"command": shlex.join([sys.executable, *sys.argv]), "machine": machine(),
              "versions": {"mitsuba": mi.__version__, "variant": "scalar_rgb",
                           "lensmap": subprocess.run([args.lensmap, "--version"],
                                                     capture_output=True,
                                                     text=True).stdout.strip(),
                           "lensmap_binary": str(Path(args.lensmap).resolve())},
              "scene": SCENE, "settings": {k: v for k, v in vars(args).items()}}

    # The map both renderers read: RGB float, negative texels clamped to 0.
    raw = read_rgb(mi, args.envmap)
    env_rgb = np.ascontiguousarray(np.maximum(raw, 0.0))
    env_path = out / "envmap.exr"
    write_exr(mi, env_rgb, env_path)
    report["envmap"] = {"source": args.envmap, "size": [raw.shape[1], raw.shape[0]],
                        "negative_texels_clamped": int((raw < 0).any(axis=2).sum()),
                        "file": str(env_path)}

    log("conventions: the environment alone in both renderers")
    dr.set_thread_count(max(threads_list))
    report["conventions"] = env_check(mi, args, env_rgb, env_path, out, log)
    if report["conventions"]["psnr_db"] < args.min_env_psnr:
        (out / "pathtracer_compare.json").write_text(json.dumps(report, indent=1))
        sys.exit(f"pathtracer_compare: the environment alone differs "
                 f"({report['conventions']['psnr_db']:.1f} dB < {args.min_env_psnr}): "
                 "the conventions do not match")

    ref, report["reference"] = reference(mi, args, env_rgb, cache_dir, max(threads_list), log)
    mask, _ = ball_mask()
    report["mask"] = {"ball_pixels": int(mask.sum()), "pixels": int(mask.size)}
    ball_path = out / "ball.json"
    ball_path.write_text(json.dumps(lensmap_scene(env_path), indent=1))

    # lensmap's images do not depend on the thread count: render and measure them once.
    images = {}
    lens_rows = []
    for model in models:
        for spp in spps:
            exr = out / f"lensmap_{model}_{spp}.exr"
            run_timed(lensmap_cmd(args, ball_path, model, spp, 0, exr))
            img = read_rgb(mi, exr)
            images[(model, spp)] = img
            pa, _ = psnr(img, ref)
            pb, _ = psnr(img, ref, mask)
            lens_rows.append({"model": model, "spp": spp, "psnr_all_db": pa, "psnr_ball_db": pb})
    best = (max(r["psnr_all_db"] for r in lens_rows), max(r["psnr_ball_db"] for r in lens_rows))
    report["lensmap_psnr"] = lens_rows

    report["runs"] = []
    for threads in threads_list:
        log(f"threads {threads}: lensmap, {args.runs} process runs per row")
        rows = []
        for r in lens_rows:
            cmd = lensmap_cmd(args, ball_path, r["model"], r["spp"], threads,
                              out / f"timed_{r['model']}_{r['spp']}.exr")
            t = time_lensmap(cmd, args.runs)
            row = dict(r, **{k: v for k, v in t.items() if k != "json"})
            row["fallbacks"] = t["json"].get("fallbacks")
            rows.append(row)
            log(f"  lensmap {r['model']:9s} {r['spp']:3d} spp  frame {row['frame_median_s']:.3f} s"
                f"  process {row['process_median_s']:.3f} s")
        log(f"threads {threads}: Mitsuba render calls")
        dr.set_thread_count(threads)
        scene = mitsuba_scene(mi, env_rgb, spp=1, sampler=args.mitsuba_sampler,
                              max_depth=args.max_depth + 1)
        curve = mitsuba_curve(mi, scene, ref, mask, best, args, log)
        for row in rows:
            for region in ("all", "ball"):
                e = equal_error(curve, f"psnr_{region}_db", row[f"psnr_{region}_db"])
                row[f"mitsuba_{region}"] = e
                if e:
                    e["x_frame"] = e["seconds"] / row["frame_median_s"]
                    e["x_process"] = e["seconds"] / row["process_median_s"]
                    # CPU seconds (user + system) of both: steadier than wall time on a shared
                    # machine; on one thread the same ratio.
                    c = equal_error(curve, f"psnr_{region}_db", row[f"psnr_{region}_db"],
                                    "cpu_median_s")
                    e["cpu_seconds"] = c["seconds"]
                    # (--model raytrace reports cpu_seconds 0 in its --json)
                    e["x_frame_cpu"] = (c["seconds"] / row["frame_cpu_median_s"]
                                        if row["frame_cpu_median_s"] > 0 else None)
                    e["x_process_cpu"] = c["seconds"] / row["process_cpu_median_s"]
        s2 = [c for c in curve if c["spp"] == 1]
        run = {"threads": threads, "lensmap": rows, "mitsuba": curve}
        if s2:
            # The reference's own noise: MSE(N spp against it) = s2 / N + s2 / N_ref for
            # independent samples (less with stratified ones, so this floor is a lower bound), the
            # 1-spp renders give s2. Equal MSE against this reference is equal MSE against the
            # truth: its noise adds to both sides.
            run["reference_floor_ball_db"] = (s2[0]["psnr_ball_db"] +
                                              10 * math.log10(args.reference_spp + 1))
            run["reference_floor_all_db"] = (s2[0]["psnr_all_db"] +
                                             10 * math.log10(args.reference_spp + 1))
        report["runs"].append(run)

    if not args.no_fresnel_study:
        log("Fresnel: lensmap's variants at the highest spp")
        report["fresnel"] = fresnel_study(mi, args, env_path, ref, mask, out, max(spps), log)
    report["machine"]["loadavg_end"] = list(os.getloadavg())
    (out / "pathtracer_compare.json").write_text(json.dumps(report, indent=1))
    print_table(report)
    return 0


def fmt_e(e, key, width, digits):
    if not e:
        return " " * (width - 1) + "-"
    v = e[key]
    s = f"{v:.{digits}f}"
    if e["bound"] == "at_most":
        s = "<" + s
    return s.rjust(width)


def print_table(report):
    c = report["conventions"]
    print(f"lensmap {report['versions']['lensmap']} against Mitsuba {report['versions']['mitsuba']}"
          f" (scalar_rgb), glass ball {SCENE['width']}x{SCENE['height']}")
    print(f"environment alone: {c['psnr_db']:.1f} dB between the two renderers ({c['spp']} spp)")
    ref = report["reference"]
    print(f"reference: Mitsuba {ref['spp']} spp; ball pixels {report['mask']['ball_pixels']}")
    for run in report["runs"]:
        print(f"\nthreads {run['threads']}: Mitsuba time to equal PSNR (render call alone) against"
              f" lensmap's frame (--json seconds) and process (median) times")
        if "reference_floor_ball_db" in run:
            print(f"  (the reference's own noise, from Mitsuba's 1-spp variance over its spp: "
                  f">= {run['reference_floor_all_db']:.1f} dB all, "
                  f">= {run['reference_floor_ball_db']:.1f} dB ball)")
        print(f"{'model':14s} {'spp':>3s} {'dB all':>6s} {'dB ball':>7s} {'frame s':>7s} "
              f"{'proc s':>6s} | {'Mi s':>6s} {'Mi spp':>6s} {'x frm':>5s} {'x proc':>6s} |"
              f" {'Mi s':>6s} {'Mi spp':>6s} {'x frm':>5s} {'x proc':>6s}")
        print(f"{'':43s}| {'whole image':^27s} | {'ball pixels':^27s}")
        for r in run["lensmap"]:
            line = (f"{r['model']:14s} {r['spp']:3d} {r['psnr_all_db']:6.2f} "
                    f"{r['psnr_ball_db']:7.2f} {r['frame_median_s']:7.3f} "
                    f"{r['process_median_s']:6.3f} |")
            for region in ("all", "ball"):
                e = r[f"mitsuba_{region}"]
                line += (f" {fmt_e(e, 'seconds', 6, 3)} {fmt_e(e, 'spp', 6, 1)}"
                         f" {fmt_e(e, 'x_frame', 5, 1)} {fmt_e(e, 'x_process', 6, 2)} |")
            print(line.rstrip("|").rstrip())
        print("Mitsuba: " + ", ".join(f"{m['spp']} spp {m['seconds_median']:.3f} s "
                                      f"{m['psnr_ball_db']:.1f} dB" for m in run["mitsuba"]))
    if "fresnel" in report:
        print("\nFresnel and the models (PSNR over the ball):")
        f = report["fresnel"]
        for r in f["variants"]:
            print(f"  {r['variant']:66s} {r['psnr_ball_db']:6.2f} dB vs Mitsuba, "
                  f"{r['psnr_vs_raytrace_ball_db']:6.2f} dB vs raytrace")
        print(f"  exact's MSE over the ball ({f['spp']} spp): " +
              ", ".join(f"{k} {100 * v:.0f}%" for k, v in f["exact_mse_shares"].items()))


if __name__ == "__main__":
    sys.exit(main())
