#include "app/gui/settings.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <type_traits>

#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/read_file.hpp"
#include "core/util/text.hpp"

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

namespace {

// A field of the wrong type makes the whole file suspect (defaults and a warning naming it); a
// number out of range is clamped, as a hand-edited window size of 50000 means "big". The clamp
// happens on the double, before any narrowing (1e20 to int is undefined behaviour).
template <class T>
void read_number(const nlohmann::json& obj, const char* key, const std::string& name, T& out, double lo, double hi) {
  if (!obj.contains(key)) return;
  const auto& v = obj[key];
  if (!v.is_number()) throw InputError(name + " is " + json_fields::describe(v) + ", not a number");
  const double x = std::clamp(v.get<double>(), lo, hi);
  out = static_cast<T>(std::is_integral_v<T> ? std::round(x) : x);
}

void read_bool(const nlohmann::json& j, const char* key, bool& out) {
  if (j.contains(key)) out = json_fields::boolean(j[key], key);
}

}  // namespace

Settings load_settings(const fs::path& path, std::string* warning) {
  Settings s;
  std::error_code ec;
  if (!fs::exists(path, ec)) return s;
  try {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(read_regular_file(path));
    } catch (const nlohmann::json::exception&) {
      throw InputError("not valid JSON");
    }
    if (!j.is_object()) throw InputError("not a JSON object");
    if (j.contains("database")) s.database = json_fields::text(j["database"], "database");
    if (j.contains("window")) {
      const auto& w = j["window"];
      if (!w.is_object()) throw InputError("window is not an object");
      read_number(w, "x", "window.x", s.window_x, -1, 100000);
      read_number(w, "y", "window.y", s.window_y, -1, 100000);
      read_number(w, "width", "window.width", s.window_width, 320, 16384);
      read_number(w, "height", "window.height", s.window_height, 240, 16384);
    }
    read_number(j, "brush_fraction", "brush_fraction", s.brush_fraction, 1e-4, 1.0);
    read_number(j, "up_axis", "up_axis", s.up_axis, 0, 2);
    read_bool(j, "flat", s.flat);
    read_bool(j, "wireframe", s.wireframe);
    read_bool(j, "labels", s.labels);
    read_number(j, "elasticity", "elasticity", s.elasticity, 0.0, 1.0);
    read_number(j, "iterations", "iterations", s.iterations, 0, kMaxSwapIterations);
    read_number(j, "overlap", "overlap", s.overlap, 0.0, 2.0);
    read_number(j, "answer_scale", "answer_scale", s.answer_scale, kMinAnswerScale, kMaxAnswerScale);
  } catch (const InputError& e) {
    // read_regular_file's messages start with the path already.
    const std::string what = e.what();
    const std::string where = what.rfind(path.string(), 0) == 0 ? what : path.string() + ": " + what;
    if (warning) *warning = escape_text(where) + "; settings ignored, the defaults are used";
    return Settings{};
  }
  return s;
}

void save_settings(const fs::path& path, const Settings& s) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  if (ec) throw InputError(path.parent_path().string() + ": cannot create the settings folder: " + ec.message());
  const nlohmann::json j = {
      {"version", 1},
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
