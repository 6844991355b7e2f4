#include "builder/prepare.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/phase_times.h"
#include "fit/cache.h"
#include "fit/curvature.h"
#include "fit/lens_fit.h"
#include "mesh/cavity.h"

namespace lensmap::builder {
namespace {

using scene::LensSource;
using scene::RenderModel;

// Whether a model refracts through a lens (the lattice's or the object's).
bool NeedsLens(RenderModel m) {
  return m != RenderModel::none && m != RenderModel::raytrace;
}

// What the fit of `obj` did, into stats.objects; measured against the surface the mesh is
// when asked for.
void Record(const scene::Object& obj, const fit::CurvatureField& field, bool cached,
            const PrepareOptions& options, PrepareStats& stats) {
  ObjectCurvature oc;
  oc.name = obj.name;
  oc.cached = cached;
  oc.estimator = fit::EstimatorName(field.estimator);
  oc.report = field.report;
  if (options.measure_curvature) {
    const PhaseTimer timer("curvature_reference");
    if (auto ref = fit::RecogniseEllipsoid(obj.mesh)) {
      oc.reference = ref->kind;
      oc.error = fit::MeasureCurvatureError(obj.mesh, field, *ref);
    }
  }
  stats.objects.push_back(std::move(oc));
}

// The object's curvature field: from the cache when it holds this mesh, else fitted (and
// stored).
Expected<fit::CurvatureField> FitCurvature(const scene::Object& obj, const std::string& what,
                                           const PrepareOptions& options, PrepareStats& stats) {
  const fit::CurvatureSettings settings;
  std::optional<fit::CacheKey> key;
  if (!options.cache_dir.empty()) {
    const PhaseTimer timer("curvature_cache");
    key = fit::MakeCacheKey(obj.mesh, settings);
    if (auto cached = fit::LoadCachedCurvature(options.cache_dir, *key, obj.mesh.vertex_count())) {
      ++stats.cached;
      Record(obj, *cached, true, options, stats);
      return *std::move(cached);
    }
  }
  PhaseTimer fit("curvature_fit");
  auto field = fit::ComputeCurvature(obj.mesh, settings, what);
  if (!field) return field.error();
  ++stats.fitted;
  fit.Stop();
  Record(obj, *field, false, options, stats);
  if (key) {
    const PhaseTimer store("curvature_cache");
    if (Status st = fit::StoreCachedCurvature(options.cache_dir, *key, *field); !st)
      stats.warnings.push_back(what + ": curvature cache not written: " + st.error().message);
  }
  return field;
}

Status PrepareObject(scene::Object& obj, scene::Glass& g, const scene::Scene& scene,
                     std::span<const RenderModel> models, const PrepareOptions& options,
                     PrepareStats& stats) {
  bool lens = false, mirror = false;
  for (RenderModel m : models) {
    const RenderModel used = ModelOf(g, m);
    lens = lens || NeedsLens(used);
    mirror = mirror || used == RenderModel::mirror;
  }
  const std::string what = "object \"" + obj.name + "\"";
  if (g.lens == LensSource::local && lens && obj.curvature.empty() &&
      obj.analytic_principal.size() == obj.mesh.positions.size()) {
    // A primitive's curvature in closed form (builder): no fit.
    const PhaseTimer timer("curvature_closed_form");
    ++stats.closed_form;
    obj.principal = std::move(obj.analytic_principal);
    obj.analytic_principal.clear();
    obj.curvature.resize(obj.principal.size());
    for (std::size_t i = 0; i < obj.principal.size(); ++i)
      obj.curvature[i] = 0.5f * (obj.principal[i].k1 + obj.principal[i].k2);
  }
  if (g.lens == LensSource::local && lens && obj.curvature.empty()) {
    auto field = FitCurvature(obj, what, options, stats);
    if (!field) return field.error();
    obj.curvature.resize(field->vertices.size());
    obj.principal.resize(field->vertices.size());
    for (std::size_t i = 0; i < field->vertices.size(); ++i) {
      const fit::VertexCurvature& v = field->vertices[i];
      obj.curvature[i] = float(v.H);
      obj.principal[i] = {float(v.k1), float(v.k2), glm::vec3(v.d1)};
    }
  }
  if (g.lens == LensSource::local && lens && !obj.cavity_searched) {
    // (View-independent, so found once for every frame a scene renders.)
    const PhaseTimer timer("cavity");
    mesh::SurfaceSamples cavity = mesh::CavitySurface(obj.mesh, obj.curvature);
    if (!cavity.empty()) obj.cavity = std::make_shared<mesh::PointGrid>(std::move(cavity));
    obj.cavity_searched = true;
  }
  if (g.lens == LensSource::fit && lens && !obj.lens_fitted) {
    // One lens for the object (as `lensmap fit`): the axis is the object's thinnest
    // principal axis through its centroid, oriented along the light, from the camera.
    auto field = FitCurvature(obj, what, options, stats);
    if (!field) return field.error();
    const PhaseTimer timer("lens_fit");
    const fit::PrincipalFrame pf = fit::SurfacePrincipalFrame(obj.mesh);
    fit::LensFitSettings fs;
    fs.axis = pf.axes[0];
    // (CameraSides: the same test.)
    if (glm::dot(*fs.axis, pf.centroid - scene.camera.position) < 0) fs.axis = -*fs.axis;
    fs.nu = g.ior;
    auto fitted = fit::FitLens(obj.mesh, *field, fs, what);
    if (!fitted) return fitted.error();
    const fit::LensElement& e = fitted->front();
    g.object_lens = {e.rho1, e.rho2, e.d, fitted->axis, e.vertex1};
    obj.lens_fitted = true;
  }
  if (g.lens != LensSource::local && mirror && scene.environment && !obj.mirrored_environment) {
    const PhaseTimer timer("mirrored_environment");
    auto mirrored = scene::MakeMirroredEnvironment(*scene.environment, g.object_lens.axis);
    if (!mirrored) return mirrored.error();
    obj.mirrored_environment = *mirrored;
  }
  return OkStatus();
}

// Whether the renderer reads the object's vertex grid under one of `models`
// (render::SetupObjects' test): glass with the lattice of lenses and principal curvatures under
// the exact model, hollow, astigmatic (render::AnyAstigmatic's test) or with other glass.
bool NeedsVertexGrid(const scene::Object& obj, std::span<const RenderModel> models,
                     int glass_objects) {
  const auto* g = std::get_if<scene::Glass>(&obj.material);
  if (!g || g->lens != LensSource::local || obj.principal.size() != obj.mesh.positions.size())
    return false;
  if (std::none_of(models.begin(), models.end(),
                   [&](RenderModel m) { return ModelOf(*g, m) == RenderModel::exact; }))
    return false;
  if (obj.cavity || glass_objects >= 2) return true;
  return std::any_of(obj.principal.begin(), obj.principal.end(), [](const auto& c) {
    return std::abs(c.k1 - c.k2) > 0.25f * std::max(std::abs(c.k1), std::abs(c.k2));
  });
}

}  // namespace

RenderModel ModelOf(const scene::Glass& glass, RenderModel render_model) {
  if (render_model == RenderModel::raytrace) return render_model;
  return glass.model.value_or(render_model);
}

void OverrideObjectModels(scene::Scene& scene) {
  for (scene::Object& o : scene.objects)
    if (auto* g = std::get_if<scene::Glass>(&o.material)) g->model.reset();
}

std::vector<std::vector<int>> CameraSides(const scene::Scene& scene,
                                          std::span<const glm::dvec3> cameras) {
  std::vector<std::vector<int>> sides(cameras.size(), std::vector<int>(scene.objects.size(), 0));
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const auto* g = std::get_if<scene::Glass>(&scene.objects[i].material);
    if (!g || g->lens != LensSource::fit) continue;
    const fit::PrincipalFrame pf = fit::SurfacePrincipalFrame(scene.objects[i].mesh);
    for (std::size_t c = 0; c < cameras.size(); ++c)
      sides[c][i] = glm::dot(pf.axes[0], pf.centroid - cameras[c]) < 0 ? -1 : 1;
  }
  return sides;
}

Status Prepare(scene::Scene& scene, std::span<const RenderModel> models, std::size_t* failed_object,
               const PrepareOptions& options, PrepareStats* stats) {
  PrepareStats scratch;
  PrepareStats& counted = stats ? *stats : scratch;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    scene::Object& obj = scene.objects[i];
    auto* g = std::get_if<scene::Glass>(&obj.material);
    if (!g) continue;
    if (Status st = PrepareObject(obj, *g, scene, models, options, counted); !st) {
      if (failed_object) *failed_object = i;
      return st;
    }
  }
  // Every object's bounds, and the vertex grids the models read (render/object_setup.h), once
  // for every frame and probe face.
  const PhaseTimer timer("object_geometry");
  int glass_objects = 0;
  for (const scene::Object& o : scene.objects)
    glass_objects += std::holds_alternative<scene::Glass>(o.material);
  for (scene::Object& obj : scene.objects) {
    const bool grid = NeedsVertexGrid(obj, models, glass_objects);
    if (!obj.geometry || (grid && !obj.geometry->vertices))
      obj.geometry =
          std::make_shared<const scene::ObjectGeometry>(scene::MakeObjectGeometry(obj.mesh, grid));
  }
  return OkStatus();
}

}  // namespace lensmap::builder
