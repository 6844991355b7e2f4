// lensmap — image and colour I/O: EXR through OpenEXR (io/exr.h), PNG through libpng (io/png.h),
// every other format through OpenImageIO in the module liblensmap_oiio.so (io/oiio_module.h,
// opened on first use), colour through OpenColorIO. The only folder that includes them.
//
// Conventions:
// - In memory every image is scene-linear float, interleaved (`channels` floats per pixel),
//   row-major, row 0 at the top of the picture. Channel order and names are kept as in the file
//   (alpha included); alpha is kept as stored (no premultiply or unpremultiply is done).
// - 8-bit and 16-bit integer files are taken as sRGB-encoded: they are decoded to scene-linear
//   on read and encoded back on write, through OpenColorIO and the config FindOcioConfig()
//   locates (by default data/ocio/config.ocio, shipped with lensmap). Alpha and channels past
//   the first three colour channels are never colour-converted. Float and half files (EXR, HDR,
//   float TIFF) are taken as scene-linear and pass through unchanged, values above 1 included.
// - Errors come back as lensmap::Error whose message names the file and the problem.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/expected.h"
#include "io/display.h"
#include "io/output.h"

namespace lensmap::io {

// Pixel data type of a file (what the file stores, not the in-memory type, always float).
enum class PixelType { unknown, uint8, uint16, uint32, half, float32, float64 };

// "uint8", "uint16", "uint32", "half", "float", "double" or "unknown".
std::string_view PixelTypeName(PixelType type);
// True for the integer types that lensmap stores sRGB-encoded (uint8, uint16).
bool IsSrgbEncodedType(PixelType type);

// An image in memory. `pixels` holds width * height * channels floats.
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> pixels;
  std::vector<std::string> channel_names;      // one per channel ("R", "G", "B", "A", ...)
  int alpha_channel = -1;                      // index of the alpha channel, -1 if none
  PixelType source_type = PixelType::float32;  // pixel type of the file it was read from
  std::string source_format;  // OIIO format name of that file ("openexr", "png", ...), or ""
  // Metadata as text: every attribute the reader reported (e.g. "textureformat" =
  // "LatLong Environment", "oiio:ColorSpace", "Software", "DateTime").
  std::vector<std::pair<std::string, std::string>> metadata;
  // Data and display windows: the pixels are the window at (x, y) of a full image of
  // full_width x full_height (0 = the same as width x height). A crop of a larger frame, as
  // `lensmap render --region` writes, keeps its place this way (EXR data/display windows).
  int x = 0;
  int y = 0;
  int full_width = 0;
  int full_height = 0;

  float* pixel(int x, int y) {
    return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
  const float* pixel(int x, int y) const {
    return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }

  // Value of a metadata key, or "" when absent.
  std::string Meta(std::string_view key) const;
  // Sets (replaces) a metadata key.
  void SetMeta(std::string_view key, std::string_view value);
};

// Makes a zero-filled image with default channel names: 1 "Y", 2 "Y,A", 3 "R,G,B",
// 4 "R,G,B,A" (alpha_channel 3), more: "R,G,B,A" then "c4", "c5"... The source_type is float.
Image MakeImage(int width, int height, int channels);

// Where the OpenColorIO config comes from, in order: `explicit_path` when not empty; the OCIO
// environment variable when set and not empty; $LENSMAP_DATA_DIR/ocio/config.ocio when that
// environment variable is set; <the executable's folder>/../share/lensmap/ocio/config.ocio when
// it exists (an installed tree, cmake --install); the compile-time
// LENSMAP_DATA_DIR/ocio/config.ocio (the source tree's data/). Error when the chosen file does
// not exist.
Expected<std::string> FindOcioConfig(std::string_view explicit_path = {});

// Colour conversion in place between the named colour spaces of an OCIO config (for lensmap's
// config: "sRGB" and "linear"; names may be aliases or roles). Converts the colour channels
// only: the first three non-alpha channels (RGB), or the single grey channel of a 1- or
// 2-channel image. Error when the config cannot be loaded or a colour space is unknown.
Status ConvertColor(Image& image, std::string_view from, std::string_view to,
                    std::string_view ocio_config = {});

// The channels that carry colour: the first three non-alpha channels (RGB), or the first alone
// (grey) of an image with fewer.
std::vector<int> ColorChannels(const Image& image);

struct ReadOptions {
  int subimage = 0;         // which subimage (EXR part, TIFF directory...) to read
  bool decode_srgb = true;  // decode 8/16-bit integer files from sRGB to scene-linear
  std::string ocio_config;  // explicit OCIO config, see FindOcioConfig
};

// Reads one subimage (MIP level 0) of any format OpenImageIO reads (a file starting with
// OpenEXR's magic number through io/exr.h, with PNG's signature through io/png.h, any other
// through the OpenImageIO module). Integer
// files are decoded from sRGB to scene-linear unless options.decode_srgb is false or the file's
// oiio:ColorSpace says it is linear. Errors: the file does not exist, is not an image of a
// supported format, is corrupt or truncated, is a deep image, or has no such subimage; the
// OpenImageIO module is needed and cannot be loaded (module/loader.h).
Expected<Image> ReadImage(const std::string& path, const ReadOptions& options = {});

// The size of a file's first subimage, from its header alone (no pixels are read): for
// limits checked before the pixels are allocated. Errors as ReadImage's for opening.
struct ImageSize {
  int width = 0, height = 0, channels = 0;
};
Expected<ImageSize> ProbeImage(const std::string& path);

// Reads an image held in memory (one embedded in another file: a glTF data URI or buffer view),
// as ReadImage reads a file. `name` names it in messages; `extension` (".png", ".jpg") picks
// the format. The size is checked from the header, before the pixels are allocated: at most
// `max_side` a side and `max_texels` in all ("NAME: the image is WxH, over the limit of ...").
Expected<Image> ReadImageMemory(const std::string& name, const std::string& extension,
                                const unsigned char* data, std::size_t size, int max_side,
                                long long max_texels, const ReadOptions& options = {});

// Reads every subimage of the file (MIP level 0 of each), in order.
Expected<std::vector<Image>> ReadAllSubimages(const std::string& path,
                                              const ReadOptions& options = {});

// The largest finite half-float value.
inline constexpr float kHalfMax = 65504.0f;

// What the writer replaced because the file's pixel type cannot hold it (added to, so one
// WriteCounts can gather several images).
struct WriteCounts {
  long long non_finite = 0;           // NaN -> 0, +-Inf -> the type's largest / lowest finite value
  long long out_of_range = 0;         // finite values beyond half's +-65504, clamped to it
  long long display_clipped = 0;      // pixels clipped by WriteOptions::display (display.h)
  std::vector<std::string> channels;  // names of the channels where any of these were found
};

// What an output file is, for its metadata.
enum class EnvmapKind { none, latlong, cube };

struct WriteOptions {
  // Pixel type in the file. unknown (auto): the image's source_type; the writer then picks the
  // nearest type its format supports (an 8/16-bit image written as EXR becomes half; a float
  // image written as PNG or JPEG becomes uint8).
  PixelType pixel_type = PixelType::unknown;
  bool encode_srgb = true;  // encode to sRGB when the file's pixel type is uint8/uint16
  // EnvmapKind::latlong / cube set the "textureformat" metadata to "LatLong Environment" /
  // "CubeFace Environment", written in EXR files (io/exr.h, as OIIO 2.4 wrote them) as OpenEXR's
  // `envmap` attribute too (latlong / cube). none keeps the textureformat the image's metadata
  // has.
  EnvmapKind envmap = EnvmapKind::none;
  std::string compression;  // e.g. "zip", "piz", "dwaa"; empty = the format's default
  std::string ocio_config;  // explicit OCIO config, see FindOcioConfig
  // The format (an OIIO format name or extension: "openexr", "png") of a destination whose name
  // has no extension, such as /dev/stdout; empty: such a name is an error.
  std::string format;
  // When set, receives the counts of values the writer replaced (see below).
  WriteCounts* counts = nullptr;
  // When set, a file of an sRGB-encoded type (uint8, uint16) gets its colour through
  // ApplyDisplay (display.h: exposure, the view, opaque unless display->alpha), its clipped
  // pixels counted in counts->display_clipped, instead of the plain sRGB encoding.
  std::optional<DisplayOptions> display;
};

// Writes an image to `path`, its format chosen from the extension, as an OutputTransaction of
// one output (output.h): a file goes through a temporary beside it and a rename, so `path` is
// never left half written, and on failure an existing `path` is untouched; a device is written
// in place (the image is encoded to a temporary file first, then its bytes are copied).
// Never a NaN or Inf in a file: NaN is written as 0, +-Inf as the largest / lowest finite value
// of the file's pixel type (half: +-65504, float: +-FLT_MAX, integer types: 1 / 0), and finite
// values beyond half's range as +-65504, every one counted in options.counts.
// Keeps all channels and their names (error when the format cannot store them, e.g. alpha in
// JPEG or 4 channels in HDR), values above 1 in float formats, and descriptive metadata
// (Software, DateTime, Copyright, Artist, ImageDescription, textureformat, lensmap:*, ...);
// format-specific metadata of the source file (compression, Exif, oiio:*) is not copied.
Status WriteImage(const std::string& path, const Image& image, const WriteOptions& options = {});

// Writes several images as one transaction: all go to temporaries first, then all are renamed.
// When any write fails no file is renamed and every temporary is removed.
Status WriteImages(const std::vector<std::pair<std::string, const Image*>>& files,
                   const WriteOptions& options = {});

// Adds `image` to `transaction`, to be written to `path` as WriteImage does when it commits.
// `image` (and options.counts) must live until then.
void AddImage(OutputTransaction& transaction, const std::string& path, const Image& image,
              const WriteOptions& options = {});

}  // namespace lensmap::io
