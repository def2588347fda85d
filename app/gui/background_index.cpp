#include "app/gui/background_index.hpp"

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>

#include "core/util/error.hpp"
#include "core/util/text.hpp"

namespace graft::gui {
namespace {

using BgClock = std::chrono::steady_clock;

// Meshes loaded per batch: a few first (the list's first thumbnails and a first answer within a
// second or two), then more (the batch's tasks keep the worker threads busy).
constexpr int kBgFirstBatch = 8;
constexpr int kBgBatch = 32;
// A new snapshot (its QueryIndex is rebuilt over every ready mesh) once the ready vertices grew by
// half since the last one and at least this long after it: the rebuilds then cost about twice
// one final build in all, however big the database.
constexpr double kBgPublishSeconds = 0.5;

}  // namespace

std::string count_text(int n) {
  std::string digits = std::to_string(n), out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

const semantic::DatabaseEntry* IndexSnapshot::find(const fs::path& path) const {
  std::error_code ec;
  const auto it = by_path.find(fs::weakly_canonical(path, ec).string());
  return it == by_path.end() ? nullptr : &db.entries()[static_cast<std::size_t>(it->second)];
}

BackgroundIndex::~BackgroundIndex() {
  stop_ = true;
  changed_.notify_all();
  join();
}

void BackgroundIndex::join() {
  if (thread_.joinable()) thread_.join();
}

void BackgroundIndex::start(const fs::path& dir, semantic::DatabaseOptions options, int hold) {
  stop_ = true;
  changed_.notify_all();
  join();
  stop_ = false;
  finished_ = false;
  done_ = 0;
  total_ = 1;
  pass_ = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    error_.clear();
    hold_ = hold;
    pending_.reset();
    current_.reset();
  }
  thread_ = std::thread([this, dir, options] {
    try {
      run(dir, options);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::string("indexing ") + dir.string() + ": " + e.what();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    finished_ = true;
    changed_.notify_all();
  });
}

bool BackgroundIndex::gate(int next, bool first_pass) {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] {
    const int h = hold_.load();
    return stop_.load() || h < 0 || (first_pass && next < h);
  });
  return !stop_.load();
}

void BackgroundIndex::publish(std::shared_ptr<const IndexSnapshot> s) {
  std::lock_guard<std::mutex> lock(mutex_);
  pending_ = std::move(s);
  changed_.notify_all();
}

void BackgroundIndex::run(const fs::path& dir, const semantic::DatabaseOptions& options) {
  std::vector<std::string> skipped;
  const std::vector<fs::path> files = semantic::Database::scan(dir, &skipped);
  if (files.empty()) throw InputError(dir.string() + ": no mesh files (.off .obj .ply .stl) in this folder");
  const int n = static_cast<int>(files.size());
  const bool exact_after = options.method != geodesic::Method::Heat;
  total_ = n;
  passes_ = exact_after ? 2 : 1;
  std::vector<semantic::DatabaseEntry> entries(static_cast<std::size_t>(n));
  std::vector<std::string> canonical(static_cast<std::size_t>(n));
  // One core is left to the window's own thread (frames while indexing), unless there is one.
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  tbb::task_arena arena(options.threads > 0 ? options.threads : std::max(1, cores - 1));
  auto snapshot = [&](int count, geodesic::Method method, bool complete) {
    auto s = std::make_shared<IndexSnapshot>();
    s->db = semantic::Database::from_entries(
        dir, std::vector<semantic::DatabaseEntry>(entries.begin(), entries.begin() + count), skipped);
    s->index = std::make_unique<select::QueryIndex>(s->db);
    s->total = n;
    s->method = method;
    s->complete = complete;
    for (int i = 0; i < count; ++i) s->by_path.emplace(canonical[static_cast<std::size_t>(i)], i);
    return s;
  };

  semantic::DatabaseOptions fast = options;
  fast.method = geodesic::Method::Heat;
  fast.progress = nullptr;
  int next = 0, published = 0;
  long vertices = 0, published_vertices = 0;
  auto last = BgClock::now() - std::chrono::seconds(10);
  while (next < n) {
    if (!gate(next, true)) return;
    const int hold = hold_.load();
    int end = std::min(n, next + (next < kBgFirstBatch ? kBgFirstBatch : kBgBatch));
    if (hold >= 0) end = std::min(end, std::max(hold, next + 1));
    arena.execute([&] {
      tbb::parallel_for(next, end, [&](int i) {
        if (stop_.load()) return;
        const auto k = static_cast<std::size_t>(i);
        entries[k] = semantic::Database::load_entry(files[k], fast);
        std::error_code ec;
        canonical[k] = fs::weakly_canonical(files[k], ec).string();
        ++done_;
      });
    });
    if (stop_.load()) return;
    for (int i = next; i < end; ++i) {
      const auto& e = entries[static_cast<std::size_t>(i)];
      if (!e.error.empty()) spdlog::warn("skipping {}", escape_text(e.error));
      if (e.mesh) vertices += e.mesh->num_vertices();
    }
    next = end;
    const int now_hold = hold_.load();
    const bool at_hold = now_hold >= 0 && next >= now_hold;
    const double since = std::chrono::duration<double>(BgClock::now() - last).count();
    if (next == n || at_hold || (vertices * 2 >= published_vertices * 3 && since >= kBgPublishSeconds)) {
      if (published != next) publish(snapshot(next, geodesic::Method::Heat, !exact_after && next == n));
      published = next;
      published_vertices = vertices;
      last = BgClock::now();
    }
  }
  if (!exact_after) return;

  // The exact descriptors of the meshes loaded already; the heat snapshot answers meanwhile.
  pass_ = 1;
  done_ = 0;
  semantic::DatabaseOptions exact = options;
  exact.progress = nullptr;
  for (int from = 0; from < n; from += kBgFirstBatch) {
    if (!gate(0, false)) return;
    const int to = std::min(n, from + kBgFirstBatch);
    arena.execute([&] {
      tbb::parallel_for(from, to, [&](int i) {
        if (stop_.load()) return;
        auto& e = entries[static_cast<std::size_t>(i)];
        if (e.mesh && e.descriptor) {
          try {
            const auto t0 = BgClock::now();
            e.descriptor = semantic::cached_descriptor(*e.mesh, exact, &e.from_cache);
            e.descriptor_ms =
                e.from_cache ? 0.0 : std::chrono::duration<double, std::milli>(BgClock::now() - t0).count();
          } catch (const std::exception& ex) {
            e.error = ex.what();
            e.descriptor.reset();
            e.mesh.reset();
          }
        }
        ++done_;
      });
    });
    if (stop_.load()) return;
  }
  publish(snapshot(n, options.method, true));
}

bool BackgroundIndex::poll() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!pending_) return false;
  current_ = std::move(pending_);
  return true;
}

void BackgroundIndex::wait() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    hold_ = -1;
  }
  changed_.notify_all();
  join();
  poll();
}

void BackgroundIndex::wait_for(int meshes) {
  {
    std::unique_lock<std::mutex> lock(mutex_);
    hold_ = meshes;
    changed_.notify_all();
    changed_.wait(lock, [&] {
      const auto& s = pending_ ? pending_ : current_;
      return finished_.load() ||
             (s && static_cast<int>(s->db.entries().size()) >= std::min(meshes, std::max(1, total_.load())));
    });
  }
  poll();
}

float BackgroundIndex::progress() const {
  if (!running()) return 1.0f;
  return static_cast<float>(done_.load()) / static_cast<float>(std::max(1, total_.load()));
}

std::string BackgroundIndex::error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

std::string BackgroundIndex::stage() const {
  if (!running() && (!current_ || current_->complete)) return {};
  const int total = std::max(1, total_.load());
  if (pass_.load() == 0) {
    const int ready = current_ ? static_cast<int>(current_->db.entries().size()) : 0;
    return count_text(ready) + " of " + count_text(total) + " meshes indexed";
  }
  return "exact descriptors: " + count_text(done_.load()) + " of " + count_text(total) + " (answers use the fast ones)";
}

}  // namespace graft::gui
