// CLI tests of `lensmap fit`, on real mesh files written into a temporary folder.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "mesh/mesh_io.h"
#include "mesh/primitives.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

using nlohmann::json;
using test::RunLensmap;
using test::TempDir;

using test::Q;

// A biconvex lens in the lens frame, fine enough for the fit to recover it within 0.5%.
std::filesystem::path WriteLens(const TempDir& dir, const std::string& name, double rho1 = 0.5,
                                double rho2 = -0.4, double d = 1.0) {
  mesh::LensShape shape;
  shape.rho1 = rho1;
  shape.rho2 = rho2;
  shape.thickness = d;
  shape.diameter = 2.0;
  shape.segments = 96;
  shape.rings = 24;
  const auto path = dir / name;
  EXPECT_TRUE(mesh::WriteMesh(path, *mesh::SphericalLens(shape)).ok());
  return path;
}

TEST(CliFit, JsonSummaryHasEveryField) {
  TempDir dir;
  const auto lens = WriteLens(dir, "lens.ply");
  const auto r = RunLensmap("fit " + Q(lens) + " --json --no-cache --ior 1.7");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["mesh"], lens.string());
  EXPECT_EQ(j["vertices"].get<int>(), 96 * 24 * 2 + 2 + 2 * 96);  // caps and duplicated rim
  EXPECT_GT(j["faces"].get<int>(), 0);
  EXPECT_EQ(j["flagged_vertices"].get<int>(), 0);
  const json& h = j["curvature"]["mean_H"];
  EXPECT_LE(h["min"].get<double>(), h["median"].get<double>());
  EXPECT_LE(h["median"].get<double>(), h["max"].get<double>());
  EXPECT_EQ(j["curvature"]["cached"], false);
  const json& l = j["lens"];
  for (const char* key : {"axis", "vertex", "vertex1", "vertex2"}) {
    ASSERT_TRUE(l[key].is_array()) << key;
    ASSERT_EQ(l[key].size(), 3u) << key;
  }
  EXPECT_EQ(l["vertex"], l["vertex1"]);
  EXPECT_NEAR(l["axis"][2].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(l["vertex2"][2].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(l["rho1"].get<double>(), 0.5, 0.0025);
  EXPECT_NEAR(l["rho2"].get<double>(), -0.4, 0.002);
  EXPECT_NEAR(l["d"].get<double>(), 1.0, 1e-9);
  EXPECT_EQ(l["nu"].get<double>(), 1.7);
  EXPECT_EQ(l["elements"].size(), 1u);
  EXPECT_TRUE(j["seconds"].is_number());
  EXPECT_TRUE(j["warnings"].is_array());
}

TEST(CliFit, OutputFileIsALensFileForTrace) {
  TempDir dir;
  const auto lens = WriteLens(dir, "lens.obj");
  const auto out = dir / "lens.json";
  auto r = RunLensmap("fit " + Q(lens) + " --no-cache --axis 0,0,2 -o " + Q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;  // -o without --json: nothing on stdout
  const json j = json::parse(test::ReadFile(out));
  const json& l = j["lens"];
  const std::string rays = R"({"origin":[0.1,0.2,-1],"direction":[0.02,-0.01,1]})"
                           "\n"
                           R"({"origin":[-0.3,0.1,-2],"direction":[0,0,1]})"
                           "\n";
  const auto via_file = RunLensmap("trace --model exact --lens-file " + Q(out), rays);
  ASSERT_EQ(via_file.exit_code, 0) << via_file.err;
  std::ostringstream args;
  args.precision(17);
  args << "trace --model exact --lens " << l["rho1"].get<double>() << "," << l["rho2"].get<double>()
       << "," << l["d"].get<double>() << "," << l["nu"].get<double>() << " --axis "
       << l["axis"][0].get<double>() << "," << l["axis"][1].get<double>() << ","
       << l["axis"][2].get<double>() << " --vertex " << l["vertex"][0].get<double>() << ","
       << l["vertex"][1].get<double>() << "," << l["vertex"][2].get<double>();
  const auto via_args = RunLensmap(args.str(), rays);
  ASSERT_EQ(via_args.exit_code, 0) << via_args.err;
  EXPECT_EQ(via_file.out, via_args.out);
  std::istringstream lines(via_file.out);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    EXPECT_EQ(json::parse(line)["status"], "ok");
    ++n;
  }
  EXPECT_EQ(n, 2);
}

TEST(CliFit, PerVertexCsvAndPly) {
  TempDir dir;
  const auto sphere = dir / "ball.off";
  ASSERT_TRUE(mesh::WriteMesh(sphere, *mesh::Sphere(2.0, 3)).ok());
  const auto csv = dir / "pv.csv", ply = dir / "pv.ply";
  auto r = RunLensmap("fit " + Q(sphere) + " --no-cache --axis 1,0,0 --per-vertex " + Q(csv));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("642 vertices"), std::string::npos) << r.out;  // the text summary
  std::istringstream in(test::ReadFile(csv));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("x,y,z,nx,ny,nz,k1,k2,H,flag", 0), 0u) << line;
  int rows = 0;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_GE(v.size(), 10u);
    EXPECT_NEAR(v[8], 0.5, 0.5 * 0.065);  // H = 1/r within the coarse mesh's bias
    ++rows;
  }
  EXPECT_EQ(rows, 642);
  r = RunLensmap("fit " + Q(sphere) + " --no-cache --axis 1,0,0 --per-vertex " + Q(ply));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string bytes = test::ReadFile(ply);
  EXPECT_EQ(bytes.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(bytes.find("property double H\n"), std::string::npos);
  EXPECT_NE(bytes.find("property uint flag\n"), std::string::npos);
  auto back = mesh::ReadMesh(ply);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->vertex_count(), 642u);
}

TEST(CliFit, AxisOptions) {
  TempDir dir;
  const auto lens = WriteLens(dir, "lens.stl");
  // Light from the other side: surface 2 first, both signs flip.
  auto r = RunLensmap("fit " + Q(lens) + " --json --no-cache --axis 0,0,-1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json j = json::parse(r.out);
  EXPECT_NEAR(j["lens"]["rho1"].get<double>(), 0.4, 0.002);
  EXPECT_NEAR(j["lens"]["rho2"].get<double>(), -0.5, 0.0025);
  EXPECT_NEAR(j["lens"]["vertex1"][2].get<double>(), 1.0, 1e-6);  // STL: float coordinates
  EXPECT_EQ(j["lens"]["automatic_axis"], false);
  for (const char* bad : {"1,2", "0,0,0", "x,y,z", "1,2,3,4", "nan,0,1"}) {
    r = RunLensmap("fit " + Q(lens) + " --no-cache --axis " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad;  // a bad command line
    EXPECT_NE(r.err.find("lensmap ERROR: fit : --axis"), std::string::npos) << r.err;
  }
  // An axis that misses the object (through the hole of a torus).
  const auto torus = dir / "torus.obj";
  ASSERT_TRUE(mesh::WriteMesh(torus, *mesh::Torus(2.0, 0.5, 48, 16)).ok());
  r = RunLensmap("fit " + Q(torus) + " --no-cache --axis 0,0,1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("misses"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(torus.string()), std::string::npos) << r.err;
  // Across the ring: two lenses, a warning says so.
  r = RunLensmap("fit " + Q(torus) + " --no-cache --json --axis 1,0,0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["lens"]["elements"].size(), 2u);
  EXPECT_NE(j["warnings"].dump().find("system of 2 lenses"), std::string::npos);
}

TEST(CliFit, BadInputFailsWithTheFileNamed) {
  TempDir dir;
  // Missing file.
  auto r = RunLensmap("fit " + Q(dir / "nope.obj"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("lensmap ERROR: fit : "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nope.obj"), std::string::npos) << r.err;
  // Points only, no faces.
  const auto points = dir / "points.obj";
  test::WriteFile(points, "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  r = RunLensmap("fit " + Q(points) + " --no-cache");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("points.obj"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("face"), std::string::npos) << r.err;
  // Unreadable (garbage) and unknown extension.
  const auto junk = dir / "junk.ply";
  test::WriteFile(junk, "not a ply at all\n");
  r = RunLensmap("fit " + Q(junk) + " --no-cache");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("junk.ply"), std::string::npos) << r.err;
  const auto txt = dir / "mesh.txt";
  test::WriteFile(txt, "hello\n");
  r = RunLensmap("fit " + Q(txt) + " --no-cache");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("mesh.txt"), std::string::npos) << r.err;
  // Settings out of range are usage errors.
  const auto ball = dir / "ball.obj";
  ASSERT_TRUE(mesh::WriteMesh(ball, *mesh::Sphere(1.0, 2)).ok());
  EXPECT_EQ(RunLensmap("fit " + Q(ball) + " --rings 0").exit_code, 2);
  EXPECT_EQ(RunLensmap("fit " + Q(ball) + " --degree 1").exit_code, 2);
  EXPECT_EQ(RunLensmap("fit " + Q(ball) + " --ior -1").exit_code, 2);
  EXPECT_EQ(RunLensmap("fit").exit_code, 2);
  // Output into a folder that does not exist.
  r = RunLensmap("fit " + Q(ball) + " --no-cache --axis 1,0,0 -o " + Q(dir / "no/such/x.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("x.json"), std::string::npos) << r.err;
}

// No message shows a NaN or an infinity: it says what is wrong instead.
void ExpectNoNanOrInf(const test::RunResult& r, const std::string& what) {
  static const std::regex kBad(R"(\b-?(nan|inf)\b)", std::regex::icase);
  EXPECT_FALSE(std::regex_search(r.err, kBad)) << what << ": " << r.err;
  EXPECT_FALSE(std::regex_search(r.out, kBad)) << what << ": " << r.out;
}

TEST(CliFit, MessagesNeverShowNanOrInf) {
  TempDir dir;
  // Two unused vertices far away (a face between them was dropped as degenerate): the
  // principal frame overflowed, "the optical axis ... along (-nan, -nan, -nan) misses".
  mesh::TriangleMesh m = *mesh::Sphere(1.0, 2);
  m.normals.clear();
  m.positions.push_back({1e200, 0, 0});
  m.positions.push_back({1e200, 1, 0});
  const auto far = dir / "far.obj";
  ASSERT_TRUE(mesh::WriteMesh(far, m).ok());
  auto r = RunLensmap("fit " + Q(far) + " --no-cache --json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ExpectNoNanOrInf(r, "far");
  // A mesh 1e100 times larger: its moments overflowed ("the axis point must be finite").
  mesh::TriangleMesh big = *mesh::Sphere(1.0, 2);
  big.normals.clear();
  for (glm::dvec3& p : big.positions) p *= 1e100;
  const auto huge = dir / "huge.obj";
  ASSERT_TRUE(mesh::WriteMesh(huge, big).ok());
  r = RunLensmap("fit " + Q(huge) + " --no-cache --json --axis 0,0,1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectNoNanOrInf(r, "huge");
  EXPECT_NEAR(json::parse(r.out)["lens"]["d"].get<double>() / 1e100, 2.0, 1e-6);
  // An axis whose square overflows is a direction, not "a finite non-zero vector" missing.
  r = RunLensmap("fit " + Q(far) + " --no-cache --axis 1e200,1e200,0");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ExpectNoNanOrInf(r, "axis");
  // Too small to fit: says so.
  for (glm::dvec3& p : big.positions) p = p * 1e-200 * 1e-200;  // 1e-300 in all
  const auto speck = dir / "speck.obj";
  ASSERT_TRUE(mesh::WriteMesh(speck, big).ok());
  r = RunLensmap("fit " + Q(speck) + " --no-cache");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("too small"), std::string::npos) << r.err;
  ExpectNoNanOrInf(r, "speck");
  // --ior: the rule, not CLI11's range up to 1.79769e308 written out in full.
  r = RunLensmap("fit " + Q(far) + " --no-cache --ior inf");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--ior: expected a finite number > 0, got 'inf'"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("17976931348623157"), std::string::npos) << r.err;
  r = RunLensmap("fit " + Q(far) + " --no-cache --ior nan");
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

TEST(CliFit, FlaggedVerticesAreCountedNotFatal) {
  TempDir dir;
  // A sphere with one isolated vertex and a quarter of its faces reversed.
  mesh::TriangleMesh m = *mesh::Sphere(1.0, 3);
  m.positions.push_back({4, 4, 4});
  m.normals.clear();
  for (std::size_t k = 0; k < m.face_count(); k += 4) std::swap(m.faces[k][1], m.faces[k][2]);
  const auto path = dir / "messy.obj";
  ASSERT_TRUE(mesh::WriteMesh(path, m).ok());
  const auto r = RunLensmap("fit " + Q(path) + " --no-cache --json --axis 0,1,0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["flagged_vertices"].get<int>(), 1);
  EXPECT_EQ(j["curvature"]["flags"]["isolated"].get<int>(), 1);
  EXPECT_GT(j["curvature"]["flags"]["reoriented"].get<int>(), 0);
  EXPECT_GT(j["lens"]["rho1"].get<double>(), 0.9);
  EXPECT_LT(j["lens"]["rho2"].get<double>(), -0.9);
  EXPECT_NE(r.err.find("lensmap WARNING: fit : "), std::string::npos);
}

TEST(CliFit, CurvatureIsCachedPerFileAndSettings) {
  TempDir dir;
  const auto lens = WriteLens(dir, "lens.ply");
  const auto cache = dir / "cache";
  auto fit = [&](const std::string& extra) {
    const auto r = RunLensmap("fit " + Q(lens) + " --json --cache-dir " + Q(cache) + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(r.out);
  };
  const json first = fit("");
  const json second = fit("");
  EXPECT_EQ(first["curvature"]["cached"], false);
  EXPECT_EQ(second["curvature"]["cached"], true);
  EXPECT_EQ(first["lens"], second["lens"]);
  EXPECT_EQ(fit(" --rings 2")["curvature"]["cached"], false);  // other settings
  EXPECT_EQ(fit(" --rings 2")["curvature"]["cached"], true);
  EXPECT_EQ(fit(" --rings 2 --estimator jet")["curvature"]["cached"], false);  // other estimator
  EXPECT_EQ(fit(" --rings 2 --estimator jet")["curvature"]["cached"], true);
  // A corrupt entry is ignored and rewritten.
  std::vector<std::filesystem::path> entries;
  for (const auto& e : std::filesystem::directory_iterator(cache)) entries.push_back(e.path());
  ASSERT_EQ(entries.size(), 3u);
  for (const auto& e : entries) test::WriteFile(e, "garbage");
  const json third = fit("");
  EXPECT_EQ(third["curvature"]["cached"], false);
  EXPECT_EQ(third["lens"], first["lens"]);
  EXPECT_EQ(fit("")["curvature"]["cached"], true);
  // Changed content: a miss.
  WriteLens(dir, "lens.ply", 0.45, -0.4, 1.0);
  const json changed = fit("");
  EXPECT_EQ(changed["curvature"]["cached"], false);
  EXPECT_NEAR(changed["lens"]["rho1"].get<double>(), 0.45, 0.003);
  // --no-cache neither reads nor writes.
  EXPECT_EQ(fit(" --no-cache")["curvature"]["cached"], false);

  // The default folder follows XDG_CACHE_HOME.
  const auto xdg = dir / "xdg";
  const char* old = std::getenv("XDG_CACHE_HOME");
  const std::string saved = old ? old : "";
  setenv("XDG_CACHE_HOME", xdg.c_str(), 1);
  const auto r = RunLensmap("fit " + Q(lens) + " --json");
  if (old)
    setenv("XDG_CACHE_HOME", saved.c_str(), 1);
  else
    unsetenv("XDG_CACHE_HOME");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(xdg / "lensmap"));
  EXPECT_FALSE(std::filesystem::is_empty(xdg / "lensmap"));
}

// The bundled 42-vertex ball fits its radius, and its lens traces an axial ray (issue 28: the jet
// fitted H = 2.42 and trace answered outside_domain).
TEST(CliFit, BundledIcosphereFitsItsRadius) {
  TempDir dir;
  const std::string mesh = std::string(LENSMAP_SOURCE_DIR) + "/data/meshes/icosphere.obj";
  const auto out = dir / "ball.json";
  auto r = RunLensmap("fit " + Q(mesh) + " --no-cache --axis 0,0,1 --json -o " + Q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_NEAR(j["curvature"]["mean_H"]["min"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(j["curvature"]["mean_H"]["max"].get<double>(), 1.0, 1e-9);
  const auto traced = RunLensmap("trace --model exact --lens-file " + Q(out),
                                 R"({"origin":[0,0,-3],"direction":[0,0,1]})"
                                 "\n");
  ASSERT_EQ(traced.exit_code, 0) << traced.err;
  EXPECT_EQ(json::parse(traced.out)["status"], "ok") << traced.out;
}

// --estimator picks the estimator; --json reports it with the per-vertex counts.
TEST(CliFit, EstimatorOptionAndItsJsonFields) {
  TempDir dir;
  mesh::TriangleMesh m = *mesh::Sphere(1.0, 2);  // 162 vertices
  m.normals.clear();                             // no vn: fitted from the positions
  const auto ball = dir / "ball.obj";
  ASSERT_TRUE(mesh::WriteMesh(ball, m).ok());
  auto fit = [&](const std::string& extra) {
    const auto r = RunLensmap("fit " + Q(ball) + " --json --no-cache --axis 0,0,1" + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(r.out);
  };
  const json automatic = fit("");
  const json& c = automatic["curvature"];
  EXPECT_EQ(c["estimator"], "auto");
  EXPECT_EQ(c["from_normals"].get<int>(), 0);
  EXPECT_EQ(c["from_positions"].get<int>(), 162);
  for (const char* kind : {"total", "split", "inward", "not_unit", "mismatched", "nonfinite"})
    EXPECT_EQ(c["bad_normals"][kind].get<int>(), 0) << kind;
  // The sphere fit recovers the unit sphere (issue 28: the jet's median was 1.260 here).
  EXPECT_NEAR(c["mean_H"]["median"].get<double>(), 1.0, 1e-9);
  EXPECT_EQ(fit(" --estimator positions")["curvature"]["mean_H"], c["mean_H"]);
  const json jet = fit(" --estimator jet");
  EXPECT_EQ(jet["curvature"]["estimator"], "jet");
  EXPECT_NEAR(jet["curvature"]["mean_H"]["median"].get<double>(), 1.2601, 1e-4);
  // 'normals' on a mesh without normals is an error naming the file; a bad name is a usage
  // error.
  auto r = RunLensmap("fit " + Q(ball) + " --no-cache --estimator normals");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(ball.string() + ": the estimator 'normals' needs the file's normals"),
            std::string::npos)
      << r.err;
  r = RunLensmap("fit " + Q(ball) + " --no-cache --estimator exact");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--estimator"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace lensmap

namespace lensmap {
namespace {

// --reference: recognised on a sphere and an ellipsoid, given, none, refused when malformed.
TEST(CliFitReference, RecognisedGivenOrNone) {
  test::TempDir dir;
  const auto sphere = dir / "ball.obj";
  mesh::TriangleMesh ball = *mesh::Sphere(0.5, 3);
  for (glm::dvec3& p : ball.positions) p += glm::dvec3(1, 2, 3);
  ASSERT_TRUE(mesh::WriteMesh(sphere, ball).ok());
  const auto ellipsoid = dir / "spheroid.ply";
  ASSERT_TRUE(mesh::WriteMesh(ellipsoid, *mesh::Ellipsoid({1, 1, 0.25}, 3)).ok());

  auto r = test::RunLensmap("fit " + test::Q(sphere) + " --json --no-cache --axis 0,0,1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json ref = json::parse(r.out)["curvature"]["reference"];
  EXPECT_EQ(ref["kind"], "sphere");
  EXPECT_EQ(ref["source"], "recognised");
  EXPECT_NEAR(ref["radii"][0].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(ref["center"][2].get<double>(), 3.0, 1e-9);
  EXPECT_EQ(ref["error"]["vertices"].get<int>(), 642);
  // The error is the fit's against 1/r: the summary's median H says the same.
  const double median = json::parse(r.out)["curvature"]["mean_H"]["median"].get<double>();
  EXPECT_GE(ref["error"]["max_H"].get<double>(), std::abs(median * 0.5 - 1) * 0.999);

  r = test::RunLensmap("fit " + test::Q(ellipsoid) + " --json --no-cache");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ref = json::parse(r.out)["curvature"]["reference"];
  EXPECT_EQ(ref["kind"], "ellipsoid");
  EXPECT_NEAR(ref["radii"][0].get<double>(), 0.25, 1e-9);
  EXPECT_NEAR(ref["radii"][2].get<double>(), 1.0, 1e-9);

  // Given: a sphere of the wrong radius makes the error its ratio.
  r = test::RunLensmap("fit " + test::Q(sphere) +
                       " --json --no-cache --axis 0,0,1 --reference sphere:1,2,3,1.0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ref = json::parse(r.out)["curvature"]["reference"];
  EXPECT_EQ(ref["source"], "given");
  EXPECT_GT(ref["error"]["median_H"].get<double>(), 0.9);

  r = test::RunLensmap("fit " + test::Q(sphere) +
                       " --json --no-cache --axis 0,0,1 --reference none");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(json::parse(r.out)["curvature"]["reference"].is_null());

  // The text output names it.
  r = test::RunLensmap("fit " + test::Q(sphere) + " --no-cache --axis 0,0,1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("reference: recognised sphere, radii (0.5, 0.5, 0.5)"), std::string::npos)
      << r.out;

  r = test::RunLensmap("fit " + test::Q(sphere) + " --no-cache --reference sphere:0,0,1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--reference sphere:0,0,1: expected sphere:CX,CY,CZ,R"), std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace lensmap
