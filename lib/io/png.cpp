// lensmap io — PNG through libpng (see png.h).
//
// libpng reports errors by calling OnError, which records the message and longjmps back to the
// setjmp of the libpng call in progress. Those calls live in the small C-style functions below
// (ReadInfo, ReadRows, EncodeRows), which hold no C++ objects and whose locals are not changed
// after setjmp; every buffer they use is allocated by their callers before and freed after.
#include "io/png.h"

#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>

#include "core/text.h"

namespace lensmap::io::png {

namespace {

constexpr unsigned char kSignature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
// Images beyond this many bytes of float pixels are refused before allocation (as exr.cpp does:
// OIIO 2.4's default limit, limits:imagesize_MB = 32 GiB).
constexpr double kMaxPixelBytes = 32.0 * 1024 * 1024 * 1024;
// OIIO's PNG writer's defaults: zlib level 6 ("png:compressionLevel"), the default strategy.
constexpr int kCompressionLevel = 6;

bool IEquals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

// Where libpng's bytes come from or go to, and the first error it reported. Plain data: it is
// used across libpng's longjmp.
struct Stream {
  std::FILE* file = nullptr;
  const unsigned char* data = nullptr;
  std::size_t size = 0;
  std::size_t pos = 0;
  char message[256] = {};
};

void OnError(png_structp png, png_const_charp text) {
  auto* stream = static_cast<Stream*>(png_get_error_ptr(png));
  if (stream->message[0] == '\0')
    std::snprintf(stream->message, sizeof stream->message, "%s", text ? text : "libpng error");
  png_longjmp(png, 1);
}

void OnWarning(png_structp, png_const_charp) {}  // as OIIO: warnings are not reported

void ReadBytes(png_structp png, png_bytep out, std::size_t n) {
  auto* stream = static_cast<Stream*>(png_get_io_ptr(png));
  if (stream->file) {
    if (std::fread(out, 1, n, stream->file) != n)
      png_error(png, std::ferror(stream->file) ? "read error" : "unexpected end of file");
    return;
  }
  if (n > stream->size - stream->pos) png_error(png, "unexpected end of file");
  std::memcpy(out, stream->data + stream->pos, n);
  stream->pos += n;
}

void WriteBytes(png_structp png, png_bytep data, std::size_t n) {
  auto* stream = static_cast<Stream*>(png_get_io_ptr(png));
  if (std::fwrite(data, 1, n, stream->file) != n) png_error(png, std::strerror(errno));
}

void FlushBytes(png_structp) {}  // the file is flushed when it is closed

// png_read_info and the transformations to OIIO's layout: palette to RGB, tRNS to alpha, low
// bit depths to 8 (png_set_expand), interlaced passes combined. False on a libpng error.
bool ReadInfo(png_structp png, png_infop info) {
  if (setjmp(png_jmpbuf(png))) return false;  // NOLINT(cert-err52-cpp): libpng's error model
  png_read_info(png, info);
  png_set_expand(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  return true;
}

// Every row into `rows`, then the chunks after the image data. False on a libpng error.
bool ReadRows(png_structp png, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;  // NOLINT(cert-err52-cpp)
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  return true;
}

// What EncodeRows writes, prepared by its caller.
struct Header {
  png_uint_32 width = 0, height = 0;
  int bit_depth = 8, color_type = PNG_COLOR_TYPE_RGB;
  png_int_32 x = 0, y = 0;
  png_timep time = nullptr;  // or nullptr
  png_textp text = nullptr;
  int text_count = 0;
};

// The whole file, chunk by chunk as OIIO 2.4's PNG writer writes it. False on a libpng error.
bool EncodeRows(png_structp png, png_infop info, const Header* header, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;  // NOLINT(cert-err52-cpp)
  png_set_compression_level(png, kCompressionLevel);
  png_set_compression_strategy(png, Z_DEFAULT_STRATEGY);
  png_set_IHDR(png, info, header->width, header->height, header->bit_depth, header->color_type,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_oFFs(png, info, header->x, header->y, PNG_OFFSET_PIXEL);
  if (header->time) png_set_tIME(png, info, header->time);
  if (header->text_count > 0) png_set_text(png, info, header->text, header->text_count);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, info);
  return true;
}

struct ReadStruct {
  png_structp png = nullptr;
  png_infop info = nullptr;
  explicit ReadStruct(Stream* stream) {
    png = png_create_read_struct(PNG_LIBPNG_VER_STRING, stream, OnError, OnWarning);
    if (png) info = png_create_info_struct(png);
  }
  ~ReadStruct() {
    if (png) png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
  }
  ReadStruct(const ReadStruct&) = delete;
  ReadStruct& operator=(const ReadStruct&) = delete;
};

struct WriteStruct {
  png_structp png = nullptr;
  png_infop info = nullptr;
  explicit WriteStruct(Stream* stream) {
    png = png_create_write_struct(PNG_LIBPNG_VER_STRING, stream, OnError, OnWarning);
    if (png) info = png_create_info_struct(png);
  }
  ~WriteStruct() {
    if (png) png_destroy_write_struct(&png, info ? &info : nullptr);
  }
  WriteStruct(const WriteStruct&) = delete;
  WriteStruct& operator=(const WriteStruct&) = delete;
};

struct CloseFile {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, CloseFile>;

// A float attribute's text, as OIIO gives it ("%g").
std::string FloatText(float value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", static_cast<double>(value));
  return text;
}

// The metadata OIIO 2.4's PNG reader reports, in its order (png.h).
void ReadMetadata(png_structp png, png_infop info, Image& image) {
  int intent = 0;
  double gamma = 0.0;
  // An sRGB chunk, or neither chunk (sRGB is presumed), is sRGB; a gamma alone names its curve.
  if (!png_get_sRGB(png, info, &intent) && png_get_gAMA(png, info, &gamma) && gamma > 0.0) {
    // OIIO rounds the gamma to the nearest hundredth (2.2, not 2.19998).
    const float g = std::round(100.0f * static_cast<float>(1.0 / gamma)) / 100.0f;
    image.SetMeta("oiio:Gamma", FloatText(g));
    if (g == 1.0f) {
      image.SetMeta("oiio:ColorSpace", "linear");
    } else {
      char name[32];
      std::snprintf(name, sizeof name, "Gamma%.2g", static_cast<double>(g));
      image.SetMeta("oiio:ColorSpace", name);
    }
  } else {
    image.SetMeta("oiio:ColorSpace", "sRGB");
  }
  png_timep time = nullptr;
  if (png_get_tIME(png, info, &time) && time) {
    char date[64];
    std::snprintf(date, sizeof date, "%4d:%02d:%02d %02d:%02d:%02d", time->year, time->month,
                  time->day, time->hour, time->minute, time->second);
    image.SetMeta("DateTime", date);
  }
  png_textp text = nullptr;
  const int count = png_get_text(png, info, &text, nullptr);
  for (int i = 0; i < count; ++i) {
    const std::string_view key = text[i].key ? text[i].key : "";
    const std::string value = text[i].text ? text[i].text : "";
    if (IEquals(key, "Description")) {
      image.SetMeta("ImageDescription", value);
    } else if (IEquals(key, "Author")) {
      image.SetMeta("Artist", value);
    } else if (IEquals(key, "Title")) {
      image.SetMeta("DocumentName", value);
    } else if (!IEquals(key, "XML:com.adobe.xmp") && !IEquals(key, "Raw profile type exif")) {
      image.SetMeta(key, value);  // XMP and Exif packets are dropped
    }
  }
  png_uint_32 resx = 0, resy = 0;
  int unit = 0;
  if (png_get_pHYs(png, info, &resx, &resy, &unit)) {
    float scale = 1.0f;
    if (unit == PNG_RESOLUTION_METER) {
      scale = static_cast<float>(2.54 / 100.0);  // to inches, as most other formats
      image.SetMeta("ResolutionUnit", "inch");
    } else {
      image.SetMeta("ResolutionUnit", "none");
    }
    image.SetMeta("XResolution", FloatText(static_cast<float>(resx) * scale));
    image.SetMeta("YResolution", FloatText(static_cast<float>(resy) * scale));
  }
  const float aspect = png_get_pixel_aspect_ratio(png, info);
  if (aspect != 0.0f && aspect != 1.0f) image.SetMeta("PixelAspectRatio", FloatText(aspect));
  image.SetMeta("oiio:UnassociatedAlpha", "1");  // alpha is kept as stored
}

// Reads the PNG in `stream`, positioned at its start.
Expected<Image> Decode(const std::string& name, Stream& stream, bool header_only) {
  const std::string what = "cannot read " + Quote(name) + ": ";
  const std::string not_png = what + "corrupt or not a valid png file (";
  unsigned char signature[8] = {};
  std::size_t got = 0;
  if (stream.file) {
    got = std::fread(signature, 1, sizeof signature, stream.file);
  } else {
    got = std::min(stream.size, sizeof signature);
    std::memcpy(signature, stream.data, got);
    stream.pos = got;
  }
  if (!HasMagic(signature, got)) return Error{not_png + "Not a PNG file)"};

  ReadStruct read(&stream);
  if (!read.png || !read.info) return Error{what + "out of memory"};
  png_set_read_fn(read.png, &stream, ReadBytes);
  png_set_sig_bytes(read.png, sizeof signature);
  if (!ReadInfo(read.png, read.info)) return Error{not_png + stream.message + ")"};

  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
  png_get_IHDR(read.png, read.info, &width, &height, &bit_depth, &color_type, nullptr, nullptr,
               nullptr);
  Image image;
  image.width = static_cast<int>(width);
  image.height = static_cast<int>(height);
  image.channels = png_get_channels(read.png, read.info);
  if (image.channels < 1 || image.channels > 4 || (bit_depth != 8 && bit_depth != 16))
    return Error{not_png + "unexpected layout after expansion)"};
  image.channel_names = MakeImage(0, 0, image.channels).channel_names;
  image.alpha_channel = image.channels == 2 ? 1 : image.channels == 4 ? 3 : -1;
  image.source_type = bit_depth == 16 ? PixelType::uint16 : PixelType::uint8;
  image.source_format = "png";
  image.x = png_get_x_offset_pixels(read.png, read.info);
  image.y = png_get_y_offset_pixels(read.png, read.info);
  image.full_width = image.width;
  image.full_height = image.height;
  ReadMetadata(read.png, read.info, image);
  if (header_only) return image;

  if (double(image.width) * image.height * image.channels * sizeof(float) > kMaxPixelBytes)
    return Error{what + "the image is " + std::to_string(image.width) + "x" +
                 std::to_string(image.height) + " with " + std::to_string(image.channels) +
                 " channels, over 32 GiB of pixels"};
  const std::size_t row_bytes = png_get_rowbytes(read.png, read.info);
  const std::size_t values = static_cast<std::size_t>(image.width) * image.channels;
  std::vector<unsigned char> bytes;
  std::vector<png_bytep> rows;
  try {
    bytes.resize(row_bytes * height);
    rows.resize(height);
    image.pixels.resize(values * height);
  } catch (const std::bad_alloc&) {
    return Error{what + "out of memory for a " + std::to_string(image.width) + "x" +
                 std::to_string(image.height) + " image"};
  }
  for (png_uint_32 r = 0; r < height; ++r) rows[r] = bytes.data() + r * row_bytes;
  if (!ReadRows(read.png, rows.data()))
    return Error{what + "corrupt or truncated image data (" + stream.message + ")"};

  // OIIO's conversion (convert_type): the code times 1 / (2^bits - 1), in float.
  float* out = image.pixels.data();
  if (bit_depth == 8) {
    constexpr float kScale = 1.0f / 255.0f;
    for (png_uint_32 r = 0; r < height; ++r)
      for (std::size_t i = 0; i < values; ++i) *out++ = static_cast<float>(rows[r][i]) * kScale;
  } else {
    constexpr float kScale = 1.0f / 65535.0f;
    for (png_uint_32 r = 0; r < height; ++r)
      for (std::size_t i = 0; i < values; ++i)
        *out++ = static_cast<float>(rows[r][2 * i] << 8 | rows[r][2 * i + 1]) * kScale;
  }
  return image;
}

// OIIO's conversion to `max` codes (convert_type<float, uint8/uint16>): round(v * max) to the
// nearest, halves away from zero, clamped to [0, max]; NaN (never given: image.cpp cleans) is 0.
unsigned Quantize(float v, float max) {
  const float q = std::round(v * max);
  return q > 0.0f ? static_cast<unsigned>(std::min(q, max)) : 0u;
}

// "YYYY:MM:DD HH:MM:SS" (OIIO's DateTime) as a tIME chunk; false when it is not one.
bool ParseDateTime(const std::string& text, png_time& time) {
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  if (std::sscanf(text.c_str(), "%d:%d:%d %d:%d:%d", &year, &month, &day, &hour, &minute,
                  &second) != 6)
    return false;
  if (year < 0 || year > 65535 || month < 1 || month > 12 || day < 1 || day > 31 || hour < 0 ||
      hour > 23 || minute < 0 || minute > 59 || second < 0 || second > 60)
    return false;
  time.year = static_cast<png_uint_16>(year);
  time.month = static_cast<png_byte>(month);
  time.day = static_cast<png_byte>(day);
  time.hour = static_cast<png_byte>(hour);
  time.minute = static_cast<png_byte>(minute);
  time.second = static_cast<png_byte>(second);
  return true;
}

// The text chunks of `attributes` as OIIO's PNG writer names them (PNG's "Author", "Title",
// "Description"), a later key replacing an earlier one in place; "DateTime" goes to `time`.
std::vector<std::pair<std::string, std::string>> TextChunks(
    const std::vector<std::pair<std::string, std::string>>& attributes, png_time& time,
    bool& has_time) {
  std::vector<std::pair<std::string, std::string>> unique;
  for (const auto& attribute : attributes) {
    const auto& [key, value] = attribute;
    auto it = std::find_if(unique.begin(), unique.end(),
                           [&attribute](const auto& kv) { return kv.first == attribute.first; });
    if (it != unique.end()) {
      it->second = value;
    } else {
      unique.emplace_back(key, value);
    }
  }
  std::vector<std::pair<std::string, std::string>> text;
  for (const auto& [key, value] : unique) {
    if (IEquals(key, "planarconfig") || IEquals(key, "compression") ||
        IEquals(key, "ResolutionUnit") || IEquals(key, "XResolution") ||
        IEquals(key, "YResolution"))
      continue;
    if (IEquals(key, "DateTime")) {
      has_time = ParseDateTime(value, time) || has_time;
      continue;
    }
    std::string name = key;
    if (IEquals(key, "Artist")) name = "Author";
    if (IEquals(key, "name") || IEquals(key, "DocumentName")) name = "Title";
    if (IEquals(key, "description") || IEquals(key, "ImageDescription")) name = "Description";
    text.emplace_back(std::move(name), value);
  }
  return text;
}

}  // namespace

bool IsPngName(std::string_view path_or_format) {
  if (IEquals(path_or_format, "png")) return true;
  const std::size_t dot = path_or_format.find_last_of('.');
  const std::size_t slash = path_or_format.find_last_of('/');
  if (dot == std::string_view::npos || (slash != std::string_view::npos && dot < slash))
    return false;
  return IEquals(path_or_format.substr(dot + 1), "png");
}

bool HasMagic(const unsigned char* data, std::size_t size) {
  return size >= sizeof kSignature && std::memcmp(data, kSignature, sizeof kSignature) == 0;
}

bool FileHasMagic(const std::string& path) {
  File file(std::fopen(path.c_str(), "rb"));
  if (!file) return false;
  unsigned char head[sizeof kSignature] = {};
  const std::size_t got = std::fread(head, 1, sizeof head, file.get());
  return HasMagic(head, got);
}

Expected<Image> Read(const std::string& path, bool header_only) {
  File file(std::fopen(path.c_str(), "rb"));
  if (!file) return Error{"cannot read " + Quote(path) + ": " + std::strerror(errno)};
  Stream stream;
  stream.file = file.get();
  return Decode(path, stream, header_only);
}

Expected<Image> ReadMemory(const std::string& name, const unsigned char* data, std::size_t size,
                           bool header_only) {
  Stream stream;
  stream.data = data;
  stream.size = size;
  return Decode(name, stream, header_only);
}

PixelType FileType(PixelType wanted) {
  return wanted == PixelType::uint16 ? PixelType::uint16 : PixelType::uint8;
}

Status Write(const std::string& what, const std::string& temp, const Image& image, PixelType type,
             const std::vector<std::pair<std::string, std::string>>& attributes) {
  if (image.channels < 1 || image.channels > 4)
    return Error{what + "PNG only supports 1-4 channels, not " + std::to_string(image.channels)};
  static constexpr int kColorTypes[] = {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA,
                                        PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA};
  const bool wide = type == PixelType::uint16;
  const std::size_t values = static_cast<std::size_t>(image.width) * image.channels;
  const std::size_t row_bytes = values * (wide ? 2 : 1);

  // The codes, big-endian, and the rows libpng reads them from.
  std::vector<unsigned char> bytes(row_bytes * image.height);
  std::vector<png_bytep> rows(image.height);
  for (int r = 0; r < image.height; ++r) {
    rows[r] = bytes.data() + r * row_bytes;
    const float* in = image.pixels.data() + r * values;
    unsigned char* out = rows[r];
    if (wide) {
      for (std::size_t i = 0; i < values; ++i) {
        const unsigned q = Quantize(in[i], 65535.0f);
        out[2 * i] = static_cast<unsigned char>(q >> 8);
        out[2 * i + 1] = static_cast<unsigned char>(q & 0xff);
      }
    } else {
      for (std::size_t i = 0; i < values; ++i)
        out[i] = static_cast<unsigned char>(Quantize(in[i], 255.0f));
    }
  }

  png_time time{};
  bool has_time = false;
  const std::vector<std::pair<std::string, std::string>> chunks =
      TextChunks(attributes, time, has_time);
  std::vector<png_text> text(chunks.size());
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    text[i].compression = PNG_TEXT_COMPRESSION_NONE;
    text[i].key = const_cast<char*>(chunks[i].first.c_str());
    text[i].text = const_cast<char*>(chunks[i].second.c_str());
  }
  Header header;
  header.width = static_cast<png_uint_32>(image.width);
  header.height = static_cast<png_uint_32>(image.height);
  header.bit_depth = wide ? 16 : 8;
  header.color_type = kColorTypes[image.channels - 1];
  header.x = image.x;
  header.y = image.y;
  header.time = has_time ? &time : nullptr;
  header.text = text.empty() ? nullptr : text.data();
  header.text_count = static_cast<int>(text.size());

  File file(std::fopen(temp.c_str(), "wb"));
  if (!file) return Error{what + "cannot create " + Quote(temp) + ": " + std::strerror(errno)};
  Stream stream;
  stream.file = file.get();
  {
    WriteStruct write(&stream);
    if (!write.png || !write.info) return Error{what + "out of memory"};
    png_set_write_fn(write.png, &stream, WriteBytes, FlushBytes);
    if (!EncodeRows(write.png, write.info, &header, rows.data()))
      return Error{what + "PNG write error: " + stream.message};
  }
  if (std::fflush(file.get()) != 0 || std::ferror(file.get()))
    return Error{what + "PNG write error: " + std::strerror(errno)};
  if (std::fclose(file.release()) != 0)
    return Error{what + "PNG write error: " + std::strerror(errno)};
  return OkStatus();
}

}  // namespace lensmap::io::png
