#pragma once
// The fusion's seam band (METHOD §4): the band around each bridge re-meshed and faired with CGAL,
// widened where the result folds, and CGAL's local self-intersection repair of what is left. Not
// part of the room's interface.
#include <vector>

#include "core/transfer/fuse.hpp"

namespace graft::transfer::detail {

// The joined surface before its band is re-meshed, in the one index space of the result: the
// kept part's vertices and faces first (numbered as the kept mesh would be), then per new part
// its faces and the bridge to its hole.
struct Joined {
  Surface surface;
  Labels labels;                  // the input's names, then the donor's that the input lacks
  std::vector<char> bridge_face;  // per face
  std::vector<int> bridge_seam;   // per face: the part a bridge face joins, -1 otherwise (grown lazily)
  // Each new part as cut from the donor, for its own intersections; their faces numbered across
  // the parts (part pi's from part_face_offset[pi]).
  std::vector<Surface> new_parts;
  std::vector<int> part_face_offset{0};
  // Per face, that id where the face is its part's face carried rigidly (every vertex where the
  // alignment put it, untouched by the soft ICP), -1 elsewhere (grown lazily).
  std::vector<int> rigid;
  int kept_faces = 0;  // the kept part's faces, first
};

// Re-meshes the band of `joined` (options.remesh), widening it while the result intersects
// itself, then repairs the crossings left (options.repair). On return `joined.surface` and
// `joined.labels.face` are the result's, `seam_face` (the bridge faces on entry) marks its band;
// `result` gets the counts, rings, faired vertices and timings of these steps. `edge`: the kept
// part's mean edge length.
void fix_seam_band(const Cut& cut, const Features& input, const FuseOptions& options, double edge, Joined& joined,
                   std::vector<char>& seam_face, Fused& result);

}  // namespace graft::transfer::detail
