// lensmap io — PNG files read and written through libpng directly, without OpenImageIO, the same
// way OpenImageIO 2.4 reads and writes them (image.h's conventions), so that a process whose
// images are PNG and EXR never loads OpenImageIO (module/loader.h):
// - reading: 8- and 16-bit grey, grey + alpha, RGB, RGBA; palette images expanded to RGB (RGBA
//   with a tRNS chunk), 1-, 2- and 4-bit grey expanded to 8 bits, a tRNS colour key as an alpha
//   channel, interlaced files; the values code * (1 / (2^bits - 1)) as OIIO's conversion gives
//   them; the channel names "Y" / "Y,A" / "R,G,B" / "R,G,B,A"; OIIO's metadata names:
//   "oiio:ColorSpace" ("sRGB" unless a gAMA chunk without sRGB says otherwise, "linear" for
//   gamma 1), "oiio:Gamma", the text chunks ("Description" -> "ImageDescription", "Author" ->
//   "Artist", "Title" -> "DocumentName", the others under their own keys), tIME as "DateTime",
//   pHYs as "ResolutionUnit" / "XResolution" / "YResolution", "PixelAspectRatio", the oFFs
//   offset as the data window's place. Dropped: ICC profiles, Exif and XMP packets.
// - writing: 8- or 16-bit, 1 to 4 channels, the chunks OIIO writes (IHDR, oFFs, a tEXt chunk per
//   metadata string, "DateTime" as tIME), zlib level 6 with the default strategy and libpng's
//   adaptive filters, so the bytes are those OIIO wrote (tests/io/png_test.cpp compares them).
// No colour conversion happens here (image.cpp decodes and encodes sRGB through OpenColorIO).
// Messages name the file and what is wrong, with libpng's own text; libpng's errors never
// escape (its longjmp lands in this file's C-style frames, which hold no C++ objects).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/expected.h"
#include "io/image.h"

namespace lensmap::io::png {

// True for what names a PNG destination: a path whose extension is .png (any case), or the
// format name "png".
bool IsPngName(std::string_view path_or_format);

// True when `data` starts with PNG's 8-byte signature.
bool HasMagic(const unsigned char* data, std::size_t size);
// True when the file at `path` starts with PNG's signature (false when unreadable).
bool FileHasMagic(const std::string& path);

// The image in the PNG file at `path` (or in `size` bytes at `data`, named `name` in messages),
// without its pixels when `header_only`. Errors: "cannot read 'NAME': corrupt or not a valid png
// file (...)" for a bad signature or header, "corrupt or truncated image data (...)" for
// damaged pixel data.
Expected<Image> Read(const std::string& path, bool header_only);
Expected<Image> ReadMemory(const std::string& name, const unsigned char* data, std::size_t size,
                           bool header_only);

// The pixel type a PNG file stores for `wanted`: uint16 for uint16, uint8 for every other.
PixelType FileType(PixelType wanted);

// Writes `image` (1 to 4 channels; pixel values as the file's codes over full scale, clamped to
// [0, 1] and rounded to the nearest code) to the new file `temp` with pixel type `type`
// (FileType's), the metadata strings in `attributes` (image.h's names) as text chunks. Errors
// start with `what` ("cannot write 'x.png': ").
Status Write(const std::string& what, const std::string& temp, const Image& image, PixelType type,
             const std::vector<std::pair<std::string, std::string>>& attributes);

}  // namespace lensmap::io::png
