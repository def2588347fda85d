#include "core/transfer/evaluate.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "core/mesh/topology.hpp"
#include "core/util/error.hpp"

namespace graft::transfer {

namespace {

// Cutting the label out must remove at most this multiple of its area: the cut takes one more
// ring of faces, and pieces it encloses (a part hanging off the removed one) go with it.
constexpr double kPartAreaFactor = 1.6;

double label_area(const Mesh& mesh, int label) {
  double a = 0.0;
  const TriMesh& tri = mesh.tri();
  for (int f = 0; f < mesh.num_faces(); ++f) {
    if (mesh.face_label(f) == label) a += tri.calc_face_area(TriMesh::FaceHandle(f));
  }
  return a;
}

// Empty when `key` is a part of `mesh` that a swap can replace; else why not.
std::string part_problem(const Mesh& mesh, const std::string& key) {
  const int label = mesh.labels().find(key);
  if (label == Labels::kNone) return "the mesh has no such label";
  const std::vector<int> selection = mesh.label_vertices(label);
  try {
    const Cut cut = cut_selection(mesh, selection);
    double removed = 0.0;
    for (const auto& h : cut.holes) removed += h.area;
    const double own = label_area(mesh, label);
    if (removed > kPartAreaFactor * own) {
      return "cutting it out takes other parts with it (" + std::to_string(removed / std::max(own, 1e-300)) +
             " times its area)";
    }
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// One loop over the pairs of a split, each swap measured as the docs describe it (direction, gap,
// clean surface, timings), the measurements side by side.
// NOLINTNEXTLINE(readability-function-size): see above.
TransferEvaluation evaluate_transfer(const select::QueryIndex& index, const std::vector<std::string>& group,
                                     const TransferEvalOptions& o, const std::function<void(int, int)>& progress) {
  const auto& entries = index.database().entries();
  if (o.split != "all" && o.split != "dev" && o.split != "test") {
    throw InputError("split must be all, dev or test (got " + o.split + ")");
  }
  std::map<std::string, std::vector<int>> members;
  for (std::size_t e = 0; e < entries.size() && e < group.size(); ++e) {
    if (!group[e].empty() && entries[e].labeled()) members[group[e]].push_back(static_cast<int>(e));
  }
  TransferEvaluation out;
  std::map<std::pair<int, std::string>, std::string> problem;  // (entry, label key) -> why not a part
  auto problem_of = [&](int e, const std::string& key) -> const std::string& {
    const auto k = std::make_pair(e, key);
    auto it = problem.find(k);
    if (it == problem.end()) it = problem.emplace(k, part_problem(*entries[e].mesh, key)).first;
    return it->second;
  };
  std::vector<TransferCase> jobs;
  for (auto& [g, list] : members) {
    std::sort(list.begin(), list.end(), [&](int a, int b) { return entries[a].path < entries[b].path; });
    std::set<std::string> keys;
    for (int e : list) {
      for (const auto& name : entries[e].mesh->label_names()) keys.insert(label_key(name));
    }
    for (const auto& key : keys) {
      if (!o.labels.empty() && std::find(o.labels.begin(), o.labels.end(), key) == o.labels.end()) continue;
      std::vector<int> with;
      for (int e : list) {
        const int l = entries[e].mesh->labels().find(key);
        if (l != Labels::kNone && !entries[e].mesh->label_vertices(l).empty()) with.push_back(e);
      }
      if (with.size() < 2) continue;
      const int n = static_cast<int>(with.size());
      for (int k = 0; k < std::min(o.pairs, n); ++k) {
        if ((o.split == "dev" && k % 2 != 0) || (o.split == "test" && k % 2 != 1)) continue;
        TransferCase c;
        c.group = g;
        c.label = key;
        c.source = with[k];
        c.target = with[(k + 1) % n];
        c.pair = k;
        bool usable = true;
        for (int e : {c.source, c.target}) {
          const std::string& why = problem_of(e, key);
          if (!why.empty()) {
            usable = false;
            const bool listed = std::any_of(out.skipped.begin(), out.skipped.end(),
                                            [&](const SkippedLabel& s) { return s.mesh == e && s.label == key; });
            if (!listed) out.skipped.push_back({g, key, e, why});
          }
        }
        if (usable) jobs.push_back(c);
      }
    }
  }

  int done = 0;
  for (TransferCase& c : jobs) {
    const Mesh& in = *entries[c.source].mesh;
    const Mesh& tg = *entries[c.target].mesh;
    const std::vector<int> selection = in.label_vertices(in.labels().find(c.label));
    c.vertices_in = in.num_vertices();
    std::vector<int> region = o.query_region ? select::donor_region(index, c.source, selection, c.target, o.fit)
                                             : tg.label_vertices(tg.labels().find(c.label));
    try {
      if (region.empty()) throw InputError("the query found no region on the target");
      const SwapResult result =
          swap_region(in, index.descriptor(c.source), selection, tg, index.descriptor(c.target), region, o.swap);
      const SurfaceCheck check = check_surface(result.mesh);
      const auto& r = result.report;
      c.holes = r.components;
      c.components = check.components;
      c.boundary_loops = check.boundary_loops;
      c.self_intersections = check.self_intersections;
      c.manifold = check.manifold;
      c.max_gap = r.max_gap;
      c.gap_ratio = r.max_gap / std::max(bounding_diagonal(in), 1e-300);
      c.align_ms = r.align_ms;
      c.fuse_ms = r.fuse_ms;
      c.vertices_out = result.mesh.num_vertices();
      c.attempt = r.attempts;
      c.tries = r.tries;
      c.made_intersections = r.made_self_intersections();
      for (const auto& s : r.seams) c.direction_deg.push_back(s.direction_deg);
      const int in_components = connected_components(in).count;
      const int in_loops = static_cast<int>(boundary_loops(in).size());
      c.clean = check.manifold && r.made_self_intersections() == 0 && check.components == in_components &&
                check.boundary_loops == in_loops;
      if (r.made_self_intersections() > 0) {
        c.refused = true;  // as `graft swap` refuses to write it
        c.reason = "the fused surface intersects itself (" + std::to_string(r.made_self_intersections()) +
                   " face pairs made by the swap)";
      }
      c.in_place = c.clean && std::all_of(c.direction_deg.begin(), c.direction_deg.end(),
                                          [&](double d) { return d <= o.in_place_deg; });
    } catch (const InputError& e) {
      c.refused = true;
      c.reason = e.what();
    } catch (const std::exception& e) {
      // A bug, not bad input: recorded as such so that one case does not end the benchmark.
      c.refused = true;
      c.reason = std::string("internal error: ") + e.what();
    }
    out.cases.push_back(c);
    if (progress) progress(++done, static_cast<int>(jobs.size()));
  }
  return out;
}

}  // namespace graft::transfer
