#pragma once
// The generated database behind `graft generate` and the default database `graft` opens:
// bipeds and quadrupeds with labels and canonical coordinates, some at two resolutions.
//
// Layout under the output folder:
//   biped/<name>.off, <name>_labels.txt (PSB), <name>_canonical.csv (see canonical.hpp)
//   quadruped/...   (the same)
//   manifest.json   seed, count, per mesh: family, creature, resolution, vertex and face counts,
//                   proportions, pose, files, and the other resolutions of the same creature
// Names: <family>_<creature index, 2 digits>_<lo|hi>, e.g. biped_03_lo, biped_03_hi.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/synth/creature.hpp"
#include "core/util/progress.hpp"

namespace graft::synth {

struct DatabaseOptions {
  std::uint64_t seed = 1;  // the same seed and count give byte-identical files
  int count = 6;           // creatures per family (1..1000)
  // Creature i also gets a high-resolution twin when i % hires_every == 0 (0: never).
  int hires_every = 3;
  // Low-resolution vertex counts are drawn in [lo_min, lo_max); the twin has hires_factor times more.
  int lo_min = 1600, lo_max = 2600;
  int hires_factor = 4;
  ProgressFn progress;  // called once per mesh written; may be empty
};

// One mesh of the plan: which creature, which resolution.
struct PlannedMesh {
  std::string family;
  int creature = 0;        // index within the family
  std::string name;        // e.g. biped_03_hi
  std::string resolution;  // "lo" or "hi"
  int target_vertices = 0;
};

// Parameters of creature `index` of `family`: a function of (seed, family, index) only, so a
// larger --count adds creatures without changing the first ones.
CreatureParams creature_params(std::uint64_t seed, const std::string& family, int index);

// Writes the database into `out` (created if missing; files of an earlier run that the new
// plan does not contain are removed from the family folders). Returns the manifest (also
// written as manifest.json). Throws InputError for a bad count or an unwritable folder.
nlohmann::json generate_database(const std::filesystem::path& out, const DatabaseOptions& options);

}  // namespace graft::synth
