// lensmap — per-vertex curvature of a triangle mesh: from its normals, or from its positions.
//
// Estimators (CurvatureSettings::estimator; lensmap fit --estimator):
// - normals (the default `automatic` where the file normals pass the checks below): the shape
//   operator from normal differences (Rusinkiewicz 2004, "Estimating curvatures and their
//   derivatives on triangle meshes", as trimesh2): per face, the least-squares second
//   fundamental form of its three edges and their normal differences in the face's frame; per
//   vertex, each face's tensor rotated into the vertex's tangent plane and averaged with the
//   Voronoi corner areas, then eigen-decomposed. The normal is the file's (normalised).
// - positions (elsewhere, and `positions`): an algebraic sphere fit (Pratt-normalised, as the
//   algebraic point set surfaces of Guennebaud & Gross 2007) of the rings around the vertex
//   while their position normals stay within kSphereSpanDegrees of its own (at least
//   kSphereMinPoints points, at most `rings` rings), plus the Hessian of the points' offsets
//   from that sphere (a least-squares quadratic in the jet's tangent frame) for k1 - k2 and the
//   directions. The normal is the jet's (below). Exact on spheres.
// - jet (`jet`): CGAL's Monge_via_jet_fitting (Cazals & Pouget 2005) alone, the fit before
//   issue 28, bit for bit: the points of the N-ring neighbourhood fitted by a bivariate
//   polynomial of degree d over their PCA plane, solved by column-pivoting Householder QR (the
//   same results as CGAL's default SVD, faster: bench/fit_bench).
//
// Accuracy (tests/fit/estimator_test.cpp): unit icospheres of 42 to 10242 vertices give H and
// both curvatures within 2e-15 with their exact normals and within 6e-14 from their positions
// alone, where the jet's max error is 142% / 27% / 6% / 1.6% / 0.4% (median H 2.418 at 42
// vertices). Ellipsoid (1, 1, 0.25), median |dH|/H at 642 / 2562 / 10242 vertices: normals
// 3.0e-2 / 7.5e-3 / 2.0e-3, positions 4.2e-2 / 1.3e-2 / 4.0e-3, jet 5.6e-2 / 1.5e-2 / 4.5e-3.
// The jet (tests/fit/fit_test.cpp) overestimates H on a sphere by a bias that falls as h^2 with
// the edge length h and grows as rings^2; degree 4 cuts it to 0.03% at subdivision 4. With
// vertex noise of 2% of the edge length (subdivision 5), 3 rings keep the rms error of H at 6%
// where 1 ring reaches 117%.
//
// The file normals (mesh::TriangleMesh::file_normals, per corner) are mapped through the weld
// and checked per welded vertex: split (its corners disagree by more than kNormalSplitDegrees:
// flat shading), not unit (kNormalUnitTolerance), inward or mismatched (against the positions'
// area-weighted outward normal, kNormalMismatchDegrees), zero or not finite. Such a vertex, and
// every vertex of a face touching it, is fitted from the positions (flag bad_normal on it),
// counted by kind in the report and warned: a flat-shaded mesh gives the field of the same mesh
// without normals.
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

// How the curvature is estimated (fit --estimator).
enum class CurvatureEstimator {
  automatic,  // from the normals where the mesh has usable file normals, positions elsewhere
  normals,    // the file normals' shape operator (as automatic; the caller warns when none)
  positions,  // positions only: an algebraic sphere fit for H, the jet for k1 - k2 and d1
  jet,        // positions only: the degree-d jet alone (the fit of lensmap before issue 28)
};
// "auto", "normals", "positions", "jet".
const char* EstimatorName(CurvatureEstimator e);

struct CurvatureSettings {
  CurvatureEstimator estimator = CurvatureEstimator::automatic;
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
// estimated from the file normals (the shape operator of their differences)
inline constexpr std::uint32_t kFlagFromNormals = 1u << 12;
// the file normal here was unusable (split, inward, not unit, mismatched, zero): positions used
inline constexpr std::uint32_t kFlagBadNormal = 1u << 13;
inline constexpr std::uint32_t kUnusableMask = kFlagIsolated | kFlagTooFewPoints | kFlagFitFailed;
// Flags that mean "repaired or by design": the curvature is computed and usable.
inline constexpr std::uint32_t kInformationalMask =
    kFlagWelded | kFlagReoriented | kFlagCrease | kFlagFromNormals | kFlagBadNormal;

// Coincident vertices are welded unless their own normals are further apart than this: then
// they are a crease by design (SphericalLens's rim, Box's edges) and each side is fitted on
// its own faces.
inline constexpr double kWeldCreaseDegrees = 30.0;

// The checks of the file normals (one per welded vertex; the corners of its faces must agree).
// A normal whose length is off 1 by more than this is "not unit".
inline constexpr double kNormalUnitTolerance = 1e-3;
// The corners of a welded vertex further apart than this are "split" (flat shading).
inline constexpr double kNormalSplitDegrees = 0.01;
// More than this off the positions' area-weighted outward normal is "mismatched" (beyond 90
// "inward").
inline constexpr double kNormalMismatchDegrees = 30.0;
// The positions estimator's sphere fit takes ring after ring while every normal of the ring
// (of the positions) stays within this angle of the vertex's, once it has kSphereMinPoints;
// at most `rings` rings.
inline constexpr double kSphereSpanDegrees = 25.0;
inline constexpr std::size_t kSphereMinPoints = 10;

// Flag names, in bit order: "isolated", "nonmanifold", "boundary", "widened",
// "too_few_points", "fit_failed", "normal_fallback", "normal_mismatch", "reoriented",
// "welded", "crease", "truncated", "from_normals", "bad_normal".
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
  // The estimator (vertices in the file's numbering) and the file normals found unusable, by
  // kind (a vertex counts once, in the first kind that applies, in this order).
  std::size_t from_normals = 0;        // kFlagFromNormals
  std::size_t from_positions = 0;      // every other fitted vertex
  std::size_t bad_normals = 0;         // kFlagBadNormal: the sum of the kinds below
  std::size_t normals_nonfinite = 0;   // zero, or a non-finite component
  std::size_t normals_split = 0;       // its corners' normals disagree (flat shading)
  std::size_t normals_not_unit = 0;    // | |n| - 1 | > kNormalUnitTolerance
  std::size_t normals_inward = 0;      // against the positions' outward normal
  std::size_t normals_mismatched = 0;  // more than kNormalMismatchDegrees off it
  bool used_cgal_repair = false;       // orient_polygon_soup was needed
  std::vector<std::string> warnings;   // one sentence each, for the user
};

// The fit at every vertex, in the mesh's vertex order.
struct CurvatureField {
  int rings = 0, degree = 0;  // the settings used
  CurvatureEstimator estimator = CurvatureEstimator::automatic;
  std::vector<VertexCurvature> vertices;
  CurvatureReport report;
};

// Fits every vertex of `mesh` (positions and faces, and file_normals as the estimator says;
// the shading normals are ignored and recomputed on the repaired copy). Error: the estimator
// `normals` on a mesh without file normals. `what` names the mesh in errors (a file name, or
// "mesh"). Cost O(V * n^2) for n points per neighbourhood (about 37 for 3 rings on a regular mesh).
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
