#pragma once
// Small pieces the panels share.
#include <imgui.h>

#include <cstdint>

#include "render/gl.hpp"
#include "render/palette.hpp"

namespace graft::gui {

inline ImVec4 imgui_color(const render::Rgb8& c) { return ImVec4(c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f, 1.0f); }

// A square thumbnail. The texture's first row is the bottom one (OpenGL): flipped by the
// texture coordinates.
inline void thumb_image(GLuint tex, float size) {
  ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(tex)), ImVec2(size, size), ImVec2(0, 1),
               ImVec2(1, 0));
}

}  // namespace graft::gui
