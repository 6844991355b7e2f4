// lensmap fit — curvature of a mesh file and the lens of the object, as JSON.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common.h"
#include "fit/cache.h"
#include "fit/curvature.h"
#include "fit/lens_fit.h"
#include "fit/per_vertex.h"
#include "fit/reference_surface.h"
#include "io/output.h"
#include "mesh/mesh_io.h"

namespace lensmap::cli {
namespace {

using nlohmann::ordered_json;

// Meshes with at least this many vertices get a progress bar (on a terminal).
constexpr std::size_t kProgressMinVertices = 50'000;

struct FitOptions {
  std::string mesh;
  std::string estimator = "auto";
  int rings = 3;
  int degree = 2;
  std::string axis = "auto";
  std::string through;
  double ior = 1.5;
  std::string per_vertex;
  std::string output;
  bool json = false;
  int threads = 0;
  std::string reference = "auto";
  CacheOptions cache;
  bool quiet = false;
};

// "auto" or "X,Y,Z" (finite, non-zero).
bool ParseAxis(const std::string& s, std::optional<glm::dvec3>& axis) {
  if (s == "auto") {
    axis.reset();
    return true;
  }
  const std::optional<glm::dvec3> v = ParseVec3(s);
  if (!v || (v->x == 0 && v->y == 0 && v->z == 0)) return false;
  axis = v;
  return true;
}

ordered_json Vec(const glm::dvec3& v) {
  return ordered_json::array({v.x, v.y, v.z});
}

// The options of lensmap fit, into opt.
void AddFitOptions(CLI::App& sub, FitOptions* opt) {
  sub.add_option("MESH", opt->mesh, "Mesh file (OBJ, OFF, PLY, STL)")->required();
  sub.add_option("--estimator", opt->estimator,
                 "Curvature from: 'auto' (the file's normals where usable, else the positions), "
                 "'normals', 'positions' or 'jet' (the positions' jet alone)")
      ->check(CLI::IsMember({"auto", "normals", "positions", "jet"}))
      ->capture_default_str();
  sub.add_option("--rings", opt->rings, "Neighbourhood for the curvature fit, in edge rings")
      ->check(CLI::Range(fit::kMinRings, fit::kMaxRings))
      ->capture_default_str();
  sub.add_option("--degree", opt->degree, "Degree of the fitted polynomial (jet)")
      ->check(CLI::Range(fit::kMinDegree, fit::kMaxDegree))
      ->capture_default_str();
  sub.add_option("--axis", opt->axis,
                 "Light direction X,Y,Z, or 'auto' (the object's thinnest principal axis)")
      ->capture_default_str();
  sub.add_option("--through", opt->through,
                 "A point X,Y,Z on the optical axis (default: the surface's centroid)")
      ->type_name("X,Y,Z")
      ->check(Vec3Check());
  sub.add_option("--ior", opt->ior, "Index of refraction NU of the object")
      ->check(CLI::Validator(
          [](const std::string& v) {
            char* end = nullptr;
            const double x = std::strtod(v.c_str(), &end);
            return !v.empty() && *end == 0 && x > 0 && std::isfinite(x)
                       ? std::string()
                       : "expected a finite number > 0, got '" + v + "'";
          },
          "POSITIVE"))
      ->capture_default_str();
  sub.add_option("--reference", opt->reference,
                 "Measure the curvature against a surface: 'auto' (the ellipsoid or sphere the "
                 "mesh is, if it is one), 'none', sphere:CX,CY,CZ,R or ellipsoid:CX,CY,CZ,A,B,C")
      ->capture_default_str();
  sub.add_option("--per-vertex", opt->per_vertex,
                 "Write the per-vertex curvature: CSV, or PLY when the name ends in .ply");
  sub.add_option("-o,--output", opt->output, "Write the JSON summary (with the lens) here");
  sub.add_flag("--json", opt->json, "Print the JSON summary on stdout");
  sub.add_option("--threads", opt->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024));
  AddCacheOptions(sub, &opt->cache);
  sub.add_flag("--quiet", opt->quiet, "No progress bar, no warnings on stderr");
  sub.footer(
      "Curvature: per vertex, k1 >= k2 and H = (k1 + k2)/2, H > 0 where convex: from the file's\n"
      "normals (shape operator) where usable, else an algebraic sphere fit with a jet (CGAL).\n"
      "Lens: the optical axis through the object, its entry and exit points (vertex1, vertex2),\n"
      "rho1 and rho2 there (signed: > 0 when convex toward the incoming light), the\n"
      "thickness d and the index nu; the `lens` object is what `lensmap trace --lens-file`\n"
      "reads. Several entries and exits along the axis make a lens system (lens.elements).");
}

// The curvature of `m`, from the cache when it holds this file with these settings (`cached`),
// else fitted (and stored). Returns the exit code, 0 when done.
int CurvatureOf(const FitOptions& opt, const mesh::TriangleMesh& m,
                std::optional<fit::CurvatureField>& field, bool& cached,
                std::vector<std::string>& warnings) {
  fit::CurvatureSettings settings;
  for (fit::CurvatureEstimator e :
       {fit::CurvatureEstimator::automatic, fit::CurvatureEstimator::normals,
        fit::CurvatureEstimator::positions, fit::CurvatureEstimator::jet})
    if (opt.estimator == fit::EstimatorName(e)) settings.estimator = e;
  settings.rings = opt.rings;
  settings.degree = opt.degree;
  settings.threads = opt.threads;
  ProgressBar progress(!opt.quiet && StderrIsTerminal() && m.vertex_count() >= kProgressMinVertices,
                       "vertices");
  settings.progress = [&progress](std::size_t done, std::size_t total) {
    progress.Update(done, total);
  };
  const std::filesystem::path cache_dir = CacheDirOf(opt.cache);
  std::optional<fit::CacheKey> key;
  if (!cache_dir.empty()) {
    auto k = fit::MakeCacheKey(opt.mesh, settings);
    if (k) {
      key = *k;
      field = fit::LoadCachedCurvature(cache_dir, *key, m.vertex_count());
      cached = field.has_value();
    }
  }
  if (!field) {
    auto computed = fit::ComputeCurvature(m, settings, opt.mesh);
    if (!computed) return Fail("fit", computed.error().message);
    field = std::move(*computed);
    if (key) {
      const Status st = fit::StoreCachedCurvature(cache_dir, *key, *field);
      if (!st) warnings.push_back("curvature cache not written: " + st.error().message);
    }
  }
  for (const std::string& w : field->report.warnings) warnings.push_back(w);
  return kExitOk;
}

// The JSON summary: the mesh, the curvature (H's statistics `hs`, the flags) and the lens.
ordered_json Summary(const FitOptions& opt, const mesh::TriangleMesh& m,
                     const fit::CurvatureField& field, bool cached, const fit::FittedLens& lens,
                     const fit::CurvatureStats& hs, const ordered_json& reference,
                     const std::vector<std::string>& warnings,
                     std::chrono::steady_clock::time_point start) {
  ordered_json flags = ordered_json::object();
  for (const auto& [bit, name] : fit::AllFlags()) {
    std::size_t n = 0;
    for (const fit::VertexCurvature& v : field.vertices) n += (v.flags & bit) != 0;
    flags[name] = n;
  }
  const fit::LensElement& front = lens.front();
  ordered_json elements = ordered_json::array();
  for (const fit::LensElement& e : lens.elements)
    elements.push_back({{"vertex1", Vec(e.vertex1)},
                        {"vertex2", Vec(e.vertex2)},
                        {"rho1", e.rho1},
                        {"rho2", e.rho2},
                        {"d", e.d},
                        {"gap", e.gap}});
  ordered_json j;
  j["mesh"] = opt.mesh;
  j["vertices"] = m.vertex_count();
  j["faces"] = m.face_count();
  j["flagged_vertices"] = field.report.flagged_vertices;
  j["curvature"] = {{"mean_H", {{"min", hs.min}, {"median", hs.median}, {"max", hs.max}}},
                    {"estimator", fit::EstimatorName(field.estimator)},
                    {"from_normals", field.report.from_normals},
                    {"from_positions", field.report.from_positions},
                    {"bad_normals",
                     {{"total", field.report.bad_normals},
                      {"split", field.report.normals_split},
                      {"inward", field.report.normals_inward},
                      {"not_unit", field.report.normals_not_unit},
                      {"mismatched", field.report.normals_mismatched},
                      {"nonfinite", field.report.normals_nonfinite}}},
                    {"rings", field.rings},
                    {"degree", field.degree},
                    {"cached", cached},
                    {"flags", flags},
                    {"reference", reference}};
  j["lens"] = {{"axis", Vec(lens.axis)},
               {"vertex", Vec(front.vertex1)},
               {"vertex1", Vec(front.vertex1)},
               {"vertex2", Vec(front.vertex2)},
               {"rho1", front.rho1},
               {"rho2", front.rho2},
               {"d", front.d},
               {"nu", lens.nu},
               {"automatic_axis", lens.automatic_axis},
               {"elements", elements}};
  j["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  j["warnings"] = warnings;
  return j;
}

// The reference surface of --reference for `m`: given, recognised ('auto') or none.
struct Reference {
  std::optional<fit::ReferenceSurface> surface;
  bool given = false;
};
Expected<Reference> ReferenceOf(const std::string& text, const mesh::TriangleMesh& m) {
  Reference r;
  if (text == "none") return r;
  if (text == "auto") {
    r.surface = fit::RecogniseEllipsoid(m);
    return r;
  }
  auto s = fit::ParseReferenceSurface(text);
  if (!s) return Error{"--" + s.error().message};
  r.surface = *s;
  r.given = true;
  return r;
}

// curvature.reference: null, or the surface and the fit's error against it.
ordered_json ReferenceJson(const Reference& r, const mesh::TriangleMesh& m,
                           const fit::CurvatureField& field, fit::CurvatureError& error) {
  if (!r.surface) return nullptr;
  error = fit::MeasureCurvatureError(m, field, *r.surface);
  return {{"kind", r.surface->kind},
          {"source", r.given ? "given" : "recognised"},
          {"center", Vec(r.surface->center)},
          {"radii", Vec(r.surface->radii)},
          {"error",
           {{"vertices", error.vertices},
            {"median_H", error.median_H},
            {"max_H", error.max_H},
            {"median_k", error.median_k},
            {"max_k", error.max_k}}}};
}

// lensmap fit: the mesh, its curvature, the lens, the summary and the files.
int RunFit(const FitOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  std::optional<glm::dvec3> axis;
  if (!ParseAxis(opt.axis, axis))
    return FailUsage("fit", "--axis " + opt.axis +
                                ": expected 'auto' or three finite numbers X,Y,Z, not all zero");
  std::vector<std::string> warnings;
  // The outputs, one transaction written at the end: a failing fit leaves no file.
  std::vector<std::filesystem::path> outputs;
  for (const std::string* o : {&opt.per_vertex, &opt.output})
    if (!o->empty()) outputs.emplace_back(*o);
  if (const Status st = io::CheckOutputs(outputs, {opt.mesh}); !st)
    return Fail("fit", st.error().message);
  io::OutputTransaction files;

  // Read the mesh.
  mesh::MeshReport mesh_report;
  mesh::ReadLimits limits;
  limits.compute_normals = false;
  auto mesh_or = mesh::ReadMesh(opt.mesh, limits, &mesh_report);
  if (!mesh_or) return Fail("fit", mesh_or.error().message);
  const mesh::TriangleMesh& m = *mesh_or;
  for (const std::string& w : mesh_report.warnings) warnings.push_back(opt.mesh + ": " + w);
  auto reference = ReferenceOf(opt.reference, m);
  if (!reference) return FailUsage("fit", reference.error().message);

  // Curvature, from the cache when it holds this file with these settings.
  std::optional<fit::CurvatureField> field;
  bool cached = false;
  if (const int code = CurvatureOf(opt, m, field, cached, warnings); code != kExitOk) return code;

  if (!opt.per_vertex.empty()) {
    auto bytes = fit::PerVertexFile(opt.per_vertex, m, *field);
    if (!bytes) return Fail("fit", bytes.error().message);
    files.AddBytes(opt.per_vertex, std::move(*bytes));
  }

  // The lens.
  fit::LensFitSettings ls;
  ls.axis = axis;
  if (!opt.through.empty()) ls.through = *ParseVec3(opt.through);
  ls.nu = opt.ior;
  auto lens_or = fit::FitLens(m, *field, ls, opt.mesh);
  if (!lens_or) return Fail("fit", lens_or.error().message);
  const fit::FittedLens& lens = *lens_or;
  for (const std::string& w : lens.warnings) warnings.push_back(w);

  // Summary.
  const fit::CurvatureStats hs = fit::MeanCurvatureStats(*field);
  fit::CurvatureError error;
  const ordered_json ref_json = ReferenceJson(*reference, m, *field, error);
  const ordered_json j = Summary(opt, m, *field, cached, lens, hs, ref_json, warnings, start);
  const fit::LensElement& front = lens.front();

  if (!opt.quiet)
    for (const std::string& w : warnings) Warn("fit", w);
  if (!opt.output.empty()) files.AddBytes(opt.output, j.dump(2) + "\n");
  if (const Status st = files.Commit(); !st) return Fail("fit", st.error().message);
  if (opt.json) {
    std::cout << j.dump() << std::endl;
  } else if (opt.output.empty()) {
    std::printf("%s: %zu vertices, %zu faces, %zu flagged; H median %.6g [%.6g, %.6g]\n",
                opt.mesh.c_str(), m.vertex_count(), m.face_count(), field->report.flagged_vertices,
                hs.median, hs.min, hs.max);
    std::printf("lens: rho1 %.6g, rho2 %.6g, d %.6g, nu %g, axis (%g, %g, %g)%s\n", front.rho1,
                front.rho2, front.d, lens.nu, lens.axis.x, lens.axis.y, lens.axis.z,
                lens.elements.size() > 1 ? " (first of a system; see --json)" : "");
    if (reference->surface) {
      const glm::dvec3 r = reference->surface->radii;
      std::printf("reference: %s %s, radii (%g, %g, %g); H error median %.3g%%, max %.3g%%\n",
                  reference->given ? "given" : "recognised", reference->surface->kind.c_str(), r.x,
                  r.y, r.z, 100 * error.median_H, 100 * error.max_H);
    }
  }
  return kExitOk;
}

}  // namespace

Runner SetupFit(CLI::App& sub) {
  auto opt = std::make_shared<FitOptions>();
  AddFitOptions(sub, opt.get());
  return [opt]() -> int { return RunFit(*opt); };
}

}  // namespace lensmap::cli
