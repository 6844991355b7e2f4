// Tests of the probe cache: a probe read back gives the same texels and renders bit for bit,
// every input a probe's texels depend on changes its key (and what does not, does not), a
// damaged entry is a warning and baked again, and `lensmap render` reads it (the "probe_cache"
// phase in --json's times) unless --no-cache.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/phase_times.h"
#include "env_test_util.h"
#include "fit/cache.h"
#include "io/image.h"
#include "mesh/primitives.h"
#include "nearfield/bake.h"
#include "nearfield/probe_cache.h"
#include "render/renderer.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap::nearfield {
namespace {

namespace fs = std::filesystem;
using scene::Object;
using scene::Scene;

mesh::TriangleMesh Translated(mesh::TriangleMesh m, const glm::dvec3& t) {
  for (auto& p : m.positions) p += t;
  return m;
}

// A glass ball and a mirror ball over a textured floor, under a smooth sky.
Scene CacheScene() {
  Scene s;
  s.environment = test::LatLongEnvironment(32, 16, [](const glm::dvec3& d) {
    return glm::vec3(0.5f + 0.4f * float(d.y), 0.05f, 0.2f + 0.1f * float(d.x));
  });
  s.camera.position = {0, 1.5, 5};
  s.camera.look_at = {0, 0.5, 0};
  s.camera.width = 40;
  s.camera.height = 24;
  s.objects.push_back(scene::MakeObject("glass", Translated(*mesh::Sphere(0.7, 3), {-0.8, 0.7, 0}),
                                        scene::Glass{}));
  s.objects.push_back(scene::MakeObject("mirror", Translated(*mesh::Sphere(0.5, 3), {0.9, 0.5, 0}),
                                        scene::Mirror{}));
  auto texture = scene::Texture::Make(
      2, 2, 3, {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f, 0.8f, 0.9f, 0.2f, 0.4f, 0.6f});
  EXPECT_TRUE(texture);
  scene::Diffuse floor{{0.2f, 0.7f, 0.3f}, {}};
  floor.texture.texture = *texture;
  s.objects.push_back(
      scene::MakeObject("floor", Translated(*mesh::Box({6, 0.1, 6}), {0, -0.05, 0}), floor));
  return s;
}

NearFieldRequest Request() {
  NearFieldRequest r;
  r.face_size = 12;
  return r;
}

bool SamePhase(const std::vector<std::pair<std::string, double>>& phases, const char* name) {
  for (const auto& [n, s] : phases)
    if (n == name) return true;
  return false;
}

bool SameBits(const envmap::CubeMap& a, const envmap::CubeMap& b) {
  if (a.size != b.size || a.channels != b.channels) return false;
  for (int f = 0; f < 6; ++f)
    if (a.faces[f].size() != b.faces[f].size() ||
        std::memcmp(a.faces[f].data(), b.faces[f].data(), a.faces[f].size() * 4) != 0)
      return false;
  return true;
}

TEST(ProbeCache, ProbesReadBackRenderTheSameBits) {
  test::TempDir dir;
  BakeSettings settings{scene::RenderModel::paraxial, 2, dir / "cache"};
  Scene fresh = CacheScene(), first = CacheScene(), second = CacheScene();
  ASSERT_TRUE(BakeProbes(fresh, Request(), {scene::RenderModel::paraxial, 1}));
  TakePhaseSeconds();
  auto a = BakeProbes(first, Request(), settings);
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_EQ(a->cached, 0);
  EXPECT_TRUE(a->warnings.empty());
  EXPECT_TRUE(SamePhase(TakePhaseSeconds(), "probe_render"));
  ASSERT_EQ(std::distance(fs::directory_iterator(dir / "cache"), fs::directory_iterator()), 2);
  auto b = BakeProbes(second, Request(), settings);
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_EQ(b->cached, 2);
  EXPECT_TRUE(b->warnings.empty());
  const auto phases = TakePhaseSeconds();
  EXPECT_TRUE(SamePhase(phases, "probe_cache"));
  EXPECT_FALSE(SamePhase(phases, "probe_render"));
  for (std::size_t o : {0u, 1u}) {
    ASSERT_TRUE(second.objects[o].probe);
    EXPECT_TRUE(SameBits(second.objects[o].probe->map, fresh.objects[o].probe->map)) << o;
    EXPECT_EQ(second.objects[o].probe->center, fresh.objects[o].probe->center);
  }
  render::RenderSettings rs;
  rs.threads = 2;
  for (auto model : {scene::RenderModel::exact, scene::RenderModel::paraxial,
                     scene::RenderModel::mirror, scene::RenderModel::none}) {
    rs.model = model;
    auto f0 = render::Render(fresh, rs), f2 = render::Render(second, rs);
    ASSERT_TRUE(f0 && f2);
    ASSERT_EQ(f0->pixels.size(), f2->pixels.size());
    EXPECT_EQ(0, std::memcmp(f0->pixels.data(), f2->pixels.data(), f0->pixels.size() * 4));
  }
}

// Each change to what a probe's texels depend on changes its key; the camera and the probe's
// own object's material do not.
TEST(ProbeCache, EveryInputOfTheTexelsChangesTheKey) {
  const Scene base = CacheScene();
  auto plans = PlanProbes(base, Request());
  ASSERT_TRUE(plans);
  ASSERT_EQ(plans->size(), 2u);
  const ProbePlan mirror = (*plans)[1];  // the mirror's probe sees the glass and the floor
  ASSERT_EQ(mirror.object, 1u);
  const auto model = scene::RenderModel::paraxial;
  const std::uint64_t key = ProbeHash(base, mirror, model);
  auto env = [](const Scene& s) { return std::make_shared<scene::Environment>(*s.environment); };
  const std::vector<std::pair<std::string, std::function<void(Scene&, ProbePlan&)>>> changes = {
      {"another object moved",
       [](Scene& s, ProbePlan&) { s.objects[2].mesh.positions[0].y += 1e-9; }},
      {"a normal", [](Scene& s, ProbePlan&) { s.objects[2].mesh.normals[0].x += 1e-9; }},
      {"a face",
       [](Scene& s, ProbePlan&) {
         std::swap(s.objects[2].mesh.faces[0][0], s.objects[2].mesh.faces[0][1]);
       }},
      {"a texture coordinate", [](Scene& s, ProbePlan&) { s.objects[2].mesh.uvs[0].x += 1e-9; }},
      {"the floor's colour",
       [](Scene& s, ProbePlan&) {
         std::get<scene::Diffuse>(s.objects[2].material).color.r = 0.3f;
       }},
      {"a texel",
       [](Scene& s, ProbePlan&) {
         auto& t = std::get<scene::Diffuse>(s.objects[2].material).texture;
         t.texture = *scene::Texture::Make(
             2, 2, 3, {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f, 0.8f, 0.9f, 0.2f, 0.4f, 0.61f});
       }},
      {"the sampler",
       [](Scene& s, ProbePlan&) {
         std::get<scene::Diffuse>(s.objects[2].material).texture.sampler.scale.x = 2;
       }},
      {"the glass's ior",
       [](Scene& s, ProbePlan&) { std::get<scene::Glass>(s.objects[0].material).ior = 1.4f; }},
      {"the glass's own model",
       [](Scene& s, ProbePlan&) {
         std::get<scene::Glass>(s.objects[0].material).model = scene::RenderModel::exact;
       }},
      {"the glass's curvature", [](Scene& s, ProbePlan&) { s.objects[0].curvature = {1.0f}; }},
      {"a solid", [](Scene& s, ProbePlan&) { s.objects[0].solid = !s.objects[0].solid; }},
      {"an object's name", [](Scene& s, ProbePlan&) { s.objects[2].name = "ground"; }},
      {"the environment's texels",
       [&](Scene& s, ProbePlan&) {
         auto e = env(s);
         std::get<envmap::LatLongMap>(e->map).pixels[5] += 0.01f;
         s.environment = e;
       }},
      {"the environment's rotation",
       [&](Scene& s, ProbePlan&) {
         auto e = env(s);
         e->rotation[0][1] = 1e-6;
         s.environment = e;
       }},
      {"the environment's intensity",
       [&](Scene& s, ProbePlan&) {
         auto e = env(s);
         e->intensity = 2;
         s.environment = e;
       }},
      {"no environment", [](Scene& s, ProbePlan&) { s.environment = nullptr; }},
      {"the ambient term", [](Scene& s, ProbePlan&) { s.ambient.g = 0.5f; }},
      {"the probe point", [](Scene&, ProbePlan& p) { p.center.x += 1e-9; }},
      {"the face size", [](Scene&, ProbePlan& p) { p.face_size = 13; }},
      {"the object", [](Scene&, ProbePlan& p) { p.object = 0; }},
      {"an object added",
       [](Scene& s, ProbePlan&) {
         s.objects.push_back(scene::MakeObject("x", {}, scene::Mirror{}));
       }},
      // The probe's own object: not seen, but the near plane follows the scene's size...
      {"the scene's size through the probe's object",
       [](Scene& s, ProbePlan&) { s.objects[1].mesh.positions[0].y = 40; }},
      // ... and glass nested with it is left out with it.
      {"glass nested with the probe's object",
       [](Scene& s, ProbePlan&) {
         s.objects[1].material = scene::Glass{};
         s.objects[1].mesh = Translated(*mesh::Sphere(0.5, 3), {-0.6, 0.7, 0});
       }},
  };
  for (const auto& [what, change] : changes) {
    Scene s = CacheScene();
    ProbePlan p = mirror;
    change(s, p);
    EXPECT_NE(ProbeHash(s, p, model), key) << what;
  }
  EXPECT_NE(ProbeHash(base, mirror, scene::RenderModel::exact), key) << "the model";
  // Not the camera (Section 7), nor the probe's own object's material or shading data.
  Scene s = CacheScene();
  s.camera.position = {3, 2, 1};
  s.camera.width = 80;
  std::get<scene::Mirror>(s.objects[1].material).tint = glm::vec3(0.5f);
  s.objects[1].near_field.face_size = 40;
  EXPECT_EQ(ProbeHash(s, mirror, model), key);
}

// The model enters the key only with glass in the probe: the glass's own probe sees the mirror
// and the floor, the same texels under every model.
TEST(ProbeCache, TheModelEntersTheKeyOnlyWithGlassInTheProbe) {
  const Scene base = CacheScene();
  auto plans = PlanProbes(base, Request());
  ASSERT_TRUE(plans);
  ASSERT_EQ(plans->size(), 2u);
  const ProbePlan glass = (*plans)[0], mirror = (*plans)[1];
  EXPECT_FALSE(ProbeSeesModel(base, glass));
  EXPECT_TRUE(ProbeSeesModel(base, mirror));
  for (auto model : {scene::RenderModel::exact, scene::RenderModel::mirror,
                     scene::RenderModel::none, scene::RenderModel::thin})
    EXPECT_EQ(ProbeHash(base, glass, model), ProbeHash(base, glass, scene::RenderModel::paraxial));
  // Glass with a model of its own: the render's does not matter either.
  Scene own = CacheScene();
  std::get<scene::Glass>(own.objects[0].material).model = scene::RenderModel::exact;
  EXPECT_FALSE(ProbeSeesModel(own, mirror));
  EXPECT_EQ(ProbeHash(own, mirror, scene::RenderModel::mirror),
            ProbeHash(own, mirror, scene::RenderModel::paraxial));
}

// A truncated entry and one with a byte changed: each a warning naming it, baked again (the
// same texels) and written anew; a folder that cannot be made: a warning, the bake done.
TEST(ProbeCache, ADamagedEntryIsAWarningAndBakedAgain) {
  test::TempDir dir;
  const BakeSettings settings{scene::RenderModel::paraxial, 2, dir / "cache"};
  Scene first = CacheScene();
  ASSERT_TRUE(BakeProbes(first, Request(), settings));
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir / "cache")) files.push_back(e.path());
  ASSERT_EQ(files.size(), 2u);
  fs::resize_file(files[0], fs::file_size(files[0]) / 2);
  {
    std::fstream f(files[1], std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x7f');
  }
  Scene again = CacheScene();
  auto r = BakeProbes(again, Request(), settings);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->cached, 0);
  ASSERT_EQ(r->warnings.size(), 2u);
  for (const std::string& w : r->warnings) {
    EXPECT_NE(w.find("probe cache entry"), std::string::npos) << w;
    EXPECT_NE(w.find("baked again"), std::string::npos) << w;
  }
  for (std::size_t o : {0u, 1u})
    EXPECT_TRUE(SameBits(again.objects[o].probe->map, first.objects[o].probe->map));
  Scene third = CacheScene();
  auto t = BakeProbes(third, Request(), settings);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->cached, 2);
  EXPECT_TRUE(t->warnings.empty());
  // Another key, face size or program: a miss with a reason, never another probe's texels.
  ProbePlan plan = (*PlanProbes(third, Request()))[0];
  const std::uint64_t hash = ProbeHash(CacheScene(), plan, settings.model);
  auto ok = LoadCachedProbe(settings.cache_dir, hash, plan);
  ASSERT_TRUE(ok && *ok);
  fs::copy_file(ProbeCachePath(settings.cache_dir, hash), ProbeCachePath(settings.cache_dir, 7));
  EXPECT_FALSE(LoadCachedProbe(settings.cache_dir, 7, plan));
  plan.face_size = 11;
  EXPECT_FALSE(LoadCachedProbe(settings.cache_dir, hash, plan));
  auto none = LoadCachedProbe(settings.cache_dir, 8, plan);
  ASSERT_TRUE(none);
  EXPECT_FALSE(*none);
  // Another build's entry (its identity changed in place, the checksum made anew): a silent miss.
  plan.face_size = 12;
  {
    std::string bytes = test::ReadFile(ProbeCachePath(settings.cache_dir, hash));
    const std::size_t at = bytes.find(ProgramIdentity());
    ASSERT_NE(at, std::string::npos);
    bytes[at] = bytes[at] == '0' ? '1' : '0';
    const std::uint64_t sum =
        fit::HashBytes(std::string_view(bytes).substr(0, bytes.size() - 8), 1);
    std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
    test::WriteFile(ProbeCachePath(settings.cache_dir, hash), bytes);
  }
  auto other = LoadCachedProbe(settings.cache_dir, hash, plan);
  ASSERT_TRUE(other) << other.error().message;
  EXPECT_FALSE(*other);

  test::WriteFile(dir / "blocked", "a file");
  Scene blocked = CacheScene();
  auto b = BakeProbes(blocked, Request(), {settings.model, 2, dir / "blocked"});
  ASSERT_TRUE(b) << b.error().message;
  ASSERT_EQ(b->warnings.size(), 2u);
  EXPECT_NE(b->warnings[0].find("probe cache not written"), std::string::npos) << b->warnings[0];
}

// LENSMAP_PROBE_CACHE_MAX set to `value` (unset when null) for a scope.
class ScopedBound {
 public:
  explicit ScopedBound(const char* value) {
    if (const char* old = std::getenv("LENSMAP_PROBE_CACHE_MAX")) old_ = old;
    if (value) {
      setenv("LENSMAP_PROBE_CACHE_MAX", value, 1);
    } else {
      unsetenv("LENSMAP_PROBE_CACHE_MAX");
    }
  }
  ~ScopedBound() {
    if (old_) {
      setenv("LENSMAP_PROBE_CACHE_MAX", old_->c_str(), 1);
    } else {
      unsetenv("LENSMAP_PROBE_CACHE_MAX");
    }
  }

 private:
  std::optional<std::string> old_;
};

TEST(ProbeCache, TheBoundIsOneGibibyteUnlessTheEnvironmentSaysOtherwise) {
  {
    ScopedBound unset(nullptr);
    EXPECT_EQ(*ProbeCacheBound(), std::uint64_t(1) << 30);
  }
  for (const auto& [text, bytes] :
       std::vector<std::pair<const char*, std::uint64_t>>{{"", 1ull << 30},
                                                          {"0", 0},
                                                          {"123", 123},
                                                          {"64K", 64ull << 10},
                                                          {"512M", 512ull << 20},
                                                          {"3G", 3ull << 30},
                                                          {"2g", 2ull << 30}}) {
    ScopedBound bound(text);
    Expected<std::uint64_t> b = ProbeCacheBound();
    ASSERT_TRUE(b.ok()) << text;
    EXPECT_EQ(*b, bytes) << text;
  }
  for (const char* text :
       {"abc", "-1", "12X", "1.5G", " 12", "99999999999999999999", "20000000000G"}) {
    ScopedBound bound(text);
    Expected<std::uint64_t> b = ProbeCacheBound();
    ASSERT_FALSE(b.ok()) << text;
    EXPECT_NE(b.error().message.find(std::string("LENSMAP_PROBE_CACHE_MAX='") + text + "'"),
              std::string::npos)
        << b.error().message;
  }
}

TEST(ProbeCache, PruningRemovesTheLeastRecentlyUsedEntriesOnly) {
  test::TempDir dir;
  const auto now = fs::file_time_type::clock::now();
  std::vector<fs::path> entries;
  for (int i = 0; i < 5; ++i) {
    entries.push_back(ProbeCachePath(dir.path(), 100 + i));
    test::WriteFile(entries.back(), std::string(100, 'x'));
    fs::last_write_time(entries.back(), now - std::chrono::hours(10 - i));  // 0 the oldest
  }
  test::WriteFile(dir / "curvature-0123.bin", std::string(1000, 'c'));  // not a probe: kept
  fs::last_write_time(dir / "curvature-0123.bin", now - std::chrono::hours(100));
  EXPECT_EQ(PruneProbeCache(dir.path(), 0), 0);  // no bound
  EXPECT_EQ(PruneProbeCache(dir.path(), 500), 0);
  // 250 bytes: the three oldest go, but never the one kept (the oldest here).
  EXPECT_EQ(PruneProbeCache(dir.path(), 250, entries[0]), 3);
  EXPECT_TRUE(fs::exists(entries[0]));
  EXPECT_FALSE(fs::exists(entries[1]));
  EXPECT_FALSE(fs::exists(entries[2]));
  EXPECT_FALSE(fs::exists(entries[3]));
  EXPECT_TRUE(fs::exists(entries[4]));
  EXPECT_TRUE(fs::exists(dir / "curvature-0123.bin"));
  EXPECT_EQ(PruneProbeCache(dir / "missing", 1), 0);
}

// Stored entries beyond the bound evict the least recently used; a hit counts as a use.
TEST(ProbeCache, StoresKeepTheCacheWithinItsBound) {
  test::TempDir dir;
  ProbePlan plan;
  plan.face_size = 4;
  const envmap::CubeMap map = envmap::MakeCubeMap(4, 4);
  const fs::path cache = dir / "cache";
  {
    ScopedBound unbounded("0");
    ASSERT_TRUE(StoreCachedProbe(cache, 1, plan, map).ok());
  }
  const std::uintmax_t entry = fs::file_size(ProbeCachePath(cache, 1));
  const std::string two = std::to_string(2 * entry + entry / 2);
  ScopedBound bound(two.c_str());  // room for two entries
  const auto now = fs::file_time_type::clock::now();
  fs::last_write_time(ProbeCachePath(cache, 1), now - std::chrono::hours(3));
  ASSERT_TRUE(StoreCachedProbe(cache, 2, plan, map).ok());
  fs::last_write_time(ProbeCachePath(cache, 2), now - std::chrono::hours(2));
  // Entry 1 is read: now the most recently used, entry 2 the least.
  Expected<std::optional<envmap::CubeMap>> hit = LoadCachedProbe(cache, 1, plan);
  ASSERT_TRUE(hit.ok() && hit->has_value());
  ASSERT_TRUE(StoreCachedProbe(cache, 3, plan, map).ok());
  EXPECT_TRUE(fs::exists(ProbeCachePath(cache, 1)));
  EXPECT_FALSE(fs::exists(ProbeCachePath(cache, 2)));
  EXPECT_TRUE(fs::exists(ProbeCachePath(cache, 3)));
  // A bound below one entry keeps the entry just written alone.
  ScopedBound tiny("1");
  ASSERT_TRUE(StoreCachedProbe(cache, 4, plan, map).ok());
  EXPECT_FALSE(fs::exists(ProbeCachePath(cache, 1)));
  EXPECT_FALSE(fs::exists(ProbeCachePath(cache, 3)));
  EXPECT_TRUE(fs::exists(ProbeCachePath(cache, 4)));
  // A bound that is not a size: nothing written, the reason given.
  ScopedBound bad("lots");
  Status st = StoreCachedProbe(cache, 5, plan, map);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("LENSMAP_PROBE_CACHE_MAX='lots' is not a size"),
            std::string::npos)
      << st.error().message;
  EXPECT_FALSE(fs::exists(ProbeCachePath(cache, 5)));
}

TEST(ProbeCache, TheProgramHasAnIdentity) {
  EXPECT_FALSE(ProgramIdentity().empty());
}

// `lensmap render` twice on a fresh cache folder: the same pixels, the second reading its probes
// from the cache; --no-cache neither reads nor writes it.
TEST(ProbeCache, RenderReadsTheCacheUnlessNoCache) {
  using nlohmann::json;
  test::TempDir dir;
  const std::string env = std::string(LENSMAP_SOURCE_DIR) + "/data/envmaps/courtyard_512.exr";
  test::WriteFile(dir / "s.json", R"({"camera": {"position": [0, 0.6, 3], "look_at": [0, -0.2, 0],
    "width": 32, "height": 24}, "environment": {"image": ")" +
                                      env + R"("},
    "objects": [{"name": "ball", "mesh": {"sphere": {"radius": 0.8, "subdivisions": 2}},
                 "material": {"mirror": {}}},
                {"name": "floor", "mesh": {"box": {"size": [4, 0.05, 4]}},
                 "transform": {"translate": [0, -0.85, 0]},
                 "material": {"diffuse": {"color": [0.8, 0.3, 0.2]}}}],
    "render": {"spp": 1, "pixel_type": "float", "near_field": {"face_size": 16}}})");
  auto run = [&](const std::string& out, const std::string& extra) {
    const test::RunResult r = test::RunLensmap("render " + test::Q(dir / "s.json") + " -o " +
                                               test::Q(dir / out) + " --json" + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    return json::parse(r.out)["times"]["prepare"];
  };
  const std::string cache = " --cache-dir " + test::Q(dir / "cache");
  const json none = run("n.exr", " --no-cache" + cache);
  EXPECT_FALSE(none.contains("probe_cache")) << none.dump();
  EXPECT_TRUE(none.contains("probe_render")) << none.dump();
  EXPECT_FALSE(fs::exists(dir / "cache"));
  const json a = run("a.exr", cache), b = run("b.exr", cache);
  EXPECT_TRUE(a.contains("probe_render")) << a.dump();
  EXPECT_TRUE(b.contains("probe_cache")) << b.dump();
  EXPECT_FALSE(b.contains("probe_render")) << b.dump();
  std::vector<std::vector<float>> pixels;
  for (const char* f : {"n.exr", "a.exr", "b.exr"}) {
    auto im = io::ReadImage((dir / f).string());
    ASSERT_TRUE(im) << im.error().message;
    pixels.push_back(im->pixels);
  }
  ASSERT_EQ(pixels[0].size(), pixels[2].size());
  EXPECT_EQ(0, std::memcmp(pixels[0].data(), pixels[2].data(), pixels[0].size() * 4));
  EXPECT_EQ(0, std::memcmp(pixels[1].data(), pixels[2].data(), pixels[0].size() * 4));
  // A damaged entry: a warning, the render done with the same pixels.
  for (const auto& e : fs::directory_iterator(dir / "cache"))
    if (e.path().filename().string().starts_with("probe-")) fs::resize_file(e.path(), 100);
  const test::RunResult r = test::RunLensmap("render " + test::Q(dir / "s.json") + " -o " +
                                             test::Q(dir / "c.exr") + cache);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("probe cache entry"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("baked again"), std::string::npos) << r.err;
  auto c = io::ReadImage((dir / "c.exr").string());
  ASSERT_TRUE(c);
  EXPECT_EQ(0, std::memcmp(pixels[0].data(), c->pixels.data(), pixels[0].size() * 4));
}

}  // namespace
}  // namespace lensmap::nearfield
