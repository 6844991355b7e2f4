// lensmap render — the tiled scan-line (z-buffer) renderer.
//
// Tiles are rendered in parallel; triangles are binned to tiles in scene order; every sample
// keeps the nearest surface, ties going to the earlier triangle. Sample positions are
// stratified and jittered from a hash of the pixel and the sample index alone, so an image is
// bit-identical for any thread count, tile size or region split.
#pragma once

#include <cstdint>

#include "core/expected.h"
#include "render/frame.h"
#include "scene/scene.h"

namespace lensmap::render {

// Renders the scene. Errors: those of CheckSettings (render/pipeline.h: settings out of range,
// over the limits of render/frame.h, a bad camera, a textured material on a mesh without texture
// coordinates), a per-object lens axis that is zero or not finite, the raytrace model (the
// reference's). Every output value is finite.
Expected<Frame> Render(const scene::Scene& scene, const RenderSettings& settings,
                       RenderStats* stats = nullptr);

// Whether the scene has glass with the lattice of lenses: its samples peel glass layers.
bool PeelsGlass(const scene::Scene& scene);

// The memory a render of `camera` with `settings` allocates, estimated before anything is: the
// frame (pixels x channels x 4 bytes, the directions when recorded) and the per-sample buffers
// of the tiles in flight (one per thread; with `peels`, the glass layers too). Meshes, maps and
// bins are not counted.
std::uint64_t EstimateFrameBytes(const RenderSettings& settings, const scene::Camera& camera,
                                 bool peels = false);

// The default budget for EstimateFrameBytes, and the check against a budget (0: none):
// "the frame needs about 16.0 GiB (32768x32768 pixels x 4 channels x 4 bytes, and tile
// buffers), over the memory budget of 8 GiB".
inline constexpr std::uint64_t kDefaultMemoryBudget = std::uint64_t(8) << 30;
// `probe_bytes`: the near-field probes' (EstimateProbeBytes, summed over the planned probes),
// counted beside the frame: "the near-field probes need about 1.2 GiB (...) beside the frame's
// 12.0 MiB, over the memory budget of 1.0 GiB" when the frame alone fits.
Status CheckMemoryBudget(const RenderSettings& settings, const scene::Camera& camera,
                         std::uint64_t budget, bool peels = false, std::uint64_t probe_bytes = 0);

// The memory one near-field probe of face size `face_size` with `layers` layers takes, estimated
// before it is baked: scene::ProbeBytes, and its bake's face frame and peel depths.
std::uint64_t EstimateProbeBytes(int face_size, int layers);

}  // namespace lensmap::render
