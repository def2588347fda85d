// One libFuzzer target per reader: the same source is built once per target, with
// GRAFT_FUZZ_TARGET naming its harness (fuzz/CMakeLists.txt).
#include <cstdlib>

#include "fuzz/harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const graft::fuzz::Target* target = graft::fuzz::find_target(GRAFT_FUZZ_TARGET);
  if (!target) std::abort();
  target->run(data, size);
  return 0;
}
