#include "core/geodesic/intrinsic_triangulation.hpp"

#include <algorithm>
#include <cmath>

namespace graft::geodesic::detail {

double twice_area(double a, double b, double c) {
  // Sort a >= b >= c, then Kahan's formula.
  if (a < b) std::swap(a, b);
  if (a < c) std::swap(a, c);
  if (b < c) std::swap(b, c);
  const double p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
  return p > 0.0 ? 0.5 * std::sqrt(p) : 0.0;
}

IntrinsicTriangulation::IntrinsicTriangulation(const Surface& surface, const FaceAdjacency& adjacency) {
  std::vector<int> index(surface.num_faces(), -1);
  for (int f = 0; f < surface.num_faces(); ++f) {
    if (!adjacency.usable[f]) continue;
    index[f] = static_cast<int>(faces.size());
    Face face;
    const Tri& t = surface.faces[f];
    for (int k = 0; k < 3; ++k) {
      face.v[k] = t[k];
      face.len[k] = (surface.vertices[t[(k + 1) % 3]] - surface.vertices[t[k]]).norm();
      face.twin[k] = -1;
    }
    faces.push_back(face);
  }
  for (int f = 0; f < surface.num_faces(); ++f) {
    if (index[f] < 0) continue;
    for (int k = 0; k < 3; ++k) {
      if (adjacency.end(f, k) - adjacency.begin(f, k) != 1) continue;
      const int g = adjacency.others[adjacency.begin(f, k)];
      // Consistent orientation: the other face runs the edge the other way.
      if (surface.faces[g / 3][g % 3] != surface.faces[f][(k + 1) % 3]) continue;
      faces[index[f]].twin[k] = 3 * index[g / 3] + g % 3;
    }
  }
}

namespace {
// Cotangent of the angle opposite side a in a triangle with sides a, b, c.
double cotan_opposite(double a, double b, double c) {
  const double area2 = twice_area(a, b, c);
  return (b * b + c * c - a * a) / (2.0 * std::max(area2, 1e-300));
}
}  // namespace

void IntrinsicTriangulation::make_delaunay() {
  std::vector<int> stack;
  std::vector<char> queued(3 * faces.size(), 0);
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
    for (int k = 0; k < 3; ++k)
      if (faces[f].twin[k] >= 0) {
        stack.push_back(3 * f + k);
        queued[3 * f + k] = 1;
      }
  const long long budget = 10LL * static_cast<long long>(stack.size()) + 100;
  while (!stack.empty() && flips < budget) {
    const int code = stack.back();
    stack.pop_back();
    queued[code] = 0;
    const int f = code / 3, k = code % 3;
    const int twin = faces[f].twin[k];
    if (twin < 0) continue;
    const int g = twin / 3, kk = twin % 3;
    if (g == f) continue;
    Face& F = faces[f];
    Face& G = faces[g];
    const double lab = F.len[k], lbc = F.len[(k + 1) % 3], lca = F.len[(k + 2) % 3];
    const double lad = G.len[(kk + 1) % 3], ldb = G.len[(kk + 2) % 3];
    // Delaunay: the two angles opposite the edge sum to at most pi.
    if (cotan_opposite(lab, lbc, lca) + cotan_opposite(lab, ldb, lad) >= -1e-12) continue;
    const int a = F.v[k], b = F.v[(k + 1) % 3], c = F.v[(k + 2) % 3], d = G.v[(kk + 2) % 3];
    const int n1 = F.twin[(k + 1) % 3], n2 = F.twin[(k + 2) % 3];
    const int n3 = G.twin[(kk + 1) % 3], n4 = G.twin[(kk + 2) % 3];
    bool self = c == d;
    for (int nb : {n1, n2, n3, n4}) self = self || (nb >= 0 && (nb / 3 == f || nb / 3 == g));
    if (self) continue;
    // Unfold: a = (0,0), b = (lab, 0), c above, d below; the new edge is |cd|.
    const double xc = (lca * lca - lbc * lbc + lab * lab) / (2.0 * lab);
    const double yc = std::sqrt(std::max(0.0, lca * lca - xc * xc));
    const double xd = (lad * lad - ldb * ldb + lab * lab) / (2.0 * lab);
    const double yd = -std::sqrt(std::max(0.0, lad * lad - xd * xd));
    const double lcd = std::hypot(xc - xd, yc - yd);
    if (!(lcd > 0.0) || twice_area(lca, lad, lcd) <= 0.0 || twice_area(ldb, lbc, lcd) <= 0.0) continue;
    // F becomes (c, a, d), G becomes (d, b, c); edge 2 of each is the new diagonal.
    F = Face{{c, a, d}, {lca, lad, lcd}, {n2, n3, 3 * g + 2}};
    G = Face{{d, b, c}, {ldb, lbc, lcd}, {n4, n1, 3 * f + 2}};
    const int outer[4] = {n2, n3, n4, n1};
    const int inner[4] = {3 * f, 3 * f + 1, 3 * g, 3 * g + 1};
    for (int i = 0; i < 4; ++i) {
      if (outer[i] >= 0) faces[outer[i] / 3].twin[outer[i] % 3] = inner[i];
      for (int e : {inner[i], outer[i]})
        if (e >= 0 && !queued[e] && faces[e / 3].twin[e % 3] >= 0) {
          stack.push_back(e);
          queued[e] = 1;
        }
    }
    ++flips;
  }
}

}  // namespace graft::geodesic::detail
