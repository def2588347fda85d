#include "core/synth/shapes.hpp"

#include <cmath>

namespace graft::synth {

Surface bumpy_torus(int nu, int nv) {
  Surface s;
  const double pi2 = 6.283185307179586;
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      const double u = pi2 * i / nu, v = pi2 * j / nv;
      const double r = 0.35 + 0.02 * std::sin(9 * u) * std::sin(7 * v);
      s.vertices.emplace_back((1 + r * std::cos(v)) * std::cos(u), r * std::sin(v),
                              (1 + r * std::cos(v)) * std::sin(u));
    }
  }
  auto id = [&](int i, int j) { return (i % nu) * nv + (j % nv); };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      s.faces.push_back({id(i, j), id(i, j + 1), id(i + 1, j)});
      s.faces.push_back({id(i + 1, j), id(i, j + 1), id(i + 1, j + 1)});
    }
  }
  return s;
}

}  // namespace graft::synth
