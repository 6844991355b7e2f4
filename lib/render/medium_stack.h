// lensmap render — the medium stack: the glass objects a ray is inside, innermost last, kept by
// both renderers (the rasterizer's series of lenses and the exact reference).
#pragma once

#include <array>
#include <cstdint>

namespace lensmap::render {

// An object is on the stack at most once, since a closed surface is entered and left in turn:
// Push ignores an object already on it (and a full stack), Remove drops the object's one entry
// and keeps the others in order (an object left while inside another that was entered after
// it: overlapping glass), and ignores an object not on it.
template <int N>
class MediumStack {
 public:
  int size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool Contains(std::int32_t o) const {
    for (int i = 0; i < size_; ++i)
      if (object_[i] == o) return true;
    return false;
  }
  // The innermost object, -1 outside every object.
  std::int32_t Top() const { return size_ > 0 ? object_[size_ - 1] : -1; }
  void Push(std::int32_t o) {
    if (size_ < N && !Contains(o)) object_[size_++] = o;
  }
  void Remove(std::int32_t o) {
    int at = 0;
    while (at < size_ && object_[at] != o) ++at;
    if (at == size_) return;
    for (int j = at; j + 1 < size_; ++j) object_[j] = object_[j + 1];
    --size_;
  }
  // A ray crossing object o's surface: a front face enters it, a back face leaves it.
  void Cross(std::int32_t o, bool back) { back ? Remove(o) : Push(o); }

 private:
  std::array<std::int32_t, N> object_{};
  int size_ = 0;
};

}  // namespace lensmap::render
