// lensmap — image and colour I/O through OpenImageIO and OpenColorIO.
#include "io/image.h"
#include "core/files.h"
#include "core/text.h"

#include <OpenColorIO/OpenColorIO.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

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

// OIIO messages may span lines and end with a newline: make them one clean line.
std::string OneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.pop_back();
  return text;
}

PixelType FromTypeDesc(const OIIO::TypeDesc& type) {
  switch (type.basetype) {
    case OIIO::TypeDesc::UINT8:
      return PixelType::uint8;
    case OIIO::TypeDesc::UINT16:
      return PixelType::uint16;
    case OIIO::TypeDesc::UINT32:
      return PixelType::uint32;
    case OIIO::TypeDesc::HALF:
      return PixelType::half;
    case OIIO::TypeDesc::FLOAT:
      return PixelType::float32;
    case OIIO::TypeDesc::DOUBLE:
      return PixelType::float64;
    default:
      return PixelType::unknown;
  }
}

OIIO::TypeDesc ToTypeDesc(PixelType type) {
  switch (type) {
    case PixelType::uint8:
      return OIIO::TypeDesc::UINT8;
    case PixelType::uint16:
      return OIIO::TypeDesc::UINT16;
    case PixelType::uint32:
      return OIIO::TypeDesc::UINT32;
    case PixelType::half:
      return OIIO::TypeDesc::HALF;
    case PixelType::float64:
      return OIIO::TypeDesc::DOUBLE;
    case PixelType::float32:
    case PixelType::unknown:
      break;
  }
  return OIIO::TypeDesc::FLOAT;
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

// Indices of the channels that carry colour: up to three non-alpha channels.
std::vector<int> ColorChannels(const Image& image) {
  std::vector<int> result;
  for (int c = 0; c < image.channels && result.size() < 3; ++c) {
    if (c != image.alpha_channel) result.push_back(c);
  }
  if (result.size() == 2) result.resize(1);  // e.g. Y + depth: treat the first as grey
  return result;
}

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
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(format_key);
  if (!out) {
    OIIO::geterror();  // clear
    return Error{what + "no image format is known for the extension '" + p.extension().string() +
                 "' (use .exr, .hdr, .png, .tif, .jpg...)"};
  }
  const std::string format = out->format_name();
  const bool has_alpha = image.alpha_channel >= 0 || image.channels == 2 || image.channels == 4;
  if (has_alpha && !out->supports("alpha")) {
    return Error{what + "the " + format + " format cannot store the alpha channel of this " +
                 std::to_string(image.channels) + "-channel image (use .exr, .png or .tif)"};
  }
  if (image.channels > 4 && !out->supports("nchannels")) {
    return Error{what + "the " + format + " format cannot store " + std::to_string(image.channels) +
                 " channels (use .exr or .tif)"};
  }

  // Describe the file.
  PixelType wanted =
      options.pixel_type == PixelType::unknown ? image.source_type : options.pixel_type;
  if (wanted == PixelType::unknown) wanted = PixelType::float32;
  OIIO::ImageSpec spec(image.width, image.height, image.channels, ToTypeDesc(wanted));
  if (static_cast<int>(image.channel_names.size()) == image.channels) {
    spec.channelnames = image.channel_names;
  }
  spec.alpha_channel = image.alpha_channel;
  spec.x = image.x;
  spec.y = image.y;
  spec.full_x = 0;
  spec.full_y = 0;
  spec.full_width = image.full_width > 0 ? image.full_width : image.width;
  spec.full_height = image.full_height > 0 ? image.full_height : image.height;
  if (has_alpha) spec.attribute("oiio:UnassociatedAlpha", 1);  // alpha is written as stored
  for (const auto& [key, value] : image.metadata) {
    if (CopyableMetadata(key)) spec.attribute(key, value);
  }
  spec.attribute("Software", std::string("lensmap ") + LENSMAP_VERSION);
  std::string texture_format;
  if (options.envmap == EnvmapKind::latlong) {
    texture_format = "LatLong Environment";
  } else if (options.envmap == EnvmapKind::cube) {
    texture_format = "CubeFace Environment";
  } else {
    std::string tf = image.Meta("textureformat");
    if (tf == "LatLong Environment" || tf == "CubeFace Environment") texture_format = tf;
  }
  if (!texture_format.empty()) spec.attribute("textureformat", texture_format);
  if (!options.compression.empty()) spec.attribute("compression", options.compression);

  // Open the temporary; the writer may change the pixel type to one its format supports.
  if (!out->open(temp, spec)) {
    std::string msg = OneLine(out->geterror());
    out.reset();
    RemoveQuietly(temp);
    return Error{what + "the " + format + " writer refused the image (" +
                 std::to_string(image.width) + "x" + std::to_string(image.height) + ", " +
                 std::to_string(image.channels) + " channels): " + msg};
  }
  const PixelType actual = FromTypeDesc(out->spec().format);
  const Image* data = &image;
  Image encoded;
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
    Status converted = ConvertColor(encoded, "linear", "sRGB", options.ocio_config);
    if (!converted) {
      out.reset();
      RemoveQuietly(temp);
      return Error{what + converted.error().message};
    }
  }
  bool ok = out->write_image(OIIO::TypeFloat, data->pixels.data());
  ok = out->close() && ok;
  std::string msg = ok ? "" : OneLine(out->geterror());
  out.reset();
  if (!ok) {
    RemoveQuietly(temp);
    return Error{what + msg};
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

Expected<std::string> FindOcioConfig(std::string_view explicit_path) {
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
  } else {
    path = (fs::path(LENSMAP_DATA_DIR) / "ocio" / "config.ocio").string();
    origin = "shipped with lensmap";
  }
  std::error_code ec;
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

// Reads the current subimage of an open input into an Image.
Expected<Image> ReadCurrent(OIIO::ImageInput& in, const std::string& path, int subimage,
                            const ReadOptions& options) {
  const std::string what = "cannot read " + Quote(path) + ": ";
  const OIIO::ImageSpec& spec = in.spec();
  if (spec.deep) return Error{what + "deep images are not supported"};
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    return Error{what + "the image is empty"};
  }
  if (spec.depth > 1) return Error{what + "volume images are not supported"};
  Image image;
  image.width = spec.width;
  image.height = spec.height;
  image.channels = spec.nchannels;
  image.channel_names = spec.channelnames;
  image.channel_names.resize(spec.nchannels);
  image.alpha_channel = spec.alpha_channel;
  image.source_type = FromTypeDesc(spec.format);
  image.x = spec.x - spec.full_x;
  image.y = spec.y - spec.full_y;
  image.full_width = spec.full_width;
  image.full_height = spec.full_height;
  image.source_format = in.format_name();
  for (const OIIO::ParamValue& p : spec.extra_attribs) {
    image.metadata.emplace_back(p.name().string(), p.get_string());
  }
  image.pixels.resize(static_cast<std::size_t>(image.width) * image.height * image.channels);
  if (!in.read_image(subimage, 0, 0, spec.nchannels, OIIO::TypeFloat, image.pixels.data()) ||
      in.has_error()) {
    return Error{what + "corrupt or truncated image data (" + OneLine(in.geterror()) + ")"};
  }
  if (options.decode_srgb && IsSrgbEncodedType(image.source_type) &&
      !SaysLinear(image.Meta("oiio:ColorSpace"))) {
    Status decoded = ConvertColor(image, "sRGB", "linear", options.ocio_config);
    if (!decoded) return Error{what + decoded.error().message};
    image.SetMeta("oiio:ColorSpace", "Linear");
  }
  return image;
}

// The OIIO format that reads files with extension `ext` (".exr"), or "" when none does.
std::string FormatForExtension(std::string ext) {
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext.empty()) return {};
  // "openexr:exr,sxr,mxr;tiff:tif,tiff,...;..."
  const std::string list = OIIO::get_string_attribute("extension_list");
  std::size_t pos = 0;
  while (pos < list.size()) {
    std::size_t end = list.find(';', pos);
    if (end == std::string::npos) end = list.size();
    const std::string entry = list.substr(pos, end - pos);
    const std::size_t colon = entry.find(':');
    if (colon != std::string::npos) {
      const std::string exts = "," + entry.substr(colon + 1) + ",";
      if (exts.find("," + ext + ",") != std::string::npos) return entry.substr(0, colon);
    }
    pos = end + 1;
  }
  return {};
}

// Opens `path` for reading with lensmap's settings, or explains why it cannot be.
Expected<std::unique_ptr<OIIO::ImageInput>> OpenInput(const std::string& path) {
  const std::string what = "cannot read " + Quote(path) + ": ";
  if (Status st = CheckInputFile(path, "image file"); !st) return st.error();
  std::error_code ec;
  if (fs::file_size(path, ec) == 0) return Error{what + "the file is empty"};
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);  // keep alpha as stored, no premultiply
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path, &config);
  if (!in) {
    std::string msg = OneLine(OIIO::geterror());
    // A reader for the extension exists: the file is damaged; otherwise the format is unknown.
    std::string format = FormatForExtension(fs::path(path).extension().string());
    if (format.empty()) {
      return Error{what + "unsupported or unrecognised image format (" + msg + ")"};
    }
    return Error{what + "corrupt or not a valid " + format + " file (" + msg + ")"};
  }
  return in;
}

}  // namespace

Expected<Image> ReadImage(const std::string& path, const ReadOptions& options) {
  Expected<std::unique_ptr<OIIO::ImageInput>> in = OpenInput(path);
  if (!in) return in.error();
  if (options.subimage != 0 && !(*in)->seek_subimage(options.subimage, 0)) {
    int count = 1;
    while ((*in)->seek_subimage(count, 0)) ++count;
    return Error{"cannot read " + Quote(path) + ": it has no subimage " +
                 std::to_string(options.subimage) + " (it has " + std::to_string(count) + ")"};
  }
  return ReadCurrent(**in, path, options.subimage, options);
}

Expected<ImageSize> ProbeImage(const std::string& path) {
  Expected<std::unique_ptr<OIIO::ImageInput>> in = OpenInput(path);
  if (!in) return in.error();
  const OIIO::ImageSpec& spec = (*in)->spec();
  return ImageSize{spec.width, spec.height, spec.nchannels};
}

Expected<Image> ReadImageMemory(const std::string& name, const std::string& extension,
                                const unsigned char* data, std::size_t size, int max_side,
                                long long max_texels, const ReadOptions& options) {
  const std::string what = "cannot read " + Quote(name) + ": ";
  if (size == 0) return Error{what + "the image is empty"};
  OIIO::Filesystem::IOMemReader proxy(data, size);
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);  // keep alpha as stored, no premultiply
  OIIO::Filesystem::IOProxy* proxy_ptr = &proxy;
  config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy_ptr);
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open("embedded" + extension, &config);
  if (!in) {
    const std::string format = FormatForExtension(extension);
    return Error{what + "corrupt or not a valid " + (format.empty() ? "image" : format) + " (" +
                 OneLine(OIIO::geterror()) + ")"};
  }
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width > max_side || spec.height > max_side ||
      (long long)spec.width * spec.height > max_texels)
    return Error{name + ": the image is " + std::to_string(spec.width) + "x" +
                 std::to_string(spec.height) + ", over the limit of " + std::to_string(max_texels) +
                 " texels (" + std::to_string(max_side) + " a side)"};
  return ReadCurrent(*in, name, 0, options);
}

Expected<std::vector<Image>> ReadAllSubimages(const std::string& path, const ReadOptions& options) {
  Expected<std::unique_ptr<OIIO::ImageInput>> in = OpenInput(path);
  if (!in) return in.error();
  std::vector<Image> images;
  for (int s = 0; s == 0 || (*in)->seek_subimage(s, 0); ++s) {
    Expected<Image> image = ReadCurrent(**in, path, s, options);
    if (!image) return image.error();
    images.push_back(std::move(*image));
  }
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
