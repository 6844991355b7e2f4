#include "render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numeric>

#include <glm/geometric.hpp>

#include "envmap/sample.h"
#include "render/raster.h"

namespace lensmap::render {

// ---- Camera -----------------------------------------------------------------------------------

Expected<CameraFrame> MakeCameraFrame(const Camera& c) {
  const glm::dvec3 view = c.look_at - c.position;
  const double len = glm::length(view);
  if (!(len > 0) || !std::isfinite(len))
    return Error{"camera: look_at must differ from position (finite numbers)"};
  if (!(c.vfov_deg > 0 && c.vfov_deg < 180))
    return Error{"camera.vfov_deg: must lie in (0, 180), got " + std::to_string(c.vfov_deg)};
  if (c.width <= 0 || c.height <= 0 || c.width > kMaxImageSide || c.height > kMaxImageSide)
    return Error{"camera: width and height must lie in 1.." + std::to_string(kMaxImageSide)};
  if (!(c.near > 0) || !std::isfinite(c.near)) return Error{"camera.near: must be > 0"};
  CameraFrame f;
  f.position = c.position;
  f.forward = view / len;
  const glm::dvec3 r = glm::cross(f.forward, c.up);
  const double rl = glm::length(r);
  if (!(rl > 1e-12) || !std::isfinite(rl))
    return Error{"camera.up: must not be zero or parallel to the view direction"};
  f.right = r / rl;
  f.up = glm::cross(f.right, f.forward);
  f.width = c.width;
  f.height = c.height;
  f.tan_half_y = std::tan(0.5 * c.vfov_deg * M_PI / 180);
  f.tan_half_x = f.tan_half_y * double(c.width) / double(c.height);
  f.near = c.near;
  return f;
}

glm::dvec4 CameraFrame::ToClip(const glm::dvec3& p) const {
  const glm::dvec3 d = p - position;
  return {glm::dot(d, right) / tan_half_x, glm::dot(d, up) / tan_half_y, 0.0,
          glm::dot(d, forward)};
}

glm::dvec3 CameraFrame::RayDirection(double sx, double sy) const {
  const double nx = 2 * sx / width - 1, ny = 1 - 2 * sy / height;
  return forward + (nx * tan_half_x) * right + (ny * tan_half_y) * up;
}

// ---- Environment ------------------------------------------------------------------------------

glm::vec3 IrradianceSH::Irradiance(const glm::vec3& n) const {
  // Ramamoorthi & Hanrahan 2001, Eq. 13.
  constexpr float c1 = 0.429043f, c2 = 0.511664f, c3 = 0.743125f, c4 = 0.886227f,
                  c5 = 0.247708f;
  const float x = n.x, y = n.y, z = n.z;
  return c1 * c[8] * (x * x - y * y) + c3 * c[6] * z * z + c4 * c[0] - c5 * c[6] +
         2.0f * c1 * (c[4] * x * y + c[7] * x * z + c[5] * y * z) +
         2.0f * c2 * (c[3] * x + c[1] * y + c[2] * z);
}

glm::vec3 Environment::Lookup(const glm::vec3& dir) const {
  const glm::dvec3 d = glm::transpose(rotation) * glm::dvec3(dir);
  float texel[64];
  int channels;
  if (const auto* ll = std::get_if<envmap::LatLongMap>(&map)) {
    envmap::SampleBilinear(*ll, d, texel, convention);
    channels = ll->channels;
  } else {
    const auto& cube = std::get<envmap::CubeMap>(map);
    envmap::SampleBilinear(cube, d, texel);
    channels = cube.channels;
  }
  const glm::vec3 rgb = channels >= 3 ? glm::vec3(texel[0], texel[1], texel[2])
                                      : glm::vec3(texel[0]);
  return intensity * rgb;
}

Expected<std::shared_ptr<Environment>> MakeEnvironment(
    std::variant<envmap::LatLongMap, envmap::CubeMap> map, const glm::dmat3& rotation,
    float intensity, envmap::LatLongConvention convention) {
  int channels = 0;
  if (const auto* ll = std::get_if<envmap::LatLongMap>(&map)) {
    if (ll->width <= 0 || ll->height <= 0) return Error{"environment: empty lat-long map"};
    channels = ll->channels;
  } else {
    const auto& cube = std::get<envmap::CubeMap>(map);
    if (cube.size <= 0) return Error{"environment: empty cube map"};
    channels = cube.channels;
  }
  if (channels < 1 || channels > 64)
    return Error{"environment: the map must have 1 to 64 channels"};
  auto env = std::make_shared<Environment>();
  env->map = std::move(map);
  env->rotation = rotation;
  env->intensity = intensity;
  env->convention = convention;
  // Project onto the 9 real SH basis functions with a spherical Fibonacci set.
  constexpr int kN = 16384;
  std::array<glm::dvec3, 9> acc{};
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int i = 0; i < kN; ++i) {
    const double z = 1 - (2 * i + 1) / double(kN);
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    const double phi = golden * i;
    const glm::dvec3 d(r * std::cos(phi), r * std::sin(phi), z);
    const glm::dvec3 L(env->Lookup(glm::vec3(d)));
    const double Y[9] = {0.282095,
                         0.488603 * d.y,
                         0.488603 * d.z,
                         0.488603 * d.x,
                         1.092548 * d.x * d.y,
                         1.092548 * d.y * d.z,
                         0.315392 * (3 * d.z * d.z - 1),
                         1.092548 * d.x * d.z,
                         0.546274 * (d.x * d.x - d.y * d.y)};
    for (int k = 0; k < 9; ++k) acc[k] += Y[k] * L;
  }
  for (int k = 0; k < 9; ++k) env->irradiance.c[k] = glm::vec3(acc[k] * (4 * M_PI / kN));
  return env;
}

// ---- Sampling ---------------------------------------------------------------------------------

namespace {

std::uint64_t Mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double ToUnit(std::uint64_t bits) { return double(bits >> 11) * 0x1.0p-53; }

int GridColumns(int spp) {
  int gx = 1;
  for (int d = 1; d * d <= spp; ++d)
    if (spp % d == 0) gx = d;
  return gx;
}

}  // namespace

glm::dvec2 SamplePosition(int px, int py, int s, int spp) {
  if (spp <= 1) return {0.5, 0.5};
  const int gx = GridColumns(spp), gy = spp / gx;
  const std::uint64_t key = Mix((std::uint64_t(std::uint32_t(px)) << 32) ^ std::uint32_t(py)) ^
                            Mix(0x9E3779B97F4A7C15ull * std::uint64_t(s + 1));
  const std::uint64_t h1 = Mix(key), h2 = Mix(key ^ 0xD1B54A32D192ED03ull);
  // Wider strata along x when gy > gx: the grid is gx columns by gy rows.
  return {((s % gx) + ToUnit(h1)) / gx, ((s / gx) + ToUnit(h2)) / gy};
}

// ---- Rendering --------------------------------------------------------------------------------

namespace {

// A screen triangle: one fan piece of a clipped scene triangle.
struct ScreenTri {
  EdgeSetup edges;
  std::array<double, 3> inv_w;      // 1/w at the three corners
  std::array<glm::dvec3, 3> bary;   // corners' barycentrics in the scene triangle
  std::uint32_t object = 0;
  std::uint32_t face = 0;
  bool back_facing = false;
};

struct Geometry {
  std::vector<ScreenTri> tris;
  long long scene_triangles = 0;
};

Geometry BuildScreenTriangles(const SceneData& scene, const CameraFrame& cam) {
  Geometry g;
  // Flatten (object, face) so chunks can be processed in parallel and concatenated in order.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> all;
  for (std::uint32_t o = 0; o < scene.objects.size(); ++o) {
    const auto& m = scene.objects[o].mesh;
    for (std::uint32_t f = 0; f < m.faces.size(); ++f) all.emplace_back(o, f);
  }
  g.scene_triangles = (long long)all.size();
  constexpr std::size_t kChunk = 4096;
  const std::size_t chunks = (all.size() + kChunk - 1) / kChunk;
  std::vector<std::vector<ScreenTri>> parts(chunks);
  const double guard = 2 * kGuardBand / std::max(cam.width, cam.height);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    std::vector<ScreenTri>& out = parts[c];
    const std::size_t end = std::min(all.size(), (c + 1) * kChunk);
    for (std::size_t i = c * kChunk; i < end; ++i) {
      const auto [o, f] = all[i];
      const mesh::TriangleMesh& m = scene.objects[o].mesh;
      const auto& face = m.faces[f];
      const std::array<glm::dvec4, 3> clip = {cam.ToClip(m.positions[face[0]]),
                                              cam.ToClip(m.positions[face[1]]),
                                              cam.ToClip(m.positions[face[2]])};
      const ClipPolygon poly = ClipTriangle(clip, cam.near, guard);
      if (poly.count < 3) continue;
      std::array<glm::dvec2, 9> screen;
      std::array<double, 9> inv_w;
      for (int k = 0; k < poly.count; ++k) {
        const glm::dvec4& p = poly.v[k].clip;
        inv_w[k] = 1 / p.w;
        screen[k] = {(p.x * inv_w[k] * 0.5 + 0.5) * cam.width,
                     (0.5 - p.y * inv_w[k] * 0.5) * cam.height};
      }
      for (int k = 1; k + 1 < poly.count; ++k) {
        ScreenTri t;
        const int idx[3] = {0, k, k + 1};
        if (!SetupTriangle({screen[idx[0]], screen[idx[1]], screen[idx[2]]}, t.edges,
                           t.back_facing))
          continue;
        for (int j = 0; j < 3; ++j) {
          t.inv_w[j] = inv_w[idx[j]];
          t.bary[j] = poly.v[idx[j]].bary;
        }
        t.object = o;
        t.face = f;
        out.push_back(t);
      }
    }
  });
  std::size_t total = 0;
  for (const auto& p : parts) total += p.size();
  g.tris.reserve(total);
  for (auto& p : parts) g.tris.insert(g.tris.end(), p.begin(), p.end());
  return g;
}

struct Shaded {
  glm::vec3 color{0};
  float depth = 0;
  glm::vec3 normal{0};
};

// Shades the nearest surface of a sample: the hit triangle at screen position (sx, sy).
Shaded ShadeSurface(const SceneData& scene, const CameraFrame& cam, const ScreenTri& t,
                    const std::array<std::int64_t, 3>& e, double sx, double sy) {
  // Perspective-correct barycentrics in the scene triangle.
  const double inv_area = 1.0 / double(t.edges.area2);
  double wsum = 0;
  glm::dvec3 b(0);
  for (int k = 0; k < 3; ++k) {
    const double lw = double(e[k]) * inv_area * t.inv_w[k];
    wsum += lw;
    b += lw * t.bary[k];
  }
  b /= wsum;
  const Object& obj = scene.objects[t.object];
  const auto& face = obj.mesh.faces[t.face];
  glm::dvec3 n;
  if (obj.mesh.normals.size() == obj.mesh.positions.size()) {
    n = b.x * obj.mesh.normals[face[0]] + b.y * obj.mesh.normals[face[1]] +
        b.z * obj.mesh.normals[face[2]];
  } else {
    n = glm::cross(obj.mesh.positions[face[1]] - obj.mesh.positions[face[0]],
                   obj.mesh.positions[face[2]] - obj.mesh.positions[face[0]]);
  }
  const double nl = glm::length(n);
  n = nl > 0 ? n / nl : -glm::normalize(cam.RayDirection(sx, sy));
  const glm::dvec3 view = glm::normalize(cam.RayDirection(sx, sy));
  // Seen from behind: shade the side that faces the camera.
  if (t.back_facing) n = -n;

  Shaded s;
  s.depth = float(1.0 / wsum);
  s.normal = glm::vec3(n);
  if (const auto* d = std::get_if<Diffuse>(&obj.material)) {
    const glm::vec3 e_over_pi = scene.environment
                                    ? scene.environment->irradiance.Irradiance(glm::vec3(n)) /
                                          float(M_PI)
                                    : scene.ambient;
    s.color = d->color * glm::max(e_over_pi, glm::vec3(0));
  } else if (const auto* m = std::get_if<Mirror>(&obj.material)) {
    const glm::dvec3 r = view - 2 * glm::dot(view, n) * n;  // Property 1, Eq. 3
    s.color = scene.environment ? m->tint * scene.environment->Lookup(glm::vec3(r)) : glm::vec3(0);
  } else if (const auto* em = std::get_if<Emissive>(&obj.material)) {
    s.color = em->color * em->strength;
  }
  return s;
}

float Finite(float v) { return std::isfinite(v) ? v : 0.0f; }

}  // namespace

Expected<Frame> Render(const SceneData& scene, const RenderSettings& settings,
                       RenderStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  Expected<CameraFrame> cam_or = MakeCameraFrame(scene.camera);
  if (!cam_or) return cam_or.error();
  const CameraFrame& cam = *cam_or;
  if (settings.spp < 1 || settings.spp > kMaxSpp)
    return Error{"spp: must lie in 1.." + std::to_string(kMaxSpp)};
  if (settings.tile < 1 || settings.tile > 4096) return Error{"tile: must lie in 1..4096"};
  if (settings.threads < 0) return Error{"threads: must be >= 0"};
  const Region region = settings.region.value_or(Region{0, 0, cam.width, cam.height});
  if (region.x0 < 0 || region.y0 < 0 || region.x1 > cam.width || region.y1 > cam.height ||
      region.width() <= 0 || region.height() <= 0)
    return Error{"region: " + std::to_string(region.x0) + "," + std::to_string(region.y0) + "," +
                 std::to_string(region.x1) + "," + std::to_string(region.y1) +
                 " is empty or outside the image " + std::to_string(cam.width) + "x" +
                 std::to_string(cam.height)};
  if ((long long)region.width() * region.height() * settings.spp > kMaxSamples)
    return Error{"width x height x spp exceeds " + std::to_string(kMaxSamples) + " samples"};
  long long triangles = 0;
  for (const Object& o : scene.objects) triangles += (long long)o.mesh.faces.size();
  if (triangles > kMaxTriangles)
    return Error{"the scene has " + std::to_string(triangles) + " triangles, more than " +
                 std::to_string(kMaxTriangles)};

  Frame frame;
  frame.full_width = cam.width;
  frame.full_height = cam.height;
  frame.region = region;
  frame.channel_names = {"R", "G", "B", "A"};
  if (settings.aov_depth) frame.channel_names.push_back("Z");
  if (settings.aov_normal)
    frame.channel_names.insert(frame.channel_names.end(), {"N.X", "N.Y", "N.Z"});
  if (settings.aov_id) frame.channel_names.push_back("id");
  const int nc = frame.channels();
  frame.pixels.assign(std::size_t(region.width()) * region.height() * nc, 0.0f);

  tbb::task_arena arena(settings.threads > 0 ? settings.threads
                                             : tbb::task_arena::automatic);
  int threads_used = 0;
  long long rasterized = 0;
  const int ts = settings.tile;
  const int tiles_x = (region.width() + ts - 1) / ts, tiles_y = (region.height() + ts - 1) / ts;
  const int tile_count = tiles_x * tiles_y;

  arena.execute([&] {
    threads_used = tbb::this_task_arena::max_concurrency();
    Geometry geo = BuildScreenTriangles(scene, cam);
    rasterized = (long long)geo.tris.size();

    // Bin triangles to tiles, in scene order (tile-local order = global order).
    std::vector<std::vector<std::uint32_t>> bins(tile_count);
    for (std::uint32_t i = 0; i < geo.tris.size(); ++i) {
      const EdgeSetup& e = geo.tris[i].edges;
      const int x0 = std::max(e.min_x, region.x0), x1 = std::min(e.max_x, region.x1 - 1);
      const int y0 = std::max(e.min_y, region.y0), y1 = std::min(e.max_y, region.y1 - 1);
      if (x0 > x1 || y0 > y1) continue;
      for (int ty = (y0 - region.y0) / ts; ty <= (y1 - region.y0) / ts; ++ty)
        for (int tx = (x0 - region.x0) / ts; tx <= (x1 - region.x0) / ts; ++tx)
          bins[ty * tiles_x + tx].push_back(i);
    }

    std::atomic<int> done{0};
    const int spp = settings.spp;
    tbb::parallel_for(0, tile_count, [&](int tile) {
      const int tx = tile % tiles_x, ty = tile / tiles_x;
      const int px0 = region.x0 + tx * ts, py0 = region.y0 + ty * ts;
      const int px1 = std::min(px0 + ts, region.x1), py1 = std::min(py0 + ts, region.y1);
      const int tw = px1 - px0, th = py1 - py0;
      const std::size_t n = std::size_t(tw) * th * spp;
      // Per-sample fixed-point positions, nearest 1/w and triangle.
      std::vector<std::int64_t> sxf(n), syf(n);
      std::vector<double> best(n, 0.0);
      std::vector<std::int32_t> hit(n, -1);
      for (int y = 0; y < th; ++y)
        for (int x = 0; x < tw; ++x)
          for (int s = 0; s < spp; ++s) {
            const glm::dvec2 u = SamplePosition(px0 + x, py0 + y, s, spp);
            const std::size_t k = (std::size_t(y) * tw + x) * spp + s;
            sxf[k] = ToFixed(px0 + x + u.x);
            syf[k] = ToFixed(py0 + y + u.y);
          }
      std::array<std::int64_t, 3> e;
      for (const std::uint32_t ti : bins[tile]) {
        const ScreenTri& t = geo.tris[ti];
        const int x0 = std::max(t.edges.min_x, px0), x1 = std::min(t.edges.max_x, px1 - 1);
        const int y0 = std::max(t.edges.min_y, py0), y1 = std::min(t.edges.max_y, py1 - 1);
        const double inv_area = 1.0 / double(t.edges.area2);
        for (int y = y0; y <= y1; ++y)
          for (int x = x0; x <= x1; ++x)
            for (int s = 0; s < spp; ++s) {
              const std::size_t k = (std::size_t(y - py0) * tw + (x - px0)) * spp + s;
              if (!Covers(t.edges, sxf[k], syf[k], e)) continue;
              const double iw = (double(e[0]) * t.inv_w[0] + double(e[1]) * t.inv_w[1] +
                                 double(e[2]) * t.inv_w[2]) *
                                inv_area;
              if (iw > best[k]) {  // strictly nearer: ties keep the earlier triangle
                best[k] = iw;
                hit[k] = std::int32_t(ti);
              }
            }
      }
      // Shade and resolve.
      const float inv_spp = 1.0f / float(spp);
      for (int y = 0; y < th; ++y)
        for (int x = 0; x < tw; ++x) {
          glm::vec3 color(0), normal(0);
          float coverage = 0, depth = 0;
          int id = 0;
          for (int s = 0; s < spp; ++s) {
            const std::size_t k = (std::size_t(y) * tw + x) * spp + s;
            const double sx = double(sxf[k]) / double(kSubpixel);
            const double sy = double(syf[k]) / double(kSubpixel);
            if (hit[k] < 0) {
              if (scene.environment)
                color += scene.environment->Lookup(glm::vec3(cam.RayDirection(sx, sy)));
              continue;
            }
            const ScreenTri& t = geo.tris[hit[k]];
            const Shaded sh =
                ShadeSurface(scene, cam, t, EdgeValues(t.edges, sxf[k], syf[k]), sx, sy);
            color += sh.color;
            normal += sh.normal;
            coverage += 1;
            if (depth == 0 || sh.depth < depth) {
              depth = sh.depth;
              id = int(t.object) + 1;
            }
          }
          float* out = frame.pixels.data() +
                       ((std::size_t(py0 - region.y0 + y) * region.width()) + (px0 - region.x0 + x)) *
                           nc;
          int c = 0;
          out[c++] = Finite(color.r * inv_spp);
          out[c++] = Finite(color.g * inv_spp);
          out[c++] = Finite(color.b * inv_spp);
          out[c++] = coverage * inv_spp;
          if (settings.aov_depth) out[c++] = Finite(depth);
          if (settings.aov_normal) {
            const glm::vec3 nm = coverage > 0 ? normal / coverage : glm::vec3(0);
            out[c++] = Finite(nm.x);
            out[c++] = Finite(nm.y);
            out[c++] = Finite(nm.z);
          }
          if (settings.aov_id) out[c++] = float(id);
        }
      const int d = ++done;
      if (settings.progress) settings.progress(d, tile_count);
    });
  });

  if (stats) {
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats->triangles = triangles;
    stats->rasterized = rasterized;
    stats->threads = threads_used;
    stats->tiles = tile_count;
  }
  return frame;
}

}  // namespace lensmap::render
