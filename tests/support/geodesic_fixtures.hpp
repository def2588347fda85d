#pragma once
// Meshes and references for the geodesic tests: generated surfaces with known distances, the
// 1-to-4 midpoint subdivision, edge-graph Dijkstra, and a tiny PSB (OFF + labels) reader.
#include <limits>
#include <string>
#include <vector>

#include "core/mesh/surface.hpp"
#include "tests/support/test_support.hpp"

namespace graft::testing {

// What the solvers return for a vertex no source reaches.
inline constexpr double kInf = std::numeric_limits<double>::infinity();

// Unit icosphere, `levels` times 1-to-4 subdivided, every vertex moved tangentially by up to
// `jitter` times the local edge length (seeded) and projected back, so triangles are irregular.
Surface icosphere(int levels, double jitter, unsigned seed);

// The unit square as an (n+1) x (n+1) grid, interior vertices jittered by up to `jitter` grid
// steps in x and y (seeded), each cell split along a random diagonal. z = 0.
Surface jittered_plane(int n, double jitter, unsigned seed);

// 1-to-4 midpoint subdivision (shared with the other tests): face 4f..4f+3 lie in face f.
inline Surface midpoint_subdivide(const Surface& surface) { return graft::test::midpoint_subdivide(surface); }

// Shortest paths along edges (the baseline exact geodesics must beat).
std::vector<double> edge_dijkstra(const Surface& surface, const std::vector<int>& sources);

// A PSB mesh with its face labels (label index per face, names in file order), read by core/mesh.
struct LabeledSurface {
  Surface surface;
  std::vector<std::string> names;
  std::vector<int> face_label;
};
LabeledSurface read_psb(const std::string& off_path, const std::string& labels_path);

// The vertices of the faces carrying `label` (sorted, unique).
std::vector<int> label_vertices(const Surface& surface, const std::vector<int>& face_label, int label);

// The shared folder (GRAFT_SHARED_DIR) if it holds the PSB data, else "".
std::string psb_dir();

struct ErrorStats {
  double mean = 0.0;     // mean |a - b| over vertices finite in both
  double max = 0.0;      // max |a - b|
  double largest = 0.0;  // largest finite value of b (the reference)
};
ErrorStats compare(const std::vector<double>& a, const std::vector<double>& reference);

}  // namespace graft::testing
