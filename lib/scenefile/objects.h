// lensmap scenefile — the parts of a scene file's object (mesh, transform, material and its
// texture, near field) as builder sources with their JSON places (not part of the API).
#pragma once

#include <glm/mat4x4.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "builder/builder.h"
#include "core/json_locate.h"
#include "scene/scene.h"
#include "scenefile/json_node.h"

namespace lensmap::scenefile::detail {

struct MeshSpec {
  builder::MeshSource source;
  long long triangles = 0;  // for the limit; 0 for files (checked by the reader)
  std::vector<JsonStep> path;
};

// An object's "mesh": exactly one kind, a procedural one or a "file" resolved against `base`.
MeshSpec ParseMesh(const Node& n, const std::filesystem::path& base);

// A texture image a material names, and where the file says so.
struct TextureSpec {
  builder::TextureSource source;
  std::vector<JsonStep> path;             // of the "texture" value
  std::vector<JsonStep> colorspace_path;  // of its "colorspace", when given
};

struct ObjectSpec {
  builder::ObjectSource object;
  MeshSpec mesh;
  std::vector<JsonStep> path;  // of the object
  std::vector<JsonStep> material_path;
  std::optional<TextureSpec> texture;

  // The JSON place of what a builder error or warning is about.
  std::vector<JsonStep> PathOf(builder::Part part) const {
    switch (part) {
      case builder::Part::mesh:
        return mesh.path;
      case builder::Part::material:
        return material_path;
      case builder::Part::texture:
        if (texture) return texture->path;
        break;
      case builder::Part::texture_colorspace:
        if (texture)
          return texture->colorspace_path.empty() ? texture->path : texture->colorspace_path;
        break;
      case builder::Part::transform: {
        auto p = path;
        p.emplace_back(std::string("transform"));
        return p;
      }
      case builder::Part::environment:
      case builder::Part::environment_colorspace:
        break;
    }
    return path;
  }
};

// A "transform": {"translate", "rotate", "scale"}.
glm::dmat4 ParseTransform(const Node& n);

// A refraction model's name (scene::ParseModelName).
scene::RenderModel ParseModel(const Node& n);

// A "material": exactly one of diffuse, mirror, emissive, glass; `texture` set when it names
// one.
scene::Material ParseMaterial(const Node& n, const std::filesystem::path& base,
                              std::optional<TextureSpec>& texture);

// "near_field": "auto", "off", or {"face_size": N, "layers": L, "probe": [x, y, z]} (an object
// means auto with those settings; the probe point only on an object).
scene::NearFieldSpec ParseNearField(const Node& n, bool object);

}  // namespace lensmap::scenefile::detail
