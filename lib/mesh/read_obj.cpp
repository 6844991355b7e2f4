// lensmap — Wavefront OBJ reader (geometry, texture coordinates and normals: v, vt, vn and f).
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
      "vp",       "o",          "g",         "s",      "usemtl", "mtllib", "l",
      "p",        "mg",         "maplib",    "usemap", "lod",    "bevel",  "c_interp",
      "d_interp", "shadow_obj", "trace_obj", "cstype", "deg",    "bmat",   "step",
      "curv",     "curv2",      "surf",      "parm",   "trim",   "hole",   "scrv",
      "sp",       "end",        "con",       "call",   "csh"};
  for (const char* i : kIgnored) {
    if (k == i) return true;
  }
  return false;
}

// Resolves a 1-based OBJ index (negative: relative to the `count` elements read so far) to a
// 0-based one. A positive index beyond `count` is a forward reference, appended to `forward`
// for the check at the end of the file. `what` names the index in messages ("face vertex").
Status ResolveIndex(const MeshBuilder& b, const std::string& place, std::string_view token,
                    long long count, const char* what, const char* elements, std::size_t line_no,
                    std::vector<std::pair<std::size_t, long long>>& forward, std::uint32_t& out) {
  long long index;
  if (!ParseInt(token, index)) {
    return b.Fail(place, std::string(what) + " index " + Quote(token) + " is not an integer");
  }
  if (index == 0) {
    return b.Fail(place, std::string(what) + " index 0 is out of range (OBJ indices start at 1)");
  }
  long long zero_based;
  if (index < 0) {
    zero_based = count + index;
    if (zero_based < 0) {
      return b.Fail(place, std::string(what) + " index " + std::to_string(index) +
                               " is out of range (only " + std::to_string(count) + " " + elements +
                               " precede it)");
    }
  } else {
    zero_based = index - 1;
    if (zero_based >= count) forward.emplace_back(line_no, index);
  }
  // 0xFFFFFFFF stays free: MeshBuilder marks faces without uvs with it.
  if (zero_based > 0xFFFFFFFELL) {
    return b.Fail(place, std::string(what) + " index " + std::to_string(index) +
                             " is out of range (beyond 32-bit indices)");
  }
  out = static_cast<std::uint32_t>(zero_based);
  return OkStatus();
}

// Forward references must exist by the end of the file.
Status CheckForward(const MeshBuilder& b,
                    const std::vector<std::pair<std::size_t, long long>>& forward,
                    std::size_t total, const char* what, const char* elements) {
  for (const auto& [line_no, index] : forward) {
    if (index > static_cast<long long>(total)) {
      return b.Fail("line " + std::to_string(line_no),
                    std::string(what) + " index " + std::to_string(index) +
                        " is out of range (the file has " + std::to_string(total) + " " + elements +
                        ")");
    }
  }
  return OkStatus();
}

// A line continued with trailing backslashes, joined into `joined` with the lines it takes
// from `lines` (each backslash becomes a space); a line without one as it is.
std::string_view JoinContinued(LineReader& lines, std::string_view raw, std::string& joined) {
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
  return line;
}

// "v": x y z, then an optional w or colour, ignored.
Status ParseVertex(const std::vector<std::string_view>& tokens, const std::string& place,
                   MeshBuilder& b) {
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
  return b.AddVertex(p, place);
}

// "vt": u [v [w]], v defaulting to 0 (1D textures), w ignored.
Status ParseTexCoord(const std::vector<std::string_view>& tokens, const std::string& place,
                     MeshBuilder& b) {
  if (tokens.size() < 2) {
    return b.Fail(place, "a texture coordinate needs at least 1 value (u), found 0");
  }
  glm::dvec2 t(0.0);
  for (int i = 0; i < 2 && 1 + std::size_t(i) < tokens.size(); ++i) {
    const std::string_view token = tokens[1 + std::size_t(i)];
    if (!ParseDouble(token, t[i])) {
      return b.Fail(place, "texture coordinate " + Quote(token) + " is not a number");
    }
    if (!std::isfinite(t[i])) {
      return b.Fail(place, "non-finite texture coordinate " + Quote(token));
    }
  }
  b.mesh().uvs.push_back(t);
  return OkStatus();
}

// "vn": x y z, as written (not normalised: the fit judges their lengths).
Status ParseNormal(const std::vector<std::string_view>& tokens, const std::string& place,
                   MeshBuilder& b) {
  if (tokens.size() != 4) {
    return b.Fail(place,
                  "a normal needs 3 coordinates, found " + std::to_string(tokens.size() - 1));
  }
  glm::dvec3 n;
  for (int i = 0; i < 3; ++i) {
    if (!ParseDouble(tokens[1 + i], n[i])) {
      return b.Fail(place, "normal coordinate " + Quote(tokens[1 + i]) + " is not a number");
    }
    if (!std::isfinite(n[i])) {
      return b.Fail(place, "non-finite normal coordinate " + Quote(tokens[1 + i]));
    }
  }
  b.mesh().file_normals.push_back(n);
  return OkStatus();
}

// A face corner's up to three '/'-separated parts into `parts`; false when it is malformed
// (more parts, or texture and normal parts not integers or empty).
bool SplitCorner(std::string_view corner, std::string_view (&parts)[3], std::size_t& part_count) {
  part_count = 0;
  bool malformed = false;
  for (std::string_view rest = corner;;) {
    const std::size_t slash = rest.find('/');
    if (part_count == 3) {
      malformed = true;
      break;
    }
    parts[part_count++] = rest.substr(0, slash);
    if (slash == std::string_view::npos) break;
    rest = rest.substr(slash + 1);
  }
  long long ignored;
  for (std::size_t k = 1; k < part_count && !malformed; ++k) {
    malformed = !parts[k].empty() && !ParseInt(parts[k], ignored);
  }
  return !malformed;
}

// What the faces of a file share: their buffers, the forward references (index beyond the
// v, vt or vn read so far: checked at the end, as (line, 1-based index)), the faces with
// texture coordinates and with normals.
struct FaceState {
  std::vector<std::uint32_t> polygon, polygon_uvs, polygon_normals;
  std::vector<std::pair<std::size_t, long long>> forward, forward_uvs, forward_normals;
  std::size_t uv_polygons = 0, normal_polygons = 0;
};

// "f" or "fo": corners v, v/vt, v//vn, v/vt/vn, all with or all without vt, all with or all
// without vn; negative indices count back from the last v (vt, vn).
Status ParseFace(const std::vector<std::string_view>& tokens, const std::string& place,
                 std::size_t line_no, MeshBuilder& b, FaceState& st) {
  const std::size_t n = tokens.size() - 1;
  if (n < 3) {
    return b.Fail(place, "a face needs at least 3 corners, found " + std::to_string(n));
  }
  const long long count = static_cast<long long>(b.mesh().positions.size());
  const long long uv_count = static_cast<long long>(b.mesh().uvs.size());
  const long long normal_count = static_cast<long long>(b.mesh().file_normals.size());
  st.polygon.clear();
  st.polygon_uvs.clear();
  st.polygon_normals.clear();
  bool face_has_uv = false, face_has_normal = false;
  for (std::size_t i = 1; i < tokens.size(); ++i) {
    const std::string_view corner = tokens[i];
    std::string_view parts[3];
    std::size_t part_count = 0;
    if (!SplitCorner(corner, parts, part_count)) {
      return b.Fail(place, "malformed face corner " + Quote(corner) +
                               " (expected v, v/vt, v//vn or v/vt/vn)");
    }
    std::uint32_t index;
    if (Status s = ResolveIndex(b, place, parts[0], count, "face vertex", "vertices", line_no,
                                st.forward, index);
        !s) {
      return s;
    }
    st.polygon.push_back(index);
    const bool has_uv = part_count > 1 && !parts[1].empty();
    const bool has_normal = part_count > 2 && !parts[2].empty();
    if (i == 1) {
      face_has_uv = has_uv;
      face_has_normal = has_normal;
    } else if (has_uv != face_has_uv) {
      return b.Fail(place, "face corners " + Quote(tokens[1]) + " and " + Quote(corner) +
                               " mix forms with and without a texture coordinate index");
    } else if (has_normal != face_has_normal) {
      return b.Fail(place, "face corners " + Quote(tokens[1]) + " and " + Quote(corner) +
                               " mix forms with and without a normal index");
    }
    if (has_uv) {
      if (Status s = ResolveIndex(b, place, parts[1], uv_count, "face texture coordinate",
                                  "texture coordinates", line_no, st.forward_uvs, index);
          !s) {
        return s;
      }
      st.polygon_uvs.push_back(index);
    }
    if (has_normal) {
      if (Status s = ResolveIndex(b, place, parts[2], normal_count, "face normal", "normals",
                                  line_no, st.forward_normals, index);
          !s) {
        return s;
      }
      st.polygon_normals.push_back(index);
    }
  }
  st.uv_polygons += face_has_uv ? 1 : 0;
  st.normal_polygons += face_has_normal ? 1 : 0;
  return b.AddPolygon(st.polygon.data(), st.polygon.size(), place,
                      face_has_uv ? st.polygon_uvs.data() : nullptr,
                      face_has_normal ? st.polygon_normals.data() : nullptr);
}

}  // namespace

Status ParseObj(std::string_view text, MeshBuilder& b) {
  b.report().encoding = "ascii";
  LineReader lines(text);
  std::vector<std::string_view> tokens;
  std::set<std::string> unknown;
  FaceState faces;
  std::string joined;
  std::size_t lines_elements = 0;

  std::string_view raw;
  while (lines.Next(raw)) {
    const std::size_t line_no = lines.line();
    std::string_view line = JoinContinued(lines, raw, joined);
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    SplitTokens(line, tokens);
    if (tokens.empty()) continue;
    const std::string place = "line " + std::to_string(line_no);
    const std::string_view key = tokens[0];

    if (key == "v") {
      if (Status s = ParseVertex(tokens, place, b); !s) return s;
    } else if (key == "vt") {
      if (Status s = ParseTexCoord(tokens, place, b); !s) return s;
    } else if (key == "vn") {
      if (Status s = ParseNormal(tokens, place, b); !s) return s;
    } else if (key == "f" || key == "fo") {
      if (Status s = ParseFace(tokens, place, line_no, b, faces); !s) return s;
    } else if (IsIgnoredKeyword(key)) {
      if (key == "l" || key == "p") ++lines_elements;
    } else if (unknown.insert(std::string(key)).second) {
      b.report().warnings.push_back(place + ": unknown OBJ keyword " + Quote(key) + " ignored");
    }
  }

  if (Status s =
          CheckForward(b, faces.forward, b.mesh().positions.size(), "face vertex", "vertices");
      !s) {
    return s;
  }
  if (Status s = CheckForward(b, faces.forward_uvs, b.mesh().uvs.size(), "face texture coordinate",
                              "texture coordinates");
      !s) {
    return s;
  }
  if (Status s = CheckForward(b, faces.forward_normals, b.mesh().file_normals.size(), "face normal",
                              "normals");
      !s) {
    return s;
  }
  if (faces.normal_polygons == 0 && !b.mesh().file_normals.empty()) {
    b.report().warnings.push_back("ignored " + std::to_string(b.mesh().file_normals.size()) +
                                  " normals ('vn'): no face uses them");
  }
  if (faces.uv_polygons == 0 && !b.mesh().uvs.empty()) {
    b.report().warnings.push_back("ignored " + std::to_string(b.mesh().uvs.size()) +
                                  " texture coordinates ('vt'): no face uses them");
  }
  if (lines_elements > 0) {
    b.report().warnings.push_back("ignored " + std::to_string(lines_elements) +
                                  " point and line elements ('p', 'l')");
  }
  return OkStatus();
}

}  // namespace lensmap::mesh::detail
