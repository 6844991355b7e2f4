// lensmap — per-vertex curvature files.
#include "fit/per_vertex.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstring>
#include <string>

#include "io/output.h"

namespace lensmap::fit {
namespace {

namespace fs = std::filesystem;

void AppendNumber(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

template <class T>
void AppendBinary(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // x86-64 and ARM64 are little-endian
  out.append(b, sizeof(T));
}

bool EndsWithPly(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".ply";
}

}  // namespace

Expected<std::string> PerVertexFile(const fs::path& path, const mesh::TriangleMesh& mesh,
                                    const CurvatureField& field) {
  if (field.vertices.size() != mesh.vertex_count())
    return Error{"cannot write \"" + path.string() + "\": the curvature has " +
                 std::to_string(field.vertices.size()) + " vertices, the mesh " +
                 std::to_string(mesh.vertex_count())};
  std::string out;
  const std::size_t n = mesh.vertex_count();
  if (EndsWithPly(path)) {
    out.reserve(1024 + n * (15 * 8 + 4) + mesh.face_count() * 13);
    out += "ply\nformat binary_little_endian 1.0\ncomment lensmap fit: per-vertex curvature (";
    out +=
        "rings " + std::to_string(field.rings) + ", degree " + std::to_string(field.degree) + ")\n";
    out += "element vertex " + std::to_string(n) + "\n";
    for (const char* c : kPerVertexColumns)
      out +=
          std::string("property ") + (std::strcmp(c, "flag") == 0 ? "uint " : "double ") + c + "\n";
    out += "element face " + std::to_string(mesh.face_count()) + "\n";
    out += "property list uchar int vertex_indices\nend_header\n";
    for (std::size_t i = 0; i < n; ++i) {
      const VertexCurvature& v = field.vertices[i];
      const glm::dvec3& p = mesh.positions[i];
      for (double x : {p.x, p.y, p.z, v.normal.x, v.normal.y, v.normal.z, v.k1, v.k2, v.H})
        AppendBinary(out, x);
      AppendBinary(out, static_cast<std::uint32_t>(v.flags));
      for (double x : {v.d1.x, v.d1.y, v.d1.z, v.d2.x, v.d2.y, v.d2.z}) AppendBinary(out, x);
    }
    for (const auto& f : mesh.faces) {
      AppendBinary(out, static_cast<std::uint8_t>(3));
      for (std::uint32_t k : f) AppendBinary(out, static_cast<std::int32_t>(k));
    }
  } else {
    out.reserve(256 + n * 200);
    for (std::size_t c = 0; c < std::size(kPerVertexColumns); ++c) {
      if (c) out += ',';
      out += kPerVertexColumns[c];
    }
    out += '\n';
    for (std::size_t i = 0; i < n; ++i) {
      const VertexCurvature& v = field.vertices[i];
      const glm::dvec3& p = mesh.positions[i];
      bool first = true;
      for (double x : {p.x, p.y, p.z, v.normal.x, v.normal.y, v.normal.z, v.k1, v.k2, v.H}) {
        if (!first) out += ',';
        first = false;
        AppendNumber(out, x);
      }
      out += ',';
      out += std::to_string(v.flags);
      for (double x : {v.d1.x, v.d1.y, v.d1.z, v.d2.x, v.d2.y, v.d2.z}) {
        out += ',';
        AppendNumber(out, x);
      }
      out += '\n';
    }
  }
  return out;
}

Status WritePerVertex(const fs::path& path, const mesh::TriangleMesh& mesh,
                      const CurvatureField& field) {
  Expected<std::string> bytes = PerVertexFile(path, mesh, field);
  if (!bytes) return bytes.error();
  return io::WriteFileAtomic(path, *bytes);
}

}  // namespace lensmap::fit
