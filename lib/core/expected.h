// lensmap — a minimal result type: library code returns errors, only cmd/ prints or exits.
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace lensmap {

// A user-facing error. `message` is complete and self-contained: it names the file, the place
// (line, column, JSON path) and what is wrong, so cmd/ can print it as is.
struct Error {
  std::string message;
};

// Either a value or an Error. Deliberately small (std::expected is C++23).
template <class T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : v_(std::move(value)) {}
  Expected(Error error) : v_(std::move(error)) {}

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & { return std::get<0>(v_); }
  const T& value() const& { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  const Error& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, Error> v_;
};

// For operations with no value.
struct Ok {};
using Status = Expected<Ok>;
inline Status OkStatus() {
  return Ok{};
}

}  // namespace lensmap
