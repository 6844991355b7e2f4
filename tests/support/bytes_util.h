// lensmap tests — building binary files (PLY bodies, STL) byte by byte.
#pragma once

#include <algorithm>
#include <bit>
#include <cstring>
#include <string>

namespace lensmap::test {

// Little- or big-endian binary writer.
struct Bytes {
  std::string data;
  bool big = false;
  template <class T>
  Bytes& Put(T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof(T));
    data.append(reinterpret_cast<const char*>(b), sizeof(T));
    return *this;
  }
};

}  // namespace lensmap::test
