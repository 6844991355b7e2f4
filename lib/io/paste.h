// lensmap io — pasting the windows of one image (`lensmap render --region` crops) into the
// whole image, as oiiotool --paste does with the EXR data windows.
#pragma once

#include <span>
#include <string>

#include "core/expected.h"
#include "io/image.h"

namespace lensmap::io {

// The full image that `parts` tile: each part's pixels at its window (Image::x, y) of the
// same full size, the same channels (names, in order) and pixel type. The result takes the
// first part's metadata and pixel type; its window is the whole image. Errors, naming the part
// by `names` (one per part): no parts, a part of another full size or other channels, a
// window outside the image, two windows that overlap, pixels no window covers.
Expected<Image> PasteImages(std::span<const Image> parts, std::span<const std::string> names);

}  // namespace lensmap::io
