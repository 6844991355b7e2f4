#include "common.h"

#include "core/text.h"

#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "envmap/layout.h"
#include "fit/cache.h"
#include "scene/model.h"

namespace lensmap::cli {

bool ExpandFrames(const std::string& pattern, const FrameRange& range,
                  std::vector<std::string>& names, std::string* error) {
  names.clear();
  if (range.count() > 1 && !HasFrameField(pattern)) {
    *error =
        Quote(pattern) + ": " + std::to_string(range.count()) +
        " frames need a frame field in the name (one digit per # or @: #### for four, or %04d)";
    return false;
  }
  for (long i = 0; i < range.count(); ++i)
    names.push_back(ExpandFramePattern(pattern, range.at(i)));
  return true;
}

bool IsCompleteExr(const std::string& path, int full_width, int full_height,
                   const render::Region& region) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  auto img = io::ReadImage(path);
  if (!img || img->source_format != "openexr") return false;
  const int fw = img->full_width ? img->full_width : img->width;
  const int fh = img->full_height ? img->full_height : img->height;
  return fw == full_width && fh == full_height && img->x == region.x0 && img->y == region.y0 &&
         img->width == region.width() && img->height == region.height();
}

int Fail(std::string_view command, std::string_view message) {
  std::cerr << "lensmap ERROR: " << command << " : " << message << std::endl;
  return kExitFailure;
}

int FailUsage(std::string_view command, std::string_view message) {
  Fail(command, message);
  return kExitUsage;
}

void Warn(std::string_view command, std::string_view message) {
  std::cerr << "lensmap WARNING: " << command << " : " << message << std::endl;
}

bool StderrIsTerminal() {
  return isatty(STDERR_FILENO) == 1;
}

double LongRunSeconds() {
  const char* env = std::getenv("LENSMAP_LONG_RUN_SECONDS");
  if (env && *env) {
    char* end = nullptr;
    const double s = std::strtod(env, &end);
    if (*end == 0 && s >= 0 && std::isfinite(s)) return s;
  }
  return kDefaultLongRunSeconds;
}

std::string DurationText(double seconds) {
  char text[64];
  if (seconds < 120)
    std::snprintf(text, sizeof text, "%.3g s", seconds);
  else if (seconds < 7200)
    std::snprintf(text, sizeof text, "%.1f minutes", seconds / 60);
  else
    std::snprintf(text, sizeof text, "%.1f hours", seconds / 3600);
  return text;
}

void WarnIfLong(std::string_view command, const std::string& what,
                const render::RunEstimate& estimate, scene::RenderModel model,
                const std::string& detail) {
  const double limit = LongRunSeconds();
  if (!(estimate.seconds > limit)) return;
  char samples[32], cost[32];
  std::snprintf(samples, sizeof samples, "%.3g", estimate.samples);
  std::snprintf(cost, sizeof cost, "%.0f ns",
                estimate.seconds * estimate.threads / estimate.samples * 1e9);
  Warn(command, what + ": " + samples + " samples (" + detail + "), estimated " +
                    DurationText(estimate.seconds) + " on " + std::to_string(estimate.threads) +
                    (estimate.threads == 1 ? " thread" : " threads") + " at about " + cost +
                    " a sample (" + std::string(scene::ModelName(model)) +
                    "); fewer samples (--spp, --size, --region) shorten it (this warning: "
                    "estimates over " +
                    DurationText(limit) + ", LENSMAP_LONG_RUN_SECONDS)");
}

bool ParseSize(const std::string& text, long long max, int& width, int& height, std::string* error,
               const std::string& form, const std::string& names) {
  // Digits only (no sign, no spaces), at most 18 of them: the value fits in 64 bits.
  auto whole = [](const std::string& s, long long& v) {
    if (s.empty() || s.size() > 18 || s.find_first_not_of("0123456789") != std::string::npos)
      return false;
    v = std::stoll(s);
    return true;
  };
  const auto x = text.find('x');
  long long w = 0, h = 0;
  if (x == std::string::npos || !whole(text.substr(0, x), w) || !whole(text.substr(x + 1), h)) {
    *error = "expected " + form + " (two whole numbers), got '" + text + "'";
    return false;
  }
  if (w < 1 || h < 1) {
    *error = names + " must be at least 1, got " + text;
    return false;
  }
  if (w > max || h > max) {
    *error = names + " must be at most " + std::to_string(max) + ", got " + text;
    return false;
  }
  width = int(w);
  height = int(h);
  return true;
}

bool CheckRegion(const std::vector<int>& region, int width, int height, std::string* error) {
  if (region.size() != 4) {
    *error = "expected X0,Y0,X1,Y1 (four whole numbers)";
    return false;
  }
  const std::int64_t x0 = region[0], y0 = region[1], x1 = region[2], y1 = region[3];
  const std::string text = std::to_string(x0) + "," + std::to_string(y0) + "," +
                           std::to_string(x1) + "," + std::to_string(y1);
  const std::string image = std::to_string(width) + "x" + std::to_string(height);
  const auto outside = [](std::int64_t v, int side) { return v < 0 || v > side; };
  if (outside(x0, width) || outside(x1, width) || outside(y0, height) || outside(y1, height)) {
    *error = text + " is outside the image " + image +
             " (0 <= X0 < X1 <= " + std::to_string(width) +
             ", 0 <= Y0 < Y1 <= " + std::to_string(height) + ")";
    return false;
  }
  if (x1 - x0 <= 0 || y1 - y0 <= 0) {
    *error = text + " is empty (X1 must exceed X0 and Y1 Y0)";
    return false;
  }
  return true;
}

bool MemoryLimit(const std::string& option, std::uint64_t& bytes, std::string* error) {
  bytes = kDefaultMemoryLimit;
  const char* env = std::getenv("LENSMAP_MEMORY_LIMIT");
  const std::string text = !option.empty() ? option : env && *env ? env : "";
  if (text.empty()) return true;
  if (const auto parsed = ParseByteSize(text)) {
    bytes = *parsed;
    return true;
  }
  *error = (!option.empty() ? "--memory-limit " : "LENSMAP_MEMORY_LIMIT=") + text +
           ": expected a size such as 512M, 16G or 8589934592 (0: no limit)";
  return false;
}

std::string DescribeCleaned(const io::WriteCounts& counts) {
  std::string text;
  if (counts.non_finite > 0)
    text = std::to_string(counts.non_finite) +
           " NaN/Inf values replaced (NaN by 0, +-Inf by the largest finite value of the pixel "
           "type)";
  if (counts.out_of_range > 0) {
    if (!text.empty()) text += "; ";
    text += std::to_string(counts.out_of_range) +
            " values beyond the half-float range clamped to +-65504";
  }
  if (!counts.channels.empty()) {
    text += counts.channels.size() == 1 ? " (channel " : " (channels ";
    for (std::size_t i = 0; i < counts.channels.size(); ++i)
      text += (i ? ", " : "") + counts.channels[i];
    text += ")";
  }
  return text;
}

std::optional<glm::dvec3> ParseVec3(const std::string& text) {
  glm::dvec3 v(0.0);
  std::size_t pos = 0;
  for (int i = 0; i < 3; ++i) {
    const std::size_t end = i < 2 ? text.find(',', pos) : text.size();
    if (end == std::string::npos) return std::nullopt;
    const std::string part = text.substr(pos, end - pos);
    char* stop = nullptr;
    v[i] = std::strtod(part.c_str(), &stop);
    if (part.empty() || stop != part.c_str() + part.size() || !std::isfinite(v[i]))
      return std::nullopt;
    pos = end + 1;
  }
  return v;
}

CLI::Validator Vec3Check() {
  return CLI::Validator(
      [](const std::string& v) {
        return ParseVec3(v) ? std::string() : "expected X,Y,Z (three numbers), got '" + v + "'";
      },
      "");
}

nearfield::NearFieldRequest NearFieldRequestOf(const scene::NearFieldSpec& block,
                                               const std::string& option) {
  nearfield::NearFieldRequest request;
  request.defaults = block;
  if (!option.empty())
    request.force = option == "off" ? scene::NearFieldMode::off : scene::NearFieldMode::automatic;
  else if (block.mode == scene::NearFieldMode::off)
    request.force = scene::NearFieldMode::off;
  return request;
}

std::vector<std::string> CliModelNames(bool with_raytrace) {
  std::vector<std::string> names;
  for (std::string_view n : scene::ModelNames())
    if (with_raytrace || n != scene::ModelName(scene::RenderModel::raytrace)) names.emplace_back(n);
  return names;
}

std::string NameList(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i)
    s += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return s;
}

ProgressBar::ProgressBar(bool enabled, std::string unit)
    : enabled_(enabled), unit_(std::move(unit)), start_(std::chrono::steady_clock::now()) {}

void ProgressBar::Update(std::size_t done, std::size_t total) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mu_);
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (done < total && t - last_ < 0.1) return;
  last_ = t;
  const int width = 30;
  const int filled = total ? static_cast<int>(done * width / total) : width;
  const double remaining = done ? t * static_cast<double>(total - done) / double(done) : 0;
  std::fprintf(stderr, "\r[%-*s] %zu/%zu %s  %.1fs elapsed  %.1fs left ", width,
               std::string(filled, '#').c_str(), done, total, unit_.c_str(), t, remaining);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

void AddCacheOptions(CLI::App& sub, CacheOptions* opt) {
  sub.add_flag("--no-cache", opt->no_cache, "Neither read nor write the curvature cache");
  sub.add_option("--cache-dir", opt->cache_dir,
                 "Curvature cache folder (default $XDG_CACHE_HOME/lensmap or ~/.cache/lensmap)");
}

namespace {

// --environment-rotate's AXIS,DEGREES: AXIS x, y or z, or X,Y,Z (not zero); empty on an error.
std::vector<double> ParseRotate(const std::string& text) {
  std::vector<double> v;
  std::size_t start = 0;
  if (text.size() > 2 && (text[0] == 'x' || text[0] == 'y' || text[0] == 'z') && text[1] == ',') {
    v = {double(text[0] == 'x'), double(text[0] == 'y'), double(text[0] == 'z')};
    start = 2;
  }
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string field = text.substr(start, comma - start);
    char* end = nullptr;
    const double x = std::strtod(field.c_str(), &end);
    if (field.empty() || *end != '\0' || !std::isfinite(x)) return {};
    v.push_back(x);
    start = comma + 1;
  }
  if (v.size() != 4 || (v[0] == 0 && v[1] == 0 && v[2] == 0)) return {};
  return v;
}

}  // namespace

void AddGltfOptions(CLI::App& sub, scenefile::GltfOptions* opt) {
  sub.add_option("--gltf-scene", opt->scene, "glTF: the scene to render (default the file's)")
      ->check(CLI::Range(0, 1 << 30));
  sub.add_option("--camera", opt->camera,
                 "glTF: the camera, by index into cameras or by name (default the first camera "
                 "node; none: a camera framing the scene)")
      ->type_name("NAME|N");
  sub.add_option("--environment", opt->environment,
                 "The environment map (glTF has none; for a scene file, replaces its image and "
                 "keeps its rotate, intensity and colorspace)")
      ->type_name("FILE");
  sub.add_option_function<std::string>(
         "--environment-rotate",
         [opt](const std::string& s) { opt->environment_rotate = ParseRotate(s); },
         "Rotate the environment by DEG degrees about AXIS (x, y, z or X,Y,Z), instead of the "
         "scene's rotate")
      ->type_name("AXIS,DEG")
      ->check(CLI::Validator(
          [](std::string& s) {
            return ParseRotate(s).empty()
                       ? "expected AXIS,DEG with AXIS x, y, z or X,Y,Z (not zero), e.g. y,90"
                       : "";
          },
          "AXIS,DEG"));
  sub.add_option("--environment-intensity", opt->environment_intensity,
                 "Scale the environment by X, instead of the scene's intensity")
      ->type_name("X")
      ->check(CLI::Range(0.0, 1e30));
  sub.add_option("--environment-layout", opt->environment_layout,
                 "The environment map's layout, for one that cannot be detected (" +
                     envmap::LayoutNames() + "; default detected)")
      ->type_name("LAYOUT")
      ->check(CLI::Validator(
          [](std::string& s) {
            auto l = envmap::ParseLayout(s);
            return s == "auto" || l ? std::string() : l.error().message;
          },
          "LAYOUT"));
}

void AddDisplayOptions(CLI::App& sub, io::DisplayOptions* opt, bool alpha) {
  sub.add_option("--exposure", opt->exposure,
                 "Previews and 8-bit outputs: the colour times 2^EV before the view (default 0)")
      ->type_name("EV")
      ->check(CLI::Range(-64.0, 64.0));
  sub.add_option("--view", opt->view,
                 "Previews and 8-bit outputs: the OpenColorIO view (shipped config: Filmic, the "
                 "default; Standard, plain sRGB clipped at 1; Raw)")
      ->type_name("NAME");
  if (alpha)
    sub.add_flag("--alpha", opt->alpha,
                 "Previews and 8-bit outputs keep the coverage as alpha (default opaque: the "
                 "environment shows)");
}

int CheckDisplayOptions(std::string_view command, const io::DisplayOptions& opt) {
  if (opt.view.empty()) return kExitOk;
  const Expected<io::DisplayViews> views = io::ListViews();
  if (!views) return Fail(command, "--view " + opt.view + ": " + views.error().message);
  if (const Status st = io::CheckView(opt.view); !st) {
    Fail(command, "--view " + opt.view + ": " + st.error().message);
    return kExitUsage;
  }
  return kExitOk;
}

std::filesystem::path CacheDirOf(const CacheOptions& opt) {
  if (opt.no_cache) return {};
  return !opt.cache_dir.empty() ? std::filesystem::path(opt.cache_dir) : fit::DefaultCacheDir();
}

}  // namespace lensmap::cli
