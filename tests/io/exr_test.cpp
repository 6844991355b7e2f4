// Tests of lib/io/exr: EXR read and written through OpenEXR directly, held to what
// OpenImageIO 2.4 (which read and wrote them before, and still does in bitcheck's oiiotool)
// reads from and writes to the same files: pixels bit for bit, channel names and order,
// windows, metadata.
#include "io/exr.h"

#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "io/image.h"
#include "test_util.h"

namespace lensmap::io {
namespace {

namespace fs = std::filesystem;
using lensmap::test::ReadFile;
using lensmap::test::TempDir;

std::uint32_t Bits(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// The pixels' bit patterns (NaN-safe equality).
std::vector<std::uint32_t> AllBits(const std::vector<float>& pixels) {
  std::vector<std::uint32_t> out;
  out.reserve(pixels.size());
  for (float v : pixels) out.push_back(Bits(v));
  return out;
}

// What OpenImageIO reads from `path` (subimage 0), as an Image.
Image ReadWithOiio(const std::string& path, int subimage = 0) {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  EXPECT_TRUE(in) << OIIO::geterror();
  if (!in) return {};
  if (subimage) {
    EXPECT_TRUE(in->seek_subimage(subimage, 0));
  }
  const OIIO::ImageSpec& spec = in->spec();
  Image image;
  image.width = spec.width;
  image.height = spec.height;
  image.channels = spec.nchannels;
  image.channel_names = spec.channelnames;
  image.alpha_channel = spec.alpha_channel;
  image.x = spec.x - spec.full_x;
  image.y = spec.y - spec.full_y;
  image.full_width = spec.full_width;
  image.full_height = spec.full_height;
  image.source_format = in->format_name();
  for (const OIIO::ParamValue& p : spec.extra_attribs)
    image.metadata.emplace_back(p.name().string(), p.get_string());
  image.pixels.resize(static_cast<std::size_t>(spec.width) * spec.height * spec.nchannels);
  EXPECT_TRUE(in->read_image(subimage, 0, 0, spec.nchannels, OIIO::TypeFloat, image.pixels.data()));
  return image;
}

// lensmap's read of `path` is OpenImageIO's, in every field.
void ExpectReadsAsOiio(const std::string& path, int subimage = 0) {
  SCOPED_TRACE(path);
  ReadOptions options;
  options.subimage = subimage;
  Expected<Image> ours = ReadImage(path, options);
  ASSERT_TRUE(ours.ok()) << ours.error().message;
  const Image oiio = ReadWithOiio(path, subimage);
  EXPECT_EQ(ours->width, oiio.width);
  EXPECT_EQ(ours->height, oiio.height);
  EXPECT_EQ(ours->channels, oiio.channels);
  EXPECT_EQ(ours->channel_names, oiio.channel_names);
  EXPECT_EQ(ours->alpha_channel, oiio.alpha_channel);
  EXPECT_EQ(ours->x, oiio.x);
  EXPECT_EQ(ours->y, oiio.y);
  EXPECT_EQ(ours->full_width, oiio.full_width);
  EXPECT_EQ(ours->full_height, oiio.full_height);
  EXPECT_EQ(ours->source_format, "openexr");
  EXPECT_EQ(ours->metadata, oiio.metadata);
  EXPECT_EQ(AllBits(ours->pixels), AllBits(oiio.pixels));
}

// Random finite floats over many magnitudes (half's subnormals, ties and overflow included).
std::vector<float> RandomValues(std::size_t n, unsigned seed, float lo_exp, float hi_exp) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> e(lo_exp, hi_exp), u(-1.0f, 1.0f);
  std::vector<float> out(n);
  for (float& v : out) v = u(rng) * std::exp2(e(rng));
  return out;
}

Image Random(int w, int h, int c, unsigned seed, float lo_exp = -26, float hi_exp = 15) {
  Image image = MakeImage(w, h, c);
  image.pixels = RandomValues(image.pixels.size(), seed, lo_exp, hi_exp);
  return image;
}

// The AOV layout of `lensmap render --aov depth normal id uv lens` (render/frame_image.cpp).
Image RenderLike(int w, int h, unsigned seed) {
  Image image = Random(w, h, 16, seed, -10, 12);
  image.channel_names = {"R",         "G",      "B",           "A",          "Z",    "N.X",
                         "N.Y",       "N.Z",    "id",          "uv.U",       "uv.V", "lens.rho1",
                         "lens.rho2", "lens.d", "lens.layers", "lens.status"};
  image.SetMeta("lensmap:scene", "/some/scene.json");
  image.SetMeta("lensmap:spp", "4");
  image.SetMeta("Copyright", "CC0");
  image.SetMeta("ImageDescription", "a test");
  image.SetMeta("Artist", "me");
  image.SetMeta("DateTime", "2024:01:02 03:04:05");
  return image;
}

TEST(IoExr, WrittenFilesReadBackBitIdenticallyAndAsOiioReadsThem) {
  TempDir dir;
  struct Case {
    std::string name;
    Image image;
    WriteOptions options;
  };
  std::vector<Case> cases;
  cases.push_back({"float_rgba.exr", Random(13, 7, 4, 1, -30, 40), {}});
  cases.back().image.source_type = PixelType::float32;
  cases.push_back({"half_rgb.exr", Random(9, 11, 3, 2), {}});
  cases.back().options.pixel_type = PixelType::half;
  cases.push_back({"aovs.exr", RenderLike(16, 9, 3), {}});
  cases.back().options.pixel_type = PixelType::half;
  cases.push_back({"aovs_float.exr", RenderLike(5, 4, 4), {}});
  Image crop = Random(20, 10, 4, 5, -8, 8);
  crop.x = 7;
  crop.y = 3;
  crop.full_width = 64;
  crop.full_height = 48;
  cases.push_back({"region.exr", crop, {}});
  cases.back().options.pixel_type = PixelType::half;
  cases.push_back({"grey.exr", Random(6, 5, 1, 6), {}});
  cases.push_back({"grey_alpha.exr", Random(6, 5, 2, 7), {}});
  cases.push_back({"cube.exr", Random(4, 24, 3, 8, -4, 4), {}});
  cases.back().options.envmap = EnvmapKind::cube;
  cases.push_back({"latlong.exr", Random(16, 8, 3, 9, -4, 4), {}});
  cases.back().options.envmap = EnvmapKind::latlong;
  cases.back().options.compression = "piz";
  Image ids = Random(7, 3, 1, 10, -40, 0);
  for (float& v : ids.pixels) v = std::fabs(v);
  ids.pixels[0] = 1.0f;
  ids.pixels[1] = 0.0f;
  cases.push_back({"uint.exr", ids, {}});
  cases.back().options.pixel_type = PixelType::uint32;
  cases.push_back({"eight_bit_source.exr", Random(3, 3, 3, 11, -8, 0), {}});
  cases.back().image.source_type = PixelType::uint8;

  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = (dir / c.name).string();
    ASSERT_TRUE(WriteImage(path, c.image, c.options).ok());
    ExpectReadsAsOiio(path);
    Expected<Image> back = ReadImage(path);
    ASSERT_TRUE(back.ok()) << back.error().message;
    // Float files keep every bit of every channel (which may come back in another order, as
    // OIIO orders them); the others hold what OIIO's conversion of the values holds.
    if (back->source_type == PixelType::float32) {
      ASSERT_EQ(back->channels, c.image.channels);
      for (int k = 0; k < c.image.channels; ++k) {
        const auto at = std::find(back->channel_names.begin(), back->channel_names.end(),
                                  c.image.channel_names[k]);
        ASSERT_NE(at, back->channel_names.end()) << c.image.channel_names[k];
        const std::size_t j = at - back->channel_names.begin();
        for (std::size_t i = 0; i < c.image.pixels.size() / c.image.channels; ++i)
          ASSERT_EQ(Bits(back->pixels[i * back->channels + j]),
                    Bits(c.image.pixels[i * c.image.channels + k]));
      }
    }
    // Written again with the automatic type, the file's values stay as they are.
    const std::string again = (dir / ("again_" + c.name)).string();
    ASSERT_TRUE(WriteImage(again, *back).ok());
    Expected<Image> back2 = ReadImage(again);
    ASSERT_TRUE(back2.ok()) << back2.error().message;
    EXPECT_EQ(AllBits(back2->pixels), AllBits(back->pixels));
    EXPECT_EQ(back2->source_type, back->source_type);
  }
}

// lensmap's numeric metadata is stored as OpenEXR numbers (as OIIO reads them), text as text.
TEST(IoExr, MetadataNumbersAreNumbers) {
  TempDir dir;
  Image image = Random(4, 3, 3, 12);
  image.SetMeta("lensmap:spp", "16");
  image.SetMeta("lensmap:render_seconds", "1.250000");
  image.SetMeta("lensmap:heatmap_scale_deg", "20.000000");
  image.SetMeta("lensmap:model", "exact");
  image.SetMeta("lensmap:scene", "42");  // a name that looks like a number stays text
  const std::string path = (dir / "meta.exr").string();
  ASSERT_TRUE(WriteImage(path, image).ok());
  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in);
  const OIIO::ImageSpec& spec = in->spec();
  const auto type = [&](const char* name) {
    const OIIO::ParamValue* p = spec.find_attribute(name);
    return p ? p->type() : OIIO::TypeUnknown;
  };
  EXPECT_EQ(type("lensmap:spp"), OIIO::TypeInt);
  EXPECT_EQ(spec.get_int_attribute("lensmap:spp"), 16);
  EXPECT_EQ(type("lensmap:render_seconds"), OIIO::TypeDesc(OIIO::TypeDesc::DOUBLE));
  EXPECT_EQ(spec.get_float_attribute("lensmap:render_seconds"), 1.25f);
  EXPECT_EQ(type("lensmap:heatmap_scale_deg"), OIIO::TypeFloat);
  EXPECT_EQ(type("lensmap:model"), OIIO::TypeString);
  EXPECT_EQ(type("lensmap:scene"), OIIO::TypeString);
  in->close();
  Expected<Image> back = ReadImage(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->Meta("lensmap:spp"), "16");
  EXPECT_EQ(back->Meta("lensmap:render_seconds"), "1.25");
  EXPECT_EQ(back->Meta("lensmap:scene"), "42");
}

// Writes `image` as the previous writer did: OpenImageIO's EXR output, the same spec.
void WriteWithOiio(const std::string& path, const Image& image, OIIO::TypeDesc type) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out);
  OIIO::ImageSpec spec(image.width, image.height, image.channels, type);
  spec.channelnames = image.channel_names;
  spec.alpha_channel = image.alpha_channel;
  spec.x = image.x;
  spec.y = image.y;
  spec.full_width = image.full_width > 0 ? image.full_width : image.width;
  spec.full_height = image.full_height > 0 ? image.full_height : image.height;
  ASSERT_TRUE(out->open(path, spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeFloat, image.pixels.data()));
  ASSERT_TRUE(out->close());
}

TEST(IoExr, PixelConversionsAreOiiosBitForBit) {
  TempDir dir;
  // Half: every rounding case (subnormals, ties, the top of the range) of random values.
  Image values = Random(256, 64, 3, 21, -26, 15.99f);
  // Uint: [0, 1] and beyond, as OIIO normalises them.
  Image unit = Random(64, 16, 1, 22, -36, 0.5f);
  struct Case {
    const Image* image;
    PixelType type;
    OIIO::TypeDesc oiio;
  };
  for (const Case& c : {Case{&values, PixelType::half, OIIO::TypeDesc::HALF},
                        Case{&values, PixelType::float32, OIIO::TypeDesc::FLOAT},
                        Case{&unit, PixelType::uint32, OIIO::TypeDesc::UINT32}}) {
    SCOPED_TRACE(PixelTypeName(c.type));
    const std::string ours = (dir / "ours.exr").string(), theirs = (dir / "theirs.exr").string();
    WriteOptions options;
    options.pixel_type = c.type;
    ASSERT_TRUE(WriteImage(ours, *c.image, options).ok());
    WriteWithOiio(theirs, *c.image, c.oiio);
    const Image a = ReadWithOiio(ours), b = ReadWithOiio(theirs);
    EXPECT_EQ(AllBits(a.pixels), AllBits(b.pixels));
    Expected<Image> read = ReadImage(theirs);
    ASSERT_TRUE(read.ok());
    EXPECT_EQ(AllBits(read->pixels), AllBits(b.pixels));
  }
}

TEST(IoExr, ChannelsComeInOiiosOrder) {
  TempDir dir;
  const std::vector<std::vector<std::string>> sets = {
      {"Y"},
      {"Y", "A"},
      {"R", "G", "B"},
      {"B", "G", "R", "A"},
      {"diffuse.R", "diffuse.G", "diffuse.B", "diffuse.A", "R", "G", "B", "A"},
      {"Red", "Green", "Blue", "Alpha"},
      {"r", "g", "b", "a"},
      {"X", "Y", "Z"},
      {"a.b.c", "Z", "depth", "A", "alpha", "N.A"},
      {"Y", "RY", "BY"},
  };
  int k = 0;
  for (const auto& names : sets) {
    Image image = Random(3, 2, static_cast<int>(names.size()), 30 + k, -4, 4);
    image.channel_names = names;
    image.alpha_channel = -1;
    const std::string path = (dir / ("order" + std::to_string(k++) + ".exr")).string();
    WriteWithOiio(path, image, OIIO::TypeDesc::FLOAT);
    ExpectReadsAsOiio(path);
  }
}

// oiiotool's EXRs: tiled, MIP-mapped, half, uint, an offset data window, several parts.
TEST(IoExr, OiiotoolFilesReadAsOiioReadsThem) {
  if (std::system("command -v oiiotool > /dev/null 2>&1") != 0) GTEST_SKIP() << "no oiiotool";
  TempDir dir;
  const std::string src = (dir / "src.exr").string();
  Image image = Random(37, 23, 4, 40, -6, 6);
  image.SetMeta("Copyright", "CC0 test");
  ASSERT_TRUE(WriteImage(src, image).ok());
  const std::string d = "'" + dir.path().string() + "/";
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"tiled.exr", "'" + src + "' --tile 16 16 -d half -o " + d + "tiled.exr'"},
      {"tiled_float.exr", "'" + src + "' --tile 32 8 -d float -o " + d + "tiled_float.exr'"},
      {"mip.exr", "'" + src + "' -d half -otex " + d + "mip.exr'"},
      {"half.exr", "'" + src + "' -d half -o " + d + "half.exr'"},
      {"uint.exr", "'" + src + "' -d uint32 -o " + d + "uint.exr'"},
      {"window.exr",
       "'" + src + "' --origin +5+7 --fullsize 60x40+0+0 -d half -o " + d + "window.exr'"},
      {"negative.exr",
       "'" + src + "' --origin -3-2 --fullsize 50x30-6-4 -o " + d + "negative.exr'"},
      {"rgb.exr", "'" + src + "' --ch R,G,B -d half -o " + d + "rgb.exr'"},
      {"y.exr", "'" + src + "' --ch Y=R -o " + d + "y.exr'"},
      {"dwaa.exr", "'" + src + "' --compression dwaa:30 -d half -o " + d + "dwaa.exr'"},
      {"latlong.exr", "'" + src + "' -d half -oenv " + d + "latlong.exr'"},
      {"attributes.exr",
       "'" + src +
           "' --attrib XResolution 72.5 --attrib:type=float ratio 0.3333333 "
           "--attrib:type=int count 7 --attrib:type=matrix worldtocamera "
           "1,0,0,0,0,1,0,0,0,0,1,0,0.5,0,-2.25,1 --attrib:type=matrix worldtoscreen "
           "2,0,0,0,0,2,0,0,0,0,1,0,0,0,0,1 --attrib:type=vector dir "
           "0.1,0.2,0.3 -o " +
           d + "attributes.exr'"},
      {"parts.exr", "'" + src + "' '" + src + "' --ch R,G,B --siappend -o " + d + "parts.exr'"},
  };
  for (const auto& [name, args] : commands) {
    SCOPED_TRACE(name);
    ASSERT_EQ(std::system(("oiiotool " + args).c_str()), 0) << args;
    ExpectReadsAsOiio((dir / name).string());
  }
  ExpectReadsAsOiio((dir / "parts.exr").string(), 1);
  Expected<std::vector<Image>> parts = ReadAllSubimages((dir / "parts.exr").string());
  ASSERT_TRUE(parts.ok()) << parts.error().message;
  ASSERT_EQ(parts->size(), 2u);
  EXPECT_EQ((*parts)[1].channels, 3);
}

TEST(IoExr, EmbeddedExrReadsAsTheFile) {
  TempDir dir;
  const std::string path = (dir / "e.exr").string();
  ASSERT_TRUE(WriteImage(path, Random(5, 4, 3, 50)).ok());
  const std::string bytes = ReadFile(path);
  Expected<Image> mem =
      ReadImageMemory("embedded", ".exr", reinterpret_cast<const unsigned char*>(bytes.data()),
                      bytes.size(), 1 << 14, 1 << 28);
  ASSERT_TRUE(mem.ok()) << mem.error().message;
  Expected<Image> file = ReadImage(path);
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(AllBits(mem->pixels), AllBits(file->pixels));
  EXPECT_EQ(mem->channel_names, file->channel_names);
  ReadOptions none;
  none.subimage = -1;
  Expected<Image> negative = ReadImage(path, none);
  ASSERT_FALSE(negative.ok());
  EXPECT_NE(negative.error().message.find("it has no subimage -1 (it has 1)"), std::string::npos)
      << negative.error().message;
  none.subimage = 1;
  Expected<Image> second = ReadImage(path, none);
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.error().message.find("it has no subimage 1 (it has 1)"), std::string::npos)
      << second.error().message;
  Expected<Image> big =
      ReadImageMemory("embedded", ".exr", reinterpret_cast<const unsigned char*>(bytes.data()),
                      bytes.size(), 4, 1 << 28);
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.error().message.find("embedded: the image is 5x4, over the limit"),
            std::string::npos)
      << big.error().message;
  const std::string cut = bytes.substr(0, bytes.size() / 2);
  Expected<Image> truncated =
      ReadImageMemory("embedded", ".exr", reinterpret_cast<const unsigned char*>(cut.data()),
                      cut.size(), 1 << 14, 1 << 28);
  ASSERT_FALSE(truncated.ok());
  EXPECT_NE(truncated.error().message.find("'embedded': corrupt"), std::string::npos)
      << truncated.error().message;
}

TEST(IoExr, NamesAndMagic) {
  EXPECT_TRUE(exr::IsExrName("a.exr"));
  EXPECT_TRUE(exr::IsExrName("dir.x/A.EXR"));
  EXPECT_TRUE(exr::IsExrName("openexr"));
  EXPECT_TRUE(exr::IsExrName("b.sxr"));
  EXPECT_FALSE(exr::IsExrName("a.png"));
  EXPECT_FALSE(exr::IsExrName("exr.d/file"));
  EXPECT_FALSE(exr::IsExrName("/dev/stdout"));
  const unsigned char magic[] = {0x76, 0x2f, 0x31, 0x01, 2};
  EXPECT_TRUE(exr::HasMagic(magic, sizeof magic));
  EXPECT_FALSE(exr::HasMagic(magic, 3));
}

}  // namespace
}  // namespace lensmap::io
