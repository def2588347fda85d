#pragma once
// Range-checked numbers from JSON files (models, settings). nlohmann's get<int>() of 1e20 or of
// 2^40 silently wraps or is undefined, and its exceptions read "[json.exception.type_error.302]";
// these name the field, say what was found and the range allowed, and throw InputError.
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "core/util/error.hpp"

namespace graft::json_fields {

inline std::string describe(const nlohmann::json& v) {
  const std::string s = v.dump(-1, ' ', true, nlohmann::json::error_handler_t::replace);
  return s.size() > 40 ? s.substr(0, 40) + "..." : s;
}

// The member `key` of object `j`; `name` is its dotted name for messages.
inline const nlohmann::json& member(const nlohmann::json& j, const char* key, const std::string& name) {
  if (!j.is_object()) throw InputError(name.substr(0, name.rfind('.')) + " is not an object");
  const auto it = j.find(key);
  if (it == j.end()) throw InputError(name + " is missing");
  return *it;
}

// A number in [lo, hi]; `name` is the field's dotted name.
inline double number(const nlohmann::json& v, const std::string& name, double lo, double hi) {
  if (!v.is_number()) throw InputError(name + " is " + describe(v) + ", not a number");
  const double x = v.get<double>();
  if (!(x >= lo && x <= hi)) {
    throw InputError(name + " = " + describe(v) + " is out of range (" + nlohmann::json(lo).dump() + " to " +
                     nlohmann::json(hi).dump() + ")");
  }
  return x;
}

// An integer in [lo, hi] (a float with an integral value is accepted).
inline long long integer(const nlohmann::json& v, const std::string& name, long long lo, long long hi) {
  if (!v.is_number()) throw InputError(name + " is " + describe(v) + ", not an integer");
  if (v.is_number_unsigned()) {
    const auto u = v.get<unsigned long long>();
    if (u > static_cast<unsigned long long>(hi) || static_cast<long long>(u) < lo) {
      throw InputError(name + " = " + describe(v) + " is out of range (" + std::to_string(lo) + " to " +
                       std::to_string(hi) + ")");
    }
    return static_cast<long long>(u);
  }
  if (v.is_number_integer()) {
    const auto x = v.get<long long>();
    if (x < lo || x > hi) {
      throw InputError(name + " = " + describe(v) + " is out of range (" + std::to_string(lo) + " to " +
                       std::to_string(hi) + ")");
    }
    return x;
  }
  const double d = v.get<double>();
  if (!(d >= static_cast<double>(lo) && d <= static_cast<double>(hi))) {
    throw InputError(name + " = " + describe(v) + " is out of range (" + std::to_string(lo) + " to " +
                     std::to_string(hi) + ")");
  }
  if (d != std::floor(d)) throw InputError(name + " = " + describe(v) + " is not an integer");
  return static_cast<long long>(d);
}

inline int integer_field(const nlohmann::json& j, const char* key, const std::string& name, int lo, int hi) {
  return static_cast<int>(integer(member(j, key, name), name, lo, hi));
}

inline double number_field(const nlohmann::json& j, const char* key, const std::string& name, double lo, double hi) {
  return number(member(j, key, name), name, lo, hi);
}

inline bool boolean(const nlohmann::json& v, const std::string& name) {
  if (!v.is_boolean()) throw InputError(name + " is " + describe(v) + ", not true or false");
  return v.get<bool>();
}

inline std::string text(const nlohmann::json& v, const std::string& name) {
  if (!v.is_string()) throw InputError(name + " is " + describe(v) + ", not a string");
  return v.get<std::string>();
}

inline const nlohmann::json& array(const nlohmann::json& v, const std::string& name) {
  if (!v.is_array()) throw InputError(name + " is " + describe(v) + ", not a list");
  return v;
}

// JSON output: text Graft did not check itself (a file name is any bytes) is written with
// invalid UTF-8 replaced, where nlohmann's dump() would throw type_error 316 and lose the file.
inline std::string dump(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace graft::json_fields
