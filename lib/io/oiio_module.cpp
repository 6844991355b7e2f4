// lensmap io — liblensmap_oiio.so: OpenImageIO's readers and writers behind oiio_module.h. Built
// into the module alone (lib/CMakeLists.txt), never into lensmap_lib.
#include "io/oiio_module.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>

#include "core/text.h"

namespace lensmap::io {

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

// The OIIO format that reads files with extension `ext` (".exr"), or "" when none does.
std::string FormatFor(std::string ext) {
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
      // Appended: GCC 12 warns falsely on "," + std::string, PR 105329.
      std::string exts = ",";
      exts.append(entry, colon + 1);
      exts += ',';
      std::string wanted = ",";
      wanted += ext;
      wanted += ',';
      if (exts.find(wanted) != std::string::npos) return entry.substr(0, colon);
    }
    pos = end + 1;
  }
  return {};
}

std::string Extension(const std::string& path) {
  const std::size_t dot = path.find_last_of('.');
  const std::size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  return path.substr(dot);
}

class Reader final : public OiioReader {
 public:
  Reader(std::unique_ptr<OIIO::ImageInput> in, std::string name,
         std::unique_ptr<OIIO::Filesystem::IOMemReader> proxy)
      : proxy_(std::move(proxy)), in_(std::move(in)), name_(std::move(name)) {}

  ImageSize Size() const override {
    const OIIO::ImageSpec& spec = in_->spec();
    return ImageSize{spec.width, spec.height, spec.nchannels};
  }

  bool Seek(int subimage) override {
    if (!in_->seek_subimage(subimage, 0)) return false;
    subimage_ = subimage;
    return true;
  }

  Expected<Image> Read() override {
    const std::string what = "cannot read " + Quote(name_) + ": ";
    const OIIO::ImageSpec& spec = in_->spec();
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
    image.source_format = in_->format_name();
    for (const OIIO::ParamValue& p : spec.extra_attribs) {
      image.metadata.emplace_back(p.name().string(), p.get_string());
    }
    image.pixels.resize(static_cast<std::size_t>(image.width) * image.height * image.channels);
    if (!in_->read_image(subimage_, 0, 0, spec.nchannels, OIIO::TypeFloat, image.pixels.data()) ||
        in_->has_error()) {
      return Error{what + "corrupt or truncated image data (" + OneLine(in_->geterror()) + ")"};
    }
    return image;
  }

 private:
  std::unique_ptr<OIIO::Filesystem::IOMemReader> proxy_;  // outlives in_
  std::unique_ptr<OIIO::ImageInput> in_;
  std::string name_;
  int subimage_ = 0;
};

class Writer final : public OiioWriter {
 public:
  explicit Writer(std::unique_ptr<OIIO::ImageOutput> out) : out_(std::move(out)) {}

  std::string FormatName() const override { return out_->format_name(); }
  bool Supports(const std::string& feature) const override { return out_->supports(feature); }

  Expected<PixelType> Open(const std::string& temp, const Image& header, PixelType type) override {
    OIIO::ImageSpec spec(header.width, header.height, header.channels, ToTypeDesc(type));
    if (static_cast<int>(header.channel_names.size()) == header.channels) {
      spec.channelnames = header.channel_names;
    }
    spec.alpha_channel = header.alpha_channel;
    spec.x = header.x;
    spec.y = header.y;
    spec.full_x = 0;
    spec.full_y = 0;
    spec.full_width = header.full_width > 0 ? header.full_width : header.width;
    spec.full_height = header.full_height > 0 ? header.full_height : header.height;
    const bool has_alpha =
        header.alpha_channel >= 0 || header.channels == 2 || header.channels == 4;
    if (has_alpha) spec.attribute("oiio:UnassociatedAlpha", 1);  // alpha is written as stored
    for (const auto& [key, value] : header.metadata) spec.attribute(key, value);
    if (!out_->open(temp, spec)) return Error{OneLine(out_->geterror())};
    return FromTypeDesc(out_->spec().format);
  }

  Status Write(const float* pixels) override {
    bool ok = out_->write_image(OIIO::TypeFloat, pixels);
    ok = out_->close() && ok;
    if (!ok) return Error{OneLine(out_->geterror())};
    return OkStatus();
  }

 private:
  std::unique_ptr<OIIO::ImageOutput> out_;
};

class Codec final : public OiioCodec {
 public:
  std::string FormatForExtension(const std::string& ext) const override { return FormatFor(ext); }

  Expected<std::unique_ptr<OiioReader>> Open(const std::string& path) const override {
    const std::string what = "cannot read " + Quote(path) + ": ";
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // keep alpha as stored, no premultiply
    std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path, &config);
    if (!in) {
      std::string msg = OneLine(OIIO::geterror());
      // A reader for the extension exists: the file is damaged; otherwise the format is unknown.
      std::string format = FormatFor(Extension(path));
      if (format.empty()) {
        return Error{what + "unsupported or unrecognised image format (" + msg + ")"};
      }
      return Error{what + "corrupt or not a valid " + format + " file (" + msg + ")"};
    }
    return std::unique_ptr<OiioReader>(std::make_unique<Reader>(std::move(in), path, nullptr));
  }

  Expected<std::unique_ptr<OiioReader>> OpenMemory(const std::string& name,
                                                   const std::string& extension,
                                                   const unsigned char* data,
                                                   std::size_t size) const override {
    auto proxy = std::make_unique<OIIO::Filesystem::IOMemReader>(data, size);
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // keep alpha as stored, no premultiply
    OIIO::Filesystem::IOProxy* proxy_ptr = proxy.get();
    config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy_ptr);
    std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open("embedded" + extension, &config);
    if (!in) {
      const std::string format = FormatFor(extension);
      return Error{"cannot read " + Quote(name) + ": corrupt or not a valid " +
                   (format.empty() ? "image" : format) + " (" + OneLine(OIIO::geterror()) + ")"};
    }
    return std::unique_ptr<OiioReader>(
        std::make_unique<Reader>(std::move(in), name, std::move(proxy)));
  }

  std::unique_ptr<OiioWriter> Create(const std::string& format_key) const override {
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(format_key);
    if (!out) {
      OIIO::geterror();  // clear
      return nullptr;
    }
    return std::make_unique<Writer>(std::move(out));
  }
};

}  // namespace

}  // namespace lensmap::io

extern "C" __attribute__((visibility("default"))) const lensmap::io::OiioCodec* lensmap_oiio_module(
    int version) {
  static const lensmap::io::Codec codec;
  return version == lensmap::io::kOiioModuleVersion ? &codec : nullptr;
}
