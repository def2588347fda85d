// The store's file format: reading entries and segments (everything a hostile or damaged file
// reaches; fuzz/harness.cpp feeds it), writing segments, and the checksum.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "core/semantic/store.hpp"

namespace graft::semantic {
namespace {

constexpr char kSegmentMagic[8] = {'G', 'R', 'F', 'T', 'S', 'T', 'R', '\n'};
constexpr std::size_t kSegmentHeader = 64;
constexpr std::size_t kTableRow = 24;  // offset, size, checksum

// A word-at-a-time hash in four lanes: the store is checked at every open, so the checksum must
// run near memory speed (FNV-1a byte by byte, the cache's, is about 8x slower).
}  // namespace

std::uint64_t store_checksum(const char* p, std::size_t n) {
  constexpr std::uint64_t kP1 = 0x9E3779B185EBCA87ull, kP2 = 0xC2B2AE3D27D4EB4Full;
  std::uint64_t h[4] = {kP1, kP2, kP1 ^ kP2, kP1 + kP2};
  auto rotl = [](std::uint64_t x, int r) { return (x << r) | (x >> (64 - r)); };
  std::size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    for (int l = 0; l < 4; ++l) {
      std::uint64_t w;
      std::memcpy(&w, p + i + static_cast<std::size_t>(8 * l), 8);
      h[l] = rotl(h[l] ^ (w * kP2), 31) * kP1;
    }
  }
  std::uint64_t tail = 0;
  for (int s = 0; i < n; ++i, s = (s + 8) % 64)
    tail ^= static_cast<std::uint64_t>(static_cast<unsigned char>(p[i])) << s;
  std::uint64_t out = n * kP1;
  for (int l = 0; l < 4; ++l) out = rotl(out ^ (h[l] * kP2), 27) * kP1 + 0x165667B19E3779F9ull;
  out ^= tail * kP2;
  out ^= out >> 33;
  out *= kP2;
  out ^= out >> 29;
  return out;
}

void position_boxes(const float* const x[3], int n, float* lo, float* hi) {
  const int clusters = (n + kStoreClusterSize - 1) / kStoreClusterSize;
  for (int i = 0; i < 3; ++i) {
    for (int c = 0; c < clusters; ++c) {
      float a = std::numeric_limits<float>::infinity(), b = -a;
      for (int k = c * kStoreClusterSize; k < std::min(n, (c + 1) * kStoreClusterSize); ++k) {
        a = std::min(a, x[i][k]);
        b = std::max(b, x[i][k]);
      }
      lo[i * clusters + c] = a;
      hi[i * clusters + c] = b;
    }
  }
}

namespace {

struct SegmentWriter {
  std::string out;
  template <class T>
  void put(const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void put_bytes(const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); }
  void align() { out.append((8 - out.size() % 8) % 8, '\0'); }
};

struct StoreReader {
  const char* data;
  std::size_t size, pos = 0;
  template <class T>
  bool get(T& v) {
    if (size - pos < sizeof v) return false;
    std::memcpy(&v, data + pos, sizeof v);
    pos += sizeof v;
    return true;
  }
  bool get_string(std::string& s, std::size_t limit) {
    std::uint32_t n = 0;
    if (!get(n) || n > limit || size - pos < n) return false;
    s.assign(data + pos, n);
    pos += n;
    return true;
  }
  void align() { pos = std::min(size, pos + (8 - pos % 8) % 8); }
  // `count` values of T at the (aligned) position, or null when they do not fit.
  template <class T>
  const T* array(std::size_t count) {
    align();
    if (count > (size - pos) / sizeof(T)) return nullptr;
    const T* p = reinterpret_cast<const T*>(data + pos);
    pos += count * sizeof(T);
    return p;
  }
};

}  // namespace

namespace {

// The placement prior's arrays: finite positions whose cluster boxes are the stored ones (the
// pruning trusts them, as it trusts the descriptor's), a frame of finite centroids and areas
// whose part counts add up.
bool placement_checks(const StoredMesh& m, std::uint32_t placed, std::uint32_t labels, std::string* why) {
  auto fail = [&](const char* what) {
    if (why) *why = what;
    return false;
  };
  for (std::size_t k = 0; k < 3 * static_cast<std::size_t>(placed); ++k) {
    if (!std::isfinite(m.position[k])) return fail("a vertex position out of range");
  }
  const std::size_t clusters = (placed + kStoreClusterSize - 1) / kStoreClusterSize;
  std::vector<float> lo(3 * clusters), hi(3 * clusters);
  const float* const cols[3] = {m.position, m.position + placed, m.position + 2 * static_cast<std::size_t>(placed)};
  position_boxes(cols, static_cast<int>(placed), lo.data(), hi.data());
  if (!std::equal(lo.begin(), lo.end(), m.position_lo) || !std::equal(hi.begin(), hi.end(), m.position_hi))
    return fail("position bounds wrong");
  std::uint64_t parts = 0;
  for (std::uint32_t l = 0; l < labels; ++l) {
    if (m.frame_part_count[l] > 10) return fail("frame parts out of range");
    parts += m.frame_part_count[l];
  }
  if (parts != m.num_frame_parts) return fail("frame part counts wrong");
  auto finite = [](const double* x, std::size_t count) {
    for (std::size_t k = 0; k < count; ++k) {
      if (!std::isfinite(x[k]) || (k % 4 == 3 && !(x[k] >= 0.0))) return false;
    }
    return true;
  };
  if (!finite(m.frame_label, 4 * static_cast<std::size_t>(labels)) ||
      !finite(m.frame_part, 4 * static_cast<std::size_t>(parts))) {
    return fail("a frame value out of range");
  }
  return true;
}

}  // namespace

// The record's fields in file order, each checked where it is read, so that the format is read in
// one place.
// NOLINTNEXTLINE(readability-function-size): see above.
bool decode_stored_mesh(const char* data, std::size_t size, StoredMesh& m, std::string* why) {
  auto fail = [&](const char* what) {
    if (why) *why = what;
    return false;
  };
  if (reinterpret_cast<std::uintptr_t>(data) % 8 != 0) return fail("misaligned entry");
  StoreReader r{data, size};
  std::uint64_t magic = 0;
  std::uint32_t status = 0, n = 0, faces = 0, labels = 0;
  if (!r.get(magic) || magic != kStoreEntryMagic) return fail("not a store entry");
  if (!r.get(m.stamp) || !r.get(m.key) || !r.get(status) || !r.get(n) || !r.get(faces) || !r.get(labels))
    return fail("truncated");
  if (status > StoredMesh::Broken) return fail("unknown status");
  // Limits no real mesh reaches; they keep a damaged count from asking for absurd allocations.
  if (n > (1u << 28) || labels > 4096 || faces > (1u << 29)) return fail("counts out of range");
  if (status != StoredMesh::Labeled && labels != 0) return fail("labels on an unlabeled entry");
  m.status = static_cast<StoredMesh::Status>(status);
  m.num_vertices = static_cast<int>(n);
  m.num_faces = static_cast<int>(faces);
  if (!r.get_string(m.path, 1u << 16) || !r.get_string(m.message, 1u << 24)) return fail("truncated");
  m.labels.resize(labels);
  for (auto& k : m.labels) {
    if (!r.get_string(k, 1u << 12)) return fail("truncated labels");
  }
  if (!std::is_sorted(m.labels.begin(), m.labels.end()) ||
      std::adjacent_find(m.labels.begin(), m.labels.end()) != m.labels.end()) {
    return fail("labels not sorted");
  }
  r.align();
  std::uint32_t clusters = 0;
  std::uint64_t adjacency = 0, frame_parts = 0;
  if (!r.get(m.far) || !r.get(clusters) || !r.get(m.total_area) || !r.get(adjacency) || !r.get(frame_parts))
    return fail("truncated");
  if (clusters != (n + kStoreClusterSize - 1) / kStoreClusterSize) return fail("wrong cluster count");
  if (adjacency > 64ull * n) return fail("adjacency out of range");
  // A part holds a tenth of its label's area or more: ten a label at most.
  if (frame_parts > 10ull * labels) return fail("frame parts out of range");
  m.num_frame_parts = static_cast<std::uint32_t>(frame_parts);
  m.num_clusters = static_cast<int>(clusters);
  const std::size_t cells = static_cast<std::size_t>(n) * labels;
  const std::size_t ccells = static_cast<std::size_t>(clusters) * labels;
  m.areas = r.array<double>(m.status == StoredMesh::Broken ? 0 : n);
  m.values = r.array<float>(cells);
  m.lo = r.array<float>(labels);
  m.hi = r.array<float>(labels);
  m.present = r.array<std::uint8_t>(labels);
  m.cluster_vertices = r.array<std::int32_t>(n);
  m.vertex_slot = r.array<std::int32_t>(n);
  m.cluster_lo = r.array<float>(ccells);
  m.cluster_hi = r.array<float>(ccells);
  m.adjacency_offset = r.array<std::int32_t>(static_cast<std::size_t>(n) + 1);
  m.adjacency = r.array<std::int32_t>(adjacency);
  // The placement prior's arrays: labeled entries only.
  const std::uint32_t placed = m.status == StoredMesh::Labeled ? n : 0;
  const std::size_t placed_clusters = (placed + kStoreClusterSize - 1) / kStoreClusterSize;
  m.position = r.array<float>(3 * static_cast<std::size_t>(placed));
  m.position_lo = r.array<float>(3 * placed_clusters);
  m.position_hi = r.array<float>(3 * placed_clusters);
  m.frame_part_count = r.array<std::uint32_t>(labels);
  m.frame_label = r.array<double>(4 * static_cast<std::size_t>(labels));
  m.frame_part = r.array<double>(4 * static_cast<std::size_t>(frame_parts));
  r.align();
  if (!m.areas || !m.values || !m.lo || !m.hi || !m.present || !m.cluster_vertices || !m.vertex_slot || !m.cluster_lo ||
      !m.cluster_hi || !m.adjacency_offset || !m.adjacency || !m.position || !m.position_lo || !m.position_hi ||
      !m.frame_part_count || !m.frame_label || !m.frame_part) {
    return fail("truncated arrays");
  }
  if (r.pos != size) return fail("trailing bytes");
  // The checksum catches accidents; these checks keep a crafted entry from reaching the query
  // with values it cannot order (NaN) or indices off the mesh.
  if (m.status == StoredMesh::Broken && n != 0) return fail("vertices on a broken entry");
  if (!(std::isfinite(m.far) && m.far > 0.0f) || !(std::isfinite(m.total_area) && m.total_area >= 0.0)) {
    return fail("far value or area out of range");
  }
  for (std::uint32_t v = 0; v < (m.status == StoredMesh::Broken ? 0u : n); ++v) {
    if (!(m.areas[v] >= 0.0 && std::isfinite(m.areas[v]))) return fail("a vertex area out of range");
  }
  for (std::size_t k = 0; k < cells; ++k) {
    if (!(m.values[k] >= 0.0f && m.values[k] <= m.far)) return fail("a descriptor value out of range");
  }
  // Each vertex once in the clusters, and vertex_slot its inverse: a vertex's slot maps back to it
  // (n slots each taken by a distinct vertex, so both are permutations).
  for (std::uint32_t v = 0; v < n; ++v) {
    const std::int32_t k = m.vertex_slot[v];
    if (k < 0 || static_cast<std::uint32_t>(k) >= n || m.cluster_vertices[k] != static_cast<std::int32_t>(v)) {
      return fail("clusters not a permutation");
    }
  }
  for (std::uint32_t l = 0; l < labels; ++l) {
    const float* col = m.values + static_cast<std::size_t>(l) * n;
    float a = std::numeric_limits<float>::infinity(), b = -a;
    for (std::uint32_t c = 0; c < clusters; ++c) {
      float ca = std::numeric_limits<float>::infinity(), cb = -ca;
      for (std::uint32_t i = c * kStoreClusterSize; i < std::min<std::uint32_t>(n, (c + 1) * kStoreClusterSize); ++i) {
        const float x = col[i];
        ca = std::min(ca, x);
        cb = std::max(cb, x);
      }
      // Pruning trusts these bounds: a wrong one would silently drop answers.
      if (m.cluster_lo[l * clusters + c] != ca || m.cluster_hi[l * clusters + c] != cb)
        return fail("cluster bounds wrong");
      a = std::min(a, ca);
      b = std::max(b, cb);
    }
    if (m.lo[l] != a || m.hi[l] != b) return fail("label bounds wrong");
    if (m.present[l] > 1) return fail("a presence flag out of range");
  }
  if (m.adjacency_offset[0] != 0 || static_cast<std::uint64_t>(m.adjacency_offset[n]) != adjacency) {
    return fail("adjacency offsets wrong");
  }
  for (std::uint32_t v = 0; v < n; ++v) {
    if (m.adjacency_offset[v + 1] < m.adjacency_offset[v]) return fail("adjacency offsets wrong");
  }
  for (std::uint64_t k = 0; k < adjacency; ++k) {
    if (m.adjacency[k] < 0 || static_cast<std::uint32_t>(m.adjacency[k]) >= n) return fail("a neighbour off the mesh");
  }
  if (!placement_checks(m, placed, labels, why)) return false;
  m.bytes = size;
  m.encoded = data;
  return true;
}

std::string encode_store_segment(std::uint64_t sequence, geodesic::Method method,
                                 const std::vector<std::string>& entries) {
  std::string table;
  std::uint64_t offset = kSegmentHeader + entries.size() * kTableRow;
  offset += (8 - offset % 8) % 8;
  const std::uint64_t first = offset;
  SegmentWriter t;
  for (const auto& e : entries) {
    t.put(offset);
    t.put(static_cast<std::uint64_t>(e.size()));
    t.put(store_checksum(e.data(), e.size()));
    offset += e.size() + (8 - e.size() % 8) % 8;
  }
  SegmentWriter w;
  w.put_bytes(kSegmentMagic, sizeof kSegmentMagic);
  w.put(kStoreFormatVersion);
  w.put(static_cast<std::uint32_t>(entries.size()));
  w.put(sequence);
  w.put(static_cast<std::uint64_t>(method));
  w.put(offset);  // the whole file's size: a truncated copy is told at once
  w.put(store_checksum(t.out.data(), t.out.size()));
  w.put(static_cast<std::uint64_t>(0));
  w.put(static_cast<std::uint64_t>(0));
  const std::uint64_t header_sum = store_checksum(w.out.data(), w.out.size());
  std::memcpy(&w.out[56], &header_sum, 8);
  w.out += t.out;
  w.out.append(first - w.out.size(), '\0');
  for (const auto& e : entries) {
    w.out += e;
    w.align();
  }
  return std::move(w.out);
}

std::vector<StoredMesh> decode_store_segment(const char* data, std::size_t size, geodesic::Method method,
                                             std::uint64_t* sequence, int* rejected, std::string* why) {
  std::vector<StoredMesh> out;
  auto whole = [&](const std::string& what, std::uint32_t count) {
    if (why && why->empty()) *why = what;
    if (rejected) *rejected += static_cast<int>(std::min<std::uint32_t>(count, 1u << 20));
    return std::vector<StoredMesh>{};
  };
  if (size < kSegmentHeader || std::memcmp(data, kSegmentMagic, sizeof kSegmentMagic) != 0)
    return whole("not a store segment", 0);
  StoreReader r{data, size, sizeof kSegmentMagic};
  std::uint32_t version = 0, count = 0;
  std::uint64_t seq = 0, m = 0, total = 0, table_sum = 0, zero = 0, header_sum = 0;
  r.get(version);
  r.get(count);
  r.get(seq);
  r.get(m);
  r.get(total);
  r.get(table_sum);
  r.get(zero);
  r.get(header_sum);
  std::string head(data, 56);
  head.append(8, '\0');
  if (store_checksum(head.data(), head.size()) != header_sum) return whole("damaged header", 0);
  if (version != kStoreFormatVersion) return whole("another format version", 0);
  if (m != static_cast<std::uint64_t>(method)) return whole("another method", 0);
  if (sequence) *sequence = seq;
  if (total != size) return whole(total > size ? "truncated" : "trailing bytes", count);
  if (count > (size - kSegmentHeader) / kTableRow) return whole("damaged table", count);
  const char* table = data + kSegmentHeader;
  if (store_checksum(table, static_cast<std::size_t>(count) * kTableRow) != table_sum)
    return whole("damaged table", count);
  out.resize(count);
  std::vector<char> ok(count, 0);
  std::vector<std::string> whys(count);
  auto check = [&](std::size_t i) {
    std::uint64_t off = 0, len = 0, sum = 0;
    std::memcpy(&off, table + i * kTableRow, 8);
    std::memcpy(&len, table + i * kTableRow + 8, 8);
    std::memcpy(&sum, table + i * kTableRow + 16, 8);
    if (off % 8 != 0 || off > size || len > size - off) {
      whys[i] = "entry out of the file";
      return;
    }
    if (store_checksum(data + off, len) != sum) {
      whys[i] = "checksum mismatch (corrupt)";
      return;
    }
    ok[i] = decode_stored_mesh(data + off, len, out[i], &whys[i]) ? 1 : 0;
  };
  if (size > (8u << 20)) {
    tbb::parallel_for(std::size_t{0}, static_cast<std::size_t>(count), check);
  } else {
    for (std::size_t i = 0; i < count; ++i) check(i);
  }
  std::vector<StoredMesh> kept;
  for (std::size_t i = 0; i < count; ++i) {
    if (ok[i]) {
      kept.push_back(std::move(out[i]));
    } else {
      if (rejected) ++*rejected;
      if (why && why->empty()) *why = whys[i];
    }
  }
  return kept;
}

}  // namespace graft::semantic
