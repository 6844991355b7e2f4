// lensmap cubemap — convert, mirror and rotate environment maps (see cubemap.h).
#include "cubemap.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common.h"
#include "envmap/layout.h"
#include "envmap/transform.h"

namespace lensmap::cli {
namespace {

namespace fs = std::filesystem;
using envmap::Layout;

constexpr const char* kCommand = "cubemap";

// Parses "X,Y,Z:DEGREES".
std::optional<CubemapOp> ParseRotate(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) return std::nullopt;
  std::optional<glm::dvec3> axis = parse_vec3(text.substr(0, colon));
  const std::string deg = text.substr(colon + 1);
  char* stop = nullptr;
  const double degrees = std::strtod(deg.c_str(), &stop);
  if (!axis || deg.empty() || stop != deg.c_str() + deg.size() || !std::isfinite(degrees)) {
    return std::nullopt;
  }
  CubemapOp op;
  op.kind = CubemapOp::Kind::rotate;
  op.axis = *axis;
  op.degrees = degrees;
  op.text = "--rotate " + text;
  return op;
}

// The files a path stands for (six for a {face} pattern).
std::vector<std::string> FilesOf(const std::string& path) {
  if (!envmap::HasFacePattern(path)) return {path};
  std::vector<std::string> files;
  for (int f = 0; f < 6; ++f) files.push_back(envmap::FacePath(path, f));
  return files;
}

std::string Normalised(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  return ec ? path : p.lexically_normal().string();
}

// The input file the output would overwrite, or "".
std::string OverwrittenInput(const std::string& input, const std::string& output) {
  std::set<std::string> inputs;
  for (const std::string& f : FilesOf(input)) inputs.insert(Normalised(f));
  for (const std::string& f : FilesOf(output)) {
    if (inputs.count(Normalised(f))) return f;
  }
  return {};
}

// Rows of M as JSON: matrix[i][j] = M_ij (glm is column-major: M[j][i]).
nlohmann::json MatrixJson(const glm::dmat3& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < 3; ++j) row.push_back(m[j][i] == 0.0 ? 0.0 : m[j][i]);  // no -0
    rows.push_back(row);
  }
  return rows;
}

bool IsIdentity(const glm::dmat3& m) { return m == glm::dmat3(1.0); }

}  // namespace

int run_cubemap(const CubemapOptions& opt) {
  const auto start = std::chrono::steady_clock::now();

  // Options that need no file.
  std::optional<Layout> in_layout, out_layout;
  if (!opt.in_layout.empty()) {
    Expected<Layout> l = envmap::ParseLayout(opt.in_layout);
    if (!l) return fail(kCommand, "--in-layout: " + l.error().message);
    in_layout = *l;
  }
  if (!opt.out_layout.empty()) {
    Expected<Layout> l = envmap::ParseLayout(opt.out_layout);
    if (!l) return fail(kCommand, "--out-layout: " + l.error().message);
    out_layout = *l;
  }
  Expected<envmap::Filter> filter = envmap::ParseFilter(opt.filter);
  if (!filter) return fail(kCommand, "--filter: " + filter.error().message);
  Expected<envmap::LatLongConvention> convention =
      envmap::ParseLatLongConvention(opt.latlong_convention);
  if (!convention) return fail(kCommand, "--latlong-convention: " + convention.error().message);

  // The lookup matrix: M = M_1 M_2 ... M_k.
  glm::dmat3 m(1.0);
  for (const CubemapOp& op : opt.ops) {
    Expected<glm::dmat3> mi = op.kind == CubemapOp::Kind::rotate
                                  ? envmap::RotationMatrix(op.axis, op.degrees)
                                  : envmap::MirrorMatrix(op.axis);
    if (!mi) return fail(kCommand, op.text + ": " + mi.error().message);
    m = m * (op.kind == CubemapOp::Kind::rotate ? glm::transpose(*mi) : *mi);
  }

  // Output layout and path checks, before any work.
  const bool out_pattern = envmap::HasFacePattern(opt.output);
  if (out_layout && (*out_layout == Layout::faces) != out_pattern) {
    return fail(kCommand, "-o '" + opt.output + "': " +
                              (out_pattern ? "a path with {face} is for --out-layout faces, not " +
                                                 std::string(envmap::ToString(*out_layout))
                                           : std::string("--out-layout faces needs an output "
                                                         "path holding {face}, e.g. "
                                                         "env_{face}.exr")));
  }
  if (std::string same = OverwrittenInput(opt.input, opt.output); !same.empty()) {
    return fail(kCommand, "-o '" + opt.output + "' would overwrite the input file '" + same +
                              "'; choose another output path (lensmap never overwrites its "
                              "input)");
  }

  // Read.
  Expected<envmap::EnvironmentImage> env = envmap::ReadEnvironment(opt.input, in_layout);
  if (!env) return fail(kCommand, env.error().message);
  const bool in_cube = envmap::IsCubeLayout(env->layout);
  Layout out = out_pattern ? Layout::faces : out_layout.value_or(env->layout);
  if (out == Layout::faces && !out_pattern) {
    return fail(kCommand, "-o '" + opt.output +
                              "': the input is six face files; give an output path holding "
                              "{face} or pass --out-layout (" +
                              envmap::LayoutNames() + ")");
  }
  const bool out_cube = envmap::IsCubeLayout(out);

  // Transform.
  envmap::ResampleOptions resample;
  resample.filter = *filter;
  bool exact = false;
  int face_size = 0;
  envmap::CubeMap cube_out;
  envmap::LatLongMap latlong_out;
  if (out_cube) {
    face_size = opt.face_size > 0 ? opt.face_size
                : in_cube         ? env->cube.size
                                  : std::max(1, env->latlong.width / 4);
    Expected<envmap::CubeMap> result =
        in_cube ? envmap::TransformCube(env->cube, m, face_size, resample, &exact)
                : envmap::LatLongToCube(env->latlong, face_size, m, resample, *convention);
    if (!result) return fail(kCommand, "'" + opt.input + "': " + result.error().message);
    cube_out = std::move(*result);
  } else {
    int width = 0, height = 0;
    if (opt.face_size > 0) {
      width = 4 * opt.face_size;
      height = 2 * opt.face_size;
    } else if (in_cube) {
      width = 4 * env->cube.size;
      height = 2 * env->cube.size;
    } else {
      width = env->latlong.width;
      height = env->latlong.height;
    }
    face_size = std::max(1, width / 4);
    if (!in_cube && IsIdentity(m) && width == env->latlong.width &&
        height == env->latlong.height) {
      latlong_out = env->latlong;  // nothing to do: a plain copy
      exact = true;
    } else {
      Expected<envmap::LatLongMap> result =
          in_cube ? envmap::CubeToLatLong(env->cube, width, height, m, resample, *convention)
                  : envmap::ResampleLatLong(env->latlong, m, width, height, resample,
                                            *convention, *convention);
      if (!result) return fail(kCommand, "'" + opt.input + "': " + result.error().message);
      latlong_out = std::move(*result);
    }
  }

  // Write.
  Status written = out_cube ? envmap::WriteCube(opt.output, cube_out, out, env->info)
                            : envmap::WriteLatLong(opt.output, latlong_out, env->info);
  if (!written) return fail(kCommand, written.error().message);

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (opt.json) {
    nlohmann::json j;
    j["exact"] = exact;
    j["matrix"] = MatrixJson(m);
    j["in_layout"] = std::string(envmap::ToString(env->layout));
    j["out_layout"] = std::string(envmap::ToString(out));
    j["face_size"] = face_size;
    j["seconds"] = seconds;
    if (!out_cube) {
      j["width"] = latlong_out.width;
      j["height"] = latlong_out.height;
    }
    std::cout << j.dump() << std::endl;
  } else {
    std::ostringstream line;
    line << "lensmap cubemap: " << opt.input << " (" << envmap::ToString(env->layout) << ") -> "
         << opt.output << " (" << envmap::ToString(out);
    if (out_cube) {
      line << ", faces " << face_size << "x" << face_size;
    } else {
      line << ", " << latlong_out.width << "x" << latlong_out.height;
    }
    line << "), " << (exact ? "exact" : "resampled with " + std::string(envmap::ToString(*filter)))
         << ", " << seconds << " s";
    std::cout << line.str() << std::endl;
  }
  return kExitOk;
}

Runner setup_cubemap(CLI::App& sub) {
  auto opt = std::make_shared<CubemapOptions>();
  sub.footer(
      "Transforms compose in command-line order: env'(r) = env(M_1 M_2 ... M_k r).\n"
      "--rotate moves the content seen at d to R d (M_i = R^T); --mirror and --lens-axis use\n"
      "M_i = I - 2 n n^T. Cube to cube with a cube symmetry and the same face size is exact.\n"
      "Layouts: " +
      envmap::LayoutNames() + ".");
  sub.add_option("INPUT", opt->input, "Input map; a path with {face} is six face files")
      ->required();
  sub.add_option("-o,--output", opt->output,
                 "Output map; a path with {face} writes six face files (px nx py ny pz nz)")
      ->required();
  auto layout_check = [](const std::string& v) {
    Expected<Layout> l = envmap::ParseLayout(v);
    return l ? std::string() : l.error().message;
  };
  sub.add_option("--in-layout", opt->in_layout, "Input layout (default: detected)")
      ->type_name("LAYOUT")
      ->check(CLI::Validator(layout_check, ""));
  sub.add_option("--out-layout", opt->out_layout,
                 "Output layout (default: faces for {face} paths, else the input's)")
      ->type_name("LAYOUT")
      ->check(CLI::Validator(layout_check, ""));

  // The transforms keep their command-line order: their callbacks run as they are parsed.
  auto add_axis_op = [&sub, opt](const char* name, CubemapOp::Kind kind, const char* help) {
    std::string flag = name;
    sub.add_option_function<std::string>(
           name,
           [opt, kind, flag](const std::string& v) {
             CubemapOp op;
             op.kind = kind;
             op.axis = *parse_vec3(v);
             op.text = flag + " " + v;
             opt->ops.push_back(op);
           },
           help)
        ->type_name("X,Y,Z")
        ->check(vec3_check())
        ->trigger_on_parse()
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  };
  add_axis_op("--mirror", CubemapOp::Kind::mirror,
              "Mirror in the plane normal to X,Y,Z: env'(r) = env(M_n r), M_n = I - 2 n n^T");
  sub.add_option_function<std::string>(
         "--rotate", [opt](const std::string& v) { opt->ops.push_back(*ParseRotate(v)); },
         "Rotate the content by DEGREES about X,Y,Z (right-handed)")
      ->type_name("X,Y,Z:DEGREES")
      ->check(CLI::Validator(
          [](const std::string& v) {
            return ParseRotate(v) ? std::string()
                                  : "expected X,Y,Z:DEGREES (e.g. 0,1,0:90), got '" + v + "'";
          },
          ""))
      ->trigger_on_parse()
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  add_axis_op("--lens-axis", CubemapOp::Kind::lens_axis,
              "Procedure 11 preprocessing for a lens with optical axis X,Y,Z (= --mirror X,Y,Z)");

  sub.add_option("--face-size", opt->face_size,
                 "Cube face size N (lat-long output: 4N x 2N); default from the input")
      ->type_name("N")
      ->check(CLI::Range(1, 32768).description(""));
  sub.add_option("--filter", opt->filter,
                 "Resampling filter: bilinear, catmull-rom, bspline, lanczos3")
      ->type_name("NAME")
      ->check(CLI::Validator(
          [](const std::string& v) {
            Expected<envmap::Filter> f = envmap::ParseFilter(v);
            return f ? std::string() : f.error().message;
          },
          ""))
      ->capture_default_str();
  sub.add_option("--latlong-convention", opt->latlong_convention,
                 "Convention of lat-long maps read and written: exr, cmft, oiio-zup, blender")
      ->type_name("NAME")
      ->check(CLI::Validator(
          [](const std::string& v) {
            Expected<envmap::LatLongConvention> c = envmap::ParseLatLongConvention(v);
            return c ? std::string() : c.error().message;
          },
          ""))
      ->capture_default_str();
  sub.add_flag("--json", opt->json, "Print a JSON summary on stdout");
  return [opt] { return run_cubemap(*opt); };
}

}  // namespace lensmap::cli
