#include "core/json_read.h"

#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

#include "core/files.h"
#include "core/json_locate.h"

namespace lensmap {
namespace {

using nlohmann::json;

// Thrown by the parser callback to stop at nesting over the bound (nothing deeper is built).
struct TooDeep {};

// A problem the parser does not locate: too deep, a key twice, a number over a double.
struct Problem {
  std::size_t offset = 0;
  std::vector<JsonStep> path;
  std::string what;
};

// Appends code point `cp` as UTF-8.
void AppendUtf8(std::string& out, unsigned cp) {
  if (cp < 0x80) {
    out += char(cp);
  } else if (cp < 0x800) {
    out += char(0xC0 | (cp >> 6));
    out += char(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += char(0xE0 | (cp >> 12));
    out += char(0x80 | ((cp >> 6) & 0x3F));
    out += char(0x80 | (cp & 0x3F));
  } else {
    out += char(0xF0 | (cp >> 18));
    out += char(0x80 | ((cp >> 12) & 0x3F));
    out += char(0x80 | ((cp >> 6) & 0x3F));
    out += char(0x80 | (cp & 0x3F));
  }
}

unsigned Hex4(std::string_view t, std::size_t i) {
  unsigned v = 0;
  for (std::size_t k = i; k < i + 4 && k < t.size(); ++k) {
    const char c = t[k];
    v = v * 16 + unsigned(c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10);
  }
  return v;
}

// Reads the string literal at t[i] == '"', unescaped as the parser does (keys compare equal
// when their values do); i ends past the closing quote. False when unterminated.
bool ReadString(std::string_view t, std::size_t& i, std::string& out) {
  out.clear();
  for (++i; i < t.size(); ++i) {
    const char c = t[i];
    if (c == '"') {
      ++i;
      return true;
    }
    if (c != '\\' || i + 1 >= t.size()) {
      out += c;
      continue;
    }
    const char e = t[++i];
    switch (e) {
      case 'b':
        out += '\b';
        break;
      case 'f':
        out += '\f';
        break;
      case 'n':
        out += '\n';
        break;
      case 'r':
        out += '\r';
        break;
      case 't':
        out += '\t';
        break;
      case 'u': {
        unsigned cp = Hex4(t, i + 1);
        i += 4;
        if (cp >= 0xD800 && cp < 0xDC00 && i + 6 < t.size() && t[i + 1] == '\\' &&
            t[i + 2] == 'u') {
          cp = 0x10000 + ((cp - 0xD800) << 10) + (Hex4(t, i + 3) - 0xDC00);
          i += 6;
        }
        AppendUtf8(out, cp);
        break;
      }
      default:
        out += e;  // " \ /
    }
  }
  return false;
}

// The first problem in `t` in text order, scanning without building values (and without
// recursion: any depth). Meant for text the parser accepted up to the problem.
std::optional<Problem> FindProblem(std::string_view t, int max_depth, long first_line) {
  struct Level {
    bool object = false;
    bool expect_key = true;                   // objects: the next string is a key
    std::map<std::string, std::size_t> keys;  // key -> offset of its first occurrence
    JsonStep step = std::size_t(0);           // the current element's place
  };
  std::vector<Level> stack;
  auto path = [&] {
    std::vector<JsonStep> p;
    for (const Level& l : stack)
      if (!l.object || std::holds_alternative<std::string>(l.step)) p.push_back(l.step);
    return p;
  };
  std::string s;
  for (std::size_t i = 0; i < t.size();) {
    const char c = t[i];
    if (c == '{' || c == '[') {
      if (int(stack.size()) >= max_depth)
        return Problem{
            i, path(),
            "nested deeper than " + std::to_string(max_depth) + " arrays and objects (the limit)"};
      Level l;
      l.object = c == '{';
      stack.push_back(std::move(l));
      ++i;
    } else if (c == '}' || c == ']') {
      if (!stack.empty()) stack.pop_back();
      ++i;
    } else if (c == ',') {
      if (!stack.empty()) {
        Level& l = stack.back();
        if (l.object)
          l.expect_key = true;
        else
          l.step = std::get<std::size_t>(l.step) + 1;
      }
      ++i;
    } else if (c == '"') {
      const std::size_t start = i;
      if (!ReadString(t, i, s)) return std::nullopt;
      if (!stack.empty() && stack.back().object && stack.back().expect_key) {
        Level& l = stack.back();
        l.expect_key = false;
        l.step = s;
        const auto [it, fresh] = l.keys.emplace(s, start);
        if (!fresh) {
          const TextPosition first = PositionOfOffset(t, it->second);
          return Problem{start, path(),
                         "duplicate key \"" + s + "\" (first at " +
                             std::to_string(first.line + first_line - 1) + ":" +
                             std::to_string(first.column) + ")"};
        }
      }
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      const std::size_t start = i;
      while (i < t.size() && (t[i] == '-' || t[i] == '+' || t[i] == '.' || t[i] == 'e' ||
                              t[i] == 'E' || (t[i] >= '0' && t[i] <= '9')))
        ++i;
      const std::string number(t.substr(start, i - start));
      if (std::isinf(std::strtod(number.c_str(), nullptr)))
        return Problem{start, path(), "non-finite number (it overflows a double)"};
    } else {
      ++i;
    }
  }
  return std::nullopt;
}

// "NAME:LINE:COLUMN: "
std::string Where(std::string_view text, std::string_view name, long first_line,
                  std::size_t offset) {
  const TextPosition p = PositionOfOffset(text, offset);
  std::ostringstream s;
  s << name << ':' << (p.line + first_line - 1) << ':' << p.column << ": ";
  return s.str();
}

// A path for messages, its first steps only when it is long.
std::string ShortPath(std::vector<JsonStep> path) {
  constexpr std::size_t kShown = 8;
  if (path.size() <= kShown) return JsonPathString(path);
  path.resize(kShown);
  return JsonPathString(path) + "...";
}

}  // namespace

Expected<json> ParseJson(std::string_view text, std::string_view name, long first_line) {
  const json::parser_callback_t bound = [](int depth, json::parse_event_t event, json&) {
    if ((event == json::parse_event_t::object_start || event == json::parse_event_t::array_start) &&
        depth >= kMaxJsonDepth)
      throw TooDeep{};
    return true;
  };
  // The parser takes a NUL byte for the end of the input, and what follows for nothing.
  const std::size_t nul = text.find('\0');
  const std::string at_nul = "not valid JSON: a NUL byte (in a string, write \\u0000)";
  json root;
  bool stopped = false;
  try {
    root = json::parse(text.begin(), text.end(), bound);
  } catch (const json::parse_error& e) {
    const std::size_t offset = e.byte > 0 ? e.byte - 1 : 0;
    if (nul != std::string_view::npos && offset >= nul)
      return Error{Where(text, name, first_line, nul) + at_nul};
    std::string what = e.what();
    if (auto k = what.find("syntax error"); k != std::string::npos) what = what.substr(k);
    return Error{Where(text, name, first_line, offset) + "not valid JSON: " + what};
  } catch (const TooDeep&) {
    stopped = true;
  } catch (const json::out_of_range&) {
    stopped = true;
  }
  // Accepted (then only duplicate keys remain to find) or stopped at a problem located here.
  if (auto p = FindProblem(text, kMaxJsonDepth, first_line))
    return Error{Where(text, name, first_line, p->offset) + ShortPath(p->path) + ": " + p->what};
  if (stopped) return Error{std::string(name) + ": not valid JSON (too deep or out of range)"};
  if (nul != std::string_view::npos) return Error{Where(text, name, first_line, nul) + at_nul};
  return root;
}

Expected<json> ReadJsonFile(const std::filesystem::path& path, std::string_view what,
                            std::string* text_out) {
  Expected<std::string> text = ReadInputFile(path, what, kMaxJsonFileBytes);
  if (!text) return text.error();
  Expected<json> j = ParseJson(*text, path.string());
  if (j && text_out) *text_out = std::move(*text);
  return j;
}

}  // namespace lensmap
