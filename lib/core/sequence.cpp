#include "core/sequence.h"

#include <charconv>

#include "core/text.h"

namespace lensmap {
namespace {

// A whole number 0..kMaxFrame taking all of `text`.
bool ParseFrame(std::string_view text, long& out) {
  if (text.empty() || text.size() > 9) return false;
  for (const char c : text)
    if (c < '0' || c > '9') return false;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), out);
  return r.ec == std::errc() && r.ptr == text.data() + text.size();
}

// Calls field(width, length) at every frame field of `pattern` (length characters from pos,
// width digits) and text(c) for every other character; "%%" comes as text('%').
template <class Field, class Text>
void ScanPattern(std::string_view pattern, Field field, Text text) {
  for (std::size_t i = 0; i < pattern.size();) {
    const char c = pattern[i];
    if (c == '#' || c == '@') {
      int width = 0;
      std::size_t j = i;
      for (; j < pattern.size() && (pattern[j] == '#' || pattern[j] == '@'); ++j) ++width;
      field(width);
      i = j;
      continue;
    }
    if (c == '%' && i + 1 < pattern.size()) {
      if (pattern[i + 1] == '%') {
        text('%');
        i += 2;
        continue;
      }
      // %d or %0Nd.
      std::size_t j = i + 1;
      int width = 0;
      if (pattern[j] == '0') {
        ++j;
        std::size_t digits = 0;
        while (j < pattern.size() && pattern[j] >= '0' && pattern[j] <= '9' && digits < 2) {
          width = width * 10 + (pattern[j] - '0');
          ++j;
          ++digits;
        }
        if (digits == 0 || width > 12) width = -1;
      }
      if (width >= 0 && j < pattern.size() && pattern[j] == 'd') {
        field(width);
        i = j + 1;
        continue;
      }
    }
    text(c);
    ++i;
  }
}

}  // namespace

std::vector<long> FrameRange::Frames() const {
  std::vector<long> frames;
  for (long i = 0; i < count(); ++i) frames.push_back(at(i));
  return frames;
}

Expected<FrameRange> ParseFrameRange(std::string_view text) {
  const std::string quoted = Quote(text);
  const auto bad = [&](const std::string& why) {
    return Error{quoted + ": " + why + " (expected N, A-B or A-BxSTEP, e.g. 1-240 or 1-240x2)"};
  };
  FrameRange r;
  const std::size_t dash = text.find('-');
  if (dash == std::string_view::npos) {
    if (!ParseFrame(text, r.first))
      return bad("not a frame number 0.." + std::to_string(kMaxFrame));
    r.last = r.first;
    return r;
  }
  std::string_view last = text.substr(dash + 1);
  const std::size_t x = last.find('x');
  std::string_view step = "1";
  if (x != std::string_view::npos) {
    step = last.substr(x + 1);
    last = last.substr(0, x);
  }
  if (!ParseFrame(text.substr(0, dash), r.first) || !ParseFrame(last, r.last))
    return bad("the first and last frames must be whole numbers 0.." + std::to_string(kMaxFrame));
  if (!ParseFrame(step, r.step) || r.step < 1) return bad("the step must be a whole number >= 1");
  if (r.first > r.last) return bad("the first frame comes after the last");
  return r;
}

bool HasFrameField(std::string_view pattern) {
  bool any = false;
  ScanPattern(
      pattern, [&](int) { any = true; }, [](char) {});
  return any;
}

std::string ExpandFramePattern(std::string_view pattern, long frame) {
  std::string out;
  const std::string digits = std::to_string(frame);
  ScanPattern(
      pattern,
      [&](int width) {
        if (int(digits.size()) < width) out.append(std::size_t(width) - digits.size(), '0');
        out += digits;
      },
      [&](char c) { out += c; });
  return out;
}

}  // namespace lensmap
