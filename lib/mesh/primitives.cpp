// lensmap — procedural meshes.
#include "mesh/primitives.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <unordered_map>

namespace lensmap::mesh {

namespace {

constexpr double kPi = std::numbers::pi;
// Upper bound on generated vertices, far below the 32-bit index limit.
constexpr double kMaxVertices = 1 << 28;

bool Finite(double v) {
  return std::isfinite(v);
}

// "Sphere: radius must be finite and > 0 (got -1)".
Error BadParameter(const std::string& primitive, const std::string& what, double got) {
  char text[64];
  std::snprintf(text, sizeof text, "%.17g", got);
  return Error{primitive + ": " + what + " (got " + text + ")"};
}

Status CheckCount(const std::string& primitive, const std::string& name, int value, int lo,
                  int hi) {
  if (value < lo || value > hi) {
    return Error{primitive + ": " + name + " must be in [" + std::to_string(lo) + ", " +
                 std::to_string(hi) + "] (got " + std::to_string(value) + ")"};
  }
  return OkStatus();
}

Status CheckPositive(const std::string& primitive, const std::string& name, double value) {
  if (!(Finite(value) && value > 0.0)) {
    return BadParameter(primitive, name + " must be finite and > 0", value);
  }
  return OkStatus();
}

std::uint32_t Index(std::size_t i) {
  return static_cast<std::uint32_t>(i);
}

// A unit tangent at a point with unit normal n (a principal direction at an umbilic).
glm::dvec3 AnyTangent(const glm::dvec3& n) {
  const glm::dvec3 axis = std::abs(n.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
  return glm::normalize(glm::cross(axis, n));
}

// The same curvature k at every vertex (sphere, plane), d1 any tangent.
Curvatures Umbilic(const TriangleMesh& m, double k) {
  Curvatures c(m.normals.size());
  for (std::size_t i = 0; i < c.size(); ++i) c[i] = {k, k, AnyTangent(m.normals[i])};
  return c;
}

// --- Icosphere --------------------------------------------------------------------------

// The unit icosphere: positions on the unit sphere (they are their own normals).
TriangleMesh UnitIcosphere(int subdivisions) {
  TriangleMesh m;
  // Icosahedron: the 12 vertices (0, +-1, +-phi) cyclically permuted.
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  const glm::dvec3 v[12] = {{-1, phi, 0}, {1, phi, 0}, {-1, -phi, 0}, {1, -phi, 0},
                            {0, -1, phi}, {0, 1, phi}, {0, -1, -phi}, {0, 1, -phi},
                            {phi, 0, -1}, {phi, 0, 1}, {-phi, 0, -1}, {-phi, 0, 1}};
  for (const glm::dvec3& p : v) m.positions.push_back(glm::normalize(p));
  m.faces = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  // Make every face outward (CCW from outside), whatever the table's habit.
  for (auto& f : m.faces) {
    const glm::dvec3 a = m.positions[f[0]], b = m.positions[f[1]], c = m.positions[f[2]];
    if (glm::dot(glm::cross(b - a, c - a), a + b + c) < 0.0) std::swap(f[1], f[2]);
  }

  // Split every triangle in four; edge midpoints are shared through a cache.
  for (int s = 0; s < subdivisions; ++s) {
    std::unordered_map<std::uint64_t, std::uint32_t> midpoint;
    midpoint.reserve(m.faces.size() * 2);
    auto mid = [&](std::uint32_t a, std::uint32_t b) {
      const std::uint64_t key = (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
      auto [it, inserted] = midpoint.try_emplace(key, Index(m.positions.size()));
      if (inserted) m.positions.push_back(glm::normalize(m.positions[a] + m.positions[b]));
      return it->second;
    };
    std::vector<std::array<std::uint32_t, 3>> faces;
    faces.reserve(m.faces.size() * 4);
    for (const auto& f : m.faces) {
      const std::uint32_t ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      faces.push_back({f[0], ab, ca});
      faces.push_back({f[1], bc, ab});
      faces.push_back({f[2], ca, bc});
      faces.push_back({ab, bc, ca});
    }
    m.faces = std::move(faces);
  }
  return m;
}

// The equirectangular uvs of an icosphere from its unit positions (see Sphere in the header):
// u = atan2(y, x) / 2 pi in [0, 1), v = acos(-z) / pi. A face straddles the seam when it has
// corners on both sides of u = 0.5 and taking u + 1 at those with u < 0.5 narrows its span in
// u; it then does. (Not "span > 0.5": with subdivisions 0 some faces hold a pole on an edge and
// span exactly 0.5, where a rounding would shift them wrongly.) A pole corner (x = y = 0,
// where u is undefined) takes the mean u of the face's other two corners.
void IcosphereUvs(TriangleMesh& m, const std::vector<glm::dvec3>& unit) {
  constexpr std::uint32_t kNone = 0xFFFFFFFFu;
  const std::size_t n = unit.size();
  // Each vertex's uv by the formula.
  std::vector<glm::dvec2> uv(n);
  std::vector<bool> pole(n);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3& p = unit[i];
    pole[i] = p.x == 0.0 && p.y == 0.0;
    double phi = std::atan2(p.y, p.x);
    if (phi < 0.0) phi += 2.0 * kPi;
    // + 0.0 turns atan2(-0, x) = -0 into +0; atan2(sqrt(x^2 + y^2), -z) is acos(-z), accurate
    // near the poles too.
    uv[i] = {phi / (2.0 * kPi) + 0.0, std::atan2(std::hypot(p.x, p.y), -p.z) / kPi};
  }
  // The index in m.uvs of each vertex's plain and shifted (u + 1) entry, made on first use.
  std::vector<std::uint32_t> plain(n, kNone), shifted(n, kNone);
  m.uv_faces.clear();
  m.uv_faces.reserve(m.faces.size());
  for (const auto& f : m.faces) {
    double lo = 2.0, hi = -1.0, lo_shifted = 3.0, hi_shifted = -1.0;
    for (std::uint32_t i : f) {
      if (pole[i]) continue;
      const double u = uv[i].x, shifted_u = u < 0.5 ? u + 1.0 : u;
      lo = std::min(lo, u);
      hi = std::max(hi, u);
      lo_shifted = std::min(lo_shifted, shifted_u);
      hi_shifted = std::max(hi_shifted, shifted_u);
    }
    const bool straddles = lo < 0.5 && hi >= 0.5 && hi_shifted - lo_shifted < hi - lo;
    std::array<std::uint32_t, 3> t;
    double u_sum = 0.0;
    int pole_corner = -1;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = f[k];
      if (pole[i]) {
        pole_corner = k;
        continue;
      }
      const bool shift = straddles && uv[i].x < 0.5;
      std::uint32_t& entry = shift ? shifted[i] : plain[i];
      if (entry == kNone) {
        entry = Index(m.uvs.size());
        m.uvs.push_back({uv[i].x + (shift ? 1.0 : 0.0), uv[i].y});
      }
      t[k] = entry;
      u_sum += m.uvs[entry].x;
    }
    if (pole_corner >= 0) {
      t[pole_corner] = Index(m.uvs.size());
      m.uvs.push_back({0.5 * u_sum, uv[f[pole_corner]].y});
    }
    m.uv_faces.push_back(t);
  }
}

// --- Surfaces of revolution ---------------------------------------------------------------

// A profile point with its outward unit normal, both in the (r, z) half-plane, and the
// texture v of its ring (cylindrical mapping).
struct ProfileVertex {
  glm::dvec2 p;
  glm::dvec2 n;
  double v = 0.0;
  // The curvature along the meridian when the profile samples a known curve (> 0 convex);
  // NaN: from the strip's polyline (MeridionalCurvature).
  double meridional = std::numeric_limits<double>::quiet_NaN();
};
// A smooth run of profile points; consecutive strips meet at a crease (equal positions).
using Strip = std::vector<ProfileVertex>;

// How Revolve lays out a strip's uvs. Cylindrical (the default): u = j / segments at angle
// 2 pi j / segments about z, the seam column duplicated at u = 1 (positions stay shared), v =
// ProfileVertex::v; a pole gets one uv per face, u = the mean of the face's other two corners.
// Planar (the lens caps): one uv per vertex, u = 0.5 + 0.5 u_sign x / radius, v = 0.5 + 0.5 y /
// radius.
struct StripUv {
  bool planar = false;
  double u_sign = 1.0;
  double radius = 1.0;
};

double Cross2(const glm::dvec2& a, const glm::dvec2& b) {
  return a.x * b.y - a.y * b.x;
}

// Signed curvature of the circle through a, b, c in travel order: > 0 when the path turns
// left (counter-clockwise), away from an outward normal on its right; 0 when degenerate.
double CircleCurvature(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c) {
  const double lengths = glm::length(b - a) * glm::length(c - b) * glm::length(c - a);
  return lengths > 0.0 ? 2.0 * Cross2(b - a, c - b) / lengths : 0.0;
}

// The meridian's curvature at point k of a strip (see Revolution in the header): the given
// one, else the circle through the point and its strip neighbours, that of the nearest
// interior point at a strip end, mirrored about the axis at a pole, 0 on a 2-point strip.
double MeridionalCurvature(const Strip& strip, std::size_t k) {
  if (std::isfinite(strip[k].meridional)) return strip[k].meridional;
  const std::size_t n = strip.size();
  if (n < 3) return 0.0;
  if (strip[k].p.x == 0.0) {
    const glm::dvec2 q = strip[k == 0 ? 1 : n - 2].p, mirrored(-q.x, q.y);
    return k == 0 ? CircleCurvature(mirrored, strip[k].p, q)
                  : CircleCurvature(q, strip[k].p, mirrored);
  }
  const std::size_t c = std::clamp<std::size_t>(k, 1, n - 2);
  return CircleCurvature(strip[c - 1].p, strip[c].p, strip[c + 1].p);
}

// Sweeps strips about z in `segments` steps. A strip end with r == 0 becomes one pole vertex.
// The outward side of each strip is to the right of its direction of travel; with v growing
// along it, the cylindrical uvs then read unmirrored from outside. `mappings[i]` lays out
// strip i's uvs (missing entries: cylindrical). `curvature`, when given, receives each
// vertex's principal curvatures: the meridian's and the parallel's n_r / r.
TriangleMesh Revolve(const std::vector<Strip>& strips, int segments,
                     const std::vector<StripUv>& mappings = {}, Curvatures* curvature = nullptr) {
  TriangleMesh m;
  std::vector<double> cs(segments), sn(segments);
  for (int j = 0; j < segments; ++j) {
    const double phi = 2.0 * kPi * j / segments;
    cs[j] = j == 0 ? 1.0 : std::cos(phi);
    sn[j] = j == 0 ? 0.0 : std::sin(phi);
  }
  for (std::size_t s = 0; s < strips.size(); ++s) {
    const Strip& strip = strips[s];
    const StripUv map = s < mappings.size() ? mappings[s] : StripUv{};
    // Emit the vertices of each profile point: one at a pole, else a ring; then its uvs.
    std::vector<std::uint32_t> first(strip.size()), uv_first(strip.size());
    std::vector<bool> pole(strip.size());
    for (std::size_t k = 0; k < strip.size(); ++k) {
      const ProfileVertex& v = strip[k];
      first[k] = Index(m.positions.size());
      uv_first[k] = Index(m.uvs.size());
      pole[k] = v.p.x == 0.0;
      const int count = pole[k] ? 1 : segments;
      const glm::dvec2 n = glm::normalize(v.n);
      const double k_meridian = curvature ? MeridionalCurvature(strip, k) : 0.0;
      const double k_parallel = pole[k] ? k_meridian : n.x / v.p.x;
      for (int j = 0; j < count; ++j) {
        const glm::dvec3 p(v.p.x * cs[j], v.p.x * sn[j], v.p.y);
        m.positions.push_back(p);
        m.normals.push_back(glm::normalize(glm::dvec3(v.n.x * cs[j], v.n.x * sn[j], v.n.y)));
        if (curvature) {
          // The meridian's tangent (-n_z, n_r) in (r, z), the parallel's about z.
          const glm::dvec3 meridian(-n.y * cs[j], -n.y * sn[j], n.x), parallel(-sn[j], cs[j], 0);
          curvature->push_back(k_meridian >= k_parallel
                                   ? PrincipalCurvature{k_meridian, k_parallel, meridian}
                                   : PrincipalCurvature{k_parallel, k_meridian, parallel});
        }
        // x / radius rather than x * (1 / radius): |x| <= radius keeps u, v within [0, 1].
        if (map.planar) {
          m.uvs.push_back(
              {0.5 + 0.5 * map.u_sign * (p.x / map.radius), 0.5 + 0.5 * (p.y / map.radius)});
        }
      }
      if (map.planar) continue;
      const int columns = pole[k] ? segments : segments + 1;
      for (int j = 0; j < columns; ++j) {
        const double u = pole[k] ? (j + 0.5) / segments : static_cast<double>(j) / segments;
        m.uvs.push_back({u, v.v});
      }
    }
    // Quads a b c d between consecutive points, triangles (a, b, c) and (a, c, d).
    for (std::size_t k = 0; k + 1 < strip.size(); ++k) {
      for (int j = 0; j < segments; ++j) {
        const int j1 = (j + 1) % segments;
        const std::uint32_t a = pole[k] ? first[k] : first[k] + j;
        const std::uint32_t b = pole[k] ? first[k] : first[k] + j1;
        const std::uint32_t c = pole[k + 1] ? first[k + 1] : first[k + 1] + j1;
        const std::uint32_t d = pole[k + 1] ? first[k + 1] : first[k + 1] + j;
        // Planar uvs are indexed like the vertices; cylindrical ones use column j + 1 (u = 1
        // at the seam), and a pole's entry j for the face of column j.
        std::uint32_t ta, tb, tc, td;
        if (map.planar) {
          ta = a - first[k] + uv_first[k];
          tb = b - first[k] + uv_first[k];
          tc = c - first[k + 1] + uv_first[k + 1];
          td = d - first[k + 1] + uv_first[k + 1];
        } else {
          ta = uv_first[k] + j;
          tb = uv_first[k] + (pole[k] ? j : j + 1);
          tc = uv_first[k + 1] + (pole[k + 1] ? j : j + 1);
          td = uv_first[k + 1] + j;
        }
        if (!pole[k]) {
          m.faces.push_back({a, b, c});
          m.uv_faces.push_back({ta, tb, tc});
        }
        if (!pole[k + 1]) {
          m.faces.push_back({a, c, d});
          m.uv_faces.push_back({ta, tc, td});
        }
      }
    }
  }
  return m;
}

// --- Boxes ------------------------------------------------------------------------------

TriangleMesh BoxBetween(const glm::dvec3& lo, const glm::dvec3& hi) {
  TriangleMesh m;
  // Each face: axis, side, and tangent axes u, v with u x v = outward normal; then the image's
  // right and up axes (each +-1 along an axis) with right x up = outward normal too, so the
  // image reads upright and unmirrored from outside (see Box in the header).
  struct Face {
    int axis;
    bool high;
    int u, v;
    int right, up;           // axes
    bool right_pos, up_pos;  // along +axis
  };
  const Face faces[6] = {{0, true, 1, 2, 1, 2, true, true},  {0, false, 2, 1, 1, 2, false, true},
                         {1, true, 2, 0, 0, 2, false, true}, {1, false, 0, 2, 0, 2, true, true},
                         {2, true, 0, 1, 0, 1, true, true},  {2, false, 1, 0, 0, 1, false, true}};
  for (const Face& f : faces) {
    const std::uint32_t base = Index(m.positions.size());
    glm::dvec3 n(0.0);
    n[f.axis] = f.high ? 1.0 : -1.0;
    // Corners (-u -v), (+u -v), (+u +v), (-u +v): CCW seen from outside.
    const int su[4] = {0, 1, 1, 0}, sv[4] = {0, 0, 1, 1};
    for (int k = 0; k < 4; ++k) {
      glm::dvec3 p;
      p[f.axis] = f.high ? hi[f.axis] : lo[f.axis];
      p[f.u] = su[k] ? hi[f.u] : lo[f.u];
      p[f.v] = sv[k] ? hi[f.v] : lo[f.v];
      m.positions.push_back(p);
      m.normals.push_back(n);
      // The corner's texture coordinate is 1 where it lies on the high side of the image axis.
      auto high = [&](int axis) { return (axis == f.u ? su[k] : sv[k]) != 0; };
      m.uvs.push_back(
          {high(f.right) == f.right_pos ? 1.0 : 0.0, high(f.up) == f.up_pos ? 1.0 : 0.0});
    }
    m.faces.push_back({base, base + 1, base + 2});
    m.faces.push_back({base, base + 2, base + 3});
  }
  m.uv_faces = m.faces;  // one uv per (per-face) vertex
  return m;
}

// --- Lens -------------------------------------------------------------------------------

// Sag of a spherical surface through the origin with curvature rho, at radius r (stable form,
// exact 0 for rho = 0).
double Sag(double rho, double r) {
  return rho * r * r / (1.0 + std::sqrt(std::max(0.0, 1.0 - rho * rho * r * r)));
}

// Radii of cap rings k = 0..rings, evenly spaced in arc length on the sphere; the last is h.
std::vector<double> CapRadii(double rho, double h, int rings) {
  std::vector<double> r(rings + 1);
  const double a = std::abs(rho);
  const double theta_max = a > 0.0 ? std::asin(std::min(1.0, a * h)) : 0.0;
  for (int k = 0; k <= rings; ++k) {
    const double t = static_cast<double>(k) / rings;
    r[k] = a > 0.0 ? std::sin(theta_max * t) / a : h * t;
  }
  r[rings] = h;
  return r;
}

}  // namespace

Expected<TriangleMesh> Sphere(double radius, int subdivisions, Curvatures* curvature) {
  if (Status s = CheckPositive("Sphere", "radius", radius); !s) return s.error();
  if (Status s = CheckCount("Sphere", "subdivisions", subdivisions, 0, 9); !s) return s.error();
  TriangleMesh m = UnitIcosphere(subdivisions);
  m.normals = m.positions;
  IcosphereUvs(m, m.positions);
  for (glm::dvec3& p : m.positions) p *= radius;
  if (curvature) *curvature = Umbilic(m, 1.0 / radius);
  return m;
}

Expected<TriangleMesh> UvSphere(double radius, int segments, int rings, Curvatures* curvature) {
  if (Status s = CheckPositive("UvSphere", "radius", radius); !s) return s.error();
  if (Status s = CheckCount("UvSphere", "segments", segments, 3, 1 << 16); !s) return s.error();
  if (Status s = CheckCount("UvSphere", "rings", rings, 2, 1 << 16); !s) return s.error();
  if (double(segments) * (rings + 1) > kMaxVertices) {
    return Error{"UvSphere: segments * rings is too large"};
  }
  // One smooth strip from the south pole to the north pole.
  Strip strip;
  for (int k = 0; k <= rings; ++k) {
    const double theta = kPi * k / rings;
    glm::dvec2 n(std::sin(theta), -std::cos(theta));
    if (k == 0) n = {0.0, -1.0};
    if (k == rings) n = {0.0, 1.0};
    strip.push_back({radius * n, n, static_cast<double>(k) / rings, 1.0 / radius});
  }
  if (curvature) curvature->clear();
  return Revolve({strip}, segments, {}, curvature);
}

Expected<TriangleMesh> Ellipsoid(const glm::dvec3& radii, int subdivisions, Curvatures* curvature) {
  for (int i = 0; i < 3; ++i) {
    const std::string name = std::string("radii.") + "xyz"[i];
    if (Status s = CheckPositive("Ellipsoid", name, radii[i]); !s) return s.error();
  }
  if (Status s = CheckCount("Ellipsoid", "subdivisions", subdivisions, 0, 9); !s) {
    return s.error();
  }
  TriangleMesh m = UnitIcosphere(subdivisions);
  IcosphereUvs(m, m.positions);  // of the unit sphere: the layout stretches with the radii
  m.normals.resize(m.positions.size());
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const glm::dvec3 u = m.positions[i];
    m.positions[i] = u * radii;
    m.normals[i] = glm::normalize(u / radii);  // gradient p / radii^2 = u / radii
  }
  if (curvature) {
    // The shape operator of the level set F = sum p_i^2 / radii_i^2: the Hessian diag(1 /
    // radii^2) over |grad F| / 2 = |u / radii|, on a tangent basis (e1, e2), diagonalized.
    curvature->resize(m.positions.size());
    const glm::dvec3 hessian = 1.0 / (radii * radii);
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      const glm::dvec3 n = m.normals[i];
      const glm::dvec3 e1 = AnyTangent(n), e2 = glm::cross(n, e1);
      const double g = glm::length(m.positions[i] * hessian);
      const double a = glm::dot(e1 * hessian, e1) / g, b = glm::dot(e1 * hessian, e2) / g,
                   c = glm::dot(e2 * hessian, e2) / g;
      const double mean = 0.5 * (a + c), half = std::hypot(0.5 * (a - c), b);
      const double angle = 0.5 * std::atan2(2.0 * b, a - c);
      (*curvature)[i] = {mean + half, mean - half,
                         glm::normalize(std::cos(angle) * e1 + std::sin(angle) * e2)};
    }
  }
  return m;
}

Expected<TriangleMesh> Torus(double major, double minor, int segments, int rings,
                             Curvatures* curvature) {
  if (Status s = CheckPositive("Torus", "major radius", major); !s) return s.error();
  if (Status s = CheckPositive("Torus", "minor radius", minor); !s) return s.error();
  if (!(minor < major)) {
    return BadParameter(
        "Torus", "the minor radius must be < the major radius " + std::to_string(major), minor);
  }
  if (Status s = CheckCount("Torus", "segments", segments, 3, 1 << 16); !s) return s.error();
  if (Status s = CheckCount("Torus", "rings", rings, 3, 1 << 16); !s) return s.error();
  if (double(segments) * rings > kMaxVertices) {
    return Error{"Torus: segments * rings is too large"};
  }
  TriangleMesh m;
  if (curvature) curvature->clear();
  // Vertex (i, j): angle phi_i about z, angle theta_j about the tube's centre circle.
  for (int i = 0; i < segments; ++i) {
    const double phi = 2.0 * kPi * i / segments;
    const double cp = std::cos(phi), sp = std::sin(phi);
    for (int j = 0; j < rings; ++j) {
      const double theta = 2.0 * kPi * j / rings;
      const double ct = std::cos(theta), st = std::sin(theta);
      const glm::dvec3 n(ct * cp, ct * sp, st);
      m.positions.push_back(glm::dvec3(major * cp, major * sp, 0.0) + minor * n);
      m.normals.push_back(n);
      // Round the tube 1 / minor (the larger), along the parallel n_r / r.
      if (curvature) {
        curvature->push_back({1.0 / minor, ct / (major + minor * ct), {-st * cp, -st * sp, ct}});
      }
    }
  }
  // The uv grid has the seam row and column duplicated (u = 1, v = 1), positions do not.
  for (int i = 0; i <= segments; ++i) {
    for (int j = 0; j <= rings; ++j) {
      m.uvs.push_back({static_cast<double>(i) / segments, static_cast<double>(j) / rings});
    }
  }
  auto at = [&](int i, int j) { return Index((i % segments) * rings + (j % rings)); };
  auto uv = [&](int i, int j) { return Index(i * (rings + 1) + j); };
  for (int i = 0; i < segments; ++i) {
    for (int j = 0; j < rings; ++j) {
      const std::uint32_t a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      const std::uint32_t ta = uv(i, j), tb = uv(i + 1, j), tc = uv(i + 1, j + 1),
                          td = uv(i, j + 1);
      m.faces.push_back({a, b, c});
      m.faces.push_back({a, c, d});
      m.uv_faces.push_back({ta, tb, tc});
      m.uv_faces.push_back({ta, tc, td});
    }
  }
  return m;
}

Expected<TriangleMesh> Box(const glm::dvec3& size, Curvatures* curvature) {
  for (int i = 0; i < 3; ++i) {
    const std::string name = std::string("size.") + "xyz"[i];
    if (Status s = CheckPositive("Box", name, size[i]); !s) return s.error();
  }
  TriangleMesh m = BoxBetween(-0.5 * size, 0.5 * size);
  if (curvature) *curvature = Umbilic(m, 0.0);
  return m;
}

Expected<TriangleMesh> Plate(double width, double height, double thickness, Curvatures* curvature) {
  if (Status s = CheckPositive("Plate", "width", width); !s) return s.error();
  if (Status s = CheckPositive("Plate", "height", height); !s) return s.error();
  if (Status s = CheckPositive("Plate", "thickness", thickness); !s) return s.error();
  TriangleMesh m =
      BoxBetween({-0.5 * width, -0.5 * height, 0.0}, {0.5 * width, 0.5 * height, thickness});
  if (curvature) *curvature = Umbilic(m, 0.0);
  return m;
}

Expected<double> LensEdgeThickness(const LensShape& shape) {
  const std::string name = "SphericalLens";
  if (!Finite(shape.rho1)) return BadParameter(name, "rho1 must be finite", shape.rho1);
  if (!Finite(shape.rho2)) return BadParameter(name, "rho2 must be finite", shape.rho2);
  if (Status s = CheckPositive(name, "thickness", shape.thickness); !s) return s.error();
  if (Status s = CheckPositive(name, "diameter", shape.diameter); !s) return s.error();
  if (Status s = CheckCount(name, "segments", shape.segments, 3, 1 << 16); !s) return s.error();
  if (Status s = CheckCount(name, "rings", shape.rings, 1, 1 << 16); !s) return s.error();
  if (2.0 * double(shape.segments) * (shape.rings + 1) > kMaxVertices) {
    return Error{name + ": segments * rings is too large"};
  }
  const double h = 0.5 * shape.diameter;
  const double rhos[2] = {shape.rho1, shape.rho2};
  for (int i = 0; i < 2; ++i) {
    if (std::abs(rhos[i]) * h > 1.0) {
      char text[160];
      std::snprintf(text, sizeof text,
                    ": the diameter %.17g exceeds the sphere of surface %d (radius %.17g, "
                    "rho%d = %.17g)",
                    shape.diameter, i + 1, 1.0 / std::abs(rhos[i]), i + 1, rhos[i]);
      return Error{name + text};
    }
  }
  const double edge = shape.thickness + Sag(shape.rho2, h) - Sag(shape.rho1, h);
  // Tolerate rounding for a design meant to have a sharp edge (exactly 0).
  const double tolerance = 1e-12 * std::max(shape.thickness, h);
  if (edge < -tolerance) {
    char text[200];
    std::snprintf(text, sizeof text,
                  ": the caps cross before the rim: edge thickness %.17g < 0 (axial thickness "
                  "%.17g, diameter %.17g); use a thicker lens or a smaller diameter",
                  edge, shape.thickness, shape.diameter);
    return Error{name + text};
  }
  return std::max(edge, 0.0) <= tolerance ? 0.0 : edge;
}

Expected<TriangleMesh> SphericalLens(const LensShape& shape, Curvatures* curvature) {
  Expected<double> edge = LensEdgeThickness(shape);
  if (!edge) return edge.error();
  const double h = 0.5 * shape.diameter, d = shape.thickness;
  const double rho1 = shape.rho1, rho2 = shape.rho2;

  // Cap 1, from the axis out: outward normal (rho r, rho z - 1), the negated inner normal o.
  Strip cap1;
  for (double r : CapRadii(rho1, h, shape.rings)) {
    const double z = Sag(rho1, r);
    cap1.push_back({{r, z}, glm::normalize(glm::dvec2(rho1 * r, rho1 * z - 1.0)), 0.0, rho1});
  }
  cap1.front().n = {0.0, -1.0};
  // Cap 2, from the rim in to the axis: outward normal (-rho r, 1 - rho (z - d)).
  Strip cap2;
  const std::vector<double> radii2 = CapRadii(rho2, h, shape.rings);
  for (auto it = radii2.rbegin(); it != radii2.rend(); ++it) {
    const double r = *it, sag = Sag(rho2, r);
    cap2.push_back(
        {{r, d + sag}, glm::normalize(glm::dvec2(-rho2 * r, 1.0 - rho2 * sag)), 0.0, -rho2});
  }
  cap2.back().n = {0.0, 1.0};
  cap2.back().p = {0.0, d};

  // Caps projected along the axis, the entry cap's u mirrored so that both read unmirrored
  // from outside (surface 1 is seen from -z); the rim cylindrical, v from 0 to 1 upwards.
  const StripUv entry{true, -1.0, h}, exit{true, 1.0, h};
  std::vector<Strip> strips;
  std::vector<StripUv> mappings;
  if (*edge == 0.0) {
    // Sharp edge: the caps meet in one ring (bit-identical positions).
    cap2.front().p = cap1.back().p;
    strips = {cap1, cap2};
    mappings = {entry, exit};
  } else {
    const Strip rim = {{cap1.back().p, {1.0, 0.0}, 0.0, 0.0},
                       {cap2.front().p, {1.0, 0.0}, 1.0, 0.0}};
    strips = {cap1, rim, cap2};
    mappings = {entry, StripUv{}, exit};
  }
  if (curvature) curvature->clear();
  return Revolve(strips, shape.segments, mappings, curvature);
}

Expected<TriangleMesh> Revolution(const std::vector<glm::dvec2>& profile, int segments,
                                  double crease_degrees, Curvatures* curvature) {
  const std::string name = "Revolution";
  if (Status s = CheckCount(name, "segments", segments, 3, 1 << 16); !s) return s.error();
  if (!(crease_degrees >= 0.0 && crease_degrees <= 180.0)) {
    return BadParameter(name, "crease_degrees must be in [0, 180]", crease_degrees);
  }
  if (profile.size() < 2) {
    return Error{name + ": the profile needs at least 2 points (got " +
                 std::to_string(profile.size()) + ")"};
  }
  if (double(profile.size()) * 2.0 * segments > kMaxVertices) {
    return Error{name + ": profile size * segments is too large"};
  }
  for (std::size_t i = 0; i < profile.size(); ++i) {
    const glm::dvec2& p = profile[i];
    const std::string at = name + ": profile point " + std::to_string(i);
    if (!Finite(p.x) || !Finite(p.y)) return Error{at + " is not finite"};
    if (p.x < 0.0)
      return BadParameter(name, "profile point " + std::to_string(i) + " has r < 0", p.x);
    if (p.x == 0.0 && i != 0 && i + 1 != profile.size()) {
      return Error{at + " lies on the axis (r = 0); only the end points may"};
    }
    if (i > 0 && p == profile[i - 1]) return Error{at + " repeats the point before it"};
  }
  if (profile.size() == 2 && profile[0].x == 0.0 && profile[1].x == 0.0) {
    return Error{name + ": the profile lies on the axis"};
  }

  // A profile closed at both ends is oriented counter-clockwise in (r, z) (shoelace area > 0).
  std::vector<glm::dvec2> pts = profile;
  if (pts.front().x == 0.0 && pts.back().x == 0.0) {
    double area2 = 0.0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      area2 += Cross2(pts[i], pts[(i + 1) % pts.size()]);
    }
    if (area2 < 0.0) std::reverse(pts.begin(), pts.end());
  }

  // Texture v: the arc length along the (oriented) profile, over its total length.
  std::vector<double> arc(pts.size(), 0.0);
  for (std::size_t i = 1; i < pts.size(); ++i) {
    arc[i] = arc[i - 1] + glm::length(pts[i] - pts[i - 1]);
  }
  for (std::size_t i = 1; i + 1 < pts.size(); ++i) arc[i] /= arc.back();
  arc.back() = 1.0;

  // Outward normals of the segments: right of the direction of travel.
  std::vector<glm::dvec2> seg(pts.size() - 1);
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const glm::dvec2 t = glm::normalize(pts[i + 1] - pts[i]);
    seg[i] = {t.y, -t.x};
  }

  // Split into smooth strips at creases; smooth corners take the bisector normal.
  const double crease = crease_degrees * kPi / 180.0;
  std::vector<Strip> strips(1);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i == 0 || i + 1 == pts.size()) {
      glm::dvec2 n = seg[i == 0 ? 0 : i - 1];
      if (pts[i].x == 0.0) n = {0.0, n.y < 0.0 ? -1.0 : 1.0};  // pole
      strips.back().push_back({pts[i], n, arc[i]});
      continue;
    }
    const glm::dvec2 a = seg[i - 1], b = seg[i];
    const double turn = std::abs(std::atan2(Cross2(a, b), glm::dot(a, b)));
    const glm::dvec2 sum = a + b;
    if (turn > crease || glm::length(sum) < 1e-12) {
      strips.back().push_back({pts[i], a, arc[i]});
      strips.push_back({{pts[i], b, arc[i]}});
    } else {
      strips.back().push_back({pts[i], glm::normalize(sum), arc[i]});
    }
  }
  if (curvature) curvature->clear();
  return Revolve(strips, segments, {}, curvature);
}

double WineGlassShape::BowlCentreZ() const {
  return foot_thickness + stem_height +
         std::sqrt(std::max(0.0, bowl_radius * bowl_radius - stem_radius * stem_radius));
}

Expected<std::vector<glm::dvec2>> WineGlassProfile(const WineGlassShape& g) {
  const std::string name = "WineGlass";
  if (Status s = CheckPositive(name, "bowl_radius", g.bowl_radius); !s) return s.error();
  if (Status s = CheckPositive(name, "wall", g.wall); !s) return s.error();
  if (Status s = CheckPositive(name, "stem_radius", g.stem_radius); !s) return s.error();
  if (Status s = CheckPositive(name, "stem_height", g.stem_height); !s) return s.error();
  if (Status s = CheckPositive(name, "foot_radius", g.foot_radius); !s) return s.error();
  if (Status s = CheckPositive(name, "foot_thickness", g.foot_thickness); !s) return s.error();
  if (Status s = CheckCount(name, "segments", g.segments, 3, 1 << 16); !s) return s.error();
  if (Status s = CheckCount(name, "arc_points", g.arc_points, 2, 1 << 16); !s) return s.error();
  if (!(g.lip_degrees >= 0.0 && g.lip_degrees <= 80.0)) {
    return BadParameter(name, "lip_degrees must be in [0, 80]", g.lip_degrees);
  }
  if (!(g.wall < g.bowl_radius)) {
    return BadParameter(name, "wall must be < bowl_radius", g.wall);
  }
  if (!(g.stem_radius < g.bowl_radius) || !(g.stem_radius < g.foot_radius)) {
    return BadParameter(name, "stem_radius must be < bowl_radius and < foot_radius", g.stem_radius);
  }
  const double R = g.bowl_radius, Ri = R - g.wall;
  const double stem_top = g.foot_thickness + g.stem_height;
  const double zc = g.BowlCentreZ();
  if (!(zc - Ri > stem_top)) {
    return BadParameter(name,
                        "wall must exceed bowl_radius - sqrt(bowl_radius^2 - stem_radius^2) = " +
                            std::to_string(R - (zc - stem_top)) +
                            " so that the bowl's bottom closes over the stem",
                        g.wall);
  }

  // Foot and stem, then the outer bowl arc up to the lip, then the inner arc down to the axis.
  // Angles are measured from the bowl centre's downward axis.
  std::vector<glm::dvec2> p = {{0.0, 0.0},
                               {g.foot_radius, 0.0},
                               {g.foot_radius, g.foot_thickness},
                               {g.stem_radius, g.foot_thickness},
                               {g.stem_radius, stem_top}};
  const double a0 = std::asin(g.stem_radius / R);
  const double lip = kPi / 2.0 + g.lip_degrees * kPi / 180.0;
  const int n = g.arc_points;
  for (int k = 1; k < n; ++k) {
    const double a = a0 + (lip - a0) * k / (n - 1);
    p.push_back({R * std::sin(a), zc - R * std::cos(a)});
  }
  for (int k = 0; k < n; ++k) {
    const double a = k + 1 == n ? 0.0 : lip * (1.0 - static_cast<double>(k) / (n - 1));
    p.push_back({Ri * std::sin(a), zc - Ri * std::cos(a)});
  }
  return p;
}

Expected<TriangleMesh> WineGlass(const WineGlassShape& shape, Curvatures* curvature) {
  Expected<std::vector<glm::dvec2>> profile = WineGlassProfile(shape);
  if (!profile) return profile.error();
  return Revolution(*profile, shape.segments, 30.0, curvature);
}

}  // namespace lensmap::mesh
