#include "app/gui/settings.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"

namespace graft::gui {
namespace fs = std::filesystem;

fs::path settings_path() {
  auto env = [](const char* name) -> std::string {
    const char* v = std::getenv(name);
    return v && *v ? v : "";
  };
  fs::path dir;
  if (const std::string d = env("GRAFT_CONFIG_DIR"); !d.empty()) {
    dir = d;
  } else if (const std::string x = env("XDG_CONFIG_HOME"); !x.empty()) {
    dir = fs::path(x) / "graft";
  } else if (const std::string h = env("HOME"); !h.empty()) {
    dir = fs::path(h) / ".config" / "graft";
  } else {
    dir = fs::temp_directory_path() / "graft-config";
  }
  return dir / "settings.json";
}

Settings load_settings(const fs::path& path, std::string* warning) {
  Settings s;
  std::error_code ec;
  if (!fs::exists(path, ec)) return s;
  try {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read it");
    const nlohmann::json j = nlohmann::json::parse(in);
    if (!j.is_object()) throw std::runtime_error("not a JSON object");
    Settings d;
    s.database = j.value("database", d.database);
    if (j.contains("window")) {
      const auto& w = j.at("window");
      s.window_x = w.value("x", d.window_x);
      s.window_y = w.value("y", d.window_y);
      s.window_width = std::clamp(w.value("width", d.window_width), 320, 16384);
      s.window_height = std::clamp(w.value("height", d.window_height), 240, 16384);
    }
    s.brush_fraction = std::clamp(j.value("brush_fraction", d.brush_fraction), 1e-4, 1.0);
    s.up_axis = std::clamp(j.value("up_axis", d.up_axis), 0, 2);
    s.flat = j.value("flat", d.flat);
    s.wireframe = j.value("wireframe", d.wireframe);
    s.labels = j.value("labels", d.labels);
    s.elasticity = std::clamp(j.value("elasticity", d.elasticity), 0.0, 1.0);
    s.iterations = std::clamp(j.value("iterations", d.iterations), 1, 100);
    s.overlap = std::clamp(j.value("overlap", d.overlap), 0.0, 2.0);
    s.answer_scale = std::clamp(j.value("answer_scale", d.answer_scale), 0.25, 4.0);
  } catch (const std::exception& e) {
    if (warning) *warning = path.string() + ": settings ignored (" + e.what() + "); the defaults are used";
    return Settings{};
  }
  return s;
}

void save_settings(const fs::path& path, const Settings& s) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  if (ec) throw InputError(path.parent_path().string() + ": cannot create the settings folder: " + ec.message());
  const nlohmann::json j = {{"version", 1},
                            {"database", s.database},
                            {"window", {{"x", s.window_x}, {"y", s.window_y}, {"width", s.window_width}, {"height", s.window_height}}},
                            {"brush_fraction", s.brush_fraction},
                            {"up_axis", s.up_axis},
                            {"flat", s.flat},
                            {"wireframe", s.wireframe},
                            {"labels", s.labels},
                            {"elasticity", s.elasticity},
                            {"answer_scale", s.answer_scale},
                            {"iterations", s.iterations},
                            {"overlap", s.overlap}};
  write_text_atomically(path, j.dump(2) + "\n");
}

}  // namespace graft::gui
