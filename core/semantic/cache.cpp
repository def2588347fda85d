#include "core/semantic/cache.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "core/util/atomic_file.hpp"
#include "core/util/byte_record.hpp"
#include "core/util/error.hpp"
#include "core/util/read_file.hpp"

namespace graft::semantic {
namespace {

constexpr char kMagic[8] = {'G', 'R', 'F', 'T', 'D', 'S', 'C', '\n'};

}  // namespace

std::uint64_t descriptor_key(const Mesh& mesh, geodesic::Method method) {
  Fnv1a f;
  f.value(kCacheFormatVersion);
  f.value(static_cast<int>(method));
  const TriMesh& tri = mesh.tri();
  f.value(tri.n_vertices());
  for (auto vh : tri.vertices()) f.value(tri.point(vh));
  f.value(tri.n_faces());
  for (auto fh : tri.faces()) {
    for (auto vh : tri.fv_range(fh)) f.value(vh.idx());
    f.value(mesh.face_label(fh.idx()));
  }
  for (const auto& name : mesh.label_names()) {
    f.bytes(name.data(), name.size());
    f.value('\0');
  }
  return f.h;
}

fs::path default_cache_dir() {
  if (const char* env = std::getenv("GRAFT_CACHE_DIR"); env && *env) return env;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return fs::path(xdg) / "graft" / "descriptors";
  if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache" / "graft" / "descriptors";
  return fs::temp_directory_path() / "graft-cache" / "descriptors";
}

DescriptorCache::DescriptorCache(fs::path dir) : dir_(std::move(dir)) {}

fs::path DescriptorCache::file_for(std::uint64_t key) const {
  char name[32];
  std::snprintf(name, sizeof name, "%016llx.gdsc", static_cast<unsigned long long>(key));
  return dir_ / name;
}

std::optional<Descriptor> DescriptorCache::load(std::uint64_t key, int num_vertices) const {
  const fs::path file = file_for(key);
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(file, ec))) return std::nullopt;
  // Whatever sits at the entry's name (a folder, a FIFO, an unreadable file) is a miss: the
  // descriptor is recomputed, never an error and never a hang.
  std::string data;
  try {
    data = read_regular_file(file);
  } catch (const InputError& e) {
    spdlog::info("descriptor cache: {}; recomputing", e.what());
    return std::nullopt;
  }
  std::size_t pos = 0;
  auto reject = [&](const char* why) {
    spdlog::info("descriptor cache {}: {}; recomputing", file.string(), why);
    return std::nullopt;
  };
  if (data.size() < sizeof kMagic + 8 || std::memcmp(data.data(), kMagic, sizeof kMagic) != 0)
    return reject("not a cache file");
  pos = sizeof kMagic;
  std::uint32_t version = 0;
  std::uint64_t stored_key = 0;
  std::int32_t rows = 0, cols = 0;
  double area = 0;
  if (!get_value(data, pos, version) || version != kCacheFormatVersion) return reject("another format version");
  if (!get_value(data, pos, stored_key) || stored_key != key) return reject("another key");
  if (!get_value(data, pos, rows) || !get_value(data, pos, cols) || !get_value(data, pos, area) ||
      rows != num_vertices || rows < 0 || cols < 0 || static_cast<std::size_t>(cols) > (data.size() - pos) / 4) {
    return reject("wrong size");
  }
  Descriptor d;
  d.area = area;
  for (int l = 0; l < cols; ++l) {
    std::uint32_t len = 0;
    if (!get_value(data, pos, len) || pos + len > data.size()) return reject("truncated");
    d.labels.emplace_back(data.data() + pos, len);
    pos += len;
  }
  const std::size_t payload = static_cast<std::size_t>(rows) * cols * sizeof(double);
  if (pos + payload + sizeof(std::uint64_t) != data.size()) return reject("truncated");
  if (rows == 0 || cols == 0) return reject("no distances");  // nothing a labeled mesh can have
  d.distance.resize(rows, cols);
  std::memcpy(d.distance.data(), data.data() + pos, payload);
  Fnv1a check;
  check.bytes(data.data(), pos + payload);
  std::uint64_t sum = 0;
  pos += payload;
  get_value(data, pos, sum);
  if (sum != check.h) return reject("checksum mismatch (corrupt)");
  // The checksum catches accidents, not a crafted file: the values must still be distances.
  if (!(std::isfinite(d.area) && d.area >= 0)) return reject("area out of range");
  for (Eigen::Index k = 0; k < d.distance.size(); ++k) {
    if (!(d.distance.data()[k] >= 0)) return reject("a distance out of range (negative or NaN)");
  }
  return d;
}

void DescriptorCache::store(std::uint64_t key, const Descriptor& d) const {
  std::string out;
  out.append(kMagic, sizeof kMagic);
  put_value(out, kCacheFormatVersion);
  put_value(out, key);
  put_value(out, static_cast<std::int32_t>(d.num_vertices()));
  put_value(out, static_cast<std::int32_t>(d.num_labels()));
  put_value(out, d.area);
  for (const auto& name : d.labels) {
    put_value(out, static_cast<std::uint32_t>(name.size()));
    out += name;
  }
  out.append(reinterpret_cast<const char*>(d.distance.data()), d.distance.size() * sizeof(double));
  Fnv1a check;
  check.bytes(out.data(), out.size());
  put_value(out, check.h);
  try {
    std::error_code ec;
    fs::create_directories(dir_, ec);
    write_file_atomically(
        file_for(key), [&](std::ostream& o) { o.write(out.data(), static_cast<std::streamsize>(out.size())); }, true);
  } catch (const std::exception& e) {
    spdlog::warn("cannot write the descriptor cache: {}", e.what());
  }
}

}  // namespace graft::semantic
