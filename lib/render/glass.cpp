#include "render/glass.h"

#include <array>
#include <memory>
#include <optional>

#include <glm/geometric.hpp>

#include "optics/dispersion.h"
#include "optics/frame.h"
#include "optics/interface.h"
#include "optics/quadric.h"
#include "render/lattice_lens.h"
#include "render/quadric_lenses.h"
#include "render/tir_walk.h"

namespace lensmap::render {

using scene::Environment;
using scene::Glass;
using scene::LensSource;
using scene::ObjectLens;
using scene::RenderModel;

namespace {

// A traced lens of spheres: its statuses (LensStatus), the outgoing world direction, and the
// exit point where a probe reads it.
struct LensOutcome {
  LensStatus status;
  glm::dvec3 direction;  // (set where the status is ok)
  glm::dvec3 exit;       // (set where the status is ok and the exit point is wanted)
};

// Traces a lens of spheres now: the outgoing direction alone (TraceWorldDirection, TraceWorld's
// bits), with `exit` the exit point too (exact: on the second sphere, ExitOnSecondSphere).
LensOutcome TraceLensNow(const SampleLens& sl, optics::Model model, bool mirrored, bool retry,
                         const glm::dvec3& eye, const glm::dvec3& view, bool exit) {
  optics::Traced<double> t;
  auto trace = [&](optics::Model m) {
    if (exit) {
      t = optics::TraceWorld(sl.lens, m, sl.frame, optics::Ray<double>{eye, view});
    } else {
      t.status = optics::TraceWorldDirection(sl.lens, m, sl.frame, sl.frame.ToLensPoint(eye), view,
                                             t.direction, mirrored);
    }
    return t.status;
  };
  LensOutcome o;
  o.status = TraceWithRetry(trace(model), retry, trace);
  if (o.status.status == optics::Status::ok) {
    o.direction = t.direction;
    if (exit) o.exit = model == optics::Model::exact ? ExitOnSecondSphere(sl, t) : t.origin;
  }
  return o;
}

// Applies a traced lens to its channel, in both paths (ShadeGlass's, FinishRowLens): the retry
// that found a ray counted; the direction, the exit point (`exit`), the recorded direction, the
// thickness and the lens AOV; or, where no ray traced, the fallback (the straight ray kept, in
// the scene's map).
[[gnu::always_inline]] inline std::optional<Fallback> ApplyLensOutcome(
    const LensOutcome& o, const optics::Lens<double>& lens, const glm::dvec3& axis, bool exit,
    ChannelRay& ray, double& thickness, Shaded& s, TileCounters& counters) {
  if (o.status.status != optics::Status::ok) {
    ray.mirrored = nullptr;
    return FromStatus(o.status.status);
  }
  if (o.status.model_status != optics::Status::ok)
    counters.Count(FromStatus(o.status.model_status));
  ray.dir = o.direction;
  if (exit) ray.from = o.exit;
  ray.recorded = ray.mirrored ? optics::MirrorAboutAxis(axis, ray.dir) : ray.dir;
  thickness = lens.d;
  s.lens = glm::vec3(float(lens.d), float(lens.rho1), float(lens.rho2));
  return std::nullopt;
}

// The lattice's lens of spheres at a peeled point: its osculating sphere alone (the walk of its
// total internal reflection stays in the lens's spheres, in ShadeGlass's path and the row's).
SurfacePoint SpherePoint(const SurfacePoint& sp) {
  SurfacePoint p = sp;
  p.principal = false;
  return p;
}

// Applies a walk of a total internal reflection (WalkTir) to its channel: the ray out, the path
// inside and the lens AOV (the walk's path, the two curvatures); where it did not leave, the
// total internal reflection's fallback.
[[gnu::always_inline]] inline std::optional<Fallback> ApplyWalk(
    const optics::QuadricTraced<double>& t, double k_in, double k_out, ChannelRay& ray,
    double& thickness, Shaded& s) {
  if (t.status != optics::Status::ok) return Fallback::tir;
  ray.dir = ray.recorded = t.direction;
  ray.from = t.origin;
  thickness = t.path;
  s.lens = glm::vec3(float(t.path), float(k_in), float(-k_out));
  return std::nullopt;
}

// How a channel of a sample with the lattice of lenses goes on.
enum class LocalChoice {
  spheres,  // through the lens of spheres `sl`
  decided,  // by a thin shell, the quadrics or the astigmatic lens: `ray` is final
  failed,   // no lens: `fb`
};

// The lens of channel `ch` (index nu) of a sample with the lattice of lenses, entry `in` and
// exit `out`. A hollow object crossed twice through convex (or flat) surfaces is a solid part
// (a stem, a foot), or a wall met near its silhouette, where two spheres would make a solid
// ball of it while a thin wall refracts the ray into the cavity, to cross it and the wall
// beyond. Under exact, the quadrics' path tells them apart: one that reaches the cavity's side
// of its surface crosses the cavity (PointGrid::Enters; docs/design-measurements.md). Paraxial and
// thin at an astigmatic pair: the astigmatic lens where the quadrics have a common normal, else as
// without principal curvatures; a thin shell told apart as under exact, by the quadrics' path. (The
// lens paths and the lens's degenerate cases counted once per sample, on channel 0.)
LocalChoice ChooseLocalLens(const ObjectSetup& setup, const SurfacePoint& in,
                            const SurfacePoint& out, const glm::dvec3& view, const glm::dvec3& eye,
                            double nu, int ch, ChannelRay& ray, double& thickness, Shaded& s,
                            SampleLens& sl, std::optional<Fallback>& fb, TileCounters& counters) {
  const RenderModel model = setup.model;
  const bool shell = setup.hollow() && in.curvature >= 0 && out.curvature >= 0;
  const bool astigmatic = UsesAstigmaticLens(model, in, out);
  std::optional<optics::QuadricTraced<double>> q;
  if ((model == RenderModel::exact && in.principal && out.principal &&
       (shell || Astigmatic(in) || Astigmatic(out))) ||
      (astigmatic && shell)) {
    const optics::Extent<double> box = ExtentOf(setup, setup);
    q = optics::TraceQuadrics(QuadricAt(in), QuadricAt(out), 1.0, nu, 1.0, eye, view,
                              kGuidedBounces, &box);
  }
  const bool ok = q && q->status == optics::Status::ok;
  bool thin_shell =
      shell && (!ok || setup.cavity->Enters(q->entry, q->origin, 2 * setup.cavity_spacing));
  std::optional<AstigmaticTraced> a;
  if (astigmatic && !thin_shell) {
    a = TraceAstigmatic(in, out, model, 1.0, nu, 1.0, eye, view, model == RenderModel::paraxial);
    thin_shell = shell && !a;
  }
  if (thin_shell) {
    if (ch == 0) counters.Count(LensPath::thin_shell);
    ray.from = out.position;
    if (ok && model == RenderModel::exact) {
      if (const auto t = GuidedThroughWall(setup, in, q->path, nu, eye, view)) {
        ray.dir = ray.recorded = t->direction;
        ray.from = t->origin;
        thickness = t->path;
      }
    }
    return LocalChoice::decided;
  }
  if (q && model == RenderModel::exact) {
    if (ch == 0) counters.Count(LensPath::quadric);
    if (q->status == optics::Status::total_internal_reflection) {
      // Beyond the guided bounces: walked on (the same quadrics, further).
      fb = ApplyWalk(WalkTir(in, out, 1.0, nu, 1.0, eye, view, ExtentOf(setup, setup), &counters),
                     in.curvature, out.curvature, ray, thickness, s);
      return fb ? LocalChoice::failed : LocalChoice::decided;
    }
    if (!ok) {
      fb = FromStatus(q->status);
      return LocalChoice::failed;
    }
    ray.dir = ray.recorded = q->direction;
    ray.from = q->origin;
    thickness = q->path;
    s.lens = glm::vec3(float(thickness), float(in.curvature), float(-out.curvature));
    return LocalChoice::decided;
  }
  if (a) {
    if (ch == 0) counters.Count(LensPath::quadric);
    if (a->failed) {
      fb = a->failed;
      return LocalChoice::failed;
    }
    ray.dir = ray.recorded = a->t.direction;
    ray.from = a->t.origin;
    thickness = a->d;
    s.lens = a->lens;
    return LocalChoice::decided;
  }
  fb = LocalLens(in, out, view, nu, sl, ch == 0 ? &counters : nullptr);
  return fb ? LocalChoice::failed : LocalChoice::spheres;
}

// A row lattice lens whose exit reflected totally, walked on in its two spheres (as
// ShadeGlassAlone walks them): the walk, and the spheres' curvatures for the lens AOV. (Out of
// line: rare, and kept off FinishRowLens's path; nothing of the caller's passed by address, so
// that its ray stays in registers.)
struct RowWalk {
  optics::QuadricTraced<double> t;
  double k1, k2;
};
[[gnu::noinline]] RowWalk WalkRowLens(const RowTracer& tracer, std::size_t i,
                                      const ObjectSetup& setup, const glm::dvec3& eye,
                                      const glm::dvec3& view, TileCounters& counters) {
  auto point = [](const RowTracer::LatticePoint& p) {
    SurfacePoint sp;
    sp.position = p.position;
    sp.normal = p.normal;
    sp.curvature = p.curvature;
    return sp;
  };
  const SurfacePoint a = point(tracer.lattice_entry(i)), b = point(tracer.lattice_exit(i));
  return {WalkTir(a, b, 1.0, tracer.lens(i).nu, 1.0, eye, view, ExtentOf(setup, setup), &counters),
          a.curvature, b.curvature};
}

}  // namespace

GlassPending ShadeGlassAlone(const scene::Scene& scene, const scene::Object& obj,
                             const ObjectSetup& setup, const SurfacePoint& in,
                             const SurfacePoint* out, const glm::dvec3& view, const glm::dvec3& eye,
                             TileCounters& counters, Shaded& s, const RowGlass* row) {
  const Glass& g = *setup.glass;
  const RenderModel model = setup.model;
  const double cos_i = -glm::dot(view, in.normal);
  const glm::dvec3 refl = optics::Reflect(view, in.normal);

  const bool dispersion = g.abbe > 0;
  const int channels = dispersion ? 3 : 1;
  const std::array<double, 3> iors =
      dispersion ? optics::RgbIndices(g.ior, g.abbe)
                 : std::array<double, 3>{double(g.ior), double(g.ior), double(g.ior)};
  // Absorption's path length: the lens's d once traced; before that (and for fallbacks) the
  // per-object lens's d, or the chord to the exit surface.
  double thickness = g.lens != LensSource::local ? g.object_lens.d
                     : out                       ? glm::length(out->position - in.position)
                                                 : 0.0;
  // The row traces the lens of spheres of a sample whose every lookup is at infinity.
  const bool row_traces = row && !obj.probe && !dispersion;
  std::optional<Fallback> failed;
  const glm::dvec3 straight_from = out ? out->position : in.position;
  std::array<ChannelRay, 3> rays;
  for (int ch = 0; ch < channels; ++ch) {
    ChannelRay& ray = rays[ch];
    ray = {straight_from, view, view, nullptr};
    if (model == RenderModel::none) continue;
    SampleLens sl;
    std::optional<Fallback> fb;
    bool spheres = true;
    if (g.lens == LensSource::local) {
      if (!out) {
        fb = Fallback::no_exit;
        spheres = false;
      } else {
        spheres = ChooseLocalLens(setup, in, *out, view, eye, iors[ch], ch, ray, thickness, s, sl,
                                  fb, counters) == LocalChoice::spheres;
      }
    } else {
      const ObjectLens& ol = g.object_lens;
      sl.lens = {ol.rho1, ol.rho2, ol.d, iors[ch], 1.0};
      sl.frame = setup.object_frame;
    }
    if (spheres) {
      // Procedure 11 for an object's lens: the reflected ray looked up in the pre-mirrored map.
      const bool mirrored = model == RenderModel::mirror && g.lens != LensSource::local &&
                            obj.mirrored_environment && !obj.probe;
      if (mirrored) ray.mirrored = &obj.mirrored_environment;
      const bool retry = model == RenderModel::exact && g.lens != LensSource::local;
      if (row_traces) {
        row->tracer.Put(sl.lens, sl.frame, sl.frame.ToLensPoint(eye), view,
                        {row->sample, OpticsModel(model), mirrored, retry, thickness, g.fresnel},
                        cos_i, double(g.ior));
        row->lookups.reflected = glm::vec3(refl);
        return GlassPending::trace;
      }
      fb = ApplyLensOutcome(
          TraceLensNow(sl, OpticsModel(model), mirrored, retry, eye, view, obj.probe != nullptr),
          sl.lens, sl.frame.n, obj.probe != nullptr, ray, thickness, s, counters);
      if (fb == Fallback::tir && model == RenderModel::exact && g.lens == LensSource::local) {
        const SurfacePoint a = SpherePoint(in), b = SpherePoint(*out);
        fb = ApplyWalk(
            WalkTir(a, b, 1.0, iors[ch], 1.0, eye, view, ExtentOf(setup, setup), &counters),
            a.curvature, b.curvature, ray, thickness, s);
      }
    }
    if (fb) failed = fb;
  }
  DeferredGlass own;
  DeferredGlass& dg = row ? row->lookups : own;
  dg.reflected = glm::vec3(refl);
  const double F = g.fresnel ? optics::FresnelDielectric(cos_i, double(g.ior)) : 0.0;
  SettleGlass(rays.data(), channels, failed, thickness, F, setup, scene.environment.get(), dg, s,
              counters);
  if (row && !obj.probe) return GlassPending::lookups;
  // Looked up here (the near field traces the double directions). The reflected lookup only
  // when it carries weight (Fresnel off: one lookup, as a mirror).
  glm::vec3 L[4] = {};
  for (int ch = 0; ch < channels; ++ch)
    L[ch] = rays[ch].mirrored
                ? (*rays[ch].mirrored)->Lookup(glm::vec3(rays[ch].dir))
                : NearFieldRadiance(scene, obj, rays[ch].from, rays[ch].dir, counters);
  if (F > 0) L[channels] = NearFieldRadiance(scene, obj, in.position, refl, counters);
  s.color = dg.Resolve(L);
  return GlassPending::none;
}

namespace {

// FinishRowLens's body; with kWalk, a lattice lens's total internal reflection walked on (the
// rare case, out of line: FinishRowLens's own path as without the walk).
template <bool kWalk>
[[gnu::always_inline]] inline void FinishRowLensWith(const RowTracer& tracer, std::size_t i,
                                                     const scene::Scene& scene,
                                                     const ObjectSetup& setup,
                                                     const glm::dvec3& eye, DeferredGlass& dg,
                                                     Shaded& s, TileCounters& counters) {
  const RowTracer::Slot& l = tracer.at(i);
  const glm::dvec3 view = tracer.view(i);
  ChannelRay ray{view, view, view, l.mirrored ? &setup.object->mirrored_environment : nullptr};
  double thickness = l.fallback_thickness;
  std::optional<Fallback> failed;
  const std::int64_t code = tracer.lens_code(i);
  if (code & optics::kSphereLensFlat) counters.Count(LensPath::flat);
  if (code & optics::kSphereLensConcentric) counters.Count(LensPath::concentric);
  if (code & optics::kSphereLensNegativeThickness) {
    failed = Fallback::negative_thickness;
  } else if (code & optics::kSphereLensOutsideDomain) {
    failed = Fallback::outside_domain;
  } else {
    LensOutcome o;
    o.status = {l.status, l.model_status};
    if (l.status == optics::Status::ok) o.direction = tracer.direction(i);
    failed =
        ApplyLensOutcome(o, tracer.lens(i), tracer.axis(i), false, ray, thickness, s, counters);
    if (kWalk && failed == Fallback::tir) {
      const RowWalk w = WalkRowLens(tracer, i, setup, eye, view, counters);
      failed = ApplyWalk(w.t, w.k1, w.k2, ray, thickness, s);
    }
  }
  SettleGlass(&ray, 1, failed, thickness, tracer.F(i), setup, scene.environment.get(), dg, s,
              counters);
}

[[gnu::noinline]] void FinishWalkedRowLens(const RowTracer& tracer, std::size_t i,
                                           const scene::Scene& scene, const ObjectSetup& setup,
                                           const glm::dvec3& eye, DeferredGlass& dg, Shaded& s,
                                           TileCounters& counters) {
  FinishRowLensWith<true>(tracer, i, scene, setup, eye, dg, s, counters);
}

}  // namespace

void FinishRowLens(const RowTracer& tracer, std::size_t i, const scene::Scene& scene,
                   const ObjectSetup& setup, const glm::dvec3& eye, DeferredGlass& dg, Shaded& s,
                   TileCounters& counters) {
  const RowTracer::Slot& l = tracer.at(i);
  // (Only a traced lattice lens under exact that reflected totally can walk.)
  if (l.status == optics::Status::total_internal_reflection && l.lattice &&
      l.model == optics::Model::exact) [[unlikely]] {
    FinishWalkedRowLens(tracer, i, scene, setup, eye, dg, s, counters);
    return;
  }
  FinishRowLensWith<false>(tracer, i, scene, setup, eye, dg, s, counters);
}

}  // namespace lensmap::render
