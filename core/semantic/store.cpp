#include "core/semantic/store.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <unordered_map>

#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "core/semantic/placement_frame.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"

namespace graft::semantic {
namespace {

struct StoreWriter {
  std::string out;
  template <class T>
  void put(const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void put_bytes(const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); }
  void put_string(const std::string& s) {
    put(static_cast<std::uint32_t>(s.size()));
    out += s;
  }
  void align() { out.append((8 - out.size() % 8) % 8, '\0'); }
};

std::uint64_t stamp_of(const fs::path& p, std::uint64_t h) {
  struct stat st {};
  std::uint64_t size = 0, ns = 0;
  if (::stat(p.c_str(), &st) == 0) {
    size = static_cast<std::uint64_t>(st.st_size) + 1;  // present, even if empty
    ns = static_cast<std::uint64_t>(st.st_mtim.tv_sec) * 1000000000ull + static_cast<std::uint64_t>(st.st_mtim.tv_nsec);
  }
  for (std::uint64_t v : {size, ns}) {
    h ^= v;
    h *= 0x100000001b3ull;
    h ^= h >> 29;
  }
  return h;
}

std::unique_ptr<tbb::global_control> store_thread_limit(int threads) {
  if (threads <= 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               static_cast<std::size_t>(threads));
}

const char* method_name(geodesic::Method m) { return m == geodesic::Method::Heat ? "heat" : "exact"; }

}  // namespace

std::uint64_t file_stamp(const fs::path& mesh_path) {
  const fs::path dir = mesh_path.parent_path();
  const std::string stem = mesh_path.stem().string();
  std::uint64_t h = 0xcbf29ce484222325ull;
  h = stamp_of(mesh_path, h);
  h = stamp_of(dir / (stem + "_labels.txt"), h);
  h = stamp_of(dir / (stem + ".seg"), h);
  h = stamp_of(dir / (stem + ".seg.names"), h);
  return h;
}

std::vector<std::int32_t> descriptor_cluster_order(const std::vector<const float*>& columns, int n) {
  std::vector<std::int32_t> order(static_cast<std::size_t>(std::max(n, 0)));
  for (int v = 0; v < n; ++v) order[static_cast<std::size_t>(v)] = v;
  // Explicit stack of [begin, end) ranges; every split point is a multiple of the cluster size, so
  // the leaves are whole clusters (the last one may be short).
  std::vector<std::pair<int, int>> todo{{0, n}};
  while (!todo.empty()) {
    const auto [b, e] = todo.back();
    todo.pop_back();
    if (e - b <= kStoreClusterSize) continue;
    std::size_t widest = 0;
    float width = -1.0f;
    for (std::size_t d = 0; d < columns.size(); ++d) {
      float lo = std::numeric_limits<float>::infinity(), hi = -lo;
      for (int i = b; i < e; ++i) {
        const float x = columns[d][order[static_cast<std::size_t>(i)]];
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }
      if (hi - lo > width) {
        width = hi - lo;
        widest = d;
      }
    }
    const int blocks = (e - b + kStoreClusterSize - 1) / kStoreClusterSize;
    const int mid = b + (blocks / 2) * kStoreClusterSize;
    if (!columns.empty() && width > 0.0f) {
      const float* col = columns[widest];
      // Ties by index: the same order on every run and every machine.
      std::nth_element(
          order.begin() + b, order.begin() + mid, order.begin() + e,
          [col](std::int32_t x, std::int32_t y) { return col[x] < col[y] || (col[x] == col[y] && x < y); });
    }
    todo.emplace_back(b, mid);
    todo.emplace_back(mid, e);
  }
  // Each cluster's vertices in increasing index: a query gathers a cluster's values column by
  // column, and ascending addresses share cache lines and prefetch (which cluster a vertex is in
  // is unchanged, and no answer depends on the order inside one).
  for (int b = 0; b < n; b += kStoreClusterSize) {
    std::sort(order.begin() + b, order.begin() + std::min(n, b + kStoreClusterSize));
  }
  return order;
}

// The record's arrays made, then every field written in file order: the mirror of
// decode_stored_mesh, which reads them in the same order.
// NOLINTNEXTLINE(readability-function-size): see above.
std::string encode_stored_mesh(const std::string& path, std::uint64_t stamp, std::uint64_t key, const Mesh* mesh,
                               const Descriptor* descriptor, StoredMesh::Status status, const std::string& message) {
  if (status == StoredMesh::Labeled && (!mesh || !descriptor)) status = StoredMesh::Broken;
  const int n = mesh ? mesh->num_vertices() : 0;
  // The label columns in key order; of two names with one key the later wins (aligned_descriptor's).
  std::vector<std::string> keys;
  if (status == StoredMesh::Labeled) {
    for (const auto& name : descriptor->labels) keys.push_back(label_key(name));
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  }
  const int labels = static_cast<int>(keys.size());
  Eigen::MatrixXf values(n, labels);
  std::vector<std::uint8_t> present(static_cast<std::size_t>(labels), 0);
  double far = 0.0;
  // The placement prior's: positions by vertex (then by slot, below) and the label frame, from
  // the same normalized distances as the values (only their zeros matter), as QueryIndex does.
  Eigen::MatrixX3d normalized;
  PlacementFrame frame;
  if (status == StoredMesh::Labeled) {
    const Eigen::MatrixXd aligned = aligned_descriptor(*descriptor, keys, kDefaultNormalization);
    frame = placement_frame(*mesh, aligned, labels, &normalized);
    for (long k = 0; k < aligned.size(); ++k) {
      if (!std::isfinite(aligned.data()[k])) continue;
      far = std::max(far, aligned.data()[k]);
      present[static_cast<std::size_t>(k / std::max(n, 1))] = 1;
    }
    values = aligned.cast<float>();
  }
  if (far <= 0.0) far = 1.0;  // also for unlabeled and broken entries: the checks want it positive
  for (long k = 0; k < values.size(); ++k) {
    if (!std::isfinite(values.data()[k])) values.data()[k] = static_cast<float>(far);
  }
  const int clusters = (n + kStoreClusterSize - 1) / kStoreClusterSize;
  std::vector<const float*> columns;
  for (int l = 0; l < labels; ++l) columns.push_back(values.col(l).data());
  const std::vector<std::int32_t> members = descriptor_cluster_order(columns, n);
  std::vector<std::int32_t> slot_of(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) slot_of[static_cast<std::size_t>(members[static_cast<std::size_t>(k)])] = k;
  Eigen::MatrixXf slotted(n, labels);
  for (int l = 0; l < labels; ++l) {
    for (int k = 0; k < n; ++k) slotted(k, l) = values(members[static_cast<std::size_t>(k)], l);
  }
  std::vector<float> lo(labels), hi(labels), clo(static_cast<std::size_t>(labels) * clusters),
      chi(static_cast<std::size_t>(labels) * clusters);
  for (int l = 0; l < labels; ++l) {
    const float* col = slotted.col(l).data();
    lo[l] = std::numeric_limits<float>::infinity();
    hi[l] = -std::numeric_limits<float>::infinity();
    for (int c = 0; c < clusters; ++c) {
      float a = std::numeric_limits<float>::infinity(), b = -a;
      for (int i = c * kStoreClusterSize; i < std::min(n, (c + 1) * kStoreClusterSize); ++i) {
        const float x = col[i];
        a = std::min(a, x);
        b = std::max(b, x);
      }
      clo[static_cast<std::size_t>(l) * clusters + c] = a;
      chi[static_cast<std::size_t>(l) * clusters + c] = b;
      lo[l] = std::min(lo[l], a);
      hi[l] = std::max(hi[l], b);
    }
  }
  std::vector<double> areas;
  std::vector<std::int32_t> offset(static_cast<std::size_t>(n) + 1, 0), adjacency;
  double total = 0.0;
  if (mesh) {
    const std::vector<double> by_vertex = vertex_areas(*mesh);
    for (double a : by_vertex) total += a;  // in vertex order: QueryIndex's sum, bit for bit
    // By slot: the sweep of a query takes a block's vertices together, and their areas share
    // cache lines (by vertex, each was a miss of its own).
    areas.resize(by_vertex.size());
    for (int k = 0; k < n; ++k)
      areas[static_cast<std::size_t>(k)] = by_vertex[static_cast<std::size_t>(members[static_cast<std::size_t>(k)])];
    // By slot, like the values: the neighbour lists of one cluster are one run, and the sweep of a
    // query walks a few clusters.
    const TriMesh& tri = mesh->tri();
    for (int k = 0; k < n; ++k) {
      for (auto w : tri.vv_range(TriMesh::VertexHandle(members[static_cast<std::size_t>(k)]))) {
        adjacency.push_back(slot_of[static_cast<std::size_t>(w.idx())]);
      }
      offset[static_cast<std::size_t>(k) + 1] = static_cast<std::int32_t>(adjacency.size());
    }
  }
  // By slot, like the values; float, as the query reads them (QueryIndex casts the same doubles).
  const int placed = status == StoredMesh::Labeled ? n : 0;
  Eigen::MatrixXf position(placed, 3);
  for (int k = 0; k < placed; ++k) position.row(k) = normalized.row(members[static_cast<std::size_t>(k)]).cast<float>();
  const int placed_clusters = (placed + kStoreClusterSize - 1) / kStoreClusterSize;
  std::vector<float> position_lo(3 * static_cast<std::size_t>(placed_clusters)),
      position_hi(3 * static_cast<std::size_t>(placed_clusters));
  {
    const float* const cols[3] = {position.col(0).data(), position.col(1).data(), position.col(2).data()};
    position_boxes(cols, placed, position_lo.data(), position_hi.data());
  }
  std::vector<std::uint32_t> part_count(frame.label.size());
  std::vector<double> frame_label, frame_part;
  for (std::size_t l = 0; l < frame.label.size(); ++l) {
    const PlacedPart& whole = frame.label[l];
    frame_label.insert(frame_label.end(), {whole.centroid.x(), whole.centroid.y(), whole.centroid.z(), whole.area});
    part_count[l] = static_cast<std::uint32_t>(frame.parts[l].size());
    for (const PlacedPart& q : frame.parts[l])
      frame_part.insert(frame_part.end(), {q.centroid.x(), q.centroid.y(), q.centroid.z(), q.area});
  }
  StoreWriter w;
  w.put(kStoreEntryMagic);
  w.put(stamp);
  w.put(key);
  w.put(static_cast<std::uint32_t>(status));
  w.put(static_cast<std::uint32_t>(n));
  w.put(static_cast<std::uint32_t>(mesh ? mesh->num_faces() : 0));
  w.put(static_cast<std::uint32_t>(labels));
  w.put_string(path);
  w.put_string(message);
  for (const auto& k : keys) w.put_string(k);
  w.align();
  w.put(static_cast<float>(far));
  w.put(static_cast<std::uint32_t>(clusters));
  w.put(total);
  w.put(static_cast<std::uint64_t>(adjacency.size()));
  w.put(static_cast<std::uint64_t>(frame_part.size() / 4));
  // Every array starts 8-byte aligned, as decode_stored_mesh maps them.
  w.put_bytes(areas.data(), areas.size() * sizeof(double));
  w.align();
  w.put_bytes(slotted.data(), static_cast<std::size_t>(slotted.size()) * sizeof(float));
  w.align();
  w.put_bytes(lo.data(), lo.size() * sizeof(float));
  w.align();
  w.put_bytes(hi.data(), hi.size() * sizeof(float));
  w.align();
  w.put_bytes(present.data(), present.size());
  w.align();
  w.put_bytes(members.data(), members.size() * sizeof(std::int32_t));
  w.align();
  w.put_bytes(slot_of.data(), slot_of.size() * sizeof(std::int32_t));
  w.align();
  w.put_bytes(clo.data(), clo.size() * sizeof(float));
  w.align();
  w.put_bytes(chi.data(), chi.size() * sizeof(float));
  w.align();
  w.put_bytes(offset.data(), offset.size() * sizeof(std::int32_t));
  w.align();
  w.put_bytes(adjacency.data(), adjacency.size() * sizeof(std::int32_t));
  w.align();
  w.put_bytes(position.data(), static_cast<std::size_t>(position.size()) * sizeof(float));
  w.align();
  w.put_bytes(position_lo.data(), position_lo.size() * sizeof(float));
  w.align();
  w.put_bytes(position_hi.data(), position_hi.size() * sizeof(float));
  w.align();
  w.put_bytes(part_count.data(), part_count.size() * sizeof(std::uint32_t));
  w.align();
  w.put_bytes(frame_label.data(), frame_label.size() * sizeof(double));
  w.align();
  w.put_bytes(frame_part.data(), frame_part.size() * sizeof(double));
  w.align();
  return std::move(w.out);
}

// A mapped segment file and the entries it holds.
struct Store::Segment {
  fs::path path;
  std::uint64_t sequence = 0;
  void* base = nullptr;
  std::size_t size = 0;
  std::vector<StoredMesh> meshes;
  std::size_t live_bytes = 0;
  int rejected = 0;  // entries that failed their checks: the segment is rewritten without them
  ~Segment() {
    if (base) ::munmap(base, size);
  }
};

namespace {

// Maps `path` read-only; the pages come from the page cache, so a warm open reads nothing.
bool map_segment_file(const fs::path& path, void** base, std::size_t* size, std::string* why) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    *why = "cannot open";
    return false;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    *why = "not a regular file";
    return false;
  }
  *size = static_cast<std::size_t>(st.st_size);
  *base = nullptr;
  if (*size > 0) {
    void* p = ::mmap(nullptr, *size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (p == MAP_FAILED) {
      ::close(fd);
      *why = "cannot map";
      return false;
    }
    *base = p;
  }
  ::close(fd);
  return true;
}

std::string segment_name(std::uint64_t seq) {
  char name[40];
  std::snprintf(name, sizeof name, "seg-%010llu.gst", static_cast<unsigned long long>(seq));
  return name;
}

}  // namespace

fs::path Store::folder_for(const fs::path& dir, const DatabaseOptions& options) {
  std::error_code ec;
  fs::path canonical = fs::weakly_canonical(fs::absolute(dir, ec), ec);
  if (canonical.empty()) canonical = dir;
  const std::string s = canonical.generic_string();
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  char name[64];
  std::snprintf(name, sizeof name, "store-%016llx-%s", static_cast<unsigned long long>(h), method_name(options.method));
  const fs::path cache = options.cache_dir.empty() ? default_cache_dir() : options.cache_dir;
  return cache / name;
}

Store Store::open(const fs::path& dir, const StoreOptions& options, StoreReport* report) {
  return load(dir, options, false, report);
}

Store Store::update(const fs::path& dir, const StoreOptions& options, StoreReport* report) {
  return load(dir, options, true, report);
}

// The opening in order (segments oldest first, each checked, then the index by path hash), marked
// below; every step can drop a damaged segment and say so in the report.
// NOLINTNEXTLINE(readability-function-size): see above.
Store Store::load(const fs::path& dir, const StoreOptions& options, bool index, StoreReport* report) {
  StoreReport local;
  StoreReport& rep = report ? *report : local;
  rep = StoreReport{};
  Store s;
  s.dir_ = dir;
  s.folder_ = folder_for(dir, options.database);
  const auto files = Database::scan(dir, &s.skipped_);
  if (files.empty()) throw InputError(dir.string() + ": no mesh files (.off .obj .ply .stl) in this folder");
  const auto guard = store_thread_limit(options.database.threads);

  // The segments, oldest first.
  std::vector<fs::path> seg_files;
  std::error_code ec;
  if (fs::is_directory(s.folder_, ec)) {
    for (fs::directory_iterator it(s.folder_, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (name.rfind("seg-", 0) == 0 && it->path().extension() == ".gst") seg_files.push_back(it->path());
    }
  }
  std::uint64_t next_seq = 1;
  std::vector<std::shared_ptr<Segment>> segments;
  std::vector<fs::path> damaged;
  for (const auto& path : seg_files) {
    // New segments are numbered past every file present, damaged ones included, so that a new
    // segment never takes the name of one about to be removed.
    next_seq = std::max<std::uint64_t>(next_seq, std::strtoull(path.stem().string().c_str() + 4, nullptr, 10) + 1);
    auto seg = std::make_shared<Segment>();
    seg->path = path;
    std::string why;
    if (!map_segment_file(path, &seg->base, &seg->size, &why)) {
      rep.notes.push_back(path.filename().string() + ": " + why);
      damaged.push_back(path);
      continue;
    }
    int rejected = 0;
    seg->meshes = decode_store_segment(static_cast<const char*>(seg->base), seg->size, options.database.method,
                                       &seg->sequence, &rejected, &why);
    rep.rejected += rejected;
    seg->rejected = rejected;
    if (!why.empty()) rep.notes.push_back(path.filename().string() + ": " + why);
    if (seg->meshes.empty()) {
      damaged.push_back(path);
      continue;
    }
    next_seq = std::max(next_seq, seg->sequence + 1);
    segments.push_back(std::move(seg));
  }
  std::sort(segments.begin(), segments.end(), [](const auto& a, const auto& b) { return a->sequence < b->sequence; });
  std::map<std::string, std::pair<Segment*, const StoredMesh*>> newest;
  for (const auto& seg : segments) {
    for (const auto& m : seg->meshes) newest[m.path] = {seg.get(), &m};
  }

  s.entries_.resize(files.size());
  std::vector<std::uint64_t> stamps(files.size());
  std::vector<std::string> rel(files.size());
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < files.size(); ++i) {
    s.entries_[i].path = files[i];
    rel[i] = files[i].lexically_relative(dir).generic_string();
    stamps[i] = file_stamp(files[i]);
    const auto it = newest.find(rel[i]);
    if (it != newest.end() && it->second.second->stamp == stamps[i]) {
      s.entries_[i].mesh = it->second.second;
      it->second.first->live_bytes += it->second.second->bytes;
      ++rep.kept;
    } else {
      todo.push_back(i);
    }
  }
  // Relative paths do not sort like the scan's paths ('/' against '-'), so they are looked up by hash.
  std::unordered_map<std::string, std::size_t> slot_of;
  for (std::size_t i = 0; i < files.size(); ++i) slot_of.emplace(rel[i], i);
  auto entry_of = [&](const std::string& path) -> Entry* {
    const auto it = slot_of.find(path);
    return it == slot_of.end() ? nullptr : &s.entries_[it->second];
  };
  for (const auto& [path, where] : newest) {
    (void)where;
    if (!entry_of(path)) ++rep.removed;
  }

  if (index) {
    fs::create_directories(s.folder_, ec);
    std::vector<std::string> pending;
    std::size_t pending_bytes = 0;
    auto flush = [&] {
      if (pending.empty()) return;
      const std::uint64_t seq = next_seq++;
      const fs::path path = s.folder_ / segment_name(seq);
      {
        // The entries' blobs go as soon as the segment's bytes hold them, and those as soon as they
        // are written, before the segment is mapped back: at most two copies of a segment in
        // memory at once, not three (peak memory of `graft index`).
        std::string bytes = encode_store_segment(seq, options.database.method, pending);
        std::vector<std::string>().swap(pending);
        write_file_atomically(
            path, [&](std::ostream& o) { o.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); }, true);
      }
      ++rep.segments_written;
      auto seg = std::make_shared<Segment>();
      seg->path = path;
      std::string why;
      int rejected = 0;
      if (!map_segment_file(path, &seg->base, &seg->size, &why)) throw InputError(path.string() + ": " + why);
      seg->meshes = decode_store_segment(static_cast<const char*>(seg->base), seg->size, options.database.method,
                                         &seg->sequence, &rejected, &why);
      if (rejected) throw InputError(path.string() + ": the segment just written does not read back (" + why + ")");
      for (const auto& m : seg->meshes) {
        if (Entry* e = entry_of(m.path)) {
          e->mesh = &m;
          seg->live_bytes += m.bytes;
        }
      }
      segments.push_back(std::move(seg));
      pending.clear();
      pending_bytes = 0;
    };
    std::unordered_map<std::string, const DatabaseEntry*> loaded;
    if (options.loaded) {
      for (const auto& e : options.loaded->entries()) loaded.emplace(e.path.string(), &e);
    }
    std::atomic<std::size_t> done{0};
    const std::size_t batch = static_cast<std::size_t>(std::max(1, options.batch));
    for (std::size_t b = 0; b < todo.size(); b += batch) {
      const std::size_t end = std::min(todo.size(), b + batch);
      std::vector<std::string> blobs(end - b);
      tbb::parallel_for(b, end, [&](std::size_t k) {
        const std::size_t i = todo[k];
        std::string blob;
        const auto it = loaded.find(files[i].string());
        if (it != loaded.end()) {
          const DatabaseEntry& e = *it->second;
          std::string warnings;
          for (const auto& w : e.warnings) warnings += w + "\n";
          if (!e.mesh) {
            blob = encode_stored_mesh(rel[i], stamps[i], 0, nullptr, nullptr, StoredMesh::Broken, e.error);
          } else if (e.descriptor) {
            blob = encode_stored_mesh(rel[i], stamps[i], descriptor_key(*e.mesh, options.database.method), e.mesh.get(),
                                      e.descriptor.get(), StoredMesh::Labeled, warnings);
          } else {
            blob = encode_stored_mesh(rel[i], stamps[i], 0, e.mesh.get(), nullptr, StoredMesh::Unlabeled, warnings);
          }
        } else
          try {
            const auto mesh = std::make_shared<Mesh>(load_mesh(files[i]));
            std::string warnings;
            for (const auto& w : mesh->warnings) warnings += w + "\n";
            if (mesh->has_labels()) {
              const auto d = cached_descriptor(*mesh, options.database);
              blob = encode_stored_mesh(rel[i], stamps[i], descriptor_key(*mesh, options.database.method), mesh.get(),
                                        d.get(), StoredMesh::Labeled, warnings);
            } else {
              blob = encode_stored_mesh(rel[i], stamps[i], 0, mesh.get(), nullptr, StoredMesh::Unlabeled, warnings);
            }
          } catch (const std::exception& ex) {
            blob = encode_stored_mesh(rel[i], stamps[i], 0, nullptr, nullptr, StoredMesh::Broken, ex.what());
          }
        blobs[k - b] = std::move(blob);
        const std::size_t n = ++done;
        if (options.database.progress) options.database.progress(n, todo.size(), files[i].filename().string());
      });
      for (std::size_t k = b; k < end; ++k) {
        rep.indexed.push_back(rel[todo[k]]);
        pending_bytes += blobs[k - b].size();
        pending.push_back(std::move(blobs[k - b]));
      }
      if (pending_bytes >= options.segment_bytes) flush();
    }
    flush();
    // Segments mostly dead (files changed or removed since) have their live entries copied into a
    // new segment, then go; the copy comes first, so a kill in between loses nothing.
    std::vector<Segment*> retire;
    for (auto& seg : segments) {
      std::size_t total = 0;
      for (const auto& m : seg->meshes) total += m.bytes;
      if (seg->live_bytes * 2 >= total && seg->rejected == 0) continue;
      retire.push_back(seg.get());
      for (const auto& m : seg->meshes) {
        const Entry* e = entry_of(m.path);
        if (e && e->mesh == &m) pending.emplace_back(m.encoded, m.bytes);
      }
    }
    flush();
    segments.erase(std::remove_if(segments.begin(), segments.end(),
                                  [&](const auto& seg) {
                                    if (std::find(retire.begin(), retire.end(), seg.get()) == retire.end())
                                      return false;
                                    fs::remove(seg->path, ec);
                                    ++rep.segments_removed;
                                    return true;
                                  }),
                   segments.end());
    for (const auto& path : damaged) {
      fs::remove(path, ec);
      ++rep.segments_removed;
    }
  }
  s.segments_ = std::move(segments);
  return s;
}

int Store::num_ready() const {
  return static_cast<int>(
      std::count_if(entries_.begin(), entries_.end(), [](const Entry& e) { return e.mesh != nullptr; }));
}

int Store::num_labeled() const {
  return static_cast<int>(
      std::count_if(entries_.begin(), entries_.end(), [](const Entry& e) { return e.mesh && e.mesh->labeled(); }));
}

long Store::total_labeled_vertices() const {
  long n = 0;
  for (const auto& e : entries_) {
    if (e.mesh && e.mesh->labeled()) n += e.mesh->num_vertices;
  }
  return n;
}

std::vector<std::string> Store::label_space() const {
  std::vector<std::string> keys;
  for (const auto& e : entries_) {
    if (e.mesh && e.mesh->labeled()) keys.insert(keys.end(), e.mesh->labels.begin(), e.mesh->labels.end());
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

std::size_t Store::mapped_bytes() const {
  std::size_t n = 0;
  for (const auto& seg : segments_) n += seg->size;
  return n;
}

}  // namespace graft::semantic
