// lensmap io — OpenEXR through OpenEXR's C++ API (see exr.h).
#include "io/exr.h"

#include <Imath/half.h>
#include <OpenEXR/ImfBoxAttribute.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfChromaticitiesAttribute.h>
#include <OpenEXR/ImfCompressionAttribute.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfEnvmapAttribute.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfStringVectorAttribute.h>
#include <OpenEXR/ImfTestFile.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfTiledInputPart.h>
#include <OpenEXR/ImfVecAttribute.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>

#include "core/text.h"

namespace lensmap::io::exr {

namespace {

constexpr unsigned char kMagic[4] = {0x76, 0x2f, 0x31, 0x01};
// Images beyond this many bytes of float pixels are refused before allocation (OIIO 2.4's
// default limit, limits:imagesize_MB = 32 GiB).
constexpr double kMaxPixelBytes = 32.0 * 1024 * 1024 * 1024;

bool IEquals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

// One line: OpenEXR's messages may span lines.
std::string OneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.pop_back();
  return text;
}

// OpenEXR's thread pool sized as OIIO 2.4 sizes it (exr_threads 0: every core), once.
void InitThreads() {
  static std::once_flag once;
  std::call_once(once, [] {
    Imf::setGlobalThreadCount(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  });
}

// Bytes held in memory as an OpenEXR input stream.
class MemoryStream final : public Imf::IStream {
 public:
  MemoryStream(const std::string& name, const unsigned char* data, std::size_t size)
      : Imf::IStream(name.c_str()), data_(data), size_(size) {}
  bool read(char c[], int n) override {
    if (n < 0 || static_cast<std::size_t>(n) > size_ - pos_)
      throw Iex::IoExc("Unexpected end of file.");
    std::memcpy(c, data_ + pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return pos_ < size_;
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = std::min<uint64_t>(pos, size_); }

 private:
  const unsigned char* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

// A file as an OpenEXR input stream, reporting a short read as OIIO's stream did ("Unexpected
// end of file.").
class FileStream final : public Imf::IStream {
 public:
  explicit FileStream(const std::string& path)
      : Imf::IStream(path.c_str()), in_(path, std::ios::binary) {
    if (!in_) throw Iex::IoExc("File input failed.");
  }
  bool read(char c[], int n) override {
    if (!in_.read(c, n) || in_.gcount() != n) throw Iex::IoExc("Unexpected end of file.");
    return true;
  }
  uint64_t tellg() override { return static_cast<uint64_t>(in_.tellg()); }
  void seekg(uint64_t pos) override {
    in_.clear();
    if (!in_.seekg(static_cast<std::streamoff>(pos))) throw Iex::IoExc("File input failed.");
  }
  void clear() override { in_.clear(); }

 private:
  std::ifstream in_;
};

// A channel as OIIO 2.4 orders them: by layer (the name up to and with its last dot), then by
// the rank of its last part in OIIO's list of known names (any case), then by that last part.
struct ChannelOrder {
  std::string name;
  std::string layer;
  std::string suffix;
  int special = 0;
  bool alpha = false;
  Imf::PixelType type = Imf::HALF;
};

std::vector<ChannelOrder> OrderChannels(const Imf::ChannelList& list) {
  std::vector<ChannelOrder> out;
  for (auto it = list.begin(); it != list.end(); ++it) {
    ChannelOrder c;
    c.name = it.name();
    const std::size_t dot = c.name.find_last_of('.');
    c.layer = dot == std::string::npos ? std::string() : c.name.substr(0, dot + 1);
    c.type = it.channel().type;
    c.suffix = dot == std::string::npos ? c.name : c.name.substr(dot + 1);
    c.alpha = IEquals(c.suffix, "A") || IEquals(c.suffix, "Alpha");
    out.push_back(std::move(c));
  }
  // Within a layer: OIIO's list of known names, or another when the layer holds X and Y or Z (a
  // position or normal: X, Y, Z follow the colours, and Z is no depth).
  static constexpr std::string_view kSpecial[] = {
      "R",     "Red", "G",  "Green", "B",  "Blue", "Y",  "real", "imag",  "A",
      "Alpha", "AR",  "RA", "AG",    "GA", "AB",   "BA", "Z",    "Depth", "Zback"};
  static constexpr std::string_view kSpecialXyz[] = {
      "R", "Red",   "G",  "Green", "B",  "Blue", "X",  "Y",  "Z",     "real", "imag",
      "A", "Alpha", "AR", "RA",    "AG", "GA",   "AB", "BA", "Depth", "Zback"};
  const auto has = [&out](const std::string& layer, std::string_view suffix) {
    return std::any_of(out.begin(), out.end(), [&](const ChannelOrder& c) {
      return c.layer == layer && IEquals(c.suffix, suffix);
    });
  };
  for (ChannelOrder& c : out) {
    const bool xyz = has(c.layer, "X") && (has(c.layer, "Y") || has(c.layer, "Z"));
    const auto rank = [&c](const auto& list) {
      for (std::size_t k = 0; k < std::size(list); ++k)
        if (IEquals(c.suffix, list[k])) return static_cast<int>(k);
      return 10000;
    };
    c.special = xyz ? rank(kSpecialXyz) : rank(kSpecial);
  }
  std::sort(out.begin(), out.end(), [](const ChannelOrder& a, const ChannelOrder& b) {
    if (a.layer != b.layer) return a.layer < b.layer;
    if (a.special != b.special) return a.special < b.special;
    return a.suffix < b.suffix;
  });
  return out;
}

PixelType FromImf(Imf::PixelType type) {
  switch (type) {
    case Imf::HALF:
      return PixelType::half;
    case Imf::FLOAT:
      return PixelType::float32;
    case Imf::UINT:
      return PixelType::uint32;
    default:
      return PixelType::unknown;
  }
}

// Text of a number as OIIO 2.4 prints a float or double attribute.
std::string Number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

template <class T>
std::string Numbers(const T* v, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) {
    if (i) out += ", ";
    if constexpr (std::is_integral_v<T>) {
      out += std::to_string(v[i]);
    } else {
      out += Number(static_cast<double>(v[i]));
    }
  }
  return out;
}

// The header's attribute as OIIO's text, or nothing for a type OIIO does not report.
bool AttributeText(const Imf::Attribute& a, std::string& text) {
  if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&a)) {
    text = s->value();
  } else if (const auto* i = dynamic_cast<const Imf::IntAttribute*>(&a)) {
    text = std::to_string(i->value());
  } else if (const auto* f = dynamic_cast<const Imf::FloatAttribute*>(&a)) {
    text = Number(f->value());
  } else if (const auto* d = dynamic_cast<const Imf::DoubleAttribute*>(&a)) {
    text = Number(d->value());
  } else if (const auto* v2i = dynamic_cast<const Imf::V2iAttribute*>(&a)) {
    text = Numbers(&v2i->value().x, 2);
  } else if (const auto* v2f = dynamic_cast<const Imf::V2fAttribute*>(&a)) {
    text = Numbers(&v2f->value().x, 2);
  } else if (const auto* v2d = dynamic_cast<const Imf::V2dAttribute*>(&a)) {
    text = Numbers(&v2d->value().x, 2);
  } else if (const auto* v3i = dynamic_cast<const Imf::V3iAttribute*>(&a)) {
    text = Numbers(&v3i->value().x, 3);
  } else if (const auto* v3f = dynamic_cast<const Imf::V3fAttribute*>(&a)) {
    text = Numbers(&v3f->value().x, 3);
  } else if (const auto* v3d = dynamic_cast<const Imf::V3dAttribute*>(&a)) {
    text = Numbers(&v3d->value().x, 3);
  } else if (const auto* b2i = dynamic_cast<const Imf::Box2iAttribute*>(&a)) {
    const int v[4] = {b2i->value().min.x, b2i->value().min.y, b2i->value().max.x,
                      b2i->value().max.y};
    text = Numbers(v, 4);
  } else if (const auto* b2f = dynamic_cast<const Imf::Box2fAttribute*>(&a)) {
    const float v[4] = {b2f->value().min.x, b2f->value().min.y, b2f->value().max.x,
                        b2f->value().max.y};
    text = Numbers(v, 4);
  } else if (const auto* m33f = dynamic_cast<const Imf::M33fAttribute*>(&a)) {
    text = Numbers(&m33f->value()[0][0], 9);
  } else if (const auto* m44f = dynamic_cast<const Imf::M44fAttribute*>(&a)) {
    text = Numbers(&m44f->value()[0][0], 16);
  } else if (const auto* m33d = dynamic_cast<const Imf::M33dAttribute*>(&a)) {
    text = Numbers(&m33d->value()[0][0], 9);
  } else if (const auto* m44d = dynamic_cast<const Imf::M44dAttribute*>(&a)) {
    text = Numbers(&m44d->value()[0][0], 16);
  } else if (const auto* ch = dynamic_cast<const Imf::ChromaticitiesAttribute*>(&a)) {
    const Imf::Chromaticities& c = ch->value();
    const float v[8] = {c.red.x,  c.red.y,  c.green.x, c.green.y,
                        c.blue.x, c.blue.y, c.white.x, c.white.y};
    text = Numbers(v, 8);
  } else if (const auto* sv = dynamic_cast<const Imf::StringVectorAttribute*>(&a)) {
    text.clear();
    for (const std::string& s : sv->value()) text += (text.empty() ? "" : ", ") + s;
  } else {
    return false;
  }
  return true;
}

// OIIO 2.4's name for an EXR header attribute: "" for the ones it leaves out of the metadata
// (they are the image's layout, or reported apart).
std::string OiioName(const std::string& name) {
  static const std::pair<std::string_view, std::string_view> kNames[] = {
      {"capDate", "DateTime"},
      {"comments", "ImageDescription"},
      {"owner", "Copyright"},
      {"pixelAspectRatio", "PixelAspectRatio"},
      {"xDensity", "XResolution"},
      {"expTime", "ExposureTime"},
      {"aperture", "FNumber"},
      {"version", "openexr:version"},
      {"chunkCount", "openexr:chunkCount"},
      {"maxSamplesPerPixel", "openexr:maxSamplesPerPixel"},
      {"dwaCompressionLevel", "openexr:dwaCompressionLevel"},
      {"channels", ""},
      {"compression", ""},
      {"dataWindow", ""},
      {"displayWindow", ""},
      {"envmap", ""},
      {"tiledesc", ""},
      {"tiles", ""},
      {"lineOrder", ""},
      {"type", ""},
  };
  for (const auto& [exr, oiio] : kNames)
    if (name == exr) return std::string(oiio);
  return name;
}

const char* CompressionName(Imf::Compression c) {
  switch (c) {
    case Imf::NO_COMPRESSION:
      return "none";
    case Imf::RLE_COMPRESSION:
      return "rle";
    case Imf::ZIPS_COMPRESSION:
      return "zips";
    case Imf::ZIP_COMPRESSION:
      return "zip";
    case Imf::PIZ_COMPRESSION:
      return "piz";
    case Imf::PXR24_COMPRESSION:
      return "pxr24";
    case Imf::B44_COMPRESSION:
      return "b44";
    case Imf::B44A_COMPRESSION:
      return "b44a";
    case Imf::DWAA_COMPRESSION:
      return "dwaa";
    case Imf::DWAB_COMPRESSION:
      return "dwab";
    default:
      return nullptr;
  }
}

// Sets (replaces) a metadata entry, keeping its place.
void Set(Image& image, const std::string& key, const std::string& value) {
  for (auto& [k, v] : image.metadata) {
    if (k == key) {
      v = value;
      return;
    }
  }
  image.metadata.emplace_back(key, value);
}

// The image a part's header describes (no pixels yet): sizes, windows, channels, metadata.
Expected<Image> FromHeader(const Imf::Header& header, int parts, const std::string& what) {
  const Imath::Box2i& dw = header.dataWindow();
  const Imath::Box2i& disp = header.displayWindow();
  Image image;
  image.width = dw.max.x - dw.min.x + 1;
  image.height = dw.max.y - dw.min.y + 1;
  image.x = dw.min.x - disp.min.x;
  image.y = dw.min.y - disp.min.y;
  image.full_width = disp.max.x - disp.min.x + 1;
  image.full_height = disp.max.y - disp.min.y + 1;
  image.source_format = "openexr";
  const std::vector<ChannelOrder> channels = OrderChannels(header.channels());
  image.channels = static_cast<int>(channels.size());
  if (image.channels == 0)
    return Error{what + "corrupt or not a valid openexr file (No channels found)"};
  PixelType type = FromImf(channels[0].type);
  for (const ChannelOrder& c : channels) {
    if (image.alpha_channel < 0 && c.alpha)
      image.alpha_channel = static_cast<int>(image.channel_names.size());
    image.channel_names.push_back(c.name);
    if (FromImf(c.type) != type) type = PixelType::float32;  // mixed: read as float
  }
  image.source_type = type;

  // Metadata, in OIIO 2.4's order and words.
  Set(image, "oiio:ColorSpace", "Linear");
  const bool tiled = header.hasTileDescription() && header.type() != Imf::SCANLINEIMAGE;
  const Imf::LevelMode levels = tiled ? header.tileDescription().mode : Imf::ONE_LEVEL;
  if (levels != Imf::ONE_LEVEL)
    Set(image, "openexr:roundingmode", std::to_string(header.tileDescription().roundingMode));
  if (const auto* env = header.findTypedAttribute<Imf::EnvmapAttribute>("envmap")) {
    const bool cube = env->value() == Imf::ENVMAP_CUBE;
    Set(image, "textureformat", cube ? "CubeFace Environment" : "LatLong Environment");
    if (!cube) Set(image, "oiio:updirection", "y");
    Set(image, "oiio:sampleborder", "1");
  } else if (tiled && levels == Imf::MIPMAP_LEVELS) {
    Set(image, "textureformat", "Plain Texture");
  }
  if (const char* comp = CompressionName(header.compression())) Set(image, "compression", comp);
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string name = OiioName(it.name());
    std::string text;
    if (!name.empty() && AttributeText(it.attribute(), text)) Set(image, name, text);
  }
  if (const auto* xd = header.findTypedAttribute<Imf::FloatAttribute>("xDensity");
      xd && xd->value() != 0.0f) {
    const auto* par = header.findTypedAttribute<Imf::FloatAttribute>("pixelAspectRatio");
    const float aspect = par ? par->value() : 0.0f;
    Set(image, "YResolution", Number(xd->value() * (aspect != 0.0f ? aspect : 1.0f)));
    Set(image, "ResolutionUnit", "in");
  }
  if (header.hasName()) Set(image, "oiio:subimagename", header.name());
  Set(image, "oiio:subimages", std::to_string(parts));
  return image;
}

// Reads the pixels of part `part` into `image` (FromHeader's), as float.
void ReadPixels(Imf::MultiPartInputFile& file, int part, Image& image) {
  const Imf::Header& header = file.header(part);
  const Imath::Box2i dw = header.dataWindow();
  const std::size_t nc = static_cast<std::size_t>(image.channels);
  image.pixels.assign(static_cast<std::size_t>(image.width) * image.height * nc, 0.0f);
  // uint channels are read as such, then normalised as OIIO does (u / (2^32 - 1) in double).
  std::vector<std::uint32_t> uints;
  Imf::FrameBuffer fb;
  const std::size_t xs = nc * sizeof(float), ys = xs * static_cast<std::size_t>(image.width);
  for (std::size_t c = 0; c < nc; ++c) {
    const Imf::Channel& ch = header.channels()[image.channel_names[c].c_str()];
    if (ch.xSampling != 1 || ch.ySampling != 1)
      throw Iex::InputExc("subsampled channels are not supported");
    if (ch.type == Imf::UINT) {
      if (uints.empty()) uints.assign(image.pixels.size(), 0);
      fb.insert(image.channel_names[c], Imf::Slice::Make(Imf::UINT, uints.data() + c, dw, xs, ys));
    } else {
      fb.insert(image.channel_names[c],
                Imf::Slice::Make(Imf::FLOAT, image.pixels.data() + c, dw, xs, ys));
    }
  }
  const bool tiled = header.hasTileDescription() && header.type() != Imf::SCANLINEIMAGE;
  if (tiled) {
    Imf::TiledInputPart in(file, part);
    in.setFrameBuffer(fb);
    in.readTiles(0, in.numXTiles(0) - 1, 0, in.numYTiles(0) - 1, 0, 0);
  } else {
    Imf::InputPart in(file, part);
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
  }
  if (uints.empty()) return;
  const double scale = 1.0 / std::numeric_limits<std::uint32_t>::max();
  for (std::size_t c = 0; c < nc; ++c) {
    if (header.channels()[image.channel_names[c].c_str()].type != Imf::UINT) continue;
    for (std::size_t i = c; i < image.pixels.size(); i += nc)
      image.pixels[i] = static_cast<float>(uints[i] * scale);
  }
}

Expected<std::vector<Image>> ReadStream(Imf::IStream& stream, const std::string& path, int subimage,
                                        bool header_only) {
  const std::string what = "cannot read " + Quote(path) + ": ";
  InitThreads();
  std::unique_ptr<Imf::MultiPartInputFile> file;
  try {
    if (!Imf::isOpenExrFile(stream))
      return Error{what + "corrupt or not a valid openexr file (\"" + path +
                   "\" is not an OpenEXR file)"};
    stream.seekg(0);
    file = std::make_unique<Imf::MultiPartInputFile>(stream);
  } catch (const std::exception& e) {
    return Error{what + "corrupt or not a valid openexr file (OpenEXR exception: " +
                 OneLine(e.what()) + ")"};
  }
  const int parts = file->parts();
  if (subimage >= parts)
    return Error{what + "it has no subimage " + std::to_string(subimage) + " (it has " +
                 std::to_string(parts) + ")"};
  std::vector<Image> images;
  for (int part = subimage < 0 ? 0 : subimage; part < (subimage < 0 ? parts : subimage + 1);
       ++part) {
    const Imf::Header& header = file->header(part);
    Expected<Image> image = FromHeader(header, parts, what);
    if (!image) return image.error();
    if (header_only) {
      images.push_back(std::move(*image));
      continue;
    }
    if (header.type() == Imf::DEEPSCANLINE || header.type() == Imf::DEEPTILE)
      return Error{what + "deep images are not supported"};
    if (image->width <= 0 || image->height <= 0) return Error{what + "the image is empty"};
    if (double(image->width) * image->height * image->channels * sizeof(float) > kMaxPixelBytes)
      return Error{what + "the image is " + std::to_string(image->width) + "x" +
                   std::to_string(image->height) + " with " + std::to_string(image->channels) +
                   " channels, over 32 GiB of pixels"};
    try {
      ReadPixels(*file, part, *image);
    } catch (const std::exception& e) {
      return Error{what + "corrupt or truncated image data (Failed OpenEXR read: " +
                   OneLine(e.what()) + ")"};
    }
    images.push_back(std::move(*image));
  }
  return images;
}

// OIIO's text of the local time, as it fills in a missing DateTime ("2024:01:31 12:00:00").
std::string Now() {
  const std::time_t t = std::time(nullptr);
  std::tm local{};
  localtime_r(&t, &local);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y:%m:%d %H:%M:%S", &local);
  return buf;
}

// The header attribute of metadata `key` = `value`: lensmap's numbers as OpenEXR numbers (int,
// double, float), the rest as strings (and a number whose text does not parse as one).
void InsertAttribute(Imf::Header& header, const std::string& name, const std::string& key,
                     const std::string& value) {
  enum class Kind { text, integer, real, single };
  static const std::pair<std::string_view, Kind> kNumeric[] = {
      {"lensmap:spp", Kind::integer},
      {"lensmap:render_seconds", Kind::real},
      {"lensmap:heatmap_scale_deg", Kind::single},
  };
  Kind kind = Kind::text;
  for (const auto& [k, v] : kNumeric)
    if (key == k) kind = v;
  char* end = nullptr;
  if (kind == Kind::integer) {
    const long n = std::strtol(value.c_str(), &end, 10);
    if (!value.empty() && *end == '\0' && n >= std::numeric_limits<int>::min() &&
        n <= std::numeric_limits<int>::max())
      return header.insert(name, Imf::IntAttribute(int(n)));
  } else if (kind != Kind::text) {
    const double x = std::strtod(value.c_str(), &end);
    if (!value.empty() && *end == '\0') {
      if (kind == Kind::real) return header.insert(name, Imf::DoubleAttribute(x));
      return header.insert(name, Imf::FloatAttribute(float(x)));
    }
  }
  header.insert(name, Imf::StringAttribute(value));
}

// OIIO 2.4's EXR names of image.h's metadata keys.
std::string ExrName(const std::string& key) {
  if (key == "DateTime") return "capDate";
  if (key == "ImageDescription") return "comments";
  if (key == "Copyright") return "owner";
  return key;
}

// The compression named as OIIO names it ("zip", "dwaa:45"), and its level (0 = default).
Expected<std::pair<Imf::Compression, int>> ParseCompression(const std::string& text) {
  std::string name = text.empty() ? "zip" : text;
  int level = 0;
  if (const std::size_t colon = name.find(':'); colon != std::string::npos) {
    level = std::atoi(name.c_str() + colon + 1);
    name.resize(colon);
  }
  static constexpr Imf::Compression kAll[] = {
      Imf::NO_COMPRESSION,   Imf::RLE_COMPRESSION,   Imf::ZIPS_COMPRESSION, Imf::ZIP_COMPRESSION,
      Imf::PIZ_COMPRESSION,  Imf::PXR24_COMPRESSION, Imf::B44_COMPRESSION,  Imf::B44A_COMPRESSION,
      Imf::DWAA_COMPRESSION, Imf::DWAB_COMPRESSION};
  for (Imf::Compression c : kAll)
    if (IEquals(name, CompressionName(c))) return std::make_pair(c, level);
  return Error{"unknown OpenEXR compression '" + text +
               "' (none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa, dwab)"};
}

// Channel names as OIIO's EXR writer fixes them: an empty or repeated name becomes
// "channelN" (N its index).
std::vector<std::string> FileChannelNames(const Image& image) {
  static const char* kDefault[] = {"R", "G", "B", "A"};
  std::vector<std::string> names;
  for (int c = 0; c < image.channels; ++c) {
    std::string n = static_cast<int>(image.channel_names.size()) == image.channels
                        ? image.channel_names[c]
                        : (c < 4 ? kDefault[c] : "channel" + std::to_string(c));
    if (n.empty() || std::find(names.begin(), names.end(), n) != names.end())
      n = "channel" + std::to_string(c);
    names.push_back(std::move(n));
  }
  return names;
}

}  // namespace

bool IsExrName(std::string_view path_or_format) {
  if (IEquals(path_or_format, "openexr") || IEquals(path_or_format, "exr")) return true;
  const std::size_t dot = path_or_format.find_last_of('.');
  const std::size_t slash = path_or_format.find_last_of('/');
  if (dot == std::string_view::npos || (slash != std::string_view::npos && dot < slash))
    return false;
  const std::string_view ext = path_or_format.substr(dot + 1);
  return IEquals(ext, "exr") || IEquals(ext, "sxr") || IEquals(ext, "mxr");
}

bool HasMagic(const unsigned char* data, std::size_t size) {
  return size >= sizeof kMagic && std::memcmp(data, kMagic, sizeof kMagic) == 0;
}

bool FileHasMagic(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char head[sizeof kMagic] = {};
  in.read(reinterpret_cast<char*>(head), sizeof head);
  return in.gcount() == sizeof head && HasMagic(head, sizeof head);
}

Expected<std::vector<Image>> Read(const std::string& path, int subimage, bool header_only) {
  std::unique_ptr<FileStream> stream;
  try {
    stream = std::make_unique<FileStream>(path);
  } catch (const std::exception& e) {
    return Error{"cannot read " + Quote(path) + ": " + OneLine(e.what())};
  }
  return ReadStream(*stream, path, subimage, header_only);
}

Expected<std::vector<Image>> ReadMemory(const std::string& name, const unsigned char* data,
                                        std::size_t size, int subimage, bool header_only) {
  MemoryStream stream(name, data, size);
  return ReadStream(stream, name, subimage, header_only);
}

PixelType FileType(PixelType wanted) {
  switch (wanted) {
    case PixelType::uint8:
    case PixelType::uint16:
    case PixelType::half:
      return PixelType::half;
    case PixelType::uint32:
      return PixelType::uint32;
    default:
      return PixelType::float32;
  }
}

Status Write(const std::string& what, const std::string& temp, const Image& image, PixelType type,
             const std::vector<std::pair<std::string, std::string>>& attributes,
             const std::string& texture_format, const std::string& compression) {
  const auto refused = [&](const std::string& msg) {
    return Error{what + "the openexr writer refused the image (" + std::to_string(image.width) +
                 "x" + std::to_string(image.height) + ", " + std::to_string(image.channels) +
                 " channels): " + msg};
  };
  const Expected<std::pair<Imf::Compression, int>> comp = ParseCompression(compression);
  if (!comp) return refused(comp.error().message);
  InitThreads();
  const int full_w = image.full_width > 0 ? image.full_width : image.width;
  const int full_h = image.full_height > 0 ? image.full_height : image.height;
  const Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(full_w - 1, full_h - 1));
  const Imath::Box2i data(Imath::V2i(image.x, image.y),
                          Imath::V2i(image.x + image.width - 1, image.y + image.height - 1));
  Imf::Header header(display, data, 1.0f, Imath::V2f(0, 0), 1.0f, Imf::INCREASING_Y, comp->first);
  if (comp->second > 0 &&
      (comp->first == Imf::ZIP_COMPRESSION || comp->first == Imf::ZIPS_COMPRESSION))
    header.zipCompressionLevel() = comp->second;
  if (comp->first == Imf::DWAA_COMPRESSION || comp->first == Imf::DWAB_COMPRESSION) {
    const float level = comp->second > 0 ? float(comp->second) : 45.0f;
    header.dwaCompressionLevel() = level;
    header.insert("dwaCompressionLevel", Imf::FloatAttribute(level));
  }
  const Imf::PixelType file_type = type == PixelType::half     ? Imf::HALF
                                   : type == PixelType::uint32 ? Imf::UINT
                                                               : Imf::FLOAT;
  const std::vector<std::string> names = FileChannelNames(image);
  for (const std::string& n : names) header.channels().insert(n, Imf::Channel(file_type));
  bool dated = false;
  for (const auto& [key, value] : attributes) {
    InsertAttribute(header, ExrName(key), key, value);
    dated = dated || key == "DateTime";
  }
  if (!dated) header.insert("capDate", Imf::StringAttribute(Now()));
  if (!texture_format.empty()) {
    header.insert("textureformat", Imf::StringAttribute(texture_format));
    header.insert("envmap", Imf::EnvmapAttribute(texture_format == "CubeFace Environment"
                                                     ? Imf::ENVMAP_CUBE
                                                     : Imf::ENVMAP_LATLONG));
  }
  header.setType(Imf::SCANLINEIMAGE);

  // Float pixels are written from the image; half and uint ones from a strip of rows converted
  // as OIIO converts them (half: Imath's rounding to nearest even; uint: OIIO's normalised
  // round(clamp(v, 0, 1) * (2^32 - 1)), in double).
  const std::size_t nc = static_cast<std::size_t>(image.channels);
  const std::size_t row = nc * static_cast<std::size_t>(image.width);
  const int strip = file_type == Imf::FLOAT ? image.height : 64;
  std::vector<half> halves(file_type == Imf::HALF ? row * strip : 0);
  std::vector<std::uint32_t> uints(file_type == Imf::UINT ? row * strip : 0);
  const std::size_t size = file_type == Imf::HALF ? sizeof(half) : sizeof(float);
  try {
    Imf::OutputFile out(temp.c_str(), header);
    for (int y0 = 0; y0 < image.height; y0 += strip) {
      const int rows = std::min(strip, image.height - y0);
      const float* src = image.pixels.data() + row * static_cast<std::size_t>(y0);
      const char* base = reinterpret_cast<const char*>(src);
      if (file_type == Imf::HALF) {
        for (std::size_t i = 0; i < row * rows; ++i) halves[i] = half(src[i]);
        base = reinterpret_cast<const char*>(halves.data());
      } else if (file_type == Imf::UINT) {
        const double max = std::numeric_limits<std::uint32_t>::max();
        for (std::size_t i = 0; i < row * rows; ++i) {
          const double v = double(src[i]) * max;
          uints[i] = static_cast<std::uint32_t>(std::clamp(v + (v < 0 ? -0.5 : 0.5), 0.0, max));
        }
        base = reinterpret_cast<const char*>(uints.data());
      }
      Imf::FrameBuffer fb;
      for (std::size_t c = 0; c < nc; ++c) {
        fb.insert(names[c],
                  Imf::Slice::Make(file_type, base + c * size, Imath::V2i(image.x, image.y + y0),
                                   image.width, rows, nc * size, row * size));
      }
      out.setFrameBuffer(fb);
      out.writePixels(rows);
    }
  } catch (const std::exception& e) {
    return refused("OpenEXR exception: " + OneLine(e.what()));
  }
  return OkStatus();
}

}  // namespace lensmap::io::exr
