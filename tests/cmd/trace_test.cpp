// CLI tests of `lensmap trace` and `lensmap stability`, on the real executable.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "optics/optics.h"
#include "test_util.h"

namespace lensmap {
namespace {

using nlohmann::json;
using test::RunLensmap;

std::vector<json> ParseLines(const std::string& text) {
  std::vector<json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out.push_back(json::parse(line));
  return out;
}

const char* kRays = R"({"origin":[0.1,0.2,0],"direction":[0.05,-0.02,1]})"
                    "\n"
                    R"({"origin":[0,0,-3],"direction":[0,0,2]})"
                    "\n"
                    R"({"origin":[5,0,0],"direction":[0,0,1],"id":"beyond-rim"})"
                    "\n";

TEST(CliTrace, TracesEveryLineInOrderAndMatchesTheLibrary) {
  const auto r = RunLensmap("trace --lens 1,-1,2,1.5 --model exact", kRays);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = ParseLines(r.out);
  ASSERT_EQ(lines.size(), 3u);
  // Line 1 against the library in double.
  const optics::Lens<double> lens{1, -1, 2, 1.5, 1};
  const auto t = optics::Trace(lens, optics::Model::exact,
                               optics::Ray<double>{{0.1, 0.2, 0}, {0.05, -0.02, 1}});
  EXPECT_EQ(lines[0]["status"], "ok");
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(lines[0]["direction"][i].get<double>(), t.direction[i]);
    EXPECT_DOUBLE_EQ(lines[0]["origin"][i].get<double>(), t.origin[i]);
  }
  EXPECT_DOUBLE_EQ(lines[0]["origin"][2].get<double>(), 2.0);  // on the plane z = d
  // Line 2: the axial ray, unit output whatever the input length.
  EXPECT_EQ(lines[1]["status"], "ok");
  EXPECT_DOUBLE_EQ(lines[1]["direction"][2].get<double>(), 1.0);
  // Line 3: a miss still gets a line, finite, with its id.
  EXPECT_EQ(lines[2]["status"], "miss");
  EXPECT_EQ(lines[2]["id"], "beyond-rim");
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(std::isfinite(lines[2]["direction"][i].get<double>()));
}

TEST(CliTrace, EveryModelAndPrecisionRuns) {
  for (const char* model : {"exact", "paraxial", "thin", "mirror", "plate", "none"}) {
    for (const char* prec : {"float", "double"}) {
      const auto r = RunLensmap(
          std::string("trace --lens 0.5,-0.5,0.3,1.5 --model ") + model + " --precision " + prec,
          kRays);
      ASSERT_EQ(r.exit_code, 0) << model << " " << prec << ": " << r.err;
      EXPECT_EQ(ParseLines(r.out).size(), 3u);
    }
  }
}

TEST(CliTrace, MirrorEqualsThin) {
  const auto thin = RunLensmap("trace --lens 0.5,-0.3,0,1.5 --model thin", kRays);
  const auto mirror = RunLensmap("trace --lens 0.5,-0.3,0,1.5 --model mirror", kRays);
  ASSERT_EQ(thin.exit_code, 0);
  ASSERT_EQ(mirror.exit_code, 0);
  const auto a = ParseLines(thin.out), b = ParseLines(mirror.out);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(a[k]["direction"][i].get<double>(), b[k]["direction"][i].get<double>(), 1e-15);
    }
  }
}

TEST(CliTrace, WorldFrameInput) {
  // The lens on the world x axis with its vertex at (1, 0, 0): a world ray along +x through
  // (0, 0.1, 0) is the lens-frame ray at height 0.1 along the axis.
  const auto r = RunLensmap("trace --lens 1,-1,2,1.5 --axis 1,0,0 --vertex 1,0,0",
                            R"({"origin":[0,0.1,0],"direction":[1,0,0]})"
                            "\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = ParseLines(r.out);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0]["status"], "ok");
  EXPECT_NEAR(lines[0]["origin"][0].get<double>(), 3.0, 1e-12);  // the plane of the 2nd vertex
  EXPECT_LT(lines[0]["direction"][1].get<double>(), 0.0);        // bent toward the axis
  EXPECT_GT(lines[0]["direction"][0].get<double>(), 0.9);
}

TEST(CliTrace, LensFile) {
  test::TempDir dir;
  test::WriteFile(dir / "lens.json", R"({"lens": {"rho1": 1, "rho2": -1, "d": 2, "nu": 1.5}})");
  const auto a = RunLensmap("trace --lens-file '" + (dir / "lens.json").string() + "'", kRays);
  const auto b = RunLensmap("trace --lens 1,-1,2,1.5", kRays);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(a.out, b.out);
  test::WriteFile(dir / "bad.json", R"({"lens": {"rho1": 1, "d": 2, "nu": 1.5}})");
  const auto c = RunLensmap("trace --lens-file '" + (dir / "bad.json").string() + "'", kRays);
  EXPECT_NE(c.exit_code, 0);
  EXPECT_NE(c.err.find("lens.rho2"), std::string::npos) << c.err;
}

TEST(CliTrace, MalformedLineStopsWithItsLineNumberAndNoGarbage) {
  const std::string input = std::string(R"({"origin":[0,0,0],"direction":[0,0,1]})") + "\n" +
                            R"({"origin":[0.1,0,0],"direction":[0,0,1]})" + "\n" +
                            R"({"origin":[0,0,0],"direction":[0,0,)" + "\n" +
                            R"({"origin":[0,0,0],"direction":[0,0,1]})" + "\n";
  const auto r = RunLensmap("trace --lens 1,-1,2,1.5", input);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("<stdin>:3:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not valid JSON"), std::string::npos) << r.err;
  EXPECT_EQ(ParseLines(r.out).size(), 2u);  // the two good lines, nothing after
}

TEST(CliTrace, BadValuesAreNamed) {
  struct Case {
    std::string line;
    std::string message;
  };
  const Case cases[] = {
      {R"({"origin":[0,0,1e999],"direction":[0,0,1]})", "non-finite"},
      {R"({"origin":[0,0],"direction":[0,0,1]})", "expected [x, y, z]"},
      {R"({"origin":[0,0,0]})", "missing \"direction\""},
      {R"({"origin":[0,0,0],"direction":[0,0,0]})", "zero vector"},
      {R"({"origin":[0,0,0],"direction":[0,"a",1]})", "expected numbers"},
      {R"({"origin":[0,0,0],"direction":[0,0,1],"colour":1})", "unknown field \"colour\""},
      {R"([1,2,3])", "expected an object"},
  };
  for (const Case& c : cases) {
    const auto r = RunLensmap("trace --lens 1,-1,2,1.5", c.line + "\n");
    EXPECT_NE(r.exit_code, 0) << c.line;
    EXPECT_NE(r.err.find("<stdin>:1:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.line << " -> " << r.err;
    EXPECT_TRUE(r.out.empty());
  }
}

TEST(CliTrace, BadLensIsRefused) {
  const std::pair<std::string, std::string> cases[] = {
      {"--lens 1,-1,2,0", "NU must be > 0"},
      {"--lens 1,-1,2,-1.5", "NU must be > 0"},
      {"--lens 1,-1,-2,1.5", "D must be >= 0"},
      {"--lens 1,-1,2,1.5 --axis 0,0,0", "non-zero"},
      {"--lens 1,-1,2,1.5 --outside-index 0", "--outside-index"},
      {"--model exact", "--lens"},
  };
  for (const auto& [args, message] : cases) {
    const auto r = RunLensmap("trace " + args, kRays);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.err.find(message), std::string::npos) << args << " -> " << r.err;
    EXPECT_TRUE(r.out.empty()) << args;
  }
  // Bad usage is exit code 2.
  EXPECT_EQ(RunLensmap("trace --lens 1,2,3", kRays).exit_code, 2);
  EXPECT_EQ(RunLensmap("trace --lens 1,-1,2,1.5 --model fancy", kRays).exit_code, 2);
}

TEST(CliTrace, RaysFromAFile) {
  test::TempDir dir;
  test::WriteFile(dir / "rays.jsonl", kRays);
  const auto r =
      RunLensmap("trace --lens 1,-1,2,1.5 --rays '" + (dir / "rays.jsonl").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ParseLines(r.out).size(), 3u);
  const auto missing = RunLensmap("trace --lens 1,-1,2,1.5 --rays /nonexistent/rays.jsonl");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("/nonexistent/rays.jsonl"), std::string::npos) << missing.err;
}

TEST(CliStability, JsonReportPassesAndHasTheContractFields) {
  const auto r = RunLensmap("stability --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["passed"], true);
  EXPECT_EQ(j["non_finite"], 0);
  EXPECT_GE(j["rays"].get<long long>(), 1000000);  // built-in cases and the random sweep
  EXPECT_EQ(j["seed"], 1);
  ASSERT_GT(j["cases"].size(), 400u);
  std::set<std::string> models, precisions;
  for (const json& c : j["cases"]) {
    for (const char* key : {"name", "model", "precision", "max_error", "median_error",
                            "status_counts", "non_finite"}) {
      ASSERT_TRUE(c.contains(key)) << key;
    }
    models.insert(c["model"].get<std::string>());
    precisions.insert(c["precision"].get<std::string>());
    EXPECT_EQ(c["non_finite"], 0);
  }
  EXPECT_EQ(models.size(), 6u);
  EXPECT_EQ(precisions.size(), 2u);
}

TEST(CliStability, RandomSweepIsTheSameForASeedOnAnyNumberOfThreads) {
  const std::string args = "stability --json --case random_critical --random-rays 20000 --seed 7";
  const auto a = RunLensmap(args + " --threads 1");
  const auto b = RunLensmap(args + " --threads 2");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(a.out, b.out);  // no timing fields: the whole report is reproducible
  const json j = json::parse(a.out);
  EXPECT_EQ(j["cases"].size(), 24u);  // random_critical_entry and _exit, 6 models, 2 precisions
  EXPECT_EQ(j["rays"], 2 * 20000);
  EXPECT_EQ(j["non_finite"], 0);
  EXPECT_EQ(j["passed"], true);
  const auto other =
      RunLensmap("stability --json --case random_critical_exit --random-rays 20000 --seed 8");
  ASSERT_EQ(other.exit_code, 0) << other.err;
  const json k = json::parse(other.out);
  EXPECT_EQ(k["seed"], 8);
  EXPECT_NE(k["cases"][0]["max_error"], j["cases"][12]["max_error"]);  // another sweep
}

TEST(CliStability, TableAndFilter) {
  const auto r = RunLensmap("stability --case critical_angle");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("critical_angle_plate"), std::string::npos);
  EXPECT_EQ(r.out.find("grazing_plate"), std::string::npos);
  EXPECT_NE(r.out.find("passed"), std::string::npos);
  const auto none = RunLensmap("stability --case no-such-case");
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.err.find("no such case"), std::string::npos);
}

}  // namespace
}  // namespace lensmap
