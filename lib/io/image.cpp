// lensmap — image and colour I/O: EXR through OpenEXR (exr.h), PNG through libpng (png.h), every
// other format through OpenImageIO in the module liblensmap_oiio.so (oiio_module.h), loaded on
// first use; colour through OpenColorIO.
#include "io/image.h"
#include "core/files.h"
#include "core/text.h"
#include "io/exr.h"
#include "io/oiio_module.h"
#include "io/png.h"
#include "module/loader.h"

#include <OpenColorIO/OpenColorIO.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <system_error>
#include <tuple>

namespace lensmap::io {

namespace fs = std::filesystem;
namespace OCIO = OCIO_NAMESPACE;

namespace {

// OCIO messages may span lines and end with a newline: make them one clean line.
std::string OneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.pop_back();
  return text;
}

// The OpenImageIO module, loaded on first use. `needed_by` ("cannot read 'x.png': ") starts
// the error.
Expected<const OiioCodec*> Oiio(const std::string& needed_by) {
  static constexpr module::ModuleInfo kModule{
      "liblensmap_oiio.so", "OpenImageIO, for image formats other than EXR", "lensmap_oiio_module"};
  const Expected<void*> entry = module::LoadEntryPoint(kModule, needed_by);
  if (!entry) return entry.error();
  const auto get = reinterpret_cast<const OiioCodec* (*)(int)>(*entry);
  const OiioCodec* codec = get(kOiioModuleVersion);
  if (!codec) {
    return Error{needed_by + "the module " + kModule.file +
                 " was built for another version of lensmap"};
  }
  return codec;
}

bool SaysLinear(std::string_view color_space) {
  std::string s(color_space);
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s == "linear" || s == "scene_linear" || s.rfind("lin_", 0) == 0 ||
         s.find("linear rec.709") != std::string::npos;
}

// Loaded OCIO processors, keyed by (config path, from, to); OCIO objects are thread-safe once
// built, the cache is guarded by a mutex.
Expected<OCIO::ConstCPUProcessorRcPtr> GetProcessor(const std::string& config_path,
                                                    std::string_view from, std::string_view to) {
  static std::mutex mutex;
  static std::map<std::tuple<std::string, std::string, std::string>, OCIO::ConstCPUProcessorRcPtr>
      cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto key = std::make_tuple(config_path, std::string(from), std::string(to));
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  try {
    OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(config_path.c_str());
    for (std::string_view name : {from, to}) {
      if (!config->getColorSpace(std::string(name).c_str())) {
        return Error{"OpenColorIO config " + Quote(config_path) + " has no colour space or role '" +
                     std::string(name) + "'"};
      }
    }
    OCIO::ConstCPUProcessorRcPtr cpu =
        config->getProcessor(std::string(from).c_str(), std::string(to).c_str())
            ->getDefaultCPUProcessor();
    cache[key] = cpu;
    return cpu;
  } catch (const std::exception& e) {
    return Error{"cannot load OpenColorIO config " + Quote(config_path) + ": " + OneLine(e.what())};
  }
}

}  // namespace

std::vector<int> ColorChannels(const Image& image) {
  std::vector<int> result;
  for (int c = 0; c < image.channels && result.size() < 3; ++c) {
    if (c != image.alpha_channel) result.push_back(c);
  }
  if (result.size() == 2) result.resize(1);  // e.g. Y + depth: treat the first as grey
  return result;
}

namespace {

bool CopyableMetadata(std::string_view key) {
  static constexpr std::string_view kKeys[] = {
      "Artist", "Copyright", "DocumentName", "ImageDescription", "Keywords",
      "owner",  "comments",  "HostComputer", "DateTime",
  };
  for (std::string_view k : kKeys) {
    if (key == k) return true;
  }
  return key.rfind("lensmap:", 0) == 0;
}

void RemoveQuietly(const std::string& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

bool IsIntegerType(PixelType type) {
  return type == PixelType::uint8 || type == PixelType::uint16 || type == PixelType::uint32;
}

// The largest finite value a file of pixel type `type` holds, in lensmap's float values (1 for
// the integer types: their full scale).
float LargestFinite(PixelType type) {
  switch (type) {
    case PixelType::half:
      return kHalfMax;
    case PixelType::uint8:
    case PixelType::uint16:
    case PixelType::uint32:
      return 1.0f;
    default:
      return std::numeric_limits<float>::max();
  }
}

// Replaces, in place, what a file of `type` cannot hold: NaN by 0, +-Inf by the type's largest
// and lowest finite values, and (half) finite values beyond +-65504 by those; counts them.
// Values outside [0, 1] in integer files are the writer's ordinary clamp, not counted.
void CleanForType(std::vector<float>& pixels, int channels, const std::vector<std::string>& names,
                  PixelType type, WriteCounts& counts) {
  const float largest = LargestFinite(type);
  const float lowest = IsIntegerType(type) ? 0.0f : -largest;
  const bool range = type == PixelType::half;
  std::vector<bool> touched(channels, false);
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    float& v = pixels[i];
    if (std::isnan(v)) {
      v = 0.0f;
    } else if (std::isinf(v)) {
      v = v > 0 ? largest : lowest;
    } else if (range && (v > largest || v < -largest)) {
      v = v > 0 ? largest : -largest;
      ++counts.out_of_range;
      touched[i % channels] = true;
      continue;
    } else {
      continue;
    }
    ++counts.non_finite;
    touched[i % channels] = true;
  }
  for (int c = 0; c < channels; ++c) {
    if (!touched[c]) continue;
    const bool named = c < static_cast<int>(names.size()) && !names[c].empty();
    const std::string name = named ? names[c] : "c" + std::to_string(c);
    if (std::find(counts.channels.begin(), counts.channels.end(), name) == counts.channels.end())
      counts.channels.push_back(name);
  }
}

bool NeedsCleaning(const std::vector<float>& pixels, PixelType type) {
  const float largest = type == PixelType::half ? kHalfMax : std::numeric_limits<float>::max();
  return std::any_of(pixels.begin(), pixels.end(),
                     [largest](float v) { return !(std::fabs(v) <= largest); });
}

// The metadata a written file carries: image.h's descriptive keys of the image, then Software.
std::vector<std::pair<std::string, std::string>> FileMetadata(const Image& image) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [key, value] : image.metadata) {
    if (CopyableMetadata(key)) out.emplace_back(key, value);
  }
  out.emplace_back("Software", std::string("lensmap ") + LENSMAP_VERSION);
  return out;
}

// The pixels a file of pixel type `actual` receives: `image`'s, or a copy with what the type
// cannot hold replaced (counted) and, for sRGB-encoded types, encoded. `encoded` holds the copy.
Expected<const Image*> FilePixels(const Image& image, PixelType actual, const WriteOptions& options,
                                  Image& encoded) {
  const Image* data = &image;
  const bool clean = NeedsCleaning(image.pixels, actual);
  const bool srgb = IsSrgbEncodedType(actual) && options.encode_srgb;
  if (clean || srgb) {
    encoded = image;
    data = &encoded;
  }
  if (clean) {
    WriteCounts counts;
    CleanForType(encoded.pixels, encoded.channels, encoded.channel_names, actual,
                 options.counts ? *options.counts : counts);
  }
  if (srgb) {
    Status converted =
        options.display ? ApplyDisplay(encoded, *options.display, options.ocio_config,
                                       options.counts ? &options.counts->display_clipped : nullptr)
                        : ConvertColor(encoded, "linear", "sRGB", options.ocio_config);
    if (!converted) return converted.error();
  }
  return data;
}

// Encodes `image` into the new file `temp`, in the format of `destination` (named in errors).
Status EncodeImage(const std::string& destination, const std::string& temp, const Image& image,
                   const WriteOptions& options) {
  const std::string what = "cannot write " + Quote(destination) + ": ";
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
      image.pixels.size() !=
          static_cast<std::size_t>(image.width) * image.height * image.channels) {
    return Error{what + "the image is empty or its pixel buffer does not match " +
                 std::to_string(image.width) + "x" + std::to_string(image.height) + "x" +
                 std::to_string(image.channels)};
  }
  const fs::path p(destination);
  // A name without an extension (/dev/stdout) takes options.format.
  const std::string format_key =
      p.extension().empty() && !options.format.empty() ? options.format : destination;
  PixelType wanted =
      options.pixel_type == PixelType::unknown ? image.source_type : options.pixel_type;
  if (wanted == PixelType::unknown) wanted = PixelType::float32;
  std::string texture_format;
  if (options.envmap == EnvmapKind::latlong) {
    texture_format = "LatLong Environment";
  } else if (options.envmap == EnvmapKind::cube) {
    texture_format = "CubeFace Environment";
  } else {
    std::string tf = image.Meta("textureformat");
    if (tf == "LatLong Environment" || tf == "CubeFace Environment") texture_format = tf;
  }
  Image encoded;

  if (exr::IsExrName(format_key)) {
    const PixelType actual = exr::FileType(wanted);
    const Expected<const Image*> data = FilePixels(image, actual, options, encoded);
    if (!data) return Error{what + data.error().message};
    Status written = exr::Write(what, temp, **data, actual, FileMetadata(image), texture_format,
                                options.compression);
    if (!written) RemoveQuietly(temp);
    return written;
  }
  if (png::IsPngName(format_key)) {
    if (image.channels > 4) {
      return Error{what + "the png format cannot store " + std::to_string(image.channels) +
                   " channels (use .exr or .tif)"};
    }
    const PixelType actual = png::FileType(wanted);
    const Expected<const Image*> data = FilePixels(image, actual, options, encoded);
    if (!data) return Error{what + data.error().message};
    std::vector<std::pair<std::string, std::string>> attributes = FileMetadata(image);
    if (!texture_format.empty()) attributes.emplace_back("textureformat", texture_format);
    Status written = png::Write(what, temp, **data, actual, attributes);
    if (!written) RemoveQuietly(temp);
    return written;
  }

  const Expected<const OiioCodec*> codec = Oiio(what);
  if (!codec) return codec.error();
  std::unique_ptr<OiioWriter> out = (*codec)->Create(format_key);
  if (!out) {
    return Error{what + "no image format is known for the extension '" + p.extension().string() +
                 "' (use .exr, .hdr, .png, .tif, .jpg...)"};
  }
  const std::string format = out->FormatName();
  const bool has_alpha = image.alpha_channel >= 0 || image.channels == 2 || image.channels == 4;
  if (has_alpha && !out->Supports("alpha")) {
    return Error{what + "the " + format + " format cannot store the alpha channel of this " +
                 std::to_string(image.channels) + "-channel image (use .exr, .png or .tif)"};
  }
  if (image.channels > 4 && !out->Supports("nchannels")) {
    return Error{what + "the " + format + " format cannot store " + std::to_string(image.channels) +
                 " channels (use .exr or .tif)"};
  }

  // Describe the file: the image without its pixels, its metadata what the file carries.
  Image header;
  header.width = image.width;
  header.height = image.height;
  header.channels = image.channels;
  header.channel_names = image.channel_names;
  header.alpha_channel = image.alpha_channel;
  header.x = image.x;
  header.y = image.y;
  header.full_width = image.full_width;
  header.full_height = image.full_height;
  header.metadata = FileMetadata(image);
  if (!texture_format.empty()) header.metadata.emplace_back("textureformat", texture_format);
  if (!options.compression.empty())
    header.metadata.emplace_back("compression", options.compression);

  // Open the temporary; the writer may change the pixel type to one its format supports.
  const Expected<PixelType> actual = out->Open(temp, header, wanted);
  if (!actual) {
    out.reset();
    RemoveQuietly(temp);
    return Error{what + "the " + format + " writer refused the image (" +
                 std::to_string(image.width) + "x" + std::to_string(image.height) + ", " +
                 std::to_string(image.channels) + " channels): " + actual.error().message};
  }
  const Expected<const Image*> data = FilePixels(image, *actual, options, encoded);
  if (!data) {
    out.reset();
    RemoveQuietly(temp);
    return Error{what + data.error().message};
  }
  Status written = out->Write((*data)->pixels.data());
  out.reset();
  if (!written) {
    RemoveQuietly(temp);
    return Error{what + written.error().message};
  }
  return OkStatus();
}

}  // namespace

std::string_view PixelTypeName(PixelType type) {
  switch (type) {
    case PixelType::uint8:
      return "uint8";
    case PixelType::uint16:
      return "uint16";
    case PixelType::uint32:
      return "uint32";
    case PixelType::half:
      return "half";
    case PixelType::float32:
      return "float";
    case PixelType::float64:
      return "double";
    case PixelType::unknown:
      break;
  }
  return "unknown";
}

bool IsSrgbEncodedType(PixelType type) {
  return type == PixelType::uint8 || type == PixelType::uint16;
}

std::string Image::Meta(std::string_view key) const {
  for (const auto& [k, v] : metadata) {
    if (k == key) return v;
  }
  return {};
}

void Image::SetMeta(std::string_view key, std::string_view value) {
  for (auto& [k, v] : metadata) {
    if (k == key) {
      v = value;
      return;
    }
  }
  metadata.emplace_back(std::string(key), std::string(value));
}

Image MakeImage(int width, int height, int channels) {
  Image image;
  image.width = width;
  image.height = height;
  image.channels = channels;
  image.pixels.assign(static_cast<std::size_t>(width) * height * channels, 0.0f);
  static const char* kNames[] = {"R", "G", "B", "A"};
  if (channels == 1) {
    image.channel_names = {"Y"};
  } else if (channels == 2) {
    image.channel_names = {"Y", "A"};
    image.alpha_channel = 1;
  } else {
    for (int c = 0; c < channels; ++c) {
      image.channel_names.push_back(c < 4 ? kNames[c] : "c" + std::to_string(c));
    }
    if (channels >= 4) image.alpha_channel = 3;
  }
  return image;
}

namespace {

// <the executable's folder>/../share/lensmap: the data of an installed tree (cmake --install),
// or an empty path when the executable is unknown.
fs::path InstalledDataDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec || !exe.has_parent_path()) return {};
  return exe.parent_path().parent_path() / "share" / "lensmap";
}

}  // namespace

Expected<std::string> FindOcioConfig(std::string_view explicit_path) {
  std::error_code ec;
  std::string path;
  std::string origin;
  if (!explicit_path.empty()) {
    path = explicit_path;
    origin = "given";
  } else if (const char* env = std::getenv("OCIO"); env && *env) {
    path = env;
    origin = "named by the OCIO environment variable";
  } else if (const char* data = std::getenv("LENSMAP_DATA_DIR"); data && *data) {
    path = (fs::path(data) / "ocio" / "config.ocio").string();
    origin = "under LENSMAP_DATA_DIR";
  } else if (const fs::path installed = InstalledDataDir() / "ocio" / "config.ocio";
             !installed.empty() && fs::is_regular_file(installed, ec)) {
    path = installed.string();
    origin = "installed with lensmap";
  } else {
    path = (fs::path(LENSMAP_DATA_DIR) / "ocio" / "config.ocio").string();
    origin = "shipped with lensmap";
  }
  if (!fs::is_regular_file(path, ec)) {
    return Error{"OpenColorIO config " + Quote(path) + " (" + origin + ") does not exist"};
  }
  return path;
}

Status ConvertColor(Image& image, std::string_view from, std::string_view to,
                    std::string_view ocio_config) {
  Expected<std::string> config = FindOcioConfig(ocio_config);
  if (!config) return config.error();
  Expected<OCIO::ConstCPUProcessorRcPtr> processor = GetProcessor(*config, from, to);
  if (!processor) return processor.error();
  const std::vector<int> color = ColorChannels(image);
  if (color.empty()) return OkStatus();
  const std::size_t n = static_cast<std::size_t>(image.width) * image.height;
  const std::size_t nc = static_cast<std::size_t>(image.channels);
  // Gather the colour channels into packed RGB (grey as R = G = B), convert, scatter back.
  std::vector<float> rgb(n * 3);
  for (std::size_t i = 0; i < n; ++i) {
    const float* px = image.pixels.data() + i * nc;
    for (int k = 0; k < 3; ++k) rgb[i * 3 + k] = px[color[color.size() == 3 ? k : 0]];
  }
  try {
    OCIO::PackedImageDesc desc(rgb.data(), static_cast<long>(n), 1, 3);
    (*processor)->apply(desc);
  } catch (const std::exception& e) {
    return Error{"OpenColorIO conversion from '" + std::string(from) + "' to '" + std::string(to) +
                 "' failed: " + OneLine(e.what())};
  }
  for (std::size_t i = 0; i < n; ++i) {
    float* px = image.pixels.data() + i * nc;
    for (std::size_t k = 0; k < color.size(); ++k) px[color[k]] = rgb[i * 3 + k];
  }
  return OkStatus();
}

namespace {

// Decodes an integer image from sRGB to scene-linear, as ReadImage describes.
Status DecodeRead(Image& image, const std::string& what, const ReadOptions& options) {
  if (options.decode_srgb && IsSrgbEncodedType(image.source_type) &&
      !SaysLinear(image.Meta("oiio:ColorSpace"))) {
    Status decoded = ConvertColor(image, "sRGB", "linear", options.ocio_config);
    if (!decoded) return Error{what + decoded.error().message};
    image.SetMeta("oiio:ColorSpace", "Linear");
  }
  return OkStatus();
}

// How a file is read: through exr.h (`exr` true), png.h (`png` true), or through the
// OpenImageIO module's reader.
struct Input {
  bool exr = false;
  std::unique_ptr<OiioReader> reader;
  bool png = false;
};

// Opens `path` for reading with lensmap's settings, or explains why it cannot be. A file with
// OpenEXR's magic number is read by exr.h; any other goes to the module (a file named .exr
// that is not one is reported as such when the module is missing).
Expected<Input> OpenInput(const std::string& path) {
  const std::string what = "cannot read " + Quote(path) + ": ";
  if (Status st = CheckInputFile(path, "image file"); !st) return st.error();
  std::error_code ec;
  if (fs::file_size(path, ec) == 0) return Error{what + "the file is empty"};
  if (exr::FileHasMagic(path)) return Input{true, nullptr};
  if (png::FileHasMagic(path)) return Input{false, nullptr, true};
  const Expected<const OiioCodec*> codec = Oiio(what);
  if (!codec) {
    if (exr::IsExrName(path)) {
      return Error{what + "corrupt or not a valid openexr file (\"" + path +
                   "\" is not an OpenEXR file)"};
    }
    if (png::IsPngName(path))
      return Error{what + "corrupt or not a valid png file (Not a PNG file)"};
    return codec.error();
  }
  Expected<std::unique_ptr<OiioReader>> reader = (*codec)->Open(path);
  if (!reader) return reader.error();
  return Input{false, std::move(*reader)};
}

}  // namespace

Expected<Image> ReadImage(const std::string& path, const ReadOptions& options) {
  Expected<Input> in = OpenInput(path);
  if (!in) return in.error();
  const std::string what = "cannot read " + Quote(path) + ": ";
  Image image;
  if (in->exr) {
    Expected<std::vector<Image>> parts =
        exr::Read(path, std::max(options.subimage, 0), options.subimage < 0);
    if (!parts) return parts.error();
    if (options.subimage < 0) {
      return Error{what + "it has no subimage " + std::to_string(options.subimage) + " (it has " +
                   parts->front().Meta("oiio:subimages") + ")"};
    }
    image = std::move(parts->front());
  } else if (in->png) {
    if (options.subimage != 0) {
      return Error{what + "it has no subimage " + std::to_string(options.subimage) + " (it has 1)"};
    }
    Expected<Image> read = png::Read(path, false);
    if (!read) return read.error();
    image = std::move(*read);
  } else {
    if (options.subimage != 0 && !in->reader->Seek(options.subimage)) {
      int count = 1;
      while (in->reader->Seek(count)) ++count;
      return Error{what + "it has no subimage " + std::to_string(options.subimage) + " (it has " +
                   std::to_string(count) + ")"};
    }
    Expected<Image> read = in->reader->Read();
    if (!read) return read.error();
    image = std::move(*read);
  }
  if (Status st = DecodeRead(image, what, options); !st) return st.error();
  return image;
}

Expected<ImageSize> ProbeImage(const std::string& path) {
  Expected<Input> in = OpenInput(path);
  if (!in) return in.error();
  if (in->png) {
    Expected<Image> header = png::Read(path, true);
    if (!header) return header.error();
    return ImageSize{header->width, header->height, header->channels};
  }
  if (!in->exr) return in->reader->Size();
  Expected<std::vector<Image>> parts = exr::Read(path, 0, true);
  if (!parts) return parts.error();
  return ImageSize{parts->front().width, parts->front().height, parts->front().channels};
}

Expected<Image> ReadImageMemory(const std::string& name, const std::string& extension,
                                const unsigned char* data, std::size_t size, int max_side,
                                long long max_texels, const ReadOptions& options) {
  const std::string what = "cannot read " + Quote(name) + ": ";
  if (size == 0) return Error{what + "the image is empty"};
  const auto check_size = [&](int width, int height) -> Status {
    if (width > max_side || height > max_side || (long long)width * height > max_texels)
      return Error{name + ": the image is " + std::to_string(width) + "x" + std::to_string(height) +
                   ", over the limit of " + std::to_string(max_texels) + " texels (" +
                   std::to_string(max_side) + " a side)"};
    return OkStatus();
  };
  Image image;
  if (exr::HasMagic(data, size)) {
    Expected<std::vector<Image>> header = exr::ReadMemory(name, data, size, 0, true);
    if (!header) return header.error();
    if (Status st = check_size(header->front().width, header->front().height); !st)
      return st.error();
    Expected<std::vector<Image>> parts = exr::ReadMemory(name, data, size, 0, false);
    if (!parts) return parts.error();
    image = std::move(parts->front());
  } else if (png::HasMagic(data, size)) {
    Expected<Image> header = png::ReadMemory(name, data, size, true);
    if (!header) return header.error();
    if (Status st = check_size(header->width, header->height); !st) return st.error();
    Expected<Image> read = png::ReadMemory(name, data, size, false);
    if (!read) return read.error();
    image = std::move(*read);
  } else {
    const Expected<const OiioCodec*> codec = Oiio(what);
    if (!codec) return codec.error();
    Expected<std::unique_ptr<OiioReader>> in = (*codec)->OpenMemory(name, extension, data, size);
    if (!in) return in.error();
    const ImageSize s = (*in)->Size();
    if (Status st = check_size(s.width, s.height); !st) return st.error();
    Expected<Image> read = (*in)->Read();
    if (!read) return read.error();
    image = std::move(*read);
  }
  if (Status st = DecodeRead(image, what, options); !st) return st.error();
  return image;
}

Expected<std::vector<Image>> ReadAllSubimages(const std::string& path, const ReadOptions& options) {
  Expected<Input> in = OpenInput(path);
  if (!in) return in.error();
  const std::string what = "cannot read " + Quote(path) + ": ";
  std::vector<Image> images;
  if (in->exr) {
    Expected<std::vector<Image>> parts = exr::Read(path, -1, false);
    if (!parts) return parts.error();
    images = std::move(*parts);
  } else if (in->png) {
    Expected<Image> image = png::Read(path, false);
    if (!image) return image.error();
    images.push_back(std::move(*image));
  } else {
    for (int s = 0; s == 0 || in->reader->Seek(s); ++s) {
      Expected<Image> image = in->reader->Read();
      if (!image) return image.error();
      images.push_back(std::move(*image));
    }
  }
  for (Image& image : images)
    if (Status st = DecodeRead(image, what, options); !st) return st.error();
  return images;
}

void AddImage(OutputTransaction& transaction, const std::string& path, const Image& image,
              const WriteOptions& options) {
  transaction.AddFile(path, [path, &image, options](const std::string& temp) {
    return EncodeImage(path, temp, image, options);
  });
}

Status WriteImage(const std::string& path, const Image& image, const WriteOptions& options) {
  return WriteImages({{path, &image}}, options);
}

Status WriteImages(const std::vector<std::pair<std::string, const Image*>>& files,
                   const WriteOptions& options) {
  OutputTransaction transaction;
  for (const auto& [path, image] : files) AddImage(transaction, path, *image, options);
  return transaction.Commit();
}

}  // namespace lensmap::io
