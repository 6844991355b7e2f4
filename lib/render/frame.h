// lensmap render — the film both renderers fill: settings, the frame and its channels, the
// per-pixel sums, the sample positions and the statistics.
//
// The rasterizer (render/renderer.h) and the exact reference (reference/raytrace.h) take the same
// RenderSettings, place samples at the same positions and write pixels the same way (through
// render/pipeline.h), so their frames compare pixel by pixel.
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "scene/camera.h"
#include "scene/model.h"

namespace lensmap::render {

// A pixel window [x0, x1) x [y0, y1) of the full image. (The sizes are taken in 64 bits: no
// overflow for any corners; CheckSettings refuses a window whose size is not a positive int.)
struct Region {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  std::int64_t Width64() const { return std::int64_t{x1} - x0; }
  std::int64_t Height64() const { return std::int64_t{y1} - y0; }
  int width() const { return static_cast<int>(Width64()); }
  int height() const { return static_cast<int>(Height64()); }
};

struct RenderSettings {
  int spp = 4;                   // samples per pixel (1: the pixel centre)
  int tile = 32;                 // tile size in pixels
  int threads = 0;               // 0: all cores
  std::optional<Region> region;  // default: the whole image
  bool aov_depth = false;        // channel "Z": nearest view depth in the pixel (0 if none)
  bool aov_normal = false;  // channels "N.X", "N.Y", "N.Z": mean world normal of covered samples
  bool aov_id = false;      // channel "id": 1 + index of the object nearest in the pixel, 0 if none
  // Channels "uv.U", "uv.V": the mean texture coordinates of the pixel's samples on meshes
  // that have them (before any material's scale and offset), 0 where none has.
  bool aov_uv = false;
  // Glass channels "lens.d", "lens.rho1", "lens.rho2" (mean over the pixel's glass samples of
  // the lens each used), "lens.status" (the share of glass samples that fell back) and
  // "lens.layers" (the mean number of glass surfaces peeled along their view rays: 2 for one
  // lens, 4 through a wine glass's walls; 1 without an exit).
  bool aov_lens = false;
  // The refraction model of glass objects that do not name their own. `raytrace` is not the
  // rasterizer's: Render refuses it (the reference module renders it).
  scene::RenderModel model = scene::RenderModel::paraxial;
  // Fill Frame::directions: per pixel, the mean over its glass samples of the refracted
  // (outgoing) world direction, unit length (the d line's with dispersion); 0 elsewhere.
  bool record_directions = false;
  // Called after each tile from worker threads (tiles done, tiles in all).
  std::function<void(int, int)> progress;
  // Glass surfaces kept per sample along the view ray (depth peeling, for the series of lenses
  // of hollow, nested and stacked glass with the lattice of lenses): 0 = as many as the glass
  // has, up to kMaxLayers; 2 = one lens per object (the entry and its exit).
  int layers = 0;
  // A view other than the scene's camera (a near-field probe's faces), and objects left out
  // of the render by index (a probe leaves out its own object); the rasterizer's only (the
  // reference refuses `hidden`).
  std::optional<scene::Camera> camera;
  std::vector<bool> hidden;
  bool Hidden(std::size_t object) const { return object < hidden.size() && hidden[object]; }
  // Depth peeling (a near-field probe's layers behind the first): empty, or a view depth per
  // pixel of the region (row-major); each sample keeps only the surfaces beyond its pixel's by a
  // relative kPeelMargin, none where it is 0 or not finite. The rasterizer's only.
  std::vector<float> peel_depth;
};

inline constexpr double kPeelMargin = 1e-5;

inline constexpr int kMaxLayers = 8;

// Limits checked before any allocation.
inline constexpr int kMaxImageSide = scene::kMaxImageSide;
inline constexpr long long kMaxSamples = 1ll << 32;  // width * height * spp
inline constexpr int kMaxSpp = 65536;
inline constexpr long long kMaxTriangles = 100'000'000;

// Why a glass sample fell back to the straight-through ray (counted per sample).
enum class Fallback : std::uint8_t {
  tir,                 // total internal reflection in the lens model (exact: where the walk
                       // inside the glass used up its depth, render/tir_walk.h)
  miss,                // the ray misses an osculating sphere, or meets it beyond the rim
  outside_domain,      // the approximation has no real ray there
  no_exit,             // no exit surface behind the entry (an open mesh)
  inside,              // the camera is inside the glass (a back face is nearest)
  negative_thickness,  // the two vertices come in the wrong order along the axis
};
inline constexpr int kFallbackCount = 6;
std::string_view ToString(Fallback f);

// The lens paths that handle a case the lattice of lenses' two spheres would get wrong or not
// define (counted per sample; not fallbacks: the ray is refracted).
enum class LensPath : std::uint8_t {
  flat,        // a flat surface: its centre at infinity, the axis follows its normal
  concentric,  // concentric spheres: the axis is free, taken through the centre along the ray
  thin_shell,  // a hollow object crossed twice through convex surfaces: a thin shell (the
               // direction kept, or guided through the wall under exact)
  quadric,     // exact: refracted at the two points' osculating quadrics (astigmatic
               // surfaces, a hollow object's solid parts); paraxial and thin: the astigmatic
               // lens of their curvature tensors
};
inline constexpr int kLensPathCount = 4;
std::string_view ToString(LensPath p);

struct RenderStats {
  double seconds = 0;
  double cpu_seconds = 0;    // the process's CPU time over the same span (all its threads)
  long long triangles = 0;   // in the scene
  long long rasterized = 0;  // screen triangles kept (clipped, culled)
  int threads = 0;
  int tiles = 0;
  long long glass_samples = 0;
  std::array<long long, kFallbackCount> fallbacks{};
  std::array<long long, kLensPathCount> lens_paths{};
  // Near-field probe lookups (scene/probe.h): all of them, those that met the stored surface,
  // and those whose secant search did not converge (a depth discontinuity or disocclusion).
  long long probe_lookups = 0;
  long long probe_hits = 0;
  long long probe_unconverged = 0;
  // Glass samples traced through a series of lenses (more than one object, or more than two
  // surfaces, along the view ray), and those whose series was cut at the layer limit.
  long long series_samples = 0;
  long long series_cut = 0;
  // Rays whose lens's exit reflected totally under exact and that were walked on inside the
  // glass to a crossing they leave by (render/tir_walk.h; one per sample, one per channel with
  // dispersion), the total internal reflections those walks followed, and the walks that used
  // up kTirWalkDepth (their samples fall back, counted `tir`).
  long long tir_walks = 0;
  long long tir_reflections = 0;
  long long tir_exhausted = 0;
};

// The rendered window: RGBA (alpha = coverage) then the requested AOVs, float, interleaved.
struct Frame {
  int full_width = 0, full_height = 0;
  Region region;
  std::vector<std::string> channel_names;
  std::vector<float> pixels;          // region.width() * region.height() * channels
  std::vector<glm::vec3> directions;  // with RenderSettings::record_directions, one per pixel
  int channels() const { return int(channel_names.size()); }
};

// What a pixel's samples add up to, for every renderer (the rasterizer and the reference).
struct PixelSums {
  glm::vec3 color{0};
  float coverage = 0;  // samples that hit a surface
  float depth = 0;     // nearest view depth among them (0: none)
  glm::vec3 normal{0};
  int id = 0;        // 1 + object index of the nearest, 0: none
  glm::dvec2 uv{0};  // samples on meshes with texture coordinates: sum of their uv
  float uv_samples = 0;
  glm::vec3 lens{0};    // glass samples: sums of (d, rho1, rho2)
  float glass = 0;      // glass samples
  float fell_back = 0;  // glass samples that fell back
  float layers = 0;     // glass samples: sum of the glass surfaces each crossed
};

// The channel names for `settings`: R, G, B, A, then the requested AOVs in this order: Z;
// N.X N.Y N.Z; id; uv.U uv.V; lens.d lens.rho1 lens.rho2 lens.status lens.layers.
std::vector<std::string> FrameChannels(const RenderSettings& settings);

// Writes one pixel in FrameChannels order: means over `spp` samples (the colour), over covered
// samples (the normal) or over glass samples (the lens channels); non-finite values become 0.
void StorePixel(const RenderSettings& settings, const PixelSums& sums, float* out);

// The position, in [0, 1)^2 within pixel (px, py), of sample `s` of `spp`: the pixel centre
// for spp = 1, otherwise a jittered cell of a gx x gy grid (gx gy = spp, gx the largest
// divisor of spp not above its square root), jittered by a hash of (px, py, s).
glm::dvec2 SamplePosition(int px, int py, int s, int spp);

// SampleAt's fixed-point positions (render/pipeline.h) of every sample of the pixels
// [x0, x1) x [y0, y1), row by row, a pixel's samples together: fx[k], fy[k] for sample s of
// pixel (x, y) at k = ((y - y0) (x1 - x0) + x - x0) spp + s. The same values, with the hashes
// that depend on s alone or on the pixel alone computed once.
void SamplePositions(int x0, int y0, int x1, int y1, int spp, std::int64_t* fx, std::int64_t* fy);

}  // namespace lensmap::render
