// Tests of lib/core/json_read: the nesting bound, duplicate keys, located errors.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "core/json_read.h"

#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string Nested(int depth) {
  return std::string(depth, '[') + std::string(depth, ']');
}

// The error message of parsing `text` (empty when it parses).
std::string JsonError(const std::string& text, long first_line = 1) {
  Expected<nlohmann::json> j = ParseJson(text, "in.json", first_line);
  return j ? std::string() : j.error().message;
}

TEST(JsonRead, NestingDuplicatesSyntaxAndRangeAreLocated) {
  {
    EXPECT_EQ(JsonError(Nested(kMaxJsonDepth)), "");
    // The object is level 1, so the 256th array is level 257: column 8 + 255.
    const std::string deep = "{\"id\": " + Nested(100000) + "}";
    const std::string e = JsonError(deep);
    EXPECT_TRUE(Contains(e, "in.json:1:263: id[0][0][0][0][0][0][0]...: nested deeper than 256"))
        << e.substr(0, 300);
    EXPECT_TRUE(Contains(JsonError(Nested(kMaxJsonDepth + 1)), "in.json:1:257: "));
  }
  {  // duplicate keys: an error at the second
    EXPECT_EQ(JsonError(R"({"a": 1,
 "b": {"c": 2, "c": 3}})"),
              "in.json:2:16: b.c: duplicate key \"c\" (first at 2:8)");
    // Keys compare as values: an escape spells the same key.
    EXPECT_TRUE(Contains(JsonError(R"({"a": 1, "\u0061": 2})"), "duplicate key \"a\""));
    EXPECT_TRUE(Contains(JsonError(R"([0, {"x": [{"k": 1, "k": 1}]}])"), "[1].x[0].k: duplicate"));
    // The same key in different objects, or as a value, is fine.
    EXPECT_EQ(JsonError(R"([{"a": 1}, {"a": {"a": "a"}}, "a"])"), "");
  }
  {  // syntax and range errors
    EXPECT_TRUE(Contains(JsonError("{\n  \"w\": 10,,\n}"), "in.json:2:11: not valid JSON: syntax"));
    EXPECT_TRUE(Contains(JsonError("[1, 1e999]"), "in.json:1:5: [1]: non-finite number"));
    // A JSON Lines line gives its own line number.
    EXPECT_TRUE(Contains(JsonError("{\"a\": [1,", 7), "in.json:7:"));
    EXPECT_TRUE(Contains(JsonError("{\"a\": 1, \"a\": 2}", 7), "in.json:7:10: a: duplicate key"));
    EXPECT_TRUE(Contains(JsonError(""), "not valid JSON"));
    // The parser would stop at a NUL byte and take the text before it.
    const std::string nul = "not valid JSON: a NUL byte";
    EXPECT_EQ(JsonError(std::string("{}\n\0{", 4)),
              "in.json:2:1: " + nul + " (in a string, write \\u0000)");
    EXPECT_TRUE(Contains(JsonError(std::string("[1,\0]", 5)), "in.json:1:4: " + nul));
    EXPECT_TRUE(
        Contains(JsonError(std::string("[1,,\0]", 6)), "in.json:1:4: not valid JSON: syntax"));
    EXPECT_TRUE(Contains(JsonError(std::string("[\"a\0\"]", 6)), "in.json:1:4: " + nul));
  }
}

}  // namespace
}  // namespace lensmap
