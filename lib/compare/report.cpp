#include "compare/report.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

std::string FallbackSummary(const ModelRow& r, const char* sep) {
  std::string s;
  for (const auto& [name, n] : r.fallbacks) {
    if (n == 0) continue;
    if (!s.empty()) s += sep;
    s += name + "=" + std::to_string(n);
  }
  return s;
}

}  // namespace

double NiceCeil(double x) {
  if (!(x > 0) || !std::isfinite(x)) return 0;
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= x * (1 - 1e-12)) return m * p;
  return 10 * p;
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
                    {"rays", r.reference_rays}};
  j["glass_pixels"] = r.glass_pixels;
  j["psnr_peak"] = Number(r.peak);
  j["mirror_seconds"] = Number(r.mirror_seconds);
  j["heatmap_scale_deg"] = Number(r.heatmap_scale_deg);
  ordered_json rows = ordered_json::array();
  for (const ModelRow& m : r.models) {
    ordered_json row;
    row["model"] = m.model;
    row["seconds_median"] = Number(m.seconds_median);
    row["seconds_min"] = Number(m.seconds_min);
    row["seconds_max"] = Number(m.seconds_max);
    row["speedup_vs_reference"] = Number(m.speedup_vs_reference);
    row["cost_vs_mirror"] = Number(m.cost_vs_mirror);
    row["rmse"] = Number(m.rmse);
    row["psnr_db"] = Number(m.psnr_db);
    row["mae"] = Number(m.mae);
    row["angle_mean_deg"] = Number(m.angle_mean_deg);
    row["angle_p95_deg"] = Number(m.angle_p95_deg);
    row["angle_max_deg"] = Number(m.angle_max_deg);
    row["angle_pixels"] = m.angle_pixels;
    row["domain_angle_mean_deg"] = Number(m.domain_angle_mean_deg);
    row["domain_angle_p95_deg"] = Number(m.domain_angle_p95_deg);
    row["domain_pixels"] = m.domain_pixels;
    row["nan_count"] = m.nan_count;
    row["glass_samples"] = m.glass_samples;
    ordered_json fb = ordered_json::object();
    for (const auto& [name, n] : m.fallbacks) fb[name] = n;
    row["fallbacks"] = fb;
    rows.push_back(row);
  }
  j["models"] = rows;
  return j.dump(2) + "\n";
}

std::string ReportCsv(const Report& r) {
  std::ostringstream s;
  s << "model,seconds_median,seconds_min,seconds_max,speedup_vs_reference,cost_vs_mirror,rmse,"
       "psnr_db,mae,angle_mean_deg,angle_p95_deg,angle_max_deg,angle_pixels,"
       "domain_angle_mean_deg,domain_angle_p95_deg,domain_pixels,nan_count,glass_samples,"
       "fallbacks\n";
  for (const ModelRow& m : r.models) {
    s << m.model;
    for (double v :
         {m.seconds_median, m.seconds_min, m.seconds_max, m.speedup_vs_reference, m.cost_vs_mirror,
          m.rmse, m.psnr_db, m.mae, m.angle_mean_deg, m.angle_p95_deg, m.angle_max_deg})
      s << ',' << CsvNumber(v);
    s << ',' << m.angle_pixels << ',' << CsvNumber(m.domain_angle_mean_deg) << ','
      << CsvNumber(m.domain_angle_p95_deg) << ',' << m.domain_pixels << ',' << m.nan_count << ','
      << m.glass_samples << ',' << FallbackSummary(m, ";") << '\n';
  }
  return s.str();
}

std::string PlotSvg(const Report& r) {
  constexpr double kW = 720, kH = 480, kLeft = 80, kRight = 150, kTop = 40, kBottom = 60;
  constexpr double kMinError = 1e-4;
  const double pw = kW - kLeft - kRight, ph = kH - kTop - kBottom;
  // Ranges: every model's time and the reference's; every model's error.
  double tlo = std::numeric_limits<double>::infinity(), thi = 0;
  double elo = std::numeric_limits<double>::infinity(), ehi = 0;
  auto time_ok = [](double t) { return std::isfinite(t) && t > 0; };
  for (const ModelRow& m : r.models) {
    if (time_ok(m.seconds_median)) {
      tlo = std::min(tlo, m.seconds_median);
      thi = std::max(thi, m.seconds_median);
    }
    const double e =
        std::isfinite(m.angle_mean_deg) ? std::max(m.angle_mean_deg, kMinError) : kMinError;
    elo = std::min(elo, e);
    ehi = std::max(ehi, e);
  }
  if (time_ok(r.reference_seconds)) {
    tlo = std::min(tlo, r.reference_seconds);
    thi = std::max(thi, r.reference_seconds);
  }
  if (!(thi > 0)) tlo = thi = 1;
  if (!(ehi > 0)) elo = ehi = 1;
  // Whole decades around the data, at least one decade wide.
  tlo = std::pow(10.0, std::floor(std::log10(tlo)));
  thi = std::pow(10.0, std::ceil(std::log10(thi)));
  if (thi <= tlo) thi = tlo * 10;
  elo = std::pow(10.0, std::floor(std::log10(elo)));
  ehi = std::pow(10.0, std::ceil(std::log10(ehi)));
  if (ehi <= elo) ehi = elo * 10;
  auto X = [&](double t) {
    return kLeft + pw * (std::log10(t) - std::log10(tlo)) / (std::log10(thi) - std::log10(tlo));
  };
  auto Y = [&](double e) {
    e = std::isfinite(e) ? std::max(e, kMinError) : kMinError;
    return kTop +
           ph * (1 - (std::log10(e) - std::log10(elo)) / (std::log10(ehi) - std::log10(elo)));
  };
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
  const std::vector<double> xt = LogTicks(tlo, thi), yt = LogTicks(elo, ehi);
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
  if (time_ok(r.reference_seconds)) {
    const double x = X(r.reference_seconds);
    s << "<line class=\"reference\" x1=\"" << x << "\" y1=\"" << kTop << "\" x2=\"" << x
      << "\" y2=\"" << kTop + ph << "\" stroke=\"#c00\" stroke-dasharray=\"6 4\"/>\n";
    s << "<text x=\"" << x - 4 << "\" y=\"" << kTop + 14 << "\" text-anchor=\"end\" fill=\"#c00\">"
      << XmlEscape(r.reference_model) << " reference</text>\n";
  }
  // The Pareto front.
  std::vector<CostError> pts;
  for (const ModelRow& m : r.models)
    pts.push_back(
        {time_ok(m.seconds_median) ? m.seconds_median : std::numeric_limits<double>::quiet_NaN(),
         std::max(m.angle_mean_deg, kMinError)});
  const std::vector<int> front = ParetoFront(pts);
  s << "<polyline class=\"pareto\" fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"1.5\" "
       "points=\"";
  for (std::size_t k = 0; k < front.size(); ++k)
    s << (k ? " " : "") << X(pts[front[k]].seconds) << ',' << Y(pts[front[k]].error);
  s << "\"/>\n";
  // The points.
  for (std::size_t i = 0; i < r.models.size(); ++i) {
    if (!std::isfinite(pts[i].seconds)) continue;
    const bool on_front = std::find(front.begin(), front.end(), int(i)) != front.end();
    const double x = X(pts[i].seconds), y = Y(pts[i].error);
    s << "<circle cx=\"" << x << "\" cy=\"" << y << "\" r=\"5\" fill=\""
      << (on_front ? "#1f77b4" : "white") << "\" stroke=\"#1f77b4\" stroke-width=\"1.5\"/>\n";
    s << "<text x=\"" << x + 8 << "\" y=\"" << y - 6 << "\">" << XmlEscape(r.models[i].model)
      << "</text>\n";
  }
  // The heat maps' legend: the colour ramp from 0 (bottom) to heatmap_scale_deg (top).
  const double lx = kLeft + pw + 50, lw = 16;
  s << "<defs><linearGradient id=\"ramp\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">\n";
  for (int k = 0; k <= 8; ++k) {
    const glm::vec3 c = RampSrgb(k / 8.0);
    char col[16];
    std::snprintf(col, sizeof col, "#%02x%02x%02x", int(std::lround(c.r * 255)),
                  int(std::lround(c.g * 255)), int(std::lround(c.b * 255)));
    s << "<stop offset=\"" << k / 8.0 << "\" stop-color=\"" << col << "\"/>\n";
  }
  s << "</linearGradient></defs>\n";
  s << "<rect class=\"legend\" x=\"" << lx << "\" y=\"" << kTop << "\" width=\"" << lw
    << "\" height=\"" << ph << "\" fill=\"url(#ramp)\" stroke=\"black\"/>\n";
  s << "<text x=\"" << lx + lw + 4 << "\" y=\"" << kTop + 10 << "\">"
    << TickLabel(r.heatmap_scale_deg) << "&#176;</text>\n";
  s << "<text x=\"" << lx + lw + 4 << "\" y=\"" << kTop + ph << "\">0&#176;</text>\n";
  s << "<text transform=\"translate(" << lx - 6 << ' ' << kTop + ph / 2
    << ") rotate(-90)\" text-anchor=\"middle\">heat maps: angular error</text>\n";
  s << "</svg>\n";
  return s.str();
}

std::string FormatTable(const Report& r) {
  std::ostringstream s;
  char line[512];
  std::snprintf(line, sizeof line, "%-9s %10s %9s %8s %9s %8s %9s %9s %9s %9s  %s\n", "model",
                "median s", "speedup", "vs mirr", "RMSE", "PSNR dB", "mean deg", "p95 deg",
                "max deg", "dom. mean", "fallbacks");
  s << line;
  for (const ModelRow& m : r.models) {
    std::snprintf(line, sizeof line,
                  "%-9s %10.5f %9.2f %8.2f %9.5f %8.2f %9.4f %9.4f %9.4f %9.4f  %s\n",
                  m.model.c_str(), m.seconds_median, m.speedup_vs_reference, m.cost_vs_mirror,
                  m.rmse, m.psnr_db, m.angle_mean_deg, m.angle_p95_deg, m.angle_max_deg,
                  m.domain_angle_mean_deg, FallbackSummary(m, " ").c_str());
    s << line;
  }
  std::snprintf(line, sizeof line,
                "reference %s: %.5f s (+%.3f s BVH build), %.2f Mray/s; mirror material %.5f s; "
                "PSNR peak %.4g over %lld glass pixels\n",
                r.reference_model.c_str(), r.reference_seconds, r.reference_build_seconds,
                r.reference_mray_per_s, r.mirror_seconds, r.peak, r.glass_pixels);
  s << line;
  return s.str();
}

}  // namespace lensmap::compare
