#pragma once
// A generated dataset shaped like FAUST (Bogo et al. 2014, "FAUST: Dataset and evaluation for 3D
// mesh registration"): `creatures` bodies x `poses` poses that all share one template's
// connectivity, so vertex i of every shape is the same point and the ground truth is exact.
// The template is the family's mean creature in its rest pose, meshed by core/synth; every
// shape moves its vertices with the new skeleton by linear blend skinning over the bone-local
// coordinates (synth::bone_local / bone_point), with weights that fall off with the distance to
// each capsule, so the joints bend smoothly instead of tearing.
//
// Layout: DIR/train/shape_000 .. shape_079, DIR/test/shape_080 .. shape_099 (for 10 x 10):
// shape c * poses + p is creature c in pose p, so the test shapes are bodies training never saw,
// as in FAUST. Each: .off, _labels.txt (the template's labels), _canonical.csv (the template's
// canonical coordinates: the ground truth through synth::nearest_canonical); DIR/split.json.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>

#include "core/util/progress.hpp"

namespace graft::correspond {

struct SplitOptions {
  std::string family = "biped";
  int creatures = 10;
  int poses = 10;
  int train_creatures = 8;  // the first 8 bodies (80 shapes) train, the rest test
  int vertices = 1000;      // the template's vertex count (aimed at, within about 10%)
  std::uint64_t seed = 1;
  ProgressFn progress;
};

// Writes the split; returns what split.json holds. Throws InputError for bad options.
nlohmann::json generate_correspondence_split(const std::filesystem::path& out, const SplitOptions& options);

}  // namespace graft::correspond
