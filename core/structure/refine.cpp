#include "core/structure/refine.hpp"

#include <algorithm>
#include <cmath>

#include "core/label/face_graph.hpp"
#include "core/label/graph_cut.hpp"

namespace graft::structure {

Labels refine_borders(const Mesh& mesh, const Labels& labels, const RefineOptions& options) {
  const int nf = mesh.num_faces();
  const int nl = static_cast<int>(labels.names.size());
  if (nl < 2 || static_cast<int>(labels.face.size()) != nf || !(options.reach > 0)) return labels;
  for (int l : labels.face)
    if (l < 0 || l >= nl) return labels;  // an unlabeled face: nothing to carry
  const label::FaceGraph g = label::face_graph(mesh.to_surface());
  if (g.arcs.empty()) return labels;
  const double sqrt_area = std::sqrt(std::max(g.total_area, 1e-300));
  label::LabelingEnergy e;
  e.unary = Eigen::MatrixXd::Zero(nf, nl);
  const double per_area = 1.0 / (options.reach * sqrt_area);
  for (int f = 0; f < nf; ++f)
    for (int l = 0; l < nl; ++l)
      if (l != labels.face[f]) e.unary(f, l) = g.area[f] * per_area;
  e.arcs = g.arcs;
  e.weight.resize(g.arcs.size());
  for (std::size_t k = 0; k < g.arcs.size(); ++k)
    e.weight[k] = g.length[k] * label::crease_weight(g.angle[k], g.concave[k]);
  e.compat = Eigen::MatrixXd::Ones(nl, nl) - Eigen::MatrixXd::Identity(nl, nl);
  Labels out = labels;
  out.face = label::alpha_beta_swap(e, labels.face, options.sweeps).labels;
  return out;
}

}  // namespace graft::structure
