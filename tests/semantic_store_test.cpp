// The database store (core/semantic/store.*) and the query over it (select::StoreIndex): the
// same answers as the full scan of an in-memory QueryIndex, incremental updates that touch only
// what changed, and damaged or half-written stores that still open.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "core/select/ellipsoid.hpp"
#include "core/select/query.hpp"
#include "core/semantic/store.hpp"
#include "core/util/error.hpp"
#include "support/test_support.hpp"

namespace graft {
namespace {

namespace fs = std::filesystem;
using semantic::Store;
using semantic::StoreOptions;
using semantic::StoreReport;

// A copy of the generated biped folder (8 meshes), so that tests may change it.
fs::path copy_bipeds(const std::string& name, int count = 8) {
  const fs::path from = fs::path(GRAFT_DEFAULT_DB) / "biped";
  const fs::path to = test::temp_dir(name) / "db";
  fs::create_directories(to);
  std::vector<fs::path> meshes;
  for (const auto& e : fs::directory_iterator(from)) {
    if (e.path().extension() == ".off") meshes.push_back(e.path());
  }
  std::sort(meshes.begin(), meshes.end());
  meshes.resize(std::min<std::size_t>(meshes.size(), static_cast<std::size_t>(count)));
  for (const auto& m : meshes) {
    fs::copy_file(m, to / m.filename());
    fs::copy_file(from / (m.stem().string() + "_labels.txt"), to / (m.stem().string() + "_labels.txt"));
  }
  return to;
}

StoreOptions store_options(const fs::path& cache) {
  StoreOptions o;
  o.database.method = geodesic::Method::Heat;
  o.database.cache_dir = cache;
  return o;
}

std::vector<fs::path> segment_files(const Store& s) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(s.folder())) {
    if (e.path().extension() == ".gst") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Every vertex within `rings` edges of `seed`.
std::vector<int> disk(const Mesh& mesh, int seed, int rings) {
  std::vector<int> sel{seed};
  std::vector<char> in(static_cast<std::size_t>(mesh.num_vertices()), 0);
  in[static_cast<std::size_t>(seed)] = 1;
  std::size_t begin = 0;
  for (int r = 0; r < rings; ++r) {
    const std::size_t end = sel.size();
    for (std::size_t i = begin; i < end; ++i) {
      for (auto w : mesh.tri().vv_range(TriMesh::VertexHandle(sel[i]))) {
        if (!in[static_cast<std::size_t>(w.idx())]) {
          in[static_cast<std::size_t>(w.idx())] = 1;
          sel.push_back(w.idx());
        }
      }
    }
    begin = end;
  }
  std::sort(sel.begin(), sel.end());
  return sel;
}

void expect_same_results(const std::vector<select::MeshResult>& a, const std::vector<select::MeshResult>& b,
                         const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].entry, b[i].entry) << what;
    EXPECT_EQ(a[i].vertex_count, b[i].vertex_count) << what;
    EXPECT_EQ(a[i].rejected, b[i].rejected) << what << " mesh " << i;
    EXPECT_EQ(a[i].placement, b[i].placement) << what << " mesh " << i;
    EXPECT_EQ(a[i].selected, b[i].selected) << what << " mesh " << i;
    ASSERT_EQ(a[i].regions.size(), b[i].regions.size()) << what << " mesh " << i;
    for (std::size_t r = 0; r < a[i].regions.size(); ++r) {
      EXPECT_EQ(a[i].regions[r].vertices, b[i].regions[r].vertices) << what << " mesh " << i;
      EXPECT_EQ(a[i].regions[r].area, b[i].regions[r].area) << what << " mesh " << i;
      EXPECT_EQ(a[i].regions[r].mean_q, b[i].regions[r].mean_q) << what << " mesh " << i;
    }
  }
}

// The regions of an answer made of connected regions (the ellipsoid extent, whole labels painted)
// against an independent reference, since the full scan runs the same region code: connected_regions on the mesh over
// `selected` (the same sets, in its order by least vertex once the answer's largest-first order is undone), each
// region's area the sum of the mesh's vertex areas in vertex order, bit for bit, and the regions largest first.
void expect_regions_of_the_mesh(const select::QueryIndex& index, const std::vector<select::MeshResult>& results,
                                const std::string& what) {
  for (const auto& r : results) {
    if (r.rejected || r.selected.empty()) continue;
    const Mesh& mesh = *index.database().entries()[static_cast<std::size_t>(r.entry)].mesh;
    const auto want = connected_regions(mesh, r.selected);
    std::vector<std::vector<int>> got;
    for (const auto& g : r.regions) got.push_back(g.vertices);
    std::vector<std::vector<int>> want_sorted = want;
    std::sort(got.begin(), got.end());
    std::sort(want_sorted.begin(), want_sorted.end());
    ASSERT_EQ(got, want_sorted) << what << " entry " << r.entry;
    const std::vector<double>& areas = index.vertex_areas(r.entry);
    for (std::size_t g = 0; g < r.regions.size(); ++g) {
      double area = 0.0;
      for (int v : r.regions[g].vertices) area += areas[static_cast<std::size_t>(v)];
      EXPECT_EQ(r.regions[g].area, area) << what << " entry " << r.entry;
      if (g > 0) {
        EXPECT_GE(r.regions[g - 1].area, r.regions[g].area) << what << " entry " << r.entry;
      }
    }
  }
}

// Paints disks (and one whole label) on a few meshes and compares the store's pruned answers with
// the full scan of an in-memory index, for both answer extents, the share extent with the placement
// prior (the default) and without. Returns how many queries ran; `placed` counts the answers the
// prior ranked (the comparison would not test it if none were).
int compare_with_full_scan(const fs::path& dir, const fs::path& cache, geodesic::Method method, int sources,
                           int* placed) {
  semantic::DatabaseOptions dopt;
  dopt.method = method;
  dopt.cache_dir = cache;
  const auto db = semantic::Database::open(dir, dopt);
  const select::QueryIndex full(db);
  StoreOptions sopt;
  sopt.database = dopt;
  sopt.loaded = &db;
  const Store store = Store::update(dir, sopt);
  const select::StoreIndex stored(store);
  EXPECT_EQ(stored.label_space(), db.label_space());
  int queries = 0;
  for (int k = 0; k < sources; ++k) {
    const int s = static_cast<int>((k * 5 + 1) % db.entries().size());
    if (!db.entries()[s].labeled()) continue;
    const Mesh& mesh = *db.entries()[s].mesh;
    std::vector<std::vector<int>> paintings;
    for (int j = 0; j < 2; ++j) paintings.push_back(disk(mesh, (k * 7919 + j * 104729) % mesh.num_vertices(), 2 + j));
    // One whole label: the answer is each mesh's own part.
    std::vector<int> label;
    for (int v = 0; v < mesh.num_vertices(); ++v) {
      if (full.descriptor(s)(v, 0) <= 0.0) label.push_back(v);
    }
    if (!label.empty()) paintings.push_back(label);
    for (const auto& sel : paintings) {
      const select::Ellipsoid e = select::fit_ellipsoid(mesh, full.descriptor(s), sel);
      const select::Painted painted = select::painted_region(mesh, full.descriptor(s), sel, true);
      const std::pair<select::Extent, double> variants[] = {
          {select::Extent::Share, select::AnswerOptions{}.placement_weight},  // the default prior
          {select::Extent::Share, 0.0},
          {select::Extent::Ellipsoid, 0.0}};
      for (const auto& [extent, weight] : variants) {
        select::AnswerOptions scan;
        scan.extent = extent;
        scan.prune = false;
        scan.placement_weight = weight;
        select::AnswerOptions pruned = scan;
        pruned.prune = true;
        const auto want = full.query(e, painted, scan);
        const std::string what = db.entries()[s].path.filename().string() + " " + select::to_string(extent) + " w " +
                                 std::to_string(weight) + " " + std::to_string(sel.size()) + " painted";
        for (const auto& r : want) *placed += r.placement ? 1 : 0;
        expect_same_results(want, stored.query(e, painted, pruned), "store, " + what);
        expect_same_results(want, full.query(e, painted, pruned), "in memory, " + what);
        // The sized sweep's occurrences are grown apart and may touch: not components.
        if (extent == select::Extent::Ellipsoid || painted.whole_labels) expect_regions_of_the_mesh(full, want, what);
        ++queries;
      }
    }
  }
  return queries;
}

TEST(SemanticStore, AnswersLikeTheFullScanOnTheGeneratedDatabase) {
  const fs::path cache = test::temp_dir("store_same_cache");
  int placed = 0;
  EXPECT_GE(compare_with_full_scan(fs::path(GRAFT_DEFAULT_DB), cache, geodesic::Method::Heat, 4, &placed), 24);
  EXPECT_GT(placed, 0);
}

TEST(SemanticStore, AnswersLikeTheFullScanOnPsb) {
  const fs::path psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data in ../shared";
  // Two meshes each of two categories keep the indexing short.
  const fs::path dir = test::temp_dir("store_psb") / "db";
  for (const char* category : {"Human", "FourLeg"}) {
    std::vector<fs::path> meshes;
    for (const auto& e : fs::directory_iterator(psb / category)) {
      if (e.path().extension() == ".off" && fs::exists(psb / category / (e.path().stem().string() + "_labels.txt"))) {
        meshes.push_back(e.path());
      }
    }
    std::sort(meshes.begin(), meshes.end());
    meshes.resize(std::min<std::size_t>(meshes.size(), 2));
    fs::create_directories(dir / category);
    for (const auto& m : meshes) {
      fs::copy_file(m, dir / category / m.filename());
      fs::copy_file(psb / category / (m.stem().string() + "_labels.txt"),
                    dir / category / (m.stem().string() + "_labels.txt"));
    }
  }
  int placed = 0;
  EXPECT_GE(compare_with_full_scan(dir, test::temp_dir("store_psb_cache"), geodesic::Method::Heat, 3, &placed), 9);
  EXPECT_GT(placed, 0);
}

TEST(SemanticStore, UpdatesOnlyWhatChanged) {
  const fs::path dir = copy_bipeds("store_incremental");
  const StoreOptions o = store_options(test::temp_dir("store_incremental_cache"));
  StoreReport r;
  const Store first = Store::update(dir, o, &r);
  EXPECT_EQ(r.indexed.size(), 8u);
  EXPECT_EQ(r.kept, 0);
  EXPECT_EQ(first.num_ready(), 8);
  EXPECT_EQ(first.num_labeled(), 8);

  Store::update(dir, o, &r);
  EXPECT_TRUE(r.indexed.empty());
  EXPECT_EQ(r.kept, 8);
  EXPECT_EQ(r.segments_written, 0);

  // One mesh changes (another creature's geometry under its name): only it is indexed again.
  const auto entries = first.entries();
  const fs::path changed = entries[1].path;
  const fs::path other = entries[2].path;
  fs::remove(changed);
  fs::copy_file(other, changed);
  fs::remove(dir / (changed.stem().string() + "_labels.txt"));
  fs::copy_file(dir / (other.stem().string() + "_labels.txt"), dir / (changed.stem().string() + "_labels.txt"));
  const Store second = Store::update(dir, o, &r);
  EXPECT_EQ(r.indexed, std::vector<std::string>{changed.filename().string()});
  EXPECT_EQ(r.kept, 7);
  ASSERT_NE(second.entries()[1].mesh, nullptr);
  EXPECT_EQ(second.entries()[1].mesh->num_vertices, second.entries()[2].mesh->num_vertices);

  // A mesh removed is forgotten.
  fs::remove(entries[0].path);
  const Store third = Store::update(dir, o, &r);
  EXPECT_EQ(r.removed, 1);
  EXPECT_TRUE(r.indexed.empty());
  EXPECT_EQ(third.entries().size(), 7u);
  EXPECT_EQ(third.num_ready(), 7);
}

TEST(SemanticStore, ACorruptEntryIsDroppedAndIndexedAgain) {
  const fs::path dir = copy_bipeds("store_corrupt", 4);
  const StoreOptions o = store_options(test::temp_dir("store_corrupt_cache"));
  const Store first = Store::update(dir, o);
  const auto segments = segment_files(first);
  ASSERT_EQ(segments.size(), 1u);
  const std::size_t size = fs::file_size(segments[0]);
  {
    // A byte in the middle of the payload flips: one entry's checksum fails.
    std::fstream f(segments[0], std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 2));
    char c = 0;
    f.read(&c, 1);
    f.seekp(static_cast<std::streamoff>(size / 2));
    c = static_cast<char>(c ^ 0x5a);
    f.write(&c, 1);
  }
  StoreReport r;
  const Store opened = Store::open(dir, o, &r);
  EXPECT_EQ(r.rejected, 1);
  EXPECT_EQ(opened.num_ready(), 3);
  const Store repaired = Store::update(dir, o, &r);
  EXPECT_EQ(r.indexed.size(), 1u);
  EXPECT_EQ(repaired.num_ready(), 4);
  Store::open(dir, o, &r);
  EXPECT_EQ(r.rejected, 0);
  EXPECT_EQ(r.kept, 4);
}

TEST(SemanticStore, ATruncatedSegmentIsRebuilt) {
  const fs::path dir = copy_bipeds("store_truncated", 4);
  const StoreOptions o = store_options(test::temp_dir("store_truncated_cache"));
  const Store first = Store::update(dir, o);
  const auto segments = segment_files(first);
  ASSERT_EQ(segments.size(), 1u);
  fs::resize_file(segments[0], fs::file_size(segments[0]) / 3);
  StoreReport r;
  EXPECT_EQ(Store::open(dir, o, &r).num_ready(), 0);
  EXPECT_GE(r.rejected, 1);
  const Store again = Store::update(dir, o, &r);
  EXPECT_EQ(r.indexed.size(), 4u);
  EXPECT_EQ(again.num_ready(), 4);
  EXPECT_EQ(segment_files(again).size(), 1u);  // the damaged one is gone
}

// A store written by an older Graft (another layout behind the same magic) is not read as this
// one: it is dropped with a note and indexed again.
TEST(SemanticStore, ASegmentOfAnotherFormatVersionIsRebuilt) {
  const fs::path dir = copy_bipeds("store_version", 3);
  const StoreOptions o = store_options(test::temp_dir("store_version_cache"));
  const Store first = Store::update(dir, o);
  const auto segments = segment_files(first);
  ASSERT_EQ(segments.size(), 1u);
  {
    // The version field (bytes 8-11) set back by one, the header's checksum made right again,
    // so that only the version tells.
    std::fstream f(segments[0], std::ios::in | std::ios::out | std::ios::binary);
    char head[64];
    f.read(head, 64);
    const std::uint32_t older = semantic::kStoreFormatVersion - 1;
    std::memcpy(head + 8, &older, 4);
    std::memset(head + 56, 0, 8);
    const std::uint64_t sum = semantic::store_checksum(head, 64);
    std::memcpy(head + 56, &sum, 8);
    f.seekp(0);
    f.write(head, 64);
  }
  StoreReport r;
  EXPECT_EQ(Store::open(dir, o, &r).num_ready(), 0);
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes[0].find("another format version"), std::string::npos) << r.notes[0];
  const Store again = Store::update(dir, o, &r);
  EXPECT_EQ(r.indexed.size(), 3u);
  EXPECT_EQ(again.num_ready(), 3);
  EXPECT_EQ(segment_files(again).size(), 1u);
}

TEST(SemanticStore, AKilledUpdateKeepsWhatItFinished) {
  const fs::path dir = copy_bipeds("store_killed", 8);
  StoreOptions o = store_options(test::temp_dir("store_killed_cache"));
  o.batch = 2;
  o.segment_bytes = 1;  // every batch closes a segment
  o.database.threads = 1;
  // The "kill": the update stops while indexing its fifth mesh (third batch).
  o.database.progress = [](std::size_t done, std::size_t, const std::string&) {
    if (done == 5) throw std::runtime_error("killed");
  };
  EXPECT_THROW(Store::update(dir, o), std::runtime_error);
  o.database.progress = nullptr;
  StoreReport r;
  EXPECT_EQ(Store::open(dir, o, &r).num_ready(), 4);
  EXPECT_EQ(r.rejected, 0);
  const Store done = Store::update(dir, o, &r);
  EXPECT_EQ(r.kept, 4);
  EXPECT_EQ(r.indexed.size(), 4u);
  EXPECT_EQ(done.num_ready(), 8);
}

TEST(SemanticStore, MostlyDeadSegmentsAreCompacted) {
  const fs::path dir = copy_bipeds("store_compact", 4);
  StoreOptions o = store_options(test::temp_dir("store_compact_cache"));
  const Store first = Store::update(dir, o);
  ASSERT_EQ(segment_files(first).size(), 1u);
  // Three of four meshes removed: the segment is three-quarters dead and is rewritten.
  const auto entries = first.entries();
  for (int i = 0; i < 3; ++i) {
    fs::remove(entries[i].path);
    fs::remove(dir / (entries[i].path.stem().string() + "_labels.txt"));
  }
  StoreReport r;
  const Store compact = Store::update(dir, o, &r);
  EXPECT_EQ(r.removed, 3);
  EXPECT_EQ(r.segments_written, 1);
  EXPECT_EQ(r.segments_removed, 1);
  ASSERT_EQ(compact.num_ready(), 1);
  EXPECT_LT(compact.mapped_bytes(), first.mapped_bytes() / 2);
  Store::open(dir, o, &r);
  EXPECT_EQ(r.kept, 1);
}

TEST(SemanticStore, EntryDecodingRejectsDamage) {
  const Mesh mesh = load_mesh(fs::path(GRAFT_DEFAULT_DB) / "biped" / "biped_00_lo.off");
  semantic::DescriptorOptions d;
  d.method = geodesic::Method::Heat;
  const auto descriptor = semantic::compute_descriptor(mesh, d);
  const std::string bytes =
      semantic::encode_stored_mesh("biped_00_lo.off", 1, 2, &mesh, &descriptor, semantic::StoredMesh::Labeled, "");
  std::vector<std::uint64_t> buffer((bytes.size() + 7) / 8);
  std::memcpy(buffer.data(), bytes.data(), bytes.size());
  const char* data = reinterpret_cast<const char*>(buffer.data());
  semantic::StoredMesh m;
  ASSERT_TRUE(semantic::decode_stored_mesh(data, bytes.size(), m));
  EXPECT_EQ(m.num_vertices, mesh.num_vertices());
  EXPECT_EQ(m.labels.size(), descriptor.labels.size());
  // Rows in cluster order: slot k holds vertex cluster_vertices[k]'s values, and each cluster's
  // bounds are those of its contiguous rows.
  const int n = m.num_vertices;
  const Eigen::MatrixXd aligned = semantic::aligned_descriptor(descriptor, m.labels, semantic::kDefaultNormalization);
  for (int v = 0; v < n; v += 97) {
    const int k = m.vertex_slot[v];
    EXPECT_EQ(m.cluster_vertices[k], v);
    for (std::size_t l = 0; l < m.labels.size(); ++l) {
      const double want = std::isfinite(aligned(v, static_cast<long>(l))) ? aligned(v, static_cast<long>(l)) : m.far;
      EXPECT_EQ(m.values[l * static_cast<std::size_t>(n) + static_cast<std::size_t>(k)], static_cast<float>(want));
    }
  }
  // The vertex areas by slot too.
  const std::vector<double> areas = vertex_areas(mesh);
  for (int v = 0; v < n; v += 97) EXPECT_EQ(m.areas[m.vertex_slot[v]], areas[static_cast<std::size_t>(v)]);
  // The neighbour lists by slot too, each the mesh's vv list of that slot's vertex, in order.
  for (int v = 0; v < n; v += 89) {
    const int k = m.vertex_slot[v];
    std::vector<int> got, want;
    for (int a = m.adjacency_offset[k]; a < m.adjacency_offset[k + 1]; ++a)
      got.push_back(m.cluster_vertices[m.adjacency[a]]);
    for (auto w : mesh.tri().vv_range(TriMesh::VertexHandle(v))) want.push_back(w.idx());
    EXPECT_EQ(got, want) << "vertex " << v;
  }
  float lo0 = m.values[0];
  for (int k = 0; k < std::min(n, semantic::kStoreClusterSize); ++k) lo0 = std::min(lo0, m.values[k]);
  EXPECT_EQ(m.cluster_lo[0], lo0);
  {
    // Two vertices sharing a slot: the slot map is no longer the clusters' inverse.
    std::vector<std::uint64_t> copy = buffer;
    char* c = reinterpret_cast<char*>(copy.data());
    const std::size_t at = static_cast<std::size_t>(reinterpret_cast<const char*>(m.vertex_slot) - data);
    std::memcpy(c + at + 4, c + at, 4);
    semantic::StoredMesh bad;
    std::string why;
    EXPECT_FALSE(semantic::decode_stored_mesh(c, bytes.size(), bad, &why));
    EXPECT_EQ(why, "clusters not a permutation");
  }
  EXPECT_FALSE(semantic::decode_stored_mesh(data, bytes.size() - 8, m));  // truncated
  // A cluster bound changed (what the pruning trusts) is caught by the checks, not only the checksum.
  const std::size_t bound = static_cast<std::size_t>(reinterpret_cast<const char*>(m.cluster_lo) - data);
  buffer[bound / 8] ^= 0x00ff00ff00ff00ffull;
  std::string why;
  EXPECT_FALSE(semantic::decode_stored_mesh(data, bytes.size(), m, &why));
  EXPECT_FALSE(why.empty());
}

// The fuzzer starts from this seed: when the format changes it must be written anew, or every
// mutation stops at the version check and the entry checks behind it go unfuzzed.
TEST(SemanticStore, TheFuzzSeedIsASegmentOfTheCurrentFormat) {
  const fs::path seed = fs::path(GRAFT_SOURCE_DIR) / "fuzz" / "corpus" / "store_segment" / "two_meshes.gst";
  std::ifstream f(seed, std::ios::binary);
  ASSERT_TRUE(f) << seed;
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<std::uint64_t> buffer(bytes.size() / 8 + 1, 0);
  std::memcpy(buffer.data(), bytes.data(), bytes.size());
  std::uint64_t sequence = 0;
  int rejected = 0;
  std::string why;
  const auto meshes = semantic::decode_store_segment(reinterpret_cast<const char*>(buffer.data()), bytes.size(),
                                                     geodesic::Method::Heat, &sequence, &rejected, &why);
  EXPECT_EQ(meshes.size(), 2u) << why;
  EXPECT_EQ(rejected, 0) << why;
}

}  // namespace
}  // namespace graft
