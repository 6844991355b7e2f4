// lensmap — checks on input files, in one place: every reader of a file a user names (scene,
// mesh, image, lens, rays) asks here first, before it opens or allocates anything.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <string_view>

#include "core/expected.h"

namespace lensmap {

// What a reader accepts: regular files only, or pipes too (a stream read line by line).
enum class InputKind { file, file_or_pipe };

// Checks that `path`, followed through symlinks, is something a reader of `what` (a noun for
// messages: "scene file", "mesh file", "image file") may open. Errors, each naming the path:
//   "WHAT not found: 'PATH' (no such file)"
//   "WHAT 'PATH' is a folder, not a file" (likewise a device, a FIFO, a socket)
//   "WHAT 'PATH': a symlink loop (too many levels of symbolic links)"
//   "WHAT 'PATH': permission denied", and a NUL character in the name.
Status CheckInputFile(const std::filesystem::path& path, std::string_view what,
                      InputKind kind = InputKind::file);

// Reads a whole regular file (CheckInputFile first) of at most `max_bytes`; a larger one is
// refused before it is read: "WHAT 'PATH' is N bytes, over the limit of 64 MiB".
Expected<std::string> ReadInputFile(const std::filesystem::path& path, std::string_view what,
                                    std::uintmax_t max_bytes);

// One line of `in` without its '\n', never holding more than
// `max_bytes`: too_long stops there (the rest of the line is not read).
enum class LineRead { line, end, too_long };
LineRead ReadBoundedLine(std::istream& in, std::string& line, std::size_t max_bytes);

}  // namespace lensmap
