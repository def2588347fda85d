#include "core/label/joint.hpp"

#include <algorithm>

#include "core/util/error.hpp"

namespace graft::label {

JointResult joint_labeling(const Model& m, const PreparedMesh& A, const LabelResult& ra, const PreparedMesh& B,
                           const LabelResult& rb, const std::vector<InterArc>& arcs, const EnergyParams& params) {
  JointResult r;
  r.a = ra;
  r.b = rb;
  r.nu = params.nu;
  r.inter_arcs = static_cast<int>(arcs.size());
  if (params.nu <= 0 || arcs.empty()) return r;
  const int na = A.surface.num_faces(), nb = B.surface.num_faces();
  const LabelingEnergy Ea = labeling_energy(m, A, ra.prob, params), Eb = labeling_energy(m, B, rb.prob, params);
  // One energy over both meshes: A's faces first, then B's.
  LabelingEnergy E;
  E.unary.resize(na + nb, Ea.unary.cols());
  E.unary << Ea.unary, Eb.unary;
  E.compat = m.compat;
  E.arcs = Ea.arcs;
  E.weight = Ea.weight;
  E.arcs.reserve(Ea.arcs.size() + Eb.arcs.size() + arcs.size());
  E.weight.reserve(E.arcs.capacity());
  for (std::size_t k = 0; k < Eb.arcs.size(); ++k) {
    E.arcs.push_back({Eb.arcs[k][0] + na, Eb.arcs[k][1] + na});
    E.weight.push_back(Eb.weight[k]);
  }
  for (const InterArc& c : arcs) {
    E.arcs.push_back({c.s, c.t + na});
    E.weight.push_back(params.nu * c.sigma / static_cast<double>(arcs.size()));
  }
  std::vector<int> init(ra.labels);
  init.insert(init.end(), rb.labels.begin(), rb.labels.end());
  const SwapResult s = alpha_beta_swap(E, init);
  r.a.labels.assign(s.labels.begin(), s.labels.begin() + na);
  r.b.labels.assign(s.labels.begin() + na, s.labels.end());
  r.a.energy = r.b.energy = s.energies.back();
  r.a.sweeps = r.b.sweeps = s.sweeps;
  return r;
}

JointResult label_pair(const Model& m, const PreparedMesh& A, const PreparedMesh& B, const JointOptions& o) {
  const std::vector<InterArc> arcs = inter_mesh_arcs(m.assignment, A.features, B.features);
  EnergyParams params = m.params;
  if (o.nu >= 0) params.nu = o.nu;
  const LabelResult ra = apply(m, A), rb = apply(m, B);
  return joint_labeling(m, A, ra, B, rb, arcs, params);
}

}  // namespace graft::label
