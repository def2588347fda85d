#pragma once
// The scan of one mesh's prepared arrays (MeshView) by an ellipsoid, shared by QueryIndex (an
// in-memory database) and StoreIndex (the memory-mapped store): core/select/query.cpp.
#include <algorithm>
#include <cstddef>
#include <limits>
#include <vector>

#include "core/select/query.hpp"

namespace graft::select::view_scan {

// The dimensions a query on one mesh scans, with their centers and 1/a^2, as floats.
struct ScanTerms {
  std::vector<int> dims;
  std::vector<float> center, inv2;
  // The placement prior (places empty: none): w min(|x - p|^2, cap2) added to a slot's q, p the
  // nearest of `places` (float x, y, z each), computed where q is (placement_term), and its
  // least value over each block's position box per block of kStoreClusterSize slots (the blocks'
  // bounds stay bounds, and a query reads the positions of the blocks it computes alone).
  std::vector<float> places;
  float place_weight = 0.0f, place_cap2 = 0.0f;
  std::vector<double> extra_floor;
};
// The prior's term of one slot (0 without a prior), the same float operations everywhere.
inline float placement_term(const MeshView& p, const ScanTerms& t, long slot) {
  if (t.places.empty()) return 0.0f;
  float best = std::numeric_limits<float>::infinity();
  for (std::size_t c = 0; c + 2 < t.places.size(); c += 3) {
    const float dx = p.position[0][slot] - t.places[c];
    const float dy = p.position[1][slot] - t.places[c + 1];
    const float dz = p.position[2][slot] - t.places[c + 2];
    best = std::min(best, dx * dx + dy * dy + dz * dz);
  }
  return t.place_weight * std::min(best, t.place_cap2);
}

ScanTerms scan_terms(const MeshView& p, const Ellipsoid& e, AbsentLabel absent);
// Adds the placement prior of `o` to `t` (nothing when it is off, the painting has no placement
// or the mesh no frame, or the two share too few labels).
void add_placement(const MeshView& p, ScanTerms& t, const Painted& painted, const AnswerOptions& o);
// Every scanned axis at most `cap` long, in descriptor units (0: no cap).
void cap_scan_axes(ScanTerms& t, double cap);
// False when no vertex of the mesh can be inside (its bounds are outside the ellipsoid).
bool view_may_intersect(const MeshView& p, const ScanTerms& t);
double view_q(const MeshView& p, const ScanTerms& t, int v);
double view_slot_q(const MeshView& p, const ScanTerms& t, int slot);  // the same by slot
// The vertices with q < 1; `prune` skips the clusters whose lower bound is 1 or more.
std::vector<int> view_inside(const MeshView& p, const ScanTerms& t, bool prune);
// Whether the mesh has a label the painting lies on (true when the painting lies on none).
bool view_has_meaning(const MeshView& p, const Painted& painted);
// The sized answer (Extent::Share): regions swept by increasing q up to the painted share.
std::vector<std::vector<int>> view_sized(const MeshView& p, const ScanTerms& t, const Painted& painted,
                                         const AnswerOptions& o, bool prune);
// The same regions (vertex indices, sorted) with each vertex's slot beside it, in the same order.
struct SizedGroups {
  std::vector<std::vector<int>> vertices;
  // Per region, the slots; the sweep's per-thread scratch (no allocation per mesh), valid until the
  // next sweep on this thread. Null: look them up (vertex_slot).
  const std::vector<std::vector<int>>* slots = nullptr;
};
SizedGroups view_sized_groups(const MeshView& p, const ScanTerms& t, const Painted& painted, const AnswerOptions& o,
                              bool prune);
// One-time set-up of the query's threads, so that the first query of a process does not pay for
// it: starts TBB's workers, sizes every thread's sweep scratch for meshes of up to `largest`
// vertices and writes it once, and writes `answer_bytes` (over all threads) of malloc's memory
// that the answers will reuse. Page faults are dear (about 20 us each in this virtual machine),
// so a first query that touched all of this afresh took several milliseconds more.
void prepare_threads(long largest, std::size_t answer_bytes);
MeshResult view_result(const MeshView& p, const Ellipsoid& e, const Painted& painted, const AnswerOptions& options,
                       bool with_regions, AbsentLabel absent);

}  // namespace graft::select::view_scan
