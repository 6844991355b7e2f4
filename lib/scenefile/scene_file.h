// lensmap scenefile — scene files (JSON) to render-ready scenes.
//
// The format is documented in docs/scene-files.md and by the JSON Schema data/scene.schema.json.
// Paths in a scene resolve relative to the scene file. Unknown fields are errors. Every error
// message names the file, the line and column, the JSON path (objects[2].mesh.file) and what was
// expected.
#pragma once

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "builder/prepare.h"
#include "core/expected.h"
#include "render/frame.h"
#include "scene/camera_path.h"
#include "scene/scene.h"

namespace lensmap::scenefile {

// The scene file's `render` block.
struct RenderBlock {
  int spp = 4;
  int tile = 32;
  std::string output;               // resolved against the scene's folder; may be empty
  std::string preview;              // likewise
  std::vector<std::string> aovs;    // kAovNames
  std::string pixel_type = "half";  // "half" or "float"
  scene::RenderModel model = scene::RenderModel::paraxial;  // for glass without its own
  scene::NearFieldSpec near_field;  // the default of objects that do not name their own
  int layers = 0;    // glass layers peeled per sample (render::RenderSettings::layers)
  std::string bake;  // a folder of lensmap bake, resolved against the scene's; may be empty
};

// One part of the scene file's `compare` block: the glass pixels whose first glass hit lies
// in the world-space box [min, max] (on one of `objects`, when given) are reported apart by
// lensmap compare.
struct ComparePart {
  std::string name;  // letters, digits, '_' and '-'; unique in the block
  glm::dvec3 min{0}, max{0};
  std::vector<std::size_t> objects;  // indices into the scene's objects; empty: any glass
};

// The scene file's `compare` block (lensmap compare's settings for the scene).
struct CompareBlock {
  std::vector<ComparePart> parts;  // in file order: a pixel is the first part's that holds it
};

// A loaded scene file: the scene and the file's render block. Its glass is not prepared yet:
// the models it will be rendered with are the command's to choose (render.model, or one given
// on the command line); PrepareScene prepares it for them.
struct SceneFile {
  std::filesystem::path path;
  scene::Scene scene;
  RenderBlock render;
  CompareBlock compare;
  // The camera's path (camera.path, or a glTF camera's animation), resolved against
  // scene.camera: scene::CameraAt gives the camera of a frame. Empty for a static camera.
  scene::CameraPath camera_path;
  long long triangles = 0;
  // Every file LoadScene read (the scene file, environment map files, meshes, textures), for
  // refusing outputs that would overwrite one of them.
  std::vector<std::filesystem::path> inputs;
  // Located like errors ("FILE:LINE:COL: objects[1].mesh.file: skipped 2 faces with fewer
  // than 3 vertices"): what a mesh file's reader repaired, once per file.
  std::vector<std::string> warnings;
  std::string text;  // the file as read, to locate messages after loading
  // Per object, where a message about it points when that is not the file's objects[i]: a
  // glTF primitive's node ("FILE:L:C: nodes[3] (meshes[0].primitives[1])"); empty entries
  // (and objects past the end) are the scene file's own.
  std::vector<std::string> places;
};

// Limits, checked before anything large is built.
struct SceneLimits {
  long long max_triangles = render::kMaxTriangles;
  int max_image_side = render::kMaxImageSide;
  int max_spp = render::kMaxSpp;
};

// Parses only (no mesh or map is loaded): returns an error for malformed scenes.
Status ValidateScene(const std::filesystem::path& path, const SceneLimits& limits = {});

// Parses, then builds the scene through lib/builder: meshes (procedural, or read from files
// once per file however many objects name them), textures and the environment map. Errors
// are located at the JSON value they came from.
Expected<SceneFile> LoadScene(const std::filesystem::path& path, const SceneLimits& limits = {});

// A command's SCENE: a scene file, or a glTF 2.0 asset (.gltf, .glb, lib/gltf) rendered as it
// is: its objects, its camera (`camera`: a camera index or name, gltf::ChooseCamera), the
// environment from `environment` (none: no environment, as a scene file without one, and a
// warning). A camera whose node (or an ancestor) is animated moves along the animation: the
// file's camera_path (gltf::CameraAnimation, frame N at N / fps seconds). `environment` given
// for a scene file replaces the file's image and keeps its rotate, intensity, colorspace and
// convention (its layout is detected for the new image); environment_rotate, _intensity and
// _layout override those of either environment (an error without one). `scene`, `camera` and
// `fps` are for glTF only (an error for a scene file).
struct GltfOptions {
  int scene = -1;           // the glTF scene (--gltf-scene); -1: the file's default
  std::string camera;       // --camera NAME|N
  std::string environment;  // --environment FILE
  std::vector<double> environment_rotate{};  // --environment-rotate: axis x, y, z, degrees
  double environment_intensity = -1;         // --environment-intensity; < 0: the scene's (1)
  std::string environment_layout{};          // --environment-layout; empty: the scene's, detected
  double fps = 0;                            // --fps; 0: gltf::kDefaultFps
};
Expected<SceneFile> LoadAnyScene(const std::filesystem::path& path, const GltfOptions& options = {},
                                 const SceneLimits& limits = {});

// The builder's glass preparation pass (builder::Prepare) for the models the scene will be
// rendered with (after any override: builder::OverrideObjectModels); errors located at the
// object's material.
// (options and stats as builder::Prepare's.)
Status PrepareScene(SceneFile& file, std::span<const scene::RenderModel> models,
                    const builder::PrepareOptions& options = {},
                    builder::PrepareStats* stats = nullptr);

// The accepted AOV names.
inline const std::vector<std::string> kAovNames = {"depth", "normal", "id", "uv", "lens"};

}  // namespace lensmap::scenefile
