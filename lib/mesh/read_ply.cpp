// lensmap — PLY reader: ascii, binary_little_endian and binary_big_endian 1.0.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "mesh/io_detail.h"

namespace lensmap::mesh::detail {

namespace {

enum class Type { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

bool TypeFromName(std::string_view name, Type& t) {
  struct Entry {
    const char* name;
    Type type;
  };
  static const Entry kTypes[] = {
      {"char", Type::int8},      {"int8", Type::int8},       {"uchar", Type::uint8},
      {"uint8", Type::uint8},    {"short", Type::int16},     {"int16", Type::int16},
      {"ushort", Type::uint16},  {"uint16", Type::uint16},   {"int", Type::int32},
      {"int32", Type::int32},    {"uint", Type::uint32},     {"uint32", Type::uint32},
      {"float", Type::float32},  {"float32", Type::float32}, {"double", Type::float64},
      {"float64", Type::float64}};
  for (const Entry& e : kTypes) {
    if (name == e.name) {
      t = e.type;
      return true;
    }
  }
  return false;
}

std::size_t TypeSize(Type t) {
  switch (t) {
    case Type::int8:
    case Type::uint8:
      return 1;
    case Type::int16:
    case Type::uint16:
      return 2;
    case Type::int32:
    case Type::uint32:
    case Type::float32:
      return 4;
    case Type::float64:
      return 8;
  }
  return 1;
}

bool IsIntegral(Type t) {
  return t != Type::float32 && t != Type::float64;
}

struct Property {
  std::string name;
  bool list = false;
  Type type = Type::float32;      // the value type (list items for a list)
  Type count_type = Type::uint8;  // for a list
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::size_t line = 0;  // header line that declares it
  std::vector<Property> properties;
};

enum class Encoding { ascii, little, big };

// Reads the body's values one by one, as text tokens or as binary numbers.
class Body {
 public:
  Body(std::string_view bytes, std::size_t start, Encoding encoding, std::size_t body_line)
      : bytes_(bytes), pos_(start), encoding_(encoding), tokens_(bytes.substr(start), body_line) {}

  enum class Result { ok, end, bad };

  // Reads one value of type `t`. end at the end of the file, bad for a malformed token.
  Result Read(Type t, double& out) {
    if (encoding_ == Encoding::ascii) {
      if (!tokens_.Next(token_)) return Result::end;
      return ParseDouble(token_, out) ? Result::ok : Result::bad;
    }
    value_offset_ = pos_;
    const std::size_t size = TypeSize(t);
    if (bytes_.size() - pos_ < size) return Result::end;
    unsigned char b[8];
    std::memcpy(b, bytes_.data() + pos_, size);
    pos_ += size;
    const bool big = encoding_ == Encoding::big;
    if (big != (std::endian::native == std::endian::big)) std::reverse(b, b + size);
    switch (t) {
      case Type::int8:
        return Get<std::int8_t>(b, out);
      case Type::uint8:
        return Get<std::uint8_t>(b, out);
      case Type::int16:
        return Get<std::int16_t>(b, out);
      case Type::uint16:
        return Get<std::uint16_t>(b, out);
      case Type::int32:
        return Get<std::int32_t>(b, out);
      case Type::uint32:
        return Get<std::uint32_t>(b, out);
      case Type::float32:
        return Get<float>(b, out);
      case Type::float64:
        return Get<double>(b, out);
    }
    return Result::bad;
  }

  // Bytes (binary) left after the current position; for ascii, a generous bound on tokens.
  std::size_t remaining() const { return bytes_.size() - std::min(pos_, bytes_.size()); }
  bool binary() const { return encoding_ != Encoding::ascii; }

  // Where the last value was: "line N" or "byte N".
  std::string Place() const {
    return binary() ? "byte " + std::to_string(value_offset_)
                    : "line " + std::to_string(tokens_.line());
  }
  // Where the file ended.
  std::string EndPlace() const {
    return binary() ? "byte " + std::to_string(bytes_.size())
                    : "line " + std::to_string(tokens_.line());
  }
  std::string_view token() const { return token_; }

 private:
  template <class T>
  static Result Get(const unsigned char* b, double& out) {
    T v;
    std::memcpy(&v, b, sizeof v);
    out = static_cast<double>(v);
    return Result::ok;
  }

  std::string_view bytes_;
  std::size_t pos_;
  std::size_t value_offset_ = 0;
  Encoding encoding_;
  TokenReader tokens_;
  std::string_view token_;
};

}  // namespace

Status ParsePly(std::string_view bytes, MeshBuilder& b) {
  LineReader lines(bytes);
  std::vector<std::string_view> tokens;
  std::string_view line;
  auto place = [&] { return "line " + std::to_string(lines.line()); };

  // --- Header ---
  if (!lines.Next(line)) return b.Fail("line 1", "bad header: the file is empty");
  SplitTokens(line, tokens);
  if (tokens.size() != 1 || tokens[0] != "ply") {
    return b.Fail(place(), "bad header: not a PLY file (the first line must be 'ply')");
  }
  bool have_format = false, ended = false;
  Encoding encoding = Encoding::ascii;
  std::vector<Element> elements;
  while (!ended && lines.Next(line)) {
    SplitTokens(line, tokens);
    if (tokens.empty()) continue;
    const std::string_view key = tokens[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      ended = true;
    } else if (key == "format") {
      if (tokens.size() != 3) return b.Fail(place(), "bad header: malformed 'format' line");
      if (tokens[1] == "ascii") {
        encoding = Encoding::ascii;
      } else if (tokens[1] == "binary_little_endian") {
        encoding = Encoding::little;
      } else if (tokens[1] == "binary_big_endian") {
        encoding = Encoding::big;
      } else {
        return b.Fail(place(), "bad header: unknown format " + Quote(tokens[1]));
      }
      if (tokens[2] != "1.0") {
        return b.Fail(place(), "bad header: unsupported PLY version " + Quote(tokens[2]));
      }
      have_format = true;
      b.report().encoding = std::string(tokens[1]);
    } else if (key == "element") {
      long long count;
      if (tokens.size() != 3 || !ParseInt(tokens[2], count) || count < 0) {
        return b.Fail(place(), "bad header: expected 'element <name> <count>'");
      }
      elements.push_back(
          {std::string(tokens[1]), static_cast<std::size_t>(count), lines.line(), {}});
    } else if (key == "property") {
      if (elements.empty()) {
        return b.Fail(place(), "bad header: 'property' before any 'element'");
      }
      Property p;
      if (tokens.size() == 5 && tokens[1] == "list") {
        p.list = true;
        if (!TypeFromName(tokens[2], p.count_type) || !IsIntegral(p.count_type)) {
          return b.Fail(place(), "bad header: list count type " + Quote(tokens[2]) +
                                     " is not an integer type");
        }
        if (!TypeFromName(tokens[3], p.type)) {
          return b.Fail(place(), "bad header: unknown type " + Quote(tokens[3]));
        }
        p.name = std::string(tokens[4]);
      } else if (tokens.size() == 3) {
        if (!TypeFromName(tokens[1], p.type)) {
          return b.Fail(place(), "bad header: unknown type " + Quote(tokens[1]));
        }
        p.name = std::string(tokens[2]);
      } else {
        return b.Fail(place(),
                      "bad header: expected 'property <type> <name>' or 'property "
                      "list <count type> <type> <name>'");
      }
      elements.back().properties.push_back(p);
    } else {
      return b.Fail(place(), "bad header: unknown keyword " + Quote(key));
    }
  }
  if (!ended) {
    return b.Fail(place(), "truncated: the header has no 'end_header' line");
  }
  if (!have_format) return b.Fail(place(), "bad header: no 'format' line");
  const std::size_t body_start = lines.offset();
  const std::size_t header_end_line = lines.line();

  // Find the vertex coordinates and the face indices.
  int vertex_el = -1, face_el = -1, xyz[3] = {-1, -1, -1}, index_prop = -1;
  for (std::size_t e = 0; e < elements.size(); ++e) {
    if (elements[e].name == "vertex" && vertex_el < 0) vertex_el = static_cast<int>(e);
    if (elements[e].name == "face" && face_el < 0) face_el = static_cast<int>(e);
  }
  if (vertex_el < 0) return b.Fail(place(), "bad header: no 'vertex' element");
  const Element& ve = elements[vertex_el];
  for (std::size_t k = 0; k < ve.properties.size(); ++k) {
    for (int c = 0; c < 3; ++c) {
      if (ve.properties[k].name == std::string(1, "xyz"[c]) && !ve.properties[k].list) {
        xyz[c] = static_cast<int>(k);
      }
    }
  }
  for (int c = 0; c < 3; ++c) {
    if (xyz[c] < 0) {
      return b.Fail(
          "line " + std::to_string(ve.line),
          std::string("bad header: the vertex element has no scalar property '") + "xyz"[c] + "'");
    }
  }
  // Per-vertex texture coordinates: the first pair of scalar properties both present, in the
  // order of the names the common writers use.
  int uv_prop[2] = {-1, -1};
  static const char* const kUvNames[][2] = {
      {"u", "v"}, {"s", "t"}, {"texture_u", "texture_v"}, {"texture_s", "texture_t"}};
  for (const auto& names : kUvNames) {
    int found[2] = {-1, -1};
    for (std::size_t k = 0; k < ve.properties.size(); ++k) {
      for (int c = 0; c < 2; ++c) {
        if (!ve.properties[k].list && ve.properties[k].name == names[c]) {
          found[c] = static_cast<int>(k);
        }
      }
    }
    if (found[0] >= 0 && found[1] >= 0) {
      uv_prop[0] = found[0];
      uv_prop[1] = found[1];
      break;
    }
  }
  if (face_el < 0) return b.Fail(place(), "no faces: the header has no 'face' element");
  const Element& fe = elements[face_el];
  // Face-varying texture coordinates (MeshLab, Assimp): a list `texcoord` of u v per corner.
  int texcoord_prop = -1;
  for (std::size_t k = 0; k < fe.properties.size(); ++k) {
    const Property& p = fe.properties[k];
    if (p.list && (p.name == "vertex_indices" || p.name == "vertex_index") && index_prop < 0) {
      index_prop = static_cast<int>(k);
    }
    if (p.list && p.name == "texcoord" && texcoord_prop < 0) texcoord_prop = static_cast<int>(k);
  }
  // Both present: the face's list wins, it is the more specific (and MeshLab's wedge) mapping.
  const bool vertex_uvs = uv_prop[0] >= 0 && texcoord_prop < 0;
  if (index_prop < 0) {
    return b.Fail("line " + std::to_string(fe.line),
                  "bad header: the face element has no list property 'vertex_indices' or "
                  "'vertex_index'");
  }
  if (ve.count > b.limits().max_vertices) {
    return b.Fail("line " + std::to_string(ve.line),
                  LimitText(ve.count, "vertices", b.limits().max_vertices, "max_vertices"));
  }
  if (fe.count > b.limits().max_faces) {
    return b.Fail("line " + std::to_string(fe.line),
                  LimitText(fe.count, "faces", b.limits().max_faces, "max_faces"));
  }
  // Every vertex takes at least 3 bytes and every face at least 1 (text: more).
  b.Reserve(ve.count, fe.count, (bytes.size() - body_start) / 3);
  if (vertex_uvs) {  // such a vertex takes at least 5 bytes
    b.mesh().uvs.reserve(
        std::min({ve.count, (bytes.size() - body_start) / 5, b.limits().max_vertices}));
  }

  // --- Body ---
  Body body(bytes, body_start, encoding, header_end_line + 1);
  std::vector<std::uint32_t> polygon, polygon_uvs;
  std::vector<double> texcoords;
  std::size_t skipped_faces = 0;
  for (std::size_t e = 0; e < elements.size(); ++e) {
    const Element& el = elements[e];
    const bool is_vertex = static_cast<int>(e) == vertex_el;
    const bool is_face = static_cast<int>(e) == face_el;
    if (!is_vertex && !is_face && el.count > 0) {
      b.report().warnings.push_back("skipped PLY element " + Quote(el.name) + " (" +
                                    std::to_string(el.count) + " items)");
    }
    for (std::size_t i = 0; i < el.count; ++i) {
      auto where = [&] {
        return " in " + el.name + " " + std::to_string(i) + " of " + std::to_string(el.count);
      };
      auto fail = [&](Body::Result r, const std::string& what) {
        if (r == Body::Result::end) {
          return b.Fail(body.EndPlace(), "truncated: the file ends" + where());
        }
        return b.Fail(body.Place(),
                      what + " " + Quote(body.token()) + " is not a number" + where());
      };
      glm::dvec3 p(0.0);
      glm::dvec2 uv(0.0);
      polygon.clear();
      texcoords.clear();
      std::string texcoord_place;  // where the face's texcoord list is, for its length error
      bool short_face = false;
      for (std::size_t k = 0; k < el.properties.size(); ++k) {
        const Property& prop = el.properties[k];
        double v;
        if (!prop.list) {
          if (Body::Result r = body.Read(prop.type, v); r != Body::Result::ok) {
            return fail(r, "property '" + prop.name + "'");
          }
          if (is_vertex) {
            for (int c = 0; c < 3; ++c) {
              if (static_cast<int>(k) != xyz[c]) continue;
              if (!std::isfinite(v)) {
                return b.Fail(body.Place(), "non-finite vertex coordinate " + prop.name + where());
              }
              p[c] = v;
            }
            for (int c = 0; c < 2 && vertex_uvs; ++c) {
              if (static_cast<int>(k) != uv_prop[c]) continue;
              if (!std::isfinite(v)) {
                return b.Fail(body.Place(), "non-finite texture coordinate " + prop.name + where());
              }
              uv[c] = v;
            }
          }
          continue;
        }
        // A list: its count, then the items.
        double count_value;
        if (Body::Result r = body.Read(prop.count_type, count_value); r != Body::Result::ok) {
          return fail(r, "list count of '" + prop.name + "'");
        }
        if (count_value < 0 || count_value != std::floor(count_value)) {
          return b.Fail(body.Place(), "list count of '" + prop.name + "' is " +
                                          std::to_string(count_value) +
                                          ", not a non-negative integer" + where());
        }
        const std::size_t min_bytes = body.binary() ? TypeSize(prop.type) : 1;
        if (count_value * static_cast<double>(min_bytes) > static_cast<double>(body.remaining())) {
          return b.Fail(body.EndPlace(), "truncated: a list of " +
                                             std::to_string(static_cast<long long>(count_value)) +
                                             " items runs past the end of the file" + where());
        }
        const std::size_t count = static_cast<std::size_t>(count_value);
        const bool indices = is_face && static_cast<int>(k) == index_prop;
        const bool uvs = is_face && static_cast<int>(k) == texcoord_prop;
        if (uvs) texcoord_place = body.Place();
        for (std::size_t j = 0; j < count; ++j) {
          if (Body::Result r = body.Read(prop.type, v); r != Body::Result::ok) {
            return fail(r, "list item of '" + prop.name + "'");
          }
          if (uvs) {
            if (!std::isfinite(v)) {
              return b.Fail(body.Place(), "non-finite texture coordinate in 'texcoord'" + where());
            }
            texcoords.push_back(v);
          }
          if (!indices) continue;
          if (v < 0 || v >= static_cast<double>(ve.count) || v != std::floor(v)) {
            char text[32];
            std::snprintf(text, sizeof text, "%.17g", v);
            return b.Fail(body.Place(), std::string("face vertex index ") + text +
                                            " is out of range (the file has " +
                                            std::to_string(ve.count) + " vertices)" + where());
          }
          polygon.push_back(static_cast<std::uint32_t>(v));
        }
        if (indices) short_face = count < 3;
      }
      if (is_vertex) {
        if (Status s = b.AddVertex(p, body.Place()); !s) return s;
        if (vertex_uvs) b.mesh().uvs.push_back(uv);
      } else if (is_face) {
        // The texcoord list may come before the indices: its length is checked once both are in.
        if (texcoord_prop >= 0 && texcoords.size() != 2 * polygon.size()) {
          return b.Fail(texcoord_place, "the list 'texcoord' has " +
                                            std::to_string(texcoords.size()) + " values for " +
                                            std::to_string(polygon.size()) +
                                            " corners (expected u v per corner)" + where());
        }
        if (short_face) {
          ++skipped_faces;
          ++b.report().polygons;
          continue;
        }
        const std::uint32_t* uv_indices = nullptr;
        if (vertex_uvs) {
          uv_indices = polygon.data();  // one uv per vertex: uv_faces = faces
        } else if (texcoord_prop >= 0) {
          // One uv per corner, not merged: the file says nothing of sharing.
          polygon_uvs.clear();
          for (std::size_t j = 0; j < polygon.size(); ++j) {
            polygon_uvs.push_back(static_cast<std::uint32_t>(b.mesh().uvs.size()));
            b.mesh().uvs.push_back({texcoords[2 * j], texcoords[2 * j + 1]});
          }
          uv_indices = polygon_uvs.data();
        }
        if (Status s = b.AddPolygon(polygon.data(), polygon.size(), body.Place(), uv_indices); !s) {
          return s;
        }
      }
    }
  }
  if (skipped_faces > 0) {
    b.report().degenerate_faces += skipped_faces;
    b.report().warnings.push_back("skipped " + std::to_string(skipped_faces) +
                                  " faces with fewer than 3 vertices");
  }
  return OkStatus();
}

}  // namespace lensmap::mesh::detail
