#include "core/synth/marching_tetrahedra.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <unordered_map>

namespace graft::synth {

namespace {

// The six tetrahedra of the Freudenthal split of a cube: corner bits are (x, y, z); each walks
// from corner 0 to corner 7 along the axes in one of the six orders.
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

}  // namespace

Surface marching_tetrahedra(const Grid& grid, const std::function<double(const Vec3&)>& f) {
  const int nx = grid.nx, ny = grid.ny, nz = grid.nz;
  const auto node = [&](int i, int j, int k) {
    return static_cast<std::int64_t>(k) * nx * ny + static_cast<std::int64_t>(j) * nx + i;
  };
  const auto position = [&](std::int64_t id) {
    const int i = static_cast<int>(id % nx);
    const int j = static_cast<int>((id / nx) % ny);
    const int k = static_cast<int>(id / (static_cast<std::int64_t>(nx) * ny));
    return Vec3(grid.origin + grid.spacing * Vec3(i, j, k));
  };

  // Sampling dominates the cost; nodes are independent, so the result does not depend on the
  // thread schedule.
  std::vector<double> value(static_cast<std::size_t>(nx) * ny * nz);
  tbb::parallel_for(0, nz, [&](int k) {
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) value[node(i, j, k)] = f(position(node(i, j, k)));
  });

  Surface out;
  std::unordered_map<std::uint64_t, int> edge_vertex;
  const auto vertex_on = [&](std::int64_t inside, std::int64_t outside) {
    const std::uint64_t key = static_cast<std::uint64_t>(std::min(inside, outside)) << 32 |
                              static_cast<std::uint64_t>(std::max(inside, outside));
    auto [it, fresh] = edge_vertex.emplace(key, out.num_vertices());
    if (fresh) {
      const double fi = value[inside], fo = value[outside];
      // Kept off the nodes so that no two output vertices coincide.
      const double t = std::clamp(fi / (fi - fo), 0.02, 0.98);
      out.vertices.push_back(position(inside) + t * (position(outside) - position(inside)));
    }
    return it->second;
  };
  // Orientation comes from the sign of an integer determinant of corner offsets, never from a
  // (possibly tiny) triangle's floating-point normal.
  const auto offset = [](int c) { return std::array<int, 3>{c & 1, (c >> 1) & 1, (c >> 2) & 1}; };
  const auto det = [&](int base, int c0, int c1, int c2) {
    const auto o = offset(base), p = offset(c0), q = offset(c1), r = offset(c2);
    const int a[3] = {p[0] - o[0], p[1] - o[1], p[2] - o[2]};
    const int b[3] = {q[0] - o[0], q[1] - o[1], q[2] - o[2]};
    const int d[3] = {r[0] - o[0], r[1] - o[1], r[2] - o[2]};
    return a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) + a[2] * (b[0] * d[1] - b[1] * d[0]);
  };
  const auto emit = [&](int a, int b, int c, bool keep) {
    if (keep)
      out.faces.push_back({a, b, c});
    else
      out.faces.push_back({a, c, b});
  };

  for (int k = 0; k + 1 < nz; ++k) {
    for (int j = 0; j + 1 < ny; ++j) {
      for (int i = 0; i + 1 < nx; ++i) {
        std::array<std::int64_t, 8> corner;
        int inside_count = 0;
        for (int c = 0; c < 8; ++c) {
          corner[c] = node(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          inside_count += value[corner[c]] < 0;
        }
        if (inside_count == 0 || inside_count == 8) continue;
        for (const auto& tet : kTets) {
          // Corner numbers (0..7) of the tetrahedron's inside and outside nodes.
          std::array<int, 4> in{}, outside{};
          int n_in = 0, n_out = 0;
          for (int c : tet) {
            if (value[corner[c]] < 0)
              in[n_in++] = c;
            else
              outside[n_out++] = c;
          }
          if (n_in == 0 || n_out == 0) continue;
          const auto vertex = [&](int ci, int co) { return vertex_on(corner[ci], corner[co]); };
          if (n_in == 1) {
            // Points on three rays from the inside node: outward iff the rays are right-handed.
            emit(vertex(in[0], outside[0]), vertex(in[0], outside[1]), vertex(in[0], outside[2]),
                 det(in[0], outside[0], outside[1], outside[2]) > 0);
          } else if (n_in == 3) {
            emit(vertex(in[0], outside[0]), vertex(in[1], outside[0]), vertex(in[2], outside[0]),
                 det(outside[0], in[0], in[1], in[2]) < 0);
          } else {
            const int e00 = vertex(in[0], outside[0]), e01 = vertex(in[0], outside[1]);
            const int e11 = vertex(in[1], outside[1]), e10 = vertex(in[1], outside[0]);
            const bool keep = det(in[0], in[1], outside[0], outside[1]) > 0;
            emit(e00, e01, e11, keep);
            emit(e00, e11, e10, keep);
          }
        }
      }
    }
  }
  return out;
}

}  // namespace graft::synth
