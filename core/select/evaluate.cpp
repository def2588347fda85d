#include "core/select/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>

#include <tbb/parallel_for.h>

#include "core/mesh/topology.hpp"
#include "core/select/brush.hpp"
#include "core/select/landmarks.hpp"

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
  return {{"hypersphere", true, Energy::Code, false, {}},
          {"ellipsoid/code", false, Energy::Code, false, {}},
          {"ellipsoid/paper", false, Energy::Paper, false, {}},
          {"ellipsoid/balanced", false, Energy::Balanced, false, {}},
          {"same-label", false, Energy::Code, true, {}}};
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
                             const std::vector<Retriever>& retrievers, const FitOptions& fit,
                             const AnswerOptions& answer, ScoreTable& scores) {
  const auto& entries = index.database().entries();
  for (std::size_t s = 0; s < entries.size(); ++s) {
    if (!entries[s].labeled()) continue;
    const Mesh& source = *entries[s].mesh;
    for (int l = 0; l < static_cast<int>(source.label_names().size()); ++l) {
      const std::vector<int> selection = source.label_vertices(l);
      if (selection.empty()) continue;
      const std::string key = label_key(source.label_names()[l]);
      const Painted painted =
          painted_region(source, index.descriptor(static_cast<int>(s)), selection, answer.placement_weight > 0.0);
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
          const std::vector<int> got =
              r.same_label ? truth : index.query_entry(e, static_cast<int>(t), painted, answer);
          Score& sc = scores[r.name][group_of_entry[s]][key];
          sc.sum += weighted_iou(got, truth, index.vertex_areas(static_cast<int>(t)));
          ++sc.count;
        }
      }
    }
  }
}

namespace {

std::uint64_t splitmix(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::string mirror_name(const std::string& n) {
  for (const auto& [a, b] : std::vector<std::pair<std::string, std::string>>{
           {"_fl", "_fr"}, {"_fr", "_fl"}, {"_hl", "_hr"}, {"_hr", "_hl"}, {"_l", "_r"}, {"_r", "_l"}}) {
    if (n.size() > a.size() && n.compare(n.size() - a.size(), a.size(), a) == 0)
      return n.substr(0, n.size() - a.size()) + b;
  }
  return n;
}

std::vector<int> union_of(const std::vector<int>& a, const std::vector<int>& b) {
  std::vector<int> out;
  std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

}  // namespace

std::string radius_key(double r) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "r=%.3g", r);
  return buf;
}

synth::CanonicalCoords mirrored(const synth::CanonicalCoords& c) {
  synth::CanonicalCoords m = c;
  std::vector<int> to(c.bone_names.size());
  for (std::size_t b = 0; b < c.bone_names.size(); ++b) {
    const auto it = std::find(c.bone_names.begin(), c.bone_names.end(), mirror_name(c.bone_names[b]));
    to[b] = it == c.bone_names.end() ? static_cast<int>(b) : static_cast<int>(it - c.bone_names.begin());
  }
  for (auto& p : m.vertex) {
    if (p.bone >= 0 && p.bone < static_cast<int>(to.size())) p.bone = to[p.bone];
    p.rest.x() = -p.rest.x();
  }
  return m;
}

std::vector<int> subpart_truth(const synth::CanonicalCoords& from, const std::vector<int>& vertices,
                               const synth::CanonicalCoords& to) {
  return union_of(synth::map_vertex_set(from, vertices, to), synth::map_vertex_set(mirrored(from), vertices, to));
}

void evaluate_subpart_retrieval(const QueryIndex& index, const std::vector<std::string>& group_of_entry,
                                const std::vector<synth::CanonicalCoords>& canonical,
                                const std::vector<Retriever>& retrievers, const FitOptions& fit,
                                const AnswerOptions& answer, const SubpartOptions& options, ScoreTable& scores,
                                const std::vector<std::string>& creature_of_entry) {
  const auto& entries = index.database().entries();
  auto twins = [&](int a, int b) {
    return a < static_cast<int>(creature_of_entry.size()) && b < static_cast<int>(creature_of_entry.size()) &&
           !creature_of_entry[a].empty() && creature_of_entry[a] == creature_of_entry[b];
  };
  const int n = static_cast<int>(entries.size());
  auto usable = [&](int e) {
    return entries[e].labeled() && !group_of_entry[e].empty() && e < static_cast<int>(canonical.size()) &&
           canonical[e].vertex.size() == static_cast<std::size_t>(entries[e].mesh->num_vertices());
  };
  for (int s = 0; s < n; ++s) {
    if (!usable(s)) continue;
    const Mesh& source = *entries[s].mesh;
    const synth::CanonicalCoords mirror = mirrored(canonical[s]);
    // For every target: its vertex -> nearest source vertex, directly and mirrored (computed once).
    std::map<int, std::pair<std::vector<int>, std::vector<int>>> nearest;
    for (int t = 0; t < n; ++t) {
      if (t == s || !usable(t) || group_of_entry[t] != group_of_entry[s] || twins(s, t)) continue;
      nearest[t] = {synth::nearest_canonical(canonical[s], canonical[t]),
                    synth::nearest_canonical(mirror, canonical[t])};
    }
    if (nearest.empty()) continue;
    const double diagonal = bounding_diagonal(source);
    std::uint64_t state = options.seed * 0x100000001B3ull + static_cast<std::uint64_t>(s);
    std::vector<SurfacePoint> centers;
    for (int i = 0; i < options.seeds; ++i) {
      SurfacePoint p;
      p.face = static_cast<int>(splitmix(state) % static_cast<std::uint64_t>(source.num_faces()));
      centers.push_back(p);
    }
    for (double radius : options.radii) {
      const std::string key = radius_key(radius);
      for (const SurfacePoint& c : centers) {
        const std::vector<int> disk = brush_disk(source, c, radius * diagonal);
        if (disk.empty()) continue;
        std::vector<char> in(source.num_vertices(), 0);
        for (int v : disk) in[v] = 1;
        const std::string label = majority_label(source, disk);
        const Painted painted = painted_region(source, index.descriptor(s), disk, true);
        for (const Retriever& r : retrievers) {
          Ellipsoid e;
          if (!r.same_label && !r.answer) {
            e = r.hypersphere ? hypersphere(index.descriptor(s), disk)
                              : fit_ellipsoid(source, index.descriptor(s), disk, [&] {
                                  FitOptions f = fit;
                                  f.energy = r.energy;
                                  return f;
                                }());
          }
          for (const auto& [t, nn] : nearest) {
            std::vector<int> truth;
            for (int v = 0; v < static_cast<int>(nn.first.size()); ++v) {
              if ((nn.first[v] >= 0 && in[nn.first[v]]) || (nn.second[v] >= 0 && in[nn.second[v]])) truth.push_back(v);
            }
            const std::vector<int> got =
                r.same_label ? vertices_with_label(*entries[t].mesh, label) : index.query_entry(e, t, painted, answer);
            Score& sc = scores[r.name][group_of_entry[s]][key];
            sc.sum += weighted_iou(got, truth, index.vertex_areas(t));
            ++sc.count;
          }
        }
      }
    }
  }
}

namespace {

// A surface point exactly at vertex `at`: one of its faces, weight 1 on that corner.
SurfacePoint evaluate_point_at_vertex(const Mesh& mesh, int at) {
  SurfacePoint c;
  const TriMesh& tri = mesh.tri();
  const auto vh = tri.vertex_handle(static_cast<unsigned>(at));
  for (auto fh : tri.vf_range(vh)) {
    c.face = fh.idx();
    int corner = 0;
    for (auto w : tri.fv_range(fh)) {
      c.bary[corner] = w == vh ? 1.0 : 0.0;
      ++corner;
    }
    break;
  }
  return c;
}

}  // namespace

LandmarkCaseSets landmark_case_sets(const QueryIndex& index, const LandmarkCase& c, const Retriever& r,
                                    const FitOptions& fit, const AnswerOptions& answer) {
  const auto& entries = index.database().entries();
  const Mesh& source = *entries.at(c.source).mesh;
  const Mesh& target = *entries.at(c.target).mesh;
  LandmarkCaseSets out;
  out.disk = brush_disk(source, evaluate_point_at_vertex(source, c.at), c.radius * bounding_diagonal(source));
  if (out.disk.empty()) return out;
  const Painted painted = painted_region(source, index.descriptor(c.source), out.disk, true);
  if (r.answer) {
    out.answer = r.answer(c.source, out.disk, c.target);
  } else {
    FitOptions f = fit;
    f.energy = r.energy;
    const Ellipsoid e = r.hypersphere ? hypersphere(index.descriptor(c.source), out.disk)
                                      : fit_ellipsoid(source, index.descriptor(c.source), out.disk, f);
    out.answer = index.query_entry(e, c.target, painted, answer);
  }
  for (auto& l : find_landmarks(target)) {
    if (l.name != c.landmark) continue;
    const std::vector<double>& area = index.vertex_areas(c.target);
    out.truth = grow_by_area(target, area, l.vertices, painted.share * index.total_area(c.target), true);
  }
  std::sort(out.truth.begin(), out.truth.end());
  return out;
}

namespace {

// How far the placement prior puts the painted place from the landmark's nearest occurrence on
// target `t` (normalized units; the frame alone, whatever the weight), where there is a prior;
// and how often there is none.
void evaluate_placement_error(const QueryIndex& index, const Painted& painted, const AnswerOptions& answer, int t,
                              const std::vector<int>& occurrences, const std::string& key, const std::string& name,
                              std::map<std::string, Score>& cell) {
  const auto mapped = map_placement(painted.placement, index.placement_frame(t), answer.placement_from);
  double error = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& m : mapped) {
    for (int v : occurrences) error = std::min(error, (index.normalized_position(t, v) - m).norm());
  }
  if (std::isfinite(error)) {
    cell[key + "/placement_error"].sum += error;
    ++cell[key + "/placement_error"].count;
    cell[key + "/placement_error/at/" + name].sum += error;
    ++cell[key + "/placement_error/at/" + name].count;
  }
  cell[key + "/placement_none"].sum += mapped.empty() ? 1.0 : 0.0;
  ++cell[key + "/placement_none"].count;
}

}  // namespace

void evaluate_landmark_retrieval(const QueryIndex& index, const std::vector<std::string>& group_of_entry,
                                 const std::vector<Retriever>& retrievers, const FitOptions& fit,
                                 const AnswerOptions& answer, const std::vector<double>& radii, ScoreTable& scores,
                                 std::vector<LandmarkCase>* cases) {
  const auto& entries = index.database().entries();
  const int n = static_cast<int>(entries.size());
  auto usable = [&](int e) { return entries[e].labeled() && !group_of_entry[e].empty(); };
  // Landmarks of every mesh, and each one's occurrences by name.
  std::vector<std::map<std::string, std::vector<int>>> landmarks(static_cast<std::size_t>(n));
  tbb::parallel_for(0, n, [&](int e) {
    if (!usable(e)) return;
    for (auto& l : find_landmarks(*entries[e].mesh)) landmarks[e][l.name] = std::move(l.vertices);
  });
  std::mutex lock;
  tbb::parallel_for(0, n, [&](int s) {
    if (!usable(s)) return;
    ScoreTable mine;
    std::vector<LandmarkCase> my_cases;
    const Mesh& source = *entries[s].mesh;
    const double diagonal = bounding_diagonal(source);
    for (const auto& [name, occurrences] : landmarks[s]) {
      const int at = occurrences.front();
      const SurfacePoint c = evaluate_point_at_vertex(source, at);
      if (c.face < 0) continue;
      for (double radius : radii) {
        const std::string key = radius_key(radius);
        const std::vector<int> disk = brush_disk(source, c, radius * diagonal);
        if (disk.empty()) continue;
        const Painted painted = painted_region(source, index.descriptor(s), disk, true);
        const std::string label = majority_label(source, disk);
        for (const Retriever& r : retrievers) {
          Ellipsoid e;
          if (!r.same_label && !r.answer) {
            FitOptions f = fit;
            f.energy = r.energy;
            e = r.hypersphere ? hypersphere(index.descriptor(s), disk)
                              : fit_ellipsoid(source, index.descriptor(s), disk, f);
          }
          for (int t = 0; t < n; ++t) {
            if (t == s || !usable(t) || group_of_entry[t] != group_of_entry[s]) continue;
            const auto it = landmarks[t].find(name);
            if (it == landmarks[t].end()) continue;
            const Mesh& target = *entries[t].mesh;
            const std::vector<double>& area = index.vertex_areas(t);
            double total = 0.0;
            for (double a : area) total += a;
            const std::vector<int> truth = grow_by_area(target, area, it->second, painted.share * total, true);
            const std::vector<int> got = r.answer       ? r.answer(s, disk, t)
                                         : r.same_label ? vertices_with_label(target, label)
                                                        : index.query_entry(e, t, painted, answer);
            auto& cell = mine[r.name][group_of_entry[s]];
            const double iou = weighted_iou(got, truth, area);
            cell[key].sum += iou;
            ++cell[key].count;
            // Per landmark too, to find the worst cases.
            cell[key + "/at/" + name].sum += iou;
            ++cell[key + "/at/" + name].count;
            cell[key + "/empty"].sum += got.empty() ? 1.0 : 0.0;
            ++cell[key + "/empty"].count;
            bool hit = false;
            for (int v : it->second) hit = hit || std::binary_search(got.begin(), got.end(), v);
            cell[key + "/hit"].sum += hit ? 1.0 : 0.0;
            ++cell[key + "/hit"].count;
            if (cases) my_cases.push_back({r.name, name, s, t, at, radius, iou, hit});
            if (!r.same_label && !r.answer)
              evaluate_placement_error(index, painted, answer, t, it->second, key, name, cell);
            if (!got.empty()) {
              const std::vector<double> d = edge_distances(target, got);
              double best = std::numeric_limits<double>::infinity();
              for (int v : it->second) best = std::min(best, d[v]);
              if (std::isfinite(best)) {
                cell[key + "/distance"].sum += best / std::sqrt(total);
                ++cell[key + "/distance"].count;
              }
            }
          }
        }
      }
    }
    const std::lock_guard<std::mutex> guard(lock);
    if (cases) cases->insert(cases->end(), my_cases.begin(), my_cases.end());
    for (auto& [r, by_group] : mine) {
      for (auto& [g, by_key] : by_group) {
        for (auto& [k, sc] : by_key) {
          scores[r][g][k].sum += sc.sum;
          scores[r][g][k].count += sc.count;
        }
      }
    }
  });
}

}  // namespace graft::select
