#include "core/geodesic/geodesic.hpp"

namespace graft::geodesic {

std::vector<double> distance(const Surface& surface, const std::vector<int>& sources, Method method) {
  switch (method) {
    case Method::Exact:
      return ExactSolver(surface).distance(sources);
    case Method::Heat:
      return HeatSolver(surface).distance(sources);
    case Method::ExactCgal:
      return ExactReferenceSolver(surface).distance(sources);
  }
  return {};
}

}  // namespace graft::geodesic
