// The replay script's actions (`graft gui --replay SCRIPT`, CLI.md): one entry per verb, each
// doing what the window's controls do. Lines arrive checked by check_replay_line
// (replay_script.cpp), whose list of actions this table must match.
#include <algorithm>
#include <functional>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "app/gui/app.hpp"
#include "app/gui/replay_script.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "core/util/text.hpp"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

namespace graft::gui {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// One line's arguments after its verb.
class Line {
 public:
  Line(const std::string& verb, std::istringstream& in) : verb_(verb), in_(in) {}
  template <class T>
  void need(T& value, const char* what) {
    if (!(in_ >> value)) throw InputError("`" + verb_ + "` needs " + what);
  }
  template <class T>
  bool maybe(T& value) {
    return static_cast<bool>(in_ >> value);
  }
  std::string rest() {
    std::string r;
    std::getline(in_, r);
    return trim(r);
  }
  // The brush radius a paint action may end with.
  void maybe_radius(App& app) {
    double radius = 0;
    if (maybe(radius) && radius > 0) app.session.brush_radius = radius;
  }
  const std::string& verb() const { return verb_; }

 private:
  const std::string& verb_;
  std::istringstream& in_;
};

using Action = std::function<void(App&, Line&)>;

fs::path resolve(const App& app, const std::string& name) {
  const fs::path p(name);
  if (p.is_absolute() || fs::exists(p)) return p;
  if (fs::exists(app.options.replay.parent_path() / p)) return app.options.replay.parent_path() / p;
  if (fs::exists(fs::path(app.ui.database_text) / p)) return fs::path(app.ui.database_text) / p;
  return p;
}

void paint_at(App& app, Line& line) {
  float x = 0, y = 0;
  line.need(x, "X Y");
  line.need(y, "X Y");
  line.maybe_radius(app);
  app.draw_frames(1);
  const auto hit = app.pick_at(x, y);
  if (!hit) throw InputError("paint: nothing under pixel " + std::to_string(int(x)) + "," + std::to_string(int(y)));
  app.session.paint(*hit, app.session.brush_radius, line.verb() == "erase");
  app.after_stroke();
}

// stroke X0 Y0 X1 Y1 [RADIUS]: a drag in dabs.
void stroke(App& app, Line& line) {
  float x0, y0, x1, y1;
  line.need(x0, "X0 Y0 X1 Y1");
  line.need(y0, "X0 Y0 X1 Y1");
  line.need(x1, "X0 Y0 X1 Y1");
  line.need(y1, "X0 Y0 X1 Y1");
  line.maybe_radius(app);
  app.draw_frames(1);
  app.session.begin_stroke(false);
  const int steps = 12;
  for (int k = 0; k <= steps; ++k) {
    const float t = float(k) / steps;
    if (const auto hit = app.pick_at(x0 + t * (x1 - x0), y0 + t * (y1 - y0))) {
      app.session.dab(*hit, app.session.brush_radius);
    }
  }
  app.session.end_stroke();
  app.after_stroke();
}

// paint_vertex V [RADIUS]: a dab at a vertex, wherever the camera looks.
void paint_vertex(App& app, Line& line) {
  int v = 0;
  line.need(v, "V");
  line.maybe_radius(app);
  Session& session = app.session;
  if (!session.has_mesh() || v < 0 || v >= session.mesh().num_vertices())
    throw InputError("no vertex " + std::to_string(v));
  const Mesh& m = session.mesh();
  const auto vh = m.tri().vertex_handle(static_cast<unsigned>(v));
  for (auto fh : m.tri().vf_range(vh)) {
    select::SurfacePoint p;
    p.face = fh.idx();
    int corner = 0;
    for (auto fv : m.tri().fv_range(fh)) {
      if (fv == vh) break;
      ++corner;
    }
    p.bary = Vec3::Zero();
    p.bary[corner] = 1.0;
    session.paint(p, session.brush_radius, false);
    break;
  }
  app.after_stroke();
}

void screenshot(App& app, Line& line) {
  std::string name;
  line.need(name, "NAME");
  const fs::path dir = app.options.screenshot_dir.empty() ? fs::path(".") : app.options.screenshot_dir;
  const fs::path file = screenshot_path(dir, name);  // refuses names that leave the folder
  app.draw_frames(2);
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  app.save_screenshot(file);
}

// One entry per verb, most of them a few lines: a table, read entry by entry, so it stays one
// function however many verbs there are (the longer actions are functions above).
// NOLINTNEXTLINE(readability-function-size): see above.
const std::map<std::string, Action>& actions() {
  static const std::map<std::string, Action> table = {
      {"open",
       [](App& app, Line& line) {
         app.open(resolve(app, line.rest()));
         if (!app.session.has_mesh()) throw InputError(app.status.text);
       }},
      // As if the file or folder were dropped on the window.
      {"drop",
       [](App& app, Line& line) {
         app.input.drop(resolve(app, line.rest()).string());
         app.handle_drops();
         if (app.status.error) throw InputError(app.status.text);
       }},
      {"view",
       [](App& app, Line& line) {
         std::string v;
         line.need(v, "front|side|top|iso");
         app.scene->reset_camera(render::parse_view(v));
       }},
      {"paint", paint_at},
      {"erase", paint_at},
      {"stroke", stroke},
      {"paint_vertex", paint_vertex},
      {"answer_scale",
       [](App& app, Line& line) {
         double scale = 1.0;
         line.need(scale, "S");
         if (!(scale >= kMinAnswerScale && scale <= kMaxAnswerScale)) {
           throw InputError("answer_scale must be within [" + std::to_string(kMinAnswerScale) + ", " +
                            std::to_string(kMaxAnswerScale) + "]");
         }
         app.session.answer.scale = scale;
       }},
      {"structural",
       [](App& app, Line& line) {
         std::string v;
         line.need(v, "on|off");
         if (v != "on" && v != "off") throw InputError("structural takes on or off, not '" + v + "'");
         app.session.structural = v == "on";
       }},
      // graph on|off: the Reeb graph over the meshes; on waits for the open mesh's graph, so that
      // a screenshot after it shows the graph.
      {"graph",
       [](App& app, Line& line) {
         std::string v;
         line.need(v, "on|off");
         if (v != "on" && v != "off") throw InputError("graph takes on or off, not '" + v + "'");
         app.ui.show_graph = v == "on";
         if (!app.ui.show_graph) return;
         if (!app.session.has_mesh()) throw InputError("graph: no mesh is open");
         app.session.wait_mesh_graph();
         if (!app.session.mesh_graph_error().empty()) throw InputError("graph: " + app.session.mesh_graph_error());
       }},
      // label_from: the picked result's mesh labels the open one through the structural matching.
      {"label_from",
       [](App& app, Line&) {
         app.start_label_from();
         if (app.status.error) throw InputError(app.status.text);
         app.session.wait_label_from();
         app.report_label_from();
         if (app.status.error) throw InputError(app.status.text);
       }},
      {"clear", [](App& app, Line&) { app.session.clear_selection(); }},
      // A script's indexing holds until it waits (App::rescan), so that its screenshots do not
      // depend on how far the worker got: `wait_index N` lets it index the first N meshes.
      {"wait_index",
       [](App& app, Line& line) {
         int n = 0;
         if (line.maybe(n)) {
           app.session.database().wait_for(n);
         } else {
           app.session.database().wait();
         }
       }},
      // Over the meshes indexed so far when the script held the indexing at some (wait_index N),
      // else over the whole database.
      {"query",
       [](App& app, Line&) {
         if (!app.session.database().held() || !app.session.database().ready()) app.session.database().wait();
         app.session.start_query();
         app.session.wait_query();
         if (app.session.results() && !app.session.results()->error.empty()) {
           throw InputError(app.session.results()->error);
         }
       }},
      {"pick_result",
       [](App& app, Line& line) {
         int n = 0;
         line.need(n, "N");
         app.session.pick_result(n);
       }},
      // swap [ELASTICITY [ITERATIONS [OVERLAP]]]: as the panel's sliders, which keep the values.
      {"swap",
       [](App& app, Line& line) {
         if (line.maybe(app.settings.elasticity) && line.maybe(app.settings.iterations))
           line.maybe(app.settings.overlap);
         app.ui.twist_deg = app.ui.tilt_deg = 0.0;  // as the Swap button: a new swap starts straight
         app.ui.part_scale = 1.0;
         app.ui.adjust_undo.clear();
         app.ui.adjust_edit = {0.0, 0.0, 1.0};
         app.compute_swap();
         if (!app.session.swap_preview()) throw InputError(app.status.text);
       }},
      // adjust TWIST TILT SCALE: the swap preview's sliders, the swap run again.
      {"adjust",
       [](App& app, Line& line) {
         if (!app.session.swap_preview()) throw InputError("`adjust` needs a swap preview");
         double twist = 0.0, tilt = 0.0, scale = 1.0;
         line.need(twist, "TWIST");
         line.need(tilt, "TILT");
         line.need(scale, "SCALE");
         app.adjust_swap(twist, tilt, scale, true);
         if (!app.session.swap_preview()) throw InputError(app.status.text);
       }},
      // undo_adjust: the preview's previous twist, tilt and scale.
      {"undo_adjust",
       [](App& app, Line&) {
         if (app.ui.adjust_undo.empty()) throw InputError("`undo_adjust`: no adjustment to undo");
         app.undo_adjustment();
         app.session.wait_swap();
         app.report_swap();
       }},
      // label [MODEL]: learned labels (no model: learned from the database).
      {"label",
       [](App& app, Line& line) {
         const std::string model = line.rest();
         app.session.database().wait();
         app.session.start_labeling(model.empty() ? fs::path() : resolve(app, model));
         app.session.wait_labeling();
         if (!app.session.labeling_error().empty()) throw InputError(app.session.labeling_error());
         app.report_labeling();
       }},
      // relabel NAME: the painted faces get label NAME.
      {"relabel",
       [](App& app, Line& line) {
         std::string name;
         line.need(name, "NAME");
         app.session.relabel_selection(name);
         app.set_status("relabeled the painted faces as " + name, false);
       }},
      {"accept", [](App& app, Line&) { app.session.accept_swap(); }},
      {"cancel", [](App& app, Line&) { app.session.cancel_swap(); }},
      {"undo",
       [](App& app, Line&) {
         if (!app.undo()) throw InputError("nothing to undo");
       }},
      {"redo",
       [](App& app, Line&) {
         if (!app.redo()) throw InputError("nothing to redo");
       }},
      {"help", [](App& app, Line&) { app.ui.show_help = !app.ui.show_help; }},
      {"heatmap",
       [](App& app, Line& line) {
         int d = -1;
         line.need(d, "DIMENSION (-1: off)");
         app.ui.heat_dim = d;
       }},
      {"frames",
       [](App& app, Line& line) {
         int n = 1;
         line.need(n, "N");
         app.draw_frames(std::max(0, n));
       }},
      {"screenshot", screenshot},
      {"save_session",
       [](App& app, Line& line) {
         std::string file;
         line.need(file, "FILE");
         int times = 1;
         line.maybe(times);
         for (int k = 0; k < std::max(1, times); ++k) app.session.save(file);
       }},
      {"load_session",
       [](App& app, Line& line) {
         std::string file;
         line.need(file, "FILE");
         app.session.restore(resolve(app, file));
         app.scene->reset_camera(render::View::iso);
       }},
      {"export",
       [](App& app, Line& line) {
         std::string file;
         line.need(file, "FILE");
         app.session.export_mesh(file);
       }},
      // panels FILE: the panels' text as JSON (App::panel_text).
      {"panels",
       [](App& app, Line& line) {
         std::string file;
         line.need(file, "FILE");
         app.draw_frames(1);
         write_text_atomically(file, app.panel_text().dump(2) + "\n");
       }},
      {"quit", [](App& app, Line&) { app.ui.quit = true; }},
  };
  return table;
}

// The checker and this table list the same actions, or no script runs: an action only one of
// them knows would be refused by the one, or pass the check and then fail as unknown.
void check_tables_agree() {
  std::set<std::string> checked;
  for (const std::string& name : replay_action_names()) checked.insert(name);
  std::set<std::string> run;
  for (const auto& [name, action] : actions()) run.insert(name);
  if (checked == run) return;
  std::string diff;
  for (const auto& n : checked) {
    if (!run.count(n)) diff += " " + n + " (checked, not run)";
  }
  for (const auto& n : run) {
    if (!checked.count(n)) diff += " " + n + " (run, not checked)";
  }
  throw std::logic_error("the replay actions of replay_script.cpp and replay_actions.cpp differ:" + diff);
}

void run_action(App& app, const std::string& text) {
  std::istringstream in(text);
  std::string verb;
  in >> verb;
  const auto it = actions().find(verb);
  if (it == actions().end()) throw InputError("unknown action `" + verb + "`");
  Line line(verb, in);
  it->second(app, line);
  app.draw_frames(1);
}

}  // namespace

// A failing action fails the run, not the script: the next lines still run (a screenshot after
// a failed query still shows the state). Each failure is a `replay:` line; the run then ends
// with the one `error:` line of the CLI contract, naming the first failure.
int App::run_replay() {
  check_tables_agree();
  const std::vector<ScriptLine> lines = read_replay_script(options.replay);
  int failures = 0;
  std::string first;
  draw_frames(2);
  for (std::size_t i = 0; i < lines.size() && !ui.quit; ++i) {
    const std::string where = options.replay.string() + ":" + std::to_string(lines[i].number) + ": ";
    try {
      check_replay_line(lines[i].text);
      run_action(*this, lines[i].text);
    } catch (const std::exception& e) {
      const std::string what = escape_text(e.what());
      if (failures++ == 0) first = where + what;
      set_status(what, true);
      std::cerr << "replay: " << where << what << "\n";
    }
    if (surface.window && glfwWindowShouldClose(surface.window)) break;
  }
  if (failures > 0) {
    throw InputError(first + (failures > 1 ? " (and " + std::to_string(failures - 1) + " more failed actions)" : ""));
  }
  return 0;
}

}  // namespace graft::gui
