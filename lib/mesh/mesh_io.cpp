// lensmap — mesh reading (dispatch, repairs, shared scanning) and writing.
#include "mesh/mesh_io.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "core/files.h"
#include "mesh/io_detail.h"
#include "mesh/measure.h"
#include "mesh/normals.h"

namespace lensmap::mesh {

namespace fs = std::filesystem;

namespace detail {

bool ParseDouble(std::string_view token, double& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty() || token.front() == '+') return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, out);
  if (ptr != end) return false;
  if (ec == std::errc::result_out_of_range) {
    // Overflow or underflow: take strtod's +-HUGE_VAL or tiny value.
    const std::string copy(token);
    out = std::strtod(copy.c_str(), nullptr);
    return true;
  }
  return ec == std::errc();
}

bool ParseInt(std::string_view token, long long& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty() || token.front() == '+') return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, out);
  return ec == std::errc() && ptr == end;
}

void SplitTokens(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
}

bool LineReader::Next(std::string_view& line) {
  if (pos_ >= text_.size()) return false;
  std::size_t end = text_.find('\n', pos_);
  const std::size_t next = end == std::string_view::npos ? text_.size() : end + 1;
  if (end == std::string_view::npos) end = text_.size();
  line = text_.substr(pos_, end - pos_);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  pos_ = next;
  ++line_;
  return true;
}

bool TokenReader::Next(std::string_view& token) {
  while (pos_ < text_.size() && (IsSpace(text_[pos_]) || text_[pos_] == '\n')) {
    if (text_[pos_] == '\n') ++line_;
    ++pos_;
  }
  if (pos_ >= text_.size()) return false;
  const std::size_t start = pos_;
  while (pos_ < text_.size() && !IsSpace(text_[pos_]) && text_[pos_] != '\n') ++pos_;
  token = text_.substr(start, pos_ - start);
  return true;
}

void TokenReader::SkipLine() {
  while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
}

std::string LimitText(std::size_t count, const char* what, std::size_t limit, const char* field) {
  return std::to_string(count) + " " + what + " exceed the limit of " + std::to_string(limit) +
         " (ReadLimits::" + field + ")";
}

Error MeshBuilder::Fail(const std::string& place, const std::string& what) const {
  return Error{Quote(name_) + " " + place + ": " + what};
}

Status MeshBuilder::AddVertex(const glm::dvec3& p, const std::string& place) {
  if (mesh_.positions.size() >= limits_.max_vertices) {
    return Fail(place, "more than " + std::to_string(limits_.max_vertices) +
                           " vertices exceed the limit (ReadLimits::max_vertices)");
  }
  mesh_.positions.push_back(p);
  return OkStatus();
}

Status MeshBuilder::AddPolygon(const std::uint32_t* indices, std::size_t n,
                               const std::string& place, const std::uint32_t* uv_indices,
                               const std::uint32_t* normal_indices) {
  ++report_.polygons;
  const std::size_t triangles = n - 2;
  if (mesh_.faces.size() + triangles > limits_.max_faces) {
    return Fail(place, "more than " + std::to_string(limits_.max_faces) +
                           " triangles exceed the limit (ReadLimits::max_faces)");
  }
  if (uv_indices) {
    // The first polygon with uvs: the ones before it had none.
    if (uv_polygons_ == 0) mesh_.uv_faces.assign(mesh_.faces.size(), {kNoUv, kNoUv, kNoUv});
    ++uv_polygons_;
  } else {
    ++plain_polygons_;
  }
  // Normals are kept only while every polygon has them (FinishNormals drops partial ones).
  normal_polygons_ += normal_indices ? 1 : 0;
  unnormaled_polygons_ += normal_indices ? 0 : 1;
  const bool keep_normals = normal_indices && unnormaled_polygons_ == 0;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    mesh_.faces.push_back({indices[0], indices[i], indices[i + 1]});
    if (uv_indices) {
      mesh_.uv_faces.push_back({uv_indices[0], uv_indices[i], uv_indices[i + 1]});
    } else if (uv_polygons_ > 0) {
      mesh_.uv_faces.push_back({kNoUv, kNoUv, kNoUv});
    }
    if (keep_normals) {
      mesh_.file_normal_faces.push_back(
          {normal_indices[0], normal_indices[i], normal_indices[i + 1]});
    }
  }
  report_.triangles += triangles;
  return OkStatus();
}

void MeshBuilder::FinishUvs() {
  if (uv_polygons_ == 0) {
    mesh_.uvs.clear();
    mesh_.uv_faces.clear();
    return;
  }
  if (plain_polygons_ == 0) return;
  // Keep the file's uvs rather than drop them all for some faces without: those sample the
  // texture at its (0, 0) corner.
  const std::uint32_t zero = static_cast<std::uint32_t>(mesh_.uvs.size());
  mesh_.uvs.push_back({0.0, 0.0});
  for (auto& t : mesh_.uv_faces) {
    if (t[0] == kNoUv) t = {zero, zero, zero};
  }
  const std::size_t all = uv_polygons_ + plain_polygons_;
  report_.warnings.push_back(std::to_string(plain_polygons_) + " of " + std::to_string(all) +
                             (plain_polygons_ == 1 ? " faces has" : " faces have") +
                             " no texture coordinates (given the uv (0, 0))");
}

void MeshBuilder::FinishNormals() {
  if (normal_polygons_ > 0 && unnormaled_polygons_ == 0) return;
  mesh_.file_normals.clear();
  mesh_.file_normal_faces.clear();
  if (normal_polygons_ == 0) return;
  // Part of a surface with normals and part without: the fit cannot use part of a mesh's
  // normals consistently, so none are kept (and the shading normals are computed).
  const std::size_t all = normal_polygons_ + unnormaled_polygons_;
  report_.warnings.push_back(std::to_string(unnormaled_polygons_) + " of " + std::to_string(all) +
                             (unnormaled_polygons_ == 1 ? " faces has" : " faces have") +
                             " no normals: the file's normals are ignored (normals computed)");
}

void MeshBuilder::Reserve(std::size_t vertices, std::size_t faces, std::size_t cap) {
  mesh_.positions.reserve(std::min({vertices, cap, limits_.max_vertices}));
  mesh_.faces.reserve(std::min({faces, cap, limits_.max_faces}));
}

}  // namespace detail

using detail::Quote;

std::string_view MeshFormatName(MeshFormat format) {
  switch (format) {
    case MeshFormat::obj:
      return "obj";
    case MeshFormat::off:
      return "off";
    case MeshFormat::ply:
      return "ply";
    case MeshFormat::stl:
      return "stl";
    case MeshFormat::unknown:
      break;
  }
  return "unknown";
}

MeshFormat MeshFormatFromPath(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".obj") return MeshFormat::obj;
  if (ext == ".off") return MeshFormat::off;
  if (ext == ".ply") return MeshFormat::ply;
  if (ext == ".stl") return MeshFormat::stl;
  return MeshFormat::unknown;
}

namespace {

Error UnknownExtension(const std::string& verb, const fs::path& path) {
  return Error{"cannot " + verb + " " + Quote(path.string()) + ": unknown mesh file extension " +
               Quote(path.extension().string()) + " (use .obj, .off, .ply or .stl)"};
}

std::string Plural(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

// Removes degenerate faces, counts unreferenced vertices, computes normals; warns.
Status Finalize(TriangleMesh& mesh, const std::string& name, const ReadLimits& limits,
                MeshReport& report) {
  if (mesh.faces.empty()) {
    return Error{Quote(name) + ": no faces" +
                 (report.degenerate_faces > 0
                      ? " (" + Plural(report.degenerate_faces, "polygon", "polygons") +
                            " with fewer than 3 corners skipped)"
                      : std::string())};
  }
  const std::size_t removed = RemoveDegenerateFaces(mesh);
  report.degenerate_faces += removed;
  if (mesh.faces.empty()) {
    return Error{Quote(name) + ": no faces: all " + std::to_string(removed) +
                 " triangles are degenerate (a repeated vertex or zero area)"};
  }
  if (removed > 0) {
    report.warnings.push_back("removed " +
                              Plural(removed, "degenerate triangle", "degenerate triangles") +
                              " (a repeated vertex or zero area)");
  }
  report.unreferenced_vertices = CountUnreferencedVertices(mesh);
  if (report.unreferenced_vertices > 0) {
    report.warnings.push_back(Plural(report.unreferenced_vertices, "vertex is", "vertices are") +
                              " not used by any face (kept)");
  }
  report.vertices = mesh.positions.size();
  if (limits.compute_normals) {
    const NormalReport computed = ComputeVertexNormals(mesh);
    report.normal_fallbacks = computed.fallback_vertices;
    const FileNormalReport file = UseFileNormals(mesh);
    if (file.used) {
      for (std::size_t v = 0; v < file.taken.size(); ++v) {
        report.normal_fallbacks -= computed.fallback[v] & file.taken[v];
      }
    }
    if (file.zero_vertices > 0) {
      report.warnings.push_back(Plural(file.zero_vertices, "vertex has", "vertices have") +
                                " a zero file normal (given the computed normal)");
    }
  }
  return OkStatus();
}

}  // namespace

Expected<TriangleMesh> ParseMesh(std::string_view bytes, MeshFormat format, const std::string& name,
                                 const ReadLimits& limits, MeshReport* report) {
  MeshReport local;
  MeshReport& r = report ? *report : local;
  r = MeshReport{};
  r.format = format;
  detail::MeshBuilder builder(name, limits, r);
  Status parsed = OkStatus();
  switch (format) {
    case MeshFormat::obj:
      parsed = detail::ParseObj(bytes, builder);
      break;
    case MeshFormat::off:
      parsed = detail::ParseOff(bytes, builder);
      break;
    case MeshFormat::ply:
      parsed = detail::ParsePly(bytes, builder);
      break;
    case MeshFormat::stl:
      parsed = detail::ParseStl(bytes, builder);
      break;
    case MeshFormat::unknown:
      return Error{"cannot read " + Quote(name) + ": unknown mesh format"};
  }
  if (!parsed) return parsed.error();
  builder.FinishUvs();
  builder.FinishNormals();
  TriangleMesh& mesh = builder.mesh();
  if (Status s = Finalize(mesh, name, limits, r); !s) return s.error();
  return std::move(mesh);
}

Expected<TriangleMesh> ReadMesh(const fs::path& path, const ReadLimits& limits,
                                MeshReport* report) {
  const std::string name = path.string();
  const MeshFormat format = MeshFormatFromPath(path);
  if (format == MeshFormat::unknown) return UnknownExtension("read", path);
  if (Status st = CheckInputFile(path, "mesh file"); !st) return st.error();
  std::error_code ec;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Error{"cannot read " + Quote(name) + ": " + std::strerror(errno)};
  }
  std::string bytes;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec) bytes.reserve(static_cast<std::size_t>(size));
  bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (in.bad()) {
    return Error{"cannot read " + Quote(name) + ": an I/O error occurred while reading"};
  }
  return ParseMesh(bytes, format, name, limits, report);
}

// --- Writing ------------------------------------------------------------------------------

namespace {

// Shortest text that reads back as the same double.
void AppendNumber(std::string& out, double v) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, ec == std::errc() ? ptr : buf);
}

void AppendXyz(std::string& out, const char* prefix, const glm::dvec3& p) {
  out += prefix;
  for (int i = 0; i < 3; ++i) {
    if (i > 0) out += ' ';
    AppendNumber(out, p[i]);
  }
  out += '\n';
}

template <class T>
void AppendLittle(std::string& out, T value) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

// Which normals a writer writes: the file's own (OBJ: face-varying as they are; PLY: when one
// per vertex), else the shading normals, else none.
enum class Written { none, shading, file };

Written NormalsToWrite(const TriangleMesh& m, bool wanted, bool per_vertex_only) {
  if (!wanted) return Written::none;
  const bool file_per_vertex =
      m.file_normal_faces == m.faces && m.file_normals.size() == m.positions.size();
  if (m.has_file_normals() && (!per_vertex_only || file_per_vertex)) return Written::file;
  return m.normals.empty() ? Written::none : Written::shading;
}

std::string ObjText(const TriangleMesh& m, Written which) {
  const bool uvs = m.has_uvs();
  const bool normals = which != Written::none;
  std::string out = "# lensmap mesh: " + std::to_string(m.vertex_count()) + " vertices, " +
                    std::to_string(m.face_count()) + " triangles\n";
  for (const glm::dvec3& p : m.positions) AppendXyz(out, "v ", p);
  if (uvs) {
    for (const glm::dvec2& t : m.uvs) {
      out += "vt ";
      AppendNumber(out, t.x);
      out += ' ';
      AppendNumber(out, t.y);
      out += '\n';
    }
  }
  if (normals) {
    for (const glm::dvec3& n : which == Written::file ? m.file_normals : m.normals) {
      AppendXyz(out, "vn ", n);
    }
  }
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    out += 'f';
    for (int c = 0; c < 3; ++c) {
      // v, v/vt, v//vn or v/vt/vn; shading normals are per vertex, so vn = v.
      const std::string k = std::to_string(m.faces[f][c] + 1);
      out += ' ';
      out += k;
      if (uvs) {
        out += '/';
        out += std::to_string(m.uv_faces[f][c] + 1);
      }
      if (normals) {
        out += uvs ? "/" : "//";
        out += which == Written::file ? std::to_string(m.file_normal_faces[f][c] + 1) : k;
      }
    }
    out += '\n';
  }
  return out;
}

std::string OffText(const TriangleMesh& m) {
  std::string out = "OFF\n# lensmap mesh\n" + std::to_string(m.vertex_count()) + " " +
                    std::to_string(m.face_count()) + " 0\n";
  for (const glm::dvec3& p : m.positions) AppendXyz(out, "", p);
  for (const auto& f : m.faces) {
    out += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) +
           "\n";
  }
  return out;
}

// Appends one PLY value, binary little-endian or as text after a space (`first`: no space).
void AppendPlyValue(std::string& out, double v, bool binary, bool first = false) {
  if (binary) {
    AppendLittle(out, v);
    return;
  }
  if (!first) out += ' ';
  AppendNumber(out, v);
}

std::string PlyText(const TriangleMesh& m, Written which, bool binary) {
  const bool normals = which != Written::none;
  const std::vector<glm::dvec3>& written = which == Written::file ? m.file_normals : m.normals;
  // Texture coordinates per vertex (u v) when they are exactly one per vertex, indexed like
  // the positions; face-varying ones as a `texcoord` list of u v per corner (MeshLab's form).
  const bool vertex_uvs =
      m.has_uvs() && m.uv_faces == m.faces && m.uvs.size() == m.positions.size();
  const bool face_uvs = m.has_uvs() && !vertex_uvs;
  std::string out = std::string("ply\nformat ") + (binary ? "binary_little_endian" : "ascii") +
                    " 1.0\ncomment lensmap mesh\nelement vertex " +
                    std::to_string(m.vertex_count()) +
                    "\nproperty double x\nproperty double y\nproperty double z\n";
  if (normals) out += "property double nx\nproperty double ny\nproperty double nz\n";
  if (vertex_uvs) out += "property double u\nproperty double v\n";
  out += "element face " + std::to_string(m.face_count()) +
         "\nproperty list uchar int vertex_indices\n";
  if (face_uvs) out += "property list uchar double texcoord\n";
  out += "end_header\n";
  for (std::size_t i = 0; i < m.vertex_count(); ++i) {
    for (int k = 0; k < 3; ++k) AppendPlyValue(out, m.positions[i][k], binary, k == 0);
    if (normals) {
      for (int k = 0; k < 3; ++k) AppendPlyValue(out, written[i][k], binary);
    }
    if (vertex_uvs) {
      for (int k = 0; k < 2; ++k) AppendPlyValue(out, m.uvs[i][k], binary);
    }
    if (!binary) out += '\n';
  }
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const auto& face = m.faces[f];
    if (binary) {
      AppendLittle(out, std::uint8_t{3});
      for (std::uint32_t i : face) AppendLittle(out, static_cast<std::int32_t>(i));
    } else {
      out += "3 " + std::to_string(face[0]) + " " + std::to_string(face[1]) + " " +
             std::to_string(face[2]);
    }
    if (face_uvs) {
      if (binary) {
        AppendLittle(out, std::uint8_t{6});
      } else {
        out += " 6";
      }
      for (std::uint32_t t : m.uv_faces[f]) {
        for (int k = 0; k < 2; ++k) AppendPlyValue(out, m.uvs[t][k], binary);
      }
    }
    if (!binary) out += '\n';
  }
  return out;
}

std::string StlBytes(const TriangleMesh& m) {
  std::string out(80, ' ');
  const char title[] = "lensmap binary STL";
  std::memcpy(out.data(), title, sizeof title - 1);
  AppendLittle(out, static_cast<std::uint32_t>(m.face_count()));
  for (const auto& f : m.faces) {
    const glm::dvec3 a = m.positions[f[0]], b = m.positions[f[1]], c = m.positions[f[2]];
    glm::dvec3 n = glm::cross(b - a, c - a);
    const double len = glm::length(n);
    n = len > 0.0 ? n / len : glm::dvec3(0.0);
    for (const glm::dvec3& v : {n, a, b, c}) {
      for (int k = 0; k < 3; ++k) AppendLittle(out, static_cast<float>(v[k]));
    }
    AppendLittle(out, std::uint16_t{0});
  }
  return out;
}

}  // namespace

Status WriteMesh(const fs::path& path, const TriangleMesh& mesh, const WriteOptions& options) {
  const std::string name = path.string();
  const MeshFormat format = MeshFormatFromPath(path);
  if (format == MeshFormat::unknown) return UnknownExtension("write", path);
  if (Status s = CheckMesh(mesh, "cannot write " + Quote(name)); !s) return s;
  if (format == MeshFormat::stl && mesh.face_count() > 0xFFFFFFFFull) {
    return Error{"cannot write " + Quote(name) + ": too many faces for STL"};
  }
  std::string bytes;
  switch (format) {
    case MeshFormat::obj:
      bytes = ObjText(mesh, NormalsToWrite(mesh, options.normals, false));
      break;
    case MeshFormat::off:
      bytes = OffText(mesh);
      break;
    case MeshFormat::ply:
      bytes = PlyText(mesh, NormalsToWrite(mesh, options.normals, true), options.binary);
      break;
    case MeshFormat::stl:
      bytes = StlBytes(mesh);
      break;
    case MeshFormat::unknown:
      break;
  }

  // Write a temporary file next to the target, then rename it into place.
  static std::atomic<unsigned> counter{0};
  const fs::path temp = path.parent_path() /
                        ("." + path.stem().string() + ".lensmap-tmp-" + std::to_string(getpid()) +
                         "-" + std::to_string(counter++) + path.extension().string());
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) {
      return Error{"cannot write " + Quote(name) + ": cannot create a temporary file in " +
                   Quote(temp.parent_path().string()) + ": " + std::strerror(errno)};
    }
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(temp, ec);
      return Error{"cannot write " + Quote(name) + ": writing the temporary file failed"};
    }
  }
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    return Error{"cannot write " + Quote(name) +
                 ": renaming the temporary file failed: " + ec.message()};
  }
  return OkStatus();
}

}  // namespace lensmap::mesh
