// lensmap cubemap — convert, mirror and rotate environment maps (see cubemap.h).
#include "cubemap.h"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common.h"
#include "core/text.h"
#include "envmap/layout.h"
#include "envmap/transform.h"
#include "io/output.h"

namespace lensmap::cli {
namespace {

namespace fs = std::filesystem;
using envmap::Layout;

constexpr const char* kCommand = "cubemap";

// Parses "X,Y,Z:DEGREES".
std::optional<CubemapOp> ParseRotate(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) return std::nullopt;
  std::optional<glm::dvec3> axis = ParseVec3(text.substr(0, colon));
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
  files.reserve(6);
  for (int f = 0; f < 6; ++f) files.push_back(envmap::FacePath(path, f));
  return files;
}

std::vector<fs::path> PathsOf(const std::string& path) {
  std::vector<fs::path> out;
  for (const std::string& f : FilesOf(path)) out.emplace_back(f);
  return out;
}

// Peak memory, in bytes, estimated from the float values held (4 bytes each; measured on
// OpenEXR files with OIIO 2.4: 1.2x to 1.7x the peak resident size). Reading holds
// the decoded image, the map made from it and the reader's buffer (2 x the input); converting
// and writing hold the input map, the output map, the image packed from it (a cross has empty
// cells), the copy the writer cleans or encodes and the writer's own buffer (2.5 x the image).
constexpr double kBytesPerValue = 4.0;
double ReadBytes(double input_values) {
  return kBytesPerValue * 2.0 * input_values;
}
double ConvertBytes(double input_values, double map_values, double image_values) {
  return kBytesPerValue * (input_values + map_values + 2.5 * image_values);
}

// The refusal when `bytes` exceed the budget, or "".
std::string OverBudget(double bytes, std::uint64_t budget, const std::string& what) {
  if (budget == 0 || bytes <= static_cast<double>(budget)) return {};  // 0: no limit
  return what + " needs about " + ByteSizeText(std::uint64_t(bytes)) +
         " of memory (an estimate), more than the budget of " + ByteSizeText(budget) +
         "; raise it with --memory-limit SIZE or LENSMAP_MEMORY_LIMIT (e.g. 16G)";
}

// Replaces NaN by 0 and +-Inf by +-FLT_MAX (the writer then fits them to the output's pixel
// type); returns how many.
long long CleanNonFinite(std::vector<float>& values) {
  long long n = 0;
  for (float& v : values) {
    if (std::isfinite(v)) continue;
    v = std::isnan(v) ? 0.0f
        : v > 0       ? std::numeric_limits<float>::max()
                      : std::numeric_limits<float>::lowest();
    ++n;
  }
  return n;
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

bool IsIdentity(const glm::dmat3& m) {
  return m == glm::dmat3(1.0);
}

// What the command line asks for, checked before any file is read.
struct Request {
  std::optional<Layout> in_layout, out_layout;
  envmap::Filter filter = envmap::Filter::bilinear;
  envmap::LatLongConvention convention = envmap::LatLongConvention::exr;
  glm::dmat3 m{1.0};         // the lookup matrix
  bool out_pattern = false;  // the output path holds {face}
  std::uint64_t budget = 0;  // bytes
};

// The options that need no file, the lookup matrix, and the output layout and path checks.
// Returns the exit code, 0 when done.
int ParseRequest(const CubemapOptions& opt, Request& r) {
  // Options that need no file.
  if (!opt.in_layout.empty()) {
    Expected<Layout> l = envmap::ParseLayout(opt.in_layout);
    if (!l) return FailUsage(kCommand, "--in-layout: " + l.error().message);
    r.in_layout = *l;
  }
  if (!opt.out_layout.empty()) {
    Expected<Layout> l = envmap::ParseLayout(opt.out_layout);
    if (!l) return FailUsage(kCommand, "--out-layout: " + l.error().message);
    r.out_layout = *l;
  }
  Expected<envmap::Filter> filter = envmap::ParseFilter(opt.filter);
  if (!filter) return FailUsage(kCommand, "--filter: " + filter.error().message);
  r.filter = *filter;
  Expected<envmap::LatLongConvention> convention =
      envmap::ParseLatLongConvention(opt.latlong_convention);
  if (!convention)
    return FailUsage(kCommand, "--latlong-convention: " + convention.error().message);
  r.convention = *convention;

  // The lookup matrix: M = M_1 M_2 ... M_k.
  glm::dmat3& m = r.m;
  for (const CubemapOp& op : opt.ops) {
    Expected<glm::dmat3> mi = op.kind == CubemapOp::Kind::rotate
                                  ? envmap::RotationMatrix(op.axis, op.degrees)
                                  : envmap::MirrorMatrix(op.axis);
    if (!mi) return FailUsage(kCommand, op.text + ": " + mi.error().message);
    m = m * (op.kind == CubemapOp::Kind::rotate ? glm::transpose(*mi) : *mi);
  }

  // Output layout and path checks, before any work.
  const std::optional<Layout>& out_layout = r.out_layout;
  const bool out_pattern = r.out_pattern = envmap::HasFacePattern(opt.output);
  if (out_layout && (*out_layout == Layout::faces) != out_pattern) {
    return FailUsage(kCommand,
                     "-o '" + opt.output + "': " +
                         (out_pattern ? "a path with {face} is for --out-layout faces, not " +
                                            std::string(envmap::ToString(*out_layout))
                                      : std::string("--out-layout faces needs an output "
                                                    "path holding {face}, e.g. "
                                                    "env_{face}.exr")));
  }
  if (Status st = io::CheckOutputs(PathsOf(opt.output), PathsOf(opt.input)); !st)
    return Fail(kCommand, st.error().message);
  if (std::string error; !MemoryLimit(opt.memory_limit, r.budget, &error)) {
    Fail(kCommand, error);
    return kExitUsage;
  }
  return kExitOk;
}

// The input, read within the budget (the size from the header first), its NaN and Inf
// cleaned (counted in `cleaned`); `input_values` its values. Returns the exit code, 0 when
// done.
int ReadInput(const CubemapOptions& opt, const Request& r, envmap::EnvironmentImage& image,
              long long& cleaned, double& input_values) {
  input_values = 0;
  for (const fs::path& f : PathsOf(opt.input)) {
    Expected<io::ImageSize> size = io::ProbeImage(f.string());
    if (!size) break;  // ReadEnvironment reports it
    input_values += double(size->width) * size->height * size->channels;
  }
  if (std::string over =
          OverBudget(ReadBytes(input_values), r.budget, "reading '" + opt.input + "'");
      !over.empty())
    return Fail(kCommand, over);
  Expected<envmap::EnvironmentImage> env = envmap::ReadEnvironment(opt.input, r.in_layout);
  if (!env) return Fail(kCommand, env.error().message);
  // Never a NaN or Inf in an output: cleaned in the input, before any filter spreads them.
  cleaned = 0;
  if (envmap::IsCubeLayout(env->layout)) {
    for (auto& face : env->cube.faces) cleaned += CleanNonFinite(face);
  } else {
    cleaned += CleanNonFinite(env->latlong.pixels);
  }
  image = std::move(*env);
  return kExitOk;
}

// The output's layout and size.
struct OutputShape {
  Layout out = Layout::faces;
  bool out_cube = false;
  int channels = 0, face_size = 0, width = 0, height = 0;
};

// The output's layout and size, and the memory for it, before it is allocated. Returns the
// exit code, 0 when done.
int PlanOutput(const CubemapOptions& opt, const Request& r, const envmap::EnvironmentImage& env,
               double input_values, OutputShape& shape) {
  const bool in_cube = envmap::IsCubeLayout(env.layout);
  Layout& out = shape.out;
  out = r.out_pattern ? Layout::faces : r.out_layout.value_or(env.layout);
  if (out == Layout::faces && !r.out_pattern) {
    return Fail(kCommand, "-o '" + opt.output +
                              "': the input is six face files; give an output path holding "
                              "{face} or pass --out-layout (" +
                              envmap::LayoutNames() + ")");
  }
  const bool out_cube = shape.out_cube = envmap::IsCubeLayout(out);

  // The output's size, and the memory for it, before it is allocated.
  const int channels = shape.channels = in_cube ? env.cube.channels : env.latlong.channels;
  int &face_size = shape.face_size, &width = shape.width, &height = shape.height;
  if (out_cube) {
    face_size = opt.face_size > 0 ? opt.face_size
                : in_cube         ? env.cube.size
                                  : std::max(1, env.latlong.width / 4);
  } else if (opt.face_size > 0) {
    width = 4 * opt.face_size;
    height = 2 * opt.face_size;
  } else if (in_cube) {
    width = 4 * env.cube.size;
    height = 2 * env.cube.size;
  } else {
    width = env.latlong.width;
    height = env.latlong.height;
  }
  const double output_values =
      (out_cube ? 6.0 * face_size * face_size : double(width) * height) * channels;
  double image_values = output_values;
  if (Expected<envmap::LayoutGrid> grid = envmap::GridOf(out); grid)
    image_values = double(grid->cols) * grid->rows * face_size * face_size * channels;
  std::ostringstream what;
  what << "the output (" << envmap::ToString(out) << ", ";
  if (out_cube)
    what << "six " << face_size << "x" << face_size << " faces";
  else
    what << width << "x" << height;
  what << ", " << channels << " channels)";
  if (std::string over =
          OverBudget(ConvertBytes(input_values, output_values, image_values), r.budget, what.str());
      !over.empty())
    return Fail(kCommand, over + ", or choose a smaller --face-size");
  return kExitOk;
}

// The transformed map: cube_out or latlong_out by the shape (a latlong's face_size set from
// its width); `exact` when no resampling was needed. Returns the exit code, 0 when done.
int Transform(const CubemapOptions& opt, const Request& r, const envmap::EnvironmentImage& env,
              OutputShape& shape, envmap::CubeMap& cube_out, envmap::LatLongMap& latlong_out,
              bool& exact, long long& negative_clamped) {
  const bool in_cube = envmap::IsCubeLayout(env.layout);
  const glm::dmat3& m = r.m;
  const int width = shape.width, height = shape.height;
  envmap::ResampleOptions resample;
  resample.filter = r.filter;
  resample.negative_clamped = &negative_clamped;
  negative_clamped = 0;
  exact = false;
  if (shape.out_cube) {
    Expected<envmap::CubeMap> result =
        in_cube ? envmap::TransformCube(env.cube, m, shape.face_size, resample, &exact)
                : envmap::LatLongToCube(env.latlong, shape.face_size, m, resample, r.convention);
    if (!result) return Fail(kCommand, "'" + opt.input + "': " + result.error().message);
    cube_out = std::move(*result);
  } else {
    shape.face_size = std::max(1, width / 4);
    if (!in_cube && IsIdentity(m) && width == env.latlong.width && height == env.latlong.height) {
      latlong_out = env.latlong;  // nothing to do: a plain copy
      exact = true;
    } else {
      Expected<envmap::LatLongMap> result =
          in_cube ? envmap::CubeToLatLong(env.cube, width, height, m, resample, r.convention)
                  : envmap::ResampleLatLong(env.latlong, m, width, height, resample, r.convention,
                                            r.convention);
      if (!result) return Fail(kCommand, "'" + opt.input + "': " + result.error().message);
      latlong_out = std::move(*result);
    }
  }
  return kExitOk;
}

}  // namespace

int RunCubemap(const CubemapOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  Request r;
  if (const int code = ParseRequest(opt, r); code != kExitOk) return code;
  const glm::dmat3& m = r.m;

  envmap::EnvironmentImage env;
  long long cleaned = 0;
  double input_values = 0;
  if (const int code = ReadInput(opt, r, env, cleaned, input_values); code != kExitOk) return code;
  OutputShape shape;
  if (const int code = PlanOutput(opt, r, env, input_values, shape); code != kExitOk) return code;
  const Layout out = shape.out;
  const bool out_cube = shape.out_cube;

  // Transform.
  bool exact = false;
  long long negative_clamped = 0;  // ringing of a negative-lobed filter below 0, set to 0
  envmap::CubeMap cube_out;
  envmap::LatLongMap latlong_out;
  if (const int code =
          Transform(opt, r, env, shape, cube_out, latlong_out, exact, negative_clamped);
      code != kExitOk)
    return code;
  const int face_size = shape.face_size;

  // Write.
  io::WriteCounts counts;
  io::WriteOptions wo;
  wo.counts = &counts;
  wo.format = env.info.source_format.empty() ? "openexr" : env.info.source_format;
  Status written = out_cube ? envmap::WriteCube(opt.output, cube_out, out, env.info, wo)
                            : envmap::WriteLatLong(opt.output, latlong_out, env.info, wo);
  if (!written) return Fail(kCommand, written.error().message);
  if (cleaned > 0)
    Warn(kCommand, "'" + opt.input + "': " + std::to_string(cleaned) +
                       " NaN/Inf values replaced before resampling (NaN by 0, +-Inf by the "
                       "largest finite value)");
  if (counts.non_finite + counts.out_of_range > 0)
    Warn(kCommand, "'" + opt.output + "': " + DescribeCleaned(counts));

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (opt.json) {
    nlohmann::json j;
    j["exact"] = exact;
    j["matrix"] = MatrixJson(m);
    j["in_layout"] = std::string(envmap::ToString(env.layout));
    j["out_layout"] = std::string(envmap::ToString(out));
    j["face_size"] = face_size;
    j["seconds"] = seconds;
    j["non_finite_cleaned"] = cleaned + counts.non_finite;
    j["out_of_range_clamped"] = counts.out_of_range;
    j["negative_clamped"] = negative_clamped;
    if (!out_cube) {
      j["width"] = latlong_out.width;
      j["height"] = latlong_out.height;
    }
    std::cout << j.dump() << std::endl;
  } else {
    std::ostringstream line;
    line << "lensmap cubemap: " << opt.input << " (" << envmap::ToString(env.layout) << ") -> "
         << opt.output << " (" << envmap::ToString(out);
    if (out_cube) {
      line << ", faces " << face_size << "x" << face_size;
    } else {
      line << ", " << latlong_out.width << "x" << latlong_out.height;
    }
    line << "), " << (exact ? "exact" : "resampled with " + std::string(envmap::ToString(r.filter)))
         << ", " << seconds << " s";
    std::cout << line.str() << std::endl;
  }
  return kExitOk;
}

Runner SetupCubemap(CLI::App& sub) {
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
             op.axis = *ParseVec3(v);
             op.text = flag + " " + v;
             opt->ops.push_back(op);
           },
           help)
        ->type_name("X,Y,Z")
        ->check(Vec3Check())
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
                 "Resampling filter: bilinear, catmull-rom, bspline, lanczos3 (catmull-rom "
                 "and lanczos3 can ring at sharp edges: values below 0 are set to 0 and "
                 "counted; bilinear and bspline cannot ring)")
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
  sub.add_option("--memory-limit", opt->memory_limit,
                 "Memory budget, e.g. 512M or 16G (default: LENSMAP_MEMORY_LIMIT, else 8G)")
      ->type_name("SIZE")
      ->check(CLI::Validator(
          [](const std::string& v) {
            return ParseByteSize(v) ? std::string()
                                    : "expected a size such as 512M, 16G or 8589934592 (0: no "
                                      "limit), got '" +
                                          v + "'";
          },
          ""));
  sub.add_flag("--json", opt->json, "Print a JSON summary on stdout");
  return [opt] { return RunCubemap(*opt); };
}

}  // namespace lensmap::cli
