// lensmap reference — liblensmap_embree.so: Embree 3 behind embree_module.h. Built into the
// module alone (lib/CMakeLists.txt), never into lensmap_lib.
#include "reference/embree_module.h"

#include <embree3/rtcore.h>
#include <tbb/task_arena.h>

#include <limits>
#include <string>

namespace lensmap::reference {

namespace {

std::string DeviceError(RTCDevice device) {
  switch (rtcGetDeviceError(device)) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "unknown error";
}

class EmbreeScene final : public TriangleScene {
 public:
  ~EmbreeScene() override {
    if (rtc) rtcReleaseScene(rtc);
    if (device) rtcReleaseDevice(device);
  }

  bool Intersect(const std::array<float, 3>& org, const std::array<float, 3>& dir, float tnear,
                 MeshHit& hit) const override {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    rh.ray.org_x = org[0];
    rh.ray.org_y = org[1];
    rh.ray.org_z = org[2];
    rh.ray.dir_x = dir[0];
    rh.ray.dir_y = dir[1];
    rh.ray.dir_z = dir[2];
    rh.ray.tnear = tnear;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.time = 0;
    rh.ray.mask = ~0u;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rtc, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    hit.id = rh.hit.geomID;
    hit.prim = rh.hit.primID;
    hit.t = rh.ray.tfar;
    hit.u = rh.hit.u;
    hit.v = rh.hit.v;
    return true;
  }

  RTCDevice device = nullptr;
  RTCScene rtc = nullptr;
};

class Builder final : public EmbreeBuilder {
 public:
  Expected<std::unique_ptr<TriangleScene>> Build(
      const std::vector<TriangleMesh>& meshes) const override {
    auto scene = std::make_unique<EmbreeScene>();
    scene->device = rtcNewDevice(nullptr);
    if (!scene->device) return Error{"reference: cannot create the Embree device"};
    scene->rtc = rtcNewScene(scene->device);
    if (!scene->rtc) return Error{"reference: Embree scene: " + DeviceError(scene->device)};
    rtcSetSceneFlags(scene->rtc, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene->rtc, RTC_BUILD_QUALITY_MEDIUM);
    for (const TriangleMesh& m : meshes) {
      RTCGeometry geom = rtcNewGeometry(scene->device, RTC_GEOMETRY_TYPE_TRIANGLE);
      if (!geom) return Error{"reference: Embree geometry: " + DeviceError(scene->device)};
      auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                             RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                             m.vertices.size()));
      auto* ib = static_cast<unsigned*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                  3 * sizeof(unsigned), m.triangles.size()));
      if (!vb || !ib) {
        rtcReleaseGeometry(geom);
        return Error{"reference: Embree buffers: " + DeviceError(scene->device)};
      }
      for (std::size_t i = 0; i < m.vertices.size(); ++i)
        for (int k = 0; k < 3; ++k) vb[3 * i + k] = m.vertices[i][k];
      for (std::size_t i = 0; i < m.triangles.size(); ++i)
        for (int k = 0; k < 3; ++k) ib[3 * i + k] = m.triangles[i][k];
      rtcCommitGeometry(geom);
      rtcAttachGeometryByID(scene->rtc, geom, m.id);
      rtcReleaseGeometry(geom);
    }
    // One build thread: the BVH, hence tie-breaking between equally near triangles, does not
    // depend on the caller's thread count.
    tbb::task_arena(1).execute([&] { rtcCommitScene(scene->rtc); });
    if (rtcGetDeviceError(scene->device) != RTC_ERROR_NONE)
      return Error{"reference: Embree build: " + DeviceError(scene->device)};
    return std::unique_ptr<TriangleScene>(std::move(scene));
  }
};

}  // namespace

}  // namespace lensmap::reference

extern "C" __attribute__((visibility("default"))) const lensmap::reference::EmbreeBuilder*
lensmap_embree_module(int version) {
  static const lensmap::reference::Builder builder;
  return version == lensmap::reference::kEmbreeModuleVersion ? &builder : nullptr;
}
