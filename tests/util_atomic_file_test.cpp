#include "core/util/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/util/error.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("graft_test_" + name + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(AtomicFile, WritesAndReplaces) {
  const auto dir = fresh_dir("atomic");
  const auto file = dir / "a.txt";
  graft::write_text_atomically(file, "old");
  EXPECT_EQ(slurp(file), "old");
  graft::write_text_atomically(file, "new");
  EXPECT_EQ(slurp(file), "new");
  // Nothing but the file itself is left in the folder.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicFile, FailedWriteKeepsTheOldFile) {
  const auto dir = fresh_dir("atomic_fail");
  const auto file = dir / "a.txt";
  graft::write_text_atomically(file, "old");
  EXPECT_THROW(graft::write_file_atomically(file,
                                            [](std::ostream& out) {
                                              out << "half";
                                              throw std::runtime_error("interrupted");
                                            }),
               std::runtime_error);
  EXPECT_EQ(slurp(file), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicFile, MissingFolderIsAnInputError) {
  EXPECT_THROW(graft::write_text_atomically("/nonexistent_graft_dir/x.txt", "x"), graft::InputError);
}

}  // namespace
