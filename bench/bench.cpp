#include "bench/bench.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "app/cli/command.hpp"
#include "core/util/atomic_file.hpp"

namespace graft::bench {

std::vector<NamedCase>& cases() {
  static std::vector<NamedCase> all;
  return all;
}

Registration::Registration(std::string name, Case run) { cases().push_back({std::move(name), std::move(run)}); }

double median_ms(int repeats, const std::function<void()>& fn) {
  fn();
  std::vector<double> times;
  for (int i = 0; i < std::max(1, repeats); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    times.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

Timing measure(int repeats, const std::function<void()>& fn) {
  auto cpu_now = [] {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  };
  fn();
  std::vector<double> wall, cpu;
  for (int i = 0; i < std::max(1, repeats); ++i) {
    const double c0 = cpu_now();
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    wall.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    cpu.push_back(cpu_now() - c0);
  }
  std::sort(wall.begin(), wall.end());
  std::sort(cpu.begin(), cpu.end());
  return {wall[wall.size() / 2], cpu[cpu.size() / 2]};
}

namespace {

const cli::Registration reg{
    "bench", "the benchmark suite (sizes beside medians)", [](CLI::App& cmd) {
      auto json_path = std::make_shared<std::string>();
      auto ctx = std::make_shared<Context>();
      cmd.add_option("--json", *json_path, "also write the rows as JSON to this file");
      cmd.add_option("--repeats", ctx->repeats, "timed repetitions per case (median reported)")->capture_default_str();
      cmd.add_option("--filter", ctx->filter, "only run cases whose name contains this");
      return [json_path, ctx]() {
        ctx->shared_dir = GRAFT_SHARED_DIR;
        if (!std::filesystem::is_directory(ctx->shared_dir)) ctx->shared_dir.clear();
        nlohmann::json out = nlohmann::json::array();
        auto all = cases();
        std::sort(all.begin(), all.end(), [](const NamedCase& a, const NamedCase& b) { return a.name < b.name; });
        std::printf("%-44s %12s %10s  %s\n", "case", "median_ms", "target_ms", "sizes / extra");
        for (const auto& c : all) {
          if (!ctx->filter.empty() && c.name.find(ctx->filter) == std::string::npos) continue;
          for (const Row& row : c.run(*ctx)) {
            std::string info = row.sizes.dump();
            if (!row.extra.is_null()) info += " " + row.extra.dump();
            char target[32] = "-";
            if (row.target_ms > 0) std::snprintf(target, sizeof target, "%.1f", row.target_ms);
            std::printf("%-44s %12.3f %10s  %s\n", row.name.c_str(), row.median_ms, target, info.c_str());
            std::fflush(stdout);
            out.push_back({{"name", row.name},
                           {"sizes", row.sizes},
                           {"median_ms", row.median_ms},
                           {"target_ms", row.target_ms},
                           {"extra", row.extra}});
          }
        }
        if (!json_path->empty()) write_text_atomically(*json_path, out.dump(2) + "\n");
        return 0;
      };
    }};

}  // namespace
}  // namespace graft::bench
