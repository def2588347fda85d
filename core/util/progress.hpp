#pragma once
// Progress reporting for long work. Core code calls a Progress; the front doors decide how it
// is shown (a bar on a terminal, plain lines otherwise, a progress bar in the GUI).
#include <atomic>
#include <functional>
#include <string>

namespace graft {

// Receives (done, total, what). Must be thread-safe: parallel loops call it from workers.
using ProgressFn = std::function<void(std::size_t done, std::size_t total, const std::string& what)>;

// Progress shown on stderr: a redrawn bar when stderr is a terminal, else one line per step.
ProgressFn stderr_progress(const std::string& task);

}  // namespace graft
