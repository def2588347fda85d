// Benchmarks of core/synth: one creature per family at the two resolutions, and the whole
// default database (what every build runs).
#include <filesystem>

#include "bench/bench.hpp"
#include "core/synth/creature.hpp"
#include "core/synth/database.hpp"

namespace graft::bench::synth_bench {
namespace {

const Registration reg{"synth", [](const Context& ctx) {
                         std::vector<Row> rows;
                         for (const std::string& family : synth::families()) {
                           const synth::CreatureParams params = synth::creature_params(1, family, 0);
                           std::vector<synth::Creature> made;
                           const double ms = median_ms(ctx.repeats, [&] {
                             made = synth::make_creature_resolutions(params, {2000, 8000});
                           });
                           rows.push_back({"synth/creature-lo+hi/" + family,
                                           {{"vertices_lo", made[0].surface.num_vertices()},
                                            {"vertices_hi", made[1].surface.num_vertices()},
                                            {"bones", made[0].skeleton.bones.size()}},
                                           ms,
                                           0.0,
                                           nullptr});
                         }
                         const auto dir = std::filesystem::temp_directory_path() / "graft_bench_synth_db";
                         synth::DatabaseOptions options;
                         long vertices = 0;
                         std::size_t meshes = 0;
                         const double ms = median_ms(1, [&] {
                           const auto manifest = synth::generate_database(dir, options);
                           meshes = manifest["meshes"].size();
                           vertices = 0;
                           for (const auto& m : manifest["meshes"]) vertices += m["vertices"].get<long>();
                         });
                         std::error_code ec;
                         std::filesystem::remove_all(dir, ec);
                         rows.push_back({"synth/default-database",
                                         {{"meshes", meshes}, {"vertices", vertices}, {"count", options.count}},
                                         ms,
                                         3000.0,
                                         nullptr});
                         return rows;
                       }};

}  // namespace
}  // namespace graft::bench::synth_bench
