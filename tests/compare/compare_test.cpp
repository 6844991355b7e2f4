// lensmap compare's library: metrics against hand-computed values, the report's text formats.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "compare/legend.h"
#include "compare/metrics.h"
#include "compare/report.h"
#include "compare/run.h"

namespace lensmap::compare {
namespace {

TEST(CompareMetrics, ImageErrorOverMask) {
  // Three RGBA pixels; the third is outside the mask (its huge error and value do not count).
  const std::vector<float> ref = {1, 1, 1, 1, 2, 2, 2, 1, 10, 10, 10, 1};
  const std::vector<float> test = {1, 2, 1, 1, 2, 2, 0, 1, 0, 0, 0, 1};
  const std::vector<std::uint8_t> mask = {1, 1, 0};
  const ImageError e = ComputeImageError(test, 4, ref, 4, mask);
  EXPECT_EQ(e.pixels, 2);
  // Differences 0, 1, 0 and 0, 0, -2: squared sum 5 over 6 values, absolute sum 3.
  EXPECT_DOUBLE_EQ(e.rmse, std::sqrt(5.0 / 6.0));
  EXPECT_DOUBLE_EQ(e.mae, 0.5);
  EXPECT_DOUBLE_EQ(e.peak, 2.0);
  EXPECT_NEAR(e.psnr_db, 20 * std::log10(2.0 / std::sqrt(5.0 / 6.0)), 1e-12);
  // Channel counts may differ (RGB test against RGBA reference).
  const std::vector<float> rgb = {1, 2, 1, 2, 2, 0, 0, 0, 0};
  EXPECT_DOUBLE_EQ(ComputeImageError(rgb, 3, ref, 4, mask).rmse, e.rmse);
  // Identical: infinite PSNR; no pixel: all zero.
  EXPECT_TRUE(std::isinf(ComputeImageError(ref, 4, ref, 4, mask).psnr_db));
  const std::vector<std::uint8_t> none = {0, 0, 0};
  EXPECT_EQ(ComputeImageError(test, 4, ref, 4, none).pixels, 0);
  EXPECT_EQ(ComputeImageError(test, 4, ref, 4, none).psnr_db, 0);
  // A NaN in the test image counts as 0 (never poisons the statistics).
  std::vector<float> bad = ref;
  bad[0] = std::numeric_limits<float>::quiet_NaN();
  const ImageError eb = ComputeImageError(bad, 4, ref, 4, mask);
  EXPECT_DOUBLE_EQ(eb.rmse, std::sqrt(1.0 / 6.0));
  EXPECT_EQ(CountNonFinite(bad), 1);
  bad[5] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(CountNonFinite(bad), 2);
}

TEST(CompareMetrics, Angles) {
  EXPECT_NEAR(AngleDeg({1, 0, 0}, {0, 1, 0}), 90, 1e-12);
  EXPECT_NEAR(AngleDeg({1, 0, 0}, {1, 1, 0}), 45, 1e-12);
  EXPECT_NEAR(AngleDeg({1, 0, 0}, {-2, 0, 0}), 180, 1e-12);
  EXPECT_EQ(AngleDeg({0, 0, 1}, {0, 0, 3}), 0);
  // A tiny angle stays accurate (acos would lose it).
  EXPECT_NEAR(AngleDeg({1, 0, 0}, {1, 1e-9, 0}), 1e-9 * 180 / M_PI, 1e-20);

  const std::vector<glm::vec3> test = {{1, 0, 0}, {1, 0, 0}, {0, 0, 0}, {0, 0, 1}};
  const std::vector<glm::vec3> ref = {{0, 1, 0}, {1, 1, 0}, {1, 0, 0}, {0, 0, 0}};
  std::vector<float> map;
  std::vector<std::uint8_t> valid;
  const Stats s = AngleErrors(test, ref, &map, &valid);
  EXPECT_EQ(s.count, 2);
  EXPECT_NEAR(s.mean, 67.5, 1e-9);
  EXPECT_NEAR(s.max, 90, 1e-9);
  EXPECT_NEAR(s.p95, 90, 1e-9);  // ceil(0.95 * 2) = 2: the larger
  ASSERT_EQ(map.size(), 4u);
  EXPECT_NEAR(map[0], 90, 1e-4);
  EXPECT_NEAR(map[1], 45, 1e-4);
  EXPECT_EQ(map[2], 0);
  EXPECT_EQ(map[3], 0);
  EXPECT_EQ(valid, (std::vector<std::uint8_t>{1, 1, 0, 0}));
}

TEST(CompareMetrics, NearestRankPercentileAndStats) {
  std::vector<double> v;
  for (int i = 20; i >= 1; --i) v.push_back(i);  // unsorted on purpose
  EXPECT_EQ(NearestRankPercentile(v, 95), 19);   // ceil(19) = 19
  EXPECT_EQ(NearestRankPercentile(v, 100), 20);
  EXPECT_EQ(NearestRankPercentile(v, 50), 10);
  std::vector<double> ten;
  for (int i = 1; i <= 10; ++i) ten.push_back(i);
  EXPECT_EQ(NearestRankPercentile(ten, 95), 10);  // ceil(9.5) = 10
  std::vector<double> hundred;
  for (int i = 1; i <= 100; ++i) hundred.push_back(i);
  EXPECT_EQ(NearestRankPercentile(hundred, 95), 95);
  EXPECT_EQ(NearestRankPercentile({7}, 95), 7);
  EXPECT_EQ(NearestRankPercentile({}, 95), 0);
  const Stats s = ComputeStats(ten);
  EXPECT_EQ(s.count, 10);
  EXPECT_DOUBLE_EQ(s.mean, 5.5);
  EXPECT_EQ(s.p95, 10);
  EXPECT_EQ(s.max, 10);
  EXPECT_EQ(ComputeStats({}).count, 0);
  EXPECT_EQ(Median({3, 1, 2}), 2);
  EXPECT_EQ(Median({4, 1, 2, 3}), 2.5);
  EXPECT_EQ(Median({}), 0);
}

TEST(CompareMetrics, ParetoFront) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<CostError> pts = {{1, 10}, {2, 5}, {3, 7}, {4, 1}, {2, 5}, {5, 1}, {nan, 0}};
  // (3, 7) is dominated by (2, 5); (5, 1) by (4, 1); the second (2, 5) repeats the first; the
  // NaN point is never on the front.
  EXPECT_EQ(ParetoFront(pts), (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(ParetoFront(std::vector<CostError>{}), std::vector<int>{});
  // Same time, smaller error wins regardless of order.
  EXPECT_EQ(ParetoFront(std::vector<CostError>{{1, 3}, {1, 2}}), std::vector<int>{1});
}

TEST(CompareMetrics, RampAndSrgb) {
  const glm::vec3 lo = RampSrgb(0), hi = RampSrgb(1), over = RampSrgb(7);
  EXPECT_NEAR(lo.r, 68 / 255.0, 1e-6);
  EXPECT_NEAR(hi.g, 231 / 255.0, 1e-6);
  EXPECT_EQ(hi, over);
  // Lightness rises monotonically along the ramp (a perceptual ramp).
  double last = -1;
  for (int k = 0; k <= 32; ++k) {
    const glm::vec3 c = RampSrgb(k / 32.0);
    const double y =
        0.2126 * SrgbToLinear(c.r) + 0.7152 * SrgbToLinear(c.g) + 0.0722 * SrgbToLinear(c.b);
    EXPECT_GT(y, last);
    last = y;
  }
  EXPECT_NEAR(SrgbToLinear(1), 1, 1e-6);
  EXPECT_NEAR(SrgbToLinear(0.5f), 0.214, 1e-3);
  EXPECT_EQ(NiceCeil(0.7), 1);
  EXPECT_EQ(NiceCeil(1.3), 2);
  EXPECT_EQ(NiceCeil(3), 5);
  EXPECT_NEAR(NiceCeil(0.031), 0.05, 1e-15);
  EXPECT_EQ(NiceCeil(0), 0);
}

Report SampleReport() {
  Report r;
  r.scene = "s<&>.json";
  r.width = 4;
  r.height = 3;
  r.spp = 1;
  r.runs = 1;
  r.reference_seconds = 0.5;
  r.mirror_seconds = 0.01;
  r.heatmap_scale_deg = 2;
  const char* names[] = {"none", "thin", "exact"};
  const double secs[] = {0.01, 0.02, 0.04}, err[] = {10, 1, 0};
  for (int i = 0; i < 3; ++i) {
    ModelRow m;
    m.model = names[i];
    m.seconds_median = m.seconds_min = m.seconds_max = secs[i];
    m.angle_mean_deg = err[i];
    m.psnr_db = i == 2 ? std::numeric_limits<double>::infinity() : 20;
    m.fallbacks = {{"tir", i}, {"miss", 0}};
    r.models.push_back(m);
  }
  return r;
}

TEST(CompareReport, JsonCsvAndTable) {
  const Report r = SampleReport();
  const auto j = nlohmann::json::parse(ReportJson(r));
  EXPECT_EQ(j["scene"], "s<&>.json");
  EXPECT_EQ(j["reference"]["model"], "raytrace");
  EXPECT_EQ(j["mirror_seconds"], 0.01);
  ASSERT_EQ(j["models"].size(), 3u);
  for (const char* f :
       {"model", "seconds_median", "seconds_min", "seconds_max", "speedup_vs_reference",
        "cost_vs_mirror", "rmse", "psnr_db", "mae", "angle_mean_deg", "angle_p95_deg",
        "angle_max_deg", "angle_pixels", "domain_angle_mean_deg", "domain_angle_p95_deg",
        "domain_pixels", "nan_count", "fallbacks", "lens_paths"})
    EXPECT_TRUE(j["models"][0].contains(f)) << f;
  EXPECT_TRUE(j["models"][2]["psnr_db"].is_null());  // +infinity
  EXPECT_EQ(j["models"][1]["fallbacks"]["tir"], 1);
  const std::string csv = ReportCsv(r);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);
  EXPECT_EQ(csv.rfind("model,seconds_median,", 0), 0u);
  EXPECT_NE(csv.find("\nexact,"), std::string::npos);
  EXPECT_NE(csv.find(",inf,"), std::string::npos);
  EXPECT_NE(csv.find("tir=2"), std::string::npos);
  const std::string table = FormatTable(r);
  EXPECT_NE(table.find("thin"), std::string::npos);
  EXPECT_NE(table.find("tir=1"), std::string::npos);
}

TEST(CompareParts, CheckAndAssign) {
  const std::vector<Part> parts = {{"ball", {-9, -9, -9}, {9, 9, 9}, {1}},
                                   {"low", {-1, -1, -1}, {1, 0, 1}, {}},
                                   {"all", {-1, -1, -1}, {1, 1, 1}, {}}};
  EXPECT_TRUE(CheckParts(parts));
  EXPECT_TRUE(CheckParts({}));
  auto error = [](std::vector<Part> p) {
    const Status st = CheckParts(p);
    return st ? std::string() : st.error().message;
  };
  EXPECT_EQ(error({{"", {0, 0, 0}, {1, 1, 1}, {}}}), "part 1: an empty name");
  EXPECT_EQ(error({{"a b", {0, 0, 0}, {1, 1, 1}, {}}}),
            "part \"a b\": a name holds letters, digits, '_' and '-' only");
  EXPECT_EQ(error({parts[1], parts[1]}), "part \"low\": named twice");
  EXPECT_EQ(error({{"a", {0, 0, 2}, {1, 1, 1}, {}}}), "part \"a\": min.z exceeds max.z");
  EXPECT_EQ(error({{"a", {0, 0, 0}, {1, NAN, 1}, {}}}),
            "part \"a\": the box's corners must be finite");
  // The first part holding the hit, faces included; object 1 is always "ball"; not glass, or
  // no hit: none.
  const std::vector<glm::vec3> hits = {{0, -0.5f, 0}, {0, 0, 0}, {0, 1, 1}, {0, 0.5f, 0},
                                       {5, 5, 5},     {5, 5, 5}, {0, 0, 0}, {0, 0, 0}};
  const std::vector<int> objects = {0, 0, 0, 0, 0, 1, -1, 0};
  const std::vector<std::uint8_t> glass = {1, 1, 1, 1, 1, 1, 1, 0};
  EXPECT_EQ(AssignParts(parts, hits, objects, glass),
            (std::vector<int>{1, 1, 2, 2, -1, 0, -1, -1}));
  EXPECT_EQ(AssignParts({}, hits, objects, glass), std::vector<int>(8, -1));
}

TEST(CompareReport, NearFieldColumns) {
  Report r = SampleReport();
  // Without probes: no near-field field anywhere.
  EXPECT_EQ(ReportJson(r).find("near_field"), std::string::npos);
  EXPECT_EQ(ReportCsv(r).find("mirror_psnr_db"), std::string::npos);
  EXPECT_EQ(FormatTable(r).find("mirr PSNR"), std::string::npos);
  // With probes: each row twice, off then on.
  r.near_field = true;
  r.probes = {{"ball", 64, {0, 0.5, 0}}};
  r.bake_seconds = 0.25;
  r.bake_model = "paraxial";
  r.mirror_pixels = 7;
  r.mirror_peak = 3;
  std::vector<ModelRow> rows;
  for (const ModelRow& m : r.models)
    for (const bool nf : {false, true}) {
      ModelRow row = m;
      row.near_field = nf;
      row.mirror_psnr_db = nf ? 40 : 20;
      row.probe_lookups = nf ? 12 : 0;
      rows.push_back(row);
    }
  r.models = rows;
  EXPECT_EQ(RowLabel(r.models[0]), "none");
  EXPECT_EQ(RowLabel(r.models[1]), "none+nf");
  EXPECT_EQ(RowFileStem(r.models[1]), "none_nf");
  const auto j = nlohmann::json::parse(ReportJson(r));
  EXPECT_EQ(j["mirror_pixels"], 7);
  EXPECT_EQ(j["mirror_psnr_peak"], 3);
  EXPECT_EQ(j["near_field"]["probes"][0]["object"], "ball");
  EXPECT_EQ(j["near_field"]["probes"][0]["probe"][1], 0.5);
  EXPECT_EQ(j["near_field"]["bake_seconds"], 0.25);
  ASSERT_EQ(j["models"].size(), 6u);
  EXPECT_EQ(j["models"][3]["near_field"], true);
  EXPECT_EQ(j["models"][3]["mirror_psnr_db"], 40);
  EXPECT_EQ(j["models"][3]["probe_lookups"], 12);
  // Every CSV line has the header's columns.
  std::istringstream csv(ReportCsv(r));
  std::string line;
  std::getline(csv, line);
  const auto columns = std::count(line.begin(), line.end(), ',');
  EXPECT_EQ(line.rfind("model,near_field,seconds_median,", 0), 0u);
  int lines = 0;
  while (std::getline(csv, line)) {
    ++lines;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), columns) << line;
  }
  EXPECT_EQ(lines, 6);
  EXPECT_NE(ReportCsv(r).find("\nthin,true,"), std::string::npos);
  const std::string table = FormatTable(r);
  EXPECT_NE(table.find("exact+nf"), std::string::npos);
  EXPECT_NE(table.find("mirr PSNR"), std::string::npos);
  EXPECT_NE(table.find("over 7 mirror pixels"), std::string::npos);
  // The plot labels name the near-field points.
  EXPECT_NE(PlotSvg(r).find(">thin+nf<"), std::string::npos);
}

TEST(CompareReport, PixelGroupColumns) {
  Report r = SampleReport();
  r.groups[int(PixelGroup::second_specular)] = {9, 2.5};
  r.models[1].groups[int(PixelGroup::second_specular)] = {0.5, 17.25, 0.25, 3.5, 7};
  // Without probes: no group field, whatever its pixels.
  EXPECT_EQ(ReportJson(r).find("second_specular"), std::string::npos);
  EXPECT_EQ(ReportCsv(r).find("second_specular"), std::string::npos);
  EXPECT_EQ(FormatTable(r).find("second_specular"), std::string::npos);
  // With probes: the groups with pixels only (glass_behind_glass has none here).
  r.near_field = true;
  const auto j = nlohmann::ordered_json::parse(ReportJson(r));
  EXPECT_EQ(j["second_specular_pixels"], 9);
  EXPECT_EQ(j["second_specular_psnr_peak"], 2.5);
  EXPECT_FALSE(j.contains("glass_behind_glass_pixels"));
  const auto& row = j["models"][1];
  EXPECT_EQ(row["second_specular_rmse"], 0.5);
  EXPECT_EQ(row["second_specular_psnr_db"], 17.25);
  EXPECT_EQ(row["second_specular_mae"], 0.25);
  EXPECT_EQ(row["second_specular_angle_mean_deg"], 3.5);
  EXPECT_EQ(row["second_specular_angle_p95_deg"], 7);
  EXPECT_FALSE(row.contains("glass_behind_glass_psnr_db"));
  // The CSV's header is the JSON row's keys, in order.
  std::string keys;
  for (auto it = row.begin(); it != row.end(); ++it) keys += (keys.empty() ? "" : ",") + it.key();
  const std::string csv = ReportCsv(r);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), keys);
  EXPECT_NE(csv.find(",0.5,17.25,0.25,3.5,7,"), std::string::npos) << csv;
  EXPECT_NE(FormatTable(r).find("second_specular, over the 9 pixels"), std::string::npos);
  EXPECT_NE(FormatTable(r).find(" thin 17.25/3.500 "), std::string::npos);
  EXPECT_STREQ(ToString(PixelGroup::glass_behind_glass), "glass_behind_glass");
}

int Count(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

TEST(CompareReport, PlotSvg) {
  const std::string svg = PlotSvg(SampleReport());
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(Count(svg, "<circle"), 3);
  EXPECT_EQ(Count(svg, "<polyline"), 1);
  EXPECT_NE(svg.find("class=\"reference\""), std::string::npos);
  EXPECT_NE(svg.find("s&lt;&amp;&gt;.json"), std::string::npos);
  EXPECT_EQ(svg.find("s<&>"), std::string::npos);
  // Every model on the front here (faster ones are worse): three points in the polyline.
  const auto p = svg.find("points=\"");
  const std::string pts = svg.substr(p + 8, svg.find('"', p + 8) - p - 8);
  EXPECT_EQ(Count(pts, ","), 3);
  EXPECT_NE(svg.find(">0.01<"), std::string::npos);  // a time tick label
  EXPECT_NE(svg.find(">10<"), std::string::npos);    // an error tick label
}

TEST(CompareReport, PlotSvgHasALegendForItsMarkersAndNoHeatMapBar) {
  const std::string svg = PlotSvg(SampleReport());
  // The legend says what filled and hollow points are.
  const auto legend = svg.find("<g class=\"legend\">");
  ASSERT_NE(legend, std::string::npos) << svg;
  const std::string g = svg.substr(legend, svg.find("</g>", legend) - legend);
  EXPECT_NE(g.find(">filled: on the<"), std::string::npos) << g;
  EXPECT_NE(g.find(">Pareto front: no<"), std::string::npos) << g;
  EXPECT_NE(g.find(">hollow: another<"), std::string::npos) << g;
  EXPECT_NE(g.find("fill=\"white\""), std::string::npos) << g;    // a hollow marker
  EXPECT_NE(g.find("fill=\"#1f77b4\""), std::string::npos) << g;  // a filled one
  EXPECT_EQ(Count(svg, "<circle"), 3);                            // still one per model
  // No heat-map colour bar: nothing of the heat maps in the plot.
  EXPECT_EQ(svg.find("linearGradient"), std::string::npos);
  EXPECT_EQ(svg.find("heat map"), std::string::npos);
}

TEST(CompareReport, EachHeatMapHasItsOwnScale) {
  // The p95 angle rounded up to 1, 2 or 5 x 10^k: small errors get a small scale.
  ModelRow paraxial, plate, exact;
  paraxial.angle_p95_deg = 0.83;
  plate.angle_p95_deg = 14.0;
  exact.angle_p95_deg = 0;
  EXPECT_EQ(HeatmapScale(paraxial), 1.0);
  EXPECT_EQ(HeatmapScale(plate), 20.0);
  EXPECT_EQ(HeatmapScale(exact), 1e-4);  // never 0
}

TEST(CompareReport, BoxesIntersect) {
  const PlotBox a{0, 0, 10, 10};
  EXPECT_TRUE(BoxesIntersect(a, {9, 9, 5, 5}));
  EXPECT_TRUE(BoxesIntersect(a, {2, 2, 1, 1}));    // inside
  EXPECT_FALSE(BoxesIntersect(a, {10, 0, 5, 5}));  // touching
  EXPECT_FALSE(BoxesIntersect(a, {0, 11, 5, 5}));
}

// The labels in `svg` at the positions PlotLabels gives, and no two boxes (nor a box and a
// marker) intersecting.
void ExpectLabelsApart(const Report& r, const std::string& svg) {
  const std::vector<PlotLabel> labels = PlotLabels(r);
  ASSERT_EQ(labels.size(), r.models.size());
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const PlotLabel& a = labels[i];
    EXPECT_EQ(a.text, r.models[a.model].model);
    EXPECT_GT(a.box.width, 6.0 * a.text.size());
    EXPECT_GE(a.box.x, 0);
    EXPECT_GE(a.box.y, 0);
    EXPECT_LE(a.box.x + a.box.width, 720);
    EXPECT_LE(a.box.y + a.box.height, 480);
    for (std::size_t j = 0; j < labels.size(); ++j) {
      const PlotLabel& b = labels[j];
      if (j > i) {
        EXPECT_FALSE(BoxesIntersect(a.box, b.box)) << a.text << " and " << b.text;
      }
      EXPECT_FALSE(BoxesIntersect(a.box, {b.point_x - 6, b.point_y - 6, 12, 12}))
          << a.text << " over the point of " << b.text;
    }
    // Nor over the legend, right of the frame.
    EXPECT_FALSE(BoxesIntersect(a.box, {582, 46, 136, 168})) << a.text << " over the legend";
    // Drawn where placed: <text class="label" x=".." y="..">name</text>, y the baseline.
    const auto end = svg.find(">" + a.text + "</text>");
    ASSERT_NE(end, std::string::npos) << a.text;
    const auto start = svg.rfind("<text class=\"label\" x=\"", end);
    ASSERT_NE(start, std::string::npos) << a.text;
    double x = 0, y = 0;
    const char* format = "<text class=\"label\" x=\"%lf\" y=\"%lf\"";
    ASSERT_EQ(std::sscanf(svg.c_str() + start, format, &x, &y), 2);
    EXPECT_NEAR(x, a.box.x, 0.01) << a.text;
    EXPECT_GT(y, a.box.y);
    EXPECT_LT(y, a.box.y + a.box.height);
    if (a.leader) {
      EXPECT_NE(svg.find("class=\"leader\""), std::string::npos);
    }
  }
}

TEST(CompareReport, PlotLabelsNeverOverlap) {
  // Every model at nearly the same point, at the bottom of the plot (errors of 10 degrees
  // start the decade), next to the reference's line.
  Report r = SampleReport();
  r.models.clear();
  r.reference_seconds = 0.0501;
  const char* names[] = {"none", "plate", "thin", "paraxial", "exact", "mirror"};
  for (int i = 0; i < 6; ++i) {
    ModelRow m;
    m.model = names[i];
    m.seconds_median = 0.05 * (1 + 1e-4 * i);
    m.angle_mean_deg = 10 * (1 + 1e-4 * (i % 3));
    r.models.push_back(m);
  }
  const std::string svg = PlotSvg(r);
  ExpectLabelsApart(r, svg);
  // With room in the frame, every label is inside it.
  for (const PlotLabel& l : PlotLabels(r)) {
    EXPECT_GE(l.box.x, 80) << l.text;
    EXPECT_GE(l.box.y, 40) << l.text;
    EXPECT_LE(l.box.x + l.box.width, 720 - 150) << l.text;
    EXPECT_LE(l.box.y + l.box.height, 480 - 60) << l.text;
  }
  EXPECT_EQ(Count(svg, "<circle"), 6);

  // Many long names in one spot and at the frame's corners (the range is a decade each way).
  r.models.clear();
  for (int i = 0; i < 16; ++i) {
    ModelRow m;
    m.model = "model_number_" + std::to_string(i);
    const int corner = i % 4;
    const bool cluster = i >= 4;
    m.seconds_median = cluster ? 0.03 : (corner & 1 ? 0.1 : 0.01);
    m.angle_mean_deg = cluster ? 3 + 1e-6 * i : (corner & 2 ? 10 : 1);
    r.models.push_back(m);
  }
  ExpectLabelsApart(r, PlotSvg(r));
}

}  // namespace
}  // namespace lensmap::compare

namespace lensmap::compare {
namespace {

TEST(CompareLegend, GlyphsAndTextWidth) {
  EXPECT_EQ(TextWidth("0"), 5);
  EXPECT_EQ(TextWidth("0.25deg"), 5 * 6 - 1);  // 0 . 2 5 and the degree sign
  EXPECT_EQ(TextWidth("1e-05deg"), 6 * 6 - 1);
  EXPECT_EQ(TextWidth("x"), 0);  // no glyph
  RgbCanvas c;
  c.width = 12;
  c.height = 9;
  c.pixels.assign(12 * 9, glm::vec3(0));
  EXPECT_FALSE(DrawText(c, 0, 0, "0x", glm::vec3(1)));
  for (const glm::vec3& p : c.pixels) EXPECT_EQ(p, glm::vec3(0));  // nothing drawn
  // "1": the flag and the stem's top (3), the stem (4) and the 3-pixel base: 10 pixels.
  ASSERT_TRUE(DrawText(c, 1, 1, "1", glm::vec3(1)));
  int lit = 0;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x)
      if (c.at(x, y) == glm::vec3(1)) {
        ++lit;
        EXPECT_TRUE(x >= 1 && x < 6 && y >= 1 && y < 8) << x << "," << y;
      }
  EXPECT_EQ(lit, 1 + 2 + 1 + 1 + 1 + 1 + 3);
  EXPECT_EQ(c.at(3, 7), glm::vec3(1));  // the base's middle
  // Clipped at the canvas's border, no out-of-range writes.
  EXPECT_TRUE(DrawText(c, 9, 5, "88", glm::vec3(0.5f)));
}

TEST(CompareLegend, BandHoldsTheRampTicksAndLabels) {
  RgbCanvas img;
  img.width = 160;
  img.height = 20;
  img.pixels.assign(160 * 20, glm::vec3(0.3f, 0.2f, 0.1f));
  const RgbCanvas out = WithLegend(img, 0.5);
  ASSERT_EQ(out.width, 160);
  ASSERT_EQ(out.height, 20 + kLegendHeight);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 160; ++x) ASSERT_EQ(out.at(x, y), img.at(x, y));
  // The ramp: RampSrgb(0) at the left margin, RampSrgb(1) at the right, monotone between.
  const int row = 20 + 7, x0 = 3, x1 = 156;
  EXPECT_EQ(out.at(x0, row), RampSrgb(0));
  EXPECT_EQ(out.at(x1, row), RampSrgb(1));
  EXPECT_EQ(out.at((x0 + x1) / 2, row), RampSrgb(double((x0 + x1) / 2 - x0) / (x1 - x0)));
  // Labels: ink in the text rows at the left ("0"), the middle ("0.25deg") and the right
  // ("0.5deg"), and nowhere else.
  auto ink_in = [&](int xa, int xb) {
    int n = 0;
    for (int y = 20 + 18; y < 20 + 25; ++y)
      for (int x = xa; x < xb; ++x) n += out.at(x, y) == glm::vec3(0.9f) ? 1 : 0;
    return n;
  };
  EXPECT_GT(ink_in(x0, x0 + 5), 5);
  const int wh = TextWidth("0.25deg"), wf = TextWidth("0.5deg");
  EXPECT_GT(ink_in(79 - wh / 2, 79 - wh / 2 + wh), 10);
  EXPECT_GT(ink_in(x1 + 1 - wf, x1 + 1), 10);
  EXPECT_EQ(ink_in(x0 + 6, 79 - wh / 2) + ink_in(79 - wh / 2 + wh, x1 + 1 - wf), 0);
  // Narrow images keep the ramp and drop what does not fit.
  img.width = 24;
  img.pixels.assign(24 * 20, glm::vec3(0));
  const RgbCanvas narrow = WithLegend(img, 0.125);
  EXPECT_EQ(narrow.at(3, row), RampSrgb(0));
  int ink = 0;
  for (int y = 20 + 18; y < 20 + 25; ++y)
    for (int x = 0; x < 24; ++x) ink += narrow.at(x, y) == glm::vec3(0.9f) ? 1 : 0;
  EXPECT_EQ(ink, 0);
  // One-pixel images do not crash.
  img.width = 1;
  img.height = 1;
  img.pixels.assign(1, glm::vec3(0));
  EXPECT_EQ(WithLegend(img, 1).height, 1 + kLegendHeight);
}

}  // namespace
}  // namespace lensmap::compare
