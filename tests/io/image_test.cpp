// Tests of lib/io/image: formats, pixel types, colour conversion, metadata, atomic writes, errors.
#include "io/image.h"

#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "test_util.h"

namespace lensmap::io {
namespace {

namespace fs = std::filesystem;
using lensmap::test::ReadFile;
using lensmap::test::TempDir;
using lensmap::test::WriteFile;

double SrgbEncode(double linear) {
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}
double SrgbDecode(double encoded) {
  return encoded <= 0.04045 ? encoded / 12.92 : std::pow((encoded + 0.055) / 1.055, 2.4);
}

// A deterministic image with values in [lo, hi).
Image Ramp(int w, int h, int c, float lo, float hi) {
  Image image = MakeImage(w, h, c);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    image.pixels[i] = lo + (hi - lo) * static_cast<float>((i * 7919) % 1000) / 1000.0f;
  }
  return image;
}

int CountFiles(const fs::path& dir) {
  int n = 0;
  for (const auto& entry : fs::directory_iterator(dir)) n += entry.is_regular_file() ? 1 : 0;
  return n;
}

TEST(IoImage, ExrFloatRoundTripIsBitExactWithHdrAndAlpha) {
  TempDir dir;
  Image image = Ramp(7, 5, 4, -2.0f, 5000.0f);
  image.pixels[0] = 65504.0f * 4.0f;  // beyond half range: only float keeps it
  image.SetMeta("Copyright", "CC0 test");
  const std::string path = (dir / "a.exr").string();
  ASSERT_TRUE(WriteImage(path, image).ok());
  Expected<Image> back = ReadImage(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->width, 7);
  EXPECT_EQ(back->height, 5);
  EXPECT_EQ(back->channels, 4);
  EXPECT_EQ(back->alpha_channel, 3);
  EXPECT_EQ(back->channel_names, (std::vector<std::string>{"R", "G", "B", "A"}));
  EXPECT_EQ(back->source_type, PixelType::float32);
  EXPECT_EQ(back->source_format, "openexr");
  EXPECT_EQ(back->pixels, image.pixels);
  EXPECT_EQ(back->Meta("Copyright"), "CC0 test");
  EXPECT_EQ(back->Meta("Software").rfind("lensmap", 0), 0u);
}

TEST(IoImage, ExrHalfKeepsHalfTypeAndHdrValues) {
  TempDir dir;
  Image image = Ramp(8, 4, 3, 0.0f, 300.0f);
  const std::string path = (dir / "h.exr").string();
  WriteOptions options;
  options.pixel_type = PixelType::half;
  ASSERT_TRUE(WriteImage(path, image, options).ok());
  Expected<Image> back = ReadImage(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->source_type, PixelType::half);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    EXPECT_NEAR(back->pixels[i], image.pixels[i], image.pixels[i] * 1e-3 + 1e-6);
  }
  // Written again with the automatic type, the half image stays half and bit-exact.
  const std::string again = (dir / "h2.exr").string();
  ASSERT_TRUE(WriteImage(again, *back).ok());
  Expected<Image> back2 = ReadImage(again);
  ASSERT_TRUE(back2.ok());
  EXPECT_EQ(back2->source_type, PixelType::half);
  EXPECT_EQ(back2->pixels, back->pixels);
}

TEST(IoImage, FloatTiffAndHdrKeepValuesAboveOne) {
  TempDir dir;
  Image image = Ramp(6, 3, 3, 0.0f, 40.0f);
  const std::string tif = (dir / "f.tif").string();
  ASSERT_TRUE(WriteImage(tif, image).ok());
  Expected<Image> t = ReadImage(tif);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_EQ(t->pixels, image.pixels);
  const std::string hdr = (dir / "f.hdr").string();
  ASSERT_TRUE(WriteImage(hdr, image).ok());
  Expected<Image> h = ReadImage(hdr);
  ASSERT_TRUE(h.ok()) << h.error().message;
  // RGBE: 8-bit mantissas with an exponent shared by the pixel: error below max(RGB) / 128.
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const float* px = &image.pixels[i / 3 * 3];
    EXPECT_NEAR(h->pixels[i], image.pixels[i], std::max({px[0], px[1], px[2]}) / 128.0f);
  }
}

TEST(IoImage, Png8BitSrgbRoundTripThroughOcio) {
  TempDir dir;
  // Every 8-bit code, as linear values that encode exactly to k/255.
  Image image = MakeImage(256, 1, 3);
  for (int k = 0; k < 256; ++k) {
    for (int c = 0; c < 3; ++c) {
      image.pixel(k, 0)[c] = static_cast<float>(SrgbDecode(((k + 17 * c) % 256) / 255.0));
    }
  }
  const std::string path = (dir / "s.png").string();
  WriteOptions options;
  options.pixel_type = PixelType::uint8;
  ASSERT_TRUE(WriteImage(path, image, options).ok());

  // Stored codes: the sRGB encoding of the linear values, within 1/255 (here exactly k).
  ReadOptions raw;
  raw.decode_srgb = false;
  Expected<Image> codes = ReadImage(path, raw);
  ASSERT_TRUE(codes.ok()) << codes.error().message;
  EXPECT_EQ(codes->source_type, PixelType::uint8);
  for (int k = 0; k < 256; ++k) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(codes->pixel(k, 0)[c], ((k + 17 * c) % 256) / 255.0, 0.5 / 255.0);
    }
  }
  // Decoded: back to the linear values, within one code step in the encoded domain.
  Expected<Image> back = ReadImage(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    EXPECT_NEAR(SrgbEncode(back->pixels[i]), SrgbEncode(image.pixels[i]), 1.0 / 255.0);
    EXPECT_NEAR(back->pixels[i], image.pixels[i], 1e-5);
  }
  // A second round trip gives the same file content.
  const std::string again = (dir / "s2.png").string();
  ASSERT_TRUE(WriteImage(again, *back).ok());
  Expected<Image> codes2 = ReadImage(again, raw);
  ASSERT_TRUE(codes2.ok());
  EXPECT_EQ(codes2->pixels, codes->pixels);
}

TEST(IoImage, Png16BitRoundTripAndAlphaIsNotColourConverted) {
  TempDir dir;
  Image image = Ramp(9, 4, 4, 0.0f, 1.0f);
  const std::string path = (dir / "a16.png").string();
  WriteOptions options;
  options.pixel_type = PixelType::uint16;
  ASSERT_TRUE(WriteImage(path, image, options).ok());
  Expected<Image> back = ReadImage(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->source_type, PixelType::uint16);
  ASSERT_EQ(back->channels, 4);
  EXPECT_EQ(back->alpha_channel, 3);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    if (i % 4 == 3) {
      EXPECT_NEAR(back->pixels[i], image.pixels[i], 0.5 / 65535.0);  // alpha: linear code
    } else {
      EXPECT_NEAR(SrgbEncode(back->pixels[i]), SrgbEncode(image.pixels[i]), 1.0 / 65535.0);
    }
  }
  // 8-bit RGBA: the alpha codes are k/255 exactly, even where alpha is 0 (no premultiply).
  Image rgba = MakeImage(4, 1, 4);
  for (int x = 0; x < 4; ++x) {
    float* p = rgba.pixel(x, 0);
    p[0] = 0.5f;
    p[1] = 0.25f;
    p[2] = 1.0f;
    p[3] = x / 3.0f;
  }
  const std::string p8 = (dir / "a8.png").string();
  options.pixel_type = PixelType::uint8;
  ASSERT_TRUE(WriteImage(p8, rgba, options).ok());
  Expected<Image> b8 = ReadImage(p8);
  ASSERT_TRUE(b8.ok()) << b8.error().message;
  for (int x = 0; x < 4; ++x) {
    EXPECT_NEAR(b8->pixel(x, 0)[3], std::round(x / 3.0 * 255.0) / 255.0, 1e-6);
    EXPECT_NEAR(SrgbEncode(b8->pixel(x, 0)[0]), SrgbEncode(0.5), 1.0 / 255.0);
  }
}

TEST(IoImage, FloatImageToPngBecomesEightBitSrgb) {
  TempDir dir;
  Image image = Ramp(5, 5, 3, 0.0f, 1.0f);
  const std::string path = (dir / "f.png").string();
  ASSERT_TRUE(WriteImage(path, image).ok());
  Expected<Image> back = ReadImage(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->source_type, PixelType::uint8);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    EXPECT_NEAR(SrgbEncode(back->pixels[i]), SrgbEncode(image.pixels[i]), 0.5 / 255.0 + 1e-6);
  }
}

TEST(IoImage, EnvmapKindBecomesTheExrEnvmapAttribute) {
  TempDir dir;
  Image image = Ramp(4, 24, 3, 0.0f, 2.0f);
  const std::string cube = (dir / "cube.exr").string();
  WriteOptions options;
  options.envmap = EnvmapKind::cube;
  ASSERT_TRUE(WriteImage(cube, image, options).ok());
  // The OpenEXR header holds an attribute named "envmap" of type "envmap" (value 1 = cube).
  const std::string bytes = ReadFile(cube);
  const std::string attr = std::string("envmap\0envmap\0", 14);
  std::size_t at = bytes.find(attr);
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(bytes[at + 14 + 4], 1);  // int size, then the one-byte value
  Expected<Image> back = ReadImage(cube);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->Meta("textureformat"), "CubeFace Environment");
  EXPECT_EQ(back->Meta("oiio:sampleborder"), "1");  // set by OIIO only for real EXR envmaps

  Image ll = Ramp(8, 4, 3, 0.0f, 2.0f);
  const std::string latlong = (dir / "ll.exr").string();
  options.envmap = EnvmapKind::latlong;
  ASSERT_TRUE(WriteImage(latlong, ll, options).ok());
  const std::string llbytes = ReadFile(latlong);
  at = llbytes.find(attr);
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(llbytes[at + 14 + 4], 0);
  Expected<Image> llback = ReadImage(latlong);
  ASSERT_TRUE(llback.ok());
  EXPECT_EQ(llback->Meta("textureformat"), "LatLong Environment");

  // Without an envmap kind the textureformat read from the file is carried over.
  const std::string copy = (dir / "copy.exr").string();
  ASSERT_TRUE(WriteImage(copy, *llback).ok());
  Expected<Image> copied = ReadImage(copy);
  ASSERT_TRUE(copied.ok());
  EXPECT_EQ(copied->Meta("textureformat"), "LatLong Environment");
  // A plain image has no envmap attribute.
  const std::string plain = (dir / "plain.exr").string();
  ASSERT_TRUE(WriteImage(plain, Ramp(4, 4, 3, 0.0f, 1.0f)).ok());
  EXPECT_EQ(ReadFile(plain).find(attr), std::string::npos);
}

TEST(IoImage, ReadsAllSubimages) {
  TempDir dir;
  const std::string path = (dir / "multi.tif").string();
  {
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->supports("multiimage"));
    OIIO::ImageSpec specs[2] = {OIIO::ImageSpec(3, 2, 3, OIIO::TypeFloat),
                                OIIO::ImageSpec(5, 4, 1, OIIO::TypeFloat)};
    ASSERT_TRUE(out->open(path, 2, specs));
    std::vector<float> a(3 * 2 * 3, 0.25f), b(5 * 4, 7.0f);
    ASSERT_TRUE(out->write_image(OIIO::TypeFloat, a.data()));
    ASSERT_TRUE(out->open(path, specs[1], OIIO::ImageOutput::AppendSubimage));
    ASSERT_TRUE(out->write_image(OIIO::TypeFloat, b.data()));
    ASSERT_TRUE(out->close());
  }
  Expected<std::vector<Image>> all = ReadAllSubimages(path);
  ASSERT_TRUE(all.ok()) << all.error().message;
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ((*all)[0].width, 3);
  EXPECT_EQ((*all)[1].width, 5);
  EXPECT_EQ((*all)[1].channels, 1);
  EXPECT_EQ((*all)[1].pixels[0], 7.0f);
  ReadOptions second;
  second.subimage = 1;
  Expected<Image> one = ReadImage(path, second);
  ASSERT_TRUE(one.ok()) << one.error().message;
  EXPECT_EQ(one->height, 4);
  second.subimage = 5;
  Expected<Image> none = ReadImage(path, second);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("no subimage 5 (it has 2)"), std::string::npos)
      << none.error().message;
}

TEST(IoErrors, ReadNamesTheFileAndTheProblem) {
  TempDir dir;
  auto expect_error = [](const std::string& path, const std::string& needle) {
    Expected<Image> r = ReadImage(path);
    ASSERT_FALSE(r.ok()) << path;
    EXPECT_NE(r.error().message.find("'" + path + "'"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(needle), std::string::npos) << r.error().message;
  };
  expect_error((dir / "missing.exr").string(), "no such file");
  WriteFile(dir / "empty.png", "");
  expect_error((dir / "empty.png").string(), "empty");
  WriteFile(dir / "garbage.exr", std::string(200, 'x'));
  expect_error((dir / "garbage.exr").string(), "corrupt");
  WriteFile(dir / "notes.xyz", "just some text, not an image\n");
  expect_error((dir / "notes.xyz").string(), "unsupported");
  expect_error(dir.path().string(), "folder");

  // Truncated files of every kind, at several lengths.
  Image image = Ramp(32, 16, 3, 0.0f, 4.0f);
  for (const char* ext : {".exr", ".png", ".tif"}) {
    const std::string full = (dir / (std::string("full") + ext)).string();
    ASSERT_TRUE(WriteImage(full, image).ok());
    const std::string bytes = ReadFile(full);
    for (double frac : {0.1, 0.5, 0.9}) {
      const std::string cut =
          (dir / ("cut" + std::to_string(static_cast<int>(frac * 10)) + ext)).string();
      WriteFile(cut, bytes.substr(0, static_cast<std::size_t>(bytes.size() * frac)));
      Expected<Image> r = ReadImage(cut);
      ASSERT_FALSE(r.ok()) << cut;
      EXPECT_NE(r.error().message.find("'" + cut + "'"), std::string::npos) << r.error().message;
      EXPECT_NE(r.error().message.find("corrupt"), std::string::npos) << r.error().message;
    }
  }
}

TEST(IoErrors, FailedWritesLeaveNoFileAndKeepTheOldOne) {
  TempDir dir;
  Image rgba = Ramp(4, 4, 4, 0.0f, 1.0f);
  auto expect_error = [&](const std::string& path, const Image& image, const std::string& needle) {
    Status s = WriteImage(path, image);
    ASSERT_FALSE(s.ok()) << path;
    EXPECT_NE(s.error().message.find("'" + path + "'"), std::string::npos) << s.error().message;
    EXPECT_NE(s.error().message.find(needle), std::string::npos) << s.error().message;
  };
  expect_error((dir / "a.jpg").string(), rgba, "alpha");
  expect_error((dir / "a.hdr").string(), rgba, "cannot store");
  expect_error((dir / "a.unknownext").string(), rgba, "extension");
  expect_error((dir / "no" / "such" / "a.exr").string(), rgba, "does not exist");
  Image broken = rgba;
  broken.pixels.pop_back();
  expect_error((dir / "b.exr").string(), broken, "does not match");
  EXPECT_EQ(CountFiles(dir.path()), 0);

  // An existing file survives a failed overwrite; a good overwrite replaces it.
  const std::string keep = (dir / "keep.hdr").string();
  ASSERT_TRUE(WriteImage(keep, Ramp(4, 4, 3, 0.0f, 1.0f)).ok());
  const std::string before = ReadFile(keep);
  ASSERT_FALSE(WriteImage(keep, rgba).ok());
  EXPECT_EQ(ReadFile(keep), before);
  EXPECT_EQ(CountFiles(dir.path()), 1);
}

TEST(IoImage, WriteImagesIsAllOrNothing) {
  TempDir dir;
  Image rgb = Ramp(4, 4, 3, 0.0f, 1.0f);
  Image rgba = Ramp(4, 4, 4, 0.0f, 1.0f);
  const std::string a = (dir / "a.exr").string(), b = (dir / "b.jpg").string();
  Status s = WriteImages({{a, &rgb}, {b, &rgba}});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(CountFiles(dir.path()), 0);
  ASSERT_TRUE(WriteImages({{a, &rgb}, {b, &rgb}}).ok());
  EXPECT_EQ(CountFiles(dir.path()), 2);
}

TEST(IoColour, OcioConfigIsFoundAndConvertsSrgb) {
  Expected<std::string> config = FindOcioConfig();
  ASSERT_TRUE(config.ok()) << config.error().message;
  Expected<std::string> missing = FindOcioConfig("/nonexistent/config.ocio");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("'/nonexistent/config.ocio'"), std::string::npos);

  Image image = MakeImage(3, 1, 1);
  image.pixels = {0.0f, 0.5f, 1.0f};
  ASSERT_TRUE(ConvertColor(image, "sRGB", "linear").ok());
  EXPECT_NEAR(image.pixels[1], SrgbDecode(0.5), 1e-6);
  EXPECT_EQ(image.pixels[2], 1.0f);
  Status bad = ConvertColor(image, "sRGB", "no-such-space");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("no-such-space"), std::string::npos);
}

TEST(IoColour, OcioEnvironmentVariableOverridesTheShippedConfig) {
  TempDir dir;
  Expected<std::string> shipped = FindOcioConfig();
  ASSERT_TRUE(shipped.ok());
  const fs::path copy = dir / "my.ocio";
  fs::copy_file(*shipped, copy);
  const char* old = std::getenv("OCIO");
  const std::string saved = old ? old : "";
  setenv("OCIO", copy.string().c_str(), 1);
  Expected<std::string> found = FindOcioConfig();
  setenv("OCIO", (dir / "none.ocio").string().c_str(), 1);
  Expected<std::string> missing = FindOcioConfig();
  Expected<std::string> explicit_path = FindOcioConfig(*shipped);  // explicit beats OCIO
  if (old) {
    setenv("OCIO", saved.c_str(), 1);
  } else {
    unsetenv("OCIO");
  }
  ASSERT_TRUE(found.ok());
  EXPECT_EQ(*found, copy.string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("OCIO environment variable"), std::string::npos);
  ASSERT_TRUE(explicit_path.ok());
  EXPECT_EQ(*explicit_path, *shipped);
}

}  // namespace
}  // namespace lensmap::io

namespace lensmap::io {
namespace {

TEST(IoImage, ProbeReadsTheSizeFromTheHeaderAlone) {
  lensmap::test::TempDir dir;
  const std::string path = (dir.path() / "p.exr").string();
  ASSERT_TRUE(WriteImage(path, MakeImage(7, 5, 4)));
  auto size = lensmap::io::ProbeImage(path);
  ASSERT_TRUE(size) << size.error().message;
  EXPECT_EQ(size->width, 7);
  EXPECT_EQ(size->height, 5);
  EXPECT_EQ(size->channels, 4);
  // A header without its pixels still probes (the limit is checked before reading them).
  lensmap::test::WriteFile(dir.path() / "h.ppm", "P6\n3000 2000\n255\n");
  auto big = lensmap::io::ProbeImage((dir.path() / "h.ppm").string());
  ASSERT_TRUE(big) << big.error().message;
  EXPECT_EQ(big->width, 3000);
  EXPECT_EQ(big->height, 2000);
  EXPECT_FALSE(lensmap::io::ProbeImage((dir.path() / "missing.png").string()));
}

}  // namespace
}  // namespace lensmap::io
