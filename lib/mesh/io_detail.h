// lensmap — internals shared by lib/mesh/*.cpp (not part of the API): text scanning, number
// parsing, position keys for welding, the mesh builder the readers fill, the format parsers.
#pragma once

#include <glm/vec3.hpp>

#include <charconv>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "core/expected.h"
#include "mesh/mesh.h"
#include "mesh/mesh_io.h"

namespace lensmap::mesh::detail {

// 'text' (built by appending: GCC 12 warns falsely about "'" + std::string + "'").
inline std::string Quote(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 2);
  out += '\'';
  out.append(text);
  out += '\'';
  return out;
}

// "'file' line 12: what".
inline Error AtLine(const std::string& name, std::size_t line, const std::string& what) {
  return Error{Quote(name) + " line " + std::to_string(line) + ": " + what};
}
// "'file' byte 1234: what".
inline Error AtByte(const std::string& name, std::size_t offset, const std::string& what) {
  return Error{Quote(name) + " byte " + std::to_string(offset) + ": " + what};
}

// A position by its bits, -0 folded into +0, for welding by exact position.
struct PositionKey {
  std::uint64_t bits[3];
  bool operator==(const PositionKey& o) const {
    return bits[0] == o.bits[0] && bits[1] == o.bits[1] && bits[2] == o.bits[2];
  }
};
struct PositionKeyHash {
  std::size_t operator()(const PositionKey& k) const {
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (std::uint64_t b : k.bits) {
      h ^= b + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
      h *= 0xFF51AFD7ED558CCDull;
    }
    return static_cast<std::size_t>(h ^ (h >> 33));
  }
};
inline PositionKey KeyOf(const glm::dvec3& p) {
  PositionKey key;
  for (int i = 0; i < 3; ++i) {
    const double v = p[i] + 0.0;  // -0 + 0 = +0
    std::memcpy(&key.bits[i], &v, sizeof v);
  }
  return key;
}

// Parses a whole token as a double (a leading '+' allowed; "nan" and "inf" parse, callers
// check finiteness; out-of-range values become +-inf or 0 as strtod gives them).
bool ParseDouble(std::string_view token, double& out);
// Parses a whole token as a signed integer (a leading '+' allowed).
bool ParseInt(std::string_view token, long long& out);

inline bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

// Splits a line into whitespace-separated tokens (appends to `out`, which is cleared first).
void SplitTokens(std::string_view line, std::vector<std::string_view>& out);

// Lines of a text, numbered from 1, without their "\n" or "\r\n".
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  // The next line, or false at the end of the text.
  bool Next(std::string_view& line);
  std::size_t line() const { return line_; }   // number of the line Next returned last
  std::size_t offset() const { return pos_; }  // byte offset just past that line
  bool at_end() const { return pos_ >= text_.size(); }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
};

// Whitespace-separated tokens of a text, with the line of each.
class TokenReader {
 public:
  explicit TokenReader(std::string_view text, std::size_t first_line = 1)
      : text_(text), line_(first_line) {}
  // The next token, or false at the end of the text.
  bool Next(std::string_view& token);
  // Skips the rest of the current line.
  void SkipLine();
  std::size_t line() const { return line_; }  // line of the last token (or of the end)

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_;
};

// Collects vertices and fan-triangulated polygons, enforcing the limits. Texture coordinates
// and file normals: the parser appends to mesh().uvs (mesh().file_normals) itself and passes
// each polygon's uv (normal) indices, corner for corner, to AddPolygon; FinishUvs and
// FinishNormals then settle files where only some polygons have them.
class MeshBuilder {
 public:
  MeshBuilder(const std::string& name, const ReadLimits& limits, MeshReport& report)
      : name_(name), limits_(limits), report_(report) {}

  // Errors (with `place`, e.g. "line 12", prefixed by the file) past max_vertices.
  Status AddVertex(const glm::dvec3& p, const std::string& place);
  // Adds a polygon of `n` >= 3 indices already checked to be in range; `uv_indices`
  // (`normal_indices`), when not null, holds `n` indices into mesh().uvs (mesh().file_normals),
  // checked by the caller, possibly only later (OBJ forward references), fan-triangulated like
  // the vertices.
  Status AddPolygon(const std::uint32_t* indices, std::size_t n, const std::string& place,
                    const std::uint32_t* uv_indices = nullptr,
                    const std::uint32_t* normal_indices = nullptr);
  // After parsing: no polygon with uvs -> uvs and uv_faces emptied; some without -> those get
  // one appended uv (0, 0) and the report one warning counting them.
  void FinishUvs();
  // After parsing: unless every polygon has normal indices, file_normals and
  // file_normal_faces are emptied; when some had them, the report gets one warning counting
  // those without (a mesh whose normals cover only part of it carries none).
  void FinishNormals();
  // Reserves room for `vertices` and `faces`, capped by `cap` each.
  void Reserve(std::size_t vertices, std::size_t faces, std::size_t cap);

  TriangleMesh& mesh() { return mesh_; }
  const std::string& name() const { return name_; }
  const ReadLimits& limits() const { return limits_; }
  MeshReport& report() { return report_; }

  // The error for a place: "'file' line 12: what" where place is "line 12".
  Error Fail(const std::string& place, const std::string& what) const;

 private:
  const std::string& name_;
  const ReadLimits& limits_;
  MeshReport& report_;
  TriangleMesh mesh_;
  // Polygons added with and without uv indices. Once one has them, uv_faces is kept in step
  // with faces, the others holding kNoUv until FinishUvs.
  std::size_t uv_polygons_ = 0;
  std::size_t plain_polygons_ = 0;
  // Polygons added with and without normal indices; file_normal_faces is kept in step with
  // faces only while every polygon has them.
  std::size_t normal_polygons_ = 0;
  std::size_t unnormaled_polygons_ = 0;
  static constexpr std::uint32_t kNoUv = 0xFFFFFFFFu;  // never a valid index (see ParseObj)
};

// "a limit of 50000000 (ReadLimits::max_vertices)" checks, as text for messages.
std::string LimitText(std::size_t count, const char* what, std::size_t limit, const char* field);

// The format parsers: fill the builder's mesh (before repairs and normals).
Status ParseObj(std::string_view text, MeshBuilder& b);
Status ParseOff(std::string_view text, MeshBuilder& b);
Status ParsePly(std::string_view bytes, MeshBuilder& b);
Status ParseStl(std::string_view bytes, MeshBuilder& b);

}  // namespace lensmap::mesh::detail
