// lensmap — per-vertex curvature of a triangle mesh by local polynomial (jet) fitting.
//
// Method (CGAL's Monge_via_jet_fitting, Cazals & Pouget 2005): for each vertex, the points of
// its N-ring neighbourhood (the vertex first) are fitted in the least-squares sense by a
// bivariate polynomial of degree d over the PCA plane of the neighbourhood; the fit's second
// fundamental form gives the principal curvatures and directions at the vertex. The linear
// system is solved by a column-pivoting Householder QR (the same results as CGAL's default SVD,
// faster: bench/fit_bench), and the matrix is filled without std::pow.
//
// Accuracy (tests/fit/fit_test.cpp): a degree-2 jet over a sphere cap overestimates H by a bias
// that falls as h^2 with the edge length h and grows as rings^2: 6% / 1.6% / 0.4% (max over
// the vertices) on icospheres of subdivision 3 / 4 / 5 with 3 rings, independent of the
// radius; degree 4 cuts it to 0.03% at subdivision 4. With vertex noise of 2% of the edge
// length (subdivision 5), 3 rings keep the rms error of H at 6% where 1 ring reaches 117%.
// Coarse meshes need fewer rings or a higher degree: on a lens cap of only 3 rings of
// faces, 3 rings span the whole cap.
//
// Conventions (this project):
// - The normal is outward: aligned with the area-weighted vertex normal of the (repaired)
//   mesh, whose faces are CCW seen from outside. The fit's own orientation is arbitrary and
//   is flipped to agree.
// - Curvature is positive where the surface is convex (bends away from its outward normal):
//   a sphere of radius r with outward normals has k1 = k2 = H = 1/r, a cavity H < 0, a
//   saddle k1 > 0 > k2. k1 >= k2, H = (k1 + k2) / 2, Gaussian curvature K = k1 k2.
// - The osculating sphere at a vertex has radius 1/|H| and its centre at p - normal / H
//   (inside the object when H > 0). Units: 1/length.
//
// Robustness: the mesh is never trusted. Before fitting, on a private copy:
// - vertices with bit-identical positions are welded (topology only; every file vertex still
//   gets its own row) unless they form a sharp crease (kWeldCreaseDegrees), degenerate faces
//   (mesh::IsDegenerateFace, or a repeated index after welding) are dropped;
// - when an edge is misoriented or non-manifold or a vertex is singular (its faces form
//   several fans), CGAL's Polygon_mesh_processing::orient_polygon_soup makes the orientation
//   consistent and splits singular vertices into one copy per fan; each vertex is then fitted
//   on its first fan only. Each connected component is then turned outward: a closed one so
//   that its signed volume is positive, or negative when it lies inside an odd number of
//   other closed components (a cavity: a hollow sphere's inner wall faces the hollow); an
//   open one to agree with most of its input faces (by area);
// - vertices where the result cannot be trusted are flagged (kFlag* bits) and, when the fit
//   is impossible, get k1 = k2 = H = 0 and the vertex normal. The output never holds NaN.
// An unusable mesh (no faces, an index out of range, a non-finite position, no face left
// after the repairs, faces spanning less than 1e-270) is an Error naming `what`. A mesh far
// from unit size (beyond 2^+-60) is fitted scaled by a power of two, exactly: any size works.
//
// Threads: vertices are fitted in parallel with TBB, each independently from the same
// read-only data, so the result is bit-identical for any number of threads.
#pragma once

#include <glm/vec3.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/expected.h"
#include "mesh/mesh.h"

namespace lensmap::fit {

// Limits of CurvatureSettings.
inline constexpr int kMinRings = 1, kMaxRings = 10;
inline constexpr int kMinDegree = 2, kMaxDegree = 4;
// How many rings beyond `rings` a too-small neighbourhood may grow to reach
// RequiredPoints(degree) points.
inline constexpr int kMaxExtraRings = 3;
// A neighbourhood holds at most this many points (the vertex and the first ones found, ring
// by ring), so that a vertex of huge valence (a fan of thousands of faces) costs a bounded
// fit (about 37 points for 3 rings on a regular mesh).
inline constexpr std::size_t kMaxNeighbourhood = 512;

struct CurvatureSettings {
  int rings = 3;    // neighbourhood: vertices within `rings` edges, in [kMinRings, kMaxRings]
  int degree = 2;   // jet (polynomial) degree d, in [kMinDegree, kMaxDegree]
  int threads = 0;  // worker threads, 0 = TBB's default (all cores or a tbb::global_control)
  // Called with (vertices fitted, vertices to fit) from worker threads, never concurrently
  // with itself (calls may be skipped; the last is (total, total)). May be empty.
  std::function<void(std::size_t, std::size_t)> progress;
};

// Points a jet of degree d needs: (d + 1)(d + 2) / 2 (6 for d = 2).
constexpr std::size_t RequiredPoints(int degree) {
  return static_cast<std::size_t>((degree + 1) * (degree + 2) / 2);
}

// Checks the ranges above; the error names the setting ("--rings"-agnostic: "rings").
Status ValidateSettings(const CurvatureSettings& settings);

// Per-vertex flags, OR-ed. kUnusableMask marks results that are placeholders (0 curvature).
inline constexpr std::uint32_t kFlagNone = 0;
// no face uses the vertex
inline constexpr std::uint32_t kFlagIsolated = 1u << 0;
// on a non-manifold edge, or singular (several fans)
inline constexpr std::uint32_t kFlagNonManifold = 1u << 1;
// on a border edge: the fit is one-sided (less accurate)
inline constexpr std::uint32_t kFlagBoundary = 1u << 2;
// neighbourhood grown beyond `rings` to get enough points
inline constexpr std::uint32_t kFlagWidened = 1u << 3;
// fewer than RequiredPoints(degree) points even widened
inline constexpr std::uint32_t kFlagTooFewPoints = 1u << 4;
// ill-conditioned or non-finite fit (e.g. collinear points)
inline constexpr std::uint32_t kFlagFitFailed = 1u << 5;
// no usable vertex normal: the orientation is arbitrary
inline constexpr std::uint32_t kFlagNormalFallback = 1u << 6;
// fitted normal more than 60 degrees off the vertex normal
inline constexpr std::uint32_t kFlagNormalMismatch = 1u << 7;
// some of its faces had their orientation reversed
inline constexpr std::uint32_t kFlagReoriented = 1u << 8;
// shares its position with another vertex (welded)
inline constexpr std::uint32_t kFlagWelded = 1u << 9;
// on a sharp crease: coincident vertices kept apart
inline constexpr std::uint32_t kFlagCrease = 1u << 10;
// neighbourhood cut at kMaxNeighbourhood points
inline constexpr std::uint32_t kFlagTruncated = 1u << 11;
inline constexpr std::uint32_t kUnusableMask = kFlagIsolated | kFlagTooFewPoints | kFlagFitFailed;
// Flags that mean "repaired or by design": the curvature is computed and usable.
inline constexpr std::uint32_t kInformationalMask = kFlagWelded | kFlagReoriented | kFlagCrease;

// Coincident vertices are welded unless their own normals are further apart than this: then
// they are a crease by design (SphericalLens's rim, Box's edges) and each side is fitted on
// its own faces.
inline constexpr double kWeldCreaseDegrees = 30.0;

// Flag names, in bit order: "isolated", "nonmanifold", "boundary", "widened",
// "too_few_points", "fit_failed", "normal_fallback", "normal_mismatch", "reoriented",
// "welded", "crease", "truncated".
std::vector<std::string> FlagNames(std::uint32_t flags);
// All flag names with their bit, in bit order.
const std::vector<std::pair<std::uint32_t, std::string>>& AllFlags();

// The fit at one vertex. All values finite. Directions unit length; (d1, d2, normal) is a
// right-handed orthonormal frame at fitted vertices (an arbitrary tangent frame otherwise).
struct VertexCurvature {
  glm::dvec3 normal{0, 0, 1};  // outward unit normal of the fitted surface
  glm::dvec3 d1{1, 0, 0};      // principal direction of k1
  glm::dvec3 d2{0, 1, 0};      // principal direction of k2
  double k1 = 0, k2 = 0;       // principal curvatures, k1 >= k2, 1/length
  double H = 0;                // mean curvature (k1 + k2) / 2
  std::uint32_t flags = 0;     // kFlag* bits
};

// What the repairs and the fit did, per kind (vertices counted in the file's numbering).
struct CurvatureReport {
  std::size_t vertices = 0;              // rows in CurvatureField::vertices
  std::size_t faces = 0;                 // faces in the input mesh
  std::size_t faces_used = 0;            // faces left after the repairs
  std::size_t degenerate_faces = 0;      // dropped (zero area, or repeated index after welding)
  std::size_t welded_vertices = 0;       // vertices merged into an earlier one
  std::size_t reoriented_faces = 0;      // faces whose orientation was reversed
  std::size_t nonmanifold_vertices = 0;  // kFlagNonManifold
  std::size_t boundary_vertices = 0;     // kFlagBoundary
  std::size_t crease_vertices = 0;       // kFlagCrease
  std::size_t truncated_vertices = 0;    // kFlagTruncated
  std::size_t isolated_vertices = 0;     // kFlagIsolated
  std::size_t widened_vertices = 0;      // kFlagWidened
  std::size_t too_few_points = 0;        // kFlagTooFewPoints
  std::size_t fit_failed = 0;            // kFlagFitFailed
  std::size_t normal_fallbacks = 0;      // kFlagNormalFallback
  std::size_t normal_mismatches = 0;     // kFlagNormalMismatch
  std::size_t flagged_vertices = 0;      // vertices with any flag outside kInformationalMask
  bool used_cgal_repair = false;         // orient_polygon_soup was needed
  std::vector<std::string> warnings;     // one sentence each, for the user
};

// The fit at every vertex, in the mesh's vertex order.
struct CurvatureField {
  int rings = 0, degree = 0;  // the settings used
  std::vector<VertexCurvature> vertices;
  CurvatureReport report;
};

// Fits every vertex of `mesh` (positions and faces; its normals are ignored and recomputed
// on the repaired copy). `what` names the mesh in errors (a file name, or "mesh"). Cost
// O(V * n^2) for n points per neighbourhood (about 37 for 3 rings on a regular mesh).
Expected<CurvatureField> ComputeCurvature(const mesh::TriangleMesh& mesh,
                                          const CurvatureSettings& settings = {},
                                          const std::string& what = "mesh");

// Summary of H over the usable vertices (flags & kUnusableMask == 0); all 0 when none.
struct CurvatureStats {
  std::size_t count = 0;
  double min = 0, median = 0, max = 0;
};
CurvatureStats MeanCurvatureStats(const CurvatureField& field);

}  // namespace lensmap::fit
