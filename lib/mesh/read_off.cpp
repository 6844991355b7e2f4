// lensmap — Object File Format (OFF) reader, ASCII, 3D.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "mesh/io_detail.h"

namespace lensmap::mesh::detail {

namespace {

// Header keywords: [ST][C][N][4][n]OFF. Returns false when `t` is not one.
bool IsOffKeyword(std::string_view t, bool& other_dimension) {
  if (t.size() < 3 || t.substr(t.size() - 3) != "OFF") return false;
  std::string_view prefix = t.substr(0, t.size() - 3);
  other_dimension = false;
  auto take = [&](std::string_view p) {
    if (prefix.substr(0, p.size()) == p) {
      prefix.remove_prefix(p.size());
      return true;
    }
    return false;
  };
  take("ST");
  take("C");
  take("N");
  if (take("4")) other_dimension = true;
  if (take("n")) other_dimension = true;
  return prefix.empty();
}

// The next line with something on it (comments removed), split into tokens.
bool NextTokens(LineReader& lines, std::vector<std::string_view>& tokens) {
  std::string_view line;
  while (lines.Next(line)) {
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    SplitTokens(line, tokens);
    if (!tokens.empty()) return true;
  }
  return false;
}

}  // namespace

Status ParseOff(std::string_view text, MeshBuilder& b) {
  b.report().encoding = "ascii";
  LineReader lines(text);
  std::vector<std::string_view> tokens;
  auto place = [&] { return "line " + std::to_string(lines.line()); };

  // Header keyword, optionally followed by the counts on the same line.
  if (!NextTokens(lines, tokens)) {
    return b.Fail("line " + std::to_string(std::max<std::size_t>(lines.line(), 1)),
                  "bad header: the file is empty (expected 'OFF')");
  }
  std::size_t first = 0;
  bool other_dimension = false;
  long long probe;
  if (IsOffKeyword(tokens[0], other_dimension)) {
    if (other_dimension) {
      return b.Fail(place(), "bad header: " + Quote(tokens[0]) +
                                 " is a 4D or nD OFF; only 3D OFF is supported");
    }
    if (tokens.size() > 1 && tokens[1] == "BINARY") {
      return b.Fail(place(), "bad header: binary OFF is not supported");
    }
    first = 1;
  } else if (!ParseInt(tokens[0], probe)) {
    return b.Fail(
        place(), "bad header: expected 'OFF' (or COFF, NOFF, CNOFF...), found " + Quote(tokens[0]));
  }
  if (first == tokens.size()) {
    if (!NextTokens(lines, tokens)) {
      return b.Fail(place(), "truncated: the file ends before the vertex and face counts");
    }
    first = 0;
  }

  // Counts: vertices, faces, [edges].
  long long counts[2];
  if (tokens.size() - first < 2) {
    return b.Fail(place(), "bad header: expected the counts 'vertices faces edges'");
  }
  for (int i = 0; i < 2; ++i) {
    if (!ParseInt(tokens[first + i], counts[i]) || counts[i] < 0) {
      return b.Fail(place(), "bad header: the " + std::string(i == 0 ? "vertex" : "face") +
                                 " count " + Quote(tokens[first + i]) +
                                 " is not a non-negative integer");
    }
  }
  const std::size_t nv = static_cast<std::size_t>(counts[0]);
  const std::size_t nf = static_cast<std::size_t>(counts[1]);
  if (nv > b.limits().max_vertices) {
    return b.Fail(place(), LimitText(nv, "vertices", b.limits().max_vertices, "max_vertices"));
  }
  if (nf > b.limits().max_faces) {
    return b.Fail(place(), LimitText(nf, "faces", b.limits().max_faces, "max_faces"));
  }
  // A vertex line takes at least 6 bytes ("0 0 0\n"), a face line 8.
  b.Reserve(nv, nf, text.size() / 6);

  // Vertices.
  for (std::size_t i = 0; i < nv; ++i) {
    if (!NextTokens(lines, tokens)) {
      return b.Fail(place(), "truncated: the file ends after " + std::to_string(i) + " of " +
                                 std::to_string(nv) + " vertices");
    }
    if (tokens.size() < 3) {
      return b.Fail(place(), "vertex " + std::to_string(i) + " needs 3 coordinates, found " +
                                 std::to_string(tokens.size()));
    }
    glm::dvec3 p;
    for (int k = 0; k < 3; ++k) {
      if (!ParseDouble(tokens[k], p[k])) {
        return b.Fail(place(), "vertex coordinate " + Quote(tokens[k]) + " is not a number");
      }
      if (!std::isfinite(p[k])) {
        return b.Fail(place(), "non-finite vertex coordinate " + Quote(tokens[k]));
      }
    }
    if (Status s = b.AddVertex(p, place()); !s) return s;
  }

  // Faces: n i1 .. in [colour].
  std::vector<std::uint32_t> polygon;
  std::size_t skipped = 0;
  for (std::size_t i = 0; i < nf; ++i) {
    if (!NextTokens(lines, tokens)) {
      return b.Fail(place(), "truncated: the file ends after " + std::to_string(i) + " of " +
                                 std::to_string(nf) + " faces");
    }
    long long n;
    if (!ParseInt(tokens[0], n) || n < 0) {
      return b.Fail(place(), "face " + std::to_string(i) + ": the corner count " +
                                 Quote(tokens[0]) + " is not a non-negative integer");
    }
    if (static_cast<long long>(tokens.size()) - 1 < n) {
      return b.Fail(place(), "face " + std::to_string(i) + " lists " +
                                 std::to_string(tokens.size() - 1) + " of its " +
                                 std::to_string(n) + " vertex indices");
    }
    polygon.clear();
    for (long long k = 0; k < n; ++k) {
      long long index;
      if (!ParseInt(tokens[1 + k], index)) {
        return b.Fail(place(), "face vertex index " + Quote(tokens[1 + k]) + " is not an integer");
      }
      if (index < 0 || static_cast<std::size_t>(index) >= nv) {
        return b.Fail(place(), "face vertex index " + std::to_string(index) +
                                   " is out of range (the file has " + std::to_string(nv) +
                                   " vertices)");
      }
      polygon.push_back(static_cast<std::uint32_t>(index));
    }
    if (n < 3) {
      ++skipped;
      ++b.report().polygons;
      continue;
    }
    if (Status s = b.AddPolygon(polygon.data(), polygon.size(), place()); !s) return s;
  }
  if (skipped > 0) {
    b.report().degenerate_faces += skipped;
    b.report().warnings.push_back("skipped " + std::to_string(skipped) +
                                  " faces with fewer than 3 vertices");
  }
  return OkStatus();
}

}  // namespace lensmap::mesh::detail
