#pragma once
// The bridge from core's Mesh to render's arrays: labels become face colors from the label
// palette, a selection becomes the bright selection overlay. Shared by `graft render` and the GUI.
#include <vector>

#include "core/mesh/mesh.hpp"
#include "render/mesh_data.hpp"

namespace graft::scene {

struct RenderMeshOptions {
  bool label_colors = true;                     // color faces by label (default on, if labeled)
  const std::vector<int>* selection = nullptr;  // 0-based vertices to overlay (default none)
  char up = 'y';  // the mesh axis drawn upward: 'x', 'y' or 'z' (default 'y'; PSB meshes vary)
};

// Rotates positions so that axis `up` ('x', 'y' or 'z') points to +Y (right-handed, no mirror).
// Throws InputError for another letter.
void rotate_up_axis(std::vector<glm::vec3>& positions, char up);

render::MeshData render_mesh_data(const Mesh& mesh, const RenderMeshOptions& options = {});

// The selection overlay alone (per vertex), e.g. to update a drawn mesh after a brush stroke.
std::vector<render::Rgba8> selection_overlay(int num_vertices, const std::vector<int>& selection);

}  // namespace graft::scene
