#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "core/synth/creature.hpp"
#include "core/synth/remesh.hpp"

using namespace graft::synth;

TEST(SynthCreature, Stats) {
  for (const std::string family : {"biped", "quadruped"}) {
    Rng rng(7);
    for (int i = 0; i < 3; ++i) {
      const CreatureParams p = random_valid_params(family, rng);
      for (int target : {2000, 8000}) {
        const auto t0 = std::chrono::steady_clock::now();
        MeshingOptions opt;
        opt.target_vertices = target;
        const Creature c = make_creature(p, opt);
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        const SurfaceCheck k = check_surface(c.surface);
        std::printf("%s %d target %d: V %d F %d euler %d comps %d minangle %.1f edge %.4f self %d  %.0f ms\n",
                    family.c_str(), i, target, c.surface.num_vertices(), c.surface.num_faces(), k.euler,
                    k.components, k.min_angle_deg, k.mean_edge, count_self_intersections(c.surface), ms);
      }
    }
  }
}
