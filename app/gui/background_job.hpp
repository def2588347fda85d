#pragma once
// One piece of the session's work (a query, a swap, a labeling) on a worker thread that the UI
// polls once a frame. The job remembers the state of the history it started from, so that the
// session can tell a result that arrived after the user moved on (a stale one) from a fresh one.
#include <chrono>
#include <cstddef>
#include <future>
#include <optional>
#include <utility>

namespace graft::gui {

// Where the history stood: its number of entries and its position (History::key()).
using HistoryKey = std::pair<std::size_t, int>;

template <class Result>
class BackgroundJob {
 public:
  BackgroundJob() = default;
  BackgroundJob(const BackgroundJob&) = delete;
  BackgroundJob& operator=(const BackgroundJob&) = delete;
  // The worker may reach into its session (a progress callback): it must end before the session.
  ~BackgroundJob() { finish(); }

  // Runs `work` (a callable returning Result) on a new thread; `from` is the history it reads.
  template <class Work>
  void start(HistoryKey from, Work&& work) {
    from_ = from;
    future_ = std::async(std::launch::async, std::forward<Work>(work));
  }
  bool running() const { return future_.valid(); }
  // The result once the work is done, exactly once; nothing while it runs or when none started.
  std::optional<Result> poll() {
    if (!future_.valid() || future_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      return std::nullopt;
    }
    return future_.get();
  }
  // Blocks until the work is done (scripts), then as poll().
  std::optional<Result> wait() {
    finish();
    return poll();
  }
  // Whether the history moved since the job started (its result then answers an old question).
  bool stale(HistoryKey now) const { return now != from_; }

 private:
  void finish() {
    if (future_.valid()) future_.wait();
  }
  std::future<Result> future_;
  HistoryKey from_{0, -1};
};

}  // namespace graft::gui
