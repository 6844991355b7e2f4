// lensmap gltf — cameras: the perspective camera nodes instanced and the animation that moves
// each, the camera to render through (ChooseCamera) and its path (CameraAnimation).
#include <tiny_gltf.h>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "core/sequence.h"
#include "gltf/reader.h"

namespace lensmap::gltf {
namespace detail {

// Camera `c` as node `node` instances it (a perspective camera; an orthographic one is skipped).
void Reader::InstanceCamera(std::size_t node, std::size_t c, const NodeTransform& local,
                            const glm::dmat4& world) {
  const tinygltf::Node& n = model_->nodes[node];
  const tinygltf::Camera& cam = model_->cameras[c];
  if (cam.type != "perspective") {
    Warn(Root("cameras", c), "a " + cam.type + " camera is not supported: skipped");
    return;
  }
  const Path persp = At(Root("cameras", c), "perspective");
  const json& pj = Member(Array("cameras")[c], "perspective");
  CameraNode cn;
  cn.name = !n.name.empty() ? n.name : cam.name;
  cn.camera = c;
  cn.node = Root("nodes", node);
  cn.world = world;
  cn.yfov = Number(pj, "yfov", 0.8, persp, 1e-6, 3.14159);
  cn.aspect = Number(pj, "aspectRatio", 0, persp, 0, 1e6);
  cn.znear = Number(pj, "znear", 1e-3, persp, 0, 1e30);
  cn.camera_name = cam.name;
  cn.chain = chain_;
  cn.chain.push_back(local);
  AnimateCamera(cn);
  asset_.cameras.push_back(cn);
}

// The first animation that moves one of the camera's nodes drives them; any other that moves
// one is not rendered (a warning).
void Reader::AnimateCamera(CameraNode& cn) {
  for (std::size_t a = 0; a < targets_.size(); ++a) {
    bool moves = false;
    for (NodeTransform& nt : cn.chain) {
      const auto it = targets_[a].find(nt.node);
      if (it == targets_[a].end()) continue;
      moves = true;
      if (cn.animation < 0) nt.samplers = it->second;
    }
    if (!moves) continue;
    if (cn.animation < 0)
      cn.animation = int(a);
    else
      Warn(Root("animations", a),
           "moves the camera \"" + cn.name + "\" too: not rendered (" +
               JsonPathString(Root("animations", std::size_t(cn.animation))) + ", the first, is)");
  }
}

}  // namespace detail

namespace {

// The camera node `select` names (ChooseCamera); nullptr: none (the framing camera).
Expected<const CameraNode*> FindCamera(const Asset& asset, const std::string& select) {
  if (select.empty()) return asset.cameras.empty() ? nullptr : &asset.cameras[0];
  const bool number =
      std::all_of(select.begin(), select.end(), [](unsigned char c) { return std::isdigit(c); });
  for (const CameraNode& c : asset.cameras)
    if (number ? std::to_string(c.camera) == select : c.name == select || c.camera_name == select)
      return &c;
  std::string names;
  for (const CameraNode& c : asset.cameras)
    names += (names.empty() ? "" : ", ") + std::to_string(c.camera) + " \"" + c.name + "\"";
  return Error{asset.path.string() + ": --camera " + select + ": no camera " +
               (number ? "index" : "named") + " " + select + " in the scene (" +
               std::to_string(asset.camera_count) + " in the file" +
               (names.empty() ? "" : "; instanced: " + names) + ")"};
}

// The camera of a camera node whose world matrix is `world`; the error is located at the node.
Expected<scene::Camera> CameraOf(const CameraNode& node, const glm::dmat4& world) {
  scene::Camera cam;
  const glm::dmat3 l(world);
  cam.position = glm::dvec3(world[3]);
  const glm::dvec3 forward = l * glm::dvec3(0, 0, -1);
  if (!(glm::length(forward) > 0))
    return Error{JsonPathString(node.node) + ": the camera's transform is singular"};
  cam.look_at = cam.position + glm::normalize(forward);
  cam.up = l * glm::dvec3(0, 1, 0);
  cam.vfov_deg = glm::degrees(node.yfov);
  cam.height = 480;
  cam.width = node.aspect > 0
                  ? std::clamp(int(std::lround(480 * node.aspect)), 1, scene::kMaxImageSide)
                  : 640;
  if (node.znear > 0) cam.near = node.znear;
  return cam;
}

}  // namespace

Expected<scene::Camera> ChooseCamera(const Asset& asset, const std::string& select) {
  auto chosen = FindCamera(asset, select);
  if (!chosen) return chosen.error();
  if (*chosen) {
    auto cam = CameraOf(**chosen, (*chosen)->world);
    if (!cam) return Error{asset.path.string() + ": " + cam.error().message};
    return cam;
  }
  // The framing camera.
  scene::Camera cam;
  const glm::dvec3 center = 0.5 * (asset.min + asset.max);
  double radius = 0.5 * glm::length(asset.max - asset.min);
  if (!(radius > 0)) radius = 1;
  const double half = glm::radians(20.0);
  const double distance = radius / std::sin(half);
  cam.vfov_deg = 40;
  cam.look_at = center;
  cam.position = center + distance * glm::dvec3(0, std::sin(half), std::cos(half));
  cam.up = {0, 1, 0};
  cam.near = 1e-3 * distance;
  return cam;
}

Expected<scene::CameraPath> CameraAnimation(const Asset& asset, const std::string& select,
                                            double fps) {
  auto chosen = FindCamera(asset, select);
  if (!chosen) return chosen.error();
  scene::CameraPath path;
  if (!*chosen || (*chosen)->animation < 0) return path;
  const CameraNode& node = **chosen;
  const std::string where =
      asset.path.string() + ": animations[" + std::to_string(node.animation) + "]: ";
  double first = 0, last = 0;
  bool any = false;
  for (const NodeTransform& nt : node.chain)
    for (const int k : nt.samplers) {
      if (k < 0) continue;
      const std::vector<double>& t = asset.samplers[std::size_t(k)].times;
      first = any ? std::min(first, t.front()) : t.front();
      last = any ? std::max(last, t.back()) : t.back();
      any = true;
    }
  const double from = std::floor(first * fps), to = std::ceil(last * fps);
  std::ostringstream span;
  span << "the camera's animation runs from " << first << " to " << last << " s: at " << fps
       << " frames a second, frames " << from << " to " << to;
  if (!(to <= double(kMaxFrame)))
    return Error{where + span.str() + ", past frame " + std::to_string(kMaxFrame)};
  if (to - from + 1 > double(kMaxAnimationFrames))
    return Error{where + span.str() + ", more than " + std::to_string(kMaxAnimationFrames) +
                 " (a lower --fps samples fewer)"};
  for (double frame = from; frame <= to; ++frame) {
    const double time = frame / fps;
    glm::dmat4 world(1.0);
    for (const NodeTransform& nt : node.chain) world = world * LocalAt(nt, asset.samplers, time);
    auto cam = CameraOf(node, world);
    if (cam)
      if (auto f = scene::MakeCameraFrame(*cam); !f) cam = f.error();
    if (!cam) {
      std::ostringstream at;
      at << "frame " << frame << " (" << time << " s): ";
      return Error{where + at.str() + cam.error().message};
    }
    path.keys.push_back({frame, cam->position, cam->look_at, cam->up, cam->vfov_deg});
  }
  return path;
}

}  // namespace lensmap::gltf
