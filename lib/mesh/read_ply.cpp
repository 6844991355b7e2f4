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

// A 'property' line's tokens into p.
Status ParseProperty(const std::vector<std::string_view>& tokens, const std::string& place,
                     MeshBuilder& b, Property& p) {
  if (tokens.size() == 5 && tokens[1] == "list") {
    p.list = true;
    if (!TypeFromName(tokens[2], p.count_type) || !IsIntegral(p.count_type)) {
      return b.Fail(place,
                    "bad header: list count type " + Quote(tokens[2]) + " is not an integer type");
    }
    if (!TypeFromName(tokens[3], p.type)) {
      return b.Fail(place, "bad header: unknown type " + Quote(tokens[3]));
    }
    p.name = std::string(tokens[4]);
  } else if (tokens.size() == 3) {
    if (!TypeFromName(tokens[1], p.type)) {
      return b.Fail(place, "bad header: unknown type " + Quote(tokens[1]));
    }
    p.name = std::string(tokens[2]);
  } else {
    return b.Fail(place,
                  "bad header: expected 'property <type> <name>' or 'property "
                  "list <count type> <type> <name>'");
  }
  return OkStatus();
}

// The header's element and property lines into `elements`, the format into `encoding` (and
// b.report().encoding). Leaves `lines` just past 'end_header'.
Status ParseHeader(LineReader& lines, MeshBuilder& b, Encoding& encoding,
                   std::vector<Element>& elements) {
  std::vector<std::string_view> tokens;
  std::string_view line;
  auto place = [&] { return "line " + std::to_string(lines.line()); };
  if (!lines.Next(line)) return b.Fail("line 1", "bad header: the file is empty");
  SplitTokens(line, tokens);
  if (tokens.size() != 1 || tokens[0] != "ply") {
    return b.Fail(place(), "bad header: not a PLY file (the first line must be 'ply')");
  }
  bool have_format = false, ended = false;
  encoding = Encoding::ascii;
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
      if (Status s = ParseProperty(tokens, place(), b, p); !s) return s;
      elements.back().properties.push_back(p);
    } else {
      return b.Fail(place(), "bad header: unknown keyword " + Quote(key));
    }
  }
  if (!ended) {
    return b.Fail(place(), "truncated: the header has no 'end_header' line");
  }
  if (!have_format) return b.Fail(place(), "bad header: no 'format' line");
  return OkStatus();
}

// Which elements and properties hold what the mesh takes; -1 where absent.
struct Layout {
  int vertex_el = -1, face_el = -1;
  int xyz[3] = {-1, -1, -1};
  int uv_prop[2] = {-1, -1};          // per-vertex u and v
  int normal_prop[3] = {-1, -1, -1};  // per-vertex nx, ny and nz
  bool vertex_normals = false;        // all three present
  int index_prop = -1;                // the face's vertex_indices
  int texcoord_prop = -1;             // the face's texcoord list
  bool vertex_uvs = false;            // uvs per vertex (u, v), not per face corner (texcoord)
};

// Per-vertex texture coordinates: the first pair of scalar properties both present, in the
// order of the names the common writers use.
void FindVertexUvs(const Element& ve, int uv_prop[2]) {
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
}

// Finds the vertex coordinates and the face indices (and the uvs, if any); `place` is the
// header's last line.
Status FindLayout(const std::vector<Element>& elements, const std::string& place, MeshBuilder& b,
                  Layout& l) {
  for (std::size_t e = 0; e < elements.size(); ++e) {
    if (elements[e].name == "vertex" && l.vertex_el < 0) l.vertex_el = static_cast<int>(e);
    if (elements[e].name == "face" && l.face_el < 0) l.face_el = static_cast<int>(e);
  }
  if (l.vertex_el < 0) return b.Fail(place, "bad header: no 'vertex' element");
  const Element& ve = elements[l.vertex_el];
  for (std::size_t k = 0; k < ve.properties.size(); ++k) {
    for (int c = 0; c < 3; ++c) {
      if (ve.properties[k].name == std::string(1, "xyz"[c]) && !ve.properties[k].list) {
        l.xyz[c] = static_cast<int>(k);
      }
    }
  }
  for (int c = 0; c < 3; ++c) {
    if (l.xyz[c] < 0) {
      return b.Fail(
          "line " + std::to_string(ve.line),
          std::string("bad header: the vertex element has no scalar property '") + "xyz"[c] + "'");
    }
  }
  FindVertexUvs(ve, l.uv_prop);
  static const char* const kNormalNames[] = {"nx", "ny", "nz"};
  for (std::size_t k = 0; k < ve.properties.size(); ++k) {
    for (int c = 0; c < 3; ++c) {
      if (!ve.properties[k].list && ve.properties[k].name == kNormalNames[c] &&
          l.normal_prop[c] < 0) {
        l.normal_prop[c] = static_cast<int>(k);
      }
    }
  }
  l.vertex_normals = l.normal_prop[0] >= 0 && l.normal_prop[1] >= 0 && l.normal_prop[2] >= 0;
  if (l.face_el < 0) return b.Fail(place, "no faces: the header has no 'face' element");
  const Element& fe = elements[l.face_el];
  // Face-varying texture coordinates (MeshLab, Assimp): a list `texcoord` of u v per corner.
  for (std::size_t k = 0; k < fe.properties.size(); ++k) {
    const Property& p = fe.properties[k];
    if (p.list && (p.name == "vertex_indices" || p.name == "vertex_index") && l.index_prop < 0) {
      l.index_prop = static_cast<int>(k);
    }
    if (p.list && p.name == "texcoord" && l.texcoord_prop < 0)
      l.texcoord_prop = static_cast<int>(k);
  }
  // Both present: the face's list wins, it is the more specific (and MeshLab's wedge) mapping.
  l.vertex_uvs = l.uv_prop[0] >= 0 && l.texcoord_prop < 0;
  if (l.index_prop < 0) {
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
  return OkStatus();
}

// Reads the body's items, element by element, into the builder: the vertices and faces of the
// layout's elements, the others read and skipped.
class BodyReader {
 public:
  BodyReader(Body& body, MeshBuilder& b, const Layout& layout, std::size_t vertex_count)
      : body_(body), b_(b), l_(layout), vertex_count_(vertex_count) {}

  Status ReadElement(const Element& el, bool is_vertex, bool is_face) {
    for (std::size_t i = 0; i < el.count; ++i) {
      item_ = {&el, i, is_vertex, is_face};
      if (Status s = ReadProperties(); !s) return s;
      if (Status s = AddItem(); !s) return s;
    }
    return OkStatus();
  }
  std::size_t skipped_faces() const { return skipped_faces_; }

 private:
  // " in vertex 3 of 8": the item being read.
  std::string Where() const {
    return " in " + item_.el->name + " " + std::to_string(item_.i) + " of " +
           std::to_string(item_.el->count);
  }
  Error Fail(Body::Result r, const std::string& what) const {
    if (r == Body::Result::end) {
      return b_.Fail(body_.EndPlace(), "truncated: the file ends" + Where());
    }
    return b_.Fail(body_.Place(), what + " " + Quote(body_.token()) + " is not a number" + Where());
  }

  // The item's properties in order: the position, normal and uv of a vertex, the indices and
  // texcoords of a face.
  Status ReadProperties() {
    const Element& el = *item_.el;
    p_ = glm::dvec3(0.0);
    n_ = glm::dvec3(0.0);
    uv_ = glm::dvec2(0.0);
    polygon_.clear();
    texcoords_.clear();
    texcoord_place_.clear();
    short_face_ = false;
    for (std::size_t k = 0; k < el.properties.size(); ++k) {
      const Property& prop = el.properties[k];
      if (!prop.list) {
        if (Status s = ReadScalar(prop, static_cast<int>(k)); !s) return s;
        continue;
      }
      if (Status s = ReadList(prop, static_cast<int>(k)); !s) return s;
    }
    return OkStatus();
  }

  Status ReadScalar(const Property& prop, int k) {
    double v;
    if (Body::Result r = body_.Read(prop.type, v); r != Body::Result::ok) {
      return Fail(r, "property '" + prop.name + "'");
    }
    if (item_.is_vertex) {
      for (int c = 0; c < 3; ++c) {
        if (k != l_.xyz[c]) continue;
        if (!std::isfinite(v)) {
          return b_.Fail(body_.Place(), "non-finite vertex coordinate " + prop.name + Where());
        }
        p_[c] = v;
      }
      for (int c = 0; c < 3 && l_.vertex_normals; ++c) {
        if (k != l_.normal_prop[c]) continue;
        if (!std::isfinite(v)) {
          return b_.Fail(body_.Place(), "non-finite normal coordinate " + prop.name + Where());
        }
        n_[c] = v;
      }
      for (int c = 0; c < 2 && l_.vertex_uvs; ++c) {
        if (k != l_.uv_prop[c]) continue;
        if (!std::isfinite(v)) {
          return b_.Fail(body_.Place(), "non-finite texture coordinate " + prop.name + Where());
        }
        uv_[c] = v;
      }
    }
    return OkStatus();
  }

  // A list: its count, then the items.
  Status ReadList(const Property& prop, int k) {
    double count_value, v;
    if (Body::Result r = body_.Read(prop.count_type, count_value); r != Body::Result::ok) {
      return Fail(r, "list count of '" + prop.name + "'");
    }
    if (count_value < 0 || count_value != std::floor(count_value)) {
      return b_.Fail(body_.Place(), "list count of '" + prop.name + "' is " +
                                        std::to_string(count_value) +
                                        ", not a non-negative integer" + Where());
    }
    const std::size_t min_bytes = body_.binary() ? TypeSize(prop.type) : 1;
    if (count_value * static_cast<double>(min_bytes) > static_cast<double>(body_.remaining())) {
      return b_.Fail(body_.EndPlace(), "truncated: a list of " +
                                           std::to_string(static_cast<long long>(count_value)) +
                                           " items runs past the end of the file" + Where());
    }
    const std::size_t count = static_cast<std::size_t>(count_value);
    const bool indices = item_.is_face && k == l_.index_prop;
    const bool uvs = item_.is_face && k == l_.texcoord_prop;
    if (uvs) texcoord_place_ = body_.Place();
    for (std::size_t j = 0; j < count; ++j) {
      if (Body::Result r = body_.Read(prop.type, v); r != Body::Result::ok) {
        return Fail(r, "list item of '" + prop.name + "'");
      }
      if (uvs) {
        if (!std::isfinite(v)) {
          return b_.Fail(body_.Place(), "non-finite texture coordinate in 'texcoord'" + Where());
        }
        texcoords_.push_back(v);
      }
      if (!indices) continue;
      if (v < 0 || v >= static_cast<double>(vertex_count_) || v != std::floor(v)) {
        char text[32];
        std::snprintf(text, sizeof text, "%.17g", v);
        return b_.Fail(body_.Place(), std::string("face vertex index ") + text +
                                          " is out of range (the file has " +
                                          std::to_string(vertex_count_) + " vertices)" + Where());
      }
      polygon_.push_back(static_cast<std::uint32_t>(v));
    }
    if (indices) short_face_ = count < 3;
    return OkStatus();
  }

  // The item read into the builder: a vertex (and its normal and uv) or a face (and its
  // corners' uvs).
  Status AddItem() {
    if (item_.is_vertex) {
      if (Status s = b_.AddVertex(p_, body_.Place()); !s) return s;
      if (l_.vertex_normals) b_.mesh().file_normals.push_back(n_);
      if (l_.vertex_uvs) b_.mesh().uvs.push_back(uv_);
    } else if (item_.is_face) {
      // The texcoord list may come before the indices: its length is checked once both are in.
      if (l_.texcoord_prop >= 0 && texcoords_.size() != 2 * polygon_.size()) {
        return b_.Fail(texcoord_place_, "the list 'texcoord' has " +
                                            std::to_string(texcoords_.size()) + " values for " +
                                            std::to_string(polygon_.size()) +
                                            " corners (expected u v per corner)" + Where());
      }
      if (short_face_) {
        ++skipped_faces_;
        ++b_.report().polygons;
        return OkStatus();
      }
      const std::uint32_t* uv_indices = nullptr;
      if (l_.vertex_uvs) {
        uv_indices = polygon_.data();  // one uv per vertex: uv_faces = faces
      } else if (l_.texcoord_prop >= 0) {
        // One uv per corner, not merged: the file says nothing of sharing.
        polygon_uvs_.clear();
        for (std::size_t j = 0; j < polygon_.size(); ++j) {
          polygon_uvs_.push_back(static_cast<std::uint32_t>(b_.mesh().uvs.size()));
          b_.mesh().uvs.push_back({texcoords_[2 * j], texcoords_[2 * j + 1]});
        }
        uv_indices = polygon_uvs_.data();
      }
      // One normal per vertex: file_normal_faces = faces.
      const std::uint32_t* normal_indices = l_.vertex_normals ? polygon_.data() : nullptr;
      if (Status s = b_.AddPolygon(polygon_.data(), polygon_.size(), body_.Place(), uv_indices,
                                   normal_indices);
          !s) {
        return s;
      }
    }
    return OkStatus();
  }

  struct Item {
    const Element* el = nullptr;
    std::size_t i = 0;
    bool is_vertex = false, is_face = false;
  };

  Body& body_;
  MeshBuilder& b_;
  const Layout& l_;
  const std::size_t vertex_count_;
  Item item_;
  // The item being read.
  glm::dvec3 p_{0.0};
  glm::dvec3 n_{0.0};
  glm::dvec2 uv_{0.0};
  std::vector<std::uint32_t> polygon_, polygon_uvs_;
  std::vector<double> texcoords_;
  std::string texcoord_place_;  // where the face's texcoord list is, for its length error
  bool short_face_ = false;
  std::size_t skipped_faces_ = 0;
};

}  // namespace

Status ParsePly(std::string_view bytes, MeshBuilder& b) {
  LineReader lines(bytes);
  Encoding encoding = Encoding::ascii;
  std::vector<Element> elements;
  if (Status s = ParseHeader(lines, b, encoding, elements); !s) return s;
  const std::size_t body_start = lines.offset();
  const std::size_t header_end_line = lines.line();
  Layout layout;
  if (Status s = FindLayout(elements, "line " + std::to_string(lines.line()), b, layout); !s)
    return s;
  const Element& ve = elements[layout.vertex_el];
  const Element& fe = elements[layout.face_el];
  // Every vertex takes at least 3 bytes and every face at least 1 (text: more).
  b.Reserve(ve.count, fe.count, (bytes.size() - body_start) / 3);
  if (layout.vertex_uvs) {  // such a vertex takes at least 5 bytes
    b.mesh().uvs.reserve(
        std::min({ve.count, (bytes.size() - body_start) / 5, b.limits().max_vertices}));
  }
  if (layout.vertex_normals) {  // such a vertex takes at least 6 bytes
    b.mesh().file_normals.reserve(
        std::min({ve.count, (bytes.size() - body_start) / 6, b.limits().max_vertices}));
  }

  Body body(bytes, body_start, encoding, header_end_line + 1);
  BodyReader reader(body, b, layout, ve.count);
  for (std::size_t e = 0; e < elements.size(); ++e) {
    const Element& el = elements[e];
    const bool is_vertex = static_cast<int>(e) == layout.vertex_el;
    const bool is_face = static_cast<int>(e) == layout.face_el;
    if (!is_vertex && !is_face && el.count > 0) {
      b.report().warnings.push_back("skipped PLY element " + Quote(el.name) + " (" +
                                    std::to_string(el.count) + " items)");
    }
    if (Status s = reader.ReadElement(el, is_vertex, is_face); !s) return s;
  }
  if (reader.skipped_faces() > 0) {
    b.report().degenerate_faces += reader.skipped_faces();
    b.report().warnings.push_back("skipped " + std::to_string(reader.skipped_faces()) +
                                  " faces with fewer than 3 vertices");
  }
  return OkStatus();
}

}  // namespace lensmap::mesh::detail
