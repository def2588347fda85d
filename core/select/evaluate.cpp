#include "core/select/evaluate.hpp"

#include <algorithm>
#include <iterator>

namespace graft::select {

double weighted_iou(const std::vector<int>& a, const std::vector<int>& b, const std::vector<double>& area) {
  double inter = 0.0, uni = 0.0;
  std::size_t i = 0, j = 0;
  while (i < a.size() || j < b.size()) {
    if (j == b.size() || (i < a.size() && a[i] < b[j])) {
      uni += area[a[i++]];
    } else if (i == a.size() || b[j] < a[i]) {
      uni += area[b[j++]];
    } else {
      inter += area[a[i]];
      uni += area[a[i]];
      ++i;
      ++j;
    }
  }
  return uni > 0 ? inter / uni : 1.0;
}

std::vector<Retriever> default_retrievers() {
  return {{"hypersphere", true, Energy::Code, false},
          {"ellipsoid/code", false, Energy::Code, false},
          {"ellipsoid/paper", false, Energy::Paper, false},
          {"ellipsoid/balanced", false, Energy::Balanced, false},
          {"same-label", false, Energy::Code, true}};
}

std::string majority_label(const Mesh& mesh, const std::vector<int>& selection) {
  if (!mesh.has_labels()) return "";
  std::vector<char> in(mesh.num_vertices(), 0);
  for (int v : selection) in[v] = 1;
  std::vector<int> votes(mesh.label_names().size(), 0);
  const TriMesh& tri = mesh.tri();
  for (auto fh : tri.faces()) {
    const int l = mesh.face_label(fh.idx());
    if (l < 0) continue;
    bool all = true;
    for (auto vh : tri.fv_range(fh)) all = all && in[vh.idx()];
    if (all) ++votes[l];
  }
  const auto best = std::max_element(votes.begin(), votes.end());
  if (best == votes.end() || *best == 0) return "";
  return label_key(mesh.label_names()[best - votes.begin()]);
}

std::vector<int> vertices_with_label(const Mesh& mesh, const std::string& key) {
  const int l = mesh.labels().find(key);
  return l < 0 ? std::vector<int>{} : mesh.label_vertices(l);
}

void evaluate_part_retrieval(const QueryIndex& index, const std::vector<std::string>& group_of_entry,
                             const std::vector<Retriever>& retrievers, const FitOptions& fit, ScoreTable& scores) {
  const auto& entries = index.database().entries();
  for (std::size_t s = 0; s < entries.size(); ++s) {
    if (!entries[s].labeled()) continue;
    const Mesh& source = *entries[s].mesh;
    for (int l = 0; l < static_cast<int>(source.label_names().size()); ++l) {
      const std::vector<int> selection = source.label_vertices(l);
      if (selection.empty()) continue;
      const std::string key = label_key(source.label_names()[l]);
      for (const Retriever& r : retrievers) {
        Ellipsoid e;
        if (!r.same_label) {
          if (r.hypersphere) {
            e = hypersphere(index.descriptor(static_cast<int>(s)), selection);
          } else {
            FitOptions f = fit;
            f.energy = r.energy;
            e = fit_ellipsoid(source, index.descriptor(static_cast<int>(s)), selection, f);
          }
        }
        for (std::size_t t = 0; t < entries.size(); ++t) {
          if (t == s || !entries[t].labeled() || group_of_entry[t] != group_of_entry[s]) continue;
          const Mesh& target = *entries[t].mesh;
          const std::vector<int> truth = vertices_with_label(target, key);
          if (truth.empty()) continue;  // the target lacks the part: nothing to score against
          const std::vector<int> got = r.same_label ? truth : index.query_entry(e, static_cast<int>(t));
          Score& sc = scores[r.name][group_of_entry[s]][key];
          sc.sum += weighted_iou(got, truth, index.vertex_areas(static_cast<int>(t)));
          ++sc.count;
        }
      }
    }
  }
}

}  // namespace graft::select
