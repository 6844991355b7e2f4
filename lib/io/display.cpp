// lensmap — the display transform (see display.h).
#include "io/display.h"

#include <OpenColorIO/OpenColorIO.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <utility>

#include "core/text.h"
#include "io/image.h"

namespace lensmap::io {
namespace {

namespace OCIO = OCIO_NAMESPACE;

std::string OneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.pop_back();
  return text;
}

std::string CannotLoad(const std::string& config, const std::exception& e) {
  return "cannot load OpenColorIO config " + Quote(config) + ": " + OneLine(e.what());
}

Expected<DisplayViews> ViewsOf(const std::string& config_path) {
  try {
    OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(config_path.c_str());
    DisplayViews out;
    out.config = config_path;
    out.display = config->getDefaultDisplay();
    for (int i = 0; i < config->getNumViews(out.display.c_str()); ++i)
      out.views.emplace_back(config->getView(out.display.c_str(), i));
    out.default_view = config->getDefaultView(out.display.c_str());
    return out;
  } catch (const std::exception& e) {
    return Error{CannotLoad(config_path, e)};
  }
}

std::string NamesOf(const std::vector<std::string>& names) {
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i) text += (i ? ", " : "") + names[i];
  return text;
}

// The processor from scene-linear through `view` of the default display, cached by (config,
// view) as image.cpp caches its conversions; OCIO processors are thread-safe once built.
Expected<OCIO::ConstCPUProcessorRcPtr> ViewProcessor(const DisplayViews& views,
                                                     const std::string& view) {
  static std::mutex mutex;
  static std::map<std::pair<std::string, std::string>, OCIO::ConstCPUProcessorRcPtr> cache;
  std::lock_guard<std::mutex> lock(mutex);
  const auto key = std::make_pair(views.config, view);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  try {
    OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(views.config.c_str());
    OCIO::ConstCPUProcessorRcPtr cpu =
        config
            ->getProcessor(OCIO::ROLE_SCENE_LINEAR, views.display.c_str(), view.c_str(),
                           OCIO::TRANSFORM_DIR_FORWARD)
            ->getDefaultCPUProcessor();
    cache[key] = cpu;
    return cpu;
  } catch (const std::exception& e) {
    return Error{CannotLoad(views.config, e)};
  }
}

// OkStatus when `view` is empty or one of `views`, else CheckView's error.
Status HasView(const DisplayViews& views, std::string_view view) {
  if (view.empty() || std::find(views.views.begin(), views.views.end(), view) != views.views.end())
    return OkStatus();
  return Error{"the OpenColorIO config " + Quote(views.config) + " has no view '" +
               std::string(view) + "' (display " + views.display + " has the views " +
               NamesOf(views.views) + ")"};
}

}  // namespace

Expected<DisplayViews> ListViews(std::string_view ocio_config) {
  Expected<std::string> config = FindOcioConfig(ocio_config);
  if (!config) return config.error();
  return ViewsOf(*config);
}

Status CheckView(std::string_view view, std::string_view ocio_config) {
  if (view.empty()) return OkStatus();
  Expected<DisplayViews> views = ListViews(ocio_config);
  if (!views) return views.error();
  return HasView(*views, view);
}

Image PreviewImage(const Image& render, bool alpha) {
  const std::vector<int> color = ColorChannels(render);
  const bool keep_alpha = alpha && render.alpha_channel >= 0;
  Image pv = MakeImage(render.width, render.height, keep_alpha ? 4 : 3);
  pv.x = render.x;
  pv.y = render.y;
  pv.full_width = render.full_width;
  pv.full_height = render.full_height;
  pv.source_type = PixelType::uint8;
  pv.metadata = render.metadata;
  const std::size_t n = std::size_t(render.width) * render.height;
  for (std::size_t i = 0; i < n; ++i) {
    const float* in = render.pixels.data() + i * render.channels;
    float* out = pv.pixels.data() + i * pv.channels;
    for (int k = 0; k < 3; ++k)
      out[k] = color.empty() ? 0.0f : in[color[color.size() == 3 ? k : 0]];
    if (keep_alpha) out[3] = in[render.alpha_channel];
  }
  return pv;
}

Status ApplyDisplay(Image& image, const DisplayOptions& options, std::string_view ocio_config,
                    long long* clipped) {
  Expected<DisplayViews> views = ListViews(ocio_config);
  if (!views) return views.error();
  if (Status st = HasView(*views, options.view); !st) return st;
  const std::string view = options.view.empty() ? views->default_view : options.view;
  Expected<OCIO::ConstCPUProcessorRcPtr> processor = ViewProcessor(*views, view);
  if (!processor) return processor.error();
  const std::vector<int> color = ColorChannels(image);
  const std::size_t n = std::size_t(image.width) * image.height;
  const std::size_t nc = std::size_t(image.channels);
  // Packed RGB (grey as R = G = B), exposed and without negative light, through the view.
  const float scale = float(std::exp2(options.exposure));
  std::vector<float> rgb(n * 3);
  for (std::size_t i = 0; i < n && !color.empty(); ++i) {
    const float* px = image.pixels.data() + i * nc;
    for (int k = 0; k < 3; ++k)
      rgb[i * 3 + k] = std::max(0.0f, px[color[color.size() == 3 ? k : 0]] * scale);
  }
  try {
    OCIO::PackedImageDesc desc(rgb.data(), static_cast<long>(n), 1, 3);
    (*processor)->apply(desc);
  } catch (const std::exception& e) {
    return Error{"OpenColorIO view '" + view + "' failed: " + OneLine(e.what())};
  }
  long long outside = 0;
  for (std::size_t i = 0; i < n; ++i) {
    float* px = image.pixels.data() + i * nc;
    bool out = false;
    for (std::size_t k = 0; k < color.size(); ++k) {
      const float v = rgb[i * 3 + k];
      out |= !(v >= 0.0f && v <= 1.0f);
      px[color[k]] = std::clamp(std::isnan(v) ? 0.0f : v, 0.0f, 1.0f);
    }
    outside += out;
    if (image.alpha_channel >= 0 && !options.alpha) px[image.alpha_channel] = 1.0f;
  }
  if (clipped) *clipped += outside;
  return OkStatus();
}

}  // namespace lensmap::io
