#!/usr/bin/env python3
"""A seeded mutation campaign against the lensmap executable.

Takes the bundled scenes, meshes, images and command lines, mutates them (seeded, so a run can be
repeated case by case) and runs `lensmap` on each mutant. Every case must end in one of:
  - exit 0, with every output it was asked for complete (and, for an EXR, finite), or
  - exit 1 or 2 with a message on stderr (`lensmap ERROR: ...` or a usage message) and no output
    file left behind, no temporary beside it.
Anything else is a finding, counted per kind:
  crash             a signal, a sanitizer report, or an exit code other than 0, 1, 2
  hang              no exit within the time limit
  internal_error    "internal error" on stderr (an exception nobody turned into a message)
  silent_accept     exit 0 on a mutant that must be refused (duplicate key, NUL in a path, ...)
  partial_output    a failed case left an output or a temporary file
  bad_output        exit 0 but an output missing, empty, or with NaN/Inf pixels
  device_clobbered  an output named a device and the device node was replaced

Usage: mutation_campaign.py --exe build/lensmap [--cases 1500] [--seed 1] [--jobs 2]
                            [--timeout 60] [--keep DIR] [--json]
Exit code 0 when there are no findings, 1 otherwise.
"""
import argparse
import concurrent.futures as futures
import json
import os
import random
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tests/cmd/ -> the tree
DATA = os.path.join(ROOT, "data")

KINDS = ["crash", "hang", "internal_error", "silent_accept", "partial_output", "bad_output",
         "device_clobbered"]

# ---- Seeds ---------------------------------------------------------------------------------------

SMALL_CAMERA = {"position": [0, 0.8, 4], "look_at": [0, 0.3, 0], "up": [0, 1, 0],
                "vfov_deg": 45, "width": 24, "height": 18}


def seed_scenes():
    """Small scenes covering every material, mesh kind, lens source and environment option."""
    env = {"image": "envmaps/studio.exr", "layout": "latlong", "rotate": [0, 1, 0, 30],
           "intensity": 1.0}
    glass_ball = {"name": "ball", "mesh": {"sphere": {"radius": 0.6, "subdivisions": 3}},
                  "material": {"glass": {"ior": 1.5, "lens": "local", "model": "paraxial"}}}
    lens = {"name": "lens", "mesh": {"lens": {"rho1": 0.5, "rho2": -0.5, "thickness": 0.4,
                                              "diameter": 1.2, "segments": 24, "rings": 6}},
            "transform": {"translate": [0.8, 0.3, 0]},
            "material": {"glass": {"ior": 1.5, "abbe": 40, "attenuation_color": [0.9, 0.5, 0.2],
                                   "attenuation_distance": 0.5,
                                   "lens": {"rho1": 0.5, "rho2": -0.5, "d": 0.4,
                                            "axis": [0, 0, 1], "vertex": [0, 0, 0]}}}}
    floor = {"name": "floor", "mesh": {"box": {"size": [4, 0.05, 4]}},
             "transform": {"translate": [0, -0.7, 0]},
             "material": {"diffuse": {"color": [0.8, 0.8, 0.8],
                                      "texture": {"image": "textures/checker.png",
                                                  "scale": [2, 2], "wrap": "repeat"}}}}
    mirror = {"name": "m", "mesh": {"torus": {"major": 0.5, "minor": 0.15, "segments": 16,
                                              "rings": 8}},
              "transform": {"translate": [-0.8, 0, 0], "rotate": [1, 0, 0, 60], "scale": 1.0},
              "material": {"mirror": {"tint": [1, 0.9, 0.7]}}}
    mesh_file = {"name": "ico", "mesh": {"file": "meshes/icosphere.obj"},
                 "transform": {"translate": [0, 0.8, -0.5], "scale": [0.4, 0.4, 0.4]},
                 "material": {"glass": {"ior": 1.33, "lens": "fit"}}}
    emissive = {"name": "e", "mesh": {"plate": {"width": 0.5, "height": 0.5, "thickness": 0.05}},
                "transform": {"translate": [0, 1.2, -1]},
                "material": {"emissive": {"color": [1, 0.5, 0.2], "strength": 2}}}
    wine = {"name": "wine", "mesh": {"wine_glass": {"segments": 16, "arc_points": 6}},
            "material": {"glass": {"ior": 1.5}}}
    render = {"spp": 1, "tile": 8, "aov": ["depth", "normal", "id", "lens"], "pixel_type": "half"}
    return [
        {"camera": dict(SMALL_CAMERA), "environment": dict(env), "objects": [glass_ball, floor],
         "render": dict(render)},
        {"camera": dict(SMALL_CAMERA), "environment": dict(env), "objects": [lens, mirror],
         "render": dict(render, model="exact")},
        {"camera": dict(SMALL_CAMERA), "ambient": [0.5, 0.5, 0.5],
         "objects": [mesh_file, emissive, floor], "render": {"spp": 2}},
        {"camera": dict(SMALL_CAMERA), "environment": dict(env), "objects": [wine],
         "render": dict(render, model="mirror")},
    ]


def copy_data(dst):
    for sub in ["envmaps", "meshes", "textures"]:
        shutil.copytree(os.path.join(DATA, sub), os.path.join(dst, sub))


# ---- Mutators ------------------------------------------------------------------------------------

EXTREME_NUMBERS = [0, -0.0, -1, 1e-300, -1e-300, 1e300, -1e300, 1e308, 2**31, 2**31 - 1, -2**31,
                   2**32, 2**63, 2**64, 65536, 65537, 32768, 32769, 1e9, 0.5, 3.7, -7, 1e-9,
                   1.0000001]
EXTREME_VALUES = EXTREME_NUMBERS + ["", "x", "NaN", "Infinity", None, True, False, [], {}, [1],
                                    [1, 2], [1, 2, 3, 4], [None, 1, 2], {"a": 1}, "\u0000",
                                    "../../../../etc/passwd", "zerodev", "nulldev", "fulldev", "/",
                                    "a" * 5000]


def walk(node, path=()):
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from walk(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from walk(v, path + (i,))


def get_parent(root, path):
    node = root
    for p in path[:-1]:
        node = node[p]
    return node


def mutate_tree(rng, doc):
    """One structural mutation of a JSON document. Returns (doc, must_fail)."""
    places = [p for p, _ in walk(doc) if p]
    path = rng.choice(places)
    parent = get_parent(doc, path)
    key = path[-1]
    op = rng.randrange(7)
    if op == 0:  # replace with an extreme value
        parent[key] = rng.choice(EXTREME_VALUES)
    elif op == 1:  # delete
        if isinstance(parent, dict):
            del parent[key]
        else:
            parent.pop(key)
    elif op == 2 and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
        parent[key] = parent[key] * rng.choice([-1, 0, 1e-12, 1e12, 1e300, 3])
    elif op == 3 and isinstance(parent, dict):  # unknown field next to a known one
        parent["unknown_" + str(rng.randrange(100))] = 1
        return doc, True
    elif op == 4:  # wrap in a list or object
        parent[key] = rng.choice([[parent[key]], {"x": parent[key]}])
    elif op == 5 and isinstance(parent[key], str):  # change a string
        parent[key] = rng.choice([parent[key] + "x", parent[key][:-1], parent[key].upper(),
                                  "missing/" + parent[key], parent[key] + "\u0000x"])
        if parent[key].endswith("\u0000x") and any(
                k in ("image", "file", "path", "output", "preview") for k in path if
                isinstance(k, str)):
            return doc, True
    else:  # duplicate an element of a list
        if isinstance(parent, list):
            parent.insert(key, parent[key])
    return doc, False


PATH_KEYS = ("image", "file", "path", "output", "preview", "texture")


def must_refuse(doc):
    """A mutated scene that no reader may accept: an unknown field, or a NUL in a file name."""
    if not isinstance(doc, dict):
        return True
    for path, node in walk(doc):
        if path and isinstance(path[-1], str) and path[-1].startswith("unknown_"):
            return True
        if isinstance(node, str) and "\u0000" in node and any(
                isinstance(k, str) and k in PATH_KEYS for k in path):
            return True
    return False


def text_mutations(rng, text):
    """Byte-level mutations of a text. Returns (text, must_fail)."""
    op = rng.randrange(8)
    if op == 0 and len(text) > 2:  # truncate
        return text[:rng.randrange(1, len(text))], False
    if op == 1:  # flip characters
        chars = list(text)
        for _ in range(rng.randrange(1, 6)):
            i = rng.randrange(len(chars))
            chars[i] = chr(rng.choice([0x22, 0x2C, 0x7B, 0x7D, 0x5B, 0x5D, 0x30, 0x2D, 0x2E,
                                       0x65, 0x20, 0x0A, 0xFF, 0x00, 0x5C]))
        return "".join(chars), False
    if op == 2:  # deep nesting somewhere
        depth = rng.choice([300, 5000, 100000])
        return text.replace('"objects"', '"deep": ' + "[" * depth + "]" * depth + ', "objects"',
                            1), True
    if op == 3:  # a duplicate key
        m = list(re.finditer(r'"(\w+)":', text))
        if m:
            k = rng.choice(m)
            return text[:k.start()] + '"%s": 1, ' % k.group(1) + text[k.start():], True
    if op == 4:  # huge number literal
        return re.sub(r"\b\d+\.?\d*\b", lambda _: rng.choice(["1e999", "-1e999", "99999999999999999999999"]),
                      text, count=1), False
    if op == 5:  # garbage appended
        return text + rng.choice(["}", "]", "x", "\u0000", "{}"]), True
    if op == 6:  # not a scene at all
        return rng.choice(["", "null", "[]", "1", "\"x\""]), True
    return text, False


def binary_mutations(rng, data):
    op = rng.randrange(5)
    b = bytearray(data)
    if op == 0 and len(b) > 1:
        return bytes(b[:rng.randrange(1, len(b))])
    if op == 1:
        for _ in range(rng.randrange(1, 20)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        return bytes(b)
    if op == 2:
        return b""
    if op == 3:  # header region damage
        for _ in range(rng.randrange(1, 8)):
            b[rng.randrange(min(len(b), 512))] = rng.randrange(256)
        return bytes(b)
    i = rng.randrange(len(b))
    return bytes(b[:i] + b[i:i + rng.randrange(1, 4096)] * rng.randrange(2, 4) + b[i:])


def mesh_text_mutation(rng, text):
    lines = text.split("\n")
    op = rng.randrange(6)
    if op == 0:
        i = rng.randrange(len(lines))
        lines[i] = re.sub(r"-?\d+(\.\d+)?(e-?\d+)?",
                          lambda _: rng.choice(["nan", "inf", "1e39", "-1e300", "0", "1e-45",
                                                "99999999", "-5", "x"]), lines[i], count=1)
    elif op == 1:
        del lines[rng.randrange(len(lines))]
    elif op == 2:
        lines.insert(rng.randrange(len(lines)), rng.choice(
            ["f 1 2", "f 1", "f 1 1 1", "f 1 2 99999", "f -999 1 2", "v 1 2", "vt 0.5",
             "f 1/1/1 2//2 3", "element vertex 99999999", "f 0 0 0", "3 0 1",
             "v nan nan nan", "f 1 2 3 4 5 6 7 8"]))
    elif op == 3:
        return text[:rng.randrange(1, len(text))]
    elif op == 4:
        lines = lines * 2
    else:
        i = rng.randrange(len(lines))
        lines[i] = lines[i].replace(" ", "  ", 1) + rng.choice(["", " 1", " #", "\r"])
    return "\n".join(lines)


# ---- Running a case ------------------------------------------------------------------------------

def list_files(d):
    out = {}
    for base, _, files in os.walk(d):
        for f in files:
            p = os.path.join(base, f)
            try:
                out[os.path.relpath(p, d)] = os.path.getsize(p)
            except OSError:
                pass
    return out


NONFINITE = re.compile(r"(NanCount|InfCount):\s*([0-9 ]+)")


def exr_non_finite(path):
    """The NaN + Inf count of an image via oiiotool --stats (None when it cannot be read)."""
    try:
        r = subprocess.run(["oiiotool", "--stats", path], capture_output=True, text=True,
                           timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if r.returncode != 0:
        return None
    total = 0
    for m in NONFINITE.finditer(r.stdout):
        total += sum(int(x) for x in m.group(2).split())
    return total


def run_case(exe, case, timeout):
    """Runs one case (a dict with cwd, args, outputs, must_fail, devices). Returns findings."""
    cwd = case["cwd"]
    before = list_files(cwd)
    dev_before = {d: os.stat(d).st_mode for d in case.get("devices", [])}
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=0:abort_on_error=0:exitcode=99",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=98",
               XDG_CACHE_HOME=os.path.join(cwd, ".cache"), LENSMAP_MEMORY_LIMIT="2G")
    try:
        p = subprocess.run([exe] + case["args"], cwd=cwd, capture_output=True, timeout=timeout,
                           env=env, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return ["hang"], "timeout", None
    err = p.stderr.decode("utf-8", "replace")
    findings = []
    if p.returncode < 0 or p.returncode not in (0, 1, 2) or "Sanitizer" in err or \
            "runtime error:" in err:
        findings.append("crash")
    if "internal error" in err:
        findings.append("internal_error")
    for d, mode in dev_before.items():
        try:
            if os.stat(d).st_mode != mode:
                findings.append("device_clobbered")
        except OSError:
            findings.append("device_clobbered")
    after = list_files(cwd)
    new = {f for f in after if f not in before and not f.startswith(".cache")}
    if p.returncode == 0:
        if case.get("must_fail"):
            findings.append("silent_accept")
        for o in case.get("outputs", []):
            full = os.path.join(cwd, o)
            if not os.path.isfile(full) or os.path.getsize(full) == 0:
                findings.append("bad_output")
            elif o.endswith(".exr"):
                bad = exr_non_finite(full)
                if bad is None or bad > 0:
                    findings.append("bad_output")
        stray = [f for f in new if "lensmap-tmp" in f or ".tmp" in f]
        if stray:
            findings.append("partial_output")
    elif p.returncode in (1, 2):
        if new:
            findings.append("partial_output")
        if not err.strip():
            findings.append("crash")  # a failure must say why
    return sorted(set(findings)), err[-600:], p.returncode


# ---- Case generation -----------------------------------------------------------------------------

def make_cases(rng, n, work):
    seeds = seed_scenes()
    copy_data(work)
    mesh_files = {"icosphere.obj": open(os.path.join(DATA, "meshes/icosphere.obj")).read(),
                  "biconvex_lens.ply": open(os.path.join(DATA, "meshes/biconvex_lens.ply"),
                                            "rb").read()}
    images = {"studio.exr": open(os.path.join(DATA, "envmaps/studio.exr"), "rb").read(),
              "checker.png": open(os.path.join(DATA, "textures/checker.png"), "rb").read()}
    cases = []
    for i in range(n):
        cdir = os.path.join(work, "c%05d" % i)
        os.makedirs(cdir)
        for sub in ["envmaps", "meshes", "textures"]:
            os.symlink(os.path.join(work, sub), os.path.join(cdir, sub))
        for name in ["full", "null", "zero"]:
            device(cdir, name)
        kind = rng.choices(["scene", "scene_text", "mesh", "image", "cli"],
                           weights=[35, 20, 15, 10, 20])[0]
        case = {"id": i, "kind": kind, "cwd": cdir, "must_fail": False}
        doc = json.loads(json.dumps(rng.choice(seeds)))
        if kind == "scene":
            for _ in range(rng.randrange(1, 4)):
                doc, _ = mutate_tree(rng, doc)
            case["must_fail"] = must_refuse(doc)
            text = json.dumps(doc)
        elif kind == "scene_text":
            text, mf = text_mutations(rng, json.dumps(doc, indent=1))
            case["must_fail"] = mf and text != json.dumps(doc, indent=1)
        else:
            text = json.dumps(doc)
        if kind == "mesh":
            os.unlink(os.path.join(cdir, "meshes"))
            os.makedirs(os.path.join(cdir, "meshes"))
            name = rng.choice(list(mesh_files))
            src = mesh_files[name]
            if isinstance(src, str):
                data = mesh_text_mutation(rng, src).encode()
            else:
                data = binary_mutations(rng, src)
            open(os.path.join(cdir, "meshes", name), "wb").write(data)
            doc = json.loads(json.dumps(seeds[2]))
            doc["objects"][0]["mesh"]["file"] = "meshes/" + name
            text = json.dumps(doc)
            if rng.random() < 0.5:  # fit the mutated mesh too
                case["args"] = ["fit", "meshes/" + name, "-o", "lens.json", "--per-vertex",
                                rng.choice(["pv.csv", "pv.ply"]), "--no-cache", "--quiet"]
                case["outputs"] = ["lens.json"]
                cases.append(case)
                continue
        if kind == "image":
            target = rng.choice(list(images))
            sub = "envmaps" if target.endswith(".exr") else "textures"
            os.unlink(os.path.join(cdir, sub))
            os.makedirs(os.path.join(cdir, sub))
            for f in os.listdir(os.path.join(work, sub)):
                os.symlink(os.path.join(work, sub, f), os.path.join(cdir, sub, f + ".orig"))
            open(os.path.join(cdir, sub, target), "wb").write(
                binary_mutations(rng, images[target]))
            if target.endswith(".exr") and rng.random() < 0.4:
                out = rng.choice(["out.exr", "out_{face}.exr", "out.png", "out.hdr"])
                case["args"] = ["cubemap", "envmaps/studio.exr", "-o", out, "--out-layout",
                                rng.choice(["hcross", "faces" if "{face}" in out else "vcross",
                                            "latlong", "hstrip"]),
                                "--face-size", str(rng.choice([4, 8, 16]))]
                case["outputs"] = [] if "{face}" in out else [out]
                cases.append(case)
                continue
            doc = json.loads(json.dumps(seeds[0]))
            text = json.dumps(doc)
        open(os.path.join(cdir, "s.json"), "w", encoding="utf-8",
             errors="surrogatepass").write(text)
        if kind == "cli":
            # The scene with an environment and a texture: outputs onto them must be refused.
            open(os.path.join(cdir, "s.json"), "w").write(json.dumps(seeds[0]))
            case["args"], case["outputs"], case["must_fail"], case["devices"] = cli_case(rng, cdir)
        else:
            args = ["render", "s.json", "-o", "out.exr", "--quiet"]
            if rng.random() < 0.3:
                args += ["--preview", "out.png"]
            if rng.random() < 0.3:
                args += ["--model", rng.choice(["none", "plate", "thin", "paraxial", "exact",
                                                "mirror", "raytrace"])]
            case["args"] = args
            case["outputs"] = ["out.exr"]
        cases.append(case)
    return cases


def device(cdir, name):
    """A device node of the case's own ("full": every write fails with ENOSPC, "null"), so that
    a bug cannot replace the system's /dev/full or /dev/null; the system's when not root."""
    numbers = {"full": 7, "null": 3, "zero": 5}
    path = os.path.join(cdir, name + "dev")
    if os.path.exists(path):
        return path
    try:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, numbers[name]))
        return path
    except (PermissionError, AttributeError):
        return "/dev/" + name


def cli_case(rng, cdir):
    """A command line with extreme or conflicting options on an unmutated scene."""
    full, null = device(cdir, "full"), device(cdir, "null")
    sub = rng.choice(["render", "render", "render", "cubemap", "cubemap", "trace", "trace", "fit",
                      "fit", "compare", "stability"])
    devices = []
    outputs = []
    must_fail = False
    if sub == "render":
        args = ["render", "s.json"]
        out = rng.choice(["out.exr", "out.exr", full, null, ".", "s.json",
                          "envmaps/studio.exr", "textures/checker.png", "nodir/out.exr",
                          "out.png", "out.jpg", "out.tif"])
        args += ["-o", out]
        if out in (full, ".", "s.json", "envmaps/studio.exr", "textures/checker.png",
                   "nodir/out.exr"):
            must_fail = True
        if out in (full, null):
            devices.append(out)
        elif not must_fail:
            outputs.append(out)
        for _ in range(rng.randrange(0, 4)):
            opt = rng.choice([["--spp", rng.choice(["0", "1", "65536", "65537", "-1", "x"])],
                              ["--size", rng.choice(["1x1", "0x0", "32768x32768", "24x18",
                                                     "100000x1", "x", "-5x5", "3x"])],
                              ["--tile", rng.choice(["1", "0", "4096", "4097"])],
                              ["--threads", rng.choice(["0", "1", "2", "1025"])],
                              ["--region", rng.choice(["0,0,1,1", "0,0,0,0", "5,5,1,1",
                                                       "-1,0,4,4", "0,0,99999,5"])],
                              ["--aov", rng.choice(["depth,normal,id,uv,lens", "bogus"])],
                              ["--model", rng.choice(["exact", "raytrace", "bogus"])],
                              ["--max-depth", rng.choice(["1", "0", "1024", "1025"])],
                              ["--pixel-type", rng.choice(["float", "half", "int"])]])
            args += opt
        args.append("--quiet")
        return args, outputs if not must_fail else [], must_fail, devices
    if sub == "cubemap":
        out = rng.choice(["c.exr", "c_{face}.exr", full, "envmaps/studio.exr", "."])
        args = ["cubemap", "envmaps/studio.exr", "-o", out,
                "--out-layout", rng.choice(["hcross", "vcross", "latlong", "faces", "rman-3x2",
                                            "exr-cube", "hstrip", "vstrip", "bogus"]),
                "--face-size", rng.choice(["1", "2", "16", "0", "16384", "8000", "100000"])]
        if rng.random() < 0.5:
            args += ["--rotate", rng.choice(["0,1,0:45", "0,0,0:45", "nan,1,0:3", "1,1,1:1e308",
                                             "x"])]
        if rng.random() < 0.3:
            args += ["--mirror", rng.choice(["0,1,0", "0,0,0", "1e-320,0,0", "inf,0,0"])]
        if rng.random() < 0.3:
            args += ["--filter", rng.choice(["catmull-rom", "lanczos3", "bspline", "nope"])]
        if out in (full, "envmaps/studio.exr", "."):
            must_fail = True
        if out in (full, null):
            devices.append(out)
        return args, [], must_fail, devices
    if sub == "trace":
        lens = rng.choice(["1,-1,2,1.5", "0,0,0,1", "1e308,-1e308,1e-308,1", "1,1,1,0", "1,1,-1,1.5",
                           "nan,1,1,1", "1,2,3", "x"])
        args = ["trace", "--lens", lens, "--model",
                rng.choice(["exact", "paraxial", "thin", "mirror", "plate", "none", "bogus"])]
        if rng.random() < 0.5:
            args += ["--precision", rng.choice(["float", "double"])]
        rays = []
        for _ in range(rng.randrange(1, 6)):
            ray = {"origin": [rng.choice([0, 0.1, 1e300, -1e-300, "x"]), 0.2, 0],
                   "direction": [rng.choice([0, 0.05, 1e308, -1]), rng.choice([0, -0.02]),
                                 rng.choice([1, 0, -1, 1e-300])]}
            if rng.random() < 0.2:
                ray["id"] = json.loads("[" * 50 + "]" * 50)
            rays.append(json.dumps(ray))
        if rng.random() < 0.2:
            rays.append('{"id": ' + "[" * 100000 + "]" * 100000 + ', "origin": [0,0,0], '
                        '"direction": [0,0,1]}')
        if rng.random() < 0.2:
            rays.append('{"origin": [0,0,0], "origin": [1,1,1], "direction": [0,0,1]}')
        open(os.path.join(cdir, "rays.jsonl"), "w").write("\n".join(rays) + "\n")
        args += ["--rays", "rays.jsonl"]
        return args, [], False, devices
    if sub == "fit":
        out = rng.choice(["f.json", full, "meshes/icosphere.obj", ".", null])
        pv = rng.choice(["pv.csv", "pv.ply", full, "meshes/icosphere.obj", None])
        args = ["fit", "meshes/icosphere.obj", "-o", out, "--no-cache", "--quiet"]
        if pv:
            args += ["--per-vertex", pv]
        for _ in range(rng.randrange(0, 3)):
            args += rng.choice([["--rings", rng.choice(["0", "1", "3", "100", "-1"])],
                                ["--degree", rng.choice(["1", "2", "4", "9"])],
                                ["--axis", rng.choice(["auto", "0,0,1", "0,0,0", "nan,0,1",
                                                       "1e308,1e308,0"])],
                                ["--through", rng.choice(["0,0,0", "inf,0,0", "x"])],
                                ["--ior", rng.choice(["1.5", "0", "-1", "nan"])]])
        bad = {full, "meshes/icosphere.obj", "."}
        must_fail = out in bad or pv in bad
        for d in (out, pv):
            if d and d in (full, null):
                devices.append(d)
        return args, [], must_fail, devices
    if sub == "compare":
        args = ["compare", "s.json", "--size", rng.choice(["8x6", "0x0", "x"]), "--spp", "1",
                "--runs", "1", "--models", rng.choice(["none,exact", "thin", "raytrace", "bogus",
                                                       ","]),
                "-o", rng.choice(["cmp", "s.json", null, "."]), "--quiet"]
        return args, [], False, devices
    args = ["stability", "--case", rng.choice(["grazing", "critical", "nomatch", ""]),
            "--random-rays", rng.choice(["0", "100", "1000", "-1", "x"])]
    return args, [], False, devices


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--exe", required=True)
    ap.add_argument("--cases", type=int, default=1500)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=60)
    ap.add_argument("--keep", help="keep the case folders here")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    exe = os.path.abspath(a.exe)
    rng = random.Random(a.seed)
    work = a.keep or tempfile.mkdtemp(prefix="lensmap-mutants-")
    if a.keep:
        shutil.rmtree(work, ignore_errors=True)
        os.makedirs(work)
    cases = make_cases(rng, a.cases, work)
    # The seeds themselves must render: a campaign whose every case fails for one reason tests
    # nothing.
    for i, doc in enumerate(seed_scenes()):
        seed_file = os.path.join(work, "seed%d.json" % i)
        open(seed_file, "w").write(json.dumps(doc))
        r = subprocess.run([exe, "render", seed_file, "-o", os.path.join(work, "seed%d.exr" % i),
                            "--quiet"], capture_output=True, text=True, timeout=a.timeout,
                           env=dict(os.environ, XDG_CACHE_HOME=os.path.join(work, ".cache")))
        if r.returncode != 0:
            print("seed scene %d does not render: %s" % (i, r.stderr.strip()), file=sys.stderr)
            return 1
    counts = {k: 0 for k in KINDS}
    by_kind = {}
    exits = {}
    examples = []

    def one(case):
        return case, run_case(exe, case, a.timeout)

    with futures.ThreadPoolExecutor(a.jobs) as pool:
        for case, (findings, err, code) in pool.map(one, cases):
            by_kind[case["kind"]] = by_kind.get(case["kind"], 0) + 1
            exits[str(code)] = exits.get(str(code), 0) + 1
            for f in findings:
                counts[f] += 1
            if findings and len(examples) < 40:
                examples.append({"id": case["id"], "kind": case["kind"], "args": case["args"],
                                 "findings": findings, "stderr": err})
    report = {"cases": len(cases), "seed": a.seed, "by_kind": by_kind, "exit_codes": exits,
              "findings": counts,
              "examples": examples}
    if not a.keep:
        shutil.rmtree(work, ignore_errors=True)
    if a.json:
        print(json.dumps(report, indent=1))
    else:
        print("cases %d (seed %d): %s" % (len(cases), a.seed,
                                           ", ".join("%s %d" % kv for kv in by_kind.items())))
        print("exit codes: " + ", ".join("%s %d" % kv for kv in sorted(exits.items())))
        print("findings: " + ", ".join("%s %d" % kv for kv in counts.items()))
        for e in examples:
            print("  case %d [%s] %s: %s\n    %s" % (e["id"], e["kind"], " ".join(e["args"]),
                                                    ",".join(e["findings"]),
                                                    e["stderr"].strip().replace("\n", "\n    ")))
    return 0 if not any(counts.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
