// The fuzz corpus replayed as tests (in the optimized and the sanitizer build): every seed of
// fuzz/corpus/NAME and every input that once failed, kept in fuzz/regressions/NAME, goes through
// the harness of its reader, which accepts success or an InputError and nothing else (see
// fuzz/harness.hpp; scripts/fuzz fuzzes the same harnesses for new inputs).
#include <gtest/gtest.h>

#include "fuzz/harness.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

namespace fs = std::filesystem;

TEST(FuzzRegressions, EverySeedAndEveryPastFindingIsAnAnswer) {
  const fs::path root = fs::path(GRAFT_SOURCE_DIR) / "fuzz";
  int inputs = 0;
  for (const auto& target : fuzz::targets()) {
    int seeds = 0;
    for (const char* kind : {"corpus", "regressions"}) {
      const fs::path dir = root / kind / target.name;
      if (!fs::is_directory(dir)) continue;
      for (const auto& e : fs::directory_iterator(dir)) {
        const std::string data = test::read_file(e.path());
        SCOPED_TRACE(e.path().string());
        // A failure here aborts or throws something other than InputError: the trace names the
        // file.
        EXPECT_NO_THROW(target.run(reinterpret_cast<const std::uint8_t*>(data.data()), data.size()));
        ++inputs;
        seeds += kind == std::string("corpus");
      }
    }
    EXPECT_GT(seeds, 0) << "no seed for the fuzz target " << target.name;
  }
  EXPECT_GT(inputs, 30);
  fuzz::remove_work_dir();
}

}  // namespace
}  // namespace graft
