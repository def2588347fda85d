#include "core/util/progress.hpp"

#include <unistd.h>

#include <cstdio>
#include <memory>
#include <mutex>

namespace graft {

ProgressFn stderr_progress(const std::string& task) {
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  auto mutex = std::make_shared<std::mutex>();
  return [task, tty, mutex](std::size_t done, std::size_t total, const std::string& what) {
    std::lock_guard<std::mutex> lock(*mutex);
    if (tty) {
      const int width = 30;
      const int filled = total ? static_cast<int>(width * done / total) : width;
      std::fprintf(stderr, "\r%s [%.*s%*s] %zu/%zu %-40.40s", task.c_str(), filled, "##############################",
                   width - filled, "", done, total, what.c_str());
      if (done >= total) std::fprintf(stderr, "\n");
    } else {
      std::fprintf(stderr, "%s: %zu/%zu %s\n", task.c_str(), done, total, what.c_str());
    }
    std::fflush(stderr);
  };
}

}  // namespace graft
