// lensmap builder — scenes built from parts: a camera, an environment, objects (a mesh source,
// a transform, a material, a texture), then the glass preparation pass (builder/prepare.h).
//
// The interface every scene front end calls (the JSON scene files of lib/scenefile, the glTF
// assets of lib/gltf): no file format's types. Meshes read from a file are read once
// per file however many objects name them; textures once per file and colour space. Errors
// come back with the Part of the input they are about, so that a front end can point at its
// own place for it (a JSON path, a glTF node).
#pragma once

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/expected.h"
#include "envmap/layout.h"
#include "envmap/mapping.h"
#include "mesh/mesh.h"
#include "mesh/primitives.h"
#include "scene/scene.h"

namespace lensmap::builder {

// ---- Mesh sources -----------------------------------------------------------------------------

// The procedural primitives (lib/mesh/primitives.h), with the scene files' defaults.
struct SphereSpec {
  double radius = 1;
  int subdivisions = 5;
};
struct UvSphereSpec {
  double radius = 1;
  int segments = 64, rings = 32;
};
struct EllipsoidSpec {
  glm::dvec3 radii{1.0};
  int subdivisions = 5;
};
struct TorusSpec {
  double major = 1, minor = 0.3;
  int segments = 96, rings = 48;
};
struct BoxSpec {
  glm::dvec3 size{1.0};
};
struct PlateSpec {
  double width = 1, height = 1, thickness = 0.1;
};
struct RevolutionSpec {
  std::vector<glm::dvec2> profile;  // [r, z] points
  int segments = 96;
  double crease_degrees = 30;
};
using Primitive = std::variant<SphereSpec, UvSphereSpec, EllipsoidSpec, TorusSpec, BoxSpec,
                               PlateSpec, mesh::LensShape, RevolutionSpec, mesh::WineGlassShape>;

// A mesh file (OBJ, OFF, PLY, STL: lib/mesh/mesh_io.h).
struct MeshFile {
  std::filesystem::path path;
};

// A mesh already in memory (a glTF primitive, decoded by lib/gltf), in the object's space;
// shared by every object that instances it.
struct MeshData {
  std::shared_ptr<const mesh::TriangleMesh> mesh;
};

using MeshSource = std::variant<Primitive, MeshFile, MeshData>;

// The triangles the primitive will have, computed from its parameters alone: for a limit
// checked before anything is built.
long long PrimitiveTriangles(const Primitive& primitive);
// Whether the primitive's mesh bounds a solid (watertight once welded by position, faces
// outward): all but a revolution whose profile leaves the axis at an end (an open surface).
bool PrimitiveIsSolid(const Primitive& primitive);
// Builds the primitive (in its own space, unit normals) and, when `curvature` is given, its
// principal curvatures per vertex (mesh/primitives.h). Errors: parameters out of range.
Expected<mesh::TriangleMesh> BuildPrimitive(const Primitive& primitive,
                                            mesh::Curvatures* curvature = nullptr);

// ---- Transforms -------------------------------------------------------------------------------

// translate * rotate * scale.
glm::dmat4 ComposeTransform(const glm::dvec3& translate, const glm::dmat3& rotate,
                            const glm::dvec3& scale);

// Applies an object's transform to its mesh: positions by M, normals by the inverse transpose
// (renormalized), the file's normals by the inverse transpose keeping each one's length (a
// zero one stays zero), and the winding reversed (faces, uv and file normal faces alike) for
// a mirroring transform (negative determinant) so that faces stay outward.
void TransformMesh(mesh::TriangleMesh& mesh, const glm::dmat4& transform);

// Carries principal curvatures through the transform TransformMesh applies, when it is a
// similarity x -> s Q x + t (Q orthogonal): k -> k / s, d1 -> Q d1. A mirror (det Q = -1)
// keeps the signs, as TransformMesh keeps the normals outward. False, leaving `curvature` as
// it was, for any other transform (a non-uniform scale, a shear), where they do not carry
// over.
bool TransformCurvature(mesh::Curvatures& curvature, const glm::dmat4& transform);

// ---- Images -----------------------------------------------------------------------------------

// Texels in one texture or environment image: 2^28 (16384^2), 3 GiB as float RGB with a
// texture's pyramid.
inline constexpr long long kMaxImageTexels = 1ll << 28;

// The image's size from its header alone, against kMaxImageTexels and, when given, a limit per
// side: "FILE: the NOUN is WxH, over the limit of N texels[ (S a side)]".
Status CheckImageSize(const std::string& file, const char* noun, int max_side = 0);

// A texture image: 8- and 16-bit files are sRGB-decoded and float files taken as scene-linear
// ("auto", io::ReadImage's rule) unless a colour space is named, in which case the stored
// values are converted from it to scene-linear through OCIO.
struct TextureSource {
  std::filesystem::path file;
  std::string colorspace = "auto";
};

// An environment map from a file (or a {face} pattern of six files).
struct EnvironmentSource {
  std::filesystem::path image;
  std::optional<envmap::Layout> layout;  // nullopt: detected
  glm::dmat3 rotation{1.0};
  float intensity = 1;
  std::string colorspace = "scene_linear";  // of the stored texels; converted to scene-linear
  envmap::LatLongConvention convention = envmap::LatLongConvention::exr;
};

// ---- The builder ------------------------------------------------------------------------------

// What an error or a warning is about.
enum class Part {
  environment,             // the environment's image (its reading, its size, the map)
  environment_colorspace,  // the environment's colour space
  mesh,                    // the object's mesh source (building or reading it, the limit)
  transform,               // the object's transform
  material,                // the object's material (e.g. a lens given on the object)
  texture,                 // the object's texture (reading it, the mesh's texture coordinates)
  texture_colorspace,      // the texture's colour space
};

// One object to add. A lens given on a glass material (LensSource::user) is in the object's
// space; the builder carries it into world space with the transform.
struct ObjectSource {
  std::string name;
  MeshSource mesh;
  glm::dmat4 transform{1.0};
  scene::Material material;
  std::optional<TextureSource> texture;  // for a Diffuse or Emissive material
  scene::NearFieldSpec near_field;       // the probe point in world space
};

// A warning about an object: which one (its index in the scene), what it is about, the text.
struct Warning {
  std::size_t object = 0;
  Part part = Part::mesh;
  std::string message;
};

struct BuildLimits {
  long long max_triangles = 100'000'000;  // in the whole scene
};

class SceneBuilder {
 public:
  explicit SceneBuilder(BuildLimits limits = {}) : limits_(limits) {}

  // Errors: a camera without a frame (zero view direction, up along it).
  Status SetCamera(const scene::Camera& camera);
  void SetAmbient(const glm::vec3& ambient) { scene_.ambient = ambient; }
  // Reads, converts and prepares the map; `*failed` (when given) receives the Part at fault.
  Status SetEnvironment(const EnvironmentSource& source, Part* failed = nullptr);
  // A ready map (null: none).
  void SetEnvironment(std::shared_ptr<const scene::Environment> environment) {
    scene_.environment = std::move(environment);
  }

  // Builds or reads the mesh, transforms it, loads the texture; the object's index. Errors
  // name what is wrong; `*failed` (when given) receives the Part at fault.
  Expected<std::size_t> AddObject(const ObjectSource& source, Part* failed = nullptr);

  const scene::Scene& scene() const { return scene_; }
  long long triangles() const { return triangles_; }
  // Warnings so far (a mesh file's repairs, once per file: at the first object naming it).
  const std::vector<Warning>& warnings() const { return warnings_; }
  // Every file read so far (environment images, mesh files, textures), each once: what an
  // output must never overwrite.
  const std::vector<std::filesystem::path>& inputs() const { return inputs_; }

  // The scene built so far; its glass is not yet prepared (builder/prepare.h). Leaves the
  // builder empty.
  scene::Scene Take();

 private:
  BuildLimits limits_;
  scene::Scene scene_;
  long long triangles_ = 0;
  std::vector<Warning> warnings_;
  std::vector<std::filesystem::path> inputs_;
  std::map<std::string, mesh::TriangleMesh> mesh_files_;
  std::map<std::pair<std::string, std::string>, std::shared_ptr<const scene::Texture>> textures_;
};

}  // namespace lensmap::builder
