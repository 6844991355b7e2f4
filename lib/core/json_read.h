// lensmap — reading JSON input, one reader for every JSON a subcommand reads (scene files, lens
// files, JSON Lines rays): nesting bounded before values are built, a key given twice refused,
// every error located.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "core/expected.h"

namespace lensmap {

// Arrays and objects nested deeper than this are refused (the values built from them are
// copied and printed recursively).
inline constexpr int kMaxJsonDepth = 256;
// A JSON file (a scene, a lens) larger than this is refused before it is read.
inline constexpr std::uintmax_t kMaxJsonFileBytes = std::uintmax_t(64) << 20;

// Parses `text`, one JSON value. Errors are "NAME:LINE:COLUMN: ...": not valid JSON (and why),
// "PATH: nested deeper than 256 arrays and objects", "PATH: duplicate key "k" (first at L:C)",
// "PATH: non-finite number (it overflows a double)". `first_line` numbers the text's first line
// (the line number of a JSON Lines line).
Expected<nlohmann::json> ParseJson(std::string_view text, std::string_view name,
                                   long first_line = 1);

// Reads a JSON file (CheckInputFile, at most kMaxJsonFileBytes) and parses it; `what` names it
// in messages ("scene file"). `text_out` receives the text, for locating later messages.
Expected<nlohmann::json> ReadJsonFile(const std::filesystem::path& path, std::string_view what,
                                      std::string* text_out = nullptr);

}  // namespace lensmap
