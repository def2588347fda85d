#pragma once
// The extended Reeb graph (ERG) of a position-invariant function on a triangle mesh and the
// surface decomposition it induces (Biasotti, Marini, Spagnuolo and Falcidieno 2006, "Sub-part
// correspondence using structure and geometry", Sec. 3.1; the ERG of Biasotti 2004).
//
// Faces are assigned to level bands of the function by the mean of their vertex values; the
// connected components of each band are the patches (nodes); two patches that share an edge are
// joined by an arc directed from the lower to the higher mean function value, so the graph is
// acyclic whatever the topology of the mesh. Each node carries a rotation-invariant descriptor of
// the sub-part below it (its own patch and those of every node it reaches).
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "core/mesh/mesh.hpp"

namespace graft::structure {

enum class Function {
  Centroid,  // distance from the area-weighted centre of mass
  Geodesic,  // integral geodesic distance (Hilaga, Shinagawa, Kohmura and Kunii 2001)
};
std::string to_string(Function f);
Function parse_function(const std::string& name);  // "centroid" or "geodesic"; InputError otherwise

struct ReebOptions {
  Function function = Function::Geodesic;  // the function sliced
  int bands = 12;                          // level bands over the function's range (equal widths)
  bool equalize = false;                   // f -> the share of the area below f (same level sets, bands of
                                           // equal area; compares across meshes despite a long limb)
  int geodesic_sources = 24;               // Geodesic: heat-method sources, farthest-point sampled
  double min_area = 0.004;                 // patches below this share of the area merge into a neighbour
  bool collapse_chains = false;            // merge a node into its only parent when that parent has only it
  int descriptor_shells = 4;               // spherical harmonic descriptor: concentric shells
  int descriptor_degree = 7;               // and frequencies 0..degree per shell
  int descriptor_samples = 512;            // area-weighted surface samples per sub-part
};

struct ReebNode {
  std::vector<int> faces;          // the patch, ascending face indices
  double f_min = 0, f_max = 0;     // the function's range over the patch's vertices (normalized 0..1)
  double f_mean = 0;               // area-weighted mean over the patch (orders the arcs)
  double area = 0;                 // the patch, as a share of the mesh's area
  double subgraph_area = 0;        // the sub-part (the patch and every node it reaches), a share
  std::vector<double> descriptor;  // of the sub-part, scaled on its own
};

struct ReebArc {
  int from = 0, to = 0;  // from the lower f_mean to the higher
  double contour = 0;    // shared border length over sqrt(mesh area)
};

struct ReebGraph {
  std::vector<ReebNode> nodes;
  std::vector<ReebArc> arcs;
  std::vector<int> face_node;    // face index -> node
  std::vector<double> vertex_f;  // the normalized function (0..1) per vertex
  bool plateau = false;          // the function was constant: one node holds the whole mesh
  std::vector<std::string> warnings;
  double function_ms = 0, graph_ms = 0, descriptor_ms = 0;

  // Out- and in-neighbours per node (built from arcs).
  std::vector<std::vector<int>> children() const;
  std::vector<std::vector<int>> parents() const;
  nlohmann::json to_json() const;
};

// The normalized function per vertex (0 at its minimum, 1 at its maximum; all 0 on a plateau).
// `plateau` receives whether the range was below 1e-6 of the bounding diagonal.
std::vector<double> scalar_function(const Mesh& mesh, const ReebOptions& options, bool* plateau = nullptr);

// The graph, its decomposition and the descriptors. Throws InputError for a mesh without faces.
ReebGraph build_reeb_graph(const Mesh& mesh, const ReebOptions& options = {});

// Nodes reachable from each node along the arcs, the node itself included (ascending).
std::vector<std::vector<int>> descendants(const ReebGraph& graph);

// Each node's patch's area-weighted centroid (where the window draws the node). Throws
// InputError when a node names a face the mesh lacks.
std::vector<Vec3> node_centroids(const Mesh& mesh, const ReebGraph& graph);

// The rotation-invariant spherical harmonic descriptor (Kazhdan, Funkhouser and Rusinkiewicz
// 2003) of a set of faces, on area-weighted surface samples instead of a voxel grid: the samples
// are centred on their centroid and scaled by their largest radius (each sub-part on its own),
// binned into `shells` concentric shells, and each shell's energy per frequency l = 0..degree is
// reported (its square root). The energy of a frequency is rotation-invariant; it is computed by
// the addition theorem, sum over sample pairs of w_i w_j (2l+1)/(4 pi) P_l(cos angle), so no
// coefficient is ever formed.
std::vector<double> subpart_descriptor(const Mesh& mesh, const std::vector<int>& faces, const ReebOptions& options);

}  // namespace graft::structure
