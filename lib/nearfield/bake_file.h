// lensmap nearfield — baked probes on disk: `lensmap bake` writes them, `lensmap render --bake`
// reads them back instead of baking.
//
// A bake is a folder holding one OpenEXR file per probe and manifest.json. A probe file is the
// cube in lensmap's hstrip layout (6N x N: +X -X +Y -Y +Z -Z left to right, each in OpenGL
// orientation, tagged lensmap:layout = hstrip, so `lensmap cubemap` reads it), 32-bit float
// channels R, G, B, Z, ZIP-compressed (lossless). Z is the radial distance from the probe point;
// an image lensmap writes holds no infinity, so the largest float (3.4028235e38) stands for +inf
// (the environment at infinity was seen there). A layered probe's file (near_field.layers above
// 1) holds scene::PackProbeTexels's channels instead: per layer R, G, B, Z and its surfaces'
// N.X, N.Y, N.Z, id, layer 0's unprefixed and layer k's prefixed "Lk." (only the layers that
// see something: up to the entry's "layers"). The manifest:
//   {"format": "lensmap-bake", "version": 2, "scene": "scene.json", "layout": "hstrip",
//    "overrides": {"face_size": 64, "model": "exact"},
//    "probes": [{"object": "ball", "index": 0, "probe": [x, y, z], "face_size": 64,
//                "model": "paraxial", "hash": "<16 hex digits>", "texels": "<16 hex digits>",
//                "file": "probe-0-ball.exr"}]}
// A probe's "layers" is there only above 1, "overrides" "layers" only when bake's
// --near-field-layers set it. Version 1 (before layers) is read as version 2 without them: every
// probe one layer. A probe's "model" is there only when glass shaded with the render's model is in
// it (ProbeSeesModel): a probe of mirrors and diffuse surfaces is read for any model. `scene` is
// the scene file's name (informational); `overrides` the settings given on bake's command line
// (each absent when the scene's was used); `hash` is ProbeHash (everything the probe depends on;
// not the camera, Section 7), `texels` TexelHash of the probe as baked.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/expected.h"
#include "nearfield/bake.h"
#include "scene/probe.h"
#include "scene/scene.h"

namespace lensmap::nearfield {

inline constexpr std::string_view kBakeFormat = "lensmap-bake";
inline constexpr int kBakeVersion = 2;
inline constexpr std::string_view kManifestName = "manifest.json";

// One probe of a bake.
struct BakeEntry {
  ProbePlan plan;                           // object index, point, face size
  std::string object;                       // the object's name
  std::optional<scene::RenderModel> model;  // of glass seen in the probe (none: no such glass)
  std::uint64_t hash = 0;                   // ProbeHash
  std::uint64_t texels = 0;                 // TexelHash
  std::string file;                         // in the bake's folder
};

struct BakeManifest {
  std::string scene;  // the scene file's name, informational
  // Given on bake's command line (--face-size, --model): the bake's own, kept by a reader.
  // Absent: the scene's, which a reader checks against the scene's now.
  std::optional<int> face_size;
  std::optional<int> layers;  // --near-field-layers
  std::optional<scene::RenderModel> model;
  std::vector<BakeEntry> probes;
};

// The file of object `index` named `object`'s probe: "probe-INDEX-NAME.exr", the name with
// anything but letters, digits, '-', '_' and '.' as '_' (at most 64 of them).
std::string ProbeFileName(std::size_t index, const std::string& object);

// The entry of `probe`, baked from `scene` for `plan` with `model`, in file ProbeFileName.
BakeEntry MakeBakeEntry(const scene::Scene& scene, const ProbePlan& plan, scene::RenderModel model,
                        const scene::DistanceProbe& probe);

// A hash as the manifest writes it: 16 lower-case hexadecimal digits.
std::string HashHex(std::uint64_t hash);

// The manifest's text (JSON, ending in a newline).
std::string ManifestJson(const BakeManifest& manifest);

// Writes the bake into the existing folder `dir` as one transaction (io/output.h: every file to
// a temporary, all renamed once all are complete; on an error nothing is written). probes[i] is
// manifest.probes[i]'s. Errors: a probe that is not a 4-channel cube of its entry's face size or
// whose texels a file cannot hold exactly (a non-finite R, G or B; a Z that is NaN, not above 0,
// or the largest float), and every write error, each naming the file.
Status WriteBake(const std::filesystem::path& dir, const BakeManifest& manifest,
                 std::span<const scene::DistanceProbe> probes);

// A bake read back for a scene.
struct BakeRead {
  BakeManifest manifest;
  std::vector<ProbePlan> probes;  // the planned probes, with the bake's face sizes
  std::vector<std::shared_ptr<const scene::DistanceProbe>> maps;  // one per probe
  std::vector<std::filesystem::path> files;  // every file read (the manifest first)
  double seconds = 0;
};

// Reads the bake in `dir` for the probes `plans` (PlanProbes's) of `scene`, prepared as it will
// be rendered, whose glass in probes is shaded with `model`. The manifest is checked whole
// (located "FILE:LINE:COLUMN: JSON path: what"), then every planned probe: an entry for its
// object (none of the bake's objects in the scene: "a bake of another scene"), at the same
// index, probe point, face size (unless the bake's --face-size set it) and model (unless the
// bake's --model set it, or the probe has none), and the same ProbeHash ("stale": the scene or its
// inputs changed since the bake); then its file: a regular file, 6N x N, 32-bit float channels R,
// G, B, Z, readable to the end, finite R, G, B, Z above 0 and never NaN, and the texels the bake
// wrote (TexelHash). Every message names the object and the file.
Expected<BakeRead> ReadBake(const std::filesystem::path& dir, const scene::Scene& scene,
                            const std::vector<ProbePlan>& plans, scene::RenderModel model);

// Attaches every probe of `read` to its object (scene::Object::probe).
void AttachProbes(scene::Scene& scene, const BakeRead& read);

}  // namespace lensmap::nearfield
