// lensmap io — the interface of liblensmap_oiio.so, OpenImageIO's readers and writers for every
// image format other than EXR (exr.h reads and writes EXR without it). image.cpp loads the
// module on first use (module/loader.h); the module is built from oiio_module.cpp alone and
// links OpenImageIO, not lensmap_lib. Only plain types cross: std::string, std::vector, Image,
// Expected, and these classes' virtual calls. No colour conversion happens in the module
// (image.cpp decodes and encodes sRGB through OpenColorIO).
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "core/expected.h"
#include "io/image.h"

namespace lensmap::io {

// Bumped whenever these classes or Image change: a module of another version is not used.
inline constexpr int kOiioModuleVersion = 1;

// An open image file (or image in memory).
class OiioReader {
 public:
  virtual ~OiioReader() = default;
  // The current subimage's size, from its header.
  virtual ImageSize Size() const = 0;
  // Moves to subimage `subimage` (MIP level 0); false when there is none.
  virtual bool Seek(int subimage) = 0;
  // The current subimage as an Image (pixels as stored, as float; no colour conversion).
  // Errors name the file: "cannot read 'x.png': corrupt or truncated image data (...)".
  virtual Expected<Image> Read() = 0;
};

// A file being written, opened by OiioCodec::Create.
class OiioWriter {
 public:
  virtual ~OiioWriter() = default;
  virtual std::string FormatName() const = 0;                   // "png"
  virtual bool Supports(const std::string& feature) const = 0;  // OIIO's "alpha", "nchannels"
  // Opens `temp` for `header` (an Image without pixels: sizes, windows, channel names, alpha;
  // its metadata the attributes to write, OIIO's names) and pixel type `type`. Returns the
  // pixel type the format will store (a writer may change it: PNG has no float). The error
  // text is OIIO's.
  virtual Expected<PixelType> Open(const std::string& temp, const Image& header,
                                   PixelType type) = 0;
  // Writes every pixel (header's layout, float) and closes the file. The error text is OIIO's.
  virtual Status Write(const float* pixels) = 0;
};

class OiioCodec {
 public:
  virtual ~OiioCodec() = default;
  // The OIIO format that reads files with extension `ext` (".tif"), or "" when none does.
  virtual std::string FormatForExtension(const std::string& ext) const = 0;
  // Opens an existing, non-empty file for reading. Errors as ReadImage's (image.h).
  virtual Expected<std::unique_ptr<OiioReader>> Open(const std::string& path) const = 0;
  // Opens `size` bytes (a file of extension `extension`), named `name` in messages.
  virtual Expected<std::unique_ptr<OiioReader>> OpenMemory(const std::string& name,
                                                           const std::string& extension,
                                                           const unsigned char* data,
                                                           std::size_t size) const = 0;
  // A writer for `format_key` (a file name with its extension, or a format name); nullptr
  // when no format is known for it.
  virtual std::unique_ptr<OiioWriter> Create(const std::string& format_key) const = 0;
};

}  // namespace lensmap::io

// The module's entry point: its codec when `version` is kOiioModuleVersion, else nullptr.
extern "C" const lensmap::io::OiioCodec* lensmap_oiio_module(int version);
