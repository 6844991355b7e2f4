// lensmap — Wavefront OBJ reader (geometry only: v and f).
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "mesh/io_detail.h"

namespace lensmap::mesh::detail {

namespace {

// Keywords that carry nothing for a triangle mesh: ignored silently.
bool IsIgnoredKeyword(std::string_view k) {
  static const char* const kIgnored[] = {
      "vt",     "vn",       "vp",       "o",          "g",         "s",      "usemtl",
      "mtllib", "l",        "p",        "mg",         "maplib",    "usemap", "lod",
      "bevel",  "c_interp", "d_interp", "shadow_obj", "trace_obj", "cstype", "deg",
      "bmat",   "step",     "curv",     "curv2",      "surf",      "parm",   "trim",
      "hole",   "scrv",     "sp",       "end",        "con",       "call",   "csh"};
  for (const char* i : kIgnored) {
    if (k == i) return true;
  }
  return false;
}

}  // namespace

Status ParseObj(std::string_view text, MeshBuilder& b) {
  b.report().encoding = "ascii";
  LineReader lines(text);
  std::vector<std::string_view> tokens;
  std::vector<long long> corners;
  std::vector<std::uint32_t> polygon;
  std::set<std::string> unknown;
  // Forward references (index beyond the vertices read so far): checked at the end.
  std::vector<std::pair<std::size_t, long long>> forward;  // (line, 1-based index)
  std::string joined;
  std::size_t lines_elements = 0;

  std::string_view raw;
  while (lines.Next(raw)) {
    const std::size_t line_no = lines.line();
    // Join lines continued with a trailing backslash.
    std::string_view line = raw;
    if (!line.empty() && line.back() == '\\') {
      joined.assign(line.substr(0, line.size() - 1));
      std::string_view more;
      while (lines.Next(more)) {
        const bool again = !more.empty() && more.back() == '\\';
        joined += ' ';
        joined.append(more.substr(0, again ? more.size() - 1 : more.size()));
        if (!again) break;
      }
      line = joined;
    }
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    SplitTokens(line, tokens);
    if (tokens.empty()) continue;
    const std::string place = "line " + std::to_string(line_no);
    const std::string_view key = tokens[0];

    if (key == "v") {
      // Vertex: x y z, then an optional w or colour, ignored.
      if (tokens.size() < 4) {
        return b.Fail(place,
                      "a vertex needs 3 coordinates, found " + std::to_string(tokens.size() - 1));
      }
      glm::dvec3 p;
      for (int i = 0; i < 3; ++i) {
        if (!ParseDouble(tokens[1 + i], p[i])) {
          return b.Fail(place, "vertex coordinate " + Quote(tokens[1 + i]) + " is not a number");
        }
        if (!std::isfinite(p[i])) {
          return b.Fail(place, "non-finite vertex coordinate " + Quote(tokens[1 + i]));
        }
      }
      if (Status s = b.AddVertex(p, place); !s) return s;
    } else if (key == "f" || key == "fo") {
      // Face: corners v, v/vt, v//vn, v/vt/vn; negative indices count back from the last v.
      const std::size_t n = tokens.size() - 1;
      if (n < 3) {
        return b.Fail(place, "a face needs at least 3 corners, found " + std::to_string(n));
      }
      const long long count = static_cast<long long>(b.mesh().positions.size());
      polygon.clear();
      for (std::size_t i = 1; i < tokens.size(); ++i) {
        const std::string_view corner = tokens[i];
        const std::size_t slash = corner.find('/');
        const std::string_view vi = corner.substr(0, slash);
        // The texture and normal parts must be integers or empty.
        if (slash != std::string_view::npos) {
          std::string_view rest = corner.substr(slash + 1);
          int parts = 1;
          while (true) {
            const std::size_t s2 = rest.find('/');
            const std::string_view part = rest.substr(0, s2);
            long long ignored;
            if (!part.empty() && !ParseInt(part, ignored)) parts = 99;
            if (s2 == std::string_view::npos) break;
            rest = rest.substr(s2 + 1);
            ++parts;
          }
          if (parts > 2) {
            return b.Fail(place, "malformed face corner " + Quote(corner) +
                                     " (expected v, v/vt, v//vn or v/vt/vn)");
          }
        }
        long long index;
        if (!ParseInt(vi, index)) {
          return b.Fail(place, "face vertex index " + Quote(vi) + " is not an integer");
        }
        if (index == 0) {
          return b.Fail(place, "face vertex index 0 is out of range (OBJ indices start at 1)");
        }
        long long zero_based;
        if (index < 0) {
          zero_based = count + index;
          if (zero_based < 0) {
            return b.Fail(place, "face vertex index " + std::to_string(index) +
                                     " is out of range (only " + std::to_string(count) +
                                     " vertices precede it)");
          }
        } else {
          zero_based = index - 1;
          if (zero_based >= count) forward.emplace_back(line_no, index);
        }
        if (zero_based > 0xFFFFFFFELL) {
          return b.Fail(place, "face vertex index " + std::to_string(index) +
                                   " is out of range (beyond 32-bit indices)");
        }
        polygon.push_back(static_cast<std::uint32_t>(zero_based));
      }
      if (Status s = b.AddPolygon(polygon.data(), polygon.size(), place); !s) return s;
    } else if (IsIgnoredKeyword(key)) {
      if (key == "l" || key == "p") ++lines_elements;
    } else if (unknown.insert(std::string(key)).second) {
      b.report().warnings.push_back(place + ": unknown OBJ keyword " + Quote(key) + " ignored");
    }
  }

  // Forward references must exist by the end of the file.
  const long long total = static_cast<long long>(b.mesh().positions.size());
  for (const auto& [line_no, index] : forward) {
    if (index > total) {
      return b.Fail("line " + std::to_string(line_no),
                    "face vertex index " + std::to_string(index) +
                        " is out of range (the file has " + std::to_string(total) + " vertices)");
    }
  }
  if (lines_elements > 0) {
    b.report().warnings.push_back("ignored " + std::to_string(lines_elements) +
                                  " point and line elements ('p', 'l')");
  }
  return ok_status();
}

}  // namespace lensmap::mesh::detail
