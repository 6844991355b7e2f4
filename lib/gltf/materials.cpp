// lensmap gltf — materials mapped to lensmap's (docs/gltf.md: the table), their
// textures (sampler, KHR_texture_transform) and images (embedded or beside the glTF, read
// through io/), each once.
#include <tiny_gltf.h>

#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "builder/builder.h"
#include "core/files.h"
#include "gltf/reader.h"
#include "io/image.h"

namespace lensmap::gltf::detail {

// -- Materials (docs/gltf.md's table), once each; -1 is glTF's default material.
const MappedMaterial& Reader::MaterialOf(int index) {
  if (auto it = materials_.find(index); it != materials_.end()) return it->second;
  MappedMaterial mm = index < 0 ? MappedMaterial{scene::Diffuse{glm::vec3(1.0f), {}}, -1, {}, {}}
                                : MapMaterial(std::size_t(index));
  return materials_.emplace(index, std::move(mm)).first->second;
}

MappedMaterial Reader::MapMaterial(std::size_t i) {
  const Path where = Root("materials", i);
  const json& m = Array("materials")[i];
  if (!m.is_object()) Fail(where, "expected an object");
  const Path pbr_path = At(where, "pbrMetallicRoughness");
  const json& pbr = Member(m, "pbrMetallicRoughness");
  const auto base = Numbers(pbr, "baseColorFactor", {1, 1, 1, 1}, pbr_path, 0, 1);
  const double metallic = Number(pbr, "metallicFactor", 1, pbr_path, 0, 1);
  const double roughness = Number(pbr, "roughnessFactor", 1, pbr_path, 0, 1);
  const auto emissive = Numbers(m, "emissiveFactor", {0, 0, 0}, where, 0, 1);
  const Path ext_path = At(where, "extensions");
  const json& ext = Member(m, "extensions");
  auto ext_of = [&](const char* name) -> const json& { return Member(ext, name); };
  auto ext_at = [&](const char* name) { return At(ext_path, name); };
  const double transmission = Number(ext_of("KHR_materials_transmission"), "transmissionFactor", 0,
                                     ext_at("KHR_materials_transmission"), 0, 1);
  const double strength = Number(ext_of("KHR_materials_emissive_strength"), "emissiveStrength", 1,
                                 ext_at("KHR_materials_emissive_strength"), 0, 1e30);
  const glm::vec3 base_rgb{float(base[0]), float(base[1]), float(base[2])};
  const glm::vec3 emission{float(emissive[0]), float(emissive[1]), float(emissive[2])};
  const bool emits = strength > 0 && (emissive[0] > 0 || emissive[1] > 0 || emissive[2] > 0);
  MappedMaterial out;
  auto texture = [&](const json& info, const Path& info_path) {
    out.texture = int(Index(info, "index", info_path, Count("textures"), "texture"));
    out.texture_info = info;
    out.texture_path = info_path;
  };
  for (const char* unused : {"normalTexture", "occlusionTexture"})
    if (!Member(m, unused).is_null()) Warn(At(where, unused), "not rendered: ignored");
  if (!Member(pbr, "metallicRoughnessTexture").is_null())
    Warn(At(pbr_path, "metallicRoughnessTexture"), "not rendered: the factors are used");
  if (Member(m, "alphaMode").is_string() && Member(m, "alphaMode") != "OPAQUE")
    Warn(At(where, "alphaMode"), "not rendered: the surface is opaque");
  if (ext.is_object())
    for (const auto& [name, value] : ext.items())
      if (!kSupported.count(name)) Warn(At(ext_path, name), "not rendered: ignored");
  if (transmission > 0) {
    out.material = MapGlass(m, where, transmission, roughness, base, emits);
    return out;
  }
  if (metallic == 1 && roughness == 0) {
    out.material = scene::Mirror{base_rgb};
    if (!Member(pbr, "baseColorTexture").is_null())
      Warn(At(pbr_path, "baseColorTexture"), "a mirror is tinted by baseColorFactor only");
    if (emits) Warn(At(where, "emissiveFactor"), "a mirror does not emit: ignored");
    return out;
  }
  if (emits) {
    scene::Emissive e;
    e.color = emission;
    e.strength = float(strength);
    if (!Member(m, "emissiveTexture").is_null())
      texture(Member(m, "emissiveTexture"), At(where, "emissiveTexture"));
    out.material = e;
    return out;
  }
  if (metallic > 0) {
    std::ostringstream w;
    w << "metallic " << metallic << ", roughness " << roughness
      << ": rendered as diffuse baseColor (only metallic 1, roughness 0 is a mirror)";
    Warn(At(pbr_path, "metallicFactor"), w.str());
  }
  scene::Diffuse d;
  d.color = base_rgb;
  if (!Member(pbr, "baseColorTexture").is_null())
    texture(Member(pbr, "baseColorTexture"), At(pbr_path, "baseColorTexture"));
  out.material = d;
  return out;
}

// A transmitting material (KHR_materials_transmission): glass with a volume
// (KHR_materials_volume's thickness) refracts, thin-walled glass does not; what glass does not
// render is a warning.
scene::Glass Reader::MapGlass(const json& m, const Path& where, double transmission,
                              double roughness, const std::vector<double>& base, bool emits) {
  const Path pbr_path = At(where, "pbrMetallicRoughness");
  const json& pbr = Member(m, "pbrMetallicRoughness");
  const Path ext_path = At(where, "extensions");
  const json& ext = Member(m, "extensions");
  auto ext_of = [&](const char* name) -> const json& { return Member(ext, name); };
  auto ext_at = [&](const char* name) { return At(ext_path, name); };
  scene::Glass g;
  const Path vol_path = ext_at("KHR_materials_volume");
  const json& vol = ext_of("KHR_materials_volume");
  g.ior =
      float(Number(ext_of("KHR_materials_ior"), "ior", 1.5, ext_at("KHR_materials_ior"), 1, 100));
  const double thickness = Number(vol, "thicknessFactor", 0, vol_path, 0, 1e30);
  const double dispersion = Number(ext_of("KHR_materials_dispersion"), "dispersion", 0,
                                   ext_at("KHR_materials_dispersion"), 0, 1e6);
  if (thickness > 0) {
    // A volume: refraction through the object, the lattice of lenses.
    g.lens = scene::LensSource::local;
    const auto color = Numbers(vol, "attenuationColor", {1, 1, 1}, vol_path, 0, 1);
    g.attenuation_color = glm::vec3(float(color[0]), float(color[1]), float(color[2]));
    const double distance = Number(vol, "attenuationDistance", 0, vol_path, 0, 1e30);
    if (!Member(vol, "attenuationDistance").is_null() && distance <= 0)
      Fail(At(vol_path, "attenuationDistance"), "expected a number > 0");
    g.attenuation_distance = float(distance);
    // KHR_materials_dispersion: dispersion = 20 / V_d.
    if (dispersion > 0) g.abbe = float(20.0 / dispersion);
    if (!Member(vol, "thicknessTexture").is_null())
      Warn(At(vol_path, "thicknessTexture"), "not rendered: the volume is the mesh's");
  } else {
    // Thin-walled transmission: light passes the surface without bending.
    g.model = scene::RenderModel::none;
    if (dispersion > 0)
      Warn(ext_at("KHR_materials_dispersion"),
           "thin-walled glass (no KHR_materials_volume thickness) does not disperse");
  }
  if (transmission < 1)
    Warn(At(ext_at("KHR_materials_transmission"), "transmissionFactor"),
         "rendered as 1 (glass transmits all it does not reflect)");
  if (!Member(ext_of("KHR_materials_transmission"), "transmissionTexture").is_null())
    Warn(At(ext_at("KHR_materials_transmission"), "transmissionTexture"), "not rendered: ignored");
  if (roughness > 0)
    Warn(At(pbr_path, "roughnessFactor"), "rough transmission is rendered as smooth glass");
  if (base[0] < 1 || base[1] < 1 || base[2] < 1 || !Member(pbr, "baseColorTexture").is_null())
    Warn(At(pbr_path, "baseColorFactor"),
         "glass is not tinted by baseColor (KHR_materials_volume's attenuationColor is)");
  if (emits) Warn(At(where, "emissiveFactor"), "glass does not emit: ignored");
  return g;
}

// The texture a material reads, with its sampler and KHR_texture_transform.
scene::MaterialTexture Reader::TextureOf(const MappedMaterial& mm) {
  scene::MaterialTexture mt;
  const json& info = mm.texture_info;
  const Path& where = mm.texture_path;
  const std::size_t t = std::size_t(mm.texture);
  const Path tpath = Root("textures", t);
  const json& tj = Array("textures")[t];
  if (Unsigned(info, "texCoord", 0, where) != 0)
    Warn(At(where, "texCoord"), "only TEXCOORD_0 is read: it is used instead");
  const json& tt = Member(Member(info, "extensions"), "KHR_texture_transform");
  const Path tt_path = At(At(where, "extensions"), "KHR_texture_transform");
  if (!tj.contains("source"))
    Fail(tpath, "no \"source\" image (an image format lensmap reads: PNG, JPEG, ...)");
  const auto image = std::size_t(Index(tj, "source", tpath, Count("images"), "image"));
  mt.texture = ImageOf(image);
  if (tj.contains("sampler")) {
    const auto s = std::size_t(Index(tj, "sampler", tpath, Count("samplers"), "sampler"));
    const json& sj = Array("samplers")[s];
    auto wrap = [&](const char* key) {
      const auto mode = Unsigned(sj, key, 10497, Root("samplers", s));
      if (mode == 33071) return scene::TextureWrap::clamp;
      if (mode == 33648) return scene::TextureWrap::mirror;
      if (mode != 10497) Fail(At(Root("samplers", s), key), "expected 10497, 33071 or 33648");
      return scene::TextureWrap::repeat;
    };
    mt.sampler.wrap_u = wrap("wrapS");
    mt.sampler.wrap_v = wrap("wrapT");
    if (Member(sj, "magFilter") == json(9728)) mt.sampler.filter = scene::TextureFilter::nearest;
  }
  if (tt.is_object()) {
    // glTF's uv has v down; lensmap's v up (v = 1 - t): uv' = uv * s + o becomes
    // v' = v * s_t + (1 - s_t - o_t).
    const auto offset = Numbers(tt, "offset", {0, 0}, tt_path, -1e30, 1e30);
    const auto scale = Numbers(tt, "scale", {1, 1}, tt_path, -1e30, 1e30);
    if (scale[0] == 0 || scale[1] == 0)
      Fail(At(tt_path, "scale"), "scale factors must not be zero");
    if (Number(tt, "rotation", 0, tt_path, -1e30, 1e30) != 0)
      Warn(At(tt_path, "rotation"), "not rendered: the texture is not rotated");
    if (!Member(tt, "texCoord").is_null() && Member(tt, "texCoord") != json(0))
      Warn(At(tt_path, "texCoord"), "only TEXCOORD_0 is read: it is used instead");
    mt.sampler.scale = {scale[0], scale[1]};
    mt.sampler.offset = {offset[0], 1 - scale[1] - offset[1]};
  }
  return mt;
}

std::shared_ptr<const scene::Texture> Reader::ImageOf(std::size_t i) {
  if (auto it = images_.find(i); it != images_.end()) return it->second;
  const Path where = Root("images", i);
  const tinygltf::Image& img = model_->images[i];
  const std::string name = path_.string() + ": " + JsonPathString(where);
  Expected<io::Image> read = Error{""};
  const std::vector<unsigned char>& own = image_bytes_[i];
  const std::vector<unsigned char>& bytes = own.empty() ? img.image : own;
  if (!bytes.empty()) {
    std::string ext;
    if (img.mimeType == "image/png" ||
        (bytes.size() > 4 && bytes[0] == 0x89 && bytes[1] == 'P' && bytes[2] == 'N'))
      ext = ".png";
    else if (img.mimeType == "image/jpeg" ||
             (bytes.size() > 2 && bytes[0] == 0xFF && bytes[1] == 0xD8))
      ext = ".jpg";
    else
      Fail(where, "unsupported image type \"" + img.mimeType + "\" (PNG or JPEG)");
    read = io::ReadImageMemory(name, ext, bytes.data(), bytes.size(), scene::Texture::kMaxSide,
                               builder::kMaxImageTexels);
  } else {
    const fs::path file = path_.parent_path() / DecodeUriPath(img.uri, At(where, "uri"));
    if (Status st = CheckInputFile(file, "image file"); !st)
      Fail(At(where, "uri"), st.error().message);
    if (Status st = builder::CheckImageSize(file.string(), "texture", scene::Texture::kMaxSide);
        !st)
      Fail(At(where, "uri"), st.error().message);
    read = io::ReadImage(file.string());
    asset_.inputs.push_back(file);
  }
  if (!read) Fail(where, read.error().message);
  auto tex = scene::Texture::Make(read->width, read->height, read->channels, read->pixels,
                                  read->alpha_channel);
  if (!tex) Fail(where, tex.error().message);
  images_[i] = *tex;
  return *tex;
}

}  // namespace lensmap::gltf::detail
