#include "app/gui/viewer_app.hpp"

#include "app/gui/app.hpp"
#include "app/gui/window.hpp"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <chrono>
#include <iostream>

#include "core/util/error.hpp"

namespace graft::gui {

int run_gui(const GuiOptions& options) {
  if (options.headless) {
    if (options.replay.empty()) throw InputError("--headless needs --replay SCRIPT");
    HeadlessSession session(options);
    App app(session.surface(), options);
    return app.run();
  }
  GuiOptions opts = options;
  Settings settings;
  if (opts.remember) {
    std::string warning;
    settings = load_settings(settings_path(), &warning);
    if (!warning.empty()) std::cerr << "graft: warning: " << warning << std::endl;
    std::error_code ec;
    if (!opts.database_given && !settings.database.empty() && fs::is_directory(settings.database, ec)) {
      opts.database = settings.database;
    }
    if (!opts.size_given) {
      opts.width = settings.window_width;
      opts.height = settings.window_height;
    }
  }
  WindowSession session(opts);
  if (opts.remember && settings.window_x >= 0 && settings.window_y >= 0) {
    glfwSetWindowPos(session.window(), settings.window_x, settings.window_y);
  }
  App app(session.surface(), opts, settings);
  return app.run();
}

void bench_frames(const GuiOptions& options, const std::function<void(const std::function<void()>& frame)>& time_it,
                  float orbit_radians_per_frame) {
  HeadlessSession session(options);
  App app(session.surface(), options);
  for (int k = 0; k < 3; ++k) app.frame();
  glFinish();
  time_it([&] {
    app.frame(orbit_radians_per_frame);
    glFinish();
  });
}

IndexingFrames bench_indexing_frames(const GuiOptions& options, int frames) {
  using Clock = std::chrono::steady_clock;
  IndexingFrames out;
  const auto t0 = Clock::now();
  HeadlessSession session(options);
  App app(session.surface(), options);
  app.frame();
  glFinish();
  out.first_frame_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  out.mesh_in_first_frame = app.session.has_mesh();
  for (int k = 0; k < frames; ++k) {
    const auto t1 = Clock::now();
    app.frame();
    glFinish();
    out.frame_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t1).count());
    const auto* db = app.session.database().database();
    const int indexed = db ? static_cast<int>(db->entries().size()) : 0;
    if (indexed != out.indexed) out.indexed_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    out.indexed = indexed;
  }
  if (const auto snap = app.session.database().snapshot()) out.total = snap->total;
  return out;
}

}  // namespace graft::gui
