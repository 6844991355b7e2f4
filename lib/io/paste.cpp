#include "io/paste.h"

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/text.h"

namespace lensmap::io {
namespace {

int FullWidth(const Image& im) {
  return im.full_width ? im.full_width : im.width;
}
int FullHeight(const Image& im) {
  return im.full_height ? im.full_height : im.height;
}

std::string WindowText(const Image& im) {
  return std::to_string(im.x) + "," + std::to_string(im.y) + "," + std::to_string(im.x + im.width) +
         "," + std::to_string(im.y + im.height);
}

}  // namespace

Expected<Image> PasteImages(std::span<const Image> parts, std::span<const std::string> names) {
  if (parts.empty()) return Error{"no images to paste"};
  const Image& first = parts.front();
  const int w = FullWidth(first), h = FullHeight(first);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const Image& p = parts[i];
    const std::string name = Quote(names[i]);
    if (FullWidth(p) != w || FullHeight(p) != h)
      return Error{name + ": a part of a " + std::to_string(FullWidth(p)) + "x" +
                   std::to_string(FullHeight(p)) + " image, the first is of " + std::to_string(w) +
                   "x" + std::to_string(h)};
    if (p.channel_names != first.channel_names)
      return Error{name + ": other channels than the first part, " + Quote(names[0])};
    if (p.source_type != first.source_type)
      return Error{name + ": pixel type " + std::string(PixelTypeName(p.source_type)) + ", " +
                   Quote(names[0]) + " has " + std::string(PixelTypeName(first.source_type))};
    // (In 64 bits: a file's window may hold any int.)
    if (p.x < 0 || p.y < 0 || std::int64_t{p.x} + p.width > w || std::int64_t{p.y} + p.height > h ||
        p.width <= 0 || p.height <= 0)
      return Error{name + ": its window " + WindowText(p) + " is empty or outside the image"};
  }
  Image out = MakeImage(w, h, first.channels);
  out.channel_names = first.channel_names;
  out.alpha_channel = first.alpha_channel;
  out.source_type = first.source_type;
  out.source_format = first.source_format;
  out.metadata = first.metadata;
  out.full_width = w;
  out.full_height = h;
  // The part covering each pixel, -1: none yet.
  std::vector<int> owner(std::size_t(w) * h, -1);
  const std::size_t nc = std::size_t(first.channels);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const Image& p = parts[i];
    for (int y = 0; y < p.height; ++y) {
      for (int x = 0; x < p.width; ++x) {
        int& o = owner[std::size_t(p.y + y) * w + (p.x + x)];
        if (o >= 0)
          return Error{Quote(names[i]) + ": its window " + WindowText(p) + " overlaps " +
                       Quote(names[std::size_t(o)]) + " (window " +
                       WindowText(parts[std::size_t(o)]) + ")"};
        o = int(i);
      }
      std::copy_n(p.pixel(0, y), std::size_t(p.width) * nc, out.pixel(p.x, p.y + y));
    }
  }
  const auto hole = std::find(owner.begin(), owner.end(), -1);
  if (hole != owner.end()) {
    const std::size_t k = std::size_t(hole - owner.begin());
    return Error{std::to_string(std::count(owner.begin(), owner.end(), -1)) + " of the " +
                 std::to_string(w) + "x" + std::to_string(h) +
                 " image's pixels are in no part's window (the first at " +
                 std::to_string(k % std::size_t(w)) + "," + std::to_string(k / std::size_t(w)) +
                 ")"};
  }
  return out;
}

}  // namespace lensmap::io
