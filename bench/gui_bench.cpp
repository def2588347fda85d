// The desktop application's frame (ImGui panels + the 3D view with its overlay), headless
// through OSMesa at 1280x800, on a ~100k-triangle mesh: orbiting (the view drawn every frame)
// and still (the view and panels copied from the last frame, not drawn).
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <utility>

#include "app/gui/viewer_app.hpp"
#include "bench/bench.hpp"
#include "core/mesh/io.hpp"
#include "core/synth/shapes.hpp"

namespace graft::bench::gui_bench {
namespace {

// The window opened on a big database (GRAFT_BENCH_STORE_DB, e.g. `graft generate --count 1000`;
// heat descriptors, from the cache when there): the first frame (the folder scanned, its first
// labeled mesh opened and drawn) and the frames while the meshes are indexed in the background.
void indexing_rows(const Context& ctx, std::vector<Row>& rows) {
  const char* env = std::getenv("GRAFT_BENCH_STORE_DB");
  if (!env || !*env) return;
  gui::GuiOptions options;
  options.database = env;
  options.exact = false;
  options.width = 1280;
  options.height = 800;
  // About half a minute of frames on this machine: a good part of the indexing, snapshots and thumbnails.
  const int frames = std::max(2000, ctx.repeats * 400);
  const gui::IndexingFrames f = gui::bench_indexing_frames(options, frames);
  std::vector<double> sorted = f.frame_ms;
  std::sort(sorted.begin(), sorted.end());
  const auto at = [&](double q) { return sorted[static_cast<std::size_t>(q * double(sorted.size() - 1))]; };
  const nlohmann::json sizes{{"meshes", f.total}, {"width", 1280}, {"height", 800}};
  rows.push_back({"gui/big-database/first-frame",
                  sizes,
                  f.first_frame_ms,
                  3000.0,
                  {{"what", "start to the first frame drawn: the folder scanned, its first labeled mesh opened"},
                   {"mesh_shown", f.mesh_in_first_frame}}});
  rows.push_back({"gui/big-database/frame-while-indexing",
                  sizes,
                  at(0.5),
                  16.0,
                  {{"what", "a frame (panels, the mesh list, the view) while the index loads in the background"},
                   {"frames", frames},
                   {"p95_ms", at(0.95)},
                   {"max_ms", sorted.back()},
                   {"indexed_after_frames", f.indexed},
                   {"last_snapshot_s", f.indexed_seconds}}});
}

const Registration reg{
    "gui", [](const Context& ctx) {
      std::vector<Row> rows;
      namespace fs = std::filesystem;
      const fs::path dir = fs::temp_directory_path() / "graft_gui_bench";
      fs::create_directories(dir);
      // 100k triangles (the target's size) and 10k beside it, labeled (six bands around the ring,
      // drawn in label colors as a database mesh is), and no mesh at all: how the frame splits
      // between the per-triangle work, the per-pixel work and the UI.
      // An empty database folder: nothing indexes in the background.
      fs::create_directories(dir / "empty_database");
      for (const auto& [nu, nv] :
           {std::pair<int, int>{250, 200}, std::pair<int, int>{80, 62}, std::pair<int, int>{0, 0}}) {
        gui::GuiOptions options;
        options.database = dir / "empty_database";
        options.width = 1280;
        options.height = 800;
        const int frames = std::max(5, ctx.repeats * 4);
        Timing timing;
        if (nu == 0) {
          gui::bench_frames(options, [&](const std::function<void()>& frame) { timing = measure(frames, frame); });
          // Nothing changes from frame to frame: the panels and the background are copies of the
          // last frame's picture (render/picture_cache.hpp), which is what this row times.
          rows.push_back({"gui/frame-1280x800-headless/no-mesh-copied",
                          {{"triangles", 0}, {"width", 1280}, {"height", 800}},
                          timing.wall_ms,
                          0.0,
                          {{"what", "ImGui frame; panels and background copied from the last frame (unchanged)"},
                           {"frames", frames},
                           {"cpu_ms", timing.cpu_ms}}});
          continue;
        }
        Mesh mesh = Mesh::from_surface(synth::bumpy_torus(nu, nv), "torus");
        Labels labels;
        labels.names = {"a", "b", "c", "d", "e", "f"};
        for (int f = 0; f < mesh.num_faces(); ++f) labels.face.push_back(f * 6 / mesh.num_faces());
        mesh.set_labels(labels);
        const fs::path path = dir / ("torus_" + std::to_string(mesh.num_faces()) + ".ply");
        save_mesh(mesh, path);
        options.mesh = path;
        // A still view, and the view orbiting by 3 degrees a frame (a drag: every frame draws the
        // mesh from a new side, so nothing seen from one side helps the next).
        for (const float orbit : {0.0f, 0.05236f}) {
          if (orbit != 0.0f && nu < 200) continue;
          gui::bench_frames(
              options, [&](const std::function<void()>& frame) { timing = measure(frames, frame); }, orbit);
          // A still view is not drawn again: its rows time the copy of the last picture of the view
          // and the panels (render/picture_cache.hpp). Only the orbiting row draws the mesh.
          rows.push_back(
              {"gui/frame-1280x800-headless/" + std::to_string(mesh.num_faces() / 1000) + "k" +
                   (orbit != 0.0f ? "-orbiting" : "-still-copied"),
               {{"triangles", mesh.num_faces()},
                {"vertices", mesh.num_vertices()},
                {"labels", 6},
                {"width", 1280},
                {"height", 800}},
               timing.wall_ms,
               16.0,
               {{"what", orbit != 0.0f
                             ? "ImGui frame + the 3D view drawn (OSMesa llvmpipe, 2 threads, no MSAA) + panels "
                               "copied when unchanged + glFinish"
                             : "ImGui frame + the 3D view and panels copied from the last frame (a still view "
                               "is not drawn again) + glFinish"},
                {"frames", frames},
                {"orbit_deg_per_frame", orbit != 0.0f ? 3 : 0},
                {"cpu_ms", timing.cpu_ms}}});
        }
      }
      indexing_rows(ctx, rows);
      return rows;
    }};

}  // namespace
}  // namespace graft::bench::gui_bench
