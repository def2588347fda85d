#pragma once
// Dense correspondence with a trained model (TC-NET, Lian et al. 2022): every vertex of a mesh
// classified onto the model's reference, turned into a map by argmax or the LAP of Eq. 5,
// cleaned by the refinement of Eqs. 6-7; a pair A -> B composed through the reference.
#include <filesystem>
#include <string>
#include <vector>

#include "core/correspond/model.hpp"
#include "core/correspond/network.hpp"
#include "core/mesh/mesh.hpp"

namespace graft::correspond {

enum class Assignment { Argmax, Lap };

struct MapOptions {
  Assignment assignment = Assignment::Lap;
  bool refine = true;
  int candidates = 16;          // reference vertices kept per vertex (the LAP's sparsity)
  double theta = 0.1;           // Eq. 6's distance threshold, times sqrt(area) of the reference
  double beta = 0.5;            // Eq. 6's share of far neighbours
  double max_size_ratio = 4.0;  // meshes above this many times the reference's vertices are refused
};

// The network's input for a mesh: features, the k nearest vertices along the surface, LLE weights.
NetInput prepare_input(const Mesh& mesh, const Surface& surface, const CorrespondModel& model);

// The network of a model, weights loaded.
Network network_from_model(const CorrespondModel& model);

struct StepTimes {
  double features = 0, network = 0, assignment = 0, refinement = 0;
};

struct ReferenceMap {
  std::vector<int> argmax;    // pi_i = argmax B_i
  std::vector<int> assigned;  // after the assignment chosen (argmax or LAP)
  std::vector<int> map;       // after the refinement (if on)
  int lap_kept_argmax = 0;    // vertices the LAP left on their argmax
  int outliers = 0;           // Eq. 6 outliers replaced
  StepTimes times;            // milliseconds
};

// Throws InputError naming the mesh if it is far larger than the reference (max_size_ratio) or
// lacks what the features need.
ReferenceMap map_to_reference(const Network& net, const CorrespondModel& model, const Mesh& mesh,
                              const MapOptions& options = {});

struct PairMap {
  std::vector<int> map;  // per source vertex, a target vertex
  StepTimes times;       // both meshes together, milliseconds
  double total_ms = 0;
  int source_outliers = 0, target_outliers = 0;
};
PairMap correspond_pair(const Network& net, const CorrespondModel& model, const Mesh& source, const Mesh& target,
                        const MapOptions& options = {});

}  // namespace graft::correspond
