#include "scene/environment.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>

#include "envmap/sample.h"
#include "envmap/transform.h"

namespace lensmap::scene {

glm::vec3 IrradianceSH::Irradiance(const glm::vec3& n) const {
  // Ramamoorthi & Hanrahan 2001, Eq. 13.
  constexpr float c1 = 0.429043f, c2 = 0.511664f, c3 = 0.743125f, c4 = 0.886227f, c5 = 0.247708f;
  const float x = n.x, y = n.y, z = n.z;
  return c1 * c[8] * (x * x - y * y) + c3 * c[6] * z * z + c4 * c[0] - c5 * c[6] +
         2.0f * c1 * (c[4] * x * y + c[7] * x * z + c[5] * y * z) +
         2.0f * c2 * (c[3] * x + c[1] * y + c[2] * z);
}

glm::vec3 Environment::Lookup(const glm::vec3& dir) const {
  // The direction is float: the float lookup (its polynomial atan2) loses nothing more.
  const glm::vec3 d(glm::transpose(rotation) * glm::dvec3(dir));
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
  const glm::vec3 rgb =
      channels >= 3 ? glm::vec3(texel[0], texel[1], texel[2]) : glm::vec3(texel[0]);
  return intensity * rgb;
}

void Environment::LookupMany(const glm::vec3* dirs, int count, glm::vec3* out) const {
  constexpr int kChunk = 64;
  const bool identity = rotation == glm::dmat3(1.0);  // (then R^T d is d: exact)
  const int channels = std::visit([](const auto& m) { return m.channels; }, map);
  glm::vec3 d[kChunk];
  float texel[kChunk * 64];
  for (int i0 = 0; i0 < count; i0 += kChunk) {
    const int n = std::min(kChunk, count - i0);
    for (int i = 0; i < n; ++i)
      d[i] =
          identity ? dirs[i0 + i] : glm::vec3(glm::transpose(rotation) * glm::dvec3(dirs[i0 + i]));
    if (const auto* ll = std::get_if<envmap::LatLongMap>(&map))
      envmap::SampleMany(*ll, d, n, envmap::Filter::bilinear, texel, convention);
    else
      envmap::SampleMany(std::get<envmap::CubeMap>(map), d, n, envmap::Filter::bilinear, texel);
    for (int i = 0; i < n; ++i) {
      const float* t = texel + std::size_t(i) * channels;
      out[i0 + i] = intensity * (channels >= 3 ? glm::vec3(t[0], t[1], t[2]) : glm::vec3(t[0]));
    }
  }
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
  // Project onto the 9 real SH basis functions with a spherical Fibonacci set, its radiance
  // looked up in batches (LookupMany: Lookup's values).
  constexpr int kN = 16384, kBatch = 1024;
  static_assert(kN % kBatch == 0);
  std::array<glm::dvec3, 9> acc{};
  const double golden = M_PI * (3 - std::sqrt(5.0));
  std::vector<glm::dvec3> dirs(kBatch);
  std::vector<glm::vec3> radiance(kBatch);
  for (int i = 0; i < kN; ++i) {
    const int b = i % kBatch;
    if (b == 0) {
      for (int k = 0; k < kBatch; ++k) {
        const int j = i + k;
        const double z = 1 - (2 * j + 1) / double(kN);
        const double r = std::sqrt(std::max(0.0, 1 - z * z));
        const double phi = golden * j;
        dirs[k] = glm::dvec3(r * std::cos(phi), r * std::sin(phi), z);
        radiance[k] = glm::vec3(dirs[k]);
      }
      env->LookupMany(radiance.data(), kBatch, radiance.data());
    }
    const glm::dvec3& d = dirs[b];
    const glm::dvec3 L(radiance[b]);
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

Expected<std::shared_ptr<Environment>> MakeMirroredEnvironment(const Environment& env,
                                                               const glm::dvec3& axis,
                                                               bool* exact) {
  auto m_n = envmap::MirrorMatrix(axis);
  if (!m_n) return m_n.error();
  // Lookup'(r) = Lookup(M_n r) = map(R^T M_n r): the stored map is transformed by
  // R^T M_n R and keeps the rotation R.
  const glm::dmat3 m = glm::transpose(env.rotation) * *m_n * env.rotation;
  std::variant<envmap::LatLongMap, envmap::CubeMap> map;
  bool was_exact = false;
  if (const auto* cube = std::get_if<envmap::CubeMap>(&env.map)) {
    auto t = envmap::TransformCube(*cube, m, cube->size, envmap::Filter::bilinear, &was_exact);
    if (!t) return t.error();
    map = std::move(*t);
  } else {
    const auto& ll = std::get<envmap::LatLongMap>(env.map);
    auto t =
        envmap::ResampleLatLong(ll, m, ll.width, ll.height, {}, env.convention, env.convention);
    if (!t) return t.error();
    map = std::move(*t);
  }
  if (exact) *exact = was_exact;
  auto out = std::make_shared<Environment>(env);
  out->map = std::move(map);
  return out;
}

}  // namespace lensmap::scene
