// lensmap — finding where a JSON value stands in its text (line and column), for messages.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace lensmap {

// One step of a JSON path: an object key or an array index.
using JsonStep = std::variant<std::string, std::size_t>;

// A path rendered the way messages show it: objects[2].mesh.file
std::string JsonPathString(const std::vector<JsonStep>& path);

struct TextPosition {
  int line = 1;    // 1-based
  int column = 1;  // 1-based, in bytes
};

// The line and column of a byte offset of `text`.
TextPosition PositionOfOffset(std::string_view text, std::size_t offset);

// Where the value at `path` starts in the JSON `text` (for an object key, its value; the
// deepest step that exists when the full path does not, e.g. the object missing a key).
// nullopt when the text is not valid JSON up to that point.
std::optional<TextPosition> LocateJsonValue(std::string_view text,
                                            const std::vector<JsonStep>& path);

}  // namespace lensmap
