#include "core/correspond/assignment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>

namespace graft::correspond {

std::vector<int> argmax_assignment(const Candidates& c) {
  std::vector<int> map(c.rows);
  for (int i = 0; i < c.rows; ++i) map[i] = c.column[static_cast<std::size_t>(i) * c.k];
  return map;
}

// The algorithm's phases (greedy start, Dijkstra on reduced costs, potentials, augmentation), marked
// below, share the duals and the scratch arrays that make an augmentation cost what it explores.
// NOLINTNEXTLINE(readability-function-size): see above.
LapSolution solve_sparse_lap(const SparseCosts& p, double unassigned_cost) {
  // Columns 0..columns-1 are real; column columns + r is row r's private "unassigned" column,
  // which makes every instance feasible. Dual feasibility: cost - u_row - v_col >= 0 on every
  // entry, = 0 on the assigned ones.
  const int n = p.rows;
  const int m = p.columns + n;
  auto entries = [&](int r, auto&& fn) {
    for (int e = p.first[r]; e < p.first[r + 1]; ++e) fn(p.column[e], p.cost[e]);
    fn(p.columns + r, unassigned_cost);
  };
  std::vector<double> u(n, 0), v(m, 0);
  std::vector<int> row_of(m, -1), col_of(n, -1);
  LapSolution sol;
  // Greedy start: each row takes its cheapest column when still free (row reduction makes it tight).
  std::vector<int> free_rows;
  for (int r = 0; r < n; ++r) {
    double best = std::numeric_limits<double>::infinity();
    int best_col = -1;
    entries(r, [&](int j, double c) {
      if (c < best || (c == best && j < best_col)) best = c, best_col = j;
    });
    u[r] = best;
    if (row_of[best_col] < 0) {
      row_of[best_col] = r;
      col_of[r] = best_col;
    } else {
      free_rows.push_back(r);
    }
  }
  // Shortest augmenting paths. Scratch arrays are reset only where touched, so an augmentation
  // costs what it explores, not O(columns).
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(m, inf);
  std::vector<int> pred(m, -1);  // the row from which the column was reached
  std::vector<char> done(m, 0);
  std::vector<int> touched, finalized;
  using Item = std::pair<double, int>;
  for (int s : free_rows) {
    ++sol.augmentations;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    auto relax = [&](int row, double base) {
      entries(row, [&](int j, double c) {
        if (done[j]) return;
        const double nd = base + c - u[row] - v[j];
        if (nd < dist[j]) {
          if (dist[j] == inf) touched.push_back(j);
          dist[j] = nd;
          pred[j] = row;
          heap.push({nd, j});
        }
      });
    };
    relax(s, 0.0);
    int sink = -1;
    double total = 0;
    while (!heap.empty()) {
      const auto [d, j] = heap.top();
      heap.pop();
      if (done[j] || d > dist[j]) continue;
      done[j] = 1;
      finalized.push_back(j);
      if (row_of[j] < 0) {
        sink = j;
        total = d;
        break;
      }
      relax(row_of[j], d);
    }
    if (sink < 0) throw std::logic_error("solve_sparse_lap: no augmenting path (the private column is always free)");
    // Potentials: finalized columns (and their rows) move by total - dist, keeping every reduced
    // cost >= 0 and making the path tight.
    u[s] += total;
    for (int j : finalized) {
      if (j == sink) continue;
      const double delta = total - dist[j];
      v[j] -= delta;
      u[row_of[j]] += delta;
    }
    // Augment along the path back to s.
    for (int j = sink;;) {
      const int r = pred[j];
      const int prev = col_of[r];
      row_of[j] = r;
      col_of[r] = j;
      if (r == s) break;
      j = prev;
    }
    for (int j : touched) dist[j] = inf, pred[j] = -1, done[j] = 0;
    for (int j : finalized) done[j] = 0;
    touched.clear();
    finalized.clear();
  }
  sol.column.assign(n, -1);
  for (int r = 0; r < n; ++r) {
    const int j = col_of[r];
    if (j >= p.columns) {
      ++sol.unassigned;
      sol.cost += unassigned_cost;
      continue;
    }
    sol.column[r] = j;
    for (int e = p.first[r]; e < p.first[r + 1]; ++e)
      if (p.column[e] == j) {
        sol.cost += p.cost[e];
        break;
      }
  }
  return sol;
}

LapAssignment lap_assignment(const Candidates& c, int reference_vertices) {
  // Costs 1 - B_ij >= 0; staying unassigned costs 1, what a reference vertex off the candidate
  // list (probability about 0) would.
  SparseCosts p;
  p.rows = c.rows;
  p.columns = reference_vertices;
  p.first.reserve(c.rows + 1);
  for (int i = 0; i < c.rows; ++i) {
    for (int j = 0; j < c.k; ++j) {
      const std::size_t e = static_cast<std::size_t>(i) * c.k + j;
      p.column.push_back(c.column[e]);
      p.cost.push_back(1.0 - static_cast<double>(c.prob[e]));
    }
    p.first.push_back(static_cast<int>(p.column.size()));
  }
  const LapSolution sol = solve_sparse_lap(p, 1.0);
  LapAssignment out;
  out.map = argmax_assignment(c);
  out.augmentations = sol.augmentations;
  for (int i = 0; i < c.rows; ++i) {
    if (sol.column[i] >= 0)
      out.map[i] = sol.column[i];
    else
      ++out.kept_argmax;
  }
  return out;
}

Refinement refine_outliers(const Surface& source, const Neighbourhoods& nbrs, const std::vector<int>& map,
                           const std::vector<Vec3>& reference_points, double reference_area, double theta,
                           double beta) {
  const int n = source.num_vertices();
  const double limit = theta * std::sqrt(reference_area);
  std::vector<char> outlier(n, 0);
  std::vector<int> inliers;
  Refinement out;
  for (int i = 0; i < n; ++i) {
    int far = 0;
    const int* row = nbrs.row(i);
    for (int j = 0; j < nbrs.k; ++j)
      if ((reference_points[map[i]] - reference_points[map[row[j]]]).norm() > limit) ++far;
    outlier[i] = far > beta * nbrs.k;
    if (outlier[i])
      ++out.outliers;
    else
      inliers.push_back(i);
  }
  out.map = map;
  if (out.outliers == 0 || inliers.empty()) return out;
  std::vector<double> dist;
  std::vector<int> nearest;
  edge_dijkstra(source, inliers, dist, &nearest);
  for (int i = 0; i < n; ++i)
    if (outlier[i] && nearest[i] >= 0) out.map[i] = map[nearest[i]];
  return out;
}

std::vector<int> compose_through_reference(const std::vector<int>& source_to_ref, const std::vector<int>& target_to_ref,
                                           const Surface& reference) {
  const int nr = reference.num_vertices();
  std::vector<int> target_at(nr, -1);
  std::vector<int> covered;
  for (int b = 0; b < static_cast<int>(target_to_ref.size()); ++b) {
    const int r = target_to_ref[b];
    if (target_at[r] < 0) {
      target_at[r] = b;
      covered.push_back(r);
    }
  }
  std::vector<double> dist;
  std::vector<int> nearest;
  edge_dijkstra(reference, covered, dist, &nearest);
  std::vector<int> map(source_to_ref.size(), 0);
  for (std::size_t a = 0; a < source_to_ref.size(); ++a) {
    const int r = nearest[source_to_ref[a]];
    // A reference vertex in a component no target vertex reaches: any covered one will do.
    map[a] = r >= 0 ? target_at[r] : (covered.empty() ? 0 : target_at[covered.front()]);
  }
  return map;
}

}  // namespace graft::correspond
