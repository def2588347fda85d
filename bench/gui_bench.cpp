// The desktop application's frame (ImGui panels + the 3D view with its overlay), headless
// through OSMesa at 1280x800, on a ~100k-triangle mesh.
#include <cmath>
#include <filesystem>
#include <utility>

#include "app/gui/viewer_app.hpp"
#include "bench/bench.hpp"
#include "core/mesh/io.hpp"

namespace graft::bench::gui_bench {
namespace {

// A closed torus grid with 2 * nu * nv triangles.
Surface torus_surface(int nu, int nv) {
  Surface s;
  const double pi2 = 6.283185307179586;
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      const double u = pi2 * i / nu, v = pi2 * j / nv;
      const double r = 0.35 + 0.02 * std::sin(9 * u) * std::sin(7 * v);
      s.vertices.emplace_back((1 + r * std::cos(v)) * std::cos(u), r * std::sin(v), (1 + r * std::cos(v)) * std::sin(u));
    }
  }
  auto id = [&](int i, int j) { return (i % nu) * nv + (j % nv); };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      s.faces.push_back({id(i, j), id(i, j + 1), id(i + 1, j)});
      s.faces.push_back({id(i + 1, j), id(i, j + 1), id(i + 1, j + 1)});
    }
  }
  return s;
}

const Registration reg{"gui", [](const Context& ctx) {
  std::vector<Row> rows;
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "graft_gui_bench";
  fs::create_directories(dir);
  // 100k triangles (the target's size) and 10k beside it: how the frame splits between the
  // per-triangle work and the per-pixel and UI work.
  for (const auto& [nu, nv] : {std::pair<int, int>{250, 200}, std::pair<int, int>{80, 62}}) {
    const Mesh mesh = Mesh::from_surface(torus_surface(nu, nv), "torus");
    const fs::path path = dir / ("torus_" + std::to_string(mesh.num_faces()) + ".ply");
    save_mesh(mesh, path);
    gui::GuiOptions options;
    options.database = dir / "no_database";  // nothing indexes in the background
    options.mesh = path;
    options.width = 1280;
    options.height = 800;
    const int frames = std::max(5, ctx.repeats * 4);
    rows.push_back({"gui/frame-1280x800-headless/" + std::to_string(mesh.num_faces() / 1000) + "k",
                    {{"triangles", mesh.num_faces()}, {"vertices", mesh.num_vertices()}, {"width", 1280}, {"height", 800}},
                    gui::bench_frame_ms(options, frames), 16.0,
                    {{"what", "ImGui panels + 3D view + glFinish, OSMesa llvmpipe, no MSAA"}, {"frames", frames}}});
  }
  return rows;
}};

}  // namespace
}  // namespace graft::bench::gui_bench
