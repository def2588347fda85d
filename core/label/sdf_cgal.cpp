// The shape diameter function by ray casting against CGAL's AABB tree. The only CGAL translation
// unit of core/label (a CGAL TU takes ~30 s to compile, so it stays narrow).
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/label/features.hpp"

namespace graft::label {
namespace {

using K = CGAL::Simple_cartesian<double>;
using Point = K::Point_3;
using Triangle = K::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

// Directions spread over a cone of half-angle `half` around +z (a golden-angle spiral), first
// the axis itself.
std::vector<Vec3> cone_directions(int count, double half) {
  std::vector<Vec3> dirs;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const double cos_min = std::cos(half);
  for (int i = 0; i < count; ++i) {
    const double t = count > 1 ? static_cast<double>(i) / (count - 1) : 0.0;
    const double z = 1.0 - t * (1.0 - cos_min);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    dirs.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return dirs;
}

std::vector<double> cast(const Tree& tree, const std::vector<Triangle>& tris, const FaceGraph& g,
                         const std::vector<Vec3>& cone, double sign, int* valid_faces) {
  const int nf = static_cast<int>(g.area.size());
  std::vector<double> out(nf, -1.0);
  std::vector<int> ok(nf, 0);
  tbb::parallel_for(0, nf, [&](int f) {
    const Vec3 axis = -sign * g.normal[f];
    // An orthonormal frame around the axis.
    const Vec3 helper = std::abs(axis.x()) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    const Vec3 u = axis.cross(helper).normalized();
    const Vec3 v = axis.cross(u);
    const Vec3& c = g.centroid[f];
    const Point origin(c.x(), c.y(), c.z());
    std::vector<double> lengths;
    lengths.reserve(cone.size());
    for (const Vec3& d0 : cone) {
      const Vec3 d = d0.x() * u + d0.y() * v + d0.z() * axis;
      const K::Ray_3 ray(origin, K::Vector_3(d.x(), d.y(), d.z()));
      const auto hit = tree.first_intersection(ray, [&](Iterator id) { return id - tris.begin() == f; });
      if (!hit) continue;
      const Point* p = boost::get<Point>(&hit->first);
      if (!p) continue;
      const int h = static_cast<int>(hit->second - tris.begin());
      // A ray that leaves the volume exits through the back of a face: its normal (outward,
      // flipped by `sign`) points along the ray. Hitting a front face means it went out first.
      if (sign * g.normal[h].dot(d) <= 0) continue;
      lengths.push_back(std::sqrt(CGAL::squared_distance(origin, *p)));
    }
    if (lengths.empty()) return;
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    out[f] = lengths[lengths.size() / 2];
    ok[f] = 1;
  });
  *valid_faces = 0;
  for (int x : ok) *valid_faces += x;
  return out;
}

}  // namespace

std::vector<double> shape_diameter(const Surface& s, const FaceGraph& g, int rays, double cone_degrees) {
  const int nf = s.num_faces();
  std::vector<Triangle> tris;
  tris.reserve(nf);
  auto pt = [&](int v) { return Point(s.vertices[v].x(), s.vertices[v].y(), s.vertices[v].z()); };
  for (const Tri& t : s.faces) tris.emplace_back(pt(t[0]), pt(t[1]), pt(t[2]));
  if (nf == 0) return {};
  Tree tree(tris.begin(), tris.end());
  tree.build();
  const auto cone = cone_directions(std::max(1, rays), 0.5 * cone_degrees * M_PI / 180.0);
  int valid = 0;
  std::vector<double> sdf = cast(tree, tris, g, cone, 1.0, &valid);
  // Inward-facing normals (a mesh oriented inside out): most rays would escape. Cast outward.
  if (valid < nf / 3) {
    int valid_flipped = 0;
    std::vector<double> flipped = cast(tree, tris, g, cone, -1.0, &valid_flipped);
    if (valid_flipped > valid) sdf.swap(flipped);
  }
  std::vector<double> found;
  for (double x : sdf) if (x >= 0) found.push_back(x);
  double median = 0.0;
  if (!found.empty()) {
    std::nth_element(found.begin(), found.begin() + found.size() / 2, found.end());
    median = found[found.size() / 2];
  } else {
    median = std::sqrt(g.total_area) * 0.1;  // an open sheet: no inside anywhere
  }
  for (double& x : sdf) if (x < 0) x = median;
  return sdf;
}

}  // namespace graft::label
