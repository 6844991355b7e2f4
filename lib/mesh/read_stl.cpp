// lensmap — STL reader, binary and ASCII; corners are welded by exact position.
#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

#include "mesh/io_detail.h"

namespace lensmap::mesh::detail {

namespace {

// Shared vertices by exact position.
class Welder {
 public:
  explicit Welder(MeshBuilder& b) : b_(b) {}
  Status Add(const glm::dvec3& p, const std::string& place, std::uint32_t& index) {
    auto it = index_.find(KeyOf(p));
    if (it != index_.end()) {
      ++b_.report().welded_corners;
      index = it->second;
      return OkStatus();
    }
    index = static_cast<std::uint32_t>(b_.mesh().positions.size());
    if (Status s = b_.AddVertex(p + 0.0, place); !s) return s;
    index_.emplace(KeyOf(p), index);
    return OkStatus();
  }
  void Reserve(std::size_t n) { index_.reserve(n); }

 private:
  MeshBuilder& b_;
  std::unordered_map<PositionKey, std::uint32_t, PositionKeyHash> index_;
};

std::uint32_t Little32(const char* p) {
  unsigned char b[4];
  std::memcpy(b, p, 4);
  return std::uint32_t{b[0]} | std::uint32_t{b[1]} << 8 | std::uint32_t{b[2]} << 16 |
         std::uint32_t{b[3]} << 24;
}

float LittleFloat(const char* p) {
  return std::bit_cast<float>(Little32(p));
}

bool EqualsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

// True when the file starts with "solid" and its first kilobyte is text.
bool LooksLikeAsciiStl(std::string_view bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[i]))) ++i;
  if (!EqualsNoCase(bytes.substr(i, 5), "solid")) return false;
  const std::string_view head = bytes.substr(0, 1024);
  return std::none_of(head.begin(), head.end(), [](char c) {
    const unsigned char u = static_cast<unsigned char>(c);
    return u < 0x09 || (u > 0x0D && u < 0x20);
  });
}

Status ParseBinary(std::string_view bytes, MeshBuilder& b, std::size_t n) {
  b.report().encoding = "binary";
  if (n > b.limits().max_faces) {
    return b.Fail("byte 80", LimitText(n, "triangles", b.limits().max_faces, "max_faces"));
  }
  b.Reserve(std::min(n * 3, b.limits().max_vertices), n, n * 3);
  Welder welder(b);
  welder.Reserve(std::min(n, b.limits().max_vertices));
  for (std::size_t t = 0; t < n; ++t) {
    const std::size_t base = 84 + 50 * t;
    std::uint32_t corner[3];
    for (int c = 0; c < 3; ++c) {
      const std::size_t at = base + 12 + 12 * std::size_t(c);  // after the facet normal
      glm::dvec3 p;
      for (int k = 0; k < 3; ++k) {
        const std::size_t at_k = at + 4 * std::size_t(k);
        p[k] = LittleFloat(bytes.data() + at_k);
        if (!std::isfinite(p[k])) {
          return b.Fail("byte " + std::to_string(at_k),
                        "non-finite vertex coordinate in triangle " + std::to_string(t));
        }
      }
      if (Status s = welder.Add(p, "byte " + std::to_string(at), corner[c]); !s) return s;
    }
    if (Status s = b.AddPolygon(corner, 3, "byte " + std::to_string(base)); !s) return s;
  }
  return OkStatus();
}

Status ParseAscii(std::string_view text, MeshBuilder& b) {
  b.report().encoding = "ascii";
  TokenReader in(text);
  Welder welder(b);
  std::string_view tok;
  std::vector<std::uint32_t> polygon;
  std::size_t facets = 0;
  auto place = [&] { return "line " + std::to_string(in.line()); };
  auto truncated = [&](const char* expected) {
    return b.Fail(place(), std::string("truncated: the file ends where '") + expected +
                               "' was expected (facet " + std::to_string(facets) + ")");
  };
  auto expect = [&](const char* word) -> Status {
    if (!in.Next(tok)) return truncated(word);
    if (!EqualsNoCase(tok, word)) {
      return b.Fail(place(), std::string("expected '") + word + "', found " + Quote(tok));
    }
    return OkStatus();
  };
  auto numbers = [&](glm::dvec3& p, const char* what) -> Status {
    for (int k = 0; k < 3; ++k) {
      if (!in.Next(tok)) return truncated(what);
      if (!ParseDouble(tok, p[k])) {
        return b.Fail(place(),
                      std::string(what) + " coordinate " + Quote(tok) + " is not a number");
      }
    }
    return OkStatus();
  };

  // One or more solids: solid [name] { facet } endsolid [name].
  bool any_solid = false;
  while (in.Next(tok)) {
    if (!EqualsNoCase(tok, "solid")) {
      return b.Fail(place(), "expected 'solid', found " + Quote(tok));
    }
    any_solid = true;
    in.SkipLine();  // the solid's name
    while (true) {
      if (!in.Next(tok)) return truncated("endsolid");
      if (EqualsNoCase(tok, "endsolid")) {
        in.SkipLine();
        break;
      }
      if (!EqualsNoCase(tok, "facet")) {
        return b.Fail(place(), "expected 'facet' or 'endsolid', found " + Quote(tok));
      }
      if (Status s = expect("normal"); !s) return s;
      glm::dvec3 normal;
      if (Status s = numbers(normal, "normal"); !s) return s;
      if (Status s = expect("outer"); !s) return s;
      if (Status s = expect("loop"); !s) return s;
      polygon.clear();
      while (true) {
        if (!in.Next(tok)) return truncated("endloop");
        if (EqualsNoCase(tok, "endloop")) break;
        if (!EqualsNoCase(tok, "vertex")) {
          return b.Fail(place(), "expected 'vertex' or 'endloop', found " + Quote(tok));
        }
        glm::dvec3 p;
        if (Status s = numbers(p, "vertex"); !s) return s;
        for (int k = 0; k < 3; ++k) {
          if (!std::isfinite(p[k])) return b.Fail(place(), "non-finite vertex coordinate");
        }
        std::uint32_t index;
        if (Status s = welder.Add(p, place(), index); !s) return s;
        polygon.push_back(index);
      }
      if (polygon.size() < 3) {
        return b.Fail(place(), "facet " + std::to_string(facets) + " has " +
                                   std::to_string(polygon.size()) +
                                   " vertices, at least 3 are needed");
      }
      if (Status s = expect("endfacet"); !s) return s;
      if (Status s = b.AddPolygon(polygon.data(), polygon.size(), place()); !s) return s;
      ++facets;
    }
  }
  if (!any_solid) return b.Fail("line 1", "bad header: expected 'solid'");
  return OkStatus();
}

}  // namespace

Status ParseStl(std::string_view bytes, MeshBuilder& b) {
  if (bytes.size() >= 84) {
    const std::size_t n = Little32(bytes.data() + 80);
    if (bytes.size() == 84 + 50 * static_cast<std::uint64_t>(n)) return ParseBinary(bytes, b, n);
  }
  if (LooksLikeAsciiStl(bytes)) return ParseAscii(bytes, b);
  if (bytes.size() < 84) {
    return b.Fail("byte " + std::to_string(bytes.size()),
                  "truncated: a binary STL needs an 84-byte header, the file has " +
                      std::to_string(bytes.size()) + " bytes (and it is not an ASCII STL)");
  }
  const std::uint64_t n = Little32(bytes.data() + 80);
  const std::uint64_t expected = 84 + 50 * n;
  if (bytes.size() < expected) {
    const std::uint64_t whole = (bytes.size() - 84) / 50;
    return b.Fail("byte " + std::to_string(84 + 50 * whole),
                  "truncated: the header promises " + std::to_string(n) + " triangles (" +
                      std::to_string(expected) + " bytes), the file has " +
                      std::to_string(bytes.size()) + " bytes; triangle " + std::to_string(whole) +
                      " is incomplete");
  }
  return b.Fail("byte " + std::to_string(expected),
                "bad binary STL: the header promises " + std::to_string(n) + " triangles (" +
                    std::to_string(expected) + " bytes), but the file has " +
                    std::to_string(bytes.size()) + " bytes");
}

}  // namespace lensmap::mesh::detail
