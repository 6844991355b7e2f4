// lensmap gltf — the container: the file (a GLB's chunks, or the JSON text parsed once), data
// URIs and relative URIs, and the buffers read (data URIs, files beside the glTF, the GLB's BIN
// chunk), each checked before it is allocated.
#include <cctype>
#include <cstring>
#include <string>
#include <vector>

#include "core/files.h"
#include "core/json_read.h"
#include "gltf/reader.h"

namespace lensmap::gltf::detail {
namespace {

// A glTF file (its JSON with embedded data, or a GLB) larger than this is refused unread.
constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t(1) << 30;
// All buffers together.
constexpr std::uint64_t kMaxBufferBytes = std::uint64_t(2) << 30;

constexpr std::uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;
constexpr std::uint32_t kChunkBin = 0x004E4942;

std::uint32_t U32(const std::string& b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

int Base64Value(unsigned char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+' || c == '-') return 62;
  if (c == '/' || c == '_') return 63;
  return -1;
}

}  // namespace

// ---- URIs -------------------------------------------------------------------------------------

bool IsDataUri(const std::string& uri) {
  return uri.rfind("data:", 0) == 0;
}

// "data:[MIME][;base64],PAYLOAD", base64 only: the bytes and the MIME type, or why not.
std::vector<unsigned char> DecodeDataUri(const std::string& uri, std::string& mime,
                                         const Path& where) {
  const std::size_t comma = uri.find(',');
  if (comma == std::string::npos) Fail(where, "bad data URI: no ',' before the data");
  const std::string head = uri.substr(5, comma - 5);
  const std::string kTag = ";base64";
  if (head.size() < kTag.size() || head.compare(head.size() - kTag.size(), kTag.size(), kTag) != 0)
    Fail(where, "bad data URI: only base64 data URIs are read (\"data:MIME;base64,...\")");
  mime = head.substr(0, head.size() - kTag.size());
  std::size_t end = uri.size();
  int padding = 0;
  while (end > comma + 1 && uri[end - 1] == '=' && padding < 2) --end, ++padding;
  const std::size_t n = end - comma - 1;
  if ((n + padding) % 4 != 0 && padding > 0)
    Fail(where, "bad data URI: the base64 data is " + std::to_string(n + padding) +
                    " characters, not a multiple of 4");
  if (n % 4 == 1) Fail(where, "bad data URI: the base64 data ends in a lone character");
  std::vector<unsigned char> out;
  out.reserve(n / 4 * 3 + 2);
  std::uint32_t acc = 0;
  int bits = 0;
  for (std::size_t i = comma + 1; i < end; ++i) {
    const int v = Base64Value(static_cast<unsigned char>(uri[i]));
    if (v < 0)
      Fail(where, "bad data URI: character " + std::to_string(i - comma - 1) +
                      " of the base64 data is not base64 ('" + std::string(1, uri[i]) + "')");
    acc = (acc << 6) | std::uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((acc >> bits) & 0xFF));
    }
  }
  return out;
}

// A relative URI reference to a file beside the glTF: percent-decoded.
std::string DecodeUriPath(const std::string& uri, const Path& where) {
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%') {
      if (i + 2 >= uri.size() || !std::isxdigit(static_cast<unsigned char>(uri[i + 1])) ||
          !std::isxdigit(static_cast<unsigned char>(uri[i + 2])))
        Fail(where, "bad URI: '%' not followed by two hex digits");
      out.push_back(char(std::stoi(uri.substr(i + 1, 2), nullptr, 16)));
      i += 2;
    } else {
      out.push_back(uri[i]);
    }
  }
  if (out.find('\0') != std::string::npos) Fail(where, "bad URI: it holds a NUL character");
  if (out.find("://") != std::string::npos)
    Fail(where, "only files beside the glTF are read, not " + uri);
  return out;
}

// ---- The file ---------------------------------------------------------------------------------

// -- The file: a GLB's chunks, or the JSON text.
void Reader::ReadFile() {
  auto bytes = ReadInputFile(path_, "glTF file", kMaxFileBytes);
  if (!bytes) throw bytes.error();
  asset_.inputs.push_back(path_);
  const std::string& b = *bytes;
  std::string ext = path_.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  binary_ = ext == ".glb" || (b.size() >= 4 && U32(b, 0) == kGlbMagic);
  if (!binary_) {
    text_ = std::move(*bytes);
  } else {
    ReadGlb(b);
  }
  auto parsed = ParseJson(text_, binary_ ? path_.string() + " (JSON chunk)" : path_.string());
  if (!parsed) throw parsed.error();
  root_ = std::move(*parsed);
  if (!root_.is_object()) Fail({}, "expected a JSON object (a glTF asset)");
  const json& version = Member(Member(root_, "asset"), "version");
  if (!version.is_string()) Fail({std::string("asset")}, "missing \"version\" (a glTF 2.0 asset)");
  if (version.get<std::string>().rfind("2.", 0) != 0)
    Fail(At(Path{std::string("asset")}, "version"),
         "glTF " + version.get<std::string>() + " is not read (glTF 2.0 only)");
}

void Reader::ReadGlb(const std::string& b) {
  auto at = [&](std::size_t byte, const std::string& m) {
    throw Error{path_.string() + ": byte " + std::to_string(byte) + ": " + m};
  };
  if (b.size() < 12)
    at(0, "truncated GLB: " + std::to_string(b.size()) + " bytes, shorter than the 12-byte header");
  if (U32(b, 0) != kGlbMagic) at(0, "not a GLB file (it does not start with \"glTF\")");
  if (U32(b, 4) != 2) at(4, "GLB version " + std::to_string(U32(b, 4)) + " (expected 2)");
  const std::uint64_t length = U32(b, 8);
  if (length > b.size())
    at(8, "truncated GLB: the header says " + std::to_string(length) + " bytes, the file holds " +
              std::to_string(b.size()));
  std::uint64_t offset = 12;
  for (int chunk = 0; offset < length; ++chunk) {
    if (offset + 8 > length)
      at(offset, "truncated GLB: chunk " + std::to_string(chunk) +
                     "'s 8-byte header runs past the end at byte " + std::to_string(length));
    const std::uint64_t size = U32(b, offset);
    const std::uint32_t type = U32(b, offset + 4);
    const char* name = type == kChunkJson ? "JSON" : type == kChunkBin ? "BIN" : "unknown";
    if (offset + 8 + size > length)
      at(offset, "truncated GLB: chunk " + std::to_string(chunk) + " (" + name + ") holds " +
                     std::to_string(size) + " bytes, past the end at byte " +
                     std::to_string(length));
    if (chunk == 0 && type != kChunkJson) at(offset, "the first GLB chunk is not JSON");
    if (chunk == 0) text_ = b.substr(offset + 8, size);
    if (chunk == 1 && type == kChunkBin) {
      bin_.assign(b.begin() + std::ptrdiff_t(offset + 8),
                  b.begin() + std::ptrdiff_t(offset + 8 + size));
      has_bin_ = true;
    }
    offset += 8 + size;
  }
  if (text_.empty() && offset == 12) at(12, "truncated GLB: no JSON chunk");
}

// ---- Buffers ----------------------------------------------------------------------------------

// -- Buffers: checked and read here (data URIs, files beside the glTF, the GLB's BIN chunk),
// handed to tinygltf's model as read (BuildModel).
void Reader::LoadBuffers() {
  const json& buffers = Array("buffers");
  if (buffers.is_null()) return;
  if (!buffers.is_array()) Fail({std::string("buffers")}, "expected an array");
  std::uint64_t total = 0;
  buffers_.resize(buffers.size());
  fallback_.assign(buffers.size(), false);
  lengths_.assign(buffers.size(), 0);
  for (std::size_t i = 0; i < buffers.size(); ++i) {
    const Path where = Root("buffers", i);
    const json& b = buffers[i];
    if (!b.is_object()) Fail(where, "expected an object");
    const std::uint64_t length = Unsigned(b, "byteLength", 0, where, true);
    if (length == 0) Fail(At(where, "byteLength"), "a buffer's byteLength must be at least 1");
    total += length;
    if (total > kMaxBufferBytes)
      Fail(At(where, "byteLength"),
           "the buffers add up to more than " + std::to_string(kMaxBufferBytes) + " bytes");
    lengths_[i] = length;
    const json& uri = Member(b, "uri");
    const bool fallback = Member(Member(Member(b, "extensions"), "EXT_meshopt_compression"),
                                 "fallback") == json(true);
    if (uri.is_null()) {
      if (fallback) {  // never read: the views on it are decompressed from another buffer
        fallback_[i] = true;
        buffers_[i].assign(1, 0);
        continue;
      }
      if (!binary_ || i != 0)
        Fail(where, "missing \"uri\" (only a GLB's first buffer, its BIN chunk, has none)");
      if (!has_bin_) Fail(where, "the GLB has no BIN chunk for buffer 0");
      if (length > bin_.size())
        Fail(At(where, "byteLength"), "byteLength " + std::to_string(length) +
                                          " exceeds the GLB's BIN chunk of " +
                                          std::to_string(bin_.size()) + " bytes");
      buffers_[i].assign(bin_.begin(), bin_.begin() + std::ptrdiff_t(length));
      continue;
    }
    if (!uri.is_string()) Fail(At(where, "uri"), "expected a string");
    const std::string u = uri.get<std::string>();
    if (IsDataUri(u)) {
      std::string mime;
      buffers_[i] = DecodeDataUri(u, mime, At(where, "uri"));
      if (buffers_[i].size() != length)
        Fail(At(where, "uri"), "the data URI holds " + std::to_string(buffers_[i].size()) +
                                   " bytes, byteLength says " + std::to_string(length));
    } else {
      const fs::path file = path_.parent_path() / DecodeUriPath(u, At(where, "uri"));
      if (Status st = CheckInputFile(file, "buffer file"); !st)
        Fail(At(where, "uri"), st.error().message);
      std::error_code ec;
      const std::uintmax_t size = fs::file_size(file, ec);
      if (ec || size != length)
        Fail(At(where, "byteLength"), "byteLength " + std::to_string(length) + ", but '" +
                                          file.string() + "' holds " + std::to_string(size) +
                                          " bytes");
      auto data = ReadInputFile(file, "buffer file", length);
      if (!data) Fail(At(where, "uri"), data.error().message);
      buffers_[i].assign(data->begin(), data->end());
      asset_.inputs.push_back(file);
    }
  }
  bin_.clear();
}

}  // namespace lensmap::gltf::detail
