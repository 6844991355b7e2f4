// lensmap — small text helpers for messages.
#pragma once

#include <string>
#include <string_view>

namespace lensmap {

// 'text', for naming files and values in messages (built by appending: GCC 12 warns falsely
// about chained "'" + std::string + "'", PR 105329).
inline std::string Quote(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 2);
  out += '\'';
  out.append(text);
  out += '\'';
  return out;
}

}  // namespace lensmap
