// The scene loader against tests/scenefile/schema_cases.json: it must accept the valid cases and
// reject the others, as data/scene.schema.json must (tests/scenefile/schema_test.py, CTest
// scene.schema), so the schema and the loader stay in step.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <string>

#include "scenefile/scene_file.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap::scenefile {
namespace {

using nlohmann::json;

// `j` with "@DATA@" at the start of any string replaced by `data`.
json Substitute(const json& j, const std::string& data) {
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    return s.rfind("@DATA@", 0) == 0 ? json(data + s.substr(6)) : j;
  }
  json out = j;
  if (j.is_array())
    for (std::size_t i = 0; i < j.size(); ++i) out[i] = Substitute(j[i], data);
  if (j.is_object())
    for (const auto& [key, value] : j.items()) out[key] = Substitute(value, data);
  return out;
}

TEST(SceneSchemaCases, TheLoaderAcceptsAndRejectsAsTheSchema) {
  const std::filesystem::path src = LENSMAP_SOURCE_DIR;
  const json cases = json::parse(test::ReadFile(src / "tests" / "scenefile" / "schema_cases.json"));
  ASSERT_GT(cases.at("cases").size(), 20u);
  test::TempDir dir;
  int index = 0;
  for (const json& c : cases.at("cases")) {
    const std::string name = c.at("name").get<std::string>();
    json scene = cases.at("base");
    for (const json& s : c.value("set", json::array()))
      scene[json::json_pointer(s.at(0).get<std::string>())] = s.at(1);
    for (const json& r : c.value("remove", json::array())) {
      const json::json_pointer p(r.get<std::string>());
      scene[p.parent_pointer()].erase(p.back());
    }
    const auto path = dir / ("case" + std::to_string(index++) + ".json");
    test::WriteFile(path, Substitute(scene, (src / "data").string()).dump(2));
    const Status st = ValidateScene(path);
    if (c.at("valid").get<bool>()) {
      EXPECT_TRUE(st) << name << ": " << (st ? "" : st.error().message);
    } else if (st) {
      ADD_FAILURE() << name << " is accepted";
    } else {
      const std::string& message = st.error().message;
      EXPECT_EQ(message.rfind(path.string() + ":", 0), 0u) << name << ": " << message;
      EXPECT_EQ(message.find("internal error"), std::string::npos) << name << ": " << message;
    }
  }
}

}  // namespace
}  // namespace lensmap::scenefile
