// lensmap core — frame sequences: frame ranges and output-name patterns (Nuke's and Houdini's
// '#', not oiiotool's four digits per '#').
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/expected.h"

namespace lensmap {

inline constexpr long kMaxFrame = 999'999'999;

// Frames first, first + step, ... up to last (inclusive), 0 <= first <= last <= kMaxFrame.
struct FrameRange {
  long first = 1, last = 1, step = 1;
  long count() const { return (last - first) / step + 1; }
  long at(long i) const { return first + i * step; }
  std::vector<long> Frames() const;
};

// "N", "A-B" or "A-BxSTEP" (whole numbers, 0 <= A <= B <= kMaxFrame, STEP >= 1). Errors say
// what is wrong with the text.
Expected<FrameRange> ParseFrameRange(std::string_view text);

// Whether `pattern` holds a frame field: a run of '#' or '@' (one digit each), or printf's %d /
// %0Nd (N up to 12).
bool HasFrameField(std::string_view pattern);

// `pattern` with every frame field replaced by `frame`, zero-padded to the field's width
// ("out.####.exr", 7 -> "out.0007.exr"; "#" -> "7"; "@@" -> "07"; "%03d" -> "007"; wider frames
// keep their digits) and "%%" by "%"; other text as it is.
std::string ExpandFramePattern(std::string_view pattern, long frame);

}  // namespace lensmap
