#pragma once
// The benchmark suite behind `graft bench`. Each bench/*.cpp registers cases; a case measures
// one step on one input and reports its median with the input size beside it.
#include <nlohmann/json.hpp>
#include <functional>
#include <string>
#include <vector>

namespace graft::bench {

struct Context {
  std::string shared_dir;  // ../shared, empty when absent (cases on PSB data then skip)
  int repeats = 5;         // timed repetitions per case; the median is reported
  std::string filter;      // only cases whose name contains this
};

// One printed row: what was measured, on what (sizes), the median, and the target if any.
// bugprone-exception-escape flags the implicitly generated noexcept move of the nlohmann::json
// members; nothing here throws.
// NOLINTNEXTLINE(bugprone-exception-escape): see above.
struct Row {
  std::string name;        // e.g. "descriptor/exact/psb-human"
  nlohmann::json sizes;    // e.g. {"vertices": 15k, "labels": 8}
  double median_ms = 0.0;  // median over Context::repeats runs
  double target_ms = 0.0;  // 0 = no target
  nlohmann::json extra;    // accuracy numbers and the like
};

using Case = std::function<std::vector<Row>(const Context&)>;

struct Registration {
  Registration(std::string name, Case run);
};

struct NamedCase {
  std::string name;
  Case run;
};
std::vector<NamedCase>& cases();

// Median wall time in milliseconds of `repeats` calls of fn (after one warm-up call).
double median_ms(int repeats, const std::function<void()>& fn);

// Median wall time and median process CPU time (all threads) of `repeats` calls. CPU time
// stays meaningful on a loaded machine, where wall time mostly measures the other processes.
struct Timing {
  double wall_ms = 0.0;
  double cpu_ms = 0.0;
};
Timing measure(int repeats, const std::function<void()>& fn);

}  // namespace graft::bench
