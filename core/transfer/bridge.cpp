// The bridge of the fusion: the triangle strip that joins a hole's loop to its patch's loop.
#include "core/transfer/fuse.hpp"

#include <algorithm>
#include <limits>

namespace graft::transfer {

std::vector<Tri> bridge_loops(const std::vector<int>& a, const std::vector<int>& b,
                              const std::vector<Vec3>& positions) {
  std::vector<Tri> out;
  if (a.size() < 2 || b.size() < 2) return out;
  std::vector<int> r(b.rbegin(), b.rend());  // runs along `a`
  std::size_t start = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < r.size(); ++j) {
    const double d = (positions[r[j]] - positions[a[0]]).squaredNorm();
    if (d < best) {
      best = d;
      start = j;
    }
  }
  std::rotate(r.begin(), r.begin() + static_cast<long>(start), r.end());
  const std::size_t n = a.size(), m = r.size();
  std::size_t i = 0, j = 0;
  auto A = [&](std::size_t k) { return a[k % n]; };
  auto B = [&](std::size_t k) { return r[k % m]; };
  while (i < n || j < m) {
    bool advance_a;
    // States (n, 0) and (0, m) would reuse the first diagonal (a0, b0) a third time.
    if (i == n || (i + 1 == n && j == 0)) {
      advance_a = false;
    } else if (j == m || (j + 1 == m && i == 0)) {
      advance_a = true;
    } else {
      const double da = (positions[A(i + 1)] - positions[B(j)]).squaredNorm();
      const double db = (positions[A(i)] - positions[B(j + 1)]).squaredNorm();
      advance_a = da <= db;
    }
    if (advance_a) {
      out.push_back({A(i), A(i + 1), B(j)});
      ++i;
    } else {
      out.push_back({A(i), B(j + 1), B(j)});
      ++j;
    }
  }
  return out;
}

}  // namespace graft::transfer
