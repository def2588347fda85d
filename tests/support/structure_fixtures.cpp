#include "tests/support/structure_fixtures.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "core/synth/marching_tetrahedra.hpp"

namespace graft::test {

Surface capsule_star(const std::vector<Vec3>& tips, double radius, double spacing) {
  double reach = radius;
  for (const Vec3& t : tips) reach = std::max(reach, t.norm() + radius);
  reach += 2 * spacing;
  synth::Grid grid;
  grid.spacing = spacing;
  // An odd offset keeps grid nodes off the symmetry planes, so no node sits exactly on the surface.
  grid.origin = Vec3(-reach, -reach, -reach) + Vec3(0.013, 0.007, 0.011) * spacing;
  grid.nx = grid.ny = grid.nz = static_cast<int>(std::ceil(2 * reach / spacing)) + 1;
  return synth::marching_tetrahedra(grid, [&](const Vec3& p) {
    double d = 1e300;
    for (const Vec3& t : tips) {
      const double s = std::clamp(p.dot(t) / t.squaredNorm(), 0.0, 1.0);
      d = std::min(d, (p - s * t).norm() - radius);
    }
    return d;
  });
}

Surface capsule(double half_length, double radius, double spacing) {
  return capsule_star({Vec3(half_length, 0, 0), Vec3(-half_length, 0, 0)}, radius, spacing);
}

Surface plus_star(double arm, double radius, double spacing) {
  return capsule_star({Vec3(arm, 0, 0), Vec3(-arm, 0, 0), Vec3(0, arm, 0), Vec3(0, -arm, 0)}, radius, spacing);
}

LabeledSurface labeled_star(int variant, double spacing) {
  std::mt19937 rng(variant);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3> tips;
  for (int k = 0; k < 4; ++k) {
    const double angle = M_PI / 2 * k + 0.2 * u(rng);
    tips.push_back((1.0 + 0.15 * u(rng)) * Vec3(std::cos(angle), std::sin(angle), 0.2 * u(rng)).normalized());
  }
  LabeledSurface out;
  out.surface = capsule_star(tips, 0.22, spacing);
  out.labels.names = {"body", "arm", "hand"};
  for (const Tri& t : out.surface.faces) {
    const Vec3 c = (out.surface.vertices[t[0]] + out.surface.vertices[t[1]] + out.surface.vertices[t[2]]) / 3;
    int best = 0;
    double along = 0;
    for (int k = 0; k < 4; ++k) {
      const double s = c.dot(tips[k]) / tips[k].norm();
      if (s > along) along = s, best = k;
    }
    const double len = tips[best].norm();
    out.labels.face.push_back(c.norm() < 0.45 ? 0 : along > 0.75 * len ? 2 : 1);
  }
  return out;
}

}  // namespace graft::test
