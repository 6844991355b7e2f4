// lensmap — environment maps: how cube maps and lat-long maps are stored in image files.
//
// In memory a cube map has six faces in OpenGL order and orientation (envmap.h, mapping.h):
// +X 0, -X 1, +Y 2, -Y 3, +Z 4, -Z 5; face +X is seen with right = -Z, down = -Y; -X right +Z,
// down -Y; +Y right +X, down +Z; -Y right +X, down -Z; +Z right +X, down -Y; -Z right -X,
// down -Y. The stored layouts, N = face size, cells counted from the top-left corner:
//
//   faces     six files; the path holds "{face}", replaced by px nx py ny pz nz. Each file is
//             one face in OpenGL orientation.
//   hcross    4N x 3N:        .  +Y  .   .      every face in OpenGL orientation; the cross
//                             -X +Z  +X  -Z     folds into a seamless cube (cmft, NVTT, Unity).
//                             .  -Y  .   .
//   vcross    3N x 4N:        .  +Y  .          as hcross, but -Z sits below -Y and is stored
//                             -X +Z  +X         rotated 180 degrees (cmft, NVTT), so that every
//                             .  -Y  .          edge of the cross stays seamless: its top row is
//                             .  -Z  .          the row next to -Y.
//   hstrip    6N x N: +X -X +Y -Y +Z -Z left to right, each in OpenGL orientation.
//   vstrip    N x 6N: the same order top to bottom, each in OpenGL orientation (also how OIIO
//             2.4 reads a DDS cube map).
//   exr-cube  N x 6N, OpenEXR's cube environment map (ImfEnvmap.h: CubeMap::pixelPosition):
//             +X -X +Y -Y +Z -Z top to bottom; the X and Z faces are stored flipped
//             left-right and the Y faces flipped top-bottom with respect to OpenGL (derived
//             from CubeMap::direction: +X has columns along +Z and rows along -Y; +Y columns
//             +X, rows -Z; +Z columns -X, rows -Y; ...). OpenEXR samples edge-inclusive (pixel
//             k of a face sits at 2k/(N-1) - 1, edge texels on the cube edges); lensmap maps
//             texel (k) to texel (k) and reads the result texel-centred ((k + 0.5)/N), like
//             OIIO without "oiio:sampleborder": the faces are only reordered and flipped, bit
//             for bit, never resampled. (The difference is at most half a texel at the edges.)
//             EXR files get OpenEXR's `envmap` attribute = cube.
//   rman-3x2  3N x 2N, RenderMan/BMRT and OIIO's "CubeFace Environment" (libtexture
//             environment.cpp): top row +X +Y +Z, bottom row -X -Y -Z, each in OpenGL
//             orientation. No tile padding is supported (OIIO pads faces of low MIP levels).
//   latlong   W x H lat-long map, convention given separately (mapping.h; OpenEXR's by
//             default). EXR files get OpenEXR's `envmap` attribute = latlong.
//
// Unused cells of the crosses are written as zero (alpha included) and ignored on reading.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "core/expected.h"
#include "envmap/envmap.h"
#include "io/image.h"

namespace lensmap::envmap {

enum class Layout { faces, hcross, vcross, hstrip, vstrip, exr_cube, rman_3x2, latlong };

// The layout's name as on the command line: "faces", "hcross", "vcross", "hstrip", "vstrip",
// "exr-cube", "rman-3x2", "latlong".
std::string_view ToString(Layout layout);
// Parses a layout name, case-insensitive; '_' may stand for '-'; also accepts "equirect",
// "equirectangular" and "lat-long" for latlong, "exrcube" and "rman" / "3x2" for the others.
// An unknown name gives an Error listing every layout.
Expected<Layout> ParseLayout(std::string_view name);
// "faces, hcross, vcross, hstrip, vstrip, exr-cube, rman-3x2, latlong".
std::string LayoutNames();
// True for every layout but latlong.
bool IsCubeLayout(Layout layout);

// ---- Faces paths ------------------------------------------------------------------------------

// The file name of a face: "px", "nx", "py", "ny", "pz", "nz" for faces 0..5.
std::string_view FaceName(int face);
// True when `path` contains "{face}".
bool HasFacePattern(std::string_view path);
// `pattern` with every "{face}" replaced by FaceName(face).
std::string FacePath(std::string_view pattern, int face);

// ---- Packing cube maps into images ------------------------------------------------------------

// Where a face is stored in a single-image layout: cell (col, row) in units of N, and its
// orientation relative to OpenGL. Stored texel (x', y') of face texel (x, y), within the cell:
// x' = flip_x ? N-1-x : x, y' = flip_y ? N-1-y : y (flip_x and flip_y together: 180 degrees).
struct FaceCell {
  int col = 0;
  int row = 0;
  bool flip_x = false;
  bool flip_y = false;
};
// The image of a single-image cube layout is cols x rows cells.
struct LayoutGrid {
  int cols = 0;
  int rows = 0;
  std::array<FaceCell, 6> cells;
};
// The grid of hcross, vcross, hstrip, vstrip, exr-cube or rman-3x2; Error for faces and
// latlong.
Expected<LayoutGrid> GridOf(Layout layout);

// The image of `cube` in a single-image cube layout: width cols*N, height rows*N, the cube's
// channels with default names (io::MakeImage), source_type float. Pure texel copies.
// Errors: latlong or faces, or an invalid cube (Validate).
Expected<io::Image> PackCube(const CubeMap& cube, Layout layout);
// The six face images (OpenGL orientation), for the faces layout.
Expected<std::array<io::Image, 6>> PackFaces(const CubeMap& cube);

// The cube map stored in `image` in a single-image cube layout: pure texel copies (the inverse of
// PackCube, bit-exact). Errors naming `what` (the file): latlong or faces; a size that is not
// cols*N x rows*N for one N >= 1 (with the sizes it would need).
Expected<CubeMap> UnpackCube(const io::Image& image, Layout layout, std::string_view what);
// The cube map from six face images (OpenGL orientation). `names` (the files) go into the
// errors: a face that is not square, faces of unequal size or channel count.
Expected<CubeMap> UnpackFaces(const std::array<io::Image, 6>& faces,
                              const std::array<std::string, 6>& names);

// Lat-long maps and images: the same pixels.
io::Image LatLongToImage(const LatLongMap& map);
// Error naming `what` for an empty image.
Expected<LatLongMap> ImageToLatLong(const io::Image& image, std::string_view what);

// ---- Layout detection -------------------------------------------------------------------------

// The layout of a single image `image` read from file `what`:
// 1. metadata first: textureformat "LatLong Environment" (OpenEXR envmap = latlong) -> latlong;
//    "CubeFace Environment" (OpenEXR envmap = cube, DDS cube, RenderMan/OIIO cube) -> exr-cube
//    for a 1:6 OpenEXR file, vstrip for another 1:6 file (DDS), rman-3x2 for 3:2;
// 2. then lensmap's own "lensmap:layout" metadata (written by WriteCube / WriteLatLong) when the
//    size fits that layout;
// 3. then the aspect ratio: 2:1 latlong, 4:3 hcross, 3:4 vcross, 6:1 hstrip, 3:2 rman-3x2.
// Errors naming the file, the size and the choices, and saying to pass `option` (the command's
// layout option: cubemap's --in-layout, render's --environment-layout): 1:6 with no metadata
// (vstrip or exr-cube: ambiguous); any other aspect ratio (fits no layout); cube metadata on an
// image that is neither 1:6 nor 3:2.
Expected<Layout> DetectLayout(const io::Image& image, std::string_view what,
                              std::string_view option = "--in-layout");

// ---- Files ------------------------------------------------------------------------------------

// An environment map read from its file(s).
struct EnvironmentImage {
  Layout layout = Layout::latlong;
  CubeMap cube;        // when IsCubeLayout(layout)
  LatLongMap latlong;  // when layout == latlong
  // What the (first) file said: channel names, alpha channel, source pixel type and format,
  // metadata. `pixels` is empty.
  io::Image info;
};

// Reads an environment map. A path holding "{face}" is the faces layout (six files); `layout`
// forces the layout (for faces it must match the path), otherwise it is detected
// (DetectLayout). Errors: a missing, corrupt or unsupported file; {face} in the path with
// another layout, or the faces layout without {face}; a size that does not fit the layout;
// faces of unequal or non-square size. Errors name `layout_option` as DetectLayout's do.
Expected<EnvironmentImage> ReadEnvironment(const std::string& path, std::optional<Layout> layout,
                                           const io::ReadOptions& options = {},
                                           std::string_view layout_option = "--in-layout");

// Writes a cube map in a cube layout (faces: the six files of the pattern, as one transaction)
// atomically. `info` gives the channel names, the pixel type (when options.pixel_type is auto)
// and the metadata to keep; its textureformat is replaced by the layout's: exr-cube (and
// rman-3x2 outside EXR) is marked "CubeFace Environment" (the EXR envmap attribute), the others
// carry none; single images also get "lensmap:layout" = the layout name (see DetectLayout).
// Errors: latlong, the faces layout without {face} in `path` or a {face} path for another
// layout, and every io::WriteImage error.
Status WriteCube(const std::string& path, const CubeMap& cube, Layout layout, const io::Image& info,
                 io::WriteOptions options = {});

// Writes a lat-long map atomically, marked "LatLong Environment" (the EXR envmap attribute) and
// "lensmap:layout" = "latlong".
Status WriteLatLong(const std::string& path, const LatLongMap& map, const io::Image& info,
                    io::WriteOptions options = {});

}  // namespace lensmap::envmap
