// lensmap reference — the exact reference: refraction through the actual triangle mesh.
//
// The cheap refraction models (lib/optics, lib/render) are measured against this tracer. It
// renders a Frame with the conventions of render::Render, through the same pixel pipeline
// (render/pipeline.h), so the two compare pixel by pixel:
// - the same settings checks, image and region layout, channels (render::FrameChannels), tiles,
//   sample positions (render::SampleAt: render::SamplePosition snapped to the rasterizer's
//   1/kSubpixel grid), camera rays (render::ViewRay from the camera position; surfaces nearer
//   than camera.near along the view axis are ignored, as the rasterizer clips them), normals and
//   texture coordinates (render::FaceNormal, render::FaceUv), the per-pixel sums
//   (render::PixelAccumulator: mean of samples, alpha = covered fraction, every value finite);
// - the same shading of diffuse and emissive surfaces (scene::ShadeOpaqueColor), whether the
//   surface is seen by the camera or at the end of a glass or mirror path;
// - bit-identical output for any thread count and tile size;
// - RenderSettings::aov_lens adds the rasterizer's lens channels, all zero (no lens is used);
//   RenderSettings::model is ignored (everything is traced); RenderStats::glass_samples counts
//   the samples whose camera ray hits glass first, RenderStats::fallbacks stays zero.
// Glass and mirrors differ. Mirrors are traced: the ray reflects (Property 1, Eq. 3) about the
// smooth normal facing it, so both sides of a mirror reflect, as in the rasterizer (the
// geometric normal where the smooth one would send the ray through the surface, counted in
// shading_fallbacks); the reflected ray, tinted, starts just off the surface on the side it
// came from and is traced on (diffuse and emissive surfaces shaded as above, glass as below,
// mirrors again), inside the same media when the mirror is inside glass. A reflected ray that
// meets nothing sees env(reflected direction): a mirror alone in the environment is exactly
// tint * env(Reflect(v, n)), the rasterizer's shading. Each mirror bounce counts as one
// interface against max_depth (step 5); a mirror met after max_depth interfaces is shaded as
// the rasterizer shades it (tint * env(reflected direction), not traced) and counted as a
// depth_exceeded. Glass is traced exactly (vector Snell, Property 1 of lens-model.md) through
// the mesh with Embree 3, with interpolated smooth normals. Glass shading, exactly:
// 1. Camera ray v (unit) hits glass at p; ns = interpolated smooth normal (normalised; the
//    geometric normal when the mesh has none or it is zero), flipped when the triangle is seen
//    from behind (as the rasterizer does). o = -ns is the normal into the glass; if v.o <= 0
//    the geometric normal (pointing away from the camera) replaces o. A glass triangle seen
//    from behind first means the camera is inside that object: the ray starts inside it (its
//    absorption applies from the camera) and this first interface leaves it (index ior -> 1,
//    Fresnel with eta = 1/ior), where the rasterizer looks straight through (Fallback::inside).
// 2. F = optics::FresnelDielectric(v.o, ior) when glass.fresnel, else 0.
//    color = F * reflected + (1 - F) * transmitted, the reflected ray Reflect(v, o) traced into
//    the scene (what it meets is shaded as here; it splits no further without fresnel_split).
// 3. transmitted: s' = Refract(v, o, 1, ior) (optics::Refract, the stable Property 1 form), then
//    the ray is traced inside. At every further interface it refracts (index n1 -> n2 from a
//    stack of the glass objects the ray is inside: entering an object not on the stack pushes
//    it, hitting one on the stack leaves it; outside = 1), with the smooth normal oriented along
//    the ray; on total internal reflection it reflects and stays inside. No Fresnel at these
//    interfaces (unless fresnel_split). When the smooth normal would send the new direction
//    through the triangle the wrong way (silhouettes of coarse meshes), the geometric normal is
//    used at that interface. Entering another glass object works the same way.
// 4. Beer-Lambert absorption along every segment inside glass (scene::Absorption, as the
//    rasterizer's): T = exp(-sigma L) per channel, sigma = -ln(attenuation_color) /
//    attenuation_distance, L the world length of the segment. A ray that leaves an open mesh
//    without meeting its other side travels L = infinity.
// 5. When the ray leaves into the open (no hit): env(direction), black without an environment.
//    When it hits an opaque surface: that surface's shading seen along the ray. After
//    max_depth interfaces along one path (glass crossings, total internal reflections and
//    mirror bounces, the first included), the next glass interface is not crossed:
//    RaytraceStats counts a depth_exceeded and the path ends with env(current direction).
// 6. Dispersion (options.dispersion and some glass with abbe > 0): each sample whose camera ray
//    hits glass or a mirror is traced three times, with every glass object's index from
//    optics::RgbIndices(ior, abbe)[c] for channel c = R, G, B, taking channel c from trace c.
// With fresnel_split the reference is physically complete: at every interface of a glass with
// fresnel = true (the first entry included) the path splits into the reflected ray (weight F,
// traced, not looked up) and the refracted one (1 - F), recursively, up to max_depth interfaces
// per path; branches whose throughput (largest channel) falls below split_min_weight end with
// env(their direction) untraced.
// Without fresnel_split only the camera ray's entry reflects (traced into the scene, where the
// rasterizer's near-field probe looks it up; the environment when the reflected ray escapes).
// Other materials' Fresnel, interreflections between diffuse surfaces and shadows are
// outside the model, as in the rasterizer.
#pragma once

#include <glm/vec3.hpp>

#include <cstdint>
#include <memory>
#include <vector>

#include "core/expected.h"
#include "render/frame.h"
#include "scene/scene.h"

namespace lensmap::reference {

struct RaytraceOptions {
  int max_depth = 16;              // interfaces (glass, mirrors) per path, the first too: 1..1024
  bool fresnel_split = false;      // split into reflected and refracted paths everywhere
  bool dispersion = true;          // three traces per glass sample when some abbe > 0
  double split_min_weight = 1e-4;  // fresnel_split: branches below this weight are not traced
};

struct RaytraceStats {
  double seconds = 0;               // tracing and shading, excluding the scene build
  double build_seconds = 0;         // the Embree scene (BVH) build
  long long rays = 0;               // rays traced (rtcIntersect1 calls), camera rays included
  long long tir = 0;                // total internal reflections, over every traced path
  long long depth_exceeded = 0;     // paths stopped by max_depth
  long long shading_fallbacks = 0;  // interfaces where the geometric normal replaced the smooth
  long long split_cutoffs = 0;      // fresnel_split branches ended by split_min_weight
  long long glass_samples = 0;      // samples whose camera ray hit glass first
  // Per pixel of the region (row-major, region.width() * region.height()): the unit mean of the
  // final world directions of the refracted path (the one that refracts at every interface
  // and reflects only on total internal reflection; with dispersion the n_d = green trace) of
  // the pixel's glass samples, i.e. the direction in which it leaves the last glass (mirror
  // bounces after that are not applied).
  // Zero where no sample's camera ray hit glass. Filled by every render given a RaytraceStats.
  std::vector<glm::vec3> exit_direction;
  // Per pixel, likewise: where the camera ray of the pixel's glass sample nearest its centre
  // (the first of them at equal distance) first meets glass, in world space, and that glass
  // object's index; -1 and (0, 0, 0) where no sample's camera ray hit glass. The same for every
  // refraction model: lensmap compare's parts are told from it.
  std::vector<glm::vec3> first_glass_hit;
  std::vector<int> first_glass_object;
  // Per pixel, likewise: the most specular events along one path of the pixel's samples (the
  // camera ray's path, and the traced reflection of a glass entry, which continues it), 255 at
  // most. An event: a mirror bounce, or meeting a glass object from outside it (entered, or
  // totally reflected off it from inside other glass) or, first, the one the camera is inside;
  // not total internal reflections inside an object, leaving it, nor interfaces past
  // max_depth. 0 where no sample's camera ray met glass or a mirror; 2 or more where the path
  // met another glass or mirror object after the first, or the same one again after leaving it
  // (a specular object seen through or in another, the far wall of a wine glass's bowl).
  std::vector<std::uint8_t> specular_events;
  // Per pixel: the most distinct glass objects one path of the pixel's samples crossed
  // (refracted into; the first-entry reflection crosses none), 2 at most: 2 where glass is seen
  // through other glass.
  std::vector<std::uint8_t> glass_objects;
};

// A scene prepared for ray tracing: the Embree scene, built once and reused by every render.
// The Scene must outlive the Tracer and stay unchanged. Triangles with an out-of-range
// vertex index or a vertex that is not finite in single precision are left out (they are
// counted); zero-area triangles are kept but never hit. Built single-threaded, so the
// acceleration structure, hence every ray's nearest hit, is the same for any thread count.
class Tracer {
 public:
  // Errors: more than render::kMaxTriangles triangles, an Embree device or build failure.
  static Expected<Tracer> Create(const scene::Scene& scene);

  Tracer(Tracer&&) noexcept;
  Tracer& operator=(Tracer&&) noexcept;
  ~Tracer();

  // Renders as render::Render does (see the top of this file). Errors: those of
  // render::CheckSettings (settings, region, limits, camera, textures without texture
  // coordinates) and max_depth outside 1..1024 or a negative or NaN
  // split_min_weight. `stats` and `trace_stats` may be null. Safe to call concurrently.
  Expected<render::Frame> Render(const render::RenderSettings& settings,
                                 const RaytraceOptions& options = {},
                                 render::RenderStats* stats = nullptr,
                                 RaytraceStats* trace_stats = nullptr) const;

  long long triangles() const;          // in the Embree scene
  long long dropped_triangles() const;  // left out (bad index or non-finite vertex)
  double build_seconds() const;

  struct Impl;  // opaque: the Embree scene (raytrace.cpp)

 private:
  explicit Tracer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Tracer::Create then Tracer::Render. stats->seconds covers both; trace_stats->seconds only the
// render.
Expected<render::Frame> RenderRaytrace(const scene::Scene& scene,
                                       const render::RenderSettings& settings,
                                       const RaytraceOptions& options = {},
                                       render::RenderStats* stats = nullptr,
                                       RaytraceStats* trace_stats = nullptr);

}  // namespace lensmap::reference
