// Offscreen rendering (OSMesa, llvmpipe): frame time of a ~100k-triangle mesh at 1280x800.
#include "bench/bench.hpp"
#include "core/synth/shapes.hpp"
#include "render/mesh_data.hpp"
#include "render/offscreen.hpp"
#include "render/palette.hpp"

namespace graft::bench::render_bench {
namespace {

// A closed torus grid with 2 * nu * nv triangles, banded colors and a selection patch.
render::MeshData torus(int nu, int nv) {
  render::MeshData m = render::mesh_data_from(synth::bumpy_torus(nu, nv));
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      const int band = (i * 8) / nu;
      m.face_colors.push_back(render::label_color(band));
      m.face_colors.push_back(render::label_color(band));
    }
  }
  m.overlay.assign(m.positions.size(), render::Rgba8{0, 0, 0, 0});
  for (int i = 0; i < nu / 10; ++i)
    for (int j = 0; j < nv; ++j) m.overlay[id(i, j)] = render::kSelectionOverlay;
  return m;
}

const Registration reg{
    "render", [](const Context& ctx) {
      std::vector<Row> rows;
      const int width = 1280, height = 800;
      const render::MeshData data = torus(250, 200);
      const nlohmann::json sizes = {{"triangles", data.triangles.size()},
                                    {"vertices", data.positions.size()},
                                    {"width", width},
                                    {"height", height}};

      rows.push_back({"render/context-create",
                      {{"api", "OSMesa 3.3 core"}},
                      median_ms(ctx.repeats, [] { render::OffscreenContext c; }),
                      0.0,
                      {}});

      render::OffscreenRenderer offscreen;
      std::unique_ptr<render::DrawableMesh> mesh;
      rows.push_back({"render/upload",
                      sizes,
                      median_ms(ctx.repeats, [&] { mesh = std::make_unique<render::DrawableMesh>(data); }),
                      0.0,
                      {}});

      render::OffscreenSettings settings;
      settings.width = width;
      settings.height = height;
      const render::OrbitCamera camera = render::framed_camera(*mesh, settings);
      auto frame_only = [&](int samples, const render::DrawOptions& options) {
        offscreen.target().resize(width, height, samples);
        offscreen.target().bind();
        offscreen.renderer().draw(*mesh, camera, render::Viewport{0, 0, width, height}, options);
        glFinish();
      };
      nlohmann::json msaa = sizes;
      msaa["samples"] = 4;
      render::DrawOptions options;
      rows.push_back({"render/frame-1280x800-msaa4",
                      msaa,
                      median_ms(ctx.repeats, [&] { frame_only(4, options); }),
                      33.0,
                      {{"what", "draw + glFinish, no readback"}}});
      nlohmann::json plain = sizes;
      plain["samples"] = 0;
      rows.push_back({"render/frame-1280x800-nomsaa",
                      plain,
                      median_ms(ctx.repeats, [&] { frame_only(0, options); }),
                      33.0,
                      {{"what", "draw + glFinish, no readback"}}});
      rows.push_back({"render/frame-320x200-nomsaa",
                      {{"triangles", data.triangles.size()}, {"width", 320}, {"height", 200}},
                      median_ms(ctx.repeats,
                                [&] {
                                  offscreen.target().resize(320, 200, 0);
                                  offscreen.target().bind();
                                  offscreen.renderer().draw(*mesh, camera, render::Viewport{0, 0, 320, 200}, options);
                                  glFinish();
                                }),
                      0.0,
                      {{"what", "geometry-bound"}}});
      {
        const render::DrawableMesh empty{render::MeshData{}};
        rows.push_back(
            {"render/background-1280x800-nomsaa",
             {{"width", width}, {"height", height}},
             median_ms(ctx.repeats,
                       [&] {
                         offscreen.target().resize(width, height, 0);
                         offscreen.target().bind();
                         offscreen.renderer().draw(empty, camera, render::Viewport{0, 0, width, height}, options);
                         glFinish();
                       }),
             0.0,
             {{"what", "fill-bound"}}});
      }
      render::DrawOptions wire;
      wire.wireframe = true;
      wire.shading = render::Shading::flat;
      rows.push_back({"render/frame-1280x800-msaa4-flat-wire",
                      msaa,
                      median_ms(ctx.repeats, [&] { frame_only(4, wire); }),
                      0.0,
                      {}});
      rows.push_back({"render/screenshot-1280x800-msaa4",
                      msaa,
                      median_ms(ctx.repeats, [&] { (void)offscreen.render(*mesh, camera, width, height, options, 4); }),
                      0.0,
                      {{"what", "draw + resolve + glReadPixels + flip"}}});
      rows.push_back(
          {"render/pick-1px",
           sizes,
           median_ms(ctx.repeats, [&] { (void)offscreen.renderer().pick(*mesh, camera, width, height, 640, 400); }),
           5.0,
           {}});
      return rows;
    }};

}  // namespace
}  // namespace graft::bench::render_bench
