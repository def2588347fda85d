#pragma once
// The window's panels, each drawing one part of the application's state into the current ImGui
// window and calling its actions. The left panel stacks database, view, brush and labels; the
// right one results, ellipsoid, swap and history (App::draw_panels).
namespace graft::gui {

class App;

void database_panel(App& app);     // the database folder, its meshes with thumbnails
void view_panel(App& app);         // camera views, shading, labels, up axis, descriptor heat map
void brush_panel(App& app);        // radius, erase mode, clear, query now
void labels_panel(App& app);       // the open mesh: export, learned labeling, the label list
void results_panel(App& app);      // the precise - loose slider and the retrieved regions
void structure_panel(App& app);    // structural mode: the Reeb graph box, "Label from this mesh"
void structure_overlay(App& app);  // the Reeb graphs drawn over the 3D view (structure_panel.cpp)
void ellipsoid_panel(App& app);    // the fitted ellipsoid's axes
void swap_panel(App& app);         // the swap's sliders, Swap, Accept, Cancel
void history_panel(App& app);      // undo, redo and every entry of the history
void status_bar(App& app);         // its own window along the bottom
void help_window(App& app);        // the shortcuts (F1)

}  // namespace graft::gui
