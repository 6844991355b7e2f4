// lensmap — the display transform: scene-linear colour to the values of an 8- or 16-bit file
// (previews, -o out.png), through a view of the OpenColorIO config (docs/display.md). The
// shipped config's display "sRGB" has the views Filmic (the default: highlights roll off to
// white), Standard (the plain sRGB encoding, values above 1 clipped) and Raw.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/expected.h"

namespace lensmap::io {

struct Image;

// How an 8- or 16-bit file shows a scene-linear image.
struct DisplayOptions {
  std::string view;     // a view of the config's default display; empty: the config's default
  double exposure = 0;  // stops: the colour is multiplied by 2^exposure before the view
  bool alpha = false;   // keep the alpha channel (coverage); false: opaque (alpha written as 1)
};

// The config's default display, its views in the config's order and the default view.
struct DisplayViews {
  std::string config;  // the config's path (FindOcioConfig)
  std::string display;
  std::vector<std::string> views;
  std::string default_view;
};
Expected<DisplayViews> ListViews(std::string_view ocio_config = {});

// OkStatus when `view` is empty or a view of the config's default display, else an error that
// names them: "the OpenColorIO config 'PATH' has no view 'bogus' (display sRGB has the views
// Filmic, Standard, Raw)".
Status CheckView(std::string_view view, std::string_view ocio_config = {});

// The colour (and alpha when `alpha`) of a render, for a preview: an image of 3 (4) channels at
// the same place of the full image, with its metadata, to be written as 8-bit.
Image PreviewImage(const Image& render, bool alpha);

// In place, on the colour channels (image.h's ColorChannels): times 2^exposure, negative values
// taken as 0 (no light), then the view; each result clipped to [0, 1]. `clipped`, when given, is
// increased by the number of pixels with any colour channel outside [0, 1] after the view (before
// the clip and the quantisation). Alpha becomes 1 unless options.alpha. The result is
// display-encoded: a file stores it as it is. Errors: the config, an unknown view.
Status ApplyDisplay(Image& image, const DisplayOptions& options, std::string_view ocio_config = {},
                    long long* clipped = nullptr);

}  // namespace lensmap::io
