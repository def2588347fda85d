#include "app/scene/render_mesh.hpp"

#include <string>

#include "core/util/error.hpp"
#include "render/palette.hpp"

namespace graft::scene {

std::vector<render::Rgba8> selection_overlay(int num_vertices, const std::vector<int>& selection) {
  std::vector<render::Rgba8> overlay(static_cast<std::size_t>(num_vertices), render::Rgba8{0, 0, 0, 0});
  for (int v : selection) {
    if (v < 0 || v >= num_vertices) {
      throw InputError("selected vertex " + std::to_string(v) + " is out of range (the mesh has " +
                       std::to_string(num_vertices) + " vertices)");
    }
    overlay[static_cast<std::size_t>(v)] = render::kSelectionOverlay;
  }
  return overlay;
}

void rotate_up_axis(std::vector<glm::vec3>& positions, char up) {
  switch (up) {
    case 'y':
      return;
    case 'z':
      for (glm::vec3& p : positions) p = glm::vec3(p.x, p.z, -p.y);
      return;
    case 'x':
      for (glm::vec3& p : positions) p = glm::vec3(-p.y, p.x, p.z);
      return;
    default:
      throw InputError(std::string("unknown up axis '") + up + "' (expected x, y or z)");
  }
}

render::MeshData render_mesh_data(const Mesh& mesh, const RenderMeshOptions& options) {
  render::MeshData data = render::mesh_data_from(mesh.to_surface());
  rotate_up_axis(data.positions, options.up);
  if (options.label_colors && mesh.has_labels()) {
    // By name, not by the label's position in its file: the same part, the same color on every mesh.
    std::vector<render::Rgb8> by_label;
    for (const std::string& name : mesh.label_names()) by_label.push_back(render::label_color(name));
    data.face_colors.resize(static_cast<std::size_t>(mesh.num_faces()));
    for (int f = 0; f < mesh.num_faces(); ++f) {
      const int l = mesh.face_label(f);
      data.face_colors[f] = l >= 0 ? by_label[static_cast<std::size_t>(l)] : render::kUnlabeledColor;
    }
  }
  if (options.selection && !options.selection->empty()) {
    data.overlay = selection_overlay(mesh.num_vertices(), *options.selection);
  }
  return data;
}

}  // namespace graft::scene
