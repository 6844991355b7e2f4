// lensmap trace — the optics on raw rays: JSON Lines in, JSON Lines out.
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common.h"
#include "core/files.h"
#include "core/json_locate.h"
#include "core/json_read.h"
#include "core/text.h"
#include "optics/optics.h"

namespace lensmap::cli {
namespace {

using nlohmann::json;
using optics::Model;

struct TraceOptions {
  std::vector<double> lens;  // rho1, rho2, d, nu
  std::string lens_file;
  std::string model = "exact";
  std::string precision = "double";
  std::string rays = "-";
  std::string axis;    // X,Y,Z
  std::string vertex;  // X,Y,Z
  double outside_index = 1.0;
};

struct LensSpec {
  double rho1 = 0, rho2 = 0, d = 0, nu = 1.5;
  std::vector<double> axis, vertex;
  // Where the lens came from, for messages: "--lens", or the lens file, its text and path.
  std::string file, text;
  std::vector<JsonStep> path;
  std::string axis_source = "--axis";  // or the lens file's place of lens.axis
};

// A JSON Lines line is at most this long (a pipe has no size to check beforehand).
constexpr std::size_t kMaxRayLineBytes = std::size_t(1) << 20;

// Where a lens parameter came from, for messages: "--lens RHO1,RHO2,D,NU", or the lens file's
// field, "lens.json:1:40: lens.nu".
std::string LensPlace(const LensSpec& spec, const char* key) {
  if (spec.file.empty()) return "--lens RHO1,RHO2,D,NU";
  std::vector<JsonStep> where = spec.path;
  where.emplace_back(std::string(key));
  std::ostringstream s;
  s << spec.file;
  if (const auto pos = LocateJsonValue(spec.text, where))
    s << ':' << pos->line << ':' << pos->column;
  s << ": " << JsonPathString(where);
  return s.str();
}
std::string LensError(const LensSpec& spec, const char* key, const std::string& message) {
  return LensPlace(spec, key) + ": " + message;
}

std::string Number(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

bool FiniteAll(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// Reads the lens from a `lensmap fit` summary ({"lens": {...}}) or a bare lens object.
bool ReadLensFile(const std::string& path, LensSpec& spec, std::string& error) {
  Expected<json> read = ReadJsonFile(path, "lens file", &spec.text);
  if (!read) {
    error = read.error().message;
    return false;
  }
  const json& j = *read;
  spec.file = path;
  if (j.is_object() && j.contains("lens")) spec.path = {std::string("lens")};
  const json* lens = j.is_object() && j.contains("lens") ? &j["lens"] : &j;
  auto num = [&](const char* key, double& out) {
    if (!lens->contains(key) || !(*lens)[key].is_number()) {
      error = LensError(spec, key, "expected a number");
      return false;
    }
    out = (*lens)[key].get<double>();
    return true;
  };
  if (!lens->is_object() || !num("rho1", spec.rho1) || !num("rho2", spec.rho2) ||
      !num("d", spec.d) || !num("nu", spec.nu)) {
    if (error.empty()) error = path + ": expected a lens object {rho1, rho2, d, nu}";
    return false;
  }
  for (const char* key : {"axis", "vertex"}) {
    if (!lens->contains(key)) continue;
    const json& a = (*lens)[key];
    std::vector<double>& dst = std::string(key) == "axis" ? spec.axis : spec.vertex;
    if (!a.is_array() || a.size() != 3) {
      error = LensError(spec, key, "expected an array of 3 numbers");
      return false;
    }
    for (const json& x : a) {
      if (!x.is_number()) {
        error = LensError(spec, key, "expected an array of 3 numbers");
        return false;
      }
      dst.push_back(x.get<double>());
    }
  }
  if (!spec.axis.empty()) spec.axis_source = LensPlace(spec, "axis");
  return true;
}

// Reads one numeric 3-vector field of a ray line; an empty string when fine.
std::string ReadVec3(const json& j, const char* key, double out[3]) {
  if (!j.contains(key)) return std::string("missing \"") + key + "\"";
  const json& a = j[key];
  if (!a.is_array() || a.size() != 3) return std::string("\"") + key + "\": expected [x, y, z]";
  for (int i = 0; i < 3; ++i) {
    if (!a[i].is_number()) return std::string("\"") + key + "\": expected numbers";
    out[i] = a[i].get<double>();
    if (!std::isfinite(out[i])) return std::string("\"") + key + "\": non-finite number";
  }
  return {};
}

nlohmann::ordered_json VecJson(double x, double y, double z) {
  return nlohmann::ordered_json::array({x, y, z});
}

template <class T>
int RunTrace(const TraceOptions& opt, const LensSpec& spec, Model model, std::istream& in,
             const std::string& source) {
  const optics::Lens<T> lens{T(spec.rho1), T(spec.rho2), T(spec.d), T(spec.nu),
                             T(opt.outside_index)};
  std::optional<optics::LensFrame<T>> frame;
  if (!spec.axis.empty()) {
    const std::vector<double>& vx = spec.vertex;
    frame = optics::LensFrame<T>::Make(
        optics::Vec3<T>(T(spec.axis[0]), T(spec.axis[1]), T(spec.axis[2])),
        vx.empty() ? optics::Vec3<T>(0) : optics::Vec3<T>(T(vx[0]), T(vx[1]), T(vx[2])));
    if (!frame)
      return (spec.axis_source == "--axis" ? FailUsage : Fail)(
          "trace", spec.axis_source + ": the optical axis must be a non-zero vector");
  }
  std::string line;
  long line_no = 0;
  for (;;) {
    const LineRead read = ReadBoundedLine(in, line, kMaxRayLineBytes);
    if (read == LineRead::end) break;
    ++line_no;
    const std::string where = source + ":" + std::to_string(line_no) + ": ";
    if (read == LineRead::too_long)
      return Fail("trace", where + "the line is longer than " + ByteSizeText(kMaxRayLineBytes) +
                               " (the limit)");
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank line
    Expected<json> parsed = ParseJson(line, source, line_no);
    if (!parsed) return Fail("trace", parsed.error().message);
    const json& j = *parsed;
    if (!j.is_object()) return Fail("trace", where + "expected an object {origin, direction}");
    for (const auto& [key, value] : j.items()) {
      if (key != "origin" && key != "direction" && key != "id")
        return Fail("trace", where + "unknown field \"" + key +
                                 "\" (expected origin, direction and optionally id)");
    }
    double o[3], d[3];
    if (std::string e = ReadVec3(j, "origin", o); !e.empty()) return Fail("trace", where + e);
    if (std::string e = ReadVec3(j, "direction", d); !e.empty()) return Fail("trace", where + e);
    if (d[0] == 0 && d[1] == 0 && d[2] == 0)
      return Fail("trace", where + "\"direction\": must not be the zero vector");

    const optics::Ray<T> ray{optics::Vec3<T>(T(o[0]), T(o[1]), T(o[2])),
                             optics::Vec3<T>(T(d[0]), T(d[1]), T(d[2]))};
    const optics::Traced<T> t =
        frame ? optics::TraceWorld(lens, model, *frame, ray) : optics::Trace(lens, model, ray);
    nlohmann::ordered_json out;
    if (j.contains("id")) out["id"] = j.at("id");
    out["origin"] = VecJson(double(t.origin.x), double(t.origin.y), double(t.origin.z));
    out["direction"] = VecJson(double(t.direction.x), double(t.direction.y), double(t.direction.z));
    out["status"] = std::string(optics::ToString(t.status));
    std::cout << out.dump() << '\n';
  }
  std::cout.flush();
  return kExitOk;
}

}  // namespace

Runner SetupTrace(CLI::App& sub) {
  auto opt = std::make_shared<TraceOptions>();
  sub.add_option("--lens", opt->lens, "The lens: RHO1,RHO2,D,NU (curvatures 1/length, signed)")
      ->delimiter(',')
      ->expected(4);
  sub.add_option("--lens-file", opt->lens_file,
                 "Read the lens from JSON (a `lensmap fit` summary or {rho1,rho2,d,nu})");
  sub.add_option("--model", opt->model, "Refraction model")
      ->check(CLI::IsMember(CliModelNames(false)))
      ->capture_default_str();
  sub.add_option("--precision", opt->precision, "Scalar type of the computation")
      ->check(CLI::IsMember({"float", "double"}))
      ->capture_default_str();
  sub.add_option("--rays", opt->rays, "JSON Lines file of rays ('-' = standard input)")
      ->capture_default_str();
  sub.add_option("--axis", opt->axis, "World-frame input: the optical axis X,Y,Z")
      ->type_name("X,Y,Z")
      ->check(Vec3Check());
  sub.add_option("--vertex", opt->vertex, "World-frame input: the first vertex X,Y,Z")
      ->type_name("X,Y,Z")
      ->check(Vec3Check());
  sub.add_option("--outside-index", opt->outside_index,
                 "Index of the medium around the lens (1 = air)")
      ->capture_default_str();
  sub.footer(
      "Rays: one JSON object per line, {\"origin\":[x,y,z],\"direction\":[dx,dy,dz]} in the lens\n"
      "frame (optical axis +z, first vertex at the origin, light toward +z), or in world space\n"
      "with --axis/--vertex. Output: one line per ray, "
      "{\"origin\":..,\"direction\":..,\"status\":..},\n"
      "origin on the second vertex plane z = d, direction unit length.");

  return [opt]() -> int {
    LensSpec spec;
    if (!opt->lens_file.empty()) {
      if (!opt->lens.empty())
        return FailUsage("trace", "give either --lens or --lens-file, not both");
      std::string error;
      if (!ReadLensFile(opt->lens_file, spec, error)) return Fail("trace", error);
    } else if (opt->lens.size() == 4) {
      spec.rho1 = opt->lens[0];
      spec.rho2 = opt->lens[1];
      spec.d = opt->lens[2];
      spec.nu = opt->lens[3];
    } else {
      return FailUsage("trace", "--lens RHO1,RHO2,D,NU or --lens-file FILE is required");
    }
    auto vec = [](const std::string& text) {
      const glm::dvec3 v = *ParseVec3(text);
      return std::vector<double>{v.x, v.y, v.z};
    };
    if (!opt->axis.empty()) {
      spec.axis = vec(opt->axis);
      spec.axis_source = "--axis";
    }
    if (!opt->vertex.empty()) spec.vertex = vec(opt->vertex);
    if (!spec.vertex.empty() && spec.axis.empty())
      return FailUsage("trace", "--vertex needs --axis (world-frame rays)");
    // (Numbers from a lens file are finite: JSON has no others.)
    if (!FiniteAll({spec.rho1, spec.rho2, spec.d, spec.nu}))
      return FailUsage("trace",
                       "--lens RHO1,RHO2,D,NU: the lens parameters must be finite numbers");
    // (A bad lens of --lens is a bad command line, of --lens-file bad input.)
    const auto fail_lens = spec.file.empty() ? FailUsage : Fail;
    if (!(spec.nu > 0))
      return fail_lens(
          "trace", LensError(spec, "nu", "the lens index NU must be > 0, got " + Number(spec.nu)));
    if (!(spec.d >= 0))
      return fail_lens("trace",
                       LensError(spec, "d", "the thickness D must be >= 0, got " + Number(spec.d)));
    if (!(opt->outside_index > 0) || !std::isfinite(opt->outside_index))
      return FailUsage("trace", "--outside-index: must be a finite number > 0, got " +
                                    Number(opt->outside_index));
    const Model model = *optics::ModelFromString(opt->model);

    std::ifstream file;
    std::istream* in = &std::cin;
    std::string source = "<stdin>";
    if (opt->rays != "-") {
      // A pipe is a fine source of rays (its lines are bounded); devices and folders are not.
      if (Status st = CheckInputFile(opt->rays, "rays file", InputKind::file_or_pipe); !st)
        return Fail("trace", "--rays: " + st.error().message);
      file.open(opt->rays);
      if (!file) return Fail("trace", "--rays: " + Quote(opt->rays) + ": cannot be opened");
      in = &file;
      source = opt->rays;
    }
    std::ios::sync_with_stdio(false);
    return opt->precision == "float" ? RunTrace<float>(*opt, spec, model, *in, source)
                                     : RunTrace<double>(*opt, spec, model, *in, source);
  };
}

}  // namespace lensmap::cli
