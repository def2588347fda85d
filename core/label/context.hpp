#pragma once
// Contextual label features (Kalogerakis, Hertzmann and Singh 2010, whose descriptors van Kaick et
// al. 2011 uses): a first classifier labels the mesh from its geometry alone; each face then sees
// how that first labeling is spread around it, pooled over the geodesic rings of the shape context
// (what lies just around a face, and farther away), and a second classifier decides from both (the
// model's probabilities are the geometric mean of the two stages: model.cpp). A fin face learns
// that it borders the body on one side; a tail face that the body is far off on every side.
//
// Per face, for K labels: its own first-stage probabilities (K columns), then per ring the
// area-weighted mean of the first-stage probabilities of the source cells at that distance
// (SourceGeometry::kRings x K columns; zero for an empty ring).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/label/features.hpp"

namespace graft::label {

int context_columns(int labels);
std::vector<std::string> context_names(const std::vector<std::string>& labels);

// `prob`: faces x labels, rows summing to 1; `area`: per face.
FeatureMatrix context_features(const SourceGeometry& geometry, const std::vector<double>& area,
                               const Eigen::MatrixXd& prob);

}  // namespace graft::label
