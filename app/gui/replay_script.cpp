#include "app/gui/replay_script.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <iterator>
#include <map>
#include <sstream>

#include "app/gui/settings.hpp"
#include "core/util/error.hpp"
#include "core/util/read_file.hpp"
#include "core/util/text.hpp"

namespace graft::gui {
namespace fs = std::filesystem;
namespace {

constexpr std::size_t kMaxScriptBytes = 1 << 20;

std::string trim_line(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// The arguments of one line, read in order with the checks of its action.
class Args {
 public:
  Args(const std::string& verb, std::vector<std::string> words) : verb_(verb), words_(std::move(words)) {}

  bool more() const { return next_ < words_.size(); }
  const std::string& word(const char* what) {
    if (!more()) throw InputError("`" + verb_ + "` needs " + what);
    return words_[next_++];
  }
  double number(const char* what, double lo, double hi) {
    const std::string& w = word(what);
    char* end = nullptr;
    const double v = std::strtod(w.c_str(), &end);
    if (end == w.c_str() || *end != '\0' || !std::isfinite(v)) {
      throw InputError("`" + verb_ + "`: " + what + " '" + quote_excerpt(w) + "' is not a number");
    }
    if (v < lo || v > hi) {
      throw InputError("`" + verb_ + "`: " + what + " " + quote_excerpt(w) + " is out of range (" + format(lo) +
                       " to " + format(hi) + ")");
    }
    return v;
  }
  long integer(const char* what, long lo, long hi) {
    const std::string& w = word(what);
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(w.c_str(), &end, 10);
    if (end == w.c_str() || *end != '\0') {
      throw InputError("`" + verb_ + "`: " + what + " '" + quote_excerpt(w) + "' is not an integer");
    }
    if (errno == ERANGE || v < lo || v > hi) {
      throw InputError("`" + verb_ + "`: " + what + " " + quote_excerpt(w) + " is out of range (" + std::to_string(lo) +
                       " to " + std::to_string(hi) + ")");
    }
    return v;
  }
  void done() const {
    if (more())
      throw InputError("`" + verb_ + "`: unexpected '" + quote_excerpt(words_[next_]) + "' after its arguments");
  }

 private:
  static std::string format(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }
  std::string verb_;
  std::vector<std::string> words_;
  std::size_t next_ = 0;
};

// Pixel coordinates may lie outside the window (nothing is hit there), but not absurdly so.
constexpr double kPixel = 1e6;
// A brush radius in mesh units.
constexpr double kRadius = 1e6;

void optional_radius(Args& a) {
  if (a.more()) a.number("RADIUS", 0.0, kRadius);
}

// Actions whose argument is the rest of the line (a path may hold spaces; label's may be empty).
const char* const kRestOfLine[] = {"open", "drop", "label"};
const char* const kNoArguments[] = {"clear", "query", "accept", "cancel", "undo", "redo", "label_from", "help", "quit"};

// The actions with arguments, each with the checks of its arguments (`erase` takes paint's). A
// new action of the window (app/gui/replay_actions.cpp) needs its entry here or in the lists
// above; the window refuses to run scripts while the two disagree.
const std::map<std::string, std::function<void(Args&)>>& argument_checks() {
  static const std::map<std::string, std::function<void(Args&)>> table = {
      {"view",
       [](Args& a) {
         const std::string& v = a.word("front|side|top|iso");
         if (v != "front" && v != "side" && v != "top" && v != "iso") {
           throw InputError("`view`: '" + quote_excerpt(v) + "' is not front, side, top or iso");
         }
       }},
      {"paint",
       [](Args& a) {
         a.number("X", -kPixel, kPixel);
         a.number("Y", -kPixel, kPixel);
         optional_radius(a);
       }},
      {"stroke",
       [](Args& a) {
         for (const char* c : {"X0", "Y0", "X1", "Y1"}) a.number(c, -kPixel, kPixel);
         optional_radius(a);
       }},
      {"paint_vertex",
       [](Args& a) {
         a.integer("V", 0, 1L << 31);
         optional_radius(a);
       }},
      {"pick_result", [](Args& a) { a.integer("N", 0, 1000000); }},
      // wait_index [N]: the whole index, or the first N meshes (the indexing then holds there).
      {"wait_index",
       [](Args& a) {
         if (a.more()) a.integer("N", 1, 10000000);
       }},
      {"structural",
       [](Args& a) {
         const std::string& v = a.word("on|off");
         if (v != "on" && v != "off") throw InputError("`structural`: '" + quote_excerpt(v) + "' is not on or off");
       }},
      // The Reeb graph drawn over the meshes (the structural panel's "Reeb graph" box).
      {"graph",
       [](Args& a) {
         const std::string& v = a.word("on|off");
         if (v != "on" && v != "off") throw InputError("`graph`: '" + quote_excerpt(v) + "' is not on or off");
       }},
      // The results' precise - loose slider.
      {"answer_scale", [](Args& a) { a.number("S", kMinAnswerScale, kMaxAnswerScale); }},
      // The ranges of the swap panel's sliders.
      {"swap",
       [](Args& a) {
         if (a.more()) a.number("ELASTICITY", 0.0, 1.0);
         if (a.more()) a.integer("ITERATIONS", 0, kMaxSwapIterations);
         if (a.more()) a.number("OVERLAP", 0.0, 2.0);
       }},
      {"adjust",
       [](Args& a) {
         a.number("TWIST", -180.0, 180.0);
         a.number("TILT", -90.0, 90.0);
         a.number("SCALE", 0.25, 4.0);
       }},
      {"undo_adjust", [](Args&) {}},
      {"relabel",
       [](Args& a) {
         const std::string& name = a.word("NAME");
         if (!is_printable_utf8(name))
           throw InputError("`relabel`: the name '" + quote_excerpt(name) + "' is not printable text");
       }},
      {"heatmap", [](Args& a) { a.integer("DIMENSION (-1: off)", -1, 100000); }},
      {"frames", [](Args& a) { a.integer("N", 0, 10000); }},
      {"screenshot", [](Args& a) { screenshot_path(".", a.word("NAME")); }},
      {"save_session",
       [](Args& a) {
         a.word("FILE");
         if (a.more()) a.integer("TIMES", 1, 1000000);
       }},
      {"load_session", [](Args& a) { a.word("FILE"); }},
      {"export", [](Args& a) { a.word("FILE"); }},
      {"panels", [](Args& a) { a.word("FILE"); }},
  };
  return table;
}

}  // namespace

std::vector<ScriptLine> read_replay_script(const fs::path& path) {
  const std::string data = read_regular_file(path);
  if (data.size() > kMaxScriptBytes) {
    throw InputError(path.string() + ": " + std::to_string(data.size()) +
                     " bytes is too long for a replay script (at most 1 MB)");
  }
  if (data.find('\0') != std::string::npos) throw InputError(path.string() + ": not a text file (it holds a NUL byte)");
  std::vector<ScriptLine> lines;
  // A UTF-8 byte order mark, as some editors write, is not part of the first action (as in
  // selection files).
  std::istringstream in(data.compare(0, 3, "\xEF\xBB\xBF") == 0 ? data.substr(3) : data);
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    std::string t = trim_line(line);
    if (t.empty() || t[0] == '#') continue;
    lines.push_back({number, std::move(t)});
  }
  return lines;
}

void check_replay_line(const std::string& line) {
  std::istringstream s(line);
  std::string verb;
  s >> verb;
  if (verb == "open" || verb == "drop") {
    std::string rest;
    std::getline(s, rest);
    if (trim_line(rest).empty()) throw InputError("`" + verb + "` needs PATH");
    return;
  }
  if (verb == "label") return;  // label [MODEL]: the rest of the line, possibly empty
  std::vector<std::string> words;
  for (std::string w; s >> w;) words.push_back(w);
  Args args(verb, std::move(words));
  for (const char* v : kNoArguments) {
    if (verb == v) return args.done();
  }
  if (verb == "erase") {
    argument_checks().at("paint")(args);
    return args.done();
  }
  const auto it = argument_checks().find(verb);
  if (it == argument_checks().end()) throw InputError("unknown action `" + quote_excerpt(verb) + "`");
  it->second(args);
  args.done();
}

std::vector<std::string> replay_action_names() {
  std::vector<std::string> names(std::begin(kRestOfLine), std::end(kRestOfLine));
  names.insert(names.end(), std::begin(kNoArguments), std::end(kNoArguments));
  names.push_back("erase");
  for (const auto& [name, check] : argument_checks()) names.push_back(name);
  return names;
}

fs::path screenshot_path(const fs::path& dir, const std::string& name) {
  fs::path p(name);
  if (name.empty() || p.is_absolute() || p.has_root_name()) {
    throw InputError("screenshot name '" + quote_excerpt(name) +
                     "' must be a relative name inside the screenshot folder");
  }
  for (const auto& part : p) {
    if (part == "..") {
      throw InputError("screenshot name '" + quote_excerpt(name) +
                       "' leaves the screenshot folder (it has a `..` part)");
    }
  }
  if (p.extension().empty()) p += ".png";
  return dir / p;
}

}  // namespace graft::gui
