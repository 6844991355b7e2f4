// lensmap — small text helpers for messages.
#pragma once

#include <cctype>
#include <cstdint>
#include <cstdio>
#include <optional>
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

// A byte count for messages, in binary units: "512 bytes", "64 MiB", "16.3 GiB".
inline std::string ByteSizeText(std::uint64_t bytes) {
  static const char* const kUnits[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  double v = double(bytes);
  while (v >= 1024 && u < 6) {
    v /= 1024;
    ++u;
  }
  char buf[48];
  if (u == 0 || (bytes & ((std::uint64_t(1) << (10 * u)) - 1)) == 0)
    std::snprintf(buf, sizeof buf, "%.0f %s", v, kUnits[u]);
  else
    std::snprintf(buf, sizeof buf, "%.1f %s", v, kUnits[u]);
  return buf;
}

// A byte count as people write it: a number (fractions allowed) and an optional binary unit,
// K, M, G or T (also KB, KiB, ..., any case): "8G", "512MiB", "1.5g", "4096". nullopt when
// malformed or over 2^64.
inline std::optional<std::uint64_t> ParseByteSize(std::string_view text) {
  std::size_t i = 0;
  double mantissa = 0, scale = 1;
  bool digits = false, point = false;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (c >= '0' && c <= '9') {
      if (point) scale /= 10;
      mantissa = mantissa * 10 + (c - '0');
      digits = true;
    } else if (c == '.' && !point) {
      point = true;
    } else {
      break;
    }
  }
  if (!digits) return std::nullopt;
  std::string unit;
  for (; i < text.size(); ++i) unit += char(std::toupper(static_cast<unsigned char>(text[i])));
  static const std::pair<const char*, int> kUnits[] = {
      {"", 0},    {"B", 0}, {"K", 1},  {"KB", 1},  {"KIB", 1}, {"M", 2},  {"MB", 2},
      {"MIB", 2}, {"G", 3}, {"GB", 3}, {"GIB", 3}, {"T", 4},   {"TB", 4}, {"TIB", 4}};
  for (const auto& [name, power] : kUnits) {
    if (unit != name) continue;
    double v = mantissa * scale;
    for (int k = 0; k < power; ++k) v *= 1024;
    if (!(v < 18446744073709551616.0)) return std::nullopt;
    return std::uint64_t(v);
  }
  return std::nullopt;
}

}  // namespace lensmap
