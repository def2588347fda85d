#pragma once
// The window's database index, built on a worker thread while the window runs: the meshes are
// loaded a batch at a time, and every so often the meshes ready so far are published as a
// snapshot (a Database over them and its QueryIndex) that the window queries and draws
// thumbnails from. With the exact descriptors chosen, the fast (heat) ones come first, so a
// big database can be painted on and queried within seconds; the exact ones replace them in one
// snapshot once every mesh has them (answers never mix the two).
#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "core/select/query.hpp"
#include "core/semantic/database.hpp"

namespace graft::gui {

namespace fs = std::filesystem;

// 2668 -> "2,668" (the counts the window shows).
std::string count_text(int n);

// What one snapshot holds: the meshes indexed so far, in the folder's order.
struct IndexSnapshot {
  semantic::Database db;
  std::unique_ptr<select::QueryIndex> index;  // over db
  int total = 0;                              // mesh files in the folder
  geodesic::Method method = geodesic::Method::Heat;
  bool complete = false;  // every mesh, with the chosen method: indexing is over
  // The entry whose file is `path` (compared canonically, as Database::find, but by a map: the
  // mesh list asks for every visible row in every frame), or null.
  const semantic::DatabaseEntry* find(const fs::path& path) const;
  std::unordered_map<std::string, int> by_path;  // weakly_canonical path -> entry
};

class BackgroundIndex {
 public:
  BackgroundIndex() = default;
  ~BackgroundIndex();
  BackgroundIndex(const BackgroundIndex&) = delete;
  BackgroundIndex& operator=(const BackgroundIndex&) = delete;

  // Starts indexing `dir` (a running one is stopped first). `hold`: the worker stops after this
  // many meshes until wait() or wait_for() lets it on (replay scripts, whose screenshots must not
  // depend on how far the worker got); -1: no hold.
  void start(const fs::path& dir, semantic::DatabaseOptions options = {}, int hold = -1);
  bool running() const { return thread_.joinable() && !finished_.load(); }
  bool ready() const { return current_ != nullptr; }
  // Takes the newest published snapshot in; call once per frame. True when it just changed.
  bool poll();
  void wait();                // lifts any hold and blocks until the worker is done (scripts)
  void wait_for(int meshes);  // holds at `meshes` and blocks until a snapshot of that many is in
  bool held() const { return hold_.load() >= 0; }
  float progress() const;  // 0..1 of the current pass
  std::string error() const;
  // "812 of 2,668 meshes indexed (fast descriptors)", empty once indexing is over.
  std::string stage() const;
  std::shared_ptr<const IndexSnapshot> snapshot() const { return current_; }
  const semantic::Database* database() const { return current_ ? &current_->db : nullptr; }
  const select::QueryIndex* index() const { return current_ ? current_->index.get() : nullptr; }
  bool complete() const { return current_ && current_->complete; }

 private:
  void join();
  void run(const fs::path& dir, const semantic::DatabaseOptions& options);
  // Blocks while the hold is at or below `next` (and the worker is not told to stop); false: stop.
  bool gate(int next, bool first_pass);
  void publish(std::shared_ptr<const IndexSnapshot> s);

  std::thread thread_;
  std::atomic<bool> finished_{false}, stop_{false};
  std::atomic<int> done_{0}, total_{1}, pass_{0}, passes_{1}, hold_{-1};
  mutable std::mutex mutex_;
  std::condition_variable changed_;  // a snapshot published, the hold moved, or the worker ended
  std::string error_;
  std::shared_ptr<const IndexSnapshot> pending_, current_;
};

}  // namespace graft::gui
