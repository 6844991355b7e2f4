// lensmap render — a pixel row's batches: the lenses of spheres its glass samples leave to trace
// (RowTracer), the lookups in maps at infinity its colours wait for (RowLookups), and a glass
// sample's lookups and how they combine (DeferredGlass).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#include "optics/batch.h"
#include "optics/frame.h"
#include "optics/lens.h"
#include "scene/environment.h"

namespace lensmap::render {

// The lenses of spheres a row's glass samples leave to trace after the row is shaded: one loop
// over the row's lenses overlaps consecutive samples' chains of square roots and divisions
// (traced inside the shading, the core waits on each), and runs them as columns several lanes
// wide (optics::TraceDirections: TraceWorldDirection's bits). A lens's inputs go straight into
// the columns (Put). Columns of one tile, made on its first lens (most tiles have none) and
// reused row after row. (bench/render_bench per_sample measures it.)
class RowTracer {
 public:
  // What a lens decides besides its columns, and its outcome (Trace).
  struct Slot {
    std::uint32_t sample = 0;  // the row's sample whose lens it is
    optics::Model model = optics::Model::none;
    bool mirrored = false;          // looks up r in the object's mirrored map (Procedure 11)
    bool exact_retry = false;       // an object's lens under exact: paraxial where exact fails
    double fallback_thickness = 0;  // Beer-Lambert's path where no ray traces
    bool fresnel = false;           // Fresnel's factor F wanted (RowTracer::F)
    bool lattice = false;           // its lens made by Trace from two spheres (PutLattice)
    std::int32_t shared = -1;       // its shared lens (PutShared), -1 for none
    // The outcome, and the model's own status (not ok where the paraxial retry found a ray).
    optics::Status status = optics::Status::ok, model_status = optics::Status::ok;
  };

  explicit RowTracer(std::size_t capacity) : capacity_(capacity) {}

  void Clear() {
    n_ = shared_count_ = 0;
    any_fresnel_ = false;
  }
  std::size_t size() const { return n_; }

  // Leaves lens `lens` in `frame` to trace for the ray from `local_eye` (in the lens frame)
  // along world `view`, and Fresnel's factor at the entry (cos_i, eta) when what.fresnel.
  void Put(const optics::Lens<double>& lens, const optics::LensFrame<double>& frame,
           const glm::dvec3& local_eye, const glm::dvec3& view, const Slot& what, double cos_i,
           double eta) {
    if (!columns_) Allocate();
    const std::size_t i = n_++;
    double* at = columns_.get() + i;
    auto set = [&](Column c, double v) { at[std::size_t(c) * capacity_] = v; };
    set(kRho1, lens.rho1);
    set(kRho2, lens.rho2);
    set(kD, lens.d);
    set(kNu, lens.nu);
    set(kNuOut, lens.nu_out);
    set(kUx, frame.u.x);
    set(kUy, frame.u.y);
    set(kUz, frame.u.z);
    set(kVx, frame.v.x);
    set(kVy, frame.v.y);
    set(kVz, frame.v.z);
    set(kNx, frame.n.x);
    set(kNy, frame.n.y);
    set(kNz, frame.n.z);
    set(kOx, local_eye.x);
    set(kOy, local_eye.y);
    set(kOz, local_eye.z);
    set(kWx, view.x);
    set(kWy, view.y);
    set(kWz, view.z);
    set(kCosI, cos_i);
    set(kEta, what.fresnel ? eta : 0.0);
    slots_[i] = what;
    any_fresnel_ |= what.fresnel;
  }

  // Leaves the lens `lens` in `frame` that many of the row's samples share (an object's own
  // lens), known by `key`, for the ray from world `eye` (the same for every lens of a row: the
  // camera) along world `view`, as Put: the lens, its frame and the eye in it kept once a row
  // (Trace puts them in the columns).
  void PutShared(const void* key, const optics::Lens<double>& lens,
                 const optics::LensFrame<double>& frame, const glm::dvec3& eye,
                 const glm::dvec3& view, const Slot& what, double cos_i, double eta) {
    if (!columns_) Allocate();
    std::size_t e = 0;
    while (e < shared_count_ && shared_[e].key != key) ++e;
    if (e == shared_count_) {
      if (shared_count_ == shared_.size()) shared_.emplace_back();
      Shared& sh = shared_[e];
      sh.key = key;
      const glm::dvec3 local_eye = frame.ToLensPoint(eye);
      const double v[] = {lens.rho1, lens.rho2, lens.d,      lens.nu,     lens.nu_out, frame.u.x,
                          frame.u.y, frame.u.z, frame.v.x,   frame.v.y,   frame.v.z,   frame.n.x,
                          frame.n.y, frame.n.z, local_eye.x, local_eye.y, local_eye.z};
      std::copy(std::begin(v), std::end(v), sh.v.begin());
      ++shared_count_;
    }
    const std::size_t i = n_++;
    double* at = columns_.get() + i;
    auto set = [&](Column c, double v) { at[std::size_t(c) * capacity_] = v; };
    set(kWx, view.x);
    set(kWy, view.y);
    set(kWz, view.z);
    set(kCosI, cos_i);
    set(kEta, what.fresnel ? eta : 0.0);
    slots_[i] = what;
    any_fresnel_ |= what.fresnel;
    slots_[i].shared = std::int32_t(e);
  }

  // Leaves the lens of the lattice of lenses at entry `in` and exit `out` (LocalLens, index
  // `nu` in air) to make and trace for the ray from `eye` along world `view`, as Put.
  void PutLattice(const glm::dvec3& p1, const glm::dvec3& n1, double k1, const glm::dvec3& p2,
                  const glm::dvec3& n2, double k2, double nu, const glm::dvec3& eye,
                  const glm::dvec3& view, const Slot& what, double cos_i, double eta) {
    if (!columns_) Allocate();
    const std::size_t i = n_++;
    double* at = columns_.get() + i;
    auto set = [&](Column c, double v) { at[std::size_t(c) * capacity_] = v; };
    set(kP1x, p1.x);
    set(kP1y, p1.y);
    set(kP1z, p1.z);
    set(kN1x, n1.x);
    set(kN1y, n1.y);
    set(kN1z, n1.z);
    set(kK1, k1);
    set(kP2x, p2.x);
    set(kP2y, p2.y);
    set(kP2z, p2.z);
    set(kN2x, n2.x);
    set(kN2y, n2.y);
    set(kN2z, n2.z);
    set(kK2, k2);
    set(kNu, nu);
    set(kNuOut, 1.0);
    set(kOx, eye.x);  // (the world eye: Trace puts it in the lens frame)
    set(kOy, eye.y);
    set(kOz, eye.z);
    set(kWx, view.x);
    set(kWy, view.y);
    set(kWz, view.z);
    set(kCosI, cos_i);
    set(kEta, what.fresnel ? eta : 0.0);
    slots_[i] = what;
    any_fresnel_ |= what.fresnel;
    slots_[i].lattice = true;
  }

  // Traces every lens put since Clear: runs of one model at a time as columns, then, for an
  // object's lens under exact, the paraxial matrix where exact has no ray (TraceWithRetry).
  [[gnu::noinline]] void Trace();

  // Lens i: what was put, its outcome, its outgoing world direction (where the status is ok).
  const Slot& at(std::size_t i) const { return slots_[i]; }
  glm::dvec3 direction(std::size_t i) const { return Vec3(kOutX, i); }
  // The world view direction it was put with.
  glm::dvec3 view(std::size_t i) const { return Vec3(kWx, i); }
  // What making a PutLattice lens met: optics::kSphereLens bits (0 for a Put lens).
  std::int64_t lens_code(std::size_t i) const { return slots_[i].lattice ? code_[i] : 0; }
  // Fresnel's factor at its entry (ShadeGlass's), 0 where not wanted.
  double F(std::size_t i) const { return slots_[i].fresnel ? Col(kF)[i] : 0.0; }
  optics::Lens<double> lens(std::size_t i) const {
    return {Value(kRho1, i), Value(kRho2, i), Value(kD, i), Value(kNu, i), Value(kNuOut, i)};
  }
  glm::dvec3 axis(std::size_t i) const { return Value3(kNx, i); }  // frame(i).n
  optics::LensFrame<double> frame(std::size_t i) const {
    optics::LensFrame<double> f;
    f.u = Value3(kUx, i);
    f.v = Value3(kVx, i);
    f.n = Value3(kNx, i);
    return f;
  }
  // The eye in its lens frame.
  glm::dvec3 local_eye(std::size_t i) const { return Value3(kOx, i); }
  // A PutLattice lens's entry and exit points: position, outward normal, curvature.
  struct LatticePoint {
    glm::dvec3 position, normal;
    double curvature;
  };
  LatticePoint lattice_entry(std::size_t i) const {
    return {Vec3(kP1x, i), Vec3(kN1x, i), Col(kK1)[i]};
  }
  LatticePoint lattice_exit(std::size_t i) const {
    return {Vec3(kP2x, i), Vec3(kN2x, i), Col(kK2)[i]};
  }

 private:
  // The columns: the lens, its frame, the ray (the eye in the lens frame, the world view),
  // Fresnel's cos_i and eta; then the outputs: the direction and F; then a PutLattice lens's
  // two surface points (point, normal, curvature).
  enum Column : int {
    kRho1,
    kRho2,
    kD,
    kNu,
    kNuOut,
    kUx,
    kUy,
    kUz,
    kVx,
    kVy,
    kVz,
    kNx,
    kNy,
    kNz,
    kOx,
    kOy,
    kOz,
    kWx,
    kWy,
    kWz,
    kCosI,
    kEta,
    kOutX,
    kOutY,
    kOutZ,
    kF,
    kP1x,
    kP1y,
    kP1z,
    kN1x,
    kN1y,
    kN1z,
    kK1,
    kP2x,
    kP2y,
    kP2z,
    kN2x,
    kN2y,
    kN2z,
    kK2,
    kColumns
  };
  void Allocate() {
    columns_ = std::make_unique_for_overwrite<double[]>(std::size_t(kColumns) * capacity_);
    status_ = std::make_unique_for_overwrite<std::int64_t[]>(capacity_);
    code_ = std::make_unique_for_overwrite<std::int64_t[]>(capacity_);
    slots_ = std::make_unique<Slot[]>(capacity_);
  }
  double* Col(Column c) const { return columns_.get() + std::size_t(c) * capacity_; }
  glm::dvec3 Vec3(Column c, std::size_t i) const {
    return {Col(c)[i], Col(Column(c + 1))[i], Col(Column(c + 2))[i]};
  }
  // Lens i's value in column c (< kWx), from its shared lens where it has one.
  double Value(Column c, std::size_t i) const {
    const std::int32_t e = slots_[i].shared;
    return e >= 0 ? shared_[std::size_t(e)].v[std::size_t(c)] : Col(c)[i];
  }
  glm::dvec3 Value3(Column c, std::size_t i) const {
    return {Value(c, i), Value(Column(c + 1), i), Value(Column(c + 2), i)};
  }
  // The columns from lens a on; with `shared`, its shared lens's (entry 0 for all).
  optics::DirectionColumns ColumnsFrom(std::size_t a, bool shared) const;
  // Makes the PutLattice lenses a to b.
  void MakeLattice(std::size_t a, std::size_t b);
  // A lens many samples share: its columns' values up to the eye in its frame (kRho1 to kOz).
  struct Shared {
    const void* key = nullptr;
    std::array<double, kOz + 1> v;
  };
  std::vector<Shared> shared_;
  std::size_t shared_count_ = 0;

  std::size_t capacity_, n_ = 0;
  bool any_fresnel_ = false;  // some lens wants Fresnel's factor
  std::unique_ptr<double[]> columns_;
  std::unique_ptr<std::int64_t[]> status_, code_;
  std::unique_ptr<Slot[]> slots_;
};

// Lookups in maps at infinity queued by a pixel row's samples, then made in one batch per map
// (Environment::LookupMany: the same values as one by one). A row has few maps: the scene's,
// and the pre-mirrored maps of Procedure 11.
class RowLookups {
 public:
  // Queues a lookup of `dir` in `map`; the handle reads its radiance after Run.
  std::uint64_t Add(const scene::Environment* map, const glm::vec3& dir) {
    std::size_t b = 0;
    while (b < used_ && batches_[b].map != map) ++b;
    if (b == used_) {
      if (used_ == batches_.size()) batches_.emplace_back();
      batches_[used_].map = map;
      batches_[used_].values.clear();
      ++used_;
    }
    std::vector<glm::vec3>& v = batches_[b].values;
    v.push_back(dir);
    return std::uint64_t(b) << 32 | std::uint64_t(v.size() - 1);
  }
  void Run() {
    for (std::size_t b = 0; b < used_; ++b) {
      std::vector<glm::vec3>& v = batches_[b].values;
      batches_[b].map->LookupMany(v.data(), int(v.size()), v.data());
    }
  }
  const glm::vec3& Radiance(std::uint64_t handle) const {
    return batches_[handle >> 32].values[handle & 0xFFFFFFFFu];
  }
  void Clear() { used_ = 0; }

 private:
  struct Batch {
    const scene::Environment* map = nullptr;
    std::vector<glm::vec3> values;  // the directions, then the radiance along them
  };
  std::vector<Batch> batches_;
  std::size_t used_ = 0;
};

// A glass sample's lookups in the environment at infinity, made by the row in its batch or by
// ShadeGlass itself: the transmitted directions (one per channel with dispersion) and their
// maps (the scene's, or a pre-mirrored one), the reflected one when F > 0, and how they combine
// (Resolve).
struct DeferredGlass {
  std::array<glm::vec3, 3> transmitted;
  std::array<const scene::Environment*, 3> transmitted_in{};
  glm::vec3 reflected{0};
  int channels = 1;  // transmitted lookups: 3 with dispersion
  double F = 0;
  bool absorbs = false;
  glm::vec3 transmittance{1};
  // The lookups in order: the transmitted ones, then the reflected one when F > 0.
  int count() const { return channels + (F > 0 ? 1 : 0); }
  glm::vec3 Direction(int i) const { return i < channels ? transmitted[i] : reflected; }
  const scene::Environment* Map(int i, const scene::Environment* scene_map) const {
    return i < channels ? transmitted_in[i] : scene_map;
  }
  // The colour from the radiance L[i] along Direction(i).
  glm::vec3 Resolve(const glm::vec3* L) const {
    glm::vec3 t = channels == 3 ? glm::vec3(L[0].r, L[1].g, L[2].b) : L[0];
    if (absorbs) t *= transmittance;
    return F > 0 ? float(F) * L[channels] + float(1 - F) * t : t;
  }
};

}  // namespace lensmap::render
