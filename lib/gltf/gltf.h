// lensmap gltf — glTF 2.0 assets (.gltf, .glb) read into builder objects.
//
// The node hierarchy of one scene is flattened into one object per primitive instanced (its
// mesh in the object's space, the node's world matrix as its transform), the materials mapped
// to lensmap's (docs/gltf.md: the table), the cameras listed with their world
// matrices. The JSON is parsed once (core/json_read), tinygltf's model built from that tree;
// Draco (KHR_draco_mesh_compression) and meshoptimizer (EXT_meshopt_compression) decompress;
// images are read through io/ from memory or files.
// Every error and warning is located: "FILE[:LINE:COL]: JSON.PATH: what" (the line and column
// for a .gltf; a .glb's JSON chunk has only the path), sizes checked before allocation. The
// animation of a camera node (or of its ancestors) becomes a camera path; the animation of
// other nodes is not rendered (one warning).
#pragma once

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "builder/builder.h"
#include "core/expected.h"
#include "core/json_locate.h"
#include "gltf/animation.h"
#include "scene/camera.h"
#include "scene/camera_path.h"

namespace lensmap::gltf {

// .gltf or .glb, in any case.
bool IsGltfPath(const std::filesystem::path& path);

struct ReadOptions {
  int scene = -1;  // an index into `scenes`; -1: the file's `scene`, else scenes[0]
  long long max_triangles = 100'000'000;
};

// One primitive as one node instances it.
struct Object {
  builder::ObjectSource source;  // mesh: builder::MeshData; transform: the node's world matrix
  std::string place;             // "FILE[:L:C]: nodes[3] (meshes[0].primitives[1])"
};

// A node holding a perspective camera, in scene traversal order.
struct CameraNode {
  std::string name;         // the node's name, else the camera's
  std::string camera_name;  // the camera's
  std::size_t camera = 0;   // index into the file's `cameras`
  std::vector<JsonStep> node;
  glm::dmat4 world{1.0};
  double yfov = 0;    // radians
  double aspect = 0;  // 0: not given
  double znear = 0;
  // Its node and the node's ancestors, the scene's root first, and the animation (an index
  // into the file's animations) that moves one of them: the first that does; -1: none.
  std::vector<NodeTransform> chain;
  int animation = -1;
};

struct Asset {
  std::filesystem::path path;
  std::vector<Object> objects;
  std::vector<CameraNode> cameras;
  std::size_t camera_count = 0;               // the file's cameras, instanced or not
  std::vector<Sampler> samplers;              // of the cameras' chains (NodeTransform::samplers)
  std::vector<std::string> warnings;          // located, each once
  std::vector<std::filesystem::path> inputs;  // the file, its external buffers and images
  glm::dvec3 min{0}, max{0};                  // world bounds of every object (empty: zeros)
  long long triangles = 0;
};

// Reads the file and every buffer and image it names, decodes the meshes and maps the
// materials of the chosen scene.
Expected<Asset> ReadAsset(const std::filesystem::path& path, const ReadOptions& options = {});

// The camera to render through: `select` is a camera index N (cameras[N]) or a node's or
// camera's name, empty for the first camera node in the scene. glTF's camera looks down its
// node's -Z with +Y up; the image is 480 pixels high and yfov x aspectRatio wide (640 when no
// aspect is given). Without any camera node (and `select` empty) the framing camera: vfov 40
// degrees looking at the centre of the bounds along -Z from the +Z side, raised 20 degrees, far
// enough that the bounding sphere fits the height. Errors: `select` names no camera.
Expected<scene::Camera> ChooseCamera(const Asset& asset, const std::string& select);

// Frames per second of a glTF animation when none is given: frame N is at N / 24 seconds.
inline constexpr double kDefaultFps = 24;
// The most frames a camera animation is sampled at.
inline constexpr long kMaxAnimationFrames = 1'000'000;

// The camera path of ChooseCamera's camera when its node or an ancestor is animated: a key at
// every whole frame N from floor(fps t_first) to ceil(fps t_last), the camera at time N / fps
// seconds (ChooseCamera's camera of the animated node's world matrix), t_first and t_last the
// first and last key times of the animation's samplers on the camera's nodes; linear, so each
// frame is its key and frames outside the keys hold the end keys as glTF's samplers hold their
// end values. Empty when nothing moves the camera. Errors: ChooseCamera's; a frame where the
// camera's transform is singular; more than kMaxAnimationFrames frames, or a frame past
// kMaxFrame.
Expected<scene::CameraPath> CameraAnimation(const Asset& asset, const std::string& select,
                                            double fps);

}  // namespace lensmap::gltf
