// lensmap — environment maps: stored layouts of cube maps and lat-long maps.
#include "envmap/layout.h"
#include "core/text.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>

namespace lensmap::envmap {

namespace {

std::string SizeText(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

constexpr Layout kAllLayouts[] = {Layout::faces,    Layout::hcross, Layout::vcross,
                                  Layout::hstrip,   Layout::vstrip, Layout::exr_cube,
                                  Layout::rman_3x2, Layout::latlong};

// Copies face `f` between the cube and an image holding it in `cell` (face size n).
void CopyFace(const CubeMap& cube, int f, const FaceCell& cell, io::Image* image) {
  const int n = cube.size;
  const std::size_t nc = static_cast<std::size_t>(cube.channels);
  for (int y = 0; y < n; ++y) {
    const int ys = cell.row * n + (cell.flip_y ? n - 1 - y : y);
    for (int x = 0; x < n; ++x) {
      const int xs = cell.col * n + (cell.flip_x ? n - 1 - x : x);
      std::memcpy(image->pixel(xs, ys), cube.texel(f, x, y), nc * sizeof(float));
    }
  }
}
void CopyFace(const io::Image& image, const FaceCell& cell, int f, CubeMap* cube) {
  const int n = cube->size;
  const std::size_t nc = static_cast<std::size_t>(cube->channels);
  for (int y = 0; y < n; ++y) {
    const int ys = cell.row * n + (cell.flip_y ? n - 1 - y : y);
    for (int x = 0; x < n; ++x) {
      const int xs = cell.col * n + (cell.flip_x ? n - 1 - x : x);
      std::memcpy(cube->texel(f, x, y), image.pixel(xs, ys), nc * sizeof(float));
    }
  }
}

bool ImageConsistent(const io::Image& image) {
  return image.width > 0 && image.height > 0 && image.channels > 0 &&
         image.pixels.size() ==
             static_cast<std::size_t>(image.width) * image.height * image.channels;
}

// `info` reduced to what a written file should inherit, with the pixels of `image`, marked with
// "lensmap:layout" = `layout` (none for faces).
io::Image WithInfo(io::Image image, const io::Image& info, Layout layout) {
  if (static_cast<int>(info.channel_names.size()) == image.channels) {
    image.channel_names = info.channel_names;
    image.alpha_channel = info.alpha_channel;
  }
  image.source_type = info.source_type;
  image.source_format = info.source_format;
  image.metadata.clear();
  for (const auto& kv : info.metadata) {
    if (kv.first != "textureformat" && kv.first != "lensmap:layout") {
      image.metadata.push_back(kv);
    }
  }
  if (layout != Layout::faces) image.SetMeta("lensmap:layout", ToString(layout));
  return image;
}

bool IsExrPath(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".exr" || ext == ".sxr" || ext == ".mxr";
}

// Strips `info` to the file description (no pixels).
io::Image InfoOf(const io::Image& image) {
  io::Image info;
  info.width = image.width;
  info.height = image.height;
  info.channels = image.channels;
  info.channel_names = image.channel_names;
  info.alpha_channel = image.alpha_channel;
  info.source_type = image.source_type;
  info.source_format = image.source_format;
  info.metadata = image.metadata;
  return info;
}

}  // namespace

std::string_view ToString(Layout layout) {
  switch (layout) {
    case Layout::faces:
      return "faces";
    case Layout::hcross:
      return "hcross";
    case Layout::vcross:
      return "vcross";
    case Layout::hstrip:
      return "hstrip";
    case Layout::vstrip:
      return "vstrip";
    case Layout::exr_cube:
      return "exr-cube";
    case Layout::rman_3x2:
      return "rman-3x2";
    case Layout::latlong:
      return "latlong";
  }
  return "?";
}

std::string LayoutNames() {
  std::string names;
  for (Layout l : kAllLayouts) {
    if (!names.empty()) names += ", ";
    names += ToString(l);
  }
  return names;
}

Expected<Layout> ParseLayout(std::string_view name) {
  std::string s(name);
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) {
    return c == '_' ? '-' : static_cast<char>(std::tolower(c));
  });
  for (Layout l : kAllLayouts) {
    if (s == ToString(l)) return l;
  }
  if (s == "lat-long" || s == "equirect" || s == "equirectangular") return Layout::latlong;
  if (s == "exrcube") return Layout::exr_cube;
  if (s == "rman" || s == "3x2" || s == "rman3x2") return Layout::rman_3x2;
  return Error{"unknown layout '" + std::string(name) + "' (choose one of " + LayoutNames() + ")"};
}

bool IsCubeLayout(Layout layout) {
  return layout != Layout::latlong;
}

std::string_view FaceName(int face) {
  static constexpr std::string_view kNames[6] = {"px", "nx", "py", "ny", "pz", "nz"};
  return kNames[face];
}

bool HasFacePattern(std::string_view path) {
  return path.find("{face}") != std::string::npos;
}

std::string FacePath(std::string_view pattern, int face) {
  std::string out(pattern);
  const std::string key = "{face}";
  for (std::size_t at = out.find(key); at != std::string::npos; at = out.find(key, at)) {
    out.replace(at, key.size(), FaceName(face));
    at += 2;
  }
  return out;
}

Expected<LayoutGrid> GridOf(Layout layout) {
  LayoutGrid g;
  using F = FaceCell;
  switch (layout) {
    case Layout::hcross:  // .  +Y .  . / -X +Z +X -Z / .  -Y .  .
      g.cols = 4;
      g.rows = 3;
      g.cells = {F{2, 1}, F{0, 1}, F{1, 0}, F{1, 2}, F{1, 1}, F{3, 1}};
      return g;
    case Layout::vcross:  // .  +Y . / -X +Z +X / .  -Y . / .  -Z(180) .
      g.cols = 3;
      g.rows = 4;
      g.cells = {F{2, 1}, F{0, 1}, F{1, 0}, F{1, 2}, F{1, 1}, F{1, 3, true, true}};
      return g;
    case Layout::hstrip:
      g.cols = 6;
      g.rows = 1;
      for (int f = 0; f < 6; ++f) g.cells[f] = F{f, 0};
      return g;
    case Layout::vstrip:
      g.cols = 1;
      g.rows = 6;
      for (int f = 0; f < 6; ++f) g.cells[f] = F{0, f};
      return g;
    case Layout::exr_cube:  // ImfEnvmap: X and Z faces flipped left-right, Y faces top-bottom
      g.cols = 1;
      g.rows = 6;
      for (int f = 0; f < 6; ++f) {
        const bool y_face = f == 2 || f == 3;
        g.cells[f] = F{0, f, !y_face, y_face};
      }
      return g;
    case Layout::rman_3x2:  // +X +Y +Z / -X -Y -Z
      g.cols = 3;
      g.rows = 2;
      g.cells = {F{0, 0}, F{0, 1}, F{1, 0}, F{1, 1}, F{2, 0}, F{2, 1}};
      return g;
    case Layout::faces:
    case Layout::latlong:
      break;
  }
  return Error{"layout '" + std::string(ToString(layout)) + "' is not a single-image cube layout"};
}

Expected<io::Image> PackCube(const CubeMap& cube, Layout layout) {
  Expected<LayoutGrid> grid = GridOf(layout);
  if (!grid) return grid.error();
  if (Status valid = Validate(cube); !valid) return valid.error();
  io::Image image = io::MakeImage(grid->cols * cube.size, grid->rows * cube.size, cube.channels);
  for (int f = 0; f < 6; ++f) CopyFace(cube, f, grid->cells[f], &image);
  return image;
}

Expected<std::array<io::Image, 6>> PackFaces(const CubeMap& cube) {
  if (Status valid = Validate(cube); !valid) return valid.error();
  std::array<io::Image, 6> faces;
  for (int f = 0; f < 6; ++f) {
    faces[f] = io::MakeImage(cube.size, cube.size, cube.channels);
    CopyFace(cube, f, FaceCell{}, &faces[f]);
  }
  return faces;
}

Expected<CubeMap> UnpackCube(const io::Image& image, Layout layout, std::string_view what) {
  Expected<LayoutGrid> grid = GridOf(layout);
  if (!grid) return Error{std::string(what) + ": " + grid.error().message};
  if (!ImageConsistent(image)) {
    return Error{std::string(what) + ": the image is empty or inconsistent"};
  }
  const int n = image.width / grid->cols;
  if (n < 1 || image.width != grid->cols * n || image.height != grid->rows * n) {
    const int n_w = std::max(1, image.width / grid->cols);
    const int n_h = std::max(1, image.height / grid->rows);
    std::string hint = "it must be " + std::to_string(grid->cols) + "N x " +
                       std::to_string(grid->rows) + "N for a face size N";
    hint += " (e.g. " + SizeText(grid->cols * n_w, grid->rows * n_w);
    if (n_h != n_w) hint += " or " + SizeText(grid->cols * n_h, grid->rows * n_h);
    hint += ")";
    return Error{std::string(what) + ": image size " + SizeText(image.width, image.height) +
                 " does not fit the " + std::string(ToString(layout)) + " layout (" +
                 std::to_string(grid->cols) + "x" + std::to_string(grid->rows) +
                 " square faces): " + hint};
  }
  CubeMap cube = MakeCubeMap(n, image.channels);
  for (int f = 0; f < 6; ++f) CopyFace(image, grid->cells[f], f, &cube);
  return cube;
}

Expected<CubeMap> UnpackFaces(const std::array<io::Image, 6>& faces,
                              const std::array<std::string, 6>& names) {
  for (int f = 0; f < 6; ++f) {
    const io::Image& im = faces[f];
    if (!ImageConsistent(im)) return Error{names[f] + ": the image is empty or inconsistent"};
    if (im.width != im.height) {
      return Error{names[f] + ": cube face " + std::string(FaceName(f)) + " is " +
                   SizeText(im.width, im.height) + ", not square"};
    }
    if (f > 0 && (im.width != faces[0].width || im.channels != faces[0].channels)) {
      return Error{names[f] + ": cube face " + std::string(FaceName(f)) + " is " +
                   SizeText(im.width, im.height) + " with " + std::to_string(im.channels) +
                   " channels, but face px (" + names[0] + ") is " +
                   SizeText(faces[0].width, faces[0].height) + " with " +
                   std::to_string(faces[0].channels) + " channels: all six must be equal"};
    }
  }
  CubeMap cube = MakeCubeMap(faces[0].width, faces[0].channels);
  for (int f = 0; f < 6; ++f) CopyFace(faces[f], FaceCell{}, f, &cube);
  return cube;
}

io::Image LatLongToImage(const LatLongMap& map) {
  io::Image image = io::MakeImage(map.width, map.height, map.channels);
  image.pixels = map.pixels;
  return image;
}

Expected<LatLongMap> ImageToLatLong(const io::Image& image, std::string_view what) {
  if (!ImageConsistent(image)) {
    return Error{std::string(what) + ": the image is empty or inconsistent"};
  }
  LatLongMap map;
  map.width = image.width;
  map.height = image.height;
  map.channels = image.channels;
  map.pixels = image.pixels;
  return map;
}

Expected<Layout> DetectLayout(const io::Image& image, std::string_view what,
                              std::string_view option) {
  const std::string pass = "; pass " + std::string(option);
  const int w = image.width, h = image.height;
  const std::string size = SizeText(w, h);
  const std::string tf = image.Meta("textureformat");
  if (tf == "LatLong Environment") return Layout::latlong;
  if (tf == "CubeFace Environment") {
    if (w > 0 && h == 6 * w) {
      return image.source_format == "openexr" ? Layout::exr_cube : Layout::vstrip;
    }
    if (w > 0 && 2 * w == 3 * h && w % 3 == 0) return Layout::rman_3x2;
    return Error{std::string(what) + ": marked as a cube map (textureformat \"" + tf +
                 "\") but its size " + size +
                 " is neither 1:6 (exr-cube, vstrip) nor 3:2 (rman-3x2)" + pass + " (" +
                 LayoutNames() + ")"};
  }
  // Written by lensmap: trusted when the size fits.
  if (Expected<Layout> mark = ParseLayout(image.Meta("lensmap:layout"));
      mark && *mark != Layout::faces) {
    if (*mark == Layout::latlong) return *mark;
    if (Expected<LayoutGrid> g = GridOf(*mark);
        g && w % g->cols == 0 && w / g->cols * g->rows == h) {
      return *mark;
    }
  }
  if (w > 0 && h > 0) {
    if (w == 2 * h) return Layout::latlong;
    if (3 * w == 4 * h && w % 4 == 0) return Layout::hcross;
    if (4 * w == 3 * h && w % 3 == 0) return Layout::vcross;
    if (w == 6 * h) return Layout::hstrip;
    if (2 * w == 3 * h && w % 3 == 0) return Layout::rman_3x2;
    if (h == 6 * w) {
      return Error{std::string(what) + ": its size " + size +
                   " (1:6) is ambiguous: it could be vstrip (OpenGL-oriented faces) or exr-cube "
                   "(OpenEXR's cube map; its envmap attribute is missing)" +
                   pass + " vstrip or " + std::string(option) + " exr-cube"};
    }
  }
  return Error{std::string(what) + ": cannot tell the layout from its size " + size +
               " (latlong is 2:1, hcross 4:3, vcross 3:4, hstrip 6:1, vstrip and exr-cube 1:6, "
               "rman-3x2 3:2) and it has no environment map metadata" +
               pass + " (" + LayoutNames() + ")"};
}

Expected<EnvironmentImage> ReadEnvironment(const std::string& path, std::optional<Layout> layout,
                                           const io::ReadOptions& options,
                                           std::string_view layout_option) {
  EnvironmentImage env;
  const bool pattern = HasFacePattern(path);
  if (pattern && layout && *layout != Layout::faces) {
    return Error{Quote(path) + ": a path with {face} names six face files, but the layout is " +
                 std::string(ToString(*layout)) + " (use " + std::string(layout_option) +
                 " faces or a single file)"};
  }
  if (!pattern && layout && *layout == Layout::faces) {
    return Error{Quote(path) +
                 ": the faces layout needs a path holding {face}, e.g. env_{face}.exr "
                 "(replaced by px nx py ny pz nz)"};
  }
  if (pattern) {
    std::array<io::Image, 6> faces;
    std::array<std::string, 6> names;
    for (int f = 0; f < 6; ++f) {
      names[f] = Quote(FacePath(path, f));
      Expected<io::Image> im = io::ReadImage(FacePath(path, f), options);
      if (!im) return im.error();
      faces[f] = std::move(*im);
    }
    Expected<CubeMap> cube = UnpackFaces(faces, names);
    if (!cube) return cube.error();
    env.layout = Layout::faces;
    env.cube = std::move(*cube);
    env.info = InfoOf(faces[0]);
    return env;
  }
  Expected<io::Image> image = io::ReadImage(path, options);
  if (!image) return image.error();
  const std::string what = Quote(path);
  if (layout) {
    env.layout = *layout;
  } else {
    Expected<Layout> detected = DetectLayout(*image, what, layout_option);
    if (!detected) return detected.error();
    env.layout = *detected;
  }
  if (env.layout == Layout::latlong) {
    Expected<LatLongMap> map = ImageToLatLong(*image, what);
    if (!map) return map.error();
    env.latlong = std::move(*map);
  } else {
    Expected<CubeMap> cube = UnpackCube(*image, env.layout, what);
    if (!cube) return cube.error();
    env.cube = std::move(*cube);
  }
  env.info = InfoOf(*image);
  return env;
}

Status WriteCube(const std::string& path, const CubeMap& cube, Layout layout, const io::Image& info,
                 io::WriteOptions options) {
  if (layout == Layout::latlong) {
    return Error{"cannot write " + Quote(path) + ": latlong is not a cube layout"};
  }
  const bool pattern = HasFacePattern(path);
  if (layout == Layout::faces && !pattern) {
    return Error{"cannot write " + Quote(path) +
                 ": the faces layout needs a path holding {face}, e.g. env_{face}.exr"};
  }
  if (layout != Layout::faces && pattern) {
    return Error{"cannot write " + Quote(path) + ": a path with {face} is for the faces layout, " +
                 "not " + std::string(ToString(layout))};
  }
  if (layout == Layout::faces) {
    Expected<std::array<io::Image, 6>> faces = PackFaces(cube);
    if (!faces) return Error{"cannot write " + Quote(path) + ": " + faces.error().message};
    options.envmap = io::EnvmapKind::none;
    std::array<io::Image, 6> images;
    std::vector<std::pair<std::string, const io::Image*>> files;
    for (int f = 0; f < 6; ++f) {
      images[f] = WithInfo(std::move((*faces)[f]), info, layout);
      files.emplace_back(FacePath(path, f), &images[f]);
    }
    return io::WriteImages(files, options);
  }
  Expected<io::Image> packed = PackCube(cube, layout);
  if (!packed) return Error{"cannot write " + Quote(path) + ": " + packed.error().message};
  const bool cube_mark =
      layout == Layout::exr_cube || (layout == Layout::rman_3x2 && !IsExrPath(path));
  options.envmap = cube_mark ? io::EnvmapKind::cube : io::EnvmapKind::none;
  return io::WriteImage(path, WithInfo(std::move(*packed), info, layout), options);
}

Status WriteLatLong(const std::string& path, const LatLongMap& map, const io::Image& info,
                    io::WriteOptions options) {
  if (Status valid = Validate(map); !valid) {
    return Error{"cannot write " + Quote(path) + ": " + valid.error().message};
  }
  if (HasFacePattern(path)) {
    return Error{"cannot write " + Quote(path) + ": a path with {face} is for the faces layout"};
  }
  options.envmap = io::EnvmapKind::latlong;
  return io::WriteImage(path, WithInfo(LatLongToImage(map), info, Layout::latlong), options);
}

}  // namespace lensmap::envmap
