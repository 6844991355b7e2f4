// lensmap — the curvature fit's result and report: the fit in the input's numbering, the
// counts of the flags and the warnings (step 4 of ComputeCurvature), the settings' checks, the
// flag names and the statistics of H.
#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "fit/curvature.h"
#include "fit/curvature_steps.h"

namespace lensmap::fit {
namespace detail {
namespace {

std::string Plural(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

std::vector<VertexCurvature> ToInputNumbering(const std::vector<VertexCurvature>& result,
                                              const Repaired& r) {
  std::vector<std::uint32_t> group(r.welded, 0);
  for (std::uint32_t w : r.rep) ++group[w];
  std::vector<VertexCurvature> vertices(r.rep.size());
  for (std::size_t i = 0; i < r.rep.size(); ++i) {
    VertexCurvature& v = vertices[i];
    v = result[r.rep[i]];
    if (group[r.rep[i]] > 1) v.flags |= kFlagWelded;
    if (r.crease[i]) v.flags = (v.flags | kFlagCrease) & ~kFlagBoundary;
  }
  return vertices;
}

void CountFlags(const std::vector<VertexCurvature>& vertices, CurvatureReport& report) {
  for (const VertexCurvature& v : vertices) {
    const std::uint32_t f = v.flags;
    report.nonmanifold_vertices += (f & kFlagNonManifold) != 0;
    report.boundary_vertices += (f & kFlagBoundary) != 0;
    report.crease_vertices += (f & kFlagCrease) != 0;
    report.truncated_vertices += (f & kFlagTruncated) != 0;
    report.isolated_vertices += (f & kFlagIsolated) != 0;
    report.widened_vertices += (f & kFlagWidened) != 0;
    report.too_few_points += (f & kFlagTooFewPoints) != 0;
    report.fit_failed += (f & kFlagFitFailed) != 0;
    report.normal_fallbacks += (f & kFlagNormalFallback) != 0;
    report.normal_mismatches += (f & kFlagNormalMismatch) != 0;
    report.flagged_vertices += (f & ~kInformationalMask) != 0;
  }
}

void AddWarnings(const CurvatureSettings& settings, CurvatureReport& report) {
  auto& warn = report.warnings;
  if (report.degenerate_faces)
    warn.push_back(Plural(report.degenerate_faces, "degenerate face", "degenerate faces") +
                   " ignored");
  if (report.welded_vertices)
    warn.push_back(Plural(report.welded_vertices, "vertex", "vertices") +
                   " share a position with another one and were welded for the fit");
  if (report.reoriented_faces)
    warn.push_back(Plural(report.reoriented_faces, "face", "faces") +
                   " had an inconsistent or inward orientation and were reversed for the fit");
  if (report.nonmanifold_vertices)
    warn.push_back(
        Plural(report.nonmanifold_vertices, "non-manifold vertex", "non-manifold vertices") +
        " (flag nonmanifold): fitted on one sheet only");
  if (report.isolated_vertices)
    warn.push_back(Plural(report.isolated_vertices, "isolated vertex", "isolated vertices") +
                   " (no face): no curvature (flag isolated)");
  if (report.too_few_points)
    warn.push_back(Plural(report.too_few_points, "vertex has", "vertices have") +
                   " too small a neighbourhood for a degree-" + std::to_string(settings.degree) +
                   " fit (" + std::to_string(RequiredPoints(settings.degree)) +
                   " points): no curvature (flag too_few_points)");
  if (report.fit_failed)
    warn.push_back(Plural(report.fit_failed, "vertex", "vertices") +
                   ": ill-conditioned fit (e.g. collinear neighbours): no curvature (flag "
                   "fit_failed)");
  if (report.truncated_vertices)
    warn.push_back(Plural(report.truncated_vertices, "vertex has", "vertices have") +
                   " a neighbourhood of more than " + std::to_string(kMaxNeighbourhood) +
                   " points (very high valence): cut to the first ones (flag truncated)");
  if (report.normal_fallbacks)
    warn.push_back(Plural(report.normal_fallbacks, "vertex has", "vertices have") +
                   " no usable normal: orientation arbitrary (flag normal_fallback)");
  if (report.bad_normals) {
    std::string kinds;
    const std::pair<std::size_t, const char*> parts[] = {
        {report.normals_split, "split (flat shading)"},
        {report.normals_inward, "inward"},
        {report.normals_not_unit, "not unit"},
        {report.normals_mismatched, "mismatched"},
        {report.normals_nonfinite, "zero or not finite"}};
    for (const auto& [n, name] : parts)
      if (n) kinds += (kinds.empty() ? "" : ", ") + std::to_string(n) + " " + name;
    warn.push_back(Plural(report.bad_normals, "vertex has", "vertices have") +
                   " unusable file normals (" + kinds +
                   "): fitted from the positions there (flag bad_normal)");
  }
  if (report.boundary_vertices)
    warn.push_back(Plural(report.boundary_vertices, "vertex lies", "vertices lie") +
                   " on an open border: one-sided fit (flag boundary)");
}

}  // namespace detail

Status ValidateSettings(const CurvatureSettings& s) {
  if (s.rings < kMinRings || s.rings > kMaxRings)
    return Error{"rings: " + std::to_string(s.rings) + " is out of range [" +
                 std::to_string(kMinRings) + ", " + std::to_string(kMaxRings) + "]"};
  if (s.degree < kMinDegree || s.degree > kMaxDegree)
    return Error{"degree: " + std::to_string(s.degree) + " is out of range [" +
                 std::to_string(kMinDegree) + ", " + std::to_string(kMaxDegree) + "]"};
  if (s.threads < 0) return Error{"threads: must be >= 0"};
  if (s.estimator != CurvatureEstimator::automatic && s.estimator != CurvatureEstimator::normals &&
      s.estimator != CurvatureEstimator::positions && s.estimator != CurvatureEstimator::jet)
    return Error{"estimator: unknown value " + std::to_string(static_cast<int>(s.estimator))};
  return OkStatus();
}

const char* EstimatorName(CurvatureEstimator e) {
  switch (e) {
    case CurvatureEstimator::automatic:
      return "auto";
    case CurvatureEstimator::normals:
      return "normals";
    case CurvatureEstimator::positions:
      return "positions";
    case CurvatureEstimator::jet:
      return "jet";
  }
  return "auto";
}

const std::vector<std::pair<std::uint32_t, std::string>>& AllFlags() {
  static const std::vector<std::pair<std::uint32_t, std::string>> kFlags = {
      {kFlagIsolated, "isolated"},
      {kFlagNonManifold, "nonmanifold"},
      {kFlagBoundary, "boundary"},
      {kFlagWidened, "widened"},
      {kFlagTooFewPoints, "too_few_points"},
      {kFlagFitFailed, "fit_failed"},
      {kFlagNormalFallback, "normal_fallback"},
      {kFlagNormalMismatch, "normal_mismatch"},
      {kFlagReoriented, "reoriented"},
      {kFlagWelded, "welded"},
      {kFlagCrease, "crease"},
      {kFlagTruncated, "truncated"},
      {kFlagFromNormals, "from_normals"},
      {kFlagBadNormal, "bad_normal"},
  };
  return kFlags;
}

std::vector<std::string> FlagNames(std::uint32_t flags) {
  std::vector<std::string> names;
  for (const auto& [bit, name] : AllFlags())
    if (flags & bit) names.push_back(name);
  return names;
}

CurvatureStats MeanCurvatureStats(const CurvatureField& field) {
  std::vector<double> h;
  h.reserve(field.vertices.size());
  for (const VertexCurvature& v : field.vertices)
    if (!(v.flags & kUnusableMask)) h.push_back(v.H);
  CurvatureStats s;
  s.count = h.size();
  if (h.empty()) return s;
  const auto [lo, hi] = std::minmax_element(h.begin(), h.end());
  s.min = *lo;
  s.max = *hi;
  const std::size_t mid = h.size() / 2;
  std::nth_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(mid), h.end());
  s.median = h[mid];
  if (h.size() % 2 == 0) {
    const double below = *std::max_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(mid));
    s.median = 0.5 * (s.median + below);
  }
  return s;
}

}  // namespace lensmap::fit
