#include "core/structure/reeb_graph.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "core/geodesic/geodesic.hpp"
#include "core/mesh/topology.hpp"
#include "core/util/error.hpp"
#include "core/util/timing.hpp"

namespace graft::structure {
namespace {

struct ReebFaceGeometry {
  std::vector<Vec3> centroid;
  std::vector<double> area;
};

ReebFaceGeometry reeb_face_geometry(const Mesh& mesh) {
  const TriMesh& tri = mesh.tri();
  ReebFaceGeometry g;
  g.centroid.resize(tri.n_faces());
  g.area.resize(tri.n_faces());
  for (auto fh : tri.faces()) {
    Vec3 c(0, 0, 0);
    for (auto vh : tri.fv_range(fh)) {
      const auto& p = tri.point(vh);
      c += Vec3(p[0], p[1], p[2]);
    }
    g.centroid[fh.idx()] = c / 3.0;
    g.area[fh.idx()] = tri.calc_face_area(fh);
  }
  return g;
}

Vec3 reeb_point(const TriMesh& tri, int v) {
  const auto& p = tri.point(TriMesh::VertexHandle(v));
  return Vec3(p[0], p[1], p[2]);
}

// Farthest-point sampling in space: spreads the integral's sources over every limb, which is all
// the integral needs (their weights come from the geodesic Voronoi areas afterwards).
std::vector<int> reeb_spread_sources(const TriMesh& tri, int count) {
  const int n = static_cast<int>(tri.n_vertices());
  count = std::min(count, n);
  std::vector<int> sources;
  if (count <= 0) return sources;
  Vec3 c(0, 0, 0);
  for (int v = 0; v < n; ++v) c += reeb_point(tri, v);
  c /= n;
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
  int next = 0;
  double far = -1;
  for (int v = 0; v < n; ++v) {
    const double d = (reeb_point(tri, v) - c).squaredNorm();
    if (d > far) far = d, next = v;
  }
  for (int k = 0; k < count; ++k) {
    sources.push_back(next);
    const Vec3 s = reeb_point(tri, next);
    double best = -1;
    for (int v = 0; v < n; ++v) {
      nearest[v] = std::min(nearest[v], (reeb_point(tri, v) - s).squaredNorm());
      if (nearest[v] > best) best = nearest[v], next = v;
    }
  }
  return sources;
}

std::vector<double> reeb_integral_geodesic(const Mesh& mesh, int source_count) {
  const Surface surface = mesh.to_surface();
  const std::vector<int> sources = reeb_spread_sources(mesh.tri(), source_count);
  geodesic::HeatOptions ho;
  // Single-source fields averaged over many sources: the prefactored solve's small bias washes
  // out in the integral, and it is several times faster than a factorization per source.
  ho.dirichlet = false;
  const geodesic::HeatSolver solver(surface, ho);
  std::vector<std::vector<double>> dist(sources.size());
  tbb::parallel_for(0, static_cast<int>(sources.size()), [&](int k) { dist[k] = solver.distance({sources[k]}); });
  const int n = surface.num_vertices();
  // Each source stands for the area of its geodesic Voronoi cell (Hilaga et al.'s base vertices
  // weighted by their areas).
  const std::vector<double> va = vertex_areas(mesh);
  std::vector<double> weight(sources.size(), 0.0);
  for (int v = 0; v < n; ++v) {
    int best = -1;
    double bd = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < sources.size(); ++k)
      if (dist[k][v] < bd) bd = dist[k][v], best = static_cast<int>(k);
    if (best >= 0) weight[best] += va[v];
  }
  std::vector<double> mu(n, 0.0);
  for (int v = 0; v < n; ++v) {
    double sum = 0, wsum = 0;
    for (std::size_t k = 0; k < sources.size(); ++k) {
      if (!std::isfinite(dist[k][v])) continue;  // another component: outside this one's integral
      sum += weight[k] * std::max(0.0, dist[k][v]);
      wsum += weight[k];
    }
    mu[v] = wsum > 0 ? sum / wsum : 0.0;
  }
  return mu;
}

// Legendre polynomials P_0..P_degree at x, by Bonnet's recurrence.
void reeb_legendre(double x, int degree, double* p) {
  p[0] = 1.0;
  if (degree >= 1) p[1] = x;
  for (int l = 1; l < degree; ++l) p[l + 1] = ((2 * l + 1) * x * p[l] - l * p[l - 1]) / (l + 1);
}

std::vector<double> reeb_descriptor(const ReebFaceGeometry& geo, const std::vector<int>& faces, const ReebOptions& o) {
  const int shells = std::max(1, o.descriptor_shells), degree = std::max(0, o.descriptor_degree);
  std::vector<double> out(static_cast<std::size_t>(shells) * (degree + 1), 0.0);
  double total = 0;
  for (int f : faces) total += geo.area[f];
  if (faces.empty() || total <= 0) return out;
  // Area-weighted samples: every face when few, else systematic sampling along the cumulative
  // area (deterministic, so a graph is reproducible).
  std::vector<Vec3> x;
  std::vector<double> w;
  const int n = std::max(1, o.descriptor_samples);
  if (static_cast<int>(faces.size()) <= n) {
    for (int f : faces) x.push_back(geo.centroid[f]), w.push_back(geo.area[f] / total);
  } else {
    double acc = 0;
    std::size_t i = 0;
    for (int k = 0; k < n; ++k) {
      const double target = (k + 0.5) * total / n;
      while (i + 1 < faces.size() && acc + geo.area[faces[i]] < target) acc += geo.area[faces[i++]];
      x.push_back(geo.centroid[faces[i]]);
      w.push_back(1.0 / n);
    }
  }
  Vec3 c(0, 0, 0);
  for (std::size_t i = 0; i < x.size(); ++i) c += w[i] * x[i];
  double rmax = 0;
  std::vector<double> r(x.size());
  std::vector<Vec3> u(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    r[i] = (x[i] - c).norm();
    rmax = std::max(rmax, r[i]);
    u[i] = r[i] > 0 ? Vec3((x[i] - c) / r[i]) : Vec3(0, 0, 1);
  }
  std::vector<std::vector<int>> in_shell(shells);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const int s = rmax > 0 ? std::min(shells - 1, static_cast<int>(r[i] / rmax * shells)) : 0;
    in_shell[s].push_back(static_cast<int>(i));
  }
  std::vector<double> p(degree + 1);
  for (int s = 0; s < shells; ++s) {
    double* e = &out[static_cast<std::size_t>(s) * (degree + 1)];
    const auto& ids = in_shell[s];
    for (std::size_t a = 0; a < ids.size(); ++a) {
      for (std::size_t b = a; b < ids.size(); ++b) {
        reeb_legendre(std::clamp(u[ids[a]].dot(u[ids[b]]), -1.0, 1.0), degree, p.data());
        const double ww = w[ids[a]] * w[ids[b]] * (a == b ? 1.0 : 2.0);
        for (int l = 0; l <= degree; ++l) e[l] += ww * p[l];
      }
    }
    for (int l = 0; l <= degree; ++l) e[l] = std::sqrt(std::max(0.0, e[l] * (2 * l + 1) / (4 * M_PI)));
  }
  return out;
}

struct ReebPatch {
  std::vector<int> faces;
  double area = 0;
  std::map<int, double> border;  // neighbour patch -> shared edge length
  bool alive = true;
};

void reeb_merge(std::vector<ReebPatch>& patches, int from, int into) {
  ReebPatch& a = patches[from];
  ReebPatch& b = patches[into];
  b.faces.insert(b.faces.end(), a.faces.begin(), a.faces.end());
  b.area += a.area;
  for (const auto& [n, len] : a.border) {
    if (n == into) continue;
    b.border[n] += len;
    patches[n].border.erase(from);
    patches[n].border[into] += len;
  }
  b.border.erase(from);
  a.alive = false;
  a.faces.clear();
  a.border.clear();
}

double reeb_patch_mean(const ReebPatch& p, const std::vector<double>& face_f, const std::vector<double>& area) {
  double s = 0, w = 0;
  for (int f : p.faces) s += face_f[f] * area[f], w += area[f];
  return w > 0 ? s / w : 0.0;
}

}  // namespace

std::string to_string(Function f) { return f == Function::Centroid ? "centroid" : "geodesic"; }

Function parse_function(const std::string& name) {
  if (name == "centroid") return Function::Centroid;
  if (name == "geodesic") return Function::Geodesic;
  throw InputError("unknown function '" + name + "' (use centroid or geodesic)");
}

std::vector<std::vector<int>> ReebGraph::children() const {
  std::vector<std::vector<int>> c(nodes.size());
  for (const auto& a : arcs) c[a.from].push_back(a.to);
  return c;
}

std::vector<std::vector<int>> ReebGraph::parents() const {
  std::vector<std::vector<int>> c(nodes.size());
  for (const auto& a : arcs) c[a.to].push_back(a.from);
  return c;
}

std::vector<double> scalar_function(const Mesh& mesh, const ReebOptions& options, bool* plateau) {
  const TriMesh& tri = mesh.tri();
  const int n = mesh.num_vertices();
  std::vector<double> f(n, 0.0);
  if (options.function == Function::Centroid) {
    const auto geo = reeb_face_geometry(mesh);
    Vec3 c(0, 0, 0);
    double total = 0;
    for (std::size_t k = 0; k < geo.area.size(); ++k) c += geo.area[k] * geo.centroid[k], total += geo.area[k];
    if (total > 0) c /= total;
    for (int v = 0; v < n; ++v) f[v] = (reeb_point(tri, v) - c).norm();
  } else {
    f = reeb_integral_geodesic(mesh, std::max(1, options.geodesic_sources));
  }
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double x : f) lo = std::min(lo, x), hi = std::max(hi, x);
  const bool flat = n == 0 || !(hi - lo > 1e-6 * std::max(bounding_diagonal(mesh), 1e-300));
  if (plateau) *plateau = flat;
  if (flat || !options.equalize) {
    for (double& x : f) x = flat ? 0.0 : (x - lo) / (hi - lo);
    return f;
  }
  // A monotone change of f keeps every level set, hence the graph's topology; it only moves the
  // cuts. Ties share the lowest rank so that equal values stay equal.
  const std::vector<double> va = vertex_areas(mesh);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return f[a] < f[b]; });
  double total = 0;
  for (double a : va) total += a;
  std::vector<double> g(n, 0.0);
  double below = 0;
  for (int k = 0; k < n;) {
    int e = k;
    while (e < n && f[order[e]] == f[order[k]]) ++e;
    for (int i = k; i < e; ++i) g[order[i]] = total > 0 ? below / total : 0.0;
    for (int i = k; i < e; ++i) below += va[order[i]];
    k = e;
  }
  return g;
}

std::vector<std::vector<int>> descendants(const ReebGraph& graph) {
  const auto ch = graph.children();
  const int n = static_cast<int>(graph.nodes.size());
  std::vector<std::vector<int>> out(n);
  std::vector<int> mark(n, -1), stack;
  for (int s = 0; s < n; ++s) {
    stack.assign(1, s);
    mark[s] = s;
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      out[s].push_back(v);
      for (int c : ch[v])
        if (mark[c] != s) mark[c] = s, stack.push_back(c);
    }
    std::sort(out[s].begin(), out[s].end());
  }
  return out;
}

std::vector<double> subpart_descriptor(const Mesh& mesh, const std::vector<int>& faces, const ReebOptions& options) {
  return reeb_descriptor(reeb_face_geometry(mesh), faces, options);
}

// The construction in its order (the function, bands, patches, simplification, nodes and arcs),
// the steps marked below; they hand each other the per-face patch ids and the patch adjacency.
// NOLINTNEXTLINE(readability-function-size): see above.
ReebGraph build_reeb_graph(const Mesh& mesh, const ReebOptions& options) {
  if (mesh.num_faces() == 0) throw InputError(mesh.origin + ": the mesh has no faces");
  if (options.bands < 1) throw InputError("the Reeb graph needs at least one band");
  const TriMesh& tri = mesh.tri();
  ReebGraph g;
  auto t0 = std::chrono::steady_clock::now();
  g.vertex_f = scalar_function(mesh, options, &g.plateau);
  if (g.plateau)
    g.warnings.push_back(mesh.origin + ": the function " + to_string(options.function) +
                         " is constant (a plateau): the graph is one node");
  g.function_ms = ms_since(t0);
  t0 = std::chrono::steady_clock::now();

  const int nf = mesh.num_faces();
  const ReebFaceGeometry geo = reeb_face_geometry(mesh);
  double total_area = 0;
  for (double a : geo.area) total_area += a;
  if (!(total_area > 0)) throw InputError(mesh.origin + ": the mesh has no area");
  std::vector<double> face_f(nf, 0.0);
  std::vector<int> band(nf, 0);
  for (auto fh : tri.faces()) {
    double s = 0;
    for (auto vh : tri.fv_range(fh)) s += g.vertex_f[vh.idx()];
    face_f[fh.idx()] = s / 3.0;
    band[fh.idx()] = g.plateau ? 0 : std::min(options.bands - 1, static_cast<int>(face_f[fh.idx()] * options.bands));
  }

  // Patches: connected components of the faces of one band, through shared edges.
  std::vector<int> patch_of(nf, -1);
  std::vector<ReebPatch> patches;
  std::vector<int> stack;
  for (int s = 0; s < nf; ++s) {
    if (patch_of[s] >= 0) continue;
    const int id = static_cast<int>(patches.size());
    patches.emplace_back();
    patch_of[s] = id;
    stack.assign(1, s);
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      patches[id].faces.push_back(f);
      patches[id].area += geo.area[f];
      for (auto nh : tri.ff_range(TriMesh::FaceHandle(f))) {
        const int o = nh.idx();
        if (patch_of[o] < 0 && band[o] == band[f]) patch_of[o] = id, stack.push_back(o);
      }
    }
  }
  for (auto eh : tri.edges()) {
    if (tri.is_boundary(eh)) continue;
    const int a = patch_of[tri.face_handle(tri.halfedge_handle(eh, 0)).idx()];
    const int b = patch_of[tri.face_handle(tri.halfedge_handle(eh, 1)).idx()];
    if (a == b) continue;
    const double len = tri.calc_edge_length(eh);
    patches[a].border[b] += len;
    patches[b].border[a] += len;
  }

  // Simplification, smallest first: a patch below min_area joins the neighbour it shares the
  // longest border with. Slicing noise (a bump crossing a level, a band's sliver) goes, while
  // limbs and the body, far above the threshold, stay as they were cut.
  const double threshold = options.min_area * total_area;
  for (;;) {
    int smallest = -1;
    for (int p = 0; p < static_cast<int>(patches.size()); ++p) {
      if (!patches[p].alive || patches[p].border.empty() || patches[p].area >= threshold) continue;
      if (smallest < 0 || patches[p].area < patches[smallest].area) smallest = p;
    }
    if (smallest < 0) break;
    int into = -1;
    double longest = -1;
    for (const auto& [n, len] : patches[smallest].border)
      if (len > longest) longest = len, into = n;
    reeb_merge(patches, smallest, into);
  }
  if (options.collapse_chains) {
    for (bool changed = true; changed;) {
      changed = false;
      for (int p = 0; p < static_cast<int>(patches.size()) && !changed; ++p) {
        if (!patches[p].alive) continue;
        const double fp = reeb_patch_mean(patches[p], face_f, geo.area);
        std::vector<int> lower;
        for (const auto& [n, len] : patches[p].border)
          if (reeb_patch_mean(patches[n], face_f, geo.area) < fp) lower.push_back(n);
        if (lower.size() != 1) continue;
        int higher_of_parent = 0;
        const double fq = reeb_patch_mean(patches[lower[0]], face_f, geo.area);
        for (const auto& [n, len] : patches[lower[0]].border)
          if (reeb_patch_mean(patches[n], face_f, geo.area) > fq) ++higher_of_parent;
        if (higher_of_parent != 1) continue;
        reeb_merge(patches, p, lower[0]);
        changed = true;
      }
    }
  }

  // Nodes in ascending mean function value, so node 0 is the lowest and arcs run up.
  std::vector<int> alive;
  std::vector<double> mean(patches.size(), 0.0);
  for (int p = 0; p < static_cast<int>(patches.size()); ++p) {
    if (!patches[p].alive) continue;
    alive.push_back(p);
    mean[p] = reeb_patch_mean(patches[p], face_f, geo.area);
  }
  std::stable_sort(alive.begin(), alive.end(), [&](int a, int b) { return mean[a] < mean[b]; });
  std::vector<int> node_of(patches.size(), -1);
  for (int k = 0; k < static_cast<int>(alive.size()); ++k) node_of[alive[k]] = k;
  g.nodes.resize(alive.size());
  g.face_node.assign(nf, -1);
  const double sqrt_area = std::sqrt(total_area);
  for (int k = 0; k < static_cast<int>(alive.size()); ++k) {
    ReebPatch& p = patches[alive[k]];
    ReebNode& node = g.nodes[k];
    std::sort(p.faces.begin(), p.faces.end());
    node.faces = p.faces;
    node.area = p.area / total_area;
    node.f_mean = mean[alive[k]];
    node.f_min = std::numeric_limits<double>::infinity();
    node.f_max = -node.f_min;
    for (int f : p.faces) {
      g.face_node[f] = k;
      for (auto vh : tri.fv_range(TriMesh::FaceHandle(f))) {
        node.f_min = std::min(node.f_min, g.vertex_f[vh.idx()]);
        node.f_max = std::max(node.f_max, g.vertex_f[vh.idx()]);
      }
    }
    for (const auto& [n, len] : p.border) {
      const int other = node_of[n];
      if (other > k) g.arcs.push_back({k, other, len / sqrt_area});
    }
  }
  std::sort(g.arcs.begin(), g.arcs.end(),
            [](const ReebArc& a, const ReebArc& b) { return std::tie(a.from, a.to) < std::tie(b.from, b.to); });
  g.graph_ms = ms_since(t0);
  t0 = std::chrono::steady_clock::now();

  const auto below = descendants(g);
  tbb::parallel_for(0, static_cast<int>(g.nodes.size()), [&](int k) {
    std::vector<int> faces;
    double area = 0;
    for (int d : below[k]) {
      faces.insert(faces.end(), g.nodes[d].faces.begin(), g.nodes[d].faces.end());
      area += g.nodes[d].area;
    }
    std::sort(faces.begin(), faces.end());
    g.nodes[k].subgraph_area = area;
    g.nodes[k].descriptor = reeb_descriptor(geo, faces, options);
  });
  g.descriptor_ms = ms_since(t0);
  return g;
}

std::vector<Vec3> node_centroids(const Mesh& mesh, const ReebGraph& graph) {
  const ReebFaceGeometry geo = reeb_face_geometry(mesh);
  std::vector<Vec3> out(graph.nodes.size(), Vec3::Zero());
  for (std::size_t k = 0; k < graph.nodes.size(); ++k) {
    double w = 0.0;
    for (int f : graph.nodes[k].faces) {
      if (f < 0 || f >= static_cast<int>(geo.area.size()))
        throw InputError("node_centroids: the graph is not this mesh's");
      out[k] += geo.area[f] * geo.centroid[f];
      w += geo.area[f];
    }
    if (w > 0.0) out[k] /= w;
  }
  return out;
}

nlohmann::json ReebGraph::to_json() const {
  nlohmann::json j;
  j["plateau"] = plateau;
  j["nodes"] = nlohmann::json::array();
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    const ReebNode& n = nodes[k];
    j["nodes"].push_back({{"id", k},
                          {"range", {n.f_min, n.f_max}},
                          {"f_mean", n.f_mean},
                          {"area", n.area},
                          {"subgraph_area", n.subgraph_area},
                          {"faces", n.faces},
                          {"descriptor", n.descriptor}});
  }
  j["arcs"] = nlohmann::json::array();
  for (const ReebArc& a : arcs) j["arcs"].push_back({{"from", a.from}, {"to", a.to}, {"contour", a.contour}});
  j["warnings"] = warnings;
  j["timings_ms"] = {{"function", function_ms},
                     {"graph", graph_ms},
                     {"descriptor", descriptor_ms},
                     {"total", function_ms + graph_ms + descriptor_ms}};
  return j;
}

}  // namespace graft::structure
