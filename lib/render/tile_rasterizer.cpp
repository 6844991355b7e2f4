#include "render/tile_rasterizer.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/geometric.hpp>

#include "optics/interface.h"
#include "render/glass.h"
#include "render/pipeline.h"
#include "render/raster.h"
#include "render/row_batch.h"
#include "render/series.h"
#include "render/shading.h"
#include "render/surface.h"

namespace lensmap::render {

using scene::Environment;
using scene::Object;

namespace {

// A tile's samples: fixed-point positions, the nearest surface's 1/w and triangle, the peeled
// glass layers (with peeling), and the unit view rays.
struct TileSamples {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // the tile's pixels
  int width = 0, height = 0, spp = 1;
  std::size_t n = 0;  // samples
  std::vector<std::int64_t> sxf, syf;
  // The same as offsets from the tile's corner (PackOffsets; padded by 3 for CoverageMaskSmall),
  // where they fit 15 bits (tiles up to 127 pixels); else empty.
  std::vector<std::int32_t> packed;
  std::vector<double> best;    // the nearest 1/w
  std::vector<double> beyond;  // with depth peeling: the 1/w a surface must be below
  bool Kept(std::size_t k, double iw) const { return beyond.empty() || iw < beyond[k]; }
  std::vector<std::int32_t> hit;  // its triangle, -1 for none
  // Peeled glass layers, K a sample: 1/w and triangle in depth order, the entry first
  // (entries past peel_count are never read: left uninitialised, not cleared per tile), and
  // whether the layer limit cut the sample's layers.
  int K = 0;
  std::unique_ptr<double[]> peel_iw;
  std::unique_ptr<std::int32_t[]> peel_tri;
  std::vector<std::uint8_t> peel_count, peel_cut;
  std::unique_ptr<double[]> vx, vy, vz;
  glm::dvec3 View(std::size_t k) const { return {vx[k], vy[k], vz[k]}; }
};

// Boxes of fewer samples than this are tested a sample at a time (CoverageMask): there the small
// test's setup would cost more than it saves (callgrind on sphere_1.3M_triangles, spp 1).
constexpr std::size_t kSmallFrom = 4;

// Visits every covered sample k of triangle t in the tile with its 1/w: a row of the box at a
// time, its samples consecutive, tested up to 64 at once (CoverageMaskSmall where the tile's
// samples are packed and the triangle's edge values fit, else CoverageMask), the covered ones in
// order.
template <class Visit>
void Raster(const ScreenTri& t, const TileSamples& ts, Visit&& visit) {
  const int x0 = std::max(t.edges.min_x, ts.x0), x1 = std::min(t.edges.max_x, ts.x1 - 1);
  const int y0 = std::max(t.edges.min_y, ts.y0), y1 = std::min(t.edges.max_y, ts.y1 - 1);
  if (x0 > x1 || y0 > y1) return;
  const double inv_area = 1.0 / double(t.edges.area2);
  const int spp = ts.spp;
  const std::size_t span = std::size_t(x1 - x0 + 1) * spp;
  // (The box's samples lie in [x0, x1 + 1] x [y0, y1 + 1] pixels.)
  SmallEdges small;
  const bool packed =
      !ts.packed.empty() && span * std::size_t(y1 - y0 + 1) >= kSmallFrom &&
      MakeSmallEdges(
          t.edges, std::int64_t(x0) * kSubpixel, std::int64_t(y0) * kSubpixel,
          std::int64_t(x1 - x0 + 1) * kSubpixel, std::int64_t(y1 - y0 + 1) * kSubpixel,
          PackOffsets(std::int64_t(x0 - ts.x0) * kSubpixel, std::int64_t(y0 - ts.y0) * kSubpixel),
          small);
  for (int y = y0; y <= y1; ++y) {
    const std::size_t row_k = (std::size_t(y - ts.y0) * ts.width + (x0 - ts.x0)) * spp;
    for (std::size_t c = 0; c < span; c += 64) {
      const int len = int(std::min<std::size_t>(64, span - c));
      std::uint64_t mask = packed
                               ? CoverageMaskSmall(small, &ts.packed[row_k + c], len)
                               : CoverageMask(t.edges, &ts.sxf[row_k + c], &ts.syf[row_k + c], len);
      while (mask) {
        const std::size_t k = row_k + c + std::size_t(std::countr_zero(mask));
        mask &= mask - 1;
        const std::array<std::int64_t, 3> e = EdgeValues(t.edges, ts.sxf[k], ts.syf[k]);
        visit(k,
              (double(e[0]) * t.inv_w[0] + double(e[1]) * t.inv_w[1] + double(e[2]) * t.inv_w[2]) *
                  inv_area);
      }
    }
  }
}

// Layer 1, the depth pass: the nearest surface of every sample (strictly nearer wins: ties keep
// the earlier triangle), the exit layer's back faces (kExitEntry) left out unless `all`. With
// peeling (`any_exit`), also which of the tile's triangles lie behind another somewhere (the
// result, by index into `tris`): the others are the nearest wherever they cover, so peeling them
// would add nothing.
std::vector<std::uint8_t> DepthPass(const Geometry& geo, const std::vector<std::uint32_t>& tris,
                                    bool any_exit, bool all, TileSamples& ts) {
  std::vector<std::uint8_t> behind(any_exit ? tris.size() : 0);
  std::vector<std::uint32_t> hit_at(any_exit ? ts.n : 0);  // hit's index in `tris`
  for (std::size_t i = 0; i < tris.size(); ++i) {
    if ((tris[i] & kExitEntry) && !all) continue;
    const std::uint32_t ti = tris[i] & ~kExitEntry;
    const ScreenTri& t = *geo.tris[ti];
    Raster(t, ts, [&](std::size_t k, double iw) {
      if (!ts.Kept(k, iw)) return;
      if (iw > ts.best[k]) {
        if (any_exit) {
          if (ts.hit[k] >= 0) behind[hit_at[k]] = 1;
          hit_at[k] = std::uint32_t(i);
        }
        ts.best[k] = iw;
        ts.hit[k] = std::int32_t(ti);
      } else if (any_exit) {
        behind[i] = 1;
      }
    });
  }
  return behind;
}

// Further layers, depth peeling: where the nearest surface is the front face of glass that
// reads them, the glass surfaces behind it along the view ray (the K nearest, the entry first,
// in depth order; ties keep the earlier triangle). The entry's exit is the first back face of
// the same object among them. The exit layer's back faces (kExitEntry), left out of the depth
// pass unless `all`, are rasterized here only: where one would have been the nearest (nearer,
// or as near and earlier) the layers are wrong, and the result is false (the tile is then done
// again with `all`).
bool PeelGlass(const Geometry& geo, const std::vector<ObjectSetup>& objects,
               const std::vector<std::uint32_t>& tris, const std::vector<std::uint8_t>& behind,
               bool all, int K, TileSamples& ts) {
  ts.K = K;
  ts.peel_iw = std::make_unique_for_overwrite<double[]>(ts.n * K);
  ts.peel_tri = std::make_unique_for_overwrite<std::int32_t[]>(ts.n * K);
  ts.peel_count.assign(ts.n, 0);
  ts.peel_cut.assign(ts.n, 0);
  bool nearest = false;  // a later back face was the nearest somewhere
  for (std::size_t i = 0; i < tris.size() && !nearest; ++i) {
    const bool late = (tris[i] & kExitEntry) && !all;
    if (!late && !behind[i]) continue;
    const std::uint32_t ti = tris[i] & ~kExitEntry;
    const ScreenTri& t = *geo.tris[ti];
    if (!objects[t.object].needs_exit) continue;
    Raster(t, ts, [&](std::size_t k, double iw) {
      if (!ts.Kept(k, iw)) return;
      if (late && (iw > ts.best[k] || (iw == ts.best[k] && std::int32_t(ti) < ts.hit[k]))) {
        nearest = true;
        return;
      }
      int c = ts.peel_count[k];
      if (ts.hit[k] < 0 || !(iw < ts.best[k])) return;
      double* ws = &ts.peel_iw[k * K];
      std::int32_t* tr = &ts.peel_tri[k * K];
      if (c == 0) {
        // The entry, at the first surface behind it (a sample without one shades as a lone
        // entry, as with a count of 1): the nearest, a front face of such glass.
        const ScreenTri& h = *geo.tris[ts.hit[k]];
        if (h.back_facing || !objects[h.object].needs_exit) return;
        ws[0] = ts.best[k];
        tr[0] = ts.hit[k];
        c = 1;
      }
      // Insert after every entry at least as near (ties: the earlier triangle first).
      int at = c;
      while (at > 1 && ws[at - 1] < iw) --at;
      if (at == K) {
        ts.peel_cut[k] = 1;
        return;
      }
      if (c == K) ts.peel_cut[k] = 1;
      for (int j = std::min(c, K - 1); j > at; --j) {
        ws[j] = ws[j - 1];
        tr[j] = tr[j - 1];
      }
      ws[at] = iw;
      tr[at] = std::int32_t(ti);
      ts.peel_count[k] = std::uint8_t(std::min(c + 1, K));
    });
  }
  return !nearest;
}

// A tile without triangles: every sample sees the environment (a batch of lookups a row).
void ShadeEmptyTile(const TileRasterizer& r, const TileSamples& ts) {
  const Environment* env = r.scene.environment.get();
  const std::size_t row = std::size_t(ts.width) * ts.spp;
  std::vector<glm::vec3> L(env ? row : 0);
  for (int y = 0; y < ts.height; ++y) {
    if (env) {
      for (std::size_t j = 0; j < row; ++j) L[j] = glm::vec3(ts.View(std::size_t(y) * row + j));
      env->LookupMany(L.data(), int(row), L.data());
    }
    for (int x = 0; x < ts.width; ++x) {
      PixelAccumulator pixel;
      for (int s = 0; env && s < ts.spp; ++s) pixel.AddRadiance(L[std::size_t(x) * ts.spp + s]);
      pixel.Store(r.settings, r.frame, ts.x0 + x, ts.y0 + y);
    }
  }
}

// A row's shaded sample and what its colour waits for: one lookup it multiplies (`tinted`), or
// a glass sample's (`glass_pending`, in `glass`).
struct RowSample {
  Shaded sh;
  glm::dvec2 uv{0};
  bool background = false, has_uv = false;
  bool tinted = false;
  GlassPending glass_pending = GlassPending::none;
  std::array<std::uint64_t, 4> lookup{};
  DeferredGlass glass;
};

// What a tile's rows reuse: their samples, the lenses left to trace, the queued lookups and
// the triangles' planes.
struct RowState {
  explicit RowState(std::size_t row) : tracer(row), samples(row) {}
  RowTracer tracer;
  std::vector<RowSample> samples;
  RowLookups lookups;
  PlaneCache planes;
};

// Shades a glass sample seen from outside (its entry `sp`, a front face of triangle `t`): one
// lens (the entry and the first back face of its object after it, nothing between), or a
// series (counted).
void ShadeGlassSample(const TileRasterizer& r, const TileSamples& ts, std::size_t k,
                      std::uint32_t j, const ScreenTri& t, const SurfacePoint& sp,
                      const glm::dvec3& view, RowState& row, TileCounters& counters) {
  const Object& obj = r.scene.objects[t.object];
  const ObjectSetup& os = r.objects[t.object];
  RowSample& rs = row.samples[j];
  const Environment* env = r.scene.environment.get();
  int c = os.needs_exit ? ts.peel_count[k] : 0;
  const std::int32_t* layer = c ? &ts.peel_tri[k * ts.K] : nullptr;
  if (c > 2) c = ContiguousLayers(r.geo, r.objects, layer, c);  // (2 or fewer: all contiguous)
  bool single = c <= 1;
  if (c == 2) {
    const ScreenTri& et = *r.geo.tris[layer[1]];
    single = et.back_facing && et.object == t.object;
  }
  if (single) {
    const RowGlass to_row{rs.glass, row.tracer, j};
    if (c == 2) {
      const SurfacePoint exit = row.planes.Surface(r.scene, r.geo, std::uint32_t(layer[1]),
                                                   ts.sxf[k], ts.syf[k], 0.0, os.principal);
      rs.glass_pending = ShadeGlass(r.scene, obj, os, sp, &exit, view, r.cam.position, counters,
                                    rs.sh, env ? &to_row : nullptr);
    } else {
      rs.glass_pending = ShadeGlass(r.scene, obj, os, sp, nullptr, view, r.cam.position, counters,
                                    rs.sh, env ? &to_row : nullptr);
    }
    if (rs.glass_pending == GlassPending::lookups)
      for (int i = 0; i < rs.glass.count(); ++i)
        rs.lookup[i] = row.lookups.Add(rs.glass.Map(i, env), rs.glass.Direction(i));
    return;
  }
  std::array<Layer, kMaxLayers> peeled;
  peeled[0] = {sp, t.object, false};
  for (int i = 1; i < c; ++i) {
    const ScreenTri& lt = *r.geo.tris[layer[i]];
    peeled[i] = {row.planes.Surface(r.scene, r.geo, std::uint32_t(layer[i]), ts.sxf[k], ts.syf[k],
                                    0.0, r.objects[lt.object].principal),
                 lt.object, lt.back_facing};
  }
  counters.series_samples++;
  if (ts.peel_cut[k]) counters.series_cut++;
  rs.sh = ShadeSeries(r.scene, r.objects, {peeled.data(), std::size_t(c)}, view, r.cam.position,
                      counters);
}

// Shades row y's samples in order; the lookups in maps at infinity that their colours wait for
// (the background, a mirror's reflection, glass without a probe) are queued, and the lenses of
// spheres of glass without a probe left to the row's tracer.
void ShadeRow(const TileRasterizer& r, const TileSamples& ts, int y, RowState& row,
              TileCounters& counters) {
  const Environment* env = r.scene.environment.get();
  const double spacing = SampleSpacing(ts.spp);
  const std::size_t n = row.samples.size();
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t k = std::size_t(y) * n + j;
    RowSample& rs = row.samples[j];
    const glm::dvec3 view = ts.View(k);
    rs.background = ts.hit[k] < 0;
    rs.has_uv = rs.tinted = false;
    rs.glass_pending = GlassPending::none;
    if (rs.background) {
      if (env) {
        rs.sh.color = glm::vec3(1);
        rs.tinted = true;
        rs.lookup[0] = row.lookups.Add(env, glm::vec3(view));
      }
      continue;
    }
    const ScreenTri& t = *r.geo.tris[ts.hit[k]];
    const Object& obj = r.scene.objects[t.object];
    const ObjectSetup& os = r.objects[t.object];
    const SurfacePoint sp =
        row.planes.Surface(r.scene, r.geo, std::uint32_t(ts.hit[k]), ts.sxf[k], ts.syf[k],
                           os.textured ? spacing : 0.0, os.principal);
    if (r.settings.aov_uv && os.textured) {
      rs.has_uv = true;
      rs.uv = sp.tex.uv;
    }
    Shaded& sh = rs.sh;
    if (!os.glass) {
      if (os.mirror && env && !obj.probe) {
        // Property 1 (Eq. 3): tint times the environment along the reflection, looked up
        // with the row's (ShadeOpaque's value).
        const glm::dvec3 nrm = t.back_facing ? -sp.normal : sp.normal;
        sh = Shaded{};
        sh.depth = float(sp.depth);
        sh.normal = glm::vec3(nrm);
        sh.color = os.mirror->tint;
        rs.tinted = true;
        rs.lookup[0] = row.lookups.Add(env, glm::vec3(optics::Reflect(view, nrm)));
      } else {
        sh = ShadeOpaque(r.scene, obj, sp, view, t.back_facing, counters);
      }
    } else if (t.back_facing) {
      // The camera is inside the glass: look straight through, counted.
      counters.Count(Fallback::inside);
      counters.samples++;
      sh = Shaded{};
      sh.depth = float(sp.depth);
      sh.normal = glm::vec3(-sp.normal);
      sh.color = scene::EnvironmentRadiance(r.scene, view);
      sh.glass = sh.fell_back = true;
    } else {
      ShadeGlassSample(r, ts, k, std::uint32_t(j), t, sp, view, row, counters);
    }
    sh.object = int(t.object);
  }
}

// Resolves row y: the lenses left to the row traced in one loop (RowTracer) and each one's
// outcome applied (FinishRowLens) and its lookups queued; the lookups made in one batch per map
// (RowLookups); the colours combined; the row's pixels summed in sample order and stored.
void ResolveRow(const TileRasterizer& r, const TileSamples& ts, int y, RowState& row,
                TileCounters& counters) {
  const Environment* env = r.scene.environment.get();
  row.tracer.Trace();
  for (std::size_t i = 0; i < row.tracer.size(); ++i) {
    RowSample& rs = row.samples[row.tracer.at(i).sample];
    FinishRowLens(row.tracer, i, r.scene, r.objects[rs.sh.object], r.cam.position, rs.glass, rs.sh,
                  counters);
    for (int c = 0; c < rs.glass.count(); ++c)
      rs.lookup[c] = row.lookups.Add(rs.glass.Map(c, env), rs.glass.Direction(c));
  }
  row.lookups.Run();
  for (RowSample& rs : row.samples) {
    if (rs.tinted) {
      rs.sh.color *= row.lookups.Radiance(rs.lookup[0]);
    } else if (rs.glass_pending != GlassPending::none) {
      glm::vec3 L[4] = {};
      for (int i = 0; i < rs.glass.count(); ++i) L[i] = row.lookups.Radiance(rs.lookup[i]);
      rs.sh.color = rs.glass.Resolve(L);
    }
  }
  for (int x = 0; x < ts.width; ++x) {
    PixelAccumulator pixel;
    glm::vec3 direction(0);
    for (int s = 0; s < ts.spp; ++s) {
      const RowSample& rs = row.samples[std::size_t(x) * ts.spp + s];
      if (rs.background) {
        if (env) pixel.AddRadiance(rs.sh.color);
        continue;
      }
      if (rs.has_uv) pixel.AddUv(rs.uv);
      pixel.AddSurface(rs.sh);
      if (rs.sh.glass) {
        pixel.AddGlass(rs.sh.lens, rs.sh.fell_back, rs.sh.layers);
        direction += rs.sh.direction;
      }
    }
    pixel.Store(r.settings, r.frame, ts.x0 + x, ts.y0 + y);
    if (r.settings.record_directions && pixel.any_glass())
      r.frame.directions[PixelIndex(r.frame.region, ts.x0 + x, ts.y0 + y)] = UnitOrZero(direction);
  }
}

}  // namespace

void TileRasterizer::operator()(int tile, const Region& b, TileCounters* tile_counters) const {
  TileCounters unused;  // (null: nothing in this render counts)
  TileCounters& counters = tile_counters ? *tile_counters : unused;
  // The samples, their nearest surfaces and peeled layers.
  TileSamples ts;
  ts.x0 = b.x0, ts.y0 = b.y0, ts.x1 = b.x1, ts.y1 = b.y1;
  ts.width = b.width(), ts.height = b.height(), ts.spp = settings.spp;
  ts.n = std::size_t(ts.width) * ts.height * ts.spp;
  ts.sxf.resize(ts.n);
  ts.syf.resize(ts.n);
  ts.best.assign(ts.n, 0.0);
  ts.hit.assign(ts.n, -1);
  SamplePositions(ts.x0, ts.y0, ts.x1, ts.y1, ts.spp, ts.sxf.data(), ts.syf.data());
  if (!settings.peel_depth.empty()) {
    ts.beyond.resize(ts.n);
    for (std::size_t k = 0; k < ts.n; ++k) {
      const std::size_t pixel = k / ts.spp;
      const int px = ts.x0 + int(pixel % ts.width), py = ts.y0 + int(pixel / ts.width);
      const double d = settings.peel_depth[PixelIndex(frame.region, px, py)];
      ts.beyond[k] = d > 0 && std::isfinite(d) ? 1.0 / (d * (1.0 + kPeelMargin)) : 0.0;
    }
  }
  if (kSmallCoverage && ts.width < 128 && ts.height < 128) {
    ts.packed.resize(ts.n + 3, 0);
    const std::int64_t ox = std::int64_t(ts.x0) * kSubpixel, oy = std::int64_t(ts.y0) * kSubpixel;
    for (std::size_t k = 0; k < ts.n; ++k)
      ts.packed[k] = PackOffsets(ts.sxf[k] - ox, ts.syf[k] - oy);
  }
  const std::vector<std::uint32_t>& tris = bins[tile];
  const std::vector<std::uint8_t> behind = DepthPass(geo, tris, any_exit, false, ts);
  if (any_exit && !PeelGlass(geo, objects, tris, behind, false, layers, ts)) {
    // A back face left to the peel was the nearest somewhere: every layer again, in full.
    ts.best.assign(ts.n, 0.0);
    ts.hit.assign(ts.n, -1);
    PeelGlass(geo, objects, tris, DepthPass(geo, tris, true, true, ts), true, layers, ts);
  }
  // The unit view rays of every sample.
  ts.vx = std::make_unique_for_overwrite<double[]>(ts.n);
  ts.vy = std::make_unique_for_overwrite<double[]>(ts.n);
  ts.vz = std::make_unique_for_overwrite<double[]>(ts.n);
  ViewRays(cam, ts.sxf.data(), ts.syf.data(), ts.n, ts.vx.get(), ts.vy.get(), ts.vz.get());
  if (tris.empty()) {
    ShadeEmptyTile(*this, ts);
    return;
  }
  // Shade, then resolve, a pixel row at a time.
  RowState row(std::size_t(ts.width) * ts.spp);
  for (int y = 0; y < ts.height; ++y) {
    row.lookups.Clear();
    row.tracer.Clear();
    ShadeRow(*this, ts, y, row, counters);
    ResolveRow(*this, ts, y, row, counters);
  }
}

}  // namespace lensmap::render
