// lensmap scenefile — a view of one JSON value of a scene file with its path, for located
// messages, and the typed reads of the parser (lib/scenefile/*.cpp; not part of the API).
#pragma once

#include <nlohmann/json.hpp>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>

#include "core/expected.h"
#include "core/files.h"
#include "core/json_locate.h"
#include "envmap/transform.h"

namespace lensmap::scenefile::detail {

using nlohmann::json;

// Thrown inside the parser only; LoadScene turns it into an Error.
struct ParseFailure {
  std::vector<JsonStep> path;
  std::string message;
};

// A view of one JSON value with its path, for located messages.
class Node {
 public:
  Node(const json& j, std::vector<JsonStep> path) : j_(j), path_(std::move(path)) {}

  const json& raw() const { return j_; }
  const std::vector<JsonStep>& path() const { return path_; }
  [[noreturn]] void Fail(const std::string& message) const { throw ParseFailure{path_, message}; }

  Node Child(const std::string& key) const {
    if (!Has(key)) Fail("missing \"" + key + "\"");
    auto p = path_;
    p.emplace_back(key);
    return Node(j_.at(key), std::move(p));
  }
  Node Element(std::size_t i) const {
    auto p = path_;
    p.emplace_back(i);
    return Node(j_.at(i), std::move(p));
  }
  bool Has(const std::string& key) const { return j_.is_object() && j_.contains(key); }

  // An object whose keys are all in `allowed`.
  const Node& Object(std::initializer_list<const char*> allowed) const {
    if (!j_.is_object()) Fail("expected an object, got " + std::string(j_.type_name()));
    for (const auto& [key, value] : j_.items()) {
      bool ok = false;
      for (const char* a : allowed) ok = ok || key == a;
      if (!ok) {
        std::string names;
        for (const char* a : allowed) names += std::string(names.empty() ? "" : ", ") + a;
        auto p = path_;
        p.emplace_back(key);
        throw ParseFailure{p, "unknown field \"" + key + "\" (expected one of: " + names + ")"};
      }
    }
    return *this;
  }

  double Number() const {
    if (!j_.is_number()) Fail("expected a number, got " + std::string(j_.type_name()));
    const double v = j_.get<double>();
    if (!std::isfinite(v)) Fail("expected a finite number");
    return v;
  }
  double Number(double lo, double hi, bool lo_open = false) const {
    const double v = Number();
    if (v < lo || v > hi || (lo_open && v == lo)) {
      std::ostringstream s;
      s << "expected a number in " << (lo_open ? "(" : "[") << lo << ", " << hi << "], got " << v;
      Fail(s.str());
    }
    return v;
  }
  int Integer(long long lo, long long hi) const {
    if (!j_.is_number_integer() &&
        !(j_.is_number() && std::floor(j_.get<double>()) == j_.get<double>()))
      Fail("expected a whole number, got " + j_.dump());
    const double v = j_.get<double>();
    if (v < double(lo) || v > double(hi))
      Fail("expected a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) +
           "], got " + j_.dump());
    return int(v);
  }
  std::string String() const {
    if (!j_.is_string()) Fail("expected a string, got " + std::string(j_.type_name()));
    return j_.get<std::string>();
  }
  bool Bool() const {
    if (!j_.is_boolean()) Fail("expected true or false");
    return j_.get<bool>();
  }
  std::vector<double> Numbers(std::size_t n) const {
    if (!j_.is_array() || j_.size() != n)
      Fail("expected an array of " + std::to_string(n) + " numbers");
    std::vector<double> v;
    for (std::size_t i = 0; i < n; ++i) v.push_back(Element(i).Number());
    return v;
  }
  glm::dvec3 Vec3() const {
    const auto v = Numbers(3);
    return {v[0], v[1], v[2]};
  }
  // A file name, resolved against `base`. A NUL (\u0000) would cut the name short.
  std::filesystem::path File(const std::filesystem::path& base) const {
    const std::string name = String();
    if (name.find('\0') != std::string::npos)
      Fail("a file name must not hold a NUL character (\\u0000)");
    return base / name;
  }
  // The same, for a file that is read: it must exist and be a file (core/files.h).
  std::filesystem::path InputFile(const std::filesystem::path& base, const char* what) const {
    std::filesystem::path file = File(base);
    if (Status st = CheckInputFile(file, what); !st) Fail(st.error().message);
    return file;
  }

 private:
  const json& j_;
  std::vector<JsonStep> path_;
};

inline double Opt(const Node& n, const char* key, double def, double lo, double hi,
                  bool lo_open = false) {
  return n.Has(key) ? n.Child(key).Number(lo, hi, lo_open) : def;
}
inline int OptInt(const Node& n, const char* key, int def, long long lo, long long hi) {
  return n.Has(key) ? n.Child(key).Integer(lo, hi) : def;
}
inline glm::vec3 OptColor(const Node& n, const char* key, glm::vec3 def) {
  if (!n.Has(key)) return def;
  const Node c = n.Child(key);
  const auto v = c.Numbers(3);
  for (double x : v)
    if (x < 0) c.Fail("colour components must be >= 0");
  return glm::vec3(float(v[0]), float(v[1]), float(v[2]));
}

// A rotation [x, y, z, degrees].
inline glm::dmat3 Rotation(const Node& n) {
  const auto v = n.Numbers(4);
  auto m = envmap::RotationMatrix({v[0], v[1], v[2]}, v[3]);
  if (!m) n.Fail("the rotation axis must not be zero");
  return *m;
}

}  // namespace lensmap::scenefile::detail
