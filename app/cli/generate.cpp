// `graft generate --out DIR [--seed N] [--count N]`: the labeled synthetic database.
#include <chrono>
#include <cstdio>

#include "app/cli/command.hpp"
#include "core/synth/database.hpp"
#include "core/util/progress.hpp"

namespace graft::cli::generate_command {
namespace {

constexpr const char* kFooter = R"(Writes closed, 2-manifold, single-component creatures with PSB labels:
  DIR/biped/<name>.off       labels head torso upperarm lowerarm hand upperleg lowerleg foot
  DIR/quadruped/<name>.off   labels head neck torso leg tail earhorn
  beside each: <name>_labels.txt (PSB) and <name>_canonical.csv
  DIR/manifest.json          seed, count, and per mesh its family, creature, resolution,
                             vertex count, proportions, pose, and same_creature_as (the other
                             resolution of the same creature)
Names are <family>_<NN>_lo (about 2k vertices) and <family>_<NN>_hi (4x the vertices, the
same creature: every third creature). Y is up, creatures face +Z, sizes fit in [-0.9, 0.9].

<name>_canonical.csv: a header row, then one row per vertex in vertex order:
  bone        bone index in the family skeleton (manifest.json "families" lists the bones)
  bone_name   e.g. upperarm_l, leg_lower_hr (l/r left/right, f/h front/hind)
  part        the bone's label
  t           position along the bone in [0,1], 0 at the end nearer the torso
  angle       angle around the bone (radians, in the bone's own cross-section frame)
  radial      distance from the bone axis over the bone radius there (about 1)
  cap         signed distance beyond the bone's ends over the cap radius (0 along the tube)
  rest_x,rest_y,rest_z  the point on the family template (mean proportions, rest pose):
              nearest rest position within the same bone gives the correspondence between
              two creatures of a family (graft::synth::map_vertex_set)
The same --seed and --count always give byte-identical files.)";

struct Args {
  std::string out;
  std::uint64_t seed = 1;
  int count = 6;
};

int run(const Args& a) {
  synth::DatabaseOptions options;
  options.seed = a.seed;
  options.count = a.count;
  options.progress = stderr_progress("generate");
  const auto t0 = std::chrono::steady_clock::now();
  const nlohmann::json manifest = synth::generate_database(a.out, options);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  long vertices = 0;
  for (const auto& m : manifest["meshes"]) vertices += m["vertices"].get<long>();
  std::printf("generated %zu meshes (%d creatures per family, %ld vertices) in %s in %.0f ms\n",
              manifest["meshes"].size(), a.count, vertices, a.out.c_str(), ms);
  return 0;
}

const Registration reg{"generate", "writes a labeled synthetic database (meshes, labels, canonical coordinates)",
                       [](CLI::App& cmd) {
                         auto a = std::make_shared<Args>();
                         cmd.add_option("--out", a->out, "output folder (created if missing)")->required();
                         cmd.add_option("--seed", a->seed, "random seed")->capture_default_str();
                         cmd.add_option("--count", a->count, "creatures per family (1..1000)")->capture_default_str();
                         cmd.footer(kFooter);
                         return [a] { return run(*a); };
                       }};

}  // namespace
}  // namespace graft::cli::generate_command
