#include "app/cli/structure_options.hpp"

namespace graft::cli {

structure::ReebOptions ReebFlags::resolve() const {
  structure::ReebOptions o = options;
  o.function = structure::parse_function(function);
  return o;
}

structure::GraphCacheUse ReebFlags::cache() const { return {!no_cache, cache_dir}; }

structure::ReebGraph ReebFlags::graph(const Mesh& mesh, bool* from_cache) const {
  return structure::cached_reeb_graph(mesh, resolve(), cache(), from_cache);
}

void add_reeb_flags(CLI::App& cmd, ReebFlags& f) {
  cmd.add_option("--function", f.function, "function sliced: geodesic (integral geodesic) or centroid")
      ->check(CLI::IsMember({"geodesic", "centroid"}))
      ->capture_default_str();
  cmd.add_option("--bands", f.options.bands, "level bands over the function's range")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd.add_option("--sources", f.options.geodesic_sources, "geodesic: heat-method sources of the integral")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd.add_option("--min-area", f.options.min_area, "patches below this share of the area merge into a neighbour")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd.add_flag("--collapse-chains", f.options.collapse_chains, "merge chains of regular nodes into one");
  cmd.add_option("--cache-dir", f.cache_dir, "Reeb graph cache folder (default: the descriptor cache's)");
  cmd.add_flag("--no-cache", f.no_cache, "neither read nor write the Reeb graph cache");
}

void add_match_flags(CLI::App& cmd, structure::MatchOptions& o) {
  cmd.add_flag(
      "--geometry-only", [&o](std::int64_t) { o.structure = false; }, "d without the structural terms St_S and Sz_S");
  cmd.add_option("--geometry-weight", o.geometry_weight, "weight of the descriptor distance in d")
      ->capture_default_str();
  cmd.add_option("--function-weight", o.function_weight, "weight of the function-value difference in d")
      ->capture_default_str();
  cmd.add_option("--structure-weight", o.structure_weight, "weight of St_S in d")->capture_default_str();
  cmd.add_option("--size-weight", o.size_weight, "weight of Sz_S in d")->capture_default_str();
  cmd.add_option("--area-weight", o.area_weight, "weight in d of the two patches' areas, barred (0: not used)")
      ->capture_default_str();
  cmd.add_option("--max-cost", o.max_cost, "pairs with a larger d are never matched");
  cmd.add_option("--placement-weight", o.placement_weight,
                 "weight in d of where a node sits once a first matching has oriented the meshes (0: not used)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  cmd.add_option("--placement-rounds", o.placement_rounds, "refits of that orientation, each with a new matching")
      ->check(CLI::Range(0, 10))
      ->capture_default_str();
  cmd.add_flag(
      "--no-placement-starts", [&o](std::int64_t) { o.placement_starts = false; },
      "orient the meshes by the first matching alone (not also by their principal axes)");
  cmd.add_flag(
      "--no-rank-cheapest", [&o](std::int64_t) { o.rank_cheapest = false; },
      "rank the orientations tried by their matching's mean d alone (not also by the mean d of each node's cheapest "
      "target)");
  cmd.add_flag(
      "--no-extend", [&o](std::int64_t) { o.extend = false; },
      "nodes the matching left out get no target node (their label: the nearest matched node's)");
}

void add_refine_flags(CLI::App& cmd, structure::RefineOptions& o) {
  cmd.add_option("--refine-reach", o.reach,
                 "transferred labels: borders move to a crease up to this share of sqrt(area) away (0: not moved)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd.add_flag(
      "--no-nearest", [&o](std::int64_t) { o.nearest = false; },
      "transferred labels: each patch its target patch's majority label (not each face its nearest face's)");
  cmd.add_flag(
      "--no-cheapest", [&o](std::int64_t) { o.cheapest = false; },
      "transferred labels: each node's faces look in the target node the matching paired it with (not its cheapest "
      "target node under the orientation)");
}

}  // namespace graft::cli
