// lensmap io — OpenEXR files read and written through OpenEXR's C++ API directly, without
// OpenImageIO, the same way OpenImageIO 2.4 reads and writes them (image.h's conventions), so
// that a process handling only EXR never loads OpenImageIO (module/loader.h):
// - reading: scanline and tiled parts (MIP level 0), half, float and uint channels (uint as
//   OIIO's normalised value u / (2^32 - 1)), any data window inside the display window, the
//   channels in OIIO's order (by layer, then R, G, B, A, then the file's order) and
//   OIIO's metadata names and text ("owner" -> "Copyright", "capDate" -> "DateTime",
//   "envmap" -> "textureformat" and "oiio:sampleborder", "oiio:ColorSpace" = "Linear", ...);
// - writing: one scanline part, half, float or uint channels, the header OIIO writes (display
//   and data windows, the metadata under EXR's names, "capDate", "envmap" and "textureformat",
//   "type", the compression, zip unless told).
// Messages name the file and what is wrong, with OpenEXR's own text, as image.h's functions
// reported them through OIIO.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "core/expected.h"
#include "io/image.h"

namespace lensmap::io::exr {

// True for what names an EXR destination: a path whose extension is .exr, .sxr or .mxr (any
// case), or the format name "openexr" or "exr".
bool IsExrName(std::string_view path_or_format);

// True when `data` starts with OpenEXR's magic number.
bool HasMagic(const unsigned char* data, std::size_t size);
// True when the file at `path` starts with OpenEXR's magic number (false when unreadable).
bool FileHasMagic(const std::string& path);

// The parts of an EXR file (or of `size` bytes at `data`, named `name` in messages): part
// `subimage`, or every part when `subimage` is -1; without their pixels when `header_only`.
// Integer files are not colour-converted here (EXR has no sRGB-encoded types).
Expected<std::vector<Image>> Read(const std::string& path, int subimage, bool header_only);
Expected<std::vector<Image>> ReadMemory(const std::string& name, const unsigned char* data,
                                        std::size_t size, int subimage, bool header_only);

// The pixel type an EXR file stores for `wanted`: half for 8- and 16-bit integers, uint for
// uint32, float for float and double (and unknown).
PixelType FileType(PixelType wanted);

// Writes `image` to the new file `temp` with pixel type `type` (FileType's), the metadata in
// `attributes` (image.h's names, already chosen by the caller), `texture_format` ("" or an
// OIIO "LatLong Environment" / "CubeFace Environment") and `compression` ("" = zip; OIIO's
// names, "zip", "piz:..", "dwaa:45"). Every pixel value must be finite and within the type.
// Errors start with `what` ("cannot write 'x.exr': ").
Status Write(const std::string& what, const std::string& temp, const Image& image, PixelType type,
             const std::vector<std::pair<std::string, std::string>>& attributes,
             const std::string& texture_format, const std::string& compression);

}  // namespace lensmap::io::exr
