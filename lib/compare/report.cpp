#include "compare/report.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <sstream>

#include "compare/metrics.h"

namespace lensmap::compare {
namespace {

using nlohmann::ordered_json;

ordered_json Number(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string CsvNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return Fmt("%.9g", v);
}

std::string XmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Log-scale ticks covering [lo, hi]: decades, and 2 and 5 times them when fewer than 3
// decades are in range.
std::vector<double> LogTicks(double lo, double hi) {
  std::vector<double> t;
  const int a = int(std::floor(std::log10(lo))), b = int(std::ceil(std::log10(hi)));
  const bool fine = b - a < 3;
  for (int e = a; e <= b; ++e)
    for (double m : {1.0, 2.0, 5.0}) {
      if (m != 1.0 && !fine) continue;
      const double v = m * std::pow(10.0, e);
      if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) t.push_back(v);
    }
  return t;
}

std::string TickLabel(double v) {
  std::string s = Fmt("%g", v);
  return s;
}

// The non-zero counts of `counts` as "name=count", joined by `sep`.
std::string CountSummary(const std::vector<std::pair<std::string, long long>>& counts,
                         const char* sep) {
  std::string s;
  for (const auto& [name, n] : counts) {
    if (n == 0) continue;
    if (!s.empty()) s += sep;
    s += name + "=" + std::to_string(n);
  }
  return s;
}

}  // namespace

const char* ToString(PixelGroup g) {
  switch (g) {
    case PixelGroup::second_specular:
      return "second_specular";
    case PixelGroup::glass_behind_glass:
      return "glass_behind_glass";
  }
  return "?";
}

namespace {

// The groups with pixels in the report, in PixelGroup order.
std::vector<PixelGroup> GroupsOf(const Report& r) {
  std::vector<PixelGroup> g;
  for (int k = 0; k < kPixelGroupCount; ++k)
    if (r.HasGroup(PixelGroup(k))) g.push_back(PixelGroup(k));
  return g;
}

// A group's row fields after "<group>_", in the order written.
constexpr const char* kGroupFields[] = {"rmse", "psnr_db", "mae", "angle_mean_deg",
                                        "angle_p95_deg"};

double GroupField(const GroupRow& g, int field) {
  const double v[] = {g.rmse, g.psnr_db, g.mae, g.angle_mean_deg, g.angle_p95_deg};
  return v[field];
}

// What a group's pixels are, for the table.
const char* GroupDescription(PixelGroup g) {
  switch (g) {
    case PixelGroup::second_specular:
      return "pixels whose reference path met a second glass or mirror object (or one again)";
    case PixelGroup::glass_behind_glass:
      return "pixels whose reference path crossed two glass objects";
  }
  return "?";
}

}  // namespace

std::string RowLabel(const ModelRow& row) {
  return row.model + (row.near_field ? "+nf" : "");
}
std::string RowFileStem(const ModelRow& row) {
  return row.model + (row.near_field ? "_nf" : "");
}

double NiceCeil(double x) {
  if (!(x > 0) || !std::isfinite(x)) return 0;
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= x * (1 - 1e-12)) return m * p;
  return 10 * p;
}

double HeatmapScale(const ModelRow& row) {
  return std::max(NiceCeil(row.angle_p95_deg), 1e-4);
}

std::string ReportJson(const Report& r) {
  ordered_json j;
  j["scene"] = r.scene;
  j["width"] = r.width;
  j["height"] = r.height;
  j["spp"] = r.spp;
  j["runs"] = r.runs;
  j["threads"] = r.threads;
  j["reference"] = {{"model", r.reference_model},
                    {"seconds", Number(r.reference_seconds)},
                    {"build_seconds", Number(r.reference_build_seconds)},
                    {"mray_per_s", Number(r.reference_mray_per_s)},
                    {"rays", r.reference_rays},
                    {"max_depth", r.reference_max_depth},
                    {"depth_exceeded", r.reference_depth_exceeded}};
  j["glass_pixels"] = r.glass_pixels;
  if (r.near_field) {
    j["mirror_pixels"] = r.mirror_pixels;
    j["mirror_psnr_peak"] = Number(r.mirror_peak);
    for (const PixelGroup g : GroupsOf(r)) {
      j[std::string(ToString(g)) + "_pixels"] = r.groups[int(g)].pixels;
      j[std::string(ToString(g)) + "_psnr_peak"] = Number(r.groups[int(g)].peak);
    }
    ordered_json probes = ordered_json::array();
    for (const ProbeRow& p : r.probes)
      probes.push_back({{"object", p.object},
                        {"face_size", p.face_size},
                        {"probe", {p.center[0], p.center[1], p.center[2]}}});
    j["near_field"] = {
        {"probes", probes}, {"bake_seconds", Number(r.bake_seconds)}, {"bake_model", r.bake_model}};
  }
  if (r.series_pixels > 0) j["series_pixels"] = r.series_pixels;
  if (!r.parts.empty()) {
    ordered_json parts = ordered_json::array();
    for (const auto& [name, pixels] : r.parts)
      parts.push_back({{"name", name}, {"pixels", pixels}});
    j["parts"] = parts;
  }
  j["psnr_peak"] = Number(r.peak);
  j["mirror_seconds"] = Number(r.mirror_seconds);
  j["heatmap_scale_deg"] = Number(r.heatmap_scale_deg);
  ordered_json rows = ordered_json::array();
  for (const ModelRow& m : r.models) {
    ordered_json row;
    row["model"] = m.model;
    if (r.near_field) row["near_field"] = m.near_field;
    row["seconds_median"] = Number(m.seconds_median);
    row["seconds_min"] = Number(m.seconds_min);
    row["seconds_max"] = Number(m.seconds_max);
    row["speedup_vs_reference"] = Number(m.speedup_vs_reference);
    row["cost_vs_mirror"] = Number(m.cost_vs_mirror);
    row["rmse"] = Number(m.rmse);
    row["psnr_db"] = Number(m.psnr_db);
    row["mae"] = Number(m.mae);
    if (r.near_field) {
      row["mirror_rmse"] = Number(m.mirror_rmse);
      row["mirror_psnr_db"] = Number(m.mirror_psnr_db);
      row["mirror_mae"] = Number(m.mirror_mae);
    }
    row["angle_mean_deg"] = Number(m.angle_mean_deg);
    row["angle_p95_deg"] = Number(m.angle_p95_deg);
    row["angle_max_deg"] = Number(m.angle_max_deg);
    row["angle_pixels"] = m.angle_pixels;
    row["domain_angle_mean_deg"] = Number(m.domain_angle_mean_deg);
    row["domain_angle_p95_deg"] = Number(m.domain_angle_p95_deg);
    row["domain_pixels"] = m.domain_pixels;
    if (r.series_pixels > 0) {
      row["series_psnr_db"] = Number(m.series_psnr_db);
      row["series_angle_mean_deg"] = Number(m.series_angle_mean_deg);
      row["series_angle_p95_deg"] = Number(m.series_angle_p95_deg);
    }
    for (const PixelGroup g : GroupsOf(r))
      for (int f = 0; f < int(std::size(kGroupFields)); ++f)
        row[std::string(ToString(g)) + "_" + kGroupFields[f]] =
            Number(GroupField(m.groups[int(g)], f));
    if (!r.parts.empty()) {
      ordered_json parts = ordered_json::array();
      for (const PartRow& p : m.parts)
        parts.push_back({{"name", p.name},
                         {"pixels", p.pixels},
                         {"angle_mean_deg", Number(p.angle_mean_deg)},
                         {"angle_p95_deg", Number(p.angle_p95_deg)},
                         {"psnr_db", Number(p.psnr_db)}});
      row["parts"] = parts;
    }
    row["nan_count"] = m.nan_count;
    row["glass_samples"] = m.glass_samples;
    if (r.near_field) {
      row["probe_lookups"] = m.probe_lookups;
      row["probe_hits"] = m.probe_hits;
      row["probe_unconverged"] = m.probe_unconverged;
    }
    ordered_json fb = ordered_json::object();
    for (const auto& [name, n] : m.fallbacks) fb[name] = n;
    row["fallbacks"] = fb;
    ordered_json lp = ordered_json::object();
    for (const auto& [name, n] : m.lens_paths) lp[name] = n;
    row["lens_paths"] = lp;
    rows.push_back(row);
  }
  if (!r.curvature.empty()) {
    ordered_json cs = ordered_json::array();
    for (const builder::ObjectCurvature& c : r.curvature) {
      ordered_json ref = nullptr;
      if (!c.reference.empty())
        ref = {{"kind", c.reference},
               {"median_H", Number(c.error.median_H)},
               {"max_H", Number(c.error.max_H)}};
      cs.push_back({{"object", c.name},
                    {"estimator", c.estimator},
                    {"cached", c.cached},
                    {"from_normals", c.report.from_normals},
                    {"from_positions", c.report.from_positions},
                    {"bad_normals", c.report.bad_normals},
                    {"reference", ref}});
    }
    j["curvature"] = cs;
  }
  j["models"] = rows;
  return j.dump(2) + "\n";
}

std::string ReportCsv(const Report& r) {
  const bool nf = r.near_field;
  const bool series = r.series_pixels > 0;
  std::ostringstream s;
  s << "model," << (nf ? "near_field," : "")
    << "seconds_median,seconds_min,seconds_max,speedup_vs_reference,cost_vs_mirror,rmse,"
       "psnr_db,mae,"
    << (nf ? "mirror_rmse,mirror_psnr_db,mirror_mae," : "")
    << "angle_mean_deg,angle_p95_deg,angle_max_deg,angle_pixels,"
       "domain_angle_mean_deg,domain_angle_p95_deg,domain_pixels,"
    << (series ? "series_psnr_db,series_angle_mean_deg,series_angle_p95_deg," : "");
  const std::vector<PixelGroup> groups = GroupsOf(r);
  for (const PixelGroup g : groups)
    for (const char* f : kGroupFields) s << ToString(g) << '_' << f << ',';
  for (const auto& part : r.parts)
    for (const char* f : {"pixels", "angle_mean_deg", "angle_p95_deg", "psnr_db"})
      s << "part_" << part.first << '_' << f << ',';
  s << "nan_count,glass_samples," << (nf ? "probe_lookups,probe_hits,probe_unconverged," : "")
    << "fallbacks,lens_paths\n";
  for (const ModelRow& m : r.models) {
    s << m.model;
    if (nf) s << ',' << (m.near_field ? "true" : "false");
    for (double v : {m.seconds_median, m.seconds_min, m.seconds_max, m.speedup_vs_reference,
                     m.cost_vs_mirror, m.rmse, m.psnr_db, m.mae})
      s << ',' << CsvNumber(v);
    if (nf)
      for (double v : {m.mirror_rmse, m.mirror_psnr_db, m.mirror_mae}) s << ',' << CsvNumber(v);
    for (double v : {m.angle_mean_deg, m.angle_p95_deg, m.angle_max_deg}) s << ',' << CsvNumber(v);
    s << ',' << m.angle_pixels << ',' << CsvNumber(m.domain_angle_mean_deg) << ','
      << CsvNumber(m.domain_angle_p95_deg) << ',' << m.domain_pixels << ',';
    if (series)
      for (double v : {m.series_psnr_db, m.series_angle_mean_deg, m.series_angle_p95_deg})
        s << CsvNumber(v) << ',';
    for (const PixelGroup g : groups)
      for (int f = 0; f < int(std::size(kGroupFields)); ++f)
        s << CsvNumber(GroupField(m.groups[int(g)], f)) << ',';
    for (const PartRow& p : m.parts)
      s << p.pixels << ',' << CsvNumber(p.angle_mean_deg) << ',' << CsvNumber(p.angle_p95_deg)
        << ',' << CsvNumber(p.psnr_db) << ',';
    s << m.nan_count << ',' << m.glass_samples << ',';
    if (nf) s << m.probe_lookups << ',' << m.probe_hits << ',' << m.probe_unconverged << ',';
    s << CountSummary(m.fallbacks, ";") << ',' << CountSummary(m.lens_paths, ";") << '\n';
  }
  return s.str();
}

namespace {

constexpr double kW = 720, kH = 480, kLeft = 80, kRight = 150, kTop = 40, kBottom = 60;
constexpr double kPw = kW - kLeft - kRight, kPh = kH - kTop - kBottom;
constexpr double kMinError = 1e-4;
constexpr double kMarkerR = 5;
// Labels: 12-unit sans-serif text, its box from the baseline up by kAscent, kLabelH in all.
constexpr double kLabelH = 14, kAscent = 11;

bool TimeOk(double t) {
  return std::isfinite(t) && t > 0;
}

// The plot's axes (whole decades around the data) and every model's point.
struct PlotGeometry {
  double tlo = 1, thi = 10, elo = 1, ehi = 10;
  std::vector<CostError> pts;  // seconds NaN for a model without a time

  double X(double t) const {
    return kLeft + kPw * (std::log10(t) - std::log10(tlo)) / (std::log10(thi) - std::log10(tlo));
  }
  double Y(double e) const {
    e = std::isfinite(e) ? std::max(e, kMinError) : kMinError;
    return kTop +
           kPh * (1 - (std::log10(e) - std::log10(elo)) / (std::log10(ehi) - std::log10(elo)));
  }
};

PlotGeometry MakeGeometry(const Report& r) {
  PlotGeometry g;
  // Ranges: every model's time and the reference's; every model's error.
  double tlo = std::numeric_limits<double>::infinity(), thi = 0;
  double elo = std::numeric_limits<double>::infinity(), ehi = 0;
  for (const ModelRow& m : r.models) {
    if (TimeOk(m.seconds_median)) {
      tlo = std::min(tlo, m.seconds_median);
      thi = std::max(thi, m.seconds_median);
    }
    const double e =
        std::isfinite(m.angle_mean_deg) ? std::max(m.angle_mean_deg, kMinError) : kMinError;
    elo = std::min(elo, e);
    ehi = std::max(ehi, e);
  }
  if (TimeOk(r.reference_seconds)) {
    tlo = std::min(tlo, r.reference_seconds);
    thi = std::max(thi, r.reference_seconds);
  }
  if (!(thi > 0)) tlo = thi = 1;
  if (!(ehi > 0)) elo = ehi = 1;
  // Whole decades around the data, at least one decade wide.
  g.tlo = std::pow(10.0, std::floor(std::log10(tlo)));
  g.thi = std::pow(10.0, std::ceil(std::log10(thi)));
  if (g.thi <= g.tlo) g.thi = g.tlo * 10;
  g.elo = std::pow(10.0, std::floor(std::log10(elo)));
  g.ehi = std::pow(10.0, std::ceil(std::log10(ehi)));
  if (g.ehi <= g.elo) g.ehi = g.elo * 10;
  for (const ModelRow& m : r.models)
    g.pts.push_back(
        {TimeOk(m.seconds_median) ? m.seconds_median : std::numeric_limits<double>::quiet_NaN(),
         std::max(m.angle_mean_deg, kMinError)});
  return g;
}

// The width of `text` in a 12-unit sans-serif font, from above: per character the widest of
// its class in DejaVu Sans (Debian's default sans-serif; Liberation Sans and Arial are narrower).
double LabelWidth(const std::string& text) {
  double em = 0;
  for (unsigned char c : text) {
    if (c >= 0x80 || std::strchr("mwMW%@", c))
      em += 1.0;  // every UTF-8 byte as a wide glyph
    else if (std::strchr("ijlI.,:;'!|", c))
      em += 0.32;
    else if (std::strchr("frt()[] -", c))
      em += 0.45;
    else if (c >= 'A' && c <= 'Z')
      em += 0.8;
    else
      em += 0.64;
  }
  return 12 * em;
}

PlotBox MarkerBox(double x, double y) {
  const double r = kMarkerR + 1;  // the stroke
  return {x - r, y - r, 2 * r, 2 * r};
}

std::string ReferenceLabel(const Report& r) {
  return r.reference_model + " reference";
}

// The reference line's label: beside the line at the top of the frame, left of it, else right
// of it, else lower down, inside the frame and clear of every point's marker.
PlotBox ReferenceLabelBox(const Report& r, const PlotGeometry& g) {
  const double x = g.X(r.reference_seconds), w = LabelWidth(ReferenceLabel(r));
  std::vector<PlotBox> markers;
  for (const CostError& p : g.pts)
    if (std::isfinite(p.seconds)) markers.push_back(MarkerBox(g.X(p.seconds), g.Y(p.error)));
  for (double y = kTop + 3; y + kLabelH <= kTop + kPh; y += kLabelH + 2)
    for (const PlotBox& b : {PlotBox{x - 4 - w, y, w, kLabelH}, PlotBox{x + 4, y, w, kLabelH}}) {
      bool free = b.x >= kLeft && b.x + w <= kLeft + kPw;
      for (const PlotBox& m : markers) free = free && !BoxesIntersect(b, m);
      if (free) return b;
    }
  return {x - 4 - w, kTop + 3, w, kLabelH};  // no room: the usual place
}

// The legend's area, right of the frame (PlotSvg draws 12 lines of text from its top).
PlotBox LegendBox() {
  return {kLeft + kPw + 12, kTop + 6, kRight - 14, 12 * kLabelH};
}

bool Inside(const PlotBox& b, const PlotBox& area) {
  return b.x >= area.x && b.y >= area.y && b.x + b.width <= area.x + area.width &&
         b.y + b.height <= area.y + area.height;
}

}  // namespace

bool BoxesIntersect(const PlotBox& a, const PlotBox& b) {
  return a.x < b.x + b.width && b.x < a.x + a.width && a.y < b.y + b.height && b.y < a.y + a.height;
}

std::vector<PlotLabel> PlotLabels(const Report& r) {
  const PlotGeometry g = MakeGeometry(r);
  std::vector<PlotLabel> labels;
  std::vector<PlotBox> markers;  // one per label, in its order
  std::vector<PlotBox> taken;    // the reference's label, the legend, labels placed so far
  for (std::size_t i = 0; i < r.models.size(); ++i) {
    if (!std::isfinite(g.pts[i].seconds)) continue;
    PlotLabel l;
    l.model = int(i);
    l.text = RowLabel(r.models[i]);
    l.point_x = g.X(g.pts[i].seconds);
    l.point_y = g.Y(g.pts[i].error);
    l.box = {0, 0, LabelWidth(l.text), kLabelH};
    labels.push_back(l);
    markers.push_back(MarkerBox(l.point_x, l.point_y));
  }
  if (TimeOk(r.reference_seconds)) taken.push_back(ReferenceLabelBox(r, g));
  taken.push_back(LegendBox());
  // From the top point down (then left to right), so that stacked labels keep their order.
  std::vector<std::size_t> order(labels.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (labels[a].point_y != labels[b].point_y) return labels[a].point_y < labels[b].point_y;
    return labels[a].point_x < labels[b].point_x;
  });
  const PlotBox frame{kLeft, kTop, kPw, kPh};
  const double step = kLabelH + 2;
  // A label keeps kClearance away from other points, so that it reads as its own point's.
  constexpr double kClearance = 10;
  // Every obstacle is at most 2 * (kMarkerR + 1 + kClearance) high, so it blocks at most
  // three of a column's slots `step` apart: this many slots up and down on one side always
  // hold a free one.
  const int far_steps = int(2 * (markers.size() + taken.size() + labels.size())) + 2;
  for (std::size_t k : order) {
    PlotLabel& l = labels[k];
    const double w = l.box.width, px = l.point_x, py = l.point_y;
    auto fits = [&](const PlotBox& b, bool in_frame) {
      if (in_frame && !Inside(b, frame)) return false;
      for (const PlotBox& t : taken)
        if (BoxesIntersect(b, t)) return false;
      for (std::size_t m = 0; m < markers.size(); ++m) {
        PlotBox t = markers[m];
        if (m != k)
          t = {t.x - kClearance, t.y - kClearance, t.width + 2 * kClearance,
               t.height + 2 * kClearance};
        if (BoxesIntersect(b, t)) return false;
      }
      return true;
    };
    bool placed = false;
    for (bool in_frame : {true, false}) {
      // Beside the point: right and up (the usual place), right and down, left up, left down.
      for (const PlotBox& b :
           {PlotBox{px + 8, py - 6 - kAscent, w, kLabelH}, PlotBox{px + 8, py + 3, w, kLabelH},
            PlotBox{px - 8 - w, py - 6 - kAscent, w, kLabelH},
            PlotBox{px - 8 - w, py + 3, w, kLabelH}})
        if (!placed && fits(b, in_frame)) {
          l.box = b;
          placed = true;
        }
      // Farther up and down, right then left, with a leader line.
      for (int s = 1; s <= far_steps && !placed; ++s)
        for (const PlotBox& b : {PlotBox{px + 18, py - 6 - kAscent - s * step, w, kLabelH},
                                 PlotBox{px + 18, py + 3 + s * step, w, kLabelH},
                                 PlotBox{px - 18 - w, py - 6 - kAscent - s * step, w, kLabelH},
                                 PlotBox{px - 18 - w, py + 3 + s * step, w, kLabelH}})
          if (!placed && fits(b, in_frame)) {
            l.box = b;
            l.leader = true;
            placed = true;
          }
      if (placed) break;
    }
    if (!placed) {  // unreachable (see far_steps); below everything taken, to be safe
      double bottom = py;
      for (const PlotBox& t : taken) bottom = std::max(bottom, t.y + t.height);
      for (const PlotBox& t : markers) bottom = std::max(bottom, t.y + t.height + kClearance);
      l.box = {px + 18, bottom + 2, w, kLabelH};
      l.leader = true;
    }
    taken.push_back(l.box);
  }
  return labels;
}

std::string PlotSvg(const Report& r) {
  const PlotGeometry g = MakeGeometry(r);
  const double pw = kPw, ph = kPh;
  const auto& pts = g.pts;
  auto X = [&](double t) { return g.X(t); };
  auto Y = [&](double e) { return g.Y(e); };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kW << "\" height=\"" << kH
    << "\" viewBox=\"0 0 " << kW << ' ' << kH
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s << "<title>lensmap compare: " << XmlEscape(r.scene) << "</title>\n";
  s << "<rect x=\"0\" y=\"0\" width=\"" << kW << "\" height=\"" << kH << "\" fill=\"white\"/>\n";
  s << "<text x=\"" << kLeft << "\" y=\"24\" font-size=\"14\">" << XmlEscape(r.scene) << " ("
    << r.width << "x" << r.height << ", spp " << r.spp << ", median of " << r.runs
    << " runs)</text>\n";
  // Grid, ticks and labels.
  s << "<g stroke=\"#ddd\" stroke-width=\"1\">\n";
  const std::vector<double> xt = LogTicks(g.tlo, g.thi), yt = LogTicks(g.elo, g.ehi);
  for (double t : xt)
    s << "<line x1=\"" << X(t) << "\" y1=\"" << kTop << "\" x2=\"" << X(t) << "\" y2=\""
      << kTop + ph << "\"/>\n";
  for (double e : yt)
    s << "<line x1=\"" << kLeft << "\" y1=\"" << Y(e) << "\" x2=\"" << kLeft + pw << "\" y2=\""
      << Y(e) << "\"/>\n";
  s << "</g>\n";
  s << "<rect x=\"" << kLeft << "\" y=\"" << kTop << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"black\"/>\n";
  s << "<g text-anchor=\"middle\">\n";
  for (double t : xt)
    s << "<text x=\"" << X(t) << "\" y=\"" << kTop + ph + 16 << "\">" << TickLabel(t)
      << "</text>\n";
  s << "<text x=\"" << kLeft + pw / 2 << "\" y=\"" << kH - 16
    << "\">run time, seconds (median, log scale)</text>\n";
  s << "</g>\n<g text-anchor=\"end\">\n";
  for (double e : yt)
    s << "<text x=\"" << kLeft - 6 << "\" y=\"" << Y(e) + 4 << "\">" << TickLabel(e) << "</text>\n";
  s << "</g>\n";
  s << "<text transform=\"translate(18 " << kTop + ph / 2
    << ") rotate(-90)\" text-anchor=\"middle\">mean angular error, degrees (log scale)</text>\n";
  // The reference's time.
  if (TimeOk(r.reference_seconds)) {
    const double x = X(r.reference_seconds);
    s << "<line class=\"reference\" x1=\"" << x << "\" y1=\"" << kTop << "\" x2=\"" << x
      << "\" y2=\"" << kTop + ph << "\" stroke=\"#c00\" stroke-dasharray=\"6 4\"/>\n";
    const PlotBox b = ReferenceLabelBox(r, g);
    s << "<text class=\"reference-label\" x=\"" << b.x << "\" y=\"" << b.y + kAscent
      << "\" fill=\"#c00\">" << XmlEscape(ReferenceLabel(r)) << "</text>\n";
  }
  // The Pareto front.
  const std::vector<int> front = ParetoFront(pts);
  s << "<polyline class=\"pareto\" fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"1.5\" "
       "points=\"";
  for (std::size_t k = 0; k < front.size(); ++k)
    s << (k ? " " : "") << X(pts[front[k]].seconds) << ',' << Y(pts[front[k]].error);
  s << "\"/>\n";
  // The points, leader lines under them, then the labels (placed by PlotLabels).
  const std::vector<PlotLabel> labels = PlotLabels(r);
  for (const PlotLabel& l : labels) {
    if (!l.leader) continue;
    // From the point to the box's nearest point.
    const double lx = std::clamp(l.point_x, l.box.x, l.box.x + l.box.width);
    const double ly = std::clamp(l.point_y, l.box.y, l.box.y + l.box.height);
    s << "<line class=\"leader\" x1=\"" << l.point_x << "\" y1=\"" << l.point_y << "\" x2=\"" << lx
      << "\" y2=\"" << ly << "\" stroke=\"#999\" stroke-width=\"0.75\"/>\n";
  }
  for (const PlotLabel& l : labels) {
    const bool on_front = std::find(front.begin(), front.end(), l.model) != front.end();
    s << "<circle cx=\"" << l.point_x << "\" cy=\"" << l.point_y << "\" r=\"" << kMarkerR
      << "\" fill=\"" << (on_front ? "#1f77b4" : "white")
      << "\" stroke=\"#1f77b4\" stroke-width=\"1.5\"/>\n";
  }
  for (const PlotLabel& l : labels)
    s << "<text class=\"label\" x=\"" << l.box.x << "\" y=\"" << l.box.y + kAscent << "\">"
      << XmlEscape(l.text) << "</text>\n";
  // The legend, right of the frame: what the markers and the line mean.
  const PlotBox legend = LegendBox();
  const double lx = legend.x, ly = legend.y;
  s << "<g class=\"legend\">\n";
  auto marker = [&](double y, bool filled) {  // a circle as a path: <circle>s are the models
    s << "<path d=\"M " << lx + 6 - kMarkerR << ' ' << y << " a " << kMarkerR << ' ' << kMarkerR
      << " 0 1 0 " << 2 * kMarkerR << " 0 a " << kMarkerR << ' ' << kMarkerR << " 0 1 0 "
      << -2 * kMarkerR << " 0\" fill=\"" << (filled ? "#1f77b4" : "white")
      << "\" stroke=\"#1f77b4\" stroke-width=\"1.5\"/>\n";
  };
  auto lines = [&](double y, std::initializer_list<const char*> text) {
    for (const char* t : text) {
      s << "<text x=\"" << lx + 16 << "\" y=\"" << y + 4 << "\">" << t << "</text>\n";
      y += kLabelH;
    }
  };
  marker(ly + 4, true);
  lines(ly + 4,
        {"filled: on the", "Pareto front: no", "model is both", "faster and more", "accurate"});
  marker(ly + 4 + 6 * kLabelH, false);
  lines(ly + 4 + 6 * kLabelH, {"hollow: another", "model is both", "faster and more", "accurate"});
  const double fy = ly + 4 + 11 * kLabelH;
  s << "<line x1=\"" << lx << "\" y1=\"" << fy << "\" x2=\"" << lx + 12 << "\" y2=\"" << fy
    << "\" stroke=\"#1f77b4\" stroke-width=\"1.5\"/>\n";
  lines(fy, {"the Pareto front"});
  s << "</g>\n";
  s << "</svg>\n";
  return s.str();
}

std::string FormatTable(const Report& r) {
  std::ostringstream s;
  char line[512];
  const bool nf = r.near_field;
  const int label_width = nf ? 11 : 9;  // "paraxial+nf"
  std::snprintf(line, sizeof line, "%-*s %10s %9s %8s %9s %8s %s%9s %9s %9s %9s  %s | %s\n",
                label_width, "model", "median s", "speedup", "vs mirr", "RMSE", "PSNR dB",
                nf ? "mirr PSNR " : "", "mean deg", "p95 deg", "max deg", "dom. mean", "fallbacks",
                "lens paths");
  s << line;
  for (const ModelRow& m : r.models) {
    char mirror[32] = "";
    if (nf) std::snprintf(mirror, sizeof mirror, "%9.2f ", m.mirror_psnr_db);
    std::snprintf(line, sizeof line,
                  "%-*s %10.5f %9.2f %8.2f %9.5f %8.2f %s%9.4f %9.4f %9.4f %9.4f  %s | %s\n",
                  label_width, RowLabel(m).c_str(), m.seconds_median, m.speedup_vs_reference,
                  m.cost_vs_mirror, m.rmse, m.psnr_db, mirror, m.angle_mean_deg, m.angle_p95_deg,
                  m.angle_max_deg, m.domain_angle_mean_deg, CountSummary(m.fallbacks, " ").c_str(),
                  CountSummary(m.lens_paths, " ").c_str());
    s << line;
  }
  std::snprintf(line, sizeof line,
                "reference %s: %.5f s (+%.3f s BVH build), %.2f Mray/s; mirror material %.5f s; "
                "PSNR peak %.4g over %lld glass pixels\n",
                r.reference_model.c_str(), r.reference_seconds, r.reference_build_seconds,
                r.reference_mray_per_s, r.mirror_seconds, r.peak, r.glass_pixels);
  s << line;
  if (r.reference_depth_exceeded > 0) {
    std::snprintf(line, sizeof line,
                  "reference: %lld path(s) stopped at its depth %d, unfinished (trapped by total "
                  "internal reflection; --max-depth raises it)\n",
                  r.reference_depth_exceeded, r.reference_max_depth);
    s << line;
  }
  if (nf) {
    std::snprintf(line, sizeof line,
                  "near field: %zu probe(s) baked in %.5f s (glass in them: %s), not in the "
                  "renders' times; mirror PSNR peak %.4g over %lld mirror pixels\n",
                  r.probes.size(), r.bake_seconds, r.bake_model.c_str(), r.mirror_peak,
                  r.mirror_pixels);
    s << line;
  }
  if (r.series_pixels > 0) {
    s << "series of lenses, over the " << r.series_pixels
      << " pixels crossing 4+ glass surfaces (mean deg / PSNR dB):";
    for (const ModelRow& m : r.models) {
      std::snprintf(line, sizeof line, " %s %.3f/%.2f", RowLabel(m).c_str(),
                    m.series_angle_mean_deg, m.series_psnr_db);
      s << line;
    }
    s << '\n';
  }
  for (const PixelGroup g : GroupsOf(r)) {
    s << ToString(g) << ", over the " << r.groups[int(g)].pixels << ' ' << GroupDescription(g)
      << " (PSNR dB / mean deg):";
    for (const ModelRow& m : r.models) {
      const GroupRow& gr = m.groups[int(g)];
      std::snprintf(line, sizeof line, " %s %.2f/%.3f", RowLabel(m).c_str(), gr.psnr_db,
                    gr.angle_mean_deg);
      s << line;
    }
    s << '\n';
  }
  for (std::size_t k = 0; k < r.parts.size(); ++k) {
    s << "part " << r.parts[k].first << ", over its " << r.parts[k].second
      << " glass pixels (mean deg / p95 deg / PSNR dB):";
    for (const ModelRow& m : r.models) {
      if (k >= m.parts.size()) continue;
      const PartRow& p = m.parts[k];
      std::snprintf(line, sizeof line, " %s %.3f/%.3f/%.2f", RowLabel(m).c_str(), p.angle_mean_deg,
                    p.angle_p95_deg, p.psnr_db);
      s << line;
    }
    s << '\n';
  }
  if (!r.parts.empty()) {
    long long in_parts = 0;
    for (const auto& part : r.parts) in_parts += part.second;
    s << "parts: " << r.glass_pixels - in_parts << " of the " << r.glass_pixels
      << " glass pixels are in no part\n";
  }
  return s.str();
}

}  // namespace lensmap::compare
