#include "fuzz/harness.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "app/gui/replay_script.hpp"
#include "app/gui/settings.hpp"
#include "core/correspond/model.hpp"
#include "core/label/model.hpp"
#include "core/mesh/io.hpp"
#include "core/semantic/cache.hpp"
#include "core/semantic/store.hpp"
#include "core/util/error.hpp"

namespace graft::fuzz {
namespace {

namespace fs = std::filesystem;

// The readers take paths: each input is written to a file in a folder of this process's own
// (in memory when /dev/shm exists, so that a run is not bound by the disk).
const fs::path& work_dir() {
  static const fs::path dir = [] {
    std::error_code ec;
    const fs::path base = fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
    const fs::path d = base / ("graft-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    spdlog::set_level(spdlog::level::off);  // the readers' warnings are not findings
    return d;
  }();
  return dir;
}

fs::path put(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const fs::path p = work_dir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p;
}

template <class F>
void expect_input_errors_only(F&& f) {
  try {
    f();
  } catch (const InputError&) {
    // The one acceptable failure: a message for the user.
  }
}

// The whole load of a mesh: parsing, repair, OpenMesh, topology checks, and a round trip through
// the writer of the same format when it loads.
template <const char* Ext>
void mesh(const std::uint8_t* data, std::size_t size) {
  const fs::path p = put(std::string("input") + Ext, data, size);
  expect_input_errors_only([&] {
    LoadOptions o;
    o.load_labels = false;
    const Mesh m = load_mesh(p, o);
    save_mesh(m, work_dir() / (std::string("again") + Ext));
    load_mesh(work_dir() / (std::string("again") + Ext), o);
  });
}
constexpr char kOff[] = ".off", kObj[] = ".obj", kPly[] = ".ply", kStl[] = ".stl";

// The first byte sizes the mesh the labels are for (1 to 64 faces); the rest is the file.
void psb_labels(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return;
  const fs::path p = put("m_labels.txt", data + 1, size - 1);
  expect_input_errors_only([&] { read_psb_labels(p, 1 + data[0] % 64); });
}

// The first byte sizes the mesh; the rest is the .seg file, then, after a line "%%", its .names.
void seg_labels(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  const std::size_t cut = text.find("\n%%\n");
  const std::string seg = text.substr(0, cut);
  const fs::path p = put("m.seg", reinterpret_cast<const std::uint8_t*>(seg.data()), seg.size());
  std::error_code ec;
  fs::remove(work_dir() / "m.seg.names", ec);
  if (cut != std::string::npos) {
    const std::string names = text.substr(cut + 4);
    put("m.seg.names", reinterpret_cast<const std::uint8_t*>(names.data()), names.size());
  }
  expect_input_errors_only([&] { read_seg_labels(p, 1 + data[0] % 16); });
}

// The first byte sizes the mesh (1 to 256 vertices).
void selection(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return;
  const fs::path p = put("s.txt", data + 1, size - 1);
  expect_input_errors_only([&] { read_selection(p, 1 + data[0]); });
}

// A cache entry is looked up by its key and the mesh's vertex count; the harness takes both from
// the entry itself and repairs its checksum (FNV-1a over all but the last 8 bytes), so that the
// fuzzer reaches the checks after it. A bad entry must be a miss, never an exception.
void cache_entry(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  std::uint64_t key = 0;
  std::int32_t rows = 0;
  if (bytes.size() >= 20) std::memcpy(&key, bytes.data() + 12, 8);
  if (bytes.size() >= 24) std::memcpy(&rows, bytes.data() + 20, 4);
  if (bytes.size() >= 8 + 8 && (bytes[0] & 1) == 0) {
    std::uint64_t h = 1469598103934665603ull;
    for (std::size_t i = 0; i + 8 < bytes.size(); ++i) {
      h ^= static_cast<unsigned char>(bytes[i]);
      h *= 1099511628211ull;
    }
    std::memcpy(bytes.data() + bytes.size() - 8, &h, 8);
  }
  const semantic::DescriptorCache cache(work_dir() / "cache");
  std::error_code ec;
  fs::create_directories(cache.dir(), ec);
  put("cache/" + cache.file_for(key).filename().string(), reinterpret_cast<const std::uint8_t*>(bytes.data()),
      bytes.size());
  const auto d = cache.load(key, rows);
  if (d && (d->distance.rows() != rows || d->distance.cols() != static_cast<int>(d->labels.size()))) std::abort();
  fs::remove(cache.file_for(key), ec);
}

// A store segment (core/semantic/store_format.cpp), read from memory as the store maps it. Unless
// its size is odd, the harness sets the header's method and size and repairs the entries', the
// table's and the header's checksums, so that the fuzzer reaches the checks behind them. Damage
// must drop entries, never throw or crash, and what is kept must be safe to scan.
void store_segment(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint64_t> buffer(size / 8 + 1, 0);
  char* p = reinterpret_cast<char*>(buffer.data());
  std::memcpy(p, data, size);
  if (size >= 64 && size % 2 == 0) {
    const std::uint64_t method = static_cast<std::uint64_t>(geodesic::Method::Heat), total = size;
    std::memcpy(p + 24, &method, 8);
    std::memcpy(p + 32, &total, 8);
    std::uint32_t count = 0;
    std::memcpy(&count, p + 12, 4);
    const std::size_t rows = std::min<std::size_t>(count, (size - 64) / 24);
    for (std::size_t i = 0; i < rows; ++i) {
      std::uint64_t off = 0, len = 0;
      std::memcpy(&off, p + 64 + 24 * i, 8);
      std::memcpy(&len, p + 64 + 24 * i + 8, 8);
      if (off > size || len > size - off) continue;
      const std::uint64_t sum = semantic::store_checksum(p + off, len);
      std::memcpy(p + 64 + 24 * i + 16, &sum, 8);
    }
    if (rows == count) {
      const std::uint64_t sum = semantic::store_checksum(p + 64, 24 * rows);
      std::memcpy(p + 40, &sum, 8);
    }
    std::memset(p + 56, 0, 8);
    const std::uint64_t head = semantic::store_checksum(p, 64);
    std::memcpy(p + 56, &head, 8);
  }
  std::uint64_t sequence = 0;
  int rejected = 0;
  std::string why;
  const auto meshes = semantic::decode_store_segment(p, size, geodesic::Method::Heat, &sequence, &rejected, &why);
  for (const auto& m : meshes) {
    // What the query reads: every neighbour and every value.
    for (int v = 0; v < m.num_vertices; ++v) {
      for (int k = m.adjacency_offset[v]; k < m.adjacency_offset[v + 1]; ++k) {
        if (m.adjacency[k] < 0 || m.adjacency[k] >= m.num_vertices) std::abort();
      }
    }
    for (std::size_t k = 0; k < m.labels.size() * static_cast<std::size_t>(m.num_vertices); ++k) {
      if (!(m.values[k] <= m.far)) std::abort();
    }
  }
}

void model(const std::uint8_t* data, std::size_t size) {
  const fs::path p = put("model.json", data, size);
  expect_input_errors_only([&] { label::load_model(p); });
}

// The correspondence model file. Each input is read twice: as it is, and with its last 8 bytes
// replaced by the FNV-1a checksum of the bytes before them, so that a mutated header or weight
// reaches the parser instead of stopping at the checksum. What loads must hold what the network
// and the map rely on without checking again.
void correspond_model(const std::uint8_t* data, std::size_t size) {
  auto check = [](const fs::path& p) {
    const correspond::CorrespondModel m = correspond::load_correspond_model(p);
    const auto expected = correspond::expected_weight_shapes(m.shape);
    if (expected.size() != m.weights.size()) std::abort();
    for (std::size_t i = 0; i < expected.size(); ++i) {
      std::size_t count = 1;
      for (auto d : m.weights[i].shape) count *= static_cast<std::size_t>(d);
      if (expected[i].second != m.weights[i].shape || count != m.weights[i].data.size()) std::abort();
    }
    const int n = m.reference.num_vertices();
    if (n != m.shape.reference_vertices) std::abort();
    for (const Tri& t : m.reference.faces)
      for (int v : t)
        if (v < 0 || v >= n) std::abort();
  };
  expect_input_errors_only([&] { check(put("model.gcm", data, size)); });
  if (size < 8) return;
  std::vector<std::uint8_t> fixed(data, data + size);
  const std::uint64_t sum = correspond::fnv1a64(fixed.data(), size - 8);
  std::memcpy(fixed.data() + size - 8, &sum, 8);
  expect_input_errors_only([&] { check(put("model_fixed.gcm", fixed.data(), size)); });
}

// Settings never fail: a bad file is the defaults and a warning.
void settings(const std::uint8_t* data, std::size_t size) {
  const fs::path p = put("settings.json", data, size);
  std::string warning;
  const gui::Settings s = gui::load_settings(p, &warning);
  if (s.window_width < 320 || s.window_height < 240 || s.iterations < 0 || s.iterations > gui::kMaxSwapIterations ||
      !(s.brush_fraction > 0))
    std::abort();
}

// Every line of the script is checked as the replay checks it, and the whole input also as a
// screenshot name (which must never lead out of its folder).
void replay_script(const std::uint8_t* data, std::size_t size) {
  const fs::path p = put("script.txt", data, size);
  expect_input_errors_only([&] {
    for (const auto& line : gui::read_replay_script(p)) {
      expect_input_errors_only([&] { gui::check_replay_line(line.text); });
    }
  });
  expect_input_errors_only([&] {
    const fs::path shot = gui::screenshot_path("shots", std::string(reinterpret_cast<const char*>(data), size));
    for (const auto& part : shot.lexically_normal()) {
      if (part == "..") std::abort();
    }
  });
}

}  // namespace

const std::vector<Target>& targets() {
  static const std::vector<Target> all = {
      {"off", mesh<kOff>},
      {"obj", mesh<kObj>},
      {"ply", mesh<kPly>},
      {"stl", mesh<kStl>},
      {"psb_labels", psb_labels},
      {"seg_labels", seg_labels},
      {"selection", selection},
      {"cache_entry", cache_entry},
      {"store_segment", store_segment},
      {"model", model},
      {"correspond_model", correspond_model},
      {"settings", settings},
      {"replay_script", replay_script},
  };
  return all;
}

void remove_work_dir() {
  std::error_code ec;
  fs::remove_all(work_dir(), ec);
}

const Target* find_target(const std::string& name) {
  for (const auto& t : targets()) {
    if (name == t.name) return &t;
  }
  return nullptr;
}

}  // namespace graft::fuzz
