#!/usr/bin/env python3
"""Writes data/gltf/glass_on_floor.glb: the bundled glTF 2.0 demo scene.

Usage: scripts/make_gltf_demo.py [--orbit] OUT.glb [CHECKER.png]

A glass ball (KHR_materials_transmission + _volume + _ior) on a checkered diffuse floor (the
checker texture embedded in the GLB's buffer, tiled by KHR_texture_transform), a red cube on
the left and a blue cube on the right behind it, a mirror ball, and a camera (a node turned
down 13.4 degrees about +X, the image 1.5:1). Python's standard library only, deterministic;
no third-party content (public domain, CC0; the checker texture is data/textures/checker.png).

--orbit (data/gltf/glass_on_floor_orbit.glb): the same scene with the camera under a rig node at
the origin that an animation turns about +Y, 0 to -60 degrees over 2 seconds (LINEAR: slerp, keys
at 0, 1 and 2 s), while the camera's own translation rises 0.6 to 1.2 (CUBICSPLINE, flat ends):
frames 0 to 48 at 24 frames a second.
"""

import json
import math
import struct
import sys


def icosphere(radius, subdivisions):
    t = (1 + 5 ** 0.5) / 2
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
             (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    verts = [normalize(v) for v in verts]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(subdivisions):
        cache = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                cache[key] = len(verts)
                verts.append(normalize(tuple((verts[a][k] + verts[b][k]) / 2 for k in range(3))))
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    positions = [tuple(radius * x for x in v) for v in verts]
    return positions, verts, None, faces


def normalize(v):
    n = math.sqrt(sum(x * x for x in v))
    return tuple(x / n for x in v)


def box(sx, sy, sz, uv_scale=1.0):
    """A box centred at the origin: four vertices a face, outward normals, uvs 0..1 a face."""
    positions, normals, uvs, faces = [], [], [], []
    for axis in range(3):
        for sign in (1, -1):
            n = [0, 0, 0]
            n[axis] = sign
            u_axis, v_axis = [(1, 2), (2, 0), (0, 1)][axis]
            if sign < 0:
                u_axis, v_axis = v_axis, u_axis
            base = len(positions)
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = [0, 0, 0]
                p[axis] = sign
                p[u_axis] = du
                p[v_axis] = dv
                positions.append((p[0] * sx / 2, p[1] * sy / 2, p[2] * sz / 2))
                normals.append(tuple(n))
                uvs.append(((du + 1) / 2 * uv_scale, (1 - (dv + 1) / 2) * uv_scale))
            faces += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return positions, normals, uvs, faces


class Glb:
    def __init__(self):
        self.bin = bytearray()
        self.j = {"asset": {"version": "2.0", "generator": "lensmap scripts/make_gltf_demo.py",
                            "copyright": "CC0 1.0 (public domain)"},
                  "bufferViews": [], "accessors": [], "meshes": [], "materials": [],
                  "nodes": []}

    def view(self, data):
        while len(self.bin) % 4:
            self.bin.append(0)
        self.j["bufferViews"].append({"buffer": 0, "byteOffset": len(self.bin),
                                      "byteLength": len(data)})
        self.bin += data
        return len(self.j["bufferViews"]) - 1

    def accessor(self, values, ctype, kind, fmt, with_bounds=False):
        flat = [x for v in values for x in (v if isinstance(v, tuple) else (v,))]
        a = {"bufferView": self.view(struct.pack("<%d%s" % (len(flat), fmt), *flat)),
             "componentType": ctype, "count": len(values), "type": kind}
        if with_bounds:
            n = len(values[0])
            a["min"] = [min(v[k] for v in values) for k in range(n)]
            a["max"] = [max(v[k] for v in values) for k in range(n)]
        self.j["accessors"].append(a)
        return len(self.j["accessors"]) - 1

    def mesh(self, name, geometry, material):
        positions, normals, uvs, faces = geometry
        attributes = {"POSITION": self.accessor(positions, 5126, "VEC3", "f", True),
                      "NORMAL": self.accessor(normals, 5126, "VEC3", "f")}
        if uvs:
            attributes["TEXCOORD_0"] = self.accessor(uvs, 5126, "VEC2", "f")
        indices = self.accessor([i for f in faces for i in f], 5125, "SCALAR", "I")
        self.j["meshes"].append({"name": name, "primitives": [
            {"attributes": attributes, "indices": indices, "material": material}]})
        return len(self.j["meshes"]) - 1

    def material(self, m):
        self.j["materials"].append(m)
        return len(self.j["materials"]) - 1

    def write(self, path):
        while len(self.bin) % 4:
            self.bin.append(0)
        self.j["buffers"] = [{"byteLength": len(self.bin)}]
        text = json.dumps(self.j, separators=(",", ":")).encode()
        text += b" " * (-len(text) % 4)
        out = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(self.bin))
        out += struct.pack("<II", len(text), 0x4E4F534A) + text
        out += struct.pack("<II", len(self.bin), 0x004E4942) + bytes(self.bin)
        with open(path, "wb") as f:
            f.write(out)


def main():
    args = sys.argv[1:]
    orbit = "--orbit" in args
    args = [a for a in args if a != "--orbit"]
    if len(args) not in (1, 2):
        sys.exit(__doc__)
    checker = args[1] if len(args) == 2 else "data/textures/checker.png"
    g = Glb()
    glass = g.material({"name": "glass", "pbrMetallicRoughness": {"roughnessFactor": 0},
                        "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1},
                                       "KHR_materials_volume": {
                                           "thicknessFactor": 1.6,
                                           "attenuationColor": [0.85, 0.95, 1.0],
                                           "attenuationDistance": 3},
                                       "KHR_materials_ior": {"ior": 1.5}}})
    floor = g.material({"name": "floor", "pbrMetallicRoughness": {
        "metallicFactor": 0, "baseColorTexture": {
            "index": 0, "extensions": {"KHR_texture_transform": {"scale": [3, 3]}}}}})
    red = g.material({"name": "red", "pbrMetallicRoughness": {
        "baseColorFactor": [0.8, 0.08, 0.06, 1], "metallicFactor": 0}})
    blue = g.material({"name": "blue", "pbrMetallicRoughness": {
        "baseColorFactor": [0.08, 0.2, 0.8, 1], "metallicFactor": 0}})
    mirror = g.material({"name": "chrome", "pbrMetallicRoughness": {
        "baseColorFactor": [0.9, 0.9, 0.9, 1], "metallicFactor": 1, "roughnessFactor": 0}})
    with open(checker, "rb") as f:
        png = f.read()
    g.j["images"] = [{"bufferView": g.view(png), "mimeType": "image/png", "name": "checker"}]
    g.j["samplers"] = [{"wrapS": 10497, "wrapT": 10497}]
    g.j["textures"] = [{"source": 0, "sampler": 0}]
    ball = g.mesh("ball", icosphere(0.8, 4), glass)
    small = g.mesh("small_ball", icosphere(0.35, 3), mirror)
    plate = g.mesh("floor", box(6, 0.1, 6), floor)
    cube = g.mesh("cube", box(0.7, 0.7, 0.7), red)
    cube_blue = g.mesh("cube_blue", box(0.7, 0.7, 0.7), blue)
    pitch = -math.atan2(1.0, 4.2)  # looking down at (0, -0.4, 0) from (0, 0.6, 4.2)
    g.j["cameras"] = [{"name": "main", "type": "perspective", "perspective": {
        "yfov": math.radians(40), "aspectRatio": 1.5, "znear": 0.05, "zfar": 100}}]
    q = math.radians(10)  # half of the cubes' 20-degree turn about +Y
    g.j["nodes"] = [
        {"name": "glass_ball", "mesh": ball, "translation": [0, -0.2, 0]},
        {"name": "floor", "mesh": plate, "translation": [0, -1.05, 0]},
        # The cubes in a group (a quaternion and a translation), each with its own transform.
        {"name": "cubes", "rotation": [0, math.sin(q), 0, math.cos(q)],
         "translation": [0, -0.65, -1.6], "children": [3, 4]},
        {"name": "red_cube", "mesh": cube, "translation": [-1.2, 0, 0]},
        {"name": "blue_cube", "mesh": cube_blue,
         "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1.2, 0, 0, 1]},
        {"name": "chrome_ball", "mesh": small, "translation": [1.5, -0.65, 0.6]},
        {"name": "camera", "camera": 0, "translation": [0, 0.6, 4.2],
         "rotation": [math.sin(pitch / 2), 0, 0, math.cos(pitch / 2)]},
    ]
    roots = [0, 1, 2, 5, 6]
    if orbit:
        # The camera under a rig at the origin, the rig turned, the camera raised.
        g.j["nodes"].append({"name": "camera_rig", "children": [6]})
        roots = [0, 1, 2, 5, 7]
        times = g.accessor([(0.0,), (1.0,), (2.0,)], 5126, "SCALAR", "f", True)
        turns = [(0, math.sin(math.radians(a) / 2), 0, math.cos(math.radians(a) / 2))
                 for a in (0, -30, -60)]
        lifts = [(0, 0, 0), (0, 0.6, 4.2), (0, 0, 0),  # in-tangent, value, out-tangent
                 (0, 0.3, 0), (0, 0.9, 4.2), (0, 0.3, 0),
                 (0, 0, 0), (0, 1.2, 4.2), (0, 0, 0)]
        g.j["animations"] = [{"name": "orbit", "samplers": [
            {"input": times, "output": g.accessor(turns, 5126, "VEC4", "f")},
            {"input": times, "output": g.accessor(lifts, 5126, "VEC3", "f"),
             "interpolation": "CUBICSPLINE"}], "channels": [
            {"sampler": 0, "target": {"node": 7, "path": "rotation"}},
            {"sampler": 1, "target": {"node": 6, "path": "translation"}}]}]
    g.j["scenes"] = [{"name": "demo", "nodes": roots}]
    g.j["scene"] = 0
    g.j["extensionsUsed"] = ["KHR_materials_transmission", "KHR_materials_volume",
                             "KHR_materials_ior", "KHR_texture_transform"]
    g.write(args[0])


if __name__ == "__main__":
    main()
