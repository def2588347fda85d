#pragma once
// The fuzz harnesses: one per reader of hostile input. Each takes the bytes of one file, hands
// them to the reader the way Graft does, and accepts exactly one outcome besides success: an
// InputError. Anything else (another exception, a crash, a sanitizer report, a hang, an
// allocation the input does not justify) is a finding. The libFuzzer targets (fuzz/*_fuzzer.cpp)
// and the regression test (tests/fuzz_regression_test.cpp) share them.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace graft::fuzz {

using Harness = void (*)(const std::uint8_t* data, std::size_t size);

struct Target {
  const char* name;  // also the folder of its seeds (fuzz/corpus/NAME) and regressions
  Harness run;
};

// Every target, in a fixed order.
const std::vector<Target>& targets();
// The target called `name`, or null.
const Target* find_target(const std::string& name);

// Removes the folder the harnesses write their inputs to (the tests call it when done).
void remove_work_dir();

}  // namespace graft::fuzz
