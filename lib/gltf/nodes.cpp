// lensmap gltf — the scene's nodes: the node graph checked, the chosen scene traversed depth
// first (local transforms, one object per primitive instanced), the animation channels of
// nodes read, the world bounds.
#include <tiny_gltf.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <map>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "gltf/reader.h"

namespace lensmap::gltf::detail {
namespace {

constexpr int kMaxNodeDepth = 1024;
constexpr long long kMaxNodeInstances = 1'000'000;

}  // namespace

// ---- Animation channels -----------------------------------------------------------------------

// -- Animations: every channel of a node's translation, rotation or scale read and checked
// (each sampler once), the targets kept for the traversal; morph target weights and other
// properties are not rendered.
void Reader::ReadAnimations() {
  const json& animations = Array("animations");
  targets_.resize(animations.size());
  for (std::size_t a = 0; a < animations.size(); ++a) {
    const json& channels = animations[a].at("channels");
    std::map<std::pair<std::size_t, bool>, int> read;  // (sampler, rotation): its index
    for (std::size_t c = 0; c < channels.size(); ++c) {
      const Path tw = At(At(At(Root("animations", a), "channels"), c), "target");
      const json& target = channels[c].at("target");
      const std::string path = target.at("path").get<std::string>();
      if (path == "pointer") {
        WarnAnimationPointer(tw);
        continue;
      }
      if (!target.contains("node")) continue;  // (glTF: such a channel is ignored)
      const auto node = target.at("node").get<std::size_t>();
      animated_.insert(node);
      if (path == "weights") continue;
      if (Member(Array("nodes")[node], "matrix").is_array())
        Fail(At(tw, "node"), "node " + std::to_string(node) +
                                 " has a \"matrix\": an animated node has translation, rotation "
                                 "and scale instead (glTF)");
      const bool rotation = path == "rotation";
      const auto s = channels[c].at("sampler").get<std::size_t>();
      auto it = read.find({s, rotation});
      if (it == read.end()) {
        asset_.samplers.push_back(ReadSampler(a, s, rotation));
        it = read.emplace(std::pair{s, rotation}, int(asset_.samplers.size()) - 1).first;
      }
      auto& slots = targets_[a].emplace(node, std::array<int, 3>{-1, -1, -1}).first->second;
      slots[path == "translation" ? 0 : rotation ? 1 : 2] = it->second;
    }
  }
}

Sampler Reader::ReadSampler(std::size_t a, std::size_t s, bool rotation) {
  const Path where = At(At(Root("animations", a), "samplers"), s);
  const json& sj = Array("animations")[a]["samplers"][s];
  Sampler out;
  out.rotation = rotation;
  const json& in = Member(sj, "interpolation");
  out.interpolation = in == "STEP"          ? Interpolation::step
                      : in == "CUBICSPLINE" ? Interpolation::cubic_spline
                                            : Interpolation::linear;
  const auto input = std::size_t(sj.at("input").get<long long>());
  const auto output = std::size_t(sj.at("output").get<long long>());
  std::size_t n = 0, m = 0;
  out.times = ReadAccessor(input, At(where, "input"), TINYGLTF_TYPE_SCALAR, false, false, &n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = out.times[i];
    if ((i == 0 && t >= 0) || (i > 0 && t > out.times[i - 1])) continue;
    std::ostringstream e;
    e << "accessor " << input << " element " << i << ": time " << t;
    if (i == 0)
      e << " (times are seconds, >= 0)";
    else
      e << " does not follow " << out.times[i - 1] << " (the times must increase strictly)";
    Fail(At(where, "input"), e.str());
  }
  const int type = rotation ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3;
  const std::vector<double> v = ReadAccessor(output, At(where, "output"), type, rotation, true, &m);
  const bool cubic = out.interpolation == Interpolation::cubic_spline;
  if (m != n * (cubic ? 3 : 1))
    Fail(At(where, "output"),
         "accessor " + std::to_string(output) + " has " + std::to_string(m) +
             " elements, expected " + std::to_string(n * (cubic ? 3 : 1)) + " (" +
             (cubic ? "CUBICSPLINE: an in-tangent, a value and an out-tangent" : "one") +
             " for each of input accessor " + std::to_string(input) + "'s " + std::to_string(n) +
             " times)");
  for (std::size_t k = 0; k < m; ++k) {
    const double* e = v.data() + k * (rotation ? 4 : 3);
    out.values.emplace_back(e[0], e[1], e[2], rotation ? e[3] : 0.0);
    if (rotation && (!cubic || k % 3 == 1) && glm::length(out.values.back()) < 1e-6)
      Fail(At(where, "output"), "accessor " + std::to_string(output) + " element " +
                                    std::to_string(k) + ": the quaternion is zero");
  }
  return out;
}

// ---- The node graph ---------------------------------------------------------------------------

// A cycle anywhere in the node graph (in the scene or not) is an error at the child index
// that closes it.
void Reader::CheckNodeGraph() {
  const std::size_t count = model_->nodes.size();
  std::vector<int> state(count, 0);                       // 0 unseen, 1 on the path, 2 done
  std::vector<std::pair<std::size_t, std::size_t>> path;  // (node, next child)
  for (std::size_t start = 0; start < count; ++start) {
    if (state[start]) continue;
    path.push_back({start, 0});
    state[start] = 1;
    while (!path.empty()) {
      auto& [node, next] = path.back();
      const std::vector<int>& children = model_->nodes[node].children;
      if (next == children.size()) {
        state[node] = 2;
        path.pop_back();
        continue;
      }
      const Path where = At(At(Root("nodes", node), "children"), next);
      const int child = children[next++];
      if (child < 0 || std::size_t(child) >= count)
        Fail(where, "node " + std::to_string(child) + " does not exist (the file has " +
                        std::to_string(count) + " nodes)");
      if (state[std::size_t(child)] == 1)
        Fail(where, "node " + std::to_string(child) + " is an ancestor of node " +
                        std::to_string(node) + ": a cycle in the node graph");
      if (state[std::size_t(child)] == 0) {
        state[std::size_t(child)] = 1;
        path.push_back({std::size_t(child), 0});
      }
    }
  }
}

void Reader::Traverse() {
  CheckNodeGraph();
  const std::size_t scenes = Count("scenes");
  std::vector<std::size_t> roots;
  std::vector<Path> root_paths;
  long long chosen = options_.scene;
  if (chosen >= 0 && std::size_t(chosen) >= scenes)
    throw Error{path_.string() + ": --gltf-scene " + std::to_string(chosen) + ": the file has " +
                std::to_string(scenes) + " scenes"};
  if (chosen < 0 && root_.contains("scene")) chosen = Index(root_, "scene", {}, scenes, "scene");
  if (chosen < 0 && scenes > 0) chosen = 0;
  if (chosen >= 0) {
    const Path sp = Root("scenes", std::size_t(chosen));
    const json& nodes = Member(Array("scenes")[std::size_t(chosen)], "nodes");
    if (!nodes.is_null() && !nodes.is_array()) Fail(At(sp, "nodes"), "expected an array");
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      if (!nodes[k].is_number_integer() || nodes[k].get<long long>() < 0)
        Fail(At(At(sp, "nodes"), k), "expected a node index");
      roots.push_back(nodes[k].get<std::size_t>());
      root_paths.push_back(At(At(sp, "nodes"), k));
    }
  } else {  // no scenes: every node that is no node's child
    std::vector<bool> child(Count("nodes"), false);
    for (const tinygltf::Node& n : model_->nodes)
      for (int c : n.children)
        if (c >= 0 && std::size_t(c) < child.size()) child[std::size_t(c)] = true;
    for (std::size_t i = 0; i < child.size(); ++i)
      if (!child[i]) {
        roots.push_back(i);
        root_paths.push_back(Root("nodes", i));
      }
  }
  if (Count("skins") > 0)
    Warn({std::string("skins")}, "not rendered: the nodes' own transforms are");
  std::vector<std::size_t> stack;
  for (std::size_t k = 0; k < roots.size(); ++k)
    Visit(roots[k], glm::dmat4(1.0), root_paths[k], stack, false);
  if (!moving_.empty()) {
    std::string names;
    for (std::size_t k = 0; k < moving_.size() && k < 3; ++k) names += (k ? ", " : "") + moving_[k];
    if (moving_.size() > 3) names += ", ...";
    const bool one = moving_.size() == 1;
    Warn({std::string("animations")},
         "object animation is not rendered: " + std::to_string(moving_.size()) +
             (one ? " moving object (" : " moving objects (") + names +
             (one ? ") is drawn where its node's own transform puts it"
                  : ") are drawn where their nodes' own transforms put them") +
             " (a camera's animation is rendered: render --frames)");
  }
  asset_.camera_count = model_->cameras.size();
}

// `moving`: an ancestor is animated.
void Reader::Visit(std::size_t node, const glm::dmat4& parent, const Path& from,
                   std::vector<std::size_t>& stack, bool moving) {
  const std::size_t count = Count("nodes");
  if (node >= count)
    Fail(from, "node " + std::to_string(node) + " does not exist (the file has " +
                   std::to_string(count) + " nodes)");
  if (std::find(stack.begin(), stack.end(), node) != stack.end())
    Fail(from, "node " + std::to_string(node) + " is an ancestor of node " +
                   std::to_string(stack.back()) + ": a cycle in the node graph");
  if (int(stack.size()) >= kMaxNodeDepth)
    Fail(from, "the node hierarchy is deeper than " + std::to_string(kMaxNodeDepth) + " levels");
  if (++instances_ > kMaxNodeInstances)
    Fail(from, "the scene instances more than " + std::to_string(kMaxNodeInstances) + " nodes");
  const Path where = Root("nodes", node);
  const json& nj = Array("nodes")[node];
  if (!nj.is_object()) Fail(where, "expected an object");
  const NodeTransform local = LocalTransform(node);
  const glm::dmat4 world = parent * local.local;
  moving = moving || animated_.count(node);
  if (nj.contains("mesh"))
    InstanceMesh(node, std::size_t(Index(nj, "mesh", where, model_->meshes.size(), "mesh")), world,
                 moving);
  if (nj.contains("camera"))
    InstanceCamera(node, std::size_t(Index(nj, "camera", where, model_->cameras.size(), "camera")),
                   local, world);
  if (nj.contains("children")) {
    const json& ch = nj.at("children");
    if (!ch.is_array()) Fail(At(where, "children"), "expected an array of node indices");
    stack.push_back(node);
    chain_.push_back(local);
    for (std::size_t k = 0; k < ch.size(); ++k) {
      const Path cp = At(At(where, "children"), k);
      if (!ch[k].is_number_integer() || ch[k].get<long long>() < 0)
        Fail(cp, "expected a node index");
      Visit(ch[k].get<std::size_t>(), world, cp, stack, moving);
    }
    chain_.pop_back();
    stack.pop_back();
  }
}

// -- The scene's nodes, depth first.
NodeTransform Reader::LocalTransform(std::size_t i) {
  NodeTransform nt;
  nt.node = i;
  const Path where = Root("nodes", i);
  const json& n = Array("nodes")[i];
  const bool has_matrix = n.contains("matrix");
  if (has_matrix && (n.contains("translation") || n.contains("rotation") || n.contains("scale")))
    Fail(where, "both \"matrix\" and translation/rotation/scale (glTF allows one or the other)");
  if (has_matrix) {
    std::vector<double> id(16, 0.0);
    id[0] = id[5] = id[10] = id[15] = 1;
    const auto v = Numbers(n, "matrix", id, where, -1e300, 1e300);
    glm::dmat4 m;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m[c][r] = v[4 * std::size_t(c) + std::size_t(r)];
    if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1)
      Fail(At(where, "matrix"), "not an affine transform (its last row must be 0, 0, 0, 1)");
    nt.local = m;
    return nt;
  }
  const auto t = Numbers(n, "translation", {0, 0, 0}, where, -1e300, 1e300);
  const auto r = Numbers(n, "rotation", {0, 0, 0, 1}, where, -1e300, 1e300);
  const auto s = Numbers(n, "scale", {1, 1, 1}, where, -1e300, 1e300);
  nt.translation = {t[0], t[1], t[2]};
  nt.rotation = {r[0], r[1], r[2], r[3]};
  nt.scale = {s[0], s[1], s[2]};
  if (glm::length(nt.rotation) < 1e-6) Fail(At(where, "rotation"), "the quaternion is zero");
  nt.local = TrsMatrix(nt.translation, nt.rotation, nt.scale);
  return nt;
}

// One object for each primitive of mesh `m` that node `node` instances, at `world`.
void Reader::InstanceMesh(std::size_t node, std::size_t m, const glm::dmat4& world, bool moving) {
  const Path where = Root("nodes", node);
  const tinygltf::Node& n = model_->nodes[node];
  const std::string node_name = n.name.empty() ? JsonPathString(where) : n.name;
  const auto& prims = model_->meshes[m].primitives;
  for (std::size_t p = 0; p < prims.size(); ++p) {
    auto mesh = MeshOf(m, p);
    if (!mesh) continue;
    const Path prim_path = At(At(Root("meshes", m), "primitives"), p);
    Object obj;
    // (The primitive's number and the instance's appended one by one: GCC 12 at -O3 sees an
    // overlapping memcpy, a false -Wrestrict, in the concatenation of temporaries.)
    std::string base = node_name;
    if (prims.size() > 1) base.append("/").append(std::to_string(p));
    std::string name = base;
    for (int k = 2; !names_.insert(name).second; ++k)
      name = std::string(base).append("#").append(std::to_string(k));
    obj.source.name = name;
    obj.source.transform = world;
    const int mat = prims[p].material;
    if (mat >= 0 && std::size_t(mat) >= model_->materials.size())
      Fail(At(prim_path, "material"), "material " + std::to_string(mat) + " does not exist");
    const MappedMaterial& mm = MaterialOf(mat);
    obj.source.material = mm.material;
    if (flat_.count({m, p}) && std::holds_alternative<scene::Glass>(mm.material))
      Warn(At(prim_path, "attributes"),
           "no NORMAL: flat normals (glTF's rule), so the glass is faceted and its lenses "
           "come from single triangles; export the mesh with normals for smooth glass");
    if (mm.texture >= 0) {
      if (!mesh->has_uvs()) {
        Warn(prim_path,
             "the material's texture needs TEXCOORD_0, which the primitive lacks: "
             "the texture is not used");
      } else {
        scene::MaterialTexture mt = TextureOf(mm);
        if (auto* d = std::get_if<scene::Diffuse>(&obj.source.material)) d->texture = mt;
        if (auto* e = std::get_if<scene::Emissive>(&obj.source.material)) e->texture = mt;
      }
    }
    obj.source.mesh = builder::MeshData{mesh};
    obj.place = Locate(where, "");
    obj.place.resize(obj.place.size() - 2);  // (without the ": " of an empty message)
    obj.place += " (" + JsonPathString(prim_path) + ")";
    asset_.triangles += (long long)mesh->faces.size();
    if (asset_.triangles > options_.max_triangles)
      Fail(prim_path, "the scene would have more than " + std::to_string(options_.max_triangles) +
                          " triangles");
    if (moving) moving_.push_back(name);
    asset_.objects.push_back(std::move(obj));
  }
}

void Reader::Bounds() {
  bool any = false;
  for (const Object& o : asset_.objects) {
    const auto& mesh = *std::get<builder::MeshData>(o.source.mesh).mesh;
    for (const glm::dvec3& p : mesh.positions) {
      const glm::dvec3 w(o.source.transform * glm::dvec4(p, 1));
      asset_.min = any ? glm::min(asset_.min, w) : w;
      asset_.max = any ? glm::max(asset_.max, w) : w;
      any = true;
    }
  }
}

}  // namespace lensmap::gltf::detail
