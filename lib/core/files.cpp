#include "core/files.h"

#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <istream>
#include <system_error>

#include "core/text.h"

namespace lensmap {

namespace fs = std::filesystem;

namespace {

// The path for messages: quoted, a NUL shown as \u0000.
std::string Shown(const fs::path& path) {
  std::string s;
  for (char c : path.string()) {
    if (c == '\0')
      s += "\\u0000";
    else
      s += c;
  }
  return Quote(s);
}

// "WHAT 'PATH'"
std::string Named(std::string_view what, const fs::path& path) {
  std::string s(what);
  s += ' ';
  s += Shown(path);
  return s;
}

}  // namespace

Status CheckInputFile(const fs::path& path, std::string_view what, InputKind kind) {
  if (path.string().find('\0') != std::string::npos)
    return Error{Named(what, path) + ": the name holds a NUL character"};
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);  // follows symlinks
  if (ec || !fs::exists(st)) {
    if (!ec || ec == std::errc::no_such_file_or_directory || ec == std::errc::not_a_directory)
      return Error{std::string(what) + " not found: " + Shown(path) + " (no such file)"};
    if (ec == std::errc::too_many_symbolic_link_levels)
      return Error{Named(what, path) + ": a symlink loop (too many levels of symbolic links)"};
    return Error{Named(what, path) + ": " + ec.message()};
  }
  const char* is = nullptr;
  switch (st.type()) {
    case fs::file_type::regular:
      break;
    case fs::file_type::directory:
      is = "a folder";
      break;
    case fs::file_type::character:
    case fs::file_type::block:
      is = "a device";
      break;
    case fs::file_type::fifo:
      if (kind != InputKind::file_or_pipe) is = "a FIFO (named pipe)";
      break;
    case fs::file_type::socket:
      is = "a socket";
      break;
    default:
      is = "not a regular file";
      break;
  }
  if (is) {
    std::string msg = Named(what, path) + " is " + is;
    if (st.type() != fs::file_type::unknown) msg += ", not a file";
    return Error{msg};
  }
  if (::access(path.c_str(), R_OK) != 0 && errno == EACCES)
    return Error{Named(what, path) + ": permission denied"};
  return OkStatus();
}

Expected<std::string> ReadInputFile(const fs::path& path, std::string_view what,
                                    std::uintmax_t max_bytes) {
  if (Status st = CheckInputFile(path, what); !st) return st.error();
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) return Error{Named(what, path) + ": " + ec.message()};
  if (size > max_bytes)
    return Error{Named(what, path) + " is " + ByteSizeText(size) + ", over the limit of " +
                 ByteSizeText(max_bytes)};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{Named(what, path) + ": cannot be opened"};
  std::string text(static_cast<std::size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (in.bad()) return Error{Named(what, path) + ": an I/O error occurred while reading"};
  // A file that grew since its size was taken: the limit still holds.
  if (in && in.peek() != std::char_traits<char>::eof())
    return Error{Named(what, path) + " grew while it was read, over the limit of " +
                 ByteSizeText(max_bytes)};
  return text;
}

LineRead ReadBoundedLine(std::istream& in, std::string& line, std::size_t max_bytes) {
  line.clear();
  std::streambuf* buf = in.rdbuf();
  using traits = std::char_traits<char>;
  bool any = false;
  for (;;) {
    const traits::int_type c = buf->sbumpc();
    if (traits::eq_int_type(c, traits::eof())) {
      in.setstate(std::ios::eofbit);
      return any ? LineRead::line : LineRead::end;
    }
    any = true;
    if (c == '\n') break;
    if (line.size() >= max_bytes) return LineRead::too_long;
    line.push_back(traits::to_char_type(c));
  }
  return LineRead::line;
}

}  // namespace lensmap
