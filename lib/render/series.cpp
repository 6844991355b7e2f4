#include "render/series.h"

#include <array>
#include <optional>

#include <glm/geometric.hpp>
#include <glm/vector_relational.hpp>

#include "optics/dispersion.h"
#include "optics/interface.h"
#include "optics/quadric.h"
#include "render/lattice_lens.h"
#include "render/medium_stack.h"
#include "render/quadric_lenses.h"
#include "render/tir_walk.h"

namespace lensmap::render {

using scene::Glass;
using scene::Object;
using scene::RenderModel;
using scene::Scene;

namespace {

// The glass objects along a peeled ray (MediumStack); the index around the ray: the innermost
// object's (channel ch of its indices), 1 outside; the absorption of the innermost, if any.
using Media = MediumStack<kMaxLayers>;

double IndexAround(const Media& media, const std::vector<ObjectSetup>& setup, int ch) {
  if (media.empty()) return 1.0;
  const Glass& g = *setup[std::size_t(media.Top())].glass;
  return g.abbe > 0 ? optics::RgbIndices(g.ior, g.abbe)[ch] : double(g.ior);
}

const scene::Absorption* AbsorbingAround(const Media& media,
                                         const std::vector<ObjectSetup>& setup) {
  if (media.empty()) return nullptr;
  const scene::Absorption& a = setup[std::size_t(media.Top())].absorption;
  return a.absorbs ? &a : nullptr;
}

// One lens of a series, from the ray (o, dir) between the media nu_before | nu | nu_after: at
// the quadrics (TraceSeriesQuadrics) or through the spheres' lens with the object's model.
// `failed` when the lens does not exist or does not trace; else the outgoing ray, the length
// inside (the lens's d for the spheres), whether it left back through the entry, and the lens
// AOV's (d, rho1, rho2). Degenerate cases counted in `counters` unless null; total internal
// reflections walked on (WalkTir) in `walks`, every channel's.
struct SeriesElement {
  std::optional<Fallback> failed;
  glm::dvec3 origin{0}, direction{0};
  double path = 0;
  bool back = false;
  glm::vec3 lens{0};
};

// A series element's ray after a total internal reflection walked on (WalkTir), or its
// fallback (tir) where the walk did not leave.
SeriesElement WalkedElement(const optics::QuadricTraced<double>& q, const SurfacePoint& a,
                            const SurfacePoint& b) {
  SeriesElement e;
  if (q.status != optics::Status::ok) {
    e.failed = Fallback::tir;
    return e;
  }
  e.origin = q.origin;
  e.direction = q.direction;
  e.path = q.path;
  e.back = q.back;
  e.lens =
      glm::vec3(float(glm::length(q.origin - q.entry)), float(a.curvature), float(-b.curvature));
  return e;
}

SeriesElement TraceSeriesElement(const SurfacePoint& a, const SurfacePoint& b, RenderModel model,
                                 double nu_before, double nu, double nu_after, const glm::dvec3& o,
                                 const glm::dvec3& dir, TileCounters* counters, bool hollow,
                                 const optics::Extent<double>& extent, TileCounters& walks) {
  SeriesElement e;
  if (const auto q = TraceSeriesQuadrics(a, b, model, nu_before, nu, nu_after, o, dir, &extent)) {
    if (counters) counters->Count(LensPath::quadric);
    if (q->status == optics::Status::total_internal_reflection)
      return WalkedElement(WalkTir(a, b, nu_before, nu, nu_after, o, dir, extent, &walks), a, b);
    if (q->status != optics::Status::ok) {
      e.failed = FromStatus(q->status);
      return e;
    }
    e.origin = q->origin;
    e.direction = q->direction;
    e.path = q->path;
    e.back = q->back;
    e.lens = glm::vec3(float(glm::length(q->origin - q->entry)), float(a.curvature),
                       float(-b.curvature));
    return e;
  }
  // (Paraxial: radial at a hollow object's walls; along the ray through a solid, whose far
  // vertex plane can lie beyond the next surface: docs/design-measurements.md.)
  if (const auto t = UsesAstigmaticLens(model, a, b)
                         ? TraceAstigmatic(a, b, model, nu_before, nu, nu_after, o, dir,
                                           model == RenderModel::paraxial && hollow)
                         : std::nullopt) {
    if (counters) counters->Count(LensPath::quadric);
    e.failed = t->failed;
    e.origin = t->t.origin;
    e.direction = t->t.direction;
    e.path = t->d;
    e.lens = t->lens;
    return e;
  }
  SampleLens sl;
  e.failed = LocalLens(a, b, dir, nu, sl, counters,
                       model == RenderModel::exact || model == RenderModel::paraxial);
  if (e.failed) return e;
  const optics::Traced<double> t =
      optics::TraceElementWorld(sl.lens.rho1, sl.lens.rho2, sl.lens.d, nu_before, nu, nu_after,
                                OpticsModel(model), sl.frame, optics::Ray<double>{o, dir});
  if (t.status == optics::Status::total_internal_reflection && model == RenderModel::exact) {
    // Walked on in the lens's two spheres (the points' osculating spheres).
    SurfacePoint sa = a, sb = b;
    sa.principal = sb.principal = false;
    return WalkedElement(WalkTir(sa, sb, nu_before, nu, nu_after, o, dir, extent, &walks), sa, sb);
  }
  if (t.status != optics::Status::ok) {
    e.failed = FromStatus(t.status);
    return e;
  }
  e.origin = model == RenderModel::exact ? ExitOnSecondSphere(sl, t) : t.origin;
  e.direction = t.direction;
  e.path = sl.lens.d;
  e.lens = glm::vec3(float(sl.lens.d), float(sl.lens.rho1), float(sl.lens.rho2));
  return e;
}

}  // namespace

Shaded ShadeSeries(const Scene& scene, const std::vector<ObjectSetup>& setup,
                   std::span<const Layer> layers, const glm::dvec3& view, const glm::dvec3& eye,
                   TileCounters& counters) {
  const Layer& entry = layers[0];
  const Object& obj = scene.objects[entry.object];
  const Glass& g = *setup[entry.object].glass;
  Shaded s;
  s.glass = true;
  s.layers = int(layers.size());
  s.depth = float(entry.sp.depth);
  s.normal = glm::vec3(entry.sp.normal);
  counters.samples++;
  const double F =
      g.fresnel ? optics::FresnelDielectric(-glm::dot(view, entry.sp.normal), double(g.ior)) : 0.0;
  bool dispersion = false;
  for (const Layer& l : layers) dispersion = dispersion || setup[l.object].glass->abbe > 0;
  glm::vec3 transmitted(0);
  std::optional<Fallback> failed;
  for (int ch = 0; ch < (dispersion ? 3 : 1); ++ch) {
    const int index_ch = dispersion ? ch : 1;
    glm::dvec3 o = eye, dir = view;
    glm::vec3 T(1.0f);
    Media media;
    std::optional<Fallback> fb;
    std::uint32_t last = entry.object;  // the object the ray left last: its probe looks it up
    // The walls crossed so far into a cavity (a hollow object's front face, then its back
    // face), with the indices outside, inside and in the cavity.
    struct Wall {
      std::size_t at;
      double outside, glass, cavity;
    };
    std::array<Wall, kMaxLayers / 2> walls;
    int wall_count = 0;
    for (std::size_t i = 0; i < layers.size() && !fb;) {
      const Layer& a = layers[i];
      const double n_before = IndexAround(media, setup, index_ch);
      media.Cross(std::int32_t(a.object), a.back);
      const double n_in = IndexAround(media, setup, index_ch);
      const scene::Absorption* inside = AbsorbingAround(media, setup);
      if (i + 1 == layers.size()) {
        // A surface on its own: Snell at the peeled point with its normal facing the ray.
        const glm::dvec3 nf = glm::dot(a.sp.normal, dir) < 0 ? a.sp.normal : -a.sp.normal;
        const optics::Interaction<double> r = optics::Refract(dir * n_before, nf, n_before, n_in);
        if (r.status != optics::Status::ok) {
          fb = FromStatus(r.status);
          break;
        }
        o = a.sp.position;
        dir = glm::normalize(r.s);
        last = a.object;
        ++i;
        continue;
      }
      const Layer& b = layers[i + 1];
      media.Cross(std::int32_t(b.object), b.back);
      const double n_after = IndexAround(media, setup, index_ch);
      const SeriesElement e =
          TraceSeriesElement(a.sp, b.sp, setup[a.object].model, n_before, n_in, n_after, o, dir,
                             ch == 0 ? &counters : nullptr, setup[a.object].hollow(),
                             ExtentOf(setup[a.object], setup[b.object]), counters);
      if (e.failed) {
        if (*e.failed == Fallback::miss && i > 0 && a.object == b.object && !a.back && b.back) {
          // The bent ray passes by a whole object the straight view ray met (its entry and
          // exit crossed on the media stack: as before it).
          i += 2;
          continue;
        }
        fb = e.failed;
        break;
      }
      if (i == 0) s.lens = e.lens;
      if (inside) T *= inside->Transmittance(e.path);
      o = e.origin;
      dir = e.direction;
      last = b.object;
      // Guided back out through the entry surface: what the view ray met beyond is not on this
      // ray's way. What is: the far side of the walls around it, those crossed into their
      // cavity before it whose bounding box holds where it left (a tumbler around its water),
      // innermost first, each through its quadrics' far sides (the inner one into the glass,
      // the outer one out of it). A wall the ray does not meet so is passed by.
      if (e.back) {
        for (int w = wall_count - 1; w >= 0; --w) {
          const Wall& wall = walls[w];
          const Layer& outer = layers[wall.at];
          const Layer& inner = layers[wall.at + 1];
          const ObjectSetup& os = setup[outer.object];
          if (os.model != RenderModel::exact || !outer.sp.principal || !inner.sp.principal ||
              glm::any(glm::lessThan(o, os.lo)) || glm::any(glm::greaterThan(o, os.hi)))
            continue;
          const optics::Extent<double> box = ExtentOf(os, os);
          const optics::QuadricTraced<double> q =
              optics::TraceQuadrics(QuadricAt(inner.sp), QuadricAt(outer.sp), wall.cavity,
                                    wall.glass, wall.outside, o, dir, 0, &box);
          if (q.status != optics::Status::ok || q.back) continue;
          if (const scene::Absorption& ab = os.absorption; ab.absorbs)
            T *= ab.Transmittance(q.path);
          o = q.origin;
          dir = q.direction;
          last = outer.object;
        }
        break;
      }
      if (a.object == b.object && !a.back && b.back && setup[a.object].hollow() &&
          wall_count < int(walls.size()))
        walls[wall_count++] = {i, n_before, n_in, n_after};
      i += 2;
      // The gap to the next lens, in the medium between (a chord of the view ray).
      if (i < layers.size())
        if (const scene::Absorption* gap = AbsorbingAround(media, setup))
          T *= gap->Transmittance(glm::length(layers[i].sp.position - b.sp.position));
    }
    if (fb) {
      failed = fb;
      o = eye;
      dir = view;
      T = glm::vec3(1.0f);
    }
    const glm::vec3 L =
        T * NearFieldRadiance(scene, scene.objects[fb ? entry.object : last], o, dir, counters);
    if (dispersion)
      transmitted[ch] = L[ch];
    else
      transmitted = L;
    if (!dispersion || ch == 1) s.direction = glm::vec3(dir);
  }
  if (failed) {
    counters.Count(*failed);
    s.fell_back = true;
  }
  const glm::dvec3 refl = optics::Reflect(view, entry.sp.normal);
  s.color = F > 0 ? float(F) * NearFieldRadiance(scene, obj, entry.sp.position, refl, counters) +
                        float(1 - F) * transmitted
                  : transmitted;
  return s;
}

int ContiguousLayers(const Geometry& geo, const std::vector<ObjectSetup>& setup,
                     const std::int32_t* layer, int count) {
  if (count <= 2) return count;  // (an entry, then at most one surface: nothing to cut)
  Media media;
  for (int j = 0; j + 1 < count; ++j) {
    const ScreenTri& t = *geo.tris[layer[j]];
    media.Cross(std::int32_t(t.object), t.back_facing);
    const std::uint32_t next = geo.tris[layer[j + 1]]->object;
    if (!media.empty() || next == t.object) continue;
    const ObjectSetup &a = setup[t.object], &b = setup[next];
    const bool apart = glm::any(glm::lessThan(a.hi, b.lo)) || glm::any(glm::lessThan(b.hi, a.lo));
    if (apart && !(a.quadrics && b.quadrics)) return j + 1;
  }
  return count;
}

}  // namespace lensmap::render
