// `graft render MESH [--labels FILE] [--selection SEL] [--width W] [--height H]
//                    [--view front|side|top|iso] --out FILE.png`: a headless picture (OSMesa)
// drawn by the same renderer as the window.
#include <memory>
#include <string>

#include "app/cli/command.hpp"
#include "app/scene/render_mesh.hpp"
#include "core/mesh/io.hpp"
#include "render/offscreen.hpp"

namespace graft::cli::render_command {
namespace {

struct RenderArgs {
  std::string mesh;
  std::string labels;
  std::string selection;
  std::string out;
  int width = 800;
  int height = 600;
  std::string view = "iso";
  bool flat = false;
  bool wireframe = false;
  bool no_labels = false;
  std::string up = "y";
};

int run(const RenderArgs& a) {
  LoadOptions load;
  load.load_labels = !a.no_labels;
  if (!a.labels.empty()) load.labels = a.labels;
  const Mesh mesh = load_mesh(a.mesh, load);
  std::vector<int> selection;
  if (!a.selection.empty()) selection = read_selection(a.selection, mesh.num_vertices());

  render::OffscreenSettings settings;
  settings.width = a.width;
  settings.height = a.height;
  settings.view = render::parse_view(a.view);
  settings.draw.shading = a.flat ? render::Shading::flat : render::Shading::smooth;
  settings.draw.wireframe = a.wireframe;

  scene::RenderMeshOptions options;
  options.label_colors = !a.no_labels;
  options.selection = &selection;
  options.up = a.up[0];
  const render::Image image = render::render_offscreen(scene::render_mesh_data(mesh, options), settings);
  render::write_png(image, a.out);
  return 0;
}

const Registration reg{
    "render", "headless (OSMesa) picture of a mesh with the same renderer as the window", [](CLI::App& cmd) {
      auto a = std::make_shared<RenderArgs>();
      cmd.add_option("MESH", a->mesh, "the mesh (.off .obj .ply .stl)")->required();
      cmd.add_option("--labels", a->labels, "face labels (default: found next to the mesh)");
      cmd.add_option("--selection", a->selection, "selected vertices, one 0-based index per line (drawn bright)");
      cmd.add_option("--width", a->width, "picture width in pixels")
          ->capture_default_str()
          ->check(CLI::Range(16, 8192));
      cmd.add_option("--height", a->height, "picture height in pixels")
          ->capture_default_str()
          ->check(CLI::Range(16, 8192));
      cmd.add_option("--view", a->view, "front, side, top or iso")
          ->capture_default_str()
          ->check(CLI::IsMember({"front", "side", "top", "iso"}));
      cmd.add_option("--up", a->up, "the mesh axis that points up: x, y or z")
          ->capture_default_str()
          ->check(CLI::IsMember({"x", "y", "z"}));
      cmd.add_flag("--flat", a->flat, "flat shading (one normal per face)");
      cmd.add_flag("--wireframe", a->wireframe, "draw the edges over the surface");
      cmd.add_flag("--no-labels", a->no_labels, "ignore labels: draw the plain surface");
      cmd.add_option("--out", a->out, "the PNG to write (atomically)")->required();
      return [a] { return run(*a); };
    }};

}  // namespace
}  // namespace graft::cli::render_command
