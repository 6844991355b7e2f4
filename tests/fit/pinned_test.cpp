// Pins the per-vertex output of ComputeCurvature on the bundled meshes and on primitives
// damaged to go through every repair: exact flag counts, and H and weighted sums of every
// vertex's values to 1e-10 (relative). A change here is a change of the fit's results. They pin
// the jet estimator (CurvatureEstimator::jet), the fit before issue 28, kept bit for bit.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fit/curvature.h"
#include "mesh/mesh_io.h"
#include "mesh/primitives.h"
#include "test_paths.h"

namespace lensmap::fit {
namespace {

using glm::dvec3;
using mesh::TriangleMesh;

TriangleMesh ReadBundled(const std::string& name) {
  mesh::ReadLimits limits;
  limits.compute_normals = false;  // as `lensmap fit` reads
  auto m = mesh::ReadMesh(std::string(LENSMAP_SOURCE_DIR) + "/data/meshes/" + name, limits);
  EXPECT_TRUE(m.ok()) << (m.ok() ? "" : m.error().message);
  return m.ok() ? std::move(*m) : TriangleMesh{};
}

// A sphere with one face in seven reversed, a face repeated in the other orientation, one
// vertex duplicated (welded), a degenerate face and an isolated vertex.
TriangleMesh DamagedSphere() {
  TriangleMesh m = *mesh::Sphere(1.0, 3);
  m.normals.clear();
  for (std::size_t k = 0; k < m.face_count(); k += 7) std::swap(m.faces[k][1], m.faces[k][2]);
  m.faces.push_back({m.faces[10][0], m.faces[10][2], m.faces[10][1]});
  const std::uint32_t a = m.faces[20][0], b = m.faces[20][1];
  m.positions.push_back(m.positions[a]);
  m.faces[20][0] = static_cast<std::uint32_t>(m.vertex_count() - 1);
  m.faces.push_back({a, b, a});
  m.positions.push_back({4, 4, 4});
  return m;
}

// Two closed shells, the inner one a cavity (facing the hollow), and a third sphere touching
// the outer one at a vertex (a singular vertex: two fans).
TriangleMesh HollowAndTouching() {
  TriangleMesh m = *mesh::Sphere(2.0, 2);
  m.normals.clear();
  auto add = [&](const TriangleMesh& part, dvec3 offset, bool reverse) {
    const auto base = static_cast<std::uint32_t>(m.vertex_count());
    for (const dvec3& p : part.positions) m.positions.push_back(p + offset);
    for (auto f : part.faces) {
      if (reverse) std::swap(f[1], f[2]);
      m.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
    }
  };
  add(*mesh::Sphere(1.5, 2), dvec3(0), true);
  std::size_t top = 0;
  for (std::size_t i = 0; i < m.vertex_count(); ++i)
    if (m.positions[i].z > m.positions[top].z) top = i;
  const std::size_t before = m.vertex_count();
  add(*mesh::Sphere(1.0, 2), dvec3(0, 0, m.positions[top].z + 1.0), false);
  for (std::size_t i = before; i < m.vertex_count(); ++i)  // its bottom vertex is `top`
    if (m.positions[i].z < m.positions[top].z + 1e-12)
      for (auto& f : m.faces)
        for (auto& v : f)
          if (v == i) v = static_cast<std::uint32_t>(top);
  return m;
}

struct Pin {
  std::vector<std::size_t> counts;  // see Counts()
  std::vector<double> h;            // H at vertices 0, n/3, 2n/3, n-1
  double sum_h, sum_k, sum_n, sum_d;
};

std::vector<std::size_t> Counts(const CurvatureReport& r) {
  return {r.faces_used,           r.degenerate_faces,
          r.welded_vertices,      r.reoriented_faces,
          r.nonmanifold_vertices, r.boundary_vertices,
          r.crease_vertices,      r.truncated_vertices,
          r.isolated_vertices,    r.widened_vertices,
          r.too_few_points,       r.fit_failed,
          r.normal_fallbacks,     r.normal_mismatches,
          r.flagged_vertices,     static_cast<std::size_t>(r.used_cgal_repair)};
}

void ExpectPinned(const std::string& name, const TriangleMesh& m, int rings, int degree,
                  const Pin& pin) {
  SCOPED_TRACE(name);
  CurvatureSettings s;
  s.estimator = CurvatureEstimator::jet;
  s.rings = rings;
  s.degree = degree;
  const auto f = ComputeCurvature(m, s, name);
  ASSERT_TRUE(f.ok()) << f.error().message;
  const std::size_t n = f->vertices.size();
  ASSERT_EQ(n, m.vertex_count());
  const std::vector<std::size_t> idx = {0, n / 3, 2 * n / 3, n - 1};
  double sum_h = 0, sum_k = 0, sum_n = 0, sum_d = 0;
  const dvec3 probe(1.0, std::sqrt(2.0), std::sqrt(3.0));
  for (std::size_t i = 0; i < n; ++i) {
    const VertexCurvature& v = f->vertices[i];
    const double w = 1.0 + static_cast<double>(i % 7);
    sum_h += w * v.H;
    sum_k += w * v.k1 * v.k2;
    sum_n += w * glm::dot(v.normal, probe);
    sum_d += w * (glm::dot(v.d1, probe) + 2 * glm::dot(v.d2, probe));
  }
  if (std::getenv("LENSMAP_PRINT_PINS")) {
    std::printf("%s {{", name.c_str());
    for (std::size_t c : Counts(f->report)) std::printf("%zu, ", c);
    std::printf("}, {");
    for (std::size_t i : idx) std::printf("%.14g, ", f->vertices[i].H);
    std::printf("}, %.14g, %.14g, %.14g, %.14g}\n", sum_h, sum_k, sum_n, sum_d);
  }
  if (pin.counts.empty()) return;
  EXPECT_EQ(Counts(f->report), pin.counts);
  auto near = [](double got, double want) {
    EXPECT_NEAR(got, want, 1e-10 * std::max(1.0, std::abs(want)));
  };
  for (std::size_t k = 0; k < idx.size(); ++k) near(f->vertices[idx[k]].H, pin.h[k]);
  near(sum_h, pin.sum_h);
  near(sum_k, pin.sum_k);
  near(sum_n, pin.sum_n);
  near(sum_d, pin.sum_d);
}

TEST(FitPinned, BundledMeshes) {
  ExpectPinned("icosphere.obj", ReadBundled("icosphere.obj"), 3, 2,
               {{80, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                {2.1831092398241, 2.4177909492292, 2.4177909492292, 2.4177909492292},
                396.09756596609,
                933.86708756247,
                -4.5716622872524,
                -135.47347472636});
  ExpectPinned("icosphere.obj d3", ReadBundled("icosphere.obj"), 1, 3,
               {{80, 0, 0, 0, 0, 0, 0, 0, 0, 42, 0, 0, 0, 0, 42, 0},
                {1.4502408254835, 1.5766579519399, 1.5766579519399, 1.5766579519399},
                259.44259948827,
                400.88554869015,
                -4.5716622872524,
                -106.953754096});
  ExpectPinned("biconvex_lens.ply", ReadBundled("biconvex_lens.ply"), 3, 2,
               {{144, 0, 0, 0, 0, 0, 48, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                {0.61639690119388, 0.44190214214622, 0.44190214214622, 0.61639690119388},
                184.0994978352,
                78.234460644522,
                18.413840825612,
                -94.213222153868});
  ExpectPinned("biconvex_lens.ply r2", ReadBundled("biconvex_lens.ply"), 2, 2,
               {{144, 0, 0, 0, 0, 0, 48, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                {0.55207486500041, 0.50440847796067, 0.50440847796067, 0.55207486500041},
                188.13085450318,
                82.137849220072,
                18.221409785478,
                -103.70031467102});
}

TEST(FitPinned, PrimitivesThroughEveryRepair) {
  ExpectPinned("torus", *mesh::Torus(2.0, 0.7, 32, 12), 3, 2,
               {{768, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                {1.6100511925704, 1.1427395189081, 1.1427395189081, 1.3276506970739},
                1833.0853567357,
                78.234114460903,
                1.7748876822731,
                37.410732394541});
  ExpectPinned("damaged sphere", DamagedSphere(), 3, 2,
               {{1281, 1, 1, 183, 3, 3, 0, 0, 1, 0, 0, 0, 0, 0, 4, 1},
                {1.047099379344, 1.0594096039914, 1.0583302651409, 0},
                2715.8684385361,
                2871.1447912944,
                4.5365932179395,
                -823.79719605351});
  ExpectPinned("hollow and touching", HollowAndTouching(), 2, 2,
               {{960, 0, 1, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 1},
                {0.54603310635863, -0.72804414181151, 1.0920662127173, 1.1173379103213},
                596.36283299422,
                1348.407009052,
                -24.375067817822,
                208.63105010827});
}

}  // namespace
}  // namespace lensmap::fit
