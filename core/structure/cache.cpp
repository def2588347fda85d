#include "core/structure/cache.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "core/semantic/cache.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/byte_record.hpp"
#include "core/util/error.hpp"
#include "core/util/read_file.hpp"

namespace graft::structure {
namespace {

constexpr char kGraphMagic[8] = {'G', 'R', 'F', 'T', 'R', 'E', 'B', '\n'};

bool graph_finite(double x) { return std::isfinite(x); }

// Everything a graph must satisfy before anything indexes with it: a checksum catches accidents,
// not a crafted file. Returns why not, or nullptr.
const char* graph_invalid(const ReebGraph& g, int num_vertices, int num_faces) {
  const int n = static_cast<int>(g.nodes.size());
  if (n < 1 || n > std::max(num_faces, 1)) return "a node count out of range";
  if (static_cast<int>(g.face_node.size()) != num_faces) return "a face count not the mesh's";
  if (static_cast<int>(g.vertex_f.size()) != num_vertices) return "a vertex count not the mesh's";
  for (double f : g.vertex_f)
    if (!(f >= 0.0 && f <= 1.0)) return "a function value out of 0..1";
  std::size_t faces = 0;
  for (int k = 0; k < n; ++k) {
    const ReebNode& node = g.nodes[static_cast<std::size_t>(k)];
    for (std::size_t i = 0; i < node.faces.size(); ++i) {
      const int f = node.faces[i];
      if (f < 0 || f >= num_faces || (i > 0 && f <= node.faces[i - 1])) return "a node's faces out of order or range";
      if (g.face_node[static_cast<std::size_t>(f)] != k) return "a face in another node than it says";
    }
    faces += node.faces.size();
    for (double x : {node.f_min, node.f_max, node.f_mean, node.area, node.subgraph_area})
      if (!graph_finite(x)) return "a node value not finite";
    for (double x : node.descriptor)
      if (!graph_finite(x)) return "a descriptor value not finite";
  }
  if (faces != static_cast<std::size_t>(num_faces)) return "faces in no node";
  for (const ReebArc& a : g.arcs) {
    if (a.from < 0 || a.from >= n || a.to < 0 || a.to >= n || a.from == a.to) return "an arc out of range";
    if (!graph_finite(a.contour)) return "an arc value not finite";
  }
  return nullptr;
}

void put_text(std::string& out, const std::string& s) {
  put_value(out, static_cast<std::uint32_t>(s.size()));
  out += s;
}

bool get_text(const std::string& in, std::size_t& pos, std::string& s) {
  std::uint32_t len = 0;
  if (!get_value(in, pos, len) || len > in.size() - pos) return false;
  s.assign(in.data() + pos, len);
  pos += len;
  return true;
}

bool get_node(const std::string& in, std::size_t& pos, ReebNode& node) {
  return get_values(in, pos, node.faces) && get_value(in, pos, node.f_min) && get_value(in, pos, node.f_max) &&
         get_value(in, pos, node.f_mean) && get_value(in, pos, node.area) && get_value(in, pos, node.subgraph_area) &&
         get_values(in, pos, node.descriptor);
}

// The record after its header, up to its checksum; false when it ends early.
bool get_graph(const std::string& in, std::size_t& pos, ReebGraph& g) {
  std::uint8_t plateau = 0;
  std::uint32_t warnings = 0, nodes = 0, arcs = 0;
  if (!get_value(in, pos, plateau) || !get_value(in, pos, g.function_ms) || !get_value(in, pos, g.graph_ms) ||
      !get_value(in, pos, g.descriptor_ms) || !get_value(in, pos, warnings) || warnings > in.size() - pos)
    return false;
  g.plateau = plateau != 0;
  for (std::uint32_t k = 0; k < warnings; ++k) {
    std::string w;
    if (!get_text(in, pos, w)) return false;
    g.warnings.push_back(std::move(w));
  }
  if (!get_value(in, pos, nodes) || nodes > in.size() - pos) return false;
  g.nodes.resize(nodes);
  for (ReebNode& node : g.nodes)
    if (!get_node(in, pos, node)) return false;
  if (!get_value(in, pos, arcs) || arcs > (in.size() - pos) / 16) return false;
  g.arcs.resize(arcs);
  for (ReebArc& a : g.arcs) {
    std::int32_t from = 0, to = 0;
    if (!get_value(in, pos, from) || !get_value(in, pos, to) || !get_value(in, pos, a.contour)) return false;
    a.from = from;
    a.to = to;
  }
  return get_values(in, pos, g.face_node) && get_values(in, pos, g.vertex_f);
}

}  // namespace

std::uint64_t graph_key(const Mesh& mesh, const ReebOptions& o) {
  Fnv1a f;
  f.value(kGraphCacheVersion);
  // Field by field: the struct's padding bytes are not part of the options.
  f.value(static_cast<int>(o.function));
  f.value(o.bands);
  f.value(o.equalize);
  f.value(o.geodesic_sources);
  f.value(o.min_area);
  f.value(o.collapse_chains);
  f.value(o.descriptor_shells);
  f.value(o.descriptor_degree);
  f.value(o.descriptor_samples);
  const TriMesh& tri = mesh.tri();
  f.value(tri.n_vertices());
  for (auto vh : tri.vertices()) f.value(tri.point(vh));
  f.value(tri.n_faces());
  for (auto fh : tri.faces())
    for (auto vh : tri.fv_range(fh)) f.value(vh.idx());
  return f.h;
}

GraphDiskCache::GraphDiskCache(fs::path dir) : dir_(dir.empty() ? semantic::default_cache_dir() : std::move(dir)) {}

fs::path GraphDiskCache::file_for(std::uint64_t key) const {
  char name[32];
  std::snprintf(name, sizeof name, "%016llx.greeb", static_cast<unsigned long long>(key));
  return dir_ / name;
}

std::optional<ReebGraph> GraphDiskCache::load(std::uint64_t key, const Mesh& mesh) const {
  const fs::path file = file_for(key);
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(file, ec))) return std::nullopt;
  auto reject = [&](const std::string& why) {
    spdlog::info("Reeb graph cache {}: {}; recomputing", file.string(), why);
    return std::nullopt;
  };
  // Whatever sits at the entry's name (a folder, a FIFO, an unreadable file) is a miss.
  std::string data;
  try {
    data = read_regular_file(file);
  } catch (const InputError& e) {
    return reject(e.what());
  }
  if (data.size() < sizeof kGraphMagic + sizeof(std::uint64_t) ||
      std::memcmp(data.data(), kGraphMagic, sizeof kGraphMagic) != 0)
    return reject("not a Reeb graph cache file");
  const std::size_t end = data.size() - sizeof(std::uint64_t);
  std::uint64_t sum = 0;
  std::size_t pos = end;
  get_value(data, pos, sum);
  Fnv1a check;
  check.bytes(data.data(), end);
  if (sum != check.h) return reject("checksum mismatch (corrupt)");
  data.resize(end);  // the reads below cannot run into the checksum
  pos = sizeof kGraphMagic;
  std::uint32_t version = 0;
  std::uint64_t stored_key = 0;
  std::int32_t vertices = 0, faces = 0;
  if (!get_value(data, pos, version) || version != kGraphCacheVersion) return reject("another format version");
  if (!get_value(data, pos, stored_key) || stored_key != key) return reject("another key");
  if (!get_value(data, pos, vertices) || !get_value(data, pos, faces) || vertices != mesh.num_vertices() ||
      faces != mesh.num_faces())
    return reject("another mesh's size");
  ReebGraph g;
  if (!get_graph(data, pos, g) || pos != data.size()) return reject("truncated or overlong");
  if (const char* why = graph_invalid(g, vertices, faces)) return reject(why);
  return g;
}

void GraphDiskCache::store(std::uint64_t key, const ReebGraph& g) const {
  std::string out(kGraphMagic, sizeof kGraphMagic);
  put_value(out, kGraphCacheVersion);
  put_value(out, key);
  put_value(out, static_cast<std::int32_t>(g.vertex_f.size()));
  put_value(out, static_cast<std::int32_t>(g.face_node.size()));
  put_value(out, static_cast<std::uint8_t>(g.plateau));
  for (double ms : {g.function_ms, g.graph_ms, g.descriptor_ms}) put_value(out, ms);
  put_value(out, static_cast<std::uint32_t>(g.warnings.size()));
  for (const auto& w : g.warnings) put_text(out, w);
  put_value(out, static_cast<std::uint32_t>(g.nodes.size()));
  for (const ReebNode& n : g.nodes) {
    put_values(out, n.faces);
    for (double x : {n.f_min, n.f_max, n.f_mean, n.area, n.subgraph_area}) put_value(out, x);
    put_values(out, n.descriptor);
  }
  put_value(out, static_cast<std::uint32_t>(g.arcs.size()));
  for (const ReebArc& a : g.arcs) {
    put_value(out, static_cast<std::int32_t>(a.from));
    put_value(out, static_cast<std::int32_t>(a.to));
    put_value(out, a.contour);
  }
  put_values(out, g.face_node);
  put_values(out, g.vertex_f);
  Fnv1a check;
  check.bytes(out.data(), out.size());
  put_value(out, check.h);
  try {
    std::error_code ec;
    fs::create_directories(dir_, ec);
    write_file_atomically(
        file_for(key), [&](std::ostream& o) { o.write(out.data(), static_cast<std::streamsize>(out.size())); }, true);
  } catch (const std::exception& e) {
    spdlog::warn("cannot write the Reeb graph cache: {}", e.what());
  }
}

ReebGraph cached_reeb_graph(const Mesh& mesh, const ReebOptions& options, const GraphCacheUse& cache,
                            bool* from_cache) {
  if (from_cache) *from_cache = false;
  if (!cache.use) return build_reeb_graph(mesh, options);
  const GraphDiskCache disk(cache.dir);
  const std::uint64_t key = graph_key(mesh, options);
  if (auto g = disk.load(key, mesh)) {
    if (from_cache) *from_cache = true;
    return std::move(*g);
  }
  ReebGraph g = build_reeb_graph(mesh, options);
  disk.store(key, g);
  return g;
}

}  // namespace graft::structure
