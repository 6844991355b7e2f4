#include "core/json_locate.h"

namespace lensmap {
namespace {

// A minimal JSON scanner: it walks the text without building values, to find offsets.
class Scanner {
 public:
  explicit Scanner(std::string_view t) : t_(t) {}

  void SkipWs() {
    while (i_ < t_.size() && (t_[i_] == ' ' || t_[i_] == '\t' || t_[i_] == '\n' || t_[i_] == '\r'))
      ++i_;
  }
  std::size_t pos() const { return i_; }
  bool At(char c) {
    SkipWs();
    return i_ < t_.size() && t_[i_] == c;
  }
  bool Eat(char c) {
    if (!At(c)) return false;
    ++i_;
    return true;
  }
  // Reads a string literal (unescaping only what key matching needs).
  bool String(std::string* out) {
    if (!Eat('"')) return false;
    while (i_ < t_.size() && t_[i_] != '"') {
      if (t_[i_] == '\\' && i_ + 1 < t_.size()) {
        ++i_;
        if (out) out->push_back(t_[i_] == 'n' ? '\n' : t_[i_]);
      } else if (out) {
        out->push_back(t_[i_]);
      }
      ++i_;
    }
    if (i_ >= t_.size()) return false;
    ++i_;
    return true;
  }
  // Skips one value of any kind.
  bool Value() {
    SkipWs();
    if (i_ >= t_.size()) return false;
    const char c = t_[i_];
    if (c == '"') return String(nullptr);
    if (c == '{') {
      ++i_;
      if (Eat('}')) return true;
      do {
        if (!String(nullptr) || !Eat(':') || !Value()) return false;
      } while (Eat(','));
      return Eat('}');
    }
    if (c == '[') {
      ++i_;
      if (Eat(']')) return true;
      do {
        if (!Value()) return false;
      } while (Eat(','));
      return Eat(']');
    }
    // A number or a literal: up to the next delimiter.
    const std::size_t start = i_;
    while (i_ < t_.size() && t_[i_] != ',' && t_[i_] != '}' && t_[i_] != ']' && t_[i_] != ' ' &&
           t_[i_] != '\n' && t_[i_] != '\r' && t_[i_] != '\t')
      ++i_;
    return i_ > start;
  }

 private:
  std::string_view t_;
  std::size_t i_ = 0;
};

}  // namespace

std::string JsonPathString(const std::vector<JsonStep>& path) {
  std::string s;
  for (const JsonStep& step : path) {
    if (const auto* key = std::get_if<std::string>(&step)) {
      if (!s.empty()) s += '.';
      s += *key;
    } else {
      s += '[' + std::to_string(std::get<std::size_t>(step)) + ']';
    }
  }
  return s.empty() ? "(top level)" : s;
}

TextPosition PositionOfOffset(std::string_view text, std::size_t offset) {
  TextPosition p;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++p.line;
      p.column = 1;
    } else {
      ++p.column;
    }
  }
  return p;
}

std::optional<TextPosition> LocateJsonValue(std::string_view text,
                                            const std::vector<JsonStep>& path) {
  Scanner s(text);
  s.SkipWs();
  std::size_t found = s.pos();
  for (const JsonStep& step : path) {
    if (const auto* key = std::get_if<std::string>(&step)) {
      if (!s.Eat('{')) return PositionOfOffset(text, found);
      bool hit = false;
      if (!s.At('}')) {
        do {
          std::string k;
          if (!s.String(&k) || !s.Eat(':')) return std::nullopt;
          if (k == *key) {
            s.SkipWs();
            hit = true;
            break;
          }
          if (!s.Value()) return std::nullopt;
        } while (s.Eat(','));
      }
      if (!hit) return PositionOfOffset(text, found);
    } else {
      const std::size_t index = std::get<std::size_t>(step);
      if (!s.Eat('[')) return PositionOfOffset(text, found);
      bool hit = false;
      for (std::size_t k = 0; !s.At(']'); ++k) {
        s.SkipWs();
        if (k == index) {
          hit = true;
          break;
        }
        if (!s.Value()) return std::nullopt;
        if (!s.Eat(',')) break;
      }
      if (!hit) return PositionOfOffset(text, found);
    }
    s.SkipWs();
    found = s.pos();
  }
  return PositionOfOffset(text, found);
}

}  // namespace lensmap
