// Tests of lib/io/png: every PNG variant reads as the OpenImageIO module (liblensmap_oiio.so)
// reads it, written files are the bytes the module writes, and damaged files give errors, never
// a crash.
#include "io/png.h"

#include <gtest/gtest.h>
#include <png.h>
#include <zlib.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "io/image.h"
#include "io/oiio_module.h"
#include "module/loader.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap::io {
namespace {

namespace fs = std::filesystem;
using lensmap::test::ReadFile;
using lensmap::test::TempDir;
using lensmap::test::WriteFile;

// The OpenImageIO module's codec, as image.cpp loads it.
const OiioCodec* Module() {
  static constexpr module::ModuleInfo kModule{"liblensmap_oiio.so", "OpenImageIO",
                                              "lensmap_oiio_module"};
  Expected<void*> entry = module::LoadEntryPoint(kModule, "png_test: ");
  EXPECT_TRUE(entry.ok()) << entry.error().message;
  if (!entry) return nullptr;
  return reinterpret_cast<const OiioCodec* (*)(int)>(*entry)(kOiioModuleVersion);
}

Image ReadWithModule(const std::string& path) {
  const OiioCodec* codec = Module();
  if (!codec) return {};
  Expected<std::unique_ptr<OiioReader>> in = codec->Open(path);
  EXPECT_TRUE(in.ok()) << in.error().message;
  if (!in) return {};
  Expected<Image> image = (*in)->Read();
  EXPECT_TRUE(image.ok()) << image.error().message;
  return image ? *image : Image{};
}

// Everything the module reports equals what png.cpp reports, the pixels bit for bit.
void ExpectReadsAsModule(const std::string& path) {
  SCOPED_TRACE(path);
  Expected<Image> ours = png::Read(path, false);
  ASSERT_TRUE(ours.ok()) << ours.error().message;
  const Image oiio = ReadWithModule(path);
  EXPECT_EQ(ours->width, oiio.width);
  EXPECT_EQ(ours->height, oiio.height);
  EXPECT_EQ(ours->channels, oiio.channels);
  EXPECT_EQ(ours->channel_names, oiio.channel_names);
  EXPECT_EQ(ours->alpha_channel, oiio.alpha_channel);
  EXPECT_EQ(ours->source_type, oiio.source_type);
  EXPECT_EQ(ours->source_format, oiio.source_format);
  EXPECT_EQ(ours->x, oiio.x);
  EXPECT_EQ(ours->y, oiio.y);
  EXPECT_EQ(ours->full_width, oiio.full_width);
  EXPECT_EQ(ours->full_height, oiio.full_height);
  EXPECT_EQ(ours->metadata, oiio.metadata);
  ASSERT_EQ(ours->pixels.size(), oiio.pixels.size());
  EXPECT_EQ(std::memcmp(ours->pixels.data(), oiio.pixels.data(), oiio.pixels.size() * 4), 0);
  Expected<Image> header = png::Read(path, true);
  ASSERT_TRUE(header.ok());
  EXPECT_EQ(header->width, oiio.width);
  EXPECT_TRUE(header->pixels.empty());
}

// A PNG as libpng writes it with the given layout and chunks (the variants OIIO does not write).
struct RawPng {
  int width = 13, height = 7, bit_depth = 8, color_type = PNG_COLOR_TYPE_RGB;
  int interlace = PNG_INTERLACE_NONE;
  std::vector<png_color> palette;
  std::vector<png_byte> trns_alpha;  // palette: an alpha per entry
  bool trns_key = false;             // grey / RGB: a colour key, the first pixel's value
  double gamma = 0;                  // gAMA when > 0
  bool srgb = false;
  std::vector<std::pair<std::string, std::string>> text;
  bool time = false, phys = false, offs = false;
};

int FileChannels(int color_type) {
  switch (color_type) {
    case PNG_COLOR_TYPE_GRAY:
    case PNG_COLOR_TYPE_PALETTE:
      return 1;
    case PNG_COLOR_TYPE_GRAY_ALPHA:
      return 2;
    case PNG_COLOR_TYPE_RGB:
      return 3;
    default:
      return 4;
  }
}

struct RawWrite {
  png_structp png;
  png_infop info;
  const RawPng* spec;
  png_bytepp rows;
  png_textp text;
  png_color_16 key;
};

// The libpng calls, apart: only plain data crosses the longjmp.
bool WriteRaw(RawWrite* w) {
  if (setjmp(png_jmpbuf(w->png))) return false;  // NOLINT(cert-err52-cpp)
  const RawPng& s = *w->spec;
  png_set_IHDR(w->png, w->info, s.width, s.height, s.bit_depth, s.color_type, s.interlace,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (!s.palette.empty())
    png_set_PLTE(w->png, w->info, s.palette.data(), static_cast<int>(s.palette.size()));
  if (!s.trns_alpha.empty())
    png_set_tRNS(w->png, w->info, s.trns_alpha.data(), static_cast<int>(s.trns_alpha.size()),
                 nullptr);
  if (s.trns_key) png_set_tRNS(w->png, w->info, nullptr, 0, &w->key);
  if (s.gamma > 0) png_set_gAMA(w->png, w->info, s.gamma);
  if (s.srgb) png_set_sRGB_gAMA_and_cHRM(w->png, w->info, PNG_sRGB_INTENT_PERCEPTUAL);
  if (!s.text.empty()) png_set_text(w->png, w->info, w->text, static_cast<int>(s.text.size()));
  png_time t{2024, 5, 6, 7, 8, 9};
  if (s.time) png_set_tIME(w->png, w->info, &t);
  if (s.phys) png_set_pHYs(w->png, w->info, 2835, 5670, PNG_RESOLUTION_METER);
  if (s.offs) png_set_oFFs(w->png, w->info, 5, -7, PNG_OFFSET_PIXEL);
  png_write_info(w->png, w->info);
  png_write_image(w->png, w->rows);
  png_write_end(w->png, w->info);
  return true;
}

void WriteRawPng(const std::string& path, const RawPng& s, unsigned seed) {
  const int bits = s.bit_depth * FileChannels(s.color_type);
  const std::size_t row_bytes = (static_cast<std::size_t>(s.width) * bits + 7) / 8;
  std::vector<png_byte> bytes(row_bytes * s.height);
  std::mt19937 random(seed);
  for (png_byte& b : bytes) b = static_cast<png_byte>(random());
  if (s.color_type == PNG_COLOR_TYPE_PALETTE && s.bit_depth == 8) {
    for (png_byte& b : bytes) b = static_cast<png_byte>(b % s.palette.size());
  }
  std::vector<png_bytep> rows(s.height);
  for (int r = 0; r < s.height; ++r) rows[r] = bytes.data() + r * row_bytes;
  std::vector<png_text> text(s.text.size());
  for (std::size_t i = 0; i < s.text.size(); ++i) {
    text[i].compression = i % 2 ? PNG_TEXT_COMPRESSION_zTXt : PNG_TEXT_COMPRESSION_NONE;
    text[i].key = const_cast<char*>(s.text[i].first.c_str());
    text[i].text = const_cast<char*>(s.text[i].second.c_str());
  }
  png_color_16 key{};
  // The first pixel's value as the colour key (8-bit samples, grey or RGB).
  key.gray = key.red = bytes[0];
  key.green = bytes.size() > 1 ? bytes[1] : 0;
  key.blue = bytes.size() > 2 ? bytes[2] : 0;
  if (s.bit_depth == 16) key.gray = key.red = static_cast<png_uint_16>(bytes[0] << 8 | bytes[1]);
  if (s.bit_depth < 8) key.gray = static_cast<png_uint_16>(bytes[0] >> (8 - s.bit_depth));
  std::FILE* file = std::fopen(path.c_str(), "wb");
  ASSERT_TRUE(file);
  RawWrite w{png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr),
             nullptr,
             &s,
             rows.data(),
             text.data(),
             key};
  w.info = png_create_info_struct(w.png);
  png_init_io(w.png, file);
  const bool ok = WriteRaw(&w);
  png_destroy_write_struct(&w.png, &w.info);
  std::fclose(file);
  ASSERT_TRUE(ok) << path;
}

std::vector<png_color> Palette(int entries) {
  std::vector<png_color> p(entries);
  for (int i = 0; i < entries; ++i)
    p[i] = png_color{static_cast<png_byte>(i * 37), static_cast<png_byte>(255 - i),
                     static_cast<png_byte>(i * i)};
  return p;
}

TEST(IoPng, EveryLibpngVariantReadsAsTheOiioModuleReadsIt) {
  TempDir dir;
  std::vector<std::pair<std::string, RawPng>> cases;
  for (int depth : {1, 2, 4, 8, 16}) {
    RawPng s;
    s.color_type = PNG_COLOR_TYPE_GRAY;
    s.bit_depth = depth;
    cases.emplace_back("grey" + std::to_string(depth), s);
    s.trns_key = true;
    cases.emplace_back("grey_trns" + std::to_string(depth), s);
  }
  for (int type : {PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA}) {
    for (int depth : {8, 16}) {
      RawPng s;
      s.color_type = type;
      s.bit_depth = depth;
      cases.emplace_back("type" + std::to_string(type) + "_" + std::to_string(depth), s);
      if (type == PNG_COLOR_TYPE_RGB) {
        s.trns_key = true;
        cases.emplace_back("rgb_trns" + std::to_string(depth), s);
      }
    }
  }
  for (int depth : {1, 2, 4, 8}) {
    RawPng s;
    s.color_type = PNG_COLOR_TYPE_PALETTE;
    s.bit_depth = depth;
    s.palette = Palette(depth == 8 ? 200 : 1 << depth);
    cases.emplace_back("palette" + std::to_string(depth), s);
    s.trns_alpha = {0, 128, 255};
    s.trns_alpha.resize(std::min<std::size_t>(3, s.palette.size()));
    cases.emplace_back("palette_trns" + std::to_string(depth), s);
  }
  {
    RawPng s;
    s.interlace = PNG_INTERLACE_ADAM7;
    cases.emplace_back("interlaced_rgb8", s);
    s.color_type = PNG_COLOR_TYPE_RGB_ALPHA;
    s.bit_depth = 16;
    s.width = 1;
    s.height = 1;
    cases.emplace_back("interlaced_rgba16_1x1", s);
    s.width = 33;
    s.height = 17;
    cases.emplace_back("interlaced_rgba16", s);
    s = RawPng{};
    s.color_type = PNG_COLOR_TYPE_PALETTE;
    s.bit_depth = 4;
    s.palette = Palette(16);
    s.trns_alpha = {10, 20};
    s.interlace = PNG_INTERLACE_ADAM7;
    cases.emplace_back("interlaced_palette4", s);
  }
  {
    RawPng s;
    s.srgb = true;
    s.time = true;
    s.text = {{"Description", "a test"},
              {"Author", "lensmap"},
              {"Title", "t"},
              {"Comment", "compressed"},
              {"textureformat", "LatLong Environment"},
              {"lensmap:layout", "latlong"},
              {"Software", "x"}};
    cases.emplace_back("srgb_text_time", s);
    s = RawPng{};
    s.gamma = 1.0;
    s.phys = true;
    s.offs = true;
    cases.emplace_back("linear_phys_offs", s);
    s = RawPng{};
    s.gamma = 1.0 / 2.2;
    s.color_type = PNG_COLOR_TYPE_GRAY;
    s.bit_depth = 16;
    cases.emplace_back("gamma22", s);
    s.gamma = 1.0 / 1.8;
    cases.emplace_back("gamma18", s);
  }
  unsigned seed = 1;
  for (const auto& [name, spec] : cases) {
    const std::string path = (dir / (name + ".png")).string();
    WriteRawPng(path, spec, seed++);
    ExpectReadsAsModule(path);
  }
}

TEST(IoPng, OiioWrittenFilesAndTheBundledTexturesReadAsTheModuleReadsThem) {
  TempDir dir;
  std::mt19937 random(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (int channels = 1; channels <= 4; ++channels) {
    for (OIIO::TypeDesc type : {OIIO::TypeDesc::UINT8, OIIO::TypeDesc::UINT16}) {
      const std::string path =
          (dir / ("oiio" + std::to_string(channels) + "_" + std::to_string(type.size()) + ".png"))
              .string();
      auto out = OIIO::ImageOutput::create(path);
      ASSERT_TRUE(out);
      OIIO::ImageSpec spec(17, 9, channels, type);
      spec.attribute("oiio:UnassociatedAlpha", 1);
      spec.attribute("ImageDescription", "written by OIIO");
      std::vector<float> pixels(17 * 9 * channels);
      for (float& v : pixels) v = unit(random);
      ASSERT_TRUE(out->open(path, spec));
      ASSERT_TRUE(out->write_image(OIIO::TypeFloat, pixels.data()));
      ASSERT_TRUE(out->close());
      ExpectReadsAsModule(path);
    }
  }
  // Every code of both depths, each a pixel: the conversion to float is OIIO's.
  Image all8 = MakeImage(256, 1, 1), all16 = MakeImage(65536, 1, 1);
  for (int k = 0; k < 256; ++k) all8.pixels[k] = k / 255.0f;
  for (int k = 0; k < 65536; ++k) all16.pixels[k] = k / 65535.0f;
  WriteOptions raw;
  raw.encode_srgb = false;
  raw.pixel_type = PixelType::uint8;
  ASSERT_TRUE(WriteImage((dir / "all8.png").string(), all8, raw).ok());
  raw.pixel_type = PixelType::uint16;
  ASSERT_TRUE(WriteImage((dir / "all16.png").string(), all16, raw).ok());
  ExpectReadsAsModule((dir / "all8.png").string());
  ExpectReadsAsModule((dir / "all16.png").string());

  // The bundled textures, and their sRGB decode through image.cpp (OCIO) as before.
  for (const char* texture : {"checker.png", "page.png"}) {
    const std::string path =
        (fs::path(LENSMAP_SOURCE_DIR) / "data" / "textures" / texture).string();
    ExpectReadsAsModule(path);
    Image expected = ReadWithModule(path);
    ASSERT_TRUE(ConvertColor(expected, "sRGB", "linear").ok());
    Expected<Image> decoded = ReadImage(path);
    ASSERT_TRUE(decoded.ok()) << decoded.error().message;
    ASSERT_EQ(decoded->pixels.size(), expected.pixels.size());
    EXPECT_EQ(
        std::memcmp(decoded->pixels.data(), expected.pixels.data(), expected.pixels.size() * 4), 0)
        << texture;
    EXPECT_EQ(decoded->Meta("oiio:ColorSpace"), "Linear");
  }
}

// Writes `image` (its pixels the file's codes over full scale) through the module as
// image.cpp's EncodeImage did, with `metadata` as the attributes.
std::string WriteWithModule(const std::string& path, const Image& image, PixelType type,
                            const std::vector<std::pair<std::string, std::string>>& metadata) {
  const OiioCodec* codec = Module();
  if (!codec) return {};
  std::unique_ptr<OiioWriter> out = codec->Create(path);
  Image header = image;
  header.pixels.clear();
  header.metadata = metadata;
  Expected<PixelType> actual = out->Open(path, header, type);
  EXPECT_TRUE(actual.ok());
  EXPECT_TRUE(out->Write(image.pixels.data()).ok());
  out.reset();
  return ReadFile(path);
}

TEST(IoPng, WrittenFilesAreTheBytesTheOiioModuleWrites) {
  TempDir dir;
  std::mt19937 random(3);
  std::uniform_real_distribution<float> wide(-0.2f, 1.2f);
  const std::string software = std::string("lensmap ") + LENSMAP_VERSION;
  int n = 0;
  for (int channels = 1; channels <= 4; ++channels) {
    for (PixelType type : {PixelType::uint8, PixelType::uint16, PixelType::float32}) {
      SCOPED_TRACE(std::to_string(channels) + " channels, " + std::string(PixelTypeName(type)));
      Image image = MakeImage(37, 11, channels);
      for (float& v : image.pixels) v = wide(random);
      // Values whose products with 255 and 65535 fall on and beside halves.
      for (int k = 0; k < 40 && k < static_cast<int>(image.pixels.size()); ++k) {
        const float max = type == PixelType::uint16 ? 65535.0f : 255.0f;
        image.pixels[k] = (static_cast<float>(k * 6) + 0.5f) / max;
        if (k % 3 == 1) image.pixels[k] = std::nextafter(image.pixels[k], 2.0f);
        if (k % 3 == 2) image.pixels[k] = std::nextafter(image.pixels[k], -2.0f);
      }
      image.x = n % 2 ? 3 : 0;
      image.y = n % 3 ? 0 : 5;
      image.SetMeta("ImageDescription", "a description");
      image.SetMeta("Artist", "an artist");
      image.SetMeta("DocumentName", "a title");
      image.SetMeta("DateTime", "2024:05:06 07:08:09");
      image.SetMeta("lensmap:scene", "/some/scene.json");
      image.SetMeta("oiio:ColorSpace", "sRGB");  // not copied: no sRGB chunk either way
      WriteOptions options;
      options.pixel_type = type;
      options.encode_srgb = false;
      options.envmap = n % 2 ? EnvmapKind::latlong : EnvmapKind::none;
      const std::string ours = (dir / ("ours" + std::to_string(n) + ".png")).string();
      ASSERT_TRUE(WriteImage(ours, image, options).ok());
      std::vector<std::pair<std::string, std::string>> metadata = {
          {"ImageDescription", "a description"}, {"Artist", "an artist"},
          {"DocumentName", "a title"},           {"DateTime", "2024:05:06 07:08:09"},
          {"lensmap:scene", "/some/scene.json"}, {"Software", software}};
      if (n % 2) metadata.emplace_back("textureformat", "LatLong Environment");
      const std::string theirs = (dir / ("theirs" + std::to_string(n) + ".png")).string();
      EXPECT_EQ(ReadFile(ours), WriteWithModule(theirs, image, type, metadata));
      ++n;
    }
  }
}

TEST(IoPng, RoundTripKeepsCodesLayoutAndMetadata) {
  TempDir dir;
  for (int channels = 1; channels <= 4; ++channels) {
    for (PixelType type : {PixelType::uint8, PixelType::uint16}) {
      const float max = type == PixelType::uint8 ? 255.0f : 65535.0f;
      Image image = MakeImage(23, 5, channels);
      for (std::size_t i = 0; i < image.pixels.size(); ++i)
        image.pixels[i] = static_cast<float>((i * 7919) % static_cast<std::size_t>(max + 1)) / max;
      image.x = 4;
      image.y = 2;
      image.SetMeta("lensmap:layout", "vstrip");
      image.SetMeta("Copyright", "CC0");
      WriteOptions options;
      options.pixel_type = type;
      options.encode_srgb = false;
      options.envmap = EnvmapKind::cube;
      const std::string path = (dir / ("rt" + std::to_string(channels) + ".png")).string();
      ASSERT_TRUE(WriteImage(path, image, options).ok());
      ReadOptions raw;
      raw.decode_srgb = false;
      Expected<Image> back = ReadImage(path, raw);
      ASSERT_TRUE(back.ok()) << back.error().message;
      EXPECT_EQ(back->source_type, type);
      EXPECT_EQ(back->channels, channels);
      EXPECT_EQ(back->channel_names, image.channel_names);
      EXPECT_EQ(back->alpha_channel, image.alpha_channel);
      EXPECT_EQ(back->x, 4);
      EXPECT_EQ(back->y, 2);
      EXPECT_EQ(back->source_format, "png");
      for (std::size_t i = 0; i < image.pixels.size(); ++i)
        ASSERT_EQ(std::lround(back->pixels[i] * max), std::lround(image.pixels[i] * max)) << i;
      EXPECT_EQ(back->Meta("lensmap:layout"), "vstrip");
      EXPECT_EQ(back->Meta("Copyright"), "CC0");
      EXPECT_EQ(back->Meta("textureformat"), "CubeFace Environment");
      EXPECT_EQ(back->Meta("Software"), std::string("lensmap ") + LENSMAP_VERSION);
      Expected<ImageSize> size = ProbeImage(path);
      ASSERT_TRUE(size.ok());
      EXPECT_EQ(size->width, 23);
      EXPECT_EQ(size->channels, channels);
      // In memory (a glTF's embedded image) as from the file.
      const std::string bytes = ReadFile(path);
      Expected<Image> memory =
          ReadImageMemory("embedded", ".png", reinterpret_cast<const unsigned char*>(bytes.data()),
                          bytes.size(), 1000, 1000000, raw);
      ASSERT_TRUE(memory.ok()) << memory.error().message;
      EXPECT_EQ(memory->pixels, back->pixels);
      Expected<Image> big =
          ReadImageMemory("embedded", ".png", reinterpret_cast<const unsigned char*>(bytes.data()),
                          bytes.size(), 10, 1000000, raw);
      ASSERT_FALSE(big.ok());
      EXPECT_NE(big.error().message.find("the image is 23x5, over the limit"), std::string::npos)
          << big.error().message;
    }
  }
  // PNG stores at most 4 channels; one subimage.
  Status five = WriteImage((dir / "five.png").string(), MakeImage(2, 2, 5));
  ASSERT_FALSE(five.ok());
  EXPECT_NE(five.error().message.find("the png format cannot store 5 channels"), std::string::npos)
      << five.error().message;
  ReadOptions second;
  second.subimage = 1;
  Expected<Image> none = ReadImage((dir / "rt1.png").string(), second);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("no subimage 1 (it has 1)"), std::string::npos);
  Expected<std::vector<Image>> all = ReadAllSubimages((dir / "rt3.png").string());
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), 1u);
}

// Every prefix of a file and bytes changed at random: an error naming the file or an image, no
// crash (and no leak under ASan: the build's sanitizer job runs this test).
TEST(IoPngErrors, TruncatedAndFuzzedFilesGiveErrorsNamingTheFile) {
  TempDir dir;
  RawPng s;
  s.width = 40;
  s.height = 9;
  s.interlace = PNG_INTERLACE_ADAM7;
  s.text = {{"Comment", "some text to damage too"}, {"Title", "zipped"}};
  const std::string good = (dir / "good.png").string();
  WriteRawPng(good, s, 11);
  const std::string bytes = ReadFile(good);
  const std::string cut = (dir / "cut.png").string();
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    if (n % 13 == 0) {  // a file for some lengths, every length from memory
      WriteFile(cut, bytes.substr(0, n));
      Expected<Image> r = ReadImage(cut);
      ASSERT_FALSE(r.ok()) << n;
      EXPECT_NE(r.error().message.find("'" + cut + "'"), std::string::npos) << r.error().message;
    }
    Expected<Image> m =
        png::ReadMemory("mem", reinterpret_cast<const unsigned char*>(bytes.data()), n, false);
    ASSERT_FALSE(m.ok()) << n;
    EXPECT_NE(m.error().message.find("'mem'"), std::string::npos) << m.error().message;
  }
  std::mt19937 random(5);
  const std::string fuzzed = (dir / "fuzzed.png").string();
  int failed = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::string damaged = bytes;
    const int changes = 1 + trial % 4;
    for (int c = 0; c < changes; ++c) {
      const std::size_t at = 8 + random() % (damaged.size() - 8);
      damaged[at] = static_cast<char>(random());
    }
    Expected<Image> r =
        ReadImageMemory(fuzzed, ".png", reinterpret_cast<const unsigned char*>(damaged.data()),
                        damaged.size(), 1 << 20, 1LL << 40);
    if (r.ok()) {
      EXPECT_EQ(r->width * r->height * r->channels, static_cast<int>(r->pixels.size()));
    } else {
      ++failed;
      EXPECT_NE(r.error().message.find("'" + fuzzed + "'"), std::string::npos) << r.error().message;
    }
  }
  EXPECT_GT(failed, 100);  // most damage is caught by the chunks' CRCs

  // A header that announces a huge image is refused before its pixels are allocated.
  std::string huge = bytes;
  const unsigned char side[4] = {0x00, 0x0f, 0x42, 0x40};  // 1000000, libpng's largest
  std::memcpy(&huge[16], side, 4);
  std::memcpy(&huge[20], side, 4);
  const unsigned crc = static_cast<unsigned>(
      crc32(crc32(0, nullptr, 0), reinterpret_cast<const unsigned char*>(&huge[12]), 17));
  for (int k = 0; k < 4; ++k) huge[29 + k] = static_cast<char>(crc >> (24 - 8 * k));
  WriteFile(fuzzed, huge);
  Expected<Image> r = ReadImage(fuzzed);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("over 32 GiB of pixels"), std::string::npos)
      << r.error().message;

  // Not a PNG, named .png; a missing file; a PNG signature and nothing else.
  const std::string text = (dir / "text.png").string();
  WriteFile(text, "this is not a PNG\n");
  Expected<Image> t = ReadImage(text);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.error().message.find("cannot read '" + text + "': corrupt or not a valid png file"),
            std::string::npos)
      << t.error().message;
  Expected<Image> missing = ReadImage((dir / "missing.png").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("no such file"), std::string::npos);
  Expected<Image> direct = png::Read((dir / "missing.png").string(), false);
  ASSERT_FALSE(direct.ok());
  EXPECT_NE(direct.error().message.find("missing.png"), std::string::npos);
  WriteFile(cut, bytes.substr(0, 8));
  Expected<Image> signature = ReadImage(cut);
  ASSERT_FALSE(signature.ok());
  EXPECT_NE(signature.error().message.find("corrupt or not a valid png file"), std::string::npos)
      << signature.error().message;
}

TEST(IoPngErrors, AFailedWriteNamesTheFileAndLeavesNothing) {
  TempDir dir;
  // /dev/full: every write fails (written in place through a temporary, then copied).
  WriteOptions as_png;
  as_png.format = "png";
  Status full = WriteImage("/dev/full", MakeImage(64, 64, 3), as_png);
  ASSERT_FALSE(full.ok());
  EXPECT_NE(full.error().message.find("/dev/full"), std::string::npos) << full.error().message;
  Status folder = WriteImage((dir / "no such folder" / "a.png").string(), MakeImage(4, 4, 3));
  ASSERT_FALSE(folder.ok());
  EXPECT_NE(folder.error().message.find("a.png"), std::string::npos) << folder.error().message;
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

}  // namespace
}  // namespace lensmap::io
