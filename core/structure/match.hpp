#pragma once
// Sub-part correspondence by an approximate maximal common subgraph of two Reeb graphs
// (Biasotti et al. 2006, Sec. 3.2, specializing the framework of Marini, Spagnuolo and Falcidieno
// 2005, "From exact to approximate maximum common subgraph"): relevant nodes seed the candidate pairs, the pair of
// smallest distance d is taken while the mapping stays a common subgraph, and the children of each taken pair join the
// candidates.
#include <nlohmann/json.hpp>

#include <vector>

#include "core/structure/reeb_graph.hpp"
#include "core/structure/refine.hpp"

namespace graft::structure {

// Defaults chosen on the development meshes (PSB 1-5 of seven categories; docs/STRUCTURE.md).
struct MatchOptions {
  bool structure = true;          // false: d is the node attributes' distance alone (no St_S, Sz_S)
  double geometry_weight = 1.0;   // relative L2 distance of the sub-part descriptors
  double function_weight = 3.0;   // |f_mean(v1) - f_mean(v2)| (f normalized 0..1 on each mesh)
  double structure_weight = 0.3;  // St_S
  double size_weight = 0.3;       // Sz_S
  // The patches' own areas (shares of their meshes), barred: Sz_S compares the sub-parts below
  // two nodes, not the patches themselves, so a wide band of a cow's torso could pair with a thin
  // ring of a dog's thigh. 1 chosen on the dev meshes (docs/STRUCTURE.md); 0: not used.
  double area_weight = 1.0;
  double max_cost = 1e300;  // pairs with a larger d are never taken
  // true: a taken pair must keep the arcs among taken nodes identical (a common *induced*
  // subgraph, what Boost's McGregor search finds). false, the default: any one-to-one map is a
  // common subgraph whose arcs are those both graphs have, as the paper's definition (by
  // subgraph isomorphism, not induced) allows; it scored 0.719 against 0.668 on the dev meshes.
  bool induced = false;
  // true: pairs from the expansion of taken pairs are taken before any further seed pair of
  // relevant nodes (grow one common subgraph as far as it goes, then start the next).
  bool expand_first = false;
  // true: every source node the matching left out but reaches through the graph gets a target
  // node too (Matching::reach): the path from its nearest matched node, followed step by step in
  // the target graph (a child to the cheapest free child, a parent to the cheapest free parent).
  // A painted head tip whose node the common subgraph never took then still finds a head tip.
  bool extend = true;
  // With node placements (match_graphs' second form): after a first matching, the rotation or
  // reflection that best carries the matched source nodes onto their targets (weighted, trimmed
  // orthogonal Procrustes on the placements) is fitted, and the matching is run again with this
  // weight times the distance between a source node, so carried, and the target node added to d.
  // The descriptors and St_S are blind to where a sub-part sits: five fingers look alike, and so
  // do an armadillo's head and the top of its shell; their places around the palm or the body do
  // not. 0: placements are not used. Chosen on the dev meshes (docs/STRUCTURE.md).
  double placement_weight = 2.0;
  int placement_rounds = 1;  // refits of the rotation, each followed by a new matching
  // true: the principal-axes starts are tried too, and the orientation whose matching has the
  // lowest mean d (an unmatched source node counting 1) is kept; false: only the first matching's fit.
  bool placement_starts = true;
  // true: an orientation is ranked by the mean of that d and the mean d of each source node's
  // cheapest target (Matching::cheapest, what the labels are carried by), both area-weighted;
  // false: by the matching's own mean d alone. Chosen on the dev meshes (docs/STRUCTURE.md).
  bool rank_cheapest = true;
};

// Where each node sits, comparable across meshes: its patch's area-weighted centroid, minus the
// mesh's area centroid, over sqrt(mesh area). Throws InputError when the graph is not the mesh's.
std::vector<Vec3> node_placement(const Mesh& mesh, const ReebGraph& graph);

// The per-node numbers St_S and Sz_S compare: degrees, and over the node's sub-graph (the node
// and every node it reaches) the node count, the sums of in- and out-degrees, and sub_s, the sum
// of its arcs' attributes (an arc's attribute: its head's share of the mesh area).
struct NodeStructure {
  int in = 0, out = 0, sub_n = 0, sub_in = 0, sub_out = 0;
  double sub_s = 0;
};
std::vector<NodeStructure> node_structure(const ReebGraph& g);

// |x1 - x2| / max(x1, x2), 0 when both are 0 (the bar of Sec. 3.2).
double relative_difference(double x1, double x2);
// St_S = (in + out + sub_n + sub_in + sub_out) / 5, each barred.
double structural_term(const NodeStructure& s1, const NodeStructure& s2);
// Sz_S = bar(sub_s).
double size_term(const NodeStructure& s1, const NodeStructure& s2);
// ||D1 - D2|| / (||D1|| + ||D2||): 0 for equal descriptors, at most 1.
double descriptor_distance(const std::vector<double>& d1, const std::vector<double>& d2);

// Nodes whose sub-graph has at least the mean sub-graph node count of their graph.
std::vector<char> relevant_nodes(const std::vector<NodeStructure>& s);

struct NodePair {
  int source = 0, target = 0;
  double cost = 0;  // d
  double geometric = 0, structural = 0, size = 0, function = 0;
  double placement = 0;  // with placements: the carried source node's distance to the target node
  double area = 0;       // the two patches' areas, barred
};

struct Matching {
  std::vector<NodePair> pairs;        // in the order taken
  std::vector<int> source_to_target;  // per source node, the target node or -1
  // Per source node: source_to_target, and with MatchOptions::extend the node its path from the
  // nearest matched node leads to for the others (-1: not reached, or extend off).
  std::vector<int> reach;
  // Per source node, d of its pair (matched) or of the step that reached it; 0 for the others.
  std::vector<double> reach_cost;
  // With placements: the rotation or reflection that carries the source's placements onto the
  // target's (the one the kept matching was run with).
  Eigen::Matrix3d orientation = Eigen::Matrix3d::Identity();
  bool oriented = false;
  // With placements: per source node, the target node of least d under that orientation, whether
  // or not the one-to-one matching paired them. The function may cut one torso in five bands and
  // another in two; a one-to-one matching must then give three bands some other node (a thigh),
  // while their cheapest node is a band of the other torso. Empty without an orientation.
  std::vector<int> cheapest;
  double ms = 0;
};

Matching match_graphs(const ReebGraph& source, const ReebGraph& target, const MatchOptions& options = {});
// The same, with MatchOptions::placement_weight applied to these node placements (node_placement
// of each mesh); without a weight, or with placements of other sizes, the first form's matching.
Matching match_graphs(const ReebGraph& source, const ReebGraph& target, const MatchOptions& options,
                      const std::vector<Vec3>& source_placement, const std::vector<Vec3>& target_placement);

// True when the pairs form a common subgraph: one-to-one, and an arc joins two taken source nodes
// exactly when one joins their targets, in the same direction.
bool is_common_subgraph(const ReebGraph& a, const ReebGraph& b, const std::vector<NodePair>& pairs);

// Each face of the source gets the label that carries most of the area of its node's target
// patch (its reached node, Matching::reach, where the matching was extended). A node left without
// one takes the label of the nearest matched node in its own graph (fewest arcs, either
// direction; ties to the smaller cost); with no match at all, the target's largest label. Returns labels in the
// target's names; A's own labels are never read.
Labels transfer_labels(const ReebGraph& source, const ReebGraph& target, const Mesh& target_mesh,
                       const Matching& matching);
// The same, with the borders then moved to the creases near them on the source mesh
// (refine_borders; `refine.reach` 0: not moved). What `graft match --transfer-labels`, the
// evaluation and the window's "label from this mesh" use.
Labels transfer_labels(const ReebGraph& source, const Mesh& source_mesh, const ReebGraph& target,
                       const Mesh& target_mesh, const Matching& matching, const RefineOptions& refine);

// For each of `faces` (source faces), the nearest face of the target patch its node is matched to
// (or reached; with `cheapest`, its node's Matching::cheapest where there is one), the face
// carried by the matching's orientation about its node's placement onto the target node's; -1
// where the node has no target, or the matching is not oriented.
std::vector<int> nearest_target_faces(const ReebGraph& source, const Mesh& source_mesh, const ReebGraph& target,
                                      const Mesh& target_mesh, const Matching& matching, const std::vector<int>& faces,
                                      bool cheapest = false);

// The share of `mesh`'s area whose label in `predicted` has the name (case-insensitively) of its
// label in `truth`.
double labeled_area_share(const Mesh& mesh, const Labels& predicted, const Labels& truth);

// The nodes a painted vertex set stands for: those with at least half of their patch's area
// painted (a face counts as painted when two of its vertices are), or else the one node with the
// largest painted share. Ascending; empty only for an empty selection.
std::vector<int> painted_nodes(const Mesh& mesh, const ReebGraph& graph, const std::vector<int>& vertices);

nlohmann::json to_json(const Matching& m, const ReebGraph& source, const ReebGraph& target);

}  // namespace graft::structure
