// `lensmap compare` on the bundled scenes: the report's files, its rows, the expected order of
// the models, --json, and bad input leaving nothing behind.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "compare/legend.h"
#include "compare/report.h"
#include "io/image.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

using nlohmann::json;
using test::RunLensmap;
namespace fs = std::filesystem;

using test::Q;
std::string SceneFile(const std::string& name) {
  return std::string(LENSMAP_SOURCE_DIR) + "/data/scenes/" + name;
}

// Well-formed enough: every element closes in order; returns the element names seen.
bool WellFormedXml(const std::string& s, std::vector<std::string>* names, std::string* why) {
  std::vector<std::string> stack;
  std::size_t i = 0;
  while ((i = s.find('<', i)) != std::string::npos) {
    const std::size_t end = s.find('>', i);
    if (end == std::string::npos) return *why = "unterminated tag", false;
    const std::string tag = s.substr(i + 1, end - i - 1);
    i = end + 1;
    if (tag.empty()) return *why = "empty tag", false;
    if (tag[0] == '?' || tag[0] == '!') continue;
    if (tag[0] == '/') {
      if (stack.empty() || stack.back() != tag.substr(1)) return *why = "bad close " + tag, false;
      stack.pop_back();
      continue;
    }
    const std::string name = tag.substr(0, tag.find_first_of(" \t\n/"));
    names->push_back(name);
    if (tag.back() != '/') stack.push_back(name);
  }
  if (!stack.empty()) return *why = "unclosed " + stack.back(), false;
  return true;
}

const char* kRowFields[] = {"model",
                            "seconds_median",
                            "seconds_min",
                            "seconds_max",
                            "speedup_vs_reference",
                            "cost_vs_mirror",
                            "rmse",
                            "psnr_db",
                            "mae",
                            "angle_mean_deg",
                            "angle_p95_deg",
                            "angle_max_deg",
                            "nan_count",
                            "fallbacks",
                            "domain_angle_mean_deg",
                            "domain_angle_p95_deg",
                            "domain_pixels"};

TEST(CliCompare, TheReferenceFinishesTrappedPathsAndCountsTheRest) {
  // The wine glass's lip traps light by total internal reflection: at depth 16 some paths
  // stop unfinished (counted and said); compare's default depth, 256, finishes them.
  test::TempDir dir;
  auto run = [&](const std::string& extra) {
    const auto r = RunLensmap("compare " + Q(SceneFile("compare_wine_glass.json")) +
                              " --models exact --runs 1 --threads 2 --json --quiet -o " +
                              Q(dir / "out") + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(r.out)["reference"];
  };
  const json shallow = run(" --max-depth 16"), deep = run("");
  EXPECT_EQ(shallow["max_depth"], 16);
  EXPECT_GT(shallow["depth_exceeded"].get<long long>(), 20);
  EXPECT_EQ(deep["max_depth"], 256);
  EXPECT_LT(deep["depth_exceeded"].get<long long>(), 10);  // (measured 6 of the 68)
  EXPECT_EQ(
      RunLensmap("compare " + Q(SceneFile("compare_wine_glass.json")) + " --max-depth 0").exit_code,
      2);
}

// Issue 13's measures on the bundled series scenes, against the reference (the figures as
// measured: the glass of water exact 30.36 dB; two balls in a row 40.5; the wine glass over
// the pixels crossing 4+ surfaces exact 1.04 degrees, paraxial 2.88).
TEST(CliCompare, TheSeriesScenesMeetTheirMeasures) {
  auto run = [](const std::string& scene) {
    test::TempDir dir;
    const auto r = RunLensmap("compare " + Q(SceneFile(scene)) +
                              " --runs 1 --threads 2 --json --quiet -o " + Q(dir / "out"));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(r.out);
  };
  auto row = [](const json& j, const std::string& model) {
    for (const json& m : j["models"])
      if (m["model"] == model && !m.value("near_field", false)) return m;
    ADD_FAILURE() << "no row " << model;
    return json();
  };
  const json water = run("compare_series_water.json");
  EXPECT_GE(row(water, "exact")["psnr_db"].get<double>(), 30.0);
  const json balls = run("compare_series_two_balls.json");
  EXPECT_GE(row(balls, "exact")["psnr_db"].get<double>(), 30.0);
  const json wine = run("compare_wine_glass.json");
  EXPECT_LE(row(wine, "exact")["series_angle_mean_deg"].get<double>(), 1.5);
  EXPECT_LE(row(wine, "paraxial")["series_angle_mean_deg"].get<double>(), 3.0);
  // No model worse than none on the whole glass.
  for (const json* j : {&water, &balls, &wine}) {
    const double none = row(*j, "none")["angle_mean_deg"].get<double>();
    for (const json& m : (*j)["models"]) {
      SCOPED_TRACE((*j)["scene"].get<std::string>() + " " + m["model"].get<std::string>());
      EXPECT_LE(m["angle_mean_deg"].get<double>(), none);
    }
  }
}

// `exact` with and without the near field on a bundled scene (160x120, spp 1): the report.
json CompareExact(const std::string& scene, const fs::path& out) {
  const auto r = RunLensmap("compare " + Q(SceneFile(scene)) +
                            " --models exact --runs 1 --threads 2 --json --quiet -o " + Q(out));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return r.exit_code == 0 ? json::parse(r.out) : json();
}

// The row of `model` with (near_field) or without the probes.
json RowOf(const json& report, const std::string& model, bool near_field) {
  for (const json& m : report["models"])
    if (m["model"] == model && m.value("near_field", false) == near_field) return m;
  ADD_FAILURE() << "no row " << model << (near_field ? "+nf" : "");
  return json::object();
}

double Field(const json& row, const std::string& name) {
  EXPECT_TRUE(row.contains(name) && row[name].is_number()) << name;
  return row.value(name, 0.0);
}

// Issue 29's measures, `exact` with the near field against the reference over the glass and
// mirror pixels and the pixel groups (second_specular, glass_behind_glass), on the bundled
// near-field scenes. Each bound is a little below today's figure (docs/performance.md,
// "Specular scenes (session 13)"); the comments give issue 29's target.
TEST(CliCompare, BallsApartToday) {
  // The rear ball seen through the front one's edge.
  test::TempDir dir;
  const json j = CompareExact("compare_nf_balls_apart.json", dir / "out");
  const json nf = RowOf(j, "exact", true);
  EXPECT_GT(j.value("glass_behind_glass_pixels", 0), 1500);  // today 1817
  EXPECT_GE(Field(nf, "psnr_db"), 19.5);                     // today 20.0; issue 29: >= 30
  EXPECT_GE(Field(nf, "glass_behind_glass_psnr_db"), 15.3);  // today 15.8; issue 29: >= 28
  EXPECT_GE(Field(nf, "second_specular_psnr_db"), 15.3);     // today 15.8
}

TEST(CliCompare, GlassAndMirrorToday) {
  // A glass ball and a mirror ball, each seen in the other.
  test::TempDir dir;
  const json j = CompareExact("compare_nf_glass_mirror.json", dir / "out");
  const json nf = RowOf(j, "exact", true);
  EXPECT_GT(j.value("second_specular_pixels", 0), 300);   // today 448
  EXPECT_GE(Field(nf, "psnr_db"), 27.4);                  // today 27.9; issue 29: >= 30
  EXPECT_GE(Field(nf, "mirror_psnr_db"), 42.3);           // today 42.8; issue 29: >= 30
  EXPECT_GE(Field(nf, "second_specular_psnr_db"), 18.6);  // today 19.1; issue 29: >= 30
}

TEST(CliCompare, MarbleUnderTheMagnifierToday) {
  // The marble seen through the magnifier: shaded from the magnifier's probe point today.
  test::TempDir dir;
  const json j = CompareExact("compare_nf_marble_magnifier.json", dir / "out");
  const json nf = RowOf(j, "exact", true);
  EXPECT_GT(j.value("glass_behind_glass_pixels", 0), 600);  // today 821
  EXPECT_GE(Field(nf, "psnr_db"), 17.8);                    // today 18.3; issue 29: >= 30
  EXPECT_GE(Field(nf, "glass_behind_glass_psnr_db"), 3.9);  // today 4.4; issue 29: >= 28
}

TEST(CliCompare, EarlierNearFieldScenesToday) {
  // The figures issue 29 must keep: a glass ball on the floor 35.2 dB today (issue: 35.0), the
  // mirror ball 48.6 (48.5), the magnifier 30.8 (31.2), two balls in a row with probes 34.7;
  // none has a second specular event but the two balls.
  test::TempDir dir;
  const json floor = CompareExact("compare_nf_glass_floor.json", dir / "floor");
  EXPECT_GE(Field(RowOf(floor, "exact", true), "psnr_db"), 34.7);
  EXPECT_FALSE(floor.contains("second_specular_pixels"));
  const json mirror = CompareExact("compare_nf_mirror_ball.json", dir / "mirror");
  EXPECT_GE(Field(RowOf(mirror, "exact", true), "mirror_psnr_db"), 48.0);
  const json magnifier = CompareExact("compare_nf_magnifier.json", dir / "magnifier");
  EXPECT_GE(Field(RowOf(magnifier, "exact", true), "psnr_db"), 30.3);
  const json balls = CompareExact("compare_series_two_balls.json", dir / "balls");
  const json nf = RowOf(balls, "exact", true);
  EXPECT_GE(Field(nf, "psnr_db"), 34.2);
  // The rear ball through the front one: one series of lenses under `exact` (61.1 dB today).
  EXPECT_GT(balls.value("glass_behind_glass_pixels", 0), 1200);  // today 1490
  EXPECT_GE(Field(nf, "glass_behind_glass_psnr_db"), 60.0);
}

TEST(CliCompare, PixelGroupsComeFromTheReferencesPaths) {
  // groups.exr holds each group's pixels, as many as the report counts; every pixel crossing
  // two glass objects met a second specular object; the groups' figures are the rows'.
  test::TempDir dir;
  const fs::path out = dir / "out";
  const json j = CompareExact("compare_nf_balls_apart.json", out);
  auto groups = io::ReadImage((out / "groups.exr").string());
  ASSERT_TRUE(groups) << groups.error().message;
  // (EXR keeps its channels in name order.)
  ASSERT_EQ(groups->channel_names,
            (std::vector<std::string>{"glass_behind_glass", "second_specular"}));
  long long second = 0, behind = 0;
  for (int y = 0; y < groups->height; ++y)
    for (int x = 0; x < groups->width; ++x) {
      const float* g = groups->pixel(x, y);
      second += g[1] == 1.0f;
      behind += g[0] == 1.0f;
      if (g[0] == 1.0f) {
        EXPECT_EQ(g[1], 1.0f) << x << "," << y;
      }
    }
  EXPECT_EQ(j["second_specular_pixels"], second);
  EXPECT_EQ(j["glass_behind_glass_pixels"], behind);
  EXPECT_GT(j["second_specular_psnr_peak"].get<double>(), 0);
  // The rear ball is seen through the front one's right half (a ball lens inverts): the pixels
  // lie right of the front ball's centre, at x = 80 + 0.3 / tan(18 deg) / 4 * 60 = 94.
  long long right = 0;
  for (int y = 0; y < groups->height; ++y)
    for (int x = 94; x < groups->width; ++x) right += groups->pixel(x, y)[0] == 1.0f;
  EXPECT_GT(right, behind * 85 / 100);  // today 1717 of 1817
  for (const json& row : j["models"])
    for (const char* f : {"rmse", "psnr_db", "mae", "angle_mean_deg", "angle_p95_deg"}) {
      EXPECT_TRUE(row.contains(std::string("second_specular_") + f)) << f;
      EXPECT_TRUE(row.contains(std::string("glass_behind_glass_") + f)) << f;
    }
  // Without probes, no groups.
  const auto o =
      RunLensmap("compare " + Q(SceneFile("compare_nf_balls_apart.json")) +
                 " --models exact --runs 1 --near-field off --json --quiet -o " + Q(dir / "off"));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_FALSE(json::parse(o.out).contains("second_specular_pixels"));
  EXPECT_FALSE(fs::exists(dir / "off" / "groups.exr"));
}

// The PSNR of `model`'s image against the reference over the covered pixels of image rows
// y0 to y1 (the reference's alpha > 0), its peak the reference's largest value over all covered
// pixels (as the report's psnr_peak over the glass pixels of a scene of glass alone).
double RowsPsnr(const fs::path& out, const std::string& model, int y0, int y1) {
  auto ref = io::ReadImage((out / "reference.exr").string());
  auto img = io::ReadImage((out / (model + ".exr")).string());
  EXPECT_TRUE(ref && img);
  if (!ref || !img) return 0;
  double peak = 0, sq = 0;
  long long n = 0;
  for (int y = 0; y < ref->height; ++y)
    for (int x = 0; x < ref->width; ++x) {
      const float* r = ref->pixel(x, y);
      if (!(r[3] > 0)) continue;
      for (int c = 0; c < 3; ++c) peak = std::max(peak, double(r[c]));
      if (y < y0 || y > y1) continue;
      ++n;
      for (int c = 0; c < 3; ++c) sq += std::pow(double(img->pixel(x, y)[c]) - r[c], 2);
    }
  EXPECT_GT(n, 0);
  return 20 * std::log10(peak / std::sqrt(sq / (3.0 * double(n))));
}

// Issue 29's total internal reflection walked on under exact (render/tir_walk.h): the wine
// glass's lip (image rows 0-2 of compare_wine_glass) no longer falls back (the session's start:
// 18 samples counted `tir`), and `render --json` counts the walks; a scene without total internal
// reflection has no such count. The lip's PSNR: 31.80 dB measured with the walk, 31.17 with the
// straight ray (its angles are worse: docs/design-measurements.md).
TEST(CliCompare, TotalInternalReflectionWalksOnAtTheWineGlasssLip) {
  test::TempDir dir;
  const fs::path out = dir / "out";
  const auto r = RunLensmap("compare " + Q(SceneFile("compare_wine_glass.json")) +
                            " --models exact --runs 1 --threads 2 --json --quiet -o " + Q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["models"].size(), 1u);
  EXPECT_EQ(j["models"][0]["fallbacks"]["tir"], 0);
  EXPECT_GE(RowsPsnr(out, "exact", 0, 2), 31.5);

  auto walks = [&](const std::string& scene) {
    const auto rr = RunLensmap("render " + Q(SceneFile(scene)) + " --model exact --threads 2 -o " +
                               Q(dir / "r.exr") + " --json");
    EXPECT_EQ(rr.exit_code, 0) << rr.err;
    return json::parse(rr.out);
  };
  const json wine = walks("compare_wine_glass.json");
  ASSERT_TRUE(wine.contains("tir_walks"));
  EXPECT_EQ(wine["tir_walks"]["rays"], 18);
  EXPECT_GE(wine["tir_walks"]["reflections"].get<long long>(), 18);
  EXPECT_EQ(wine["tir_walks"]["exhausted"], 0);
  EXPECT_EQ(wine["fallbacks"]["tir"], 0);
  EXPECT_FALSE(walks("compare_sphere.json").contains("tir_walks"));
}

TEST(CliCompare, ReportOnSmoothLenses) {
  for (const std::string scene : {"compare_thin_lens.json", "compare_sphere.json"}) {
    SCOPED_TRACE(scene);
    test::TempDir dir;
    const fs::path out = dir / "out";
    const auto r = RunLensmap("compare " + Q(SceneFile(scene)) +
                              " --runs 1 --size 80x60 --threads 2 --json -o " + Q(out));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    // The table on stderr, report.json on stdout, byte for byte.
    EXPECT_NE(r.err.find("PSNR"), std::string::npos) << r.err;
    ASSERT_TRUE(fs::exists(out / "report.json"));
    EXPECT_EQ(r.out, test::ReadFile(out / "report.json"));
    const json j = json::parse(r.out);
    EXPECT_EQ(j["reference"]["model"], "raytrace");
    EXPECT_GT(j["reference"]["seconds"].get<double>(), 0);
    EXPECT_TRUE(j["reference"].contains("mray_per_s"));
    EXPECT_GT(j["mirror_seconds"].get<double>(), 0);
    EXPECT_EQ(j["width"], 80);
    const json& rows = j["models"];
    ASSERT_EQ(rows.size(), 6u);
    const std::vector<std::string> order = {"none", "plate", "thin", "paraxial", "exact", "mirror"};
    double none_angle = 0, exact_angle = 0, worst = 0, best = 1e9;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const json& row = rows[k];
      for (const char* f : kRowFields) EXPECT_TRUE(row.contains(f)) << f;
      EXPECT_EQ(row["model"], order[k]);
      EXPECT_EQ(row["nan_count"], 0);
      EXPECT_TRUE(row["fallbacks"].is_object());
      EXPECT_TRUE(row["fallbacks"].contains("tir"));
      EXPECT_FALSE(row["fallbacks"].contains("flat"));  // a lens path, not a fallback
      EXPECT_TRUE(row["lens_paths"].contains("flat"));
      EXPECT_LE(row["seconds_min"].get<double>(), row["seconds_median"].get<double>());
      EXPECT_LE(row["seconds_median"].get<double>(), row["seconds_max"].get<double>());
      const double a = row["angle_mean_deg"];
      worst = std::max(worst, a);
      best = std::min(best, a);
      if (row["model"] == "none") none_angle = a;
      if (row["model"] == "exact") exact_angle = a;
      EXPECT_LE(row["angle_mean_deg"].get<double>(), row["angle_max_deg"].get<double>());
      // The model's domain: a subset of the pixels; all of them for `none`, which never falls
      // back; where the exact model applies, its error is that of the tessellation alone.
      const long long dp = row["domain_pixels"], ap = row["angle_pixels"];
      EXPECT_LE(dp, ap);
      EXPECT_GT(dp, ap / 2);
      if (row["model"] == "none") {
        EXPECT_EQ(dp, ap);
      }
      if (row["model"] == "exact") {
        EXPECT_LT(row["domain_angle_mean_deg"].get<double>(), 0.2);
      }
    }
    EXPECT_EQ(none_angle, worst);  // no refraction: the worst direction
    EXPECT_EQ(exact_angle, best);  // exact refraction at the two spheres: the best
    EXPECT_LT(exact_angle, 0.1 * none_angle);
    EXPECT_GT(none_angle, 5.0);

    // The CSV has the same rows.
    const std::string csv = test::ReadFile(out / "report.csv");
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);
    // The plot: XML, one point per model, the Pareto front, the reference's time.
    const std::string svg = test::ReadFile(out / "plot.svg");
    EXPECT_EQ(svg.rfind("<svg", 0), 0u);
    std::vector<std::string> names;
    std::string why;
    EXPECT_TRUE(WellFormedXml(svg, &names, &why)) << why;
    EXPECT_EQ(std::count(names.begin(), names.end(), "circle"), 6);
    EXPECT_EQ(std::count(names.begin(), names.end(), "polyline"), 1);
    EXPECT_NE(svg.find("class=\"reference\""), std::string::npos);
    // The images: every render and per-model heat maps.
    auto ref = io::ReadImage((out / "reference.exr").string());
    ASSERT_TRUE(ref) << ref.error().message;
    EXPECT_EQ(ref->width, 80);
    for (const std::string& m : order) {
      EXPECT_TRUE(fs::exists(out / (m + ".exr"))) << m;
      // The PNG carries its colour scale: the legend band under the image.
      auto png = io::ReadImage((out / (m + "_angle.png")).string());
      ASSERT_TRUE(png) << png.error().message;
      EXPECT_EQ(png->width, ref->width) << m;
      EXPECT_EQ(png->height, ref->height + compare::kLegendHeight) << m;
      auto heat = io::ReadImage((out / (m + "_angle.exr")).string());
      ASSERT_TRUE(heat) << heat.error().message;
      EXPECT_EQ(heat->channels, 1);
      EXPECT_EQ(heat->channel_names, std::vector<std::string>{"angle_deg"});
    }
    // No temporary is left behind.
    for (const auto& e : fs::directory_iterator(out))
      EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  }
}

TEST(CliCompare, EachHeatMapUsesItsOwnRange) {
  // Paraxial's errors (about a degree) beside a plate's (about fourteen): each heat map's colour
  // ramp goes up to its own p95 rounded up, written on its colour bar and in its metadata.
  test::TempDir dir;
  const fs::path out = dir / "out";
  const auto r = RunLensmap("compare " + Q(SceneFile("compare_thin_lens.json")) +
                            " --models plate,paraxial --runs 1 --size 80x60 --threads 2 --json "
                            "--quiet -o " +
                            Q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  std::map<std::string, double> scale;
  for (const json& row : j["models"]) {
    const std::string m = row["model"];
    auto png = io::ReadImage((out / (m + "_angle.png")).string());
    ASSERT_TRUE(png) << png.error().message;
    scale[m] = std::stod(png->Meta("lensmap:heatmap_scale_deg"));
    EXPECT_NEAR(scale[m], compare::NiceCeil(row["angle_p95_deg"].get<double>()), 1e-6) << m;
  }
  EXPECT_LE(scale["paraxial"], 2.0);
  EXPECT_GE(scale["plate"], 10.0);
  // The small errors use the upper part of their ramp (above 0.4 of the scale: at least the 5%
  // above the p95, which is at least 0.4 of NiceCeil's rounding up).
  auto angles = io::ReadImage((out / "paraxial_angle.exr").string());
  ASSERT_TRUE(angles) << angles.error().message;
  long long glass = 0, high = 0;
  for (float a : angles->pixels) {
    if (!(a > 0)) continue;
    ++glass;
    high += a >= 0.4 * scale["paraxial"];
  }
  ASSERT_GT(glass, 100);
  EXPECT_GE(high, glass / 25) << high << " of " << glass;
  // The plot has no heat-map colour bar, and a legend for its markers.
  const std::string svg = test::ReadFile(out / "plot.svg");
  EXPECT_EQ(svg.find("linearGradient"), std::string::npos);
  EXPECT_NE(svg.find("<g class=\"legend\">"), std::string::npos);
  EXPECT_NE(svg.find(">hollow: another<"), std::string::npos);
}

TEST(CliCompare, ModelsSubsetAndDefaultFolder) {
  test::TempDir dir;
  const auto r =
      RunLensmap("compare " + Q(SceneFile("compare_fit_mesh.json")) +
                 " --models exact,mirror --runs 2 --size 40x30 --quiet -o " + Q(dir / "o"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const json j = json::parse(test::ReadFile(dir / "o" / "report.json"));
  ASSERT_EQ(j["models"].size(), 2u);
  EXPECT_EQ(j["models"][0]["model"], "exact");
  EXPECT_EQ(j["models"][1]["model"], "mirror");
  EXPECT_EQ(j["runs"], 2);
  // Default folder: ./compare-<scene stem>, relative to the working directory.
  const std::string cmd = "cd " + Q(dir.path()) + " && '" + LENSMAP_EXE + "' compare " +
                          Q(SceneFile("compare_sphere.json")) +
                          " --models none --runs 1 --size 32x24 --quiet";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_TRUE(fs::exists(dir / "compare-compare_sphere" / "report.json"));
}

TEST(CliCompare, BadInputLeavesNothing) {
  test::TempDir dir;
  const fs::path out = dir / "out";
  const std::string scene = Q(SceneFile("compare_thin_lens.json"));
  test::WriteFile(dir / "broken.json", "{\"camera\": {,}}");
  struct Case {
    std::string args;
    std::string expect;
  };
  const Case cases[] = {
      {Q(dir / "missing.json"), "missing.json"},
      {Q(dir / "broken.json"), "broken.json"},
      {scene + " --models thin,fancy", "unknown model \"fancy\""},
      {scene + " --models raytrace", "unknown model \"raytrace\""},
      {scene + " --runs 0", "--runs"},
      {scene + " --size 12by3", "--size"},
      {scene + " --reference embree", "--reference"},
  };
  for (const Case& c : cases) {
    const auto r = RunLensmap("compare " + c.args + " --json -o " + Q(out));
    EXPECT_TRUE(r.exit_code == 1 || r.exit_code == 2) << c.args << " -> " << r.exit_code;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  // A file where the folder should be.
  test::WriteFile(out, "x");
  const auto r = RunLensmap("compare " + scene + " --runs 1 -o " + Q(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(test::ReadFile(out), "x");
}

// The row fields and the CSV header of a scene without probes.
const std::vector<std::string> kPlainRowKeys = {"model",
                                                "seconds_median",
                                                "seconds_min",
                                                "seconds_max",
                                                "speedup_vs_reference",
                                                "cost_vs_mirror",
                                                "rmse",
                                                "psnr_db",
                                                "mae",
                                                "angle_mean_deg",
                                                "angle_p95_deg",
                                                "angle_max_deg",
                                                "angle_pixels",
                                                "domain_angle_mean_deg",
                                                "domain_angle_p95_deg",
                                                "domain_pixels",
                                                "nan_count",
                                                "glass_samples",
                                                "fallbacks",
                                                "lens_paths"};
const char* kPlainCsvHeader =
    "model,seconds_median,seconds_min,seconds_max,speedup_vs_reference,cost_vs_mirror,rmse,"
    "psnr_db,mae,angle_mean_deg,angle_p95_deg,angle_max_deg,angle_pixels,"
    "domain_angle_mean_deg,domain_angle_p95_deg,domain_pixels,nan_count,glass_samples,"
    "fallbacks,lens_paths\n";

// The keys of an object in the order written.
using ordered = nlohmann::ordered_json;
std::vector<std::string> Keys(const ordered& j) {
  std::vector<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.push_back(it.key());
  return k;
}

std::string FirstLine(const std::string& s) {
  return s.substr(0, s.find('\n') + 1);
}

// A glass ball and a mirror ball on a checkered floor, small probes: the near field's rows.
std::string NearFieldScene(bool with_glass) {
  const std::string data = std::string(LENSMAP_SOURCE_DIR) + "/data";
  std::string glass =
      R"({"name": "glass", "mesh": {"sphere": {"radius": 0.5, "subdivisions": 3}},
          "transform": {"translate": [-0.6, 0.5, 0]},
          "material": {"glass": {"ior": 1.5}}},)";
  return R"({"camera": {"position": [0, 1, 4], "look_at": [0, 0.5, 0], "vfov_deg": 30,
                        "width": 40, "height": 30},
             "environment": {"image": ")" +
         data + R"(/envmaps/courtyard_512.exr"},
             "objects": [)" +
         (with_glass ? glass : std::string()) + R"(
               {"name": "mirror", "mesh": {"sphere": {"radius": 0.5, "subdivisions": 3}},
                "transform": {"translate": [0.6, 0.5, 0]}, "material": {"mirror": {}}},
               {"name": "floor", "mesh": {"box": {"size": [4, 0.05, 4]}},
                "transform": {"translate": [0, -0.025, 0]},
                "material": {"diffuse": {"texture": ")" +
         data + R"(/textures/checker.png"}}}],
             "render": {"spp": 1, "near_field": {"face_size": 16}}})";
}

TEST(CliCompare, NearFieldRowsAndMirrorPixels) {
  test::TempDir dir;
  test::WriteFile(dir / "nf.json", NearFieldScene(true));
  const fs::path out = dir / "out";
  const auto r = RunLensmap("compare " + Q(dir / "nf.json") +
                            " --models exact,paraxial --runs 1 --threads 2 --json -o " + Q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("exact+nf"), std::string::npos) << r.err;
  const json j = json::parse(r.out);
  // The bake, reported apart from the renders.
  ASSERT_TRUE(j.contains("near_field"));
  const json& nf = j["near_field"];
  ASSERT_EQ(nf["probes"].size(), 2u);
  EXPECT_EQ(nf["probes"][0]["object"], "glass");
  EXPECT_EQ(nf["probes"][1]["object"], "mirror");
  EXPECT_EQ(nf["probes"][0]["face_size"], 16);
  EXPECT_GE(nf["bake_seconds"].get<double>(), 0);
  EXPECT_EQ(nf["bake_model"], "paraxial");
  // The mirror pixels: those whose nearest object in the reference is the mirror (id 2).
  auto ref = io::ReadImage((out / "reference.exr").string());
  ASSERT_TRUE(ref) << ref.error().message;
  const auto& names = ref->channel_names;
  const auto id = std::find(names.begin(), names.end(), "id") - names.begin();
  ASSERT_LT(std::size_t(id), names.size());
  long long mirror_pixels = 0;
  for (int y = 0; y < ref->height; ++y)
    for (int x = 0; x < ref->width; ++x) mirror_pixels += ref->pixel(x, y)[id] == 2.0f;
  EXPECT_GT(mirror_pixels, 50);
  EXPECT_EQ(j["mirror_pixels"], mirror_pixels);
  EXPECT_GT(j["glass_pixels"].get<long long>(), 50);
  EXPECT_GT(j["mirror_psnr_peak"].get<double>(), 0);
  // Two rows per model, off then on; the near field changes the colours, not the directions.
  const json& rows = j["models"];
  ASSERT_EQ(rows.size(), 4u);
  const std::vector<std::pair<std::string, bool>> order = {
      {"exact", false}, {"exact", true}, {"paraxial", false}, {"paraxial", true}};
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const json& row = rows[k];
    SCOPED_TRACE(k);
    EXPECT_EQ(row["model"], order[k].first);
    EXPECT_EQ(row["near_field"], order[k].second);
    for (const char* f : {"mirror_rmse", "mirror_psnr_db", "mirror_mae", "probe_lookups",
                          "probe_hits", "probe_unconverged"})
      EXPECT_TRUE(row.contains(f)) << f;
    EXPECT_EQ(row["nan_count"], 0);
    EXPECT_GT(row["mirror_psnr_db"].get<double>(), 0);
    if (order[k].second) {
      EXPECT_GT(row["probe_lookups"].get<long long>(), mirror_pixels);
      EXPECT_EQ(row["angle_mean_deg"], rows[k - 1]["angle_mean_deg"]);
      EXPECT_EQ(row["glass_samples"], rows[k - 1]["glass_samples"]);
      EXPECT_NE(row["mirror_rmse"], rows[k - 1]["mirror_rmse"]);
    } else {
      EXPECT_EQ(row["probe_lookups"], 0);
    }
  }
  // The CSV: the same columns as the JSON rows, in order.
  const std::string csv = test::ReadFile(out / "report.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  std::string header = FirstLine(csv);
  header.pop_back();
  std::string keys;
  for (const std::string& k : Keys(ordered::parse(r.out)["models"][0]))
    keys += (keys.empty() ? "" : ",") + k;
  EXPECT_EQ(header, keys);
  EXPECT_NE(csv.find("\nexact,false,"), std::string::npos);
  EXPECT_NE(csv.find("\nexact,true,"), std::string::npos);
  // A near-field row's image; its heat maps are its model's.
  EXPECT_TRUE(fs::exists(out / "exact_nf.exr"));
  EXPECT_TRUE(fs::exists(out / "exact_angle.png"));
  EXPECT_FALSE(fs::exists(out / "exact_nf_angle.exr"));
  // The plot labels the near-field points.
  EXPECT_NE(test::ReadFile(out / "plot.svg").find(">paraxial+nf<"), std::string::npos);

  // --near-field off: no probes, the rows as they have always been.
  const fs::path off = dir / "off";
  const auto o = RunLensmap("compare " + Q(dir / "nf.json") +
                            " --models exact --runs 1 --near-field off --quiet -o " + Q(off));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const ordered jo = ordered::parse(test::ReadFile(off / "report.json"));
  EXPECT_FALSE(jo.contains("near_field"));
  EXPECT_FALSE(jo.contains("mirror_pixels"));
  ASSERT_EQ(jo["models"].size(), 1u);
  EXPECT_EQ(Keys(jo["models"][0]), kPlainRowKeys);
  EXPECT_EQ(FirstLine(test::ReadFile(off / "report.csv")), kPlainCsvHeader);
  EXPECT_FALSE(fs::exists(off / "exact_nf.exr"));
}

TEST(CliCompare, MirrorWithoutGlass) {
  // No glass, a mirror with a probe: the mirror pixels are what is compared.
  test::TempDir dir;
  test::WriteFile(dir / "m.json", NearFieldScene(false));
  const auto r = RunLensmap("compare " + Q(dir / "m.json") +
                            " --models none --runs 1 --json --quiet -o " + Q(dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["glass_pixels"], 0);
  EXPECT_GT(j["mirror_pixels"].get<long long>(), 50);
  ASSERT_EQ(j["models"].size(), 2u);
  EXPECT_EQ(j["models"][1]["near_field"], true);
  // Without the near field there is nothing to compare.
  const auto o = RunLensmap("compare " + Q(dir / "m.json") + " --runs 1 --near-field off -o " +
                            Q(dir / "off"));
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_NE(o.err.find("no glass object"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(dir / "off"));
}

TEST(CliCompare, NoProbesKeepsTheRows) {
  // A lone glass object bakes nothing: exactly the rows and columns of a plain comparison.
  test::TempDir dir;
  const auto r =
      RunLensmap("compare " + Q(SceneFile("compare_sphere.json")) +
                 " --models none,exact --runs 1 --size 32x24 --json --quiet -o " + Q(dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ordered j = ordered::parse(r.out);
  EXPECT_EQ(Keys(j), (std::vector<std::string>{"scene", "width", "height", "spp", "runs", "threads",
                                               "reference", "glass_pixels", "psnr_peak",
                                               "mirror_seconds", "heatmap_scale_deg", "models"}));
  ASSERT_EQ(j["models"].size(), 2u);
  for (const ordered& row : j["models"]) EXPECT_EQ(Keys(row), kPlainRowKeys);
  EXPECT_EQ(FirstLine(test::ReadFile(dir / "out" / "report.csv")), kPlainCsvHeader);
  auto ref = io::ReadImage((dir / "out" / "reference.exr").string());
  ASSERT_TRUE(ref) << ref.error().message;
  EXPECT_EQ(ref->channels, 4);  // no id channel
}

// Two glass balls, left and right of the view axis at eye height, seen at one sample per
// pixel (the pixel centre): a part of the left ball (by object, any box), one of the upper half
// (by box), and from the command line one of the lower half.
std::string PartsScene() {
  const std::string data = std::string(LENSMAP_SOURCE_DIR) + "/data";
  return R"({"camera": {"position": [0, 0, 6], "look_at": [0, 0, 0], "vfov_deg": 40,
                        "width": 96, "height": 64},
             "environment": {"image": ")" +
         data + R"(/envmaps/courtyard_512.exr"},
             "objects": [
               {"name": "left", "mesh": {"sphere": {"radius": 0.8, "subdivisions": 3}},
                "transform": {"translate": [-1.2, 0, 0]}, "material": {"glass": {"ior": 1.5}}},
               {"name": "right", "mesh": {"sphere": {"radius": 0.8, "subdivisions": 3}},
                "transform": {"translate": [1.2, 0, 0]}, "material": {"glass": {"ior": 1.5}}}],
             "render": {"spp": 1, "near_field": "off"},
             "compare": {"parts": [
               {"name": "left_ball", "box": {"min": [-9, -9, -9], "max": [9, 9, 9]},
                "objects": ["left"]},
               {"name": "upper", "box": {"min": [-9, 0, -9], "max": [9, 9, 9]}}]}})";
}

TEST(CliCompare, PartsSplitTheGlassPixels) {
  test::TempDir dir;
  test::WriteFile(dir / "parts.json", PartsScene());
  const fs::path out = dir / "out";
  const auto r = RunLensmap("compare " + Q(dir / "parts.json") +
                            " --models none,exact --runs 1 --threads 2 --json"
                            " --part lower=-9,-9,-9,9,0,9 -o " +
                            Q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ordered j = ordered::parse(r.out);
  const std::vector<std::string> names = {"left_ball", "upper", "lower"};
  ASSERT_EQ(j["parts"].size(), 3u);
  // parts.exr: 1 + the part of every glass pixel; told apart here from the geometry alone (the
  // camera at eye height: a first hit above y = 0 is a pixel in the upper half).
  auto labels = io::ReadImage((out / "parts.exr").string());
  ASSERT_TRUE(labels) << labels.error().message;
  ASSERT_EQ(labels->channels, 1);
  const int w = labels->width, h = labels->height;
  std::vector<long long> count(3, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float v = labels->pixel(x, y)[0];
      if (v == 0) continue;
      const int want = x < w / 2 ? 1 : y < h / 2 ? 2 : 3;
      EXPECT_EQ(v, float(want)) << x << "," << y;
      ++count[int(v) - 1];
    }
  // Every glass pixel is in one part: the counts add up.
  long long sum = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(j["parts"][k]["name"], names[k]);
    EXPECT_EQ(j["parts"][k]["pixels"], count[k]) << k;
    EXPECT_GT(count[k], 100) << k;
    sum += count[k];
  }
  EXPECT_EQ(sum, j["glass_pixels"].get<long long>());
  // Per model and part: the mean and p95 of the model's angle map over the part's pixels (where
  // an angle was taken, > 0).
  ASSERT_EQ(j["models"].size(), 2u);
  for (const ordered& row : j["models"]) {
    const std::string model = row["model"];
    SCOPED_TRACE(model);
    ASSERT_EQ(row["parts"].size(), 3u);
    auto angle = io::ReadImage((out / (model + "_angle.exr")).string());
    ASSERT_TRUE(angle) << angle.error().message;
    for (std::size_t k = 0; k < 3; ++k) {
      const ordered& p = row["parts"][k];
      EXPECT_EQ(Keys(p), (std::vector<std::string>{"name", "pixels", "angle_mean_deg",
                                                   "angle_p95_deg", "psnr_db"}));
      EXPECT_EQ(p["name"], names[k]);
      EXPECT_EQ(p["pixels"], count[k]);
      std::vector<double> a;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          if (labels->pixel(x, y)[0] == float(k + 1) && angle->pixel(x, y)[0] > 0)
            a.push_back(angle->pixel(x, y)[0]);
      ASSERT_GT(a.size(), count[k] * 9 / 10);
      double mean = 0;
      for (double v : a) mean += v / double(a.size());
      std::sort(a.begin(), a.end());
      const double p95 = a[std::size_t(std::ceil(0.95 * double(a.size()))) - 1];
      EXPECT_NEAR(p["angle_mean_deg"].get<double>(), mean, 1e-5 * std::max(1.0, mean)) << k;
      EXPECT_NEAR(p["angle_p95_deg"].get<double>(), p95, 1e-5 * std::max(1.0, p95)) << k;
      EXPECT_GT(p["psnr_db"].get<double>(), 0) << k;
    }
    // No refraction is far off on every part, exact refraction much less so (the rims aside).
    for (std::size_t k = 0; k < 3; ++k) {
      const double a = row["parts"][k]["angle_mean_deg"];
      if (model == "none") {
        EXPECT_GT(a, 5.0) << k;
      } else {
        EXPECT_LT(a, 0.5 * j["models"][0]["parts"][k]["angle_mean_deg"].get<double>()) << k;
      }
    }
  }
  // The CSV's columns per part, the table's line per part.
  const std::string header = FirstLine(test::ReadFile(out / "report.csv"));
  EXPECT_NE(header.find(",part_left_ball_pixels,part_left_ball_angle_mean_deg,"
                        "part_left_ball_angle_p95_deg,part_left_ball_psnr_db,part_upper_pixels,"),
            std::string::npos)
      << header;
  EXPECT_NE(header.find("part_lower_psnr_db,nan_count,"), std::string::npos) << header;
  EXPECT_NE(r.err.find("part upper, over its " + std::to_string(count[1]) + " glass pixels"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("parts: 0 of the " + std::to_string(sum)), std::string::npos) << r.err;

  // Without the command line's part, the lower half is in no part.
  const auto o = RunLensmap("compare " + Q(dir / "parts.json") +
                            " --models none --runs 1 --json --quiet -o " + Q(dir / "o2"));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const json jo = json::parse(o.out);
  ASSERT_EQ(jo["parts"].size(), 2u);
  EXPECT_EQ(jo["parts"][1]["pixels"], count[1]);
  // Bad parts on the command line: a usage error, nothing written.
  for (const std::string bad :
       {"--part lower=0,0,0,1,1", "--part =0,0,0,1,1,1", "--part upper=0,0,0,1,1,1",
        "--part a=0,2,0,1,1,1", "--part a,b=0,0,0,1,1,1"}) {
    const auto b = RunLensmap("compare " + Q(dir / "parts.json") + " --runs 1 " + bad + " -o " +
                              Q(dir / "bad"));
    EXPECT_EQ(b.exit_code, 2) << bad << ": " << b.err;
    EXPECT_NE(b.err.find("part"), std::string::npos) << bad << ": " << b.err;
    EXPECT_FALSE(fs::exists(dir / "bad")) << bad;
  }
}

}  // namespace
}  // namespace lensmap

namespace lensmap {
namespace {

// Issue 28: the report names each fitted object's estimator and, where its world-space mesh is
// a sphere or an ellipsoid, the curvature's error against it (glass.json's icosphere.obj ball
// fits its radius; compare_fit_mesh's flattened icosphere is an ellipsoid).
TEST(CliCompare, ReportsTheFittedCurvatureAndItsError) {
  test::TempDir dir;
  const auto r = test::RunLensmap(
      "compare " + test::Q(std::filesystem::path(LENSMAP_SOURCE_DIR) / "data/scenes/glass.json") +
      " --models paraxial --runs 1 --size 80x60 --no-cache --json --quiet -o " +
      test::Q(dir / "g"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("curvature")) << r.out;
  ASSERT_EQ(j["curvature"].size(), 1u);
  const nlohmann::json& c = j["curvature"][0];
  EXPECT_EQ(c["object"], "mesh");
  EXPECT_EQ(c["estimator"], "auto");
  EXPECT_EQ(c["from_positions"], 42);
  EXPECT_EQ(c["reference"]["kind"], "sphere");
  EXPECT_LT(c["reference"]["max_H"].get<double>(), 1e-9);

  const auto f = test::RunLensmap(
      "compare " +
      test::Q(std::filesystem::path(LENSMAP_SOURCE_DIR) / "data/scenes/compare_fit_mesh.json") +
      " --models paraxial --runs 1 --size 80x60 --no-cache --json --quiet -o " +
      test::Q(dir / "f"));
  ASSERT_EQ(f.exit_code, 0) << f.err;
  const nlohmann::json k = nlohmann::json::parse(f.out);
  EXPECT_EQ(k["curvature"][0]["reference"]["kind"], "ellipsoid");
  EXPECT_GT(k["curvature"][0]["reference"]["median_H"].get<double>(), 0.0);
}

}  // namespace
}  // namespace lensmap
