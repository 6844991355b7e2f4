// lensmap render — the tiled scan-line (z-buffer) renderer.
//
// Tiles are rendered in parallel; triangles are binned to tiles in scene order; every sample
// keeps the nearest surface, ties going to the earlier triangle. Sample positions are
// stratified and jittered from a hash of the pixel and the sample index alone, so an image is
// bit-identical for any thread count, tile size or region split.
#pragma once

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <cstdint>
#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "core/expected.h"
#include "envmap/envmap.h"
#include "envmap/mapping.h"
#include "mesh/mesh.h"
#include "render/texture.h"

namespace lensmap::render {

// A pinhole camera: right-handed, looking from `position` at `look_at`, `up` roughly up.
struct Camera {
  glm::dvec3 position{0, 0, 4};
  glm::dvec3 look_at{0, 0, 0};
  glm::dvec3 up{0, 1, 0};
  double vfov_deg = 40;
  int width = 640;
  int height = 480;
  double near = 1e-3;  // near clipping distance (scene units)
};

// The camera's orthonormal frame and projection, derived once.
struct CameraFrame {
  glm::dvec3 position, forward, right, up;
  double tan_half_y = 0, tan_half_x = 0;
  int width = 0, height = 0;
  double near = 1e-3;

  // Clip coordinates of a world point: (x, y, 0, w), w = depth along `forward`.
  glm::dvec4 ToClip(const glm::dvec3& p) const;
  // The (unnormalised) direction of the camera ray through pixel coordinates (sx, sy), x right,
  // y down, pixel (i, j) covering [i, i+1) x [j, j+1).
  glm::dvec3 RayDirection(double sx, double sy) const;
};

// Errors: a zero or non-finite view direction, `up` parallel to it, a field of view outside
// (0, 180), a non-positive size or near distance.
Expected<CameraFrame> MakeCameraFrame(const Camera& camera);

// Second-order spherical-harmonic irradiance (Ramamoorthi & Hanrahan 2001): 9 RGB coefficients.
struct IrradianceSH {
  std::array<glm::vec3, 9> c{};
  // E(n) for a unit normal n; radiance of a Lambertian surface of albedo a is a E(n) / pi.
  glm::vec3 Irradiance(const glm::vec3& n) const;
};

// The environment at infinity: a lat-long or cube map, a rotation and an intensity.
struct Environment {
  std::variant<envmap::LatLongMap, envmap::CubeMap> map;
  envmap::LatLongConvention convention = envmap::LatLongConvention::exr;
  glm::dmat3 rotation{1.0};  // the environment is rotated by this: lookup at rotation^T d
  float intensity = 1;
  IrradianceSH irradiance;  // of the rotated, scaled map, for diffuse shading

  // RGB radiance arriving from world direction `dir` (need not be unit). Channels beyond the
  // map's are repeated from the first (a grey map) and alpha is ignored.
  glm::vec3 Lookup(const glm::vec3& dir) const;
};

// Builds an Environment; computes its irradiance by integrating the map over 16384 directions
// of a spherical Fibonacci set (deterministic). Error when the map is empty.
Expected<std::shared_ptr<Environment>> MakeEnvironment(
    std::variant<envmap::LatLongMap, envmap::CubeMap> map, const glm::dmat3& rotation,
    float intensity, envmap::LatLongConvention convention = envmap::LatLongConvention::exr);

// A texture as a material reads it (glTF's baseColorTexture and emissiveTexture: the texture
// multiplies the material's factor). Null: none.
struct MaterialTexture {
  std::shared_ptr<const Texture> texture;
  TextureSampler sampler;
  explicit operator bool() const { return texture != nullptr; }
};

// Lambertian, lit by the environment's irradiance (or the scene's ambient term): albedo =
// color * texture(uv).
struct Diffuse {
  glm::vec3 color{0.8f};
  MaterialTexture texture;
};
struct Mirror {
  glm::vec3 tint{1.0f};
};
// Radiance color * strength * texture(uv).
struct Emissive {
  glm::vec3 color{1.0f};
  float strength = 1;
  MaterialTexture texture;
};
// Where a glass object's lens comes from (the paper's Section 2).
enum class LensSource : std::uint8_t {
  local,  // the lattice of lenses: per pixel, the osculating spheres at the entry and exit
  fit,    // one lens per object, from the mesh (lensmap fit)
  user,   // one lens per object, given in the scene
};

// A per-object lens in world space: rho1, rho2, d as in lens-model.md, the optical axis
// (light travels along +axis) and the first vertex.
struct ObjectLens {
  double rho1 = 0, rho2 = 0, d = 0;
  glm::dvec3 axis{0, 0, 1};
  glm::dvec3 vertex{0, 0, 0};
};

// The refraction models of the renderer: the optics core's, plus `raytrace`, the exact
// reference through the actual triangle mesh (its own module).
enum class RenderModel : std::uint8_t { none, plate, thin, paraxial, exact, mirror, raytrace };

// A translucent object (glTF KHR_materials_ior, _volume, _dispersion meanings).
struct Glass {
  float ior = 1.5f;
  float abbe = 0;  // Abbe number V_d; 0 = no dispersion
  glm::vec3 attenuation_color{1.0f};
  float attenuation_distance = 0;  // 0 = no absorption (glTF: +infinity)
  bool fresnel = true;             // Fresnel at the entry, with the true surface normal
  LensSource lens = LensSource::local;
  ObjectLens object_lens;                // for fit and user
  std::optional<RenderModel> model;      // per object; else the render's model
};

using Material = std::variant<Diffuse, Mirror, Emissive, Glass>;
struct SceneData;

// The material's texture (diffuse or emissive), or null.
const MaterialTexture* TextureOf(const Material& material);

// Texture coordinates at a surface point and their derivatives with respect to the sample's
// screen position, in units of the sample spacing (1 / sqrt(spp) pixels): the footprint a
// texture lookup filters over.
struct TexCoord {
  glm::dvec2 uv{0.0};
  glm::dvec2 duv_dx{0.0};
  glm::dvec2 duv_dy{0.0};
};

// The colour of an opaque surface (Diffuse, Mirror, Emissive; black for Glass) seen along the
// unit direction `view`, with `n` the unit shading normal facing the viewer, and the texture
// coordinates when the material has a texture (null: the texture is not applied). The
// rasterizer and the reference renderer both shade with this.
glm::vec3 ShadeOpaqueColor(const SceneData& scene, const Material& material,
                           const glm::dvec3& view, const glm::dvec3& n, const TexCoord* tc);

// An object ready to render: its mesh in world space with unit smooth normals.
struct Object {
  std::string name;
  mesh::TriangleMesh mesh;
  Material material;
  // Glass with lens = local: the mean curvature H per vertex (H > 0 convex with outward
  // normals; the osculating sphere has radius 1/|H| and its centre on the normal), from the
  // fitting module. Empty otherwise.
  std::vector<float> curvature;
  // Glass with a per-object lens under the mirror model: the environment mirrored once about
  // the lens axis (Procedure 11), env'(r) = env(M_n r). Built by MakeMirroredEnvironment.
  std::shared_ptr<const Environment> mirrored_environment;
};

// An object with no curvature or mirrored map (what opaque materials need).
inline Object MakeObject(std::string name, mesh::TriangleMesh mesh, Material material) {
  Object o;
  o.name = std::move(name);
  o.mesh = std::move(mesh);
  o.material = std::move(material);
  return o;
}

// Procedure 11's preprocessing: the environment whose lookup at r gives env(M_n r),
// M_n = I - 2 n n^T for the unit axis n (world space). A cube map under a cube symmetry (n along
// a world axis or at 45 degrees between two, taking the environment's rotation into account)
// is permuted exactly; anything else is resampled (bilinear, supersampled). `*exact` tells.
Expected<std::shared_ptr<Environment>> MakeMirroredEnvironment(const Environment& env,
                                                              const glm::dvec3& axis,
                                                              bool* exact = nullptr);

struct SceneData {
  Camera camera;
  std::shared_ptr<const Environment> environment;  // may be null: black background
  glm::vec3 ambient{1.0f};  // irradiance / pi for diffuse surfaces when there is no environment
  std::vector<Object> objects;
};

// A pixel window [x0, x1) x [y0, y1) of the full image.
struct Region {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

struct RenderSettings {
  int spp = 4;        // samples per pixel (1: the pixel centre)
  int tile = 32;      // tile size in pixels
  int threads = 0;    // 0: all cores
  std::optional<Region> region;  // default: the whole image
  bool aov_depth = false;   // channel "Z": nearest view depth in the pixel (0 if none)
  bool aov_normal = false;  // channels "N.X", "N.Y", "N.Z": mean world normal of covered samples
  bool aov_id = false;      // channel "id": 1 + index of the object nearest in the pixel, 0 if none
  // Channels "uv.U", "uv.V": the mean texture coordinates of the pixel's samples on meshes
  // that have them (before any material's scale and offset), 0 where none has.
  bool aov_uv = false;
  // Glass channels "lens.d", "lens.rho1", "lens.rho2" (mean over the pixel's glass samples of
  // the lens each used) and "lens.status" (the share of glass samples that fell back).
  bool aov_lens = false;
  // The refraction model of glass objects that do not name their own. `raytrace` is not the
  // rasterizer's: Render refuses it (the reference module renders it).
  RenderModel model = RenderModel::paraxial;
  // Fill Frame::directions: per pixel, the mean over its glass samples of the refracted
  // (outgoing) world direction, unit length (the d line's with dispersion); 0 elsewhere.
  bool record_directions = false;
  // Called after each tile from worker threads (tiles done, tiles in all).
  std::function<void(int, int)> progress;
};

// Limits checked before any allocation.
inline constexpr int kMaxImageSide = 32768;
inline constexpr long long kMaxSamples = 1ll << 32;  // width * height * spp
inline constexpr int kMaxSpp = 65536;
inline constexpr long long kMaxTriangles = 100'000'000;

// Why a glass sample fell back to the straight-through ray (counted per sample).
enum class Fallback : std::uint8_t {
  tir,             // total internal reflection in the lens model
  miss,            // the ray misses an osculating sphere, or meets it beyond the rim
  outside_domain,  // the approximation has no real ray there
  flat,            // a flat surface: its centre at infinity, the axis follows its normal (not a
                   // fallback of the ray: counted as a degenerate lens that was handled)
  concentric,      // concentric spheres: the axis is free, taken through the centre along the
                   // ray (handled, counted)
  no_exit,         // no exit surface behind the entry (an open mesh)
  inside,          // the camera is inside the glass (a back face is nearest)
  negative_thickness,  // the two vertices come in the wrong order along the axis
};
inline constexpr int kFallbackCount = 8;
std::string_view ToString(Fallback f);

struct RenderStats {
  double seconds = 0;
  long long triangles = 0;     // in the scene
  long long rasterized = 0;    // screen triangles after clipping
  int threads = 0;
  int tiles = 0;
  long long glass_samples = 0;
  std::array<long long, kFallbackCount> fallbacks{};
};

// The rendered window: RGBA (alpha = coverage) then the requested AOVs, float, interleaved.
struct Frame {
  int full_width = 0, full_height = 0;
  Region region;
  std::vector<std::string> channel_names;
  std::vector<float> pixels;  // region.width() * region.height() * channels
  std::vector<glm::vec3> directions;  // with RenderSettings::record_directions, one per pixel
  int channels() const { return int(channel_names.size()); }
};

// What a pixel's samples add up to, for every renderer (the rasterizer and the reference).
struct PixelSums {
  glm::vec3 color{0};
  float coverage = 0;  // samples that hit a surface
  float depth = 0;     // nearest view depth among them (0: none)
  glm::vec3 normal{0};
  int id = 0;          // 1 + object index of the nearest, 0: none
  glm::dvec2 uv{0};    // samples on meshes with texture coordinates: sum of their uv
  float uv_samples = 0;
  glm::vec3 lens{0};   // glass samples: sums of (d, rho1, rho2)
  float glass = 0;     // glass samples
  float fell_back = 0; // glass samples that fell back
};

// The channel names for `settings`: R, G, B, A, then the requested AOVs in this order: Z;
// N.X N.Y N.Z; id; uv.U uv.V; lens.d lens.rho1 lens.rho2 lens.status.
std::vector<std::string> FrameChannels(const RenderSettings& settings);

// Writes one pixel in FrameChannels order: means over `spp` samples (the colour), over covered
// samples (the normal) or over glass samples (the lens channels); non-finite values become 0.
void StorePixel(const RenderSettings& settings, const PixelSums& sums, float* out);

// Renders the scene. Errors: settings out of range (spp, tile, threads, region outside the
// image or empty) or over the limits above, a bad camera, a textured material on a mesh
// without texture coordinates. Every output value is finite.
Expected<Frame> Render(const SceneData& scene, const RenderSettings& settings,
                       RenderStats* stats = nullptr);

// The position, in [0, 1)^2 within pixel (px, py), of sample `s` of `spp`: the pixel centre
// for spp = 1, otherwise a jittered cell of a gx x gy grid (gx gy = spp, gx the largest
// divisor of spp not above its square root), jittered by a hash of (px, py, s).
glm::dvec2 SamplePosition(int px, int py, int s, int spp);

}  // namespace lensmap::render
