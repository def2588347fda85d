#pragma once
// Replay scripts (`graft gui --replay SCRIPT`): one action per line, `#` comments. Every line is
// checked before it runs (the action is known, its arguments are there, are numbers where
// numbers belong and lie in range), so that a hostile script gets one clear message per bad
// line and never sizes a loop or a brush by a number it made up. Kept apart from the window so
// that it can be tested and fuzzed without a display.
#include <filesystem>
#include <string>
#include <vector>

namespace graft::gui {

struct ScriptLine {
  int number = 0;    // 1-based line in the file
  std::string text;  // trimmed, never empty or a comment
};

// The action lines of a script. Throws InputError naming the file when it is not a readable
// regular file (a folder, a FIFO), is not text (a NUL byte) or is over 1 MB.
std::vector<ScriptLine> read_replay_script(const std::filesystem::path& path);

// Throws InputError("...") saying what is wrong with one action line (unknown action, missing,
// extra or out-of-range arguments); the caller adds the file and line.
void check_replay_line(const std::string& line);

// The name of every action check_replay_line accepts: the window must run each of them.
std::vector<std::string> replay_action_names();

// Where `screenshot NAME` writes: NAME (".png" added without an extension) inside `dir`. Throws
// InputError for a name that would leave the folder (absolute, or with a `..` part).
std::filesystem::path screenshot_path(const std::filesystem::path& dir, const std::string& name);

}  // namespace graft::gui
