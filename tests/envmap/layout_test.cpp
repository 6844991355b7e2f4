// Tests of lib/envmap/layout: stored cube layouts (orientation pinned against OpenGL and
// OpenEXR), pack/unpack and file round trips, layout detection, bad input.
#include "envmap/layout.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "envmap/mapping.h"
#include "test_util.h"

namespace lensmap::envmap {
namespace {

using lensmap::test::TempDir;

constexpr Layout kSingleImageCubeLayouts[] = {Layout::hcross, Layout::vcross,   Layout::hstrip,
                                              Layout::vstrip, Layout::exr_cube, Layout::rman_3x2};

// A cube whose every texel value is unique: face, column, row, channel encoded, plus HDR.
CubeMap NumberedCube(int n, int channels) {
  CubeMap cube = MakeCubeMap(n, channels);
  for (int f = 0; f < 6; ++f) {
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        for (int c = 0; c < channels; ++c) {
          cube.texel(f, x, y)[c] = 10000.0f * f + 100.0f * y + x + 0.25f * c + (c == 0 ? 1e3f : 0);
        }
      }
    }
  }
  return cube;
}

bool SameCube(const CubeMap& a, const CubeMap& b) {
  return a.size == b.size && a.channels == b.channels && a.faces == b.faces;
}

io::Image SizedImage(int w, int h, const std::string& textureformat = "",
                     const std::string& format = "") {
  io::Image image = io::MakeImage(w, h, 3);
  if (!textureformat.empty()) image.SetMeta("textureformat", textureformat);
  image.source_format = format;
  return image;
}

TEST(LayoutNames, ParseAndPrint) {
  for (Layout l : {Layout::faces, Layout::hcross, Layout::vcross, Layout::hstrip, Layout::vstrip,
                   Layout::exr_cube, Layout::rman_3x2, Layout::latlong}) {
    Expected<Layout> parsed = ParseLayout(ToString(l));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, l);
  }
  EXPECT_EQ(*ParseLayout("EXR_CUBE"), Layout::exr_cube);
  EXPECT_EQ(*ParseLayout("equirect"), Layout::latlong);
  Expected<Layout> bad = ParseLayout("octahedral");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("unknown layout 'octahedral'"), std::string::npos);
  EXPECT_NE(bad.error().message.find(LayoutNames()), std::string::npos);
  EXPECT_EQ(FacePath("env_{face}.exr", 3), "env_ny.exr");
  EXPECT_EQ(FacePath("{face}/x_{face}.png", 4), "pz/x_pz.png");
  EXPECT_TRUE(HasFacePattern("a{face}.exr"));
  EXPECT_FALSE(HasFacePattern("a.exr"));
}

TEST(LayoutPack, EveryLayoutRoundTripsBitExactly) {
  const CubeMap cube = NumberedCube(5, 4);
  for (Layout l : kSingleImageCubeLayouts) {
    Expected<io::Image> image = PackCube(cube, l);
    ASSERT_TRUE(image.ok()) << ToString(l);
    Expected<LayoutGrid> grid = GridOf(l);
    ASSERT_TRUE(grid.ok());
    EXPECT_EQ(image->width, grid->cols * 5);
    EXPECT_EQ(image->height, grid->rows * 5);
    EXPECT_EQ(image->channels, 4);
    Expected<CubeMap> back = UnpackCube(*image, l, "test");
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_TRUE(SameCube(*back, cube)) << ToString(l);
  }
  Expected<std::array<io::Image, 6>> faces = PackFaces(cube);
  ASSERT_TRUE(faces.ok());
  std::array<std::string, 6> names;
  Expected<CubeMap> back = UnpackFaces(*faces, names);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(SameCube(*back, cube));
}

// The direction of the centre of image pixel (px, py) under layout `l`, via the layout's cells and
// the OpenGL face mapping; false for an unused cell.
bool StoredPixelDirection(Layout l, int n, int px, int py, glm::dvec3* dir) {
  const LayoutGrid grid = *GridOf(l);
  for (int f = 0; f < 6; ++f) {
    const FaceCell& c = grid.cells[f];
    if (px / n != c.col || py / n != c.row) continue;
    const int lx = px % n, ly = py % n;
    const int x = c.flip_x ? n - 1 - lx : lx;
    const int y = c.flip_y ? n - 1 - ly : ly;
    *dir = glm::normalize(CubeTexelToDirection(f, x, y, n));
    return true;
  }
  return false;
}

TEST(LayoutOrientation, CellCentresLookAlongTheDocumentedAxes) {
  // The centre pixel of each cell looks along the face's axis, at the documented cell.
  const int n = 5;  // odd: the centre pixel is exactly on the axis
  struct Expect {
    Layout layout;
    int col, row;
    glm::dvec3 axis;
  };
  const Expect expects[] = {
      {Layout::hcross, 1, 0, {0, 1, 0}},    {Layout::hcross, 0, 1, {-1, 0, 0}},
      {Layout::hcross, 1, 1, {0, 0, 1}},    {Layout::hcross, 2, 1, {1, 0, 0}},
      {Layout::hcross, 3, 1, {0, 0, -1}},   {Layout::hcross, 1, 2, {0, -1, 0}},
      {Layout::vcross, 1, 3, {0, 0, -1}},   {Layout::vcross, 1, 2, {0, -1, 0}},
      {Layout::hstrip, 0, 0, {1, 0, 0}},    {Layout::hstrip, 5, 0, {0, 0, -1}},
      {Layout::vstrip, 0, 2, {0, 1, 0}},    {Layout::exr_cube, 0, 3, {0, -1, 0}},
      {Layout::rman_3x2, 1, 0, {0, 1, 0}},  {Layout::rman_3x2, 0, 1, {-1, 0, 0}},
      {Layout::rman_3x2, 2, 1, {0, 0, -1}},
  };
  for (const Expect& e : expects) {
    glm::dvec3 dir;
    ASSERT_TRUE(StoredPixelDirection(e.layout, n, e.col * n + 2, e.row * n + 2, &dir));
    EXPECT_NEAR(glm::distance(dir, e.axis), 0.0, 1e-12) << ToString(e.layout);
  }
  // Strips and the 3x2 keep OpenGL orientation: cell-local (0,0) is the face's texel (0,0).
  const CubeMap cube = NumberedCube(n, 1);
  for (Layout l : {Layout::hstrip, Layout::vstrip, Layout::rman_3x2, Layout::hcross}) {
    io::Image image = *PackCube(cube, l);
    const LayoutGrid grid = *GridOf(l);
    for (int f = 0; f < 6; ++f) {
      EXPECT_EQ(image.pixel(grid.cells[f].col * n + 1, grid.cells[f].row * n + 3)[0],
                cube.texel(f, 1, 3)[0])
          << ToString(l) << " face " << f;
    }
  }
}

TEST(LayoutOrientation, CrossesAreSeamless) {
  // Neighbouring image pixels inside the cross are neighbouring directions on the sphere.
  const int n = 16;
  const double max_angle = 2.5 * (2.0 / n);  // a little over two texels at the face centre
  for (Layout l : {Layout::hcross, Layout::vcross}) {
    const LayoutGrid grid = *GridOf(l);
    int checked = 0;
    for (int py = 0; py < grid.rows * n; ++py) {
      for (int px = 0; px < grid.cols * n; ++px) {
        glm::dvec3 a, b;
        if (!StoredPixelDirection(l, n, px, py, &a)) continue;
        for (auto [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
          if (px + dx >= grid.cols * n || py + dy >= grid.rows * n) continue;
          if (!StoredPixelDirection(l, n, px + dx, py + dy, &b)) continue;
          ASSERT_LT(std::acos(std::min(1.0, glm::dot(a, b))), max_angle)
              << ToString(l) << " at " << px << "," << py;
          ++checked;
        }
      }
    }
    EXPECT_GT(checked, 6 * n * n);
  }
}

// OpenEXR's cube map (ImfEnvmap.cpp), restated: the inverse of CubeMap::pixelPosition takes local
// pixel (lx, ly) of face `face`'s N x N slot to the face position pif, and CubeMap::direction
// gives the direction for pos = 2 pif / (N-1) - 1 (edge-inclusive). Here pos is taken at texel
// centres, 2 (pif + 0.5) / N - 1, which is how lensmap reads the file. Normalised.
glm::dvec3 ExrCubeDirection(int face, int lx, int ly, int n) {
  const int rx = n - 1 - lx, ry = n - 1 - ly;  // reversed local coordinates
  // pif per face: +X (ry, lx), -X (ry, rx), +Y (lx, ry), -Y (lx, ly), +Z (rx, ry), -Z (lx, ry).
  const int pif[6][2] = {{ry, lx}, {ry, rx}, {lx, ry}, {lx, ly}, {rx, ry}, {lx, ry}};
  const double a = 2.0 * (pif[face][0] + 0.5) / n - 1.0;
  const double b = 2.0 * (pif[face][1] + 0.5) / n - 1.0;
  // CubeMap::direction: X faces (+-1, a, b), Y faces (a, +-1, b), Z faces (a, b, +-1).
  const double sign = face % 2 == 0 ? 1.0 : -1.0;
  glm::dvec3 dir;
  if (face < 2) {
    dir = {sign, a, b};
  } else if (face < 4) {
    dir = {a, sign, b};
  } else {
    dir = {a, b, sign};
  }
  return glm::normalize(dir);
}

TEST(LayoutOrientation, ExrCubeMatchesOpenExrImfEnvmap) {
  // The direction OpenEXR gives each stored pixel equals OpenGL's for the texel lensmap unpacks
  // that pixel into.
  const int n = 6;
  for (int py = 0; py < 6 * n; ++py) {
    for (int px = 0; px < n; ++px) {
      const int face = py / n, lx = px, ly = py % n;
      const glm::dvec3 exr = ExrCubeDirection(face, lx, ly, n);
      glm::dvec3 ours;
      ASSERT_TRUE(StoredPixelDirection(Layout::exr_cube, n, px, py, &ours));
      EXPECT_NEAR(glm::distance(ours, exr), 0.0, 1e-12)
          << "face " << face << " pixel " << lx << "," << ly;
    }
  }
}

TEST(LayoutDetect, MetadataFirstThenAspectRatio) {
  EXPECT_EQ(*DetectLayout(SizedImage(64, 32), "f"), Layout::latlong);
  EXPECT_EQ(*DetectLayout(SizedImage(64, 48), "f"), Layout::hcross);
  EXPECT_EQ(*DetectLayout(SizedImage(48, 64), "f"), Layout::vcross);
  EXPECT_EQ(*DetectLayout(SizedImage(96, 16), "f"), Layout::hstrip);
  EXPECT_EQ(*DetectLayout(SizedImage(48, 32), "f"), Layout::rman_3x2);
  EXPECT_EQ(*DetectLayout(SizedImage(16, 96, "CubeFace Environment", "openexr"), "f"),
            Layout::exr_cube);
  EXPECT_EQ(*DetectLayout(SizedImage(16, 96, "CubeFace Environment", "dds"), "f"), Layout::vstrip);
  EXPECT_EQ(*DetectLayout(SizedImage(48, 32, "CubeFace Environment", "tiff"), "f"),
            Layout::rman_3x2);
  EXPECT_EQ(*DetectLayout(SizedImage(100, 40, "LatLong Environment", "openexr"), "f"),
            Layout::latlong);
  io::Image marked = SizedImage(16, 96);
  marked.SetMeta("lensmap:layout", "vstrip");
  EXPECT_EQ(*DetectLayout(marked, "f"), Layout::vstrip);
  marked.SetMeta("lensmap:layout", "hstrip");  // does not fit: falls back to the aspect ratio
  EXPECT_FALSE(DetectLayout(marked, "f").ok());
}

TEST(LayoutDetect, AmbiguousOrUnknownSizesAreRefused) {
  Expected<Layout> ambiguous = DetectLayout(SizedImage(16, 96), "'in.exr'");
  ASSERT_FALSE(ambiguous.ok());
  const std::string& m = ambiguous.error().message;
  EXPECT_NE(m.find("'in.exr'"), std::string::npos) << m;
  EXPECT_NE(m.find("ambiguous"), std::string::npos) << m;
  EXPECT_NE(m.find("vstrip"), std::string::npos) << m;
  EXPECT_NE(m.find("exr-cube"), std::string::npos) << m;
  EXPECT_NE(m.find("--in-layout"), std::string::npos) << m;

  Expected<Layout> odd = DetectLayout(SizedImage(50, 30), "'odd.png'");
  ASSERT_FALSE(odd.ok());
  EXPECT_NE(odd.error().message.find("50x30"), std::string::npos) << odd.error().message;
  EXPECT_NE(odd.error().message.find("--in-layout"), std::string::npos);
  Expected<Layout> bad_cube = DetectLayout(SizedImage(30, 30, "CubeFace Environment"), "'c.exr'");
  ASSERT_FALSE(bad_cube.ok());
  EXPECT_NE(bad_cube.error().message.find("30x30"), std::string::npos);
}

TEST(LayoutErrors, SizesThatDoNotFitAndBadFaces) {
  for (auto [l, w, h] : {std::tuple{Layout::hcross, 65, 48}, std::tuple{Layout::vcross, 48, 60},
                         std::tuple{Layout::vstrip, 16, 95}, std::tuple{Layout::hstrip, 96, 15},
                         std::tuple{Layout::exr_cube, 17, 96}, std::tuple{Layout::rman_3x2, 48, 33},
                         std::tuple{Layout::hcross, 3, 2}}) {
    Expected<CubeMap> cube = UnpackCube(SizedImage(w, h), l, "'x.exr'");
    ASSERT_FALSE(cube.ok()) << ToString(l);
    const std::string& m = cube.error().message;
    EXPECT_NE(m.find("'x.exr'"), std::string::npos) << m;
    EXPECT_NE(m.find("does not fit the " + std::string(ToString(l))), std::string::npos) << m;
  }
  EXPECT_FALSE(UnpackCube(SizedImage(64, 32), Layout::latlong, "x").ok());
  EXPECT_FALSE(PackCube(NumberedCube(2, 1), Layout::faces).ok());

  std::array<std::string, 6> names = {"'px'", "'nx'", "'py'", "'ny'", "'pz'", "'nz'"};
  std::array<io::Image, 6> faces;
  for (auto& f : faces) f = io::MakeImage(8, 8, 3);
  faces[2] = io::MakeImage(8, 7, 3);
  Expected<CubeMap> not_square = UnpackFaces(faces, names);
  ASSERT_FALSE(not_square.ok());
  EXPECT_NE(not_square.error().message.find("'py'"), std::string::npos);
  EXPECT_NE(not_square.error().message.find("not square"), std::string::npos);
  faces[2] = io::MakeImage(4, 4, 3);
  Expected<CubeMap> unequal = UnpackFaces(faces, names);
  ASSERT_FALSE(unequal.ok());
  EXPECT_NE(unequal.error().message.find("'py'"), std::string::npos);
  EXPECT_NE(unequal.error().message.find("all six must be equal"), std::string::npos);
  faces[2] = io::MakeImage(8, 8, 4);
  EXPECT_FALSE(UnpackFaces(faces, names).ok());
}

TEST(LayoutFiles, EveryLayoutThroughRealFilesIsBitExact) {
  TempDir dir;
  const CubeMap cube = NumberedCube(8, 4);  // with alpha
  io::Image info = io::MakeImage(1, 1, 4);
  info.pixels.clear();
  info.SetMeta("Copyright", "test");
  for (Layout l : kSingleImageCubeLayouts) {
    const std::string path = (dir / (std::string(ToString(l)) + ".exr")).string();
    ASSERT_TRUE(WriteCube(path, cube, l, info).ok()) << ToString(l);
    // Detected without help: from the envmap attribute (exr-cube) or lensmap:layout.
    Expected<EnvironmentImage> env = ReadEnvironment(path, std::nullopt);
    ASSERT_TRUE(env.ok()) << env.error().message;
    EXPECT_EQ(env->layout, l);
    EXPECT_TRUE(SameCube(env->cube, cube)) << ToString(l);
    EXPECT_EQ(env->info.alpha_channel, 3);
    EXPECT_EQ(env->info.Meta("Copyright"), "test");
    EXPECT_EQ(env->info.Meta("textureformat"), l == Layout::exr_cube ? "CubeFace Environment" : "")
        << ToString(l);
    // And with the layout forced.
    Expected<EnvironmentImage> forced = ReadEnvironment(path, l);
    ASSERT_TRUE(forced.ok());
    EXPECT_TRUE(SameCube(forced->cube, cube));
  }
  // Six face files.
  const std::string pattern = (dir / "face_{face}.exr").string();
  ASSERT_TRUE(WriteCube(pattern, cube, Layout::faces, info).ok());
  for (int f = 0; f < 6; ++f) EXPECT_TRUE(std::filesystem::exists(FacePath(pattern, f)));
  Expected<EnvironmentImage> faces = ReadEnvironment(pattern, std::nullopt);
  ASSERT_TRUE(faces.ok()) << faces.error().message;
  EXPECT_EQ(faces->layout, Layout::faces);
  EXPECT_TRUE(SameCube(faces->cube, cube));
  // A lat-long map.
  LatLongMap ll = MakeLatLongMap(16, 8, 3);
  for (std::size_t i = 0; i < ll.pixels.size(); ++i) ll.pixels[i] = 0.5f * i;
  const std::string llpath = (dir / "ll.exr").string();
  ASSERT_TRUE(WriteLatLong(llpath, ll, info).ok());
  Expected<EnvironmentImage> llenv = ReadEnvironment(llpath, std::nullopt);
  ASSERT_TRUE(llenv.ok());
  EXPECT_EQ(llenv->layout, Layout::latlong);
  EXPECT_EQ(llenv->latlong.pixels, ll.pixels);
  EXPECT_EQ(llenv->info.Meta("textureformat"), "LatLong Environment");
}

TEST(LayoutFiles, FaceFileErrorsNameTheFile) {
  TempDir dir;
  const CubeMap cube = NumberedCube(4, 3);
  const std::string pattern = (dir / "f_{face}.exr").string();
  io::Image info;
  ASSERT_TRUE(WriteCube(pattern, cube, Layout::faces, info).ok());
  std::filesystem::remove(FacePath(pattern, 3));
  Expected<EnvironmentImage> missing = ReadEnvironment(pattern, std::nullopt);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find(FacePath(pattern, 3)), std::string::npos)
      << missing.error().message;
  EXPECT_NE(missing.error().message.find("no such file"), std::string::npos);
  // A face of another size.
  ASSERT_TRUE(io::WriteImage(FacePath(pattern, 3), io::MakeImage(5, 5, 3)).ok());
  Expected<EnvironmentImage> unequal = ReadEnvironment(pattern, std::nullopt);
  ASSERT_FALSE(unequal.ok());
  EXPECT_NE(unequal.error().message.find(FacePath(pattern, 3)), std::string::npos);
  // {face} with another layout, faces without {face}.
  EXPECT_FALSE(ReadEnvironment(pattern, Layout::hcross).ok());
  Expected<EnvironmentImage> no_pattern = ReadEnvironment((dir / "a.exr").string(), Layout::faces);
  ASSERT_FALSE(no_pattern.ok());
  EXPECT_NE(no_pattern.error().message.find("{face}"), std::string::npos);
  EXPECT_FALSE(WriteCube((dir / "a.exr").string(), cube, Layout::faces, info).ok());
  EXPECT_FALSE(WriteCube(pattern, cube, Layout::hcross, info).ok());
  // A size that does not fit the forced layout names the file.
  const std::string odd = (dir / "odd.exr").string();
  ASSERT_TRUE(io::WriteImage(odd, io::MakeImage(30, 20, 3)).ok());
  Expected<EnvironmentImage> bad = ReadEnvironment(odd, Layout::hcross);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find(odd), std::string::npos);
  EXPECT_NE(bad.error().message.find("does not fit"), std::string::npos);
}

}  // namespace
}  // namespace lensmap::envmap
