#pragma once
// Where things sit in the window: the panels' widths and the rows of its lists. In screen
// coordinates (ImGui's), y down.
#include <imgui.h>

namespace graft::gui {

inline constexpr float kPanelWidth = 320.0f;   // the left panel (database, view, brush, labels)
inline constexpr float kRightWidth = 300.0f;   // the right panel (results, swap, history)
inline constexpr float kStatusHeight = 26.0f;  // the status bar along the bottom
inline constexpr float kThumbRow = 40.0f;      // height of a mesh list or results row, its thumbnail square
// The docked panels (left, right, status bar) draw no background of their own: the frame is
// cleared to their color first (App::draw_frame).
inline constexpr ImGuiWindowFlags kPanelFlags = ImGuiWindowFlags_NoBackground;
// The left and right panels: fixed in place, no title.
inline constexpr ImGuiWindowFlags kDockedFlags = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                                 ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoTitleBar |
                                                 ImGuiWindowFlags_NoSavedSettings | kPanelFlags;
// The Up axis combo's entries (Settings::up_axis indexes them).
inline constexpr char kUpAxes[3] = {'y', 'z', 'x'};
inline const ImVec4 kErrorText(0.78f, 0.1f, 0.08f, 1.0f);

}  // namespace graft::gui
