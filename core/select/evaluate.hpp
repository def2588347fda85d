#pragma once
// The retrieval evaluation of METHOD §5: how well the ellipsoid finds the region of the same
// meaning on other meshes, scored by area-weighted IoU, beside baselines.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/select/query.hpp"
#include "core/synth/canonical.hpp"

namespace graft::select {

// Area-weighted intersection over union of two sorted vertex sets (1 when both are empty).
double weighted_iou(const std::vector<int>& a, const std::vector<int>& b, const std::vector<double>& area);

// One way of turning a selection into retrieved vertices on a target.
struct Retriever {
  std::string name;          // e.g. "ellipsoid/code/max"
  bool hypersphere = false;  // stop at the initialization (Eq. 2)
  Energy energy = Energy::Code;
  bool same_label = false;  // baseline: every target vertex of the selection's majority label
  // Set: the answer comes from elsewhere (the structural mode, which reads no descriptor and no
  // label): (source entry, painted vertices, target entry) -> ascending target vertices.
  std::function<std::vector<int>(int, const std::vector<int>&, int)> answer;
};

// The default set compared: hypersphere, the three energies, and the same-label baseline.
std::vector<Retriever> default_retrievers();

struct Score {
  double sum = 0.0;
  int count = 0;
  double mean() const { return count ? sum / count : 0.0; }
};

// scores[retriever][group][label]
using ScoreTable = std::map<std::string, std::map<std::string, std::map<std::string, Score>>>;

// Part retrieval: for every source mesh and label l, select the vertices of l's faces, fit, query
// every other mesh of the same group (category), score against that mesh's vertices of l.
// `group_of_entry` names each entry's category (e.g. its folder).
void evaluate_part_retrieval(const QueryIndex& index, const std::vector<std::string>& group_of_entry,
                             const std::vector<Retriever>& retrievers, const FitOptions& fit,
                             const AnswerOptions& answer, ScoreTable& scores);

// Sub-part retrieval (METHOD §5) on a generated database: on every source mesh, brush disks of
// each radius (a fraction of the source's bounding-box diagonal) around `seeds` deterministic
// surface points; fit, query every other mesh of the same group (family), score against the
// disk mapped through the canonical coordinates together with its mirror image (the
// descriptors cannot tell left from right, the query finds both sides, as in the paper's
// Fig. 2). Entries with an empty `canonical[entry].vertex` are skipped.
// scores[retriever][group]["r=<radius>"].
struct SubpartOptions {
  std::vector<double> radii{0.05, 0.1, 0.2};
  int seeds = 6;           // disks per source mesh and radius
  unsigned long seed = 1;  // of the disk centers
};
// `creature_of_entry` (optional, one key per entry): meshes of one creature (a generated
// database's `_lo` and `_hi` twins) are never each other's targets, so that a disk is not
// scored on a copy of its own mesh at another resolution.
void evaluate_subpart_retrieval(const QueryIndex& index, const std::vector<std::string>& group_of_entry,
                                const std::vector<synth::CanonicalCoords>& canonical,
                                const std::vector<Retriever>& retrievers, const FitOptions& fit,
                                const AnswerOptions& answer, const SubpartOptions& options, ScoreTable& scores,
                                const std::vector<std::string>& creature_of_entry = {});

// Sub-part retrieval on real labeled meshes (docs/RETRIEVAL.md, protocol `landmarks`): on every
// source mesh, a brush disk of each radius (a fraction of the bounding diagonal) around one
// occurrence of each landmark (find_landmarks), fitted and queried on every other mesh of the
// group that has the landmark. Truth: the disks of the painted share of the target's area
// around every occurrence there (grown along edges, grow_by_area). Scores per radius key k:
// scores[retriever][group][k] IoU, [k + "/hit"] the share of answers holding an occurrence,
// [k + "/empty"] the share of empty answers, [k + "/distance"] the edge distance from the
// nearest occurrence to the answer over sqrt(target area), non-empty answers only;
// [k + "/at/" + landmark] the IoU of one landmark.
// One scored answer of the landmark protocol, to find and look at the worst ones.
struct LandmarkCase {
  std::string retriever, landmark;
  int source = -1, target = -1;  // entries
  int at = -1;                   // the source vertex the disk is painted around
  double radius = 0.0;           // fraction of the source's bounding diagonal
  double iou = 0.0;
  bool hit = false;
};
// With `cases`, every scored answer is appended there too.
void evaluate_landmark_retrieval(const QueryIndex& index, const std::vector<std::string>& group_of_entry,
                                 const std::vector<Retriever>& retrievers, const FitOptions& fit,
                                 const AnswerOptions& answer, const std::vector<double>& radii, ScoreTable& scores,
                                 std::vector<LandmarkCase>* cases = nullptr);
// The vertex sets of one case again (deterministic): the painted disk on the source, the answer
// and the truth on the target (sorted). `retriever` must not be the same-label baseline.
struct LandmarkCaseSets {
  std::vector<int> disk, answer, truth;
};
LandmarkCaseSets landmark_case_sets(const QueryIndex& index, const LandmarkCase& c, const Retriever& retriever,
                                    const FitOptions& fit, const AnswerOptions& answer);

// The mirror image of a creature's canonical coordinates: bones *_l <-> *_r (and _fl <-> _fr,
// _hl <-> _hr), rest x negated. map_vertex_set(mirrored(a), S, b) is S's mirror image on b.
synth::CanonicalCoords mirrored(const synth::CanonicalCoords& c);

// The ground truth of a sub-part: `vertices` of `from` mapped to `to`, with its mirror image.
std::vector<int> subpart_truth(const synth::CanonicalCoords& from, const std::vector<int>& vertices,
                               const synth::CanonicalCoords& to);

// The radius label of the score table, e.g. "r=0.05".
std::string radius_key(double r);

// The vertices of `mesh` with the most common label of `selection` (the same-label baseline
// source side) as a label key, or "" for an unlabeled selection.
std::string majority_label(const Mesh& mesh, const std::vector<int>& selection);

// Vertices of the faces whose label's key is `key` (empty when the mesh lacks it).
std::vector<int> vertices_with_label(const Mesh& mesh, const std::string& key);

}  // namespace graft::select
