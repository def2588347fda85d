#pragma once
// The pieces of a binary cache record: a 64-bit FNV-1a hash (keys and checksums) and plain
// values appended to and read back from a byte string. Host byte order: the records are caches
// of this machine, never exchanged (a record of another layout fails its checksum or key).
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace graft {

struct Fnv1a {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 1099511628211ull;
    }
  }
  template <class T>
  void value(const T& v) {
    bytes(&v, sizeof v);
  }
};

template <class T>
void put_value(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// A count, then the values.
template <class T>
void put_values(std::string& out, const std::vector<T>& v) {
  put_value(out, static_cast<std::uint64_t>(v.size()));
  if (!v.empty()) out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

// False (and `v` untouched) when the record ends first.
template <class T>
bool get_value(const std::string& in, std::size_t& pos, T& v) {
  if (pos > in.size() || in.size() - pos < sizeof v) return false;
  std::memcpy(&v, in.data() + pos, sizeof v);
  pos += sizeof v;
  return true;
}

// False when the count runs past the record's end (a corrupt count never allocates).
template <class T>
bool get_values(const std::string& in, std::size_t& pos, std::vector<T>& v) {
  std::uint64_t n = 0;
  if (!get_value(in, pos, n) || n > (in.size() - pos) / sizeof(T)) return false;
  v.resize(static_cast<std::size_t>(n));
  if (n > 0) std::memcpy(v.data(), in.data() + pos, v.size() * sizeof(T));
  pos += v.size() * sizeof(T);
  return true;
}

}  // namespace graft
