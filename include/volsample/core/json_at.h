// Strict reading of JSON input (scene files, the renderer's blocks): a value
// with its key path, so every error names the key it is about, e.g.
// "objects[2].radius: must be positive (got -1)". Unknown keys are errors.
// parseJsonText reads the text itself, in linear time, with a nesting limit.
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/core/math.h"

namespace vs {

/// The DOM of JSON text, in time linear in its length. Throws vs::Error
/// "invalid JSON: ..." with the line and column of a syntax error (and of an
/// out-of-range number such as 1e999), or "invalid JSON: nested more than
/// maxDepth levels deep" when arrays and objects nest deeper (copying and
/// printing a DOM recurse), where json::parse would see the same point.
///
/// With `stream`, the elements of the top-level object's array `stream->key`
/// are handed to stream->element one at a time as each is read, and that
/// array stays empty in the DOM, so a long list is never held whole. At every
/// occurrence of the key (a later duplicate replaces the earlier value, as in
/// the DOM) stream->begin is called with the DOM so far (every earlier key is
/// complete in it), or with null when the value is not an array; when begin
/// returns false the array is kept in the DOM as usual. element must not
/// throw (keep its errors for later): the text's own errors still come first.
struct JsonArrayStream {
  std::string key;
  std::function<bool(const nlohmann::json* rootSoFar)> begin;
  std::function<void(nlohmann::json&& element, std::size_t index)> element;
};
nlohmann::json parseJsonText(const std::string& text, int maxDepth,
                             JsonArrayStream* stream = nullptr);

class JsonAt {
 public:
  JsonAt(const nlohmann::json& j, std::string path) : j_(j), path_(std::move(path)) {}

  const nlohmann::json& raw() const { return j_; }
  const std::string& path() const { return path_; }

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(fmt::format("{}: {}", path_.empty() ? "(top level)" : path_, what));
  }

  /// Must be an object whose keys are all in `allowed`.
  void requireObject(const std::set<std::string>& allowed) const {
    if (!j_.is_object()) fail(fmt::format("must be an object, got {}", j_.type_name()));
    for (const auto& [key, value] : j_.items()) {
      if (!allowed.count(key)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        throw Error(fmt::format("{}: unknown key (allowed here: {})", child(key), list));
      }
    }
  }

  bool has(const std::string& key) const { return j_.is_object() && j_.contains(key); }
  JsonAt at(const std::string& key) const {
    if (!has(key)) fail(fmt::format("missing required key '{}'", key));
    return JsonAt(j_.at(key), child(key));
  }
  JsonAt at(std::size_t i) const { return JsonAt(j_.at(i), fmt::format("{}[{}]", path_, i)); }

  double number() const {
    if (!j_.is_number()) fail(fmt::format("must be a number, got {}", j_.type_name()));
    const double v = j_.get<double>();
    if (!std::isfinite(v)) fail(fmt::format("must be finite (got {})", v));
    return v;
  }
  double positive() const {
    const double v = number();
    if (!(v > 0.0)) fail(fmt::format("must be positive (got {:g})", v));
    return v;
  }
  double nonNegative() const {
    const double v = number();
    if (v < 0.0) fail(fmt::format("must not be negative (got {:g})", v));
    return v;
  }
  double inRange(double lo, double hi) const {
    const double v = number();
    if (v < lo || v > hi) fail(fmt::format("must be in [{:g}, {:g}] (got {:g})", lo, hi, v));
    return v;
  }
  std::int64_t integer() const {
    if (j_.is_number_unsigned()) {
      // Above INT64_MAX an unsigned JSON integer has no int64 value.
      const std::uint64_t u = j_.get<std::uint64_t>();
      if (u > std::uint64_t(std::numeric_limits<std::int64_t>::max()))
        fail(fmt::format("is out of range for an integer (got {})", j_.dump()));
      return std::int64_t(u);
    }
    if (j_.is_number_integer()) return j_.get<std::int64_t>();
    const double v = number();
    if (std::floor(v) != v) fail(fmt::format("must be an integer, got {}", j_.dump()));
    // Casting a double outside int64's range is undefined behaviour (a fuzz finding):
    // refuse it by name first. 2^63 is exact in a double; INT64_MAX is not.
    if (!(v >= -0x1p63 && v < 0x1p63))
      fail(fmt::format("is out of range for an integer (got {})", j_.dump()));
    return static_cast<std::int64_t>(v);
  }
  long long integer(long long lo, long long hi) const {
    const double v = number();
    if (std::floor(v) != v) fail(fmt::format("must be an integer, got {}", j_.dump()));
    if (v < double(lo) || v > double(hi))
      fail(fmt::format("must be an integer in [{}, {}] (got {})", lo, hi, j_.dump()));
    return static_cast<long long>(v);
  }
  bool boolean() const {
    if (!j_.is_boolean()) fail(fmt::format("must be true or false, got {}", j_.dump()));
    return j_.get<bool>();
  }
  std::string string() const {
    if (!j_.is_string()) fail(fmt::format("must be a string, got {}", j_.type_name()));
    return j_.get<std::string>();
  }
  std::size_t arraySize() const {
    if (!j_.is_array()) fail(fmt::format("must be an array, got {}", j_.type_name()));
    return j_.size();
  }
  Vec3 vec3() const {
    if (arraySize() != 3) fail(fmt::format("must be an array of 3 numbers, got {}", j_.dump()));
    return Vec3(at(0).number(), at(1).number(), at(2).number());
  }
  /// Three numbers in [0, 1] (a colour).
  Vec3 color() const {
    const Vec3 c = vec3();
    for (int a = 0; a < 3; ++a) at(a).inRange(0.0, 1.0);
    return c;
  }
  std::vector<Vec3> vec3List(std::size_t minCount) const {
    const std::size_t n = arraySize();
    if (n < minCount) fail(fmt::format("needs at least {} points (got {})", minCount, n));
    std::vector<Vec3> out;
    for (std::size_t i = 0; i < n; ++i) out.push_back(at(i).vec3());
    return out;
  }

  std::string child(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }

 private:
  const nlohmann::json& j_;
  std::string path_;
};

}  // namespace vs
